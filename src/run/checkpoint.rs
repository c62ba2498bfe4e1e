//! Checkpoints of a run, and what `fracseal run --resume DIR` reads back (DESIGN.md section 5).
//!
//! A checkpoint is the raw state of everything the next coupling step depends on, so that
//! nothing is rebuilt on resume (a rebuild re-sorts the particles and changes the summation
//! order): the backends' own state, the coupler's, and the run loop's (the sealing monitor's
//! timers and filters, the results folder's rows, snapshot and side-view cursors). On the
//! native pair a resumed run therefore writes the same timeseries.csv, byte for byte, as one
//! that never stopped, on any thread count (the kernels are bitwise the same across thread
//! counts).
//!
//! Layout, inside the results folder:
//!
//! ```text
//! checkpoint/manifest.json   what the checkpoint is: format, case hash, backends, step, time
//! checkpoint/run.bin         the run loop's state (bincode)
//! checkpoint/coupler.bin     the coupler's state
//! checkpoint/fluid/          the fluid backend's files
//! checkpoint/particles/      the particle backend's files
//! ```
//!
//! It is written atomically: into `checkpoint.tmp/`, the manifest last, then renamed over the
//! old one (kept as `checkpoint.old/` for the moment between the two renames). A folder
//! without its manifest is never read. A complete run keeps its final checkpoint
//! ([`Manifest::final_step`]), from which `run --resume DIR --fracture-volumes V` goes on.

use super::output::{Output, OutputState};
use crate::analysis::sealing::SealingMonitor;
use crate::coupling::Coupler;
use crate::io::{read_state, write_atomic, write_state};
use anyhow::{bail, ensure, Context, Result};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// The checkpoint's folder in a results folder.
pub const DIR: &str = "checkpoint";
const TMP: &str = "checkpoint.tmp";
const OLD: &str = "checkpoint.old";
/// Bumped when the layout of the state changes: an older checkpoint is refused by name.
const FORMAT: u32 = 1;

/// What a checkpoint is (`manifest.json`, written last).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Manifest {
    pub format: u32,
    pub fracseal_version: String,
    /// The resolved case's hash: a resume refuses a folder whose case.toml changed.
    pub case_hash: String,
    pub fluid_backend: String,
    pub particle_backend: String,
    pub coupling_steps: u64,
    pub time_s: f64,
    pub injected_fracture_volumes: f64,
    pub written_utc: String,
    /// The final checkpoint of a run that reached its end volume, written after the last
    /// step but before that step's sample and outputs: `run --resume DIR --fracture-volumes V`
    /// runs it on from there, as if the run had been given V from the start. Absent (false)
    /// in the manifests of older builds, which removed a complete run's checkpoint.
    #[serde(default)]
    pub final_step: bool,
}

/// The run loop's state at a checkpoint.
#[derive(Serialize, Deserialize)]
pub struct LoopState {
    /// Coupling steps done.
    pub steps: u64,
    pub monitor: SealingMonitor,
    pub output: OutputState,
    /// The single-phase pressure difference of the start-up (the summary's reference).
    pub single_phase_dp: f64,
    /// Wall time of the run before this part, s.
    pub wall_time_s: f64,
    /// The coupling steps at which the run was resumed so far.
    pub resumed_at_steps: Vec<u64>,
}

/// Writes the checkpoints of one run: every `interval` of wall time, and when asked.
pub struct Checkpointer {
    dir: PathBuf,
    interval: Option<f64>,
    last: Instant,
    /// The manifest's fixed part.
    case_hash: String,
    backends: (String, String),
    pub single_phase_dp: f64,
    /// Wall time before this part of the run and when this part started.
    pub wall_before: f64,
    pub started: Instant,
    pub resumed_at_steps: Vec<u64>,
    /// False where a backend cannot write checkpoints.
    pub enabled: bool,
}

impl Checkpointer {
    /// Checkpoints of the run in `run_dir`; `interval` in wall-clock seconds (0: only when
    /// asked, on a signal).
    pub fn new(
        run_dir: &Path,
        interval: f64,
        case_hash: String,
        backends: (&str, &str),
        enabled: bool,
    ) -> Checkpointer {
        Checkpointer {
            dir: run_dir.to_path_buf(),
            interval: (interval > 0.0).then_some(interval),
            last: Instant::now(),
            case_hash,
            backends: (backends.0.to_string(), backends.1.to_string()),
            single_phase_dp: f64::NAN,
            wall_before: 0.0,
            started: Instant::now(),
            resumed_at_steps: Vec::new(),
            enabled,
        }
    }

