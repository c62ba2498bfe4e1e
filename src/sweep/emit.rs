//! `fracseal sweep SWEEP --emit slurm DIR`: the sweep as a SLURM job array (DESIGN.md
//! section 8). The folder is the local sweep's (cases/, runs/, logs/, sweep.toml, sweep.json),
//! plus `runs.txt` (one run per line, the array's order) and `sweep.slurm` (one array task per
//! run, templates/cluster/sweep-array.slurm.j2). Each task is a plain `fracseal run` of its
//! case into runs/<run>/, so a task's results equal the local sweep's run of the same name;
//! `fracseal sweep collect DIR` then writes the same tables.

use super::file::Sweep;
use super::local::{prepare, LocalOptions};
use super::manifest::{Manifest, MANIFEST};
use crate::io::write_atomic;
use anyhow::{Context, Result};
use minijinja::{context, Environment};
use std::path::{Path, PathBuf};

const TEMPLATE: &str = include_str!("../../templates/cluster/sweep-array.slurm.j2");

/// What the array asks of the scheduler.
#[derive(Debug, Clone)]
pub struct SlurmOptions {
    /// Per task, as `--time` takes it (e.g. `24:00:00`).
    pub time_limit: String,
    /// Seconds before the limit at which the task is warned (checkpoint and requeue).
    pub warning_s: u32,
}

/// Write the array into `dir` (see the module docs). Returns the job script's path.
pub fn emit_slurm(
    sweep: &Sweep,
    dir: &Path,
    opts: &LocalOptions,
    slurm: &SlurmOptions,
) -> Result<PathBuf> {
    let _lock = prepare(dir, sweep, opts.overwrite)?;
    let manifest = Manifest::of(sweep);
    write_atomic(&dir.join("sweep.toml"), sweep.text.as_bytes())?;
    write_atomic(
        &dir.join(MANIFEST),
        serde_json::to_string_pretty(&manifest)?.as_bytes(),
    )?;
    let mut names = String::new();
    for (_, run) in sweep.runs() {
        write_atomic(
            &dir.join("cases").join(format!("{}.toml", run.name)),
            run.case.to_toml().as_bytes(),
        )?;
        names.push_str(&run.name);
        names.push('\n');
    }
    let runs = sweep.runs().count();
    write_atomic(&dir.join("runs.txt"), names.as_bytes())?;
    let mut env = Environment::new();
    env.set_undefined_behavior(minijinja::UndefinedBehavior::Strict);
    env.set_keep_trailing_newline(true);
    env.add_template("sweep.slurm", TEMPLATE)
        .context("the SLURM array template does not parse")?;
    let title = sweep
        .text
        .lines()
        .find_map(|l| l.strip_prefix("title = "))
        .map(|t| t.trim_matches('"').to_string())
        .unwrap_or_else(|| sweep.file.display().to_string());
    let job_name: String = sweep
        .file
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "sweep".into())
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' {
                c
            } else {
                '_'
            }
        })
        .collect();
    let external = opts.fluid.name() != "native" || opts.particles.name() != "native";
    let text = env.get_template("sweep.slurm")?.render(context! {
        title => title,
        fracseal_version => env!("CARGO_PKG_VERSION"),
        runs => runs,
        last_task => runs.saturating_sub(1),
        folder_hint => dir.display().to_string(),
        external => external,
        fluid => opts.fluid.name(),
        particles => opts.particles.name(),
        job_name => job_name,
        threads => opts.threads,
        time_limit => slurm.time_limit,
        warning_s => slurm.warning_s,
    })?;
    let script = dir.join("sweep.slurm");
    write_atomic(&script, text.as_bytes())?;
    Ok(script)
}
