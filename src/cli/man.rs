//! `fracseal man`: one roff page for fracseal and one per command (`fracseal-run`,
//! `fracseal-bench-run`...), as clap_mangen renders them from the same definitions the
//! command line parses; every page a SUBCOMMANDS section names exists.

use anyhow::Result;
use clap::Command;

/// Every page, as (name without `.1`, roff), fracseal's own first.
pub fn pages(cmd: Command) -> Result<Vec<(String, Vec<u8>)>> {
    // No `help` subcommands on the pages: their SUBCOMMANDS sections would name pages
    // (fracseal-help(1)) that `--help` stands for.
    fn without_help(cmd: Command) -> Command {
        cmd.disable_help_subcommand(true)
            .mut_subcommands(without_help)
    }
    let mut cmd = without_help(cmd);
    cmd.build();
    let mut out = Vec::new();
    walk(&cmd, "fracseal", &mut out)?;
    Ok(out)
}

fn walk(cmd: &Command, name: &str, out: &mut Vec<(String, Vec<u8>)>) -> Result<()> {
    let mut roff = Vec::new();
    // The page's name is the command's path joined by '-', as the SUBCOMMANDS sections
    // refer to it (`fracseal-check(1)`).
    clap_mangen::Man::new(cmd.clone().name(name.to_string()))
        .title(name.to_string())
        .render(&mut roff)?;
    out.push((name.to_string(), roff));
    for sub in cmd.get_subcommands().filter(|s| s.get_name() != "help") {
        walk(sub, &format!("{name}-{}", sub.get_name()), out)?;
    }
    Ok(())
}
