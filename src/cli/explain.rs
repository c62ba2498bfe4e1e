//! `fracseal explain [NAME]`: the table of outputs (`fracseal::run::outputs`).

use anyhow::{bail, Result};
use fracseal::run::outputs::{self, OUTPUTS};

pub fn run(name: Option<&str>, markdown: bool) -> Result<()> {
    if markdown {
        out!("{}", outputs::markdown());
        return Ok(());
    }
    let list: Vec<_> = match name {
        None => OUTPUTS.iter().collect(),
        Some(n) => {
            let found = outputs::lookup(n);
            if found.is_empty() {
                bail!("no output is called `{n}`; `fracseal explain` lists them all");
            }
            found
        }
    };
    for o in list {
        outln!(
            "{:<22} {:<40} [{}] {}",
            o.file.name(),
            o.name,
            o.unit,
            o.meaning
        );
    }
    Ok(())
}
