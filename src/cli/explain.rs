//! `fracseal explain [NAME]`: the table of outputs (`fracseal::run::outputs`), or one case key
//! (`fracseal::case::keys`) with its unit, default and range.

use anyhow::{bail, Result};
use fracseal::case::keys;
use fracseal::run::outputs::{self, OUTPUTS};

pub fn run(name: Option<&str>, markdown: bool) -> Result<()> {
    if markdown {
        out!("{}", outputs::markdown());
        return Ok(());
    }
    let list: Vec<_> = match name {
        None => OUTPUTS.iter().collect(),
        Some(n) => {
            if let Some(key) = keys::case_key(n) {
                outln!("case key {} [{}]: {}", key.name, key.unit, key.meaning);
                if let Some(d) = keys::default_of(n) {
                    outln!("  default {d} (the paper's baseline; cases/wedge-baseline.toml)");
                }
                if let Some(r) = keys::range_of(n) {
                    outln!("  range {r}");
                }
                return Ok(());
            }
            let found = outputs::lookup(n);
            if found.is_empty() {
                bail!("no output or case key is called `{n}`; `fracseal explain` lists the outputs, `fracseal check CASE` a case's keys");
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