    /// Wall time of the whole run so far, s.
    pub fn wall_time_s(&self) -> f64 {
        self.wall_before + self.started.elapsed().as_secs_f64()
    }

    /// Whether the interval has passed since the last checkpoint.
    pub fn due(&self) -> bool {
        self.enabled
            && self
                .interval
                .is_some_and(|i| self.last.elapsed().as_secs_f64() >= i)
    }

    /// Write a checkpoint of the state after `steps` coupling steps (`final_step`: after the
    /// last step's coupling, before its sample and outputs; see [`Manifest::final_step`]).
    pub fn write(
        &mut self,
        coupler: &mut Coupler,
        steps: u64,
        monitor: &SealingMonitor,
        output: &mut Output,
        final_step: bool,
    ) -> Result<()> {
        ensure!(
            self.enabled,
            "the backends of this run cannot write checkpoints"
        );
        let tmp = self.dir.join(TMP);
        if tmp.exists() {
            std::fs::remove_dir_all(&tmp).with_context(|| format!("clearing {}", tmp.display()))?;
        }
        std::fs::create_dir_all(&tmp).with_context(|| format!("creating {}", tmp.display()))?;
        coupler.save_checkpoint(&tmp)?;
        let rec = *coupler.last_record();
        let state = (
            steps,
            monitor,
            output.state()?,
            self.single_phase_dp,
            self.wall_time_s(),
            &self.resumed_at_steps,
        );
        write_state(&tmp.join("run.bin"), &state)?;
        let manifest = Manifest {
            format: FORMAT,
            fracseal_version: env!("CARGO_PKG_VERSION").to_string(),
            case_hash: self.case_hash.clone(),
            fluid_backend: self.backends.0.clone(),
            particle_backend: self.backends.1.clone(),
            coupling_steps: steps,
            time_s: rec.time,
            injected_fracture_volumes: rec.injected_volumes,
            written_utc: super::results::utc_now(),
            final_step,
        };
        write_atomic(
            &tmp.join("manifest.json"),
            serde_json::to_string_pretty(&manifest)?.as_bytes(),
        )?;
        let (current, old) = (self.dir.join(DIR), self.dir.join(OLD));
        if old.exists() {
            std::fs::remove_dir_all(&old).with_context(|| format!("clearing {}", old.display()))?;
        }
        if current.exists() {
            std::fs::rename(&current, &old)
                .with_context(|| format!("moving {} aside", current.display()))?;
        }
        std::fs::rename(&tmp, &current)
            .with_context(|| format!("renaming {} to {}", tmp.display(), current.display()))?;
        if old.exists() {
            std::fs::remove_dir_all(&old).with_context(|| format!("removing {}", old.display()))?;
        }
        self.last = Instant::now();
        Ok(())
    }
}

/// The checkpoint folder of the run in `run_dir`: `checkpoint/`, or `checkpoint.old/` where a
/// checkpoint was being replaced when the run died. Only a folder with its manifest counts.
pub fn find(run_dir: &Path) -> Result<PathBuf> {
    for sub in [DIR, OLD] {
        let p = run_dir.join(sub);
        if p.join("manifest.json").is_file() {
            return Ok(p);
        }
    }
    bail!(
        "{} holds no checkpoint to resume from: a run writes one every output.checkpoint_interval seconds and when SIGINT, SIGTERM or SIGHUP stops it",
        run_dir.display()
    )
}

/// Read a checkpoint's manifest.
pub fn manifest(checkpoint: &Path) -> Result<Manifest> {
    let path = checkpoint.join("manifest.json");
    let text = std::fs::read(&path).with_context(|| format!("reading {}", path.display()))?;
    let m: Manifest =
        serde_json::from_slice(&text).with_context(|| format!("reading {}", path.display()))?;
    ensure!(
        m.format == FORMAT,
        "{} is a checkpoint of format {} (fracseal {}); this fracseal reads format {FORMAT}: resume it with that version, or run the case again",
        checkpoint.display(),
        m.format,
        m.fracseal_version
    );
    Ok(m)
}

/// Read a checkpoint's run-loop state.
pub fn loop_state(checkpoint: &Path) -> Result<LoopState> {
    type Saved = (u64, SealingMonitor, OutputState, f64, f64, Vec<u64>);
    let (steps, monitor, output, single_phase_dp, wall_time_s, resumed_at_steps): Saved =
        read_state(&checkpoint.join("run.bin"))?;
    Ok(LoopState {
        steps,
        monitor,
        output,
        single_phase_dp,
        wall_time_s,
        resumed_at_steps,
    })
}
