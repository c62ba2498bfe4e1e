//! The run loop as a library: `fracseal run`, sweeps, benchmarks and the tests call
//! [`run`] (DESIGN.md section 1).
//!
//! A run: validate the case (before anything is written), create the results folder, build
//! both backends with the one factory ([`Backends`]), bring the fluid to its single-phase
//! steady state, then step the coupler until the case's fracture volumes are injected. Every
//! `output.sample_interval` the sealing monitor evaluates the seal and the loop hands a
//! time-series row to its observers ([`observer`]): the results folder's writer
//! ([`output::Output`]), the progress bar, and whatever the caller adds. A [`StopToken`] ends
//! the run early (the binary's signal handler sets it): the folder then says "partial", with
//! the reason, and keeps every completed row.
//!
//! Where each part lives: [`spec`] says what to run ([`RunSpec`]); a run in progress is one
//! `Run`, started in `start.rs` (a new run, or a resume that reads all it goes on from out of
//! its [`checkpoint`]) and stepped, checkpointed and finished in `run_loop.rs`; [`results`]
//! writes the results folder, [`summary`] the typed keys of its summary.json, and [`folder`]
//! claims a folder for writing.

pub mod backends;
pub mod bench;
pub mod checkpoint;
pub mod cost;
pub mod folder;
pub mod observer;
pub mod output;
pub mod outputs;
pub mod pressure_test;
pub mod results;
mod run_loop;
pub mod spec;
mod start;
pub mod stop;
pub mod summary;

pub use backends::{Backends, FluidBackend, ParticleBackend};
pub use observer::{Observer, Progress, Sample, Step};
pub use results::{ResultsFolder, Status};
pub use spec::{RunSpec, RESUME_KEYS};
pub use stop::StopToken;
pub use summary::{RunEnd, RunInfo};

use crate::case::Case;
use anyhow::{bail, Context, Result};
use run_loop::Run;
use serde_json::{json, Value};
use std::path::{Path, PathBuf};

/// The tests' fault hook for a bug: `FRACSEAL_FAULT_PANIC_AT_STEP=N` panics the run loop at
/// coupling step N (the folder must then say partial, not running).
pub const FAULT_PANIC_AT_STEP: &str = "FRACSEAL_FAULT_PANIC_AT_STEP";

/// How a run ended, with its summary (the content of summary.json).
#[derive(Debug, Clone)]
pub struct RunOutcome {
    pub status: Status,
    pub summary: Value,
}

/// The default results folder of a case file: `results/<file stem>`.
pub fn default_out(case_file: &Path) -> PathBuf {
    PathBuf::from("results").join(
        case_file
            .file_stem()
            .map(|s| s.to_os_string())
            .unwrap_or_else(|| "run".into()),
    )
}

/// A short, stable fingerprint of the resolved case (FNV-1a 64 of its TOML), leaving out
/// what changes no result: `output.checkpoint_interval` (wall-clock seconds), so a run
/// resumed with another interval, or compared with one checkpointed less often, is the
/// same case.
pub fn case_hash(case: &Case) -> String {
    let mut case = case.clone();
    case.output.checkpoint_interval = crate::case::Output::default().checkpoint_interval;
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in case.to_toml().bytes() {
        h ^= b as u64;
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    format!("{h:016x}")
}

/// Run `spec` to the end (or until `stop`), writing its results folder. Returns the outcome
/// for a complete or stopped run; a run that fails (a backend error, a diverged fluid) marks
/// its folder partial and returns the error.
pub fn run(
    spec: &RunSpec,
    stop: &StopToken,
    observers: &mut [&mut dyn Observer],
) -> Result<RunOutcome> {
    let go = || match spec.threads {
        None => run_on_current_pool(spec, stop, observers),
        Some(n) => {
            let cpus = std::thread::available_parallelism().map_or(1, |n| n.get());
            if n == 0 || n > cpus {
                bail!("--threads {n}: choose 1 to {cpus} (the CPUs available to this process)");
            }
            rayon::ThreadPoolBuilder::new()
                .num_threads(n)
                .build()
                .context("starting the worker threads")?
                .install(|| run_on_current_pool(spec, stop, observers))
        }
    };
    // A panic (a bug) must not leave the folder saying "running": it ends partial with the
    // panic's message, as any other failure does. The folder's lock is released by the
    // unwind, before this writes.
    match std::panic::catch_unwind(std::panic::AssertUnwindSafe(go)) {
        Ok(result) => result,
        Err(payload) => {
            let msg = payload
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| payload.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "a panic".into());
            let reason =
                format!("failed: internal error (a bug in fracseal; please report it): {msg}");
            mark_partial_after_panic(&spec.out, &reason);
            bail!(
                "{reason}; the results in {} are partial",
                spec.out.display()
            )
        }
    }
}

/// After a panic: where the folder's summary still says this process's run is running, say
/// partial with `reason` instead (summary.json and run.log, as far as they can be written).
fn mark_partial_after_panic(dir: &Path, reason: &str) {
    let Ok(mut summary) = read_summary(dir) else {
        return;
    };
    if summary["status"] != "running" || summary["pid"] != json!(std::process::id()) {
        return;
    }
    summary["status"] = json!("partial");
    summary["reason"] = json!(reason);
    if let Ok(text) = serde_json::to_string_pretty(&summary) {
        let _ = crate::io::write_atomic(&dir.join("summary.json"), text.as_bytes());
    }
    let _ = results::log_line(dir, &format!("partial: {reason}"));
}

/// The run on the pool it was given: start it (a new run, or a resume from its checkpoint),
/// step it to its end, and finish its results folder.
fn run_on_current_pool(
    spec: &RunSpec,
    stop: &StopToken,
    observers: &mut [&mut dyn Observer],
) -> Result<RunOutcome> {
    let info = RunInfo::new(spec);
    let mut run = if spec.resume {
        Run::resume(spec, info)?
    } else {
        match Run::fresh(spec, stop, info)? {
            Ok(run) => run,
            Err(stopped_in_start_up) => return Ok(stopped_in_start_up),
        }
    };
    let failure = run.step_to_end(stop, observers).err();
    for o in observers.iter_mut() {
        o.finish();
    }
    run.finish(stop, failure)
}

/// summary.json of the results folder `dir`, as written.
fn read_summary(dir: &Path) -> Result<Value> {
    let path = dir.join("summary.json");
    let text = std::fs::read(&path).with_context(|| format!("reading {}", path.display()))?;
    serde_json::from_slice(&text).with_context(|| format!("reading {}", path.display()))
}
