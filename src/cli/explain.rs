//! `fracseal explain [NAME]`: the table of outputs (`fracseal::run::outputs`), one output or
//! case key (`fracseal::case::keys`) with its unit, default and range; `--cases`: every case
//! key; `--markdown`: the Markdown table of either (docs/outputs.md, docs/case-keys.md).

use anyhow::{bail, Result};
use fracseal::case::keys;
use fracseal::run::outputs::{self, OUTPUTS};

pub fn run(name: Option<&str>, markdown: bool, cases: bool) -> Result<()> {
    match (cases, markdown) {
        (true, true) => {
            out!("{}", keys::markdown());
            return Ok(());
        }
        (false, true) => {
            out!("{}", outputs::markdown());
            return Ok(());
        }
        (true, false) => {
            for key in keys::CASE_KEYS {
                outln!(
                    "{:<36} [{}] default {}: {}",
                    key.name,
                    key.unit,
                    keys::default_of(key.name).unwrap_or_else(|| "-".into()),
                    key.meaning
                );
            }
            return Ok(());
        }
        (false, false) => {}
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
    let vtk = list.iter().any(|o| o.file.name().starts_with("vtk/"));
    for o in list {
        outln!(
            "{:<22} {:<40} [{}] {}",
            o.file.name(),
            o.name,
            o.unit,
            o.meaning
        );
    }
    if vtk {
        outln!("\n{}", outputs::VTK_CONVENTION);
    }
    Ok(())
}
