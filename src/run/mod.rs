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

pub mod backends;
pub mod bench;
pub mod checkpoint;
pub mod cost;
pub mod observer;
pub mod output;
pub mod outputs;
pub mod results;
pub mod stop;

pub use backends::{Backends, FluidBackend, ParticleBackend};
pub use observer::{Observer, Progress, Sample, Step};
pub use results::{ResultsFolder, Status};
pub use stop::StopToken;

use crate::analysis::sealing::SealingMonitor;
use crate::analysis::timeseries::Row;
use crate::case::Case;
use crate::coupling::Coupler;
use anyhow::{bail, ensure, Context, Result};
use output::Output;
use serde_json::{json, Value};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// The tests' fault hook for a bug: `FRACSEAL_FAULT_PANIC_AT_STEP=N` panics the run loop at
/// coupling step N (the folder must then say partial, not running).
pub const FAULT_PANIC_AT_STEP: &str = "FRACSEAL_FAULT_PANIC_AT_STEP";

/// Fluid steps the single-phase start-up may take, and its relative tolerance.
const START_UP_STEPS: usize = 20_000;
const START_UP_TOLERANCE: f64 = 1e-6;

/// What to run and where.
#[derive(Debug, Clone)]
pub struct RunSpec {
    /// The case file (named in the summary and in the external programs' banners).
    pub case_file: PathBuf,
    /// The loaded case.
    pub case: Case,
    /// The results folder.
    pub out: PathBuf,
    pub fluid: FluidBackend,
    pub particles: ParticleBackend,
    /// Replace an existing results folder.
    pub overwrite: bool,
    /// Worker threads (None: rayon's current pool, all cores by default).
    pub threads: Option<usize>,
    /// Go on from the checkpoint in `out` ([`RunSpec::resume`]) instead of starting.
    pub resume: bool,
    /// The end volumes (`time.fracture_volumes`) the run had before a resume changed them,
    /// oldest first ([`RunSpec::resume_to`]; the summary's `previous_end_fracture_volumes`).
    pub previous_ends: Vec<f64>,
    /// Where this resume changes the end volume: the folder case's own (the checkpoint's
    /// case hash is of the case with it).
    pub end_before: Option<f64>,
    /// Where this resume changes the case (the end volume, or a key of [`RESUME_KEYS`]): the
    /// folder's case as its checkpoint was written, and the keys changed.
    pub case_before: Option<Case>,
    pub changed_keys: Vec<String>,
}

/// The case keys a resume may change (`run --resume DIR --set KEY=VALUE`): how the native DEM
/// treats resting particles, which a checkpoint continues under either way (a branch of the
/// same state with sleeping on and off is how sleeping is validated). Every other key would
/// make the checkpoint's state the answer to another question.
pub const RESUME_KEYS: &[&str] = &[
    "particles.sleep",
    "particles.sleep_speed",
    "particles.sleep_time",
    "particles.wake_tolerance",
    "particles.wake_fluid_tolerance",
];

impl RunSpec {
    /// A run of the case file `case_file` with the native pair into `out`.
    pub fn load(case_file: &Path, out: &Path) -> Result<RunSpec> {
        RunSpec::load_with(case_file, out, &[])
    }

    /// [`RunSpec::load`] with case keys set on top of the file (`--set`; see
    /// [`Case::load_with`]): the run's resolved case holds them.
    pub fn load_with(
        case_file: &Path,
        out: &Path,
        overrides: &[crate::case::Override],
    ) -> Result<RunSpec> {
        Ok(RunSpec {
            case_file: case_file.to_path_buf(),
            case: Case::load_with(case_file, overrides)?,
            out: out.to_path_buf(),
            fluid: FluidBackend::Native,
            particles: ParticleBackend::Native,
            overwrite: false,
            threads: None,
            resume: false,
            previous_ends: Vec::new(),
            end_before: None,
            case_before: None,
            changed_keys: Vec::new(),
        })
    }

    /// The run in the results folder `dir`, to go on from its checkpoint: the case is the
    /// folder's case.toml (the resolved case it started with), the backends the checkpoint's.
    /// Refuses a complete run, and a run whose process is still alive on this machine.
    pub fn resume(dir: &Path) -> Result<RunSpec> {
        RunSpec::resume_to(dir, None)
    }

    /// [`RunSpec::resume`], and with `fracture_volumes` the run goes on to that end volume
    /// instead of its own (`run --resume DIR --fracture-volumes V`): a complete run is run
    /// on from its final checkpoint, a partial one gets a new end. Nothing a step computes
    /// depends on the end volume, so the run equals one given V from the start (its side
    /// views apart: they are spaced over the end volume of each part). V must lie past the
    /// checkpoint's injected volume; the folder's case.toml takes V when the run starts.
    pub fn resume_to(dir: &Path, fracture_volumes: Option<f64>) -> Result<RunSpec> {
        RunSpec::resume_changing(dir, fracture_volumes, &[])
    }

    /// [`RunSpec::resume_to`], changing the keys of [`RESUME_KEYS`] that `set` gives (the
    /// summary lists them under `changed_on_resume`).
    pub fn resume_changing(
        dir: &Path,
        fracture_volumes: Option<f64>,
        set: &[crate::case::Override],
    ) -> Result<RunSpec> {
        for o in set {
            ensure!(
                RESUME_KEYS.contains(&o.key.as_str()),
                "{}: a resumed run keeps its case (its folder's case.toml); a resume may change only {}",
                o.reference(),
                RESUME_KEYS.join(", ")
            );
        }
        let summary = read_summary(dir).with_context(|| {
            format!(
                "{} is not the results folder of a run (no readable summary.json)",
                dir.display()
            )
        })?;
        // A live writer (its lock: on this machine the same process since the same boot, on
        // another its heartbeat fresh) is named; a dead one's "running" is a crash's.
        if let Some(h) = crate::io::lock::live_holder(dir) {
            bail!(
                "the run in {} is still running: {}; stop it first (`kill -TERM {}` leaves a checkpoint)",
                dir.display(),
                h.describe(),
                h.pid
            );
        }
        let case_toml = dir.join("case.toml");
        let mut case = Case::load(&case_toml)?;
        let end = case.time.fracture_volumes;
        match summary["status"].as_str() {
            Some("complete") if fracture_volumes.is_none_or(|v| v == end) => bail!(
                "the run in {} is complete (at {end} fracture volumes): nothing to resume; to run it on, give `--fracture-volumes V` with V above {end}",
                dir.display()
            ),
            _ => {}
        }
        let case_before = case.clone();
        let ckpt = checkpoint::find(dir).map_err(|e| match summary["status"].as_str() {
            Some("complete") => anyhow::anyhow!(
                "the run in {} is complete and kept no checkpoint (fracseal builds before --fracture-volumes removed it): it cannot be run on; run the case again with the new time.fracture_volumes",
                dir.display()
            ),
            _ => e,
        })?;
        let manifest = checkpoint::manifest(&ckpt)?;
        // `extended_from_fracture_volumes`: the key's name before it said that the end can
        // move down too (folders written before).
        let mut previous_ends: Vec<f64> = summary
            .get("previous_end_fracture_volumes")
            .or_else(|| summary.get("extended_from_fracture_volumes"))
            .and_then(|v| v.as_array())
            .map(|a| a.iter().filter_map(|v| v.as_f64()).collect())
            .unwrap_or_default();
        let mut end_before = None;
        if let Some(v) = fracture_volumes.filter(|&v| v != end) {
            // The case's own check first (the range, NaN), then the checkpoint's volume.
            let set = crate::case::Override::from_file(
                "time.fracture_volumes",
                toml::Value::Float(v),
                "--fracture-volumes",
                None,
            );
            case = Case::load_with(&case_toml, &[set])?;
            ensure!(
                v > manifest.injected_fracture_volumes,
                "--fracture-volumes {v}: the run in {} is already at {:.4} fracture volumes (its checkpoint); give a larger end volume",
                dir.display(),
                manifest.injected_fracture_volumes
            );
            previous_ends.push(end);
            end_before = Some(end);
        }
        let mut changed_keys = Vec::new();
        if !set.is_empty() {
            let mut all = set.to_vec();
            if let Some(v) = fracture_volumes.filter(|&v| v != end) {
                all.push(crate::case::Override::from_file(
                    "time.fracture_volumes",
                    toml::Value::Float(v),
                    "--fracture-volumes",
                    None,
                ));
            }
            case = Case::load_with(&case_toml, &all)?;
            changed_keys = set.iter().map(|o| o.key.clone()).collect();
        }
        let fluid = FluidBackend::from_name(&manifest.fluid_backend).ok_or_else(|| {
            anyhow::anyhow!(
                "{}: unknown fluid backend {:?}",
                ckpt.display(),
                manifest.fluid_backend
            )
        })?;
        let particles =
            ParticleBackend::from_name(&manifest.particle_backend).ok_or_else(|| {
                anyhow::anyhow!(
                    "{}: unknown particle backend {:?}",
                    ckpt.display(),
                    manifest.particle_backend
                )
            })?;
        Ok(RunSpec {
            case_file: summary["case_file"]
                .as_str()
                .map_or_else(|| case_toml.clone(), PathBuf::from),
            case,
            out: dir.to_path_buf(),
            fluid,
            particles,
            overwrite: false,
            threads: None,
            resume: true,
            previous_ends,
            end_before,
            case_before: (end_before.is_some() || !changed_keys.is_empty()).then_some(case_before),
            changed_keys,
        })
    }
}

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

/// How the loop starts: fresh (after the single-phase start-up) or from a checkpoint.
struct Start {
    coupler: Coupler,
    output: Output,
    monitor: SealingMonitor,
    steps: u64,
    checkpointer: checkpoint::Checkpointer,
    /// The last step is coupled but not yet sampled or written (a final checkpoint's).
    pending: bool,
}

/// The version and, when built from a checkout, the commit (a run resumed by another build
/// says so in its run.log: each part of the run names the build that ran it).
fn version() -> String {
    match option_env!("FRACSEAL_GIT_COMMIT") {
        Some(c) => {
            let (hash, dirty) = c.split_once('-').map_or((c, ""), |(h, _)| (h, "-dirty"));
            let short = &hash[..hash.len().min(12)];
            format!("{} (commit {short}{dirty})", env!("CARGO_PKG_VERSION"))
        }
        None => env!("CARGO_PKG_VERSION").to_string(),
    }
}

fn run_on_current_pool(
    spec: &RunSpec,
    stop: &StopToken,
    observers: &mut [&mut dyn Observer],
) -> Result<RunOutcome> {
    let case = &spec.case;
    let derived = case.derived();
    let mut info = json!({
        "fluid_backend": spec.fluid.name(),
        "particle_backend": spec.particles.name(),
        "fracseal_version": env!("CARGO_PKG_VERSION"),
        "case_file": spec.case_file,
        "case_hash": case_hash(case),
        "dem_step_s": derived.dem_step_s,
        "dem_steps_per_coupling": derived.dem_steps_per_coupling,
        "cfd_step_s": case.time.cfd_step,
        "threads": rayon::current_num_threads(),
        "pid": std::process::id(),
        "host": results::host_name(),
        "started_utc": results::utc_now(),
        "git_commit": option_env!("FRACSEAL_GIT_COMMIT"),
    });
    let start = if spec.resume {
        resume_start(spec, &mut info)?
    } else {
        match fresh_start(spec, stop, info)? {
            Ok(start) => start,
            Err(outcome) => return Ok(outcome),
        }
    };
    let Start {
        mut coupler,
        mut output,
        monitor,
        steps,
        mut checkpointer,
        pending,
    } = start;
    let (steps, failure, monitor) = time_loop(
        &mut coupler,
        case,
        stop,
        &mut output,
        observers,
        (monitor, steps, pending),
        &mut checkpointer,
    );
    for o in observers.iter_mut() {
        o.finish();
    }
    let wall = checkpointer.wall_time_s();
    let rec = *coupler.last_record();
    // A signal during the last step stops nothing: the run is complete.
    let stopped = stop.is_stopped() && !coupler.finished();
    let status = match (&failure, stopped) {
        (Some(e), _) => Status::Partial(format!("failed: {e:#}")),
        (None, true) => Status::Partial(stop.reason()),
        (None, false) => Status::Complete,
    };
    // A stopped run leaves a checkpoint to resume from; a failed one keeps its last; a
    // complete one its final checkpoint (written in the loop).
    let mut checkpoint_note = None;
    if failure.is_none() && stopped && checkpointer.enabled {
        match checkpointer.write(&mut coupler, steps, &monitor, &mut output, false) {
            Ok(()) => {
                checkpoint_note = Some(format!(
                    "checkpoint at coupling step {steps}; continue with `fracseal run --resume {}`",
                    results::shell_quote(&spec.out)
                ))
            }
            Err(e) => output
                .folder
                .log(&format!("warning: no checkpoint on stopping: {e:#}"))?,
        }
    }
    let mut extra = json!({
        "fluid_version": coupler.fluid().version(),
        "particle_version": coupler.particle_solver().external().and_then(|e| e.version),
        "fluid_exchange": coupler.fluid().exchange_timing().map(|t| t.to_json()),
        "particle_exchange": coupler.particle_solver().external().map(|e| e.exchange.to_json()),
        "wall_time_s": wall,
        "coupling_steps": steps,
        "simulated_time_s": rec.time,
        "injected_fracture_volumes": rec.injected_volumes,
        "particles_created": rec.created,
        "particles_queued": rec.queued,
        "particles_removed": rec.removed,
        "particles_at_end": rec.particles,
        "wall_time_per_step_s": wall / steps.max(1) as f64,
    });
    if !checkpointer.resumed_at_steps.is_empty() {
        extra["resumed_at_steps"] = json!(checkpointer.resumed_at_steps);
    }
    let sleep = coupler
        .particle_solver()
        .diagnostics()
        .and_then(|d| d.sleep_counts());
    extra["sleep"] = json!(sleep.is_some());
    if let Some((_, c)) = sleep {
        let share = |k: u64| k as f64 / c.particle_steps.max(1) as f64;
        extra["particle_steps_asleep_fraction"] = json!(share(c.asleep_steps));
        extra["particle_rows_skipped_fraction"] = json!(share(c.skipped_rows));
    }
    if rec.queued > 0 {
        let w = format!(
            "warning: {} particles were still queued for room in the inlet channel at the end (particles_queued): the injected concentration fell short",
            rec.queued
        );
        eprintln!("{w}");
        output.folder.log(&w)?;
    }
    if let Some(note) = &checkpoint_note {
        extra["resume"] = json!(note);
    }
    let dir = output.folder.dir().to_path_buf();
    // The end is logged once the summary says it: a folder whose summary could not be
    // written (a full disk) ends partial, and run.log says that instead.
    let finished = output.folder.finish(
        status.clone(),
        &case.sealing,
        Some(checkpointer.single_phase_dp),
        extra,
        case,
    );
    if let Some(e) = failure {
        return Err(e).context(format!(
            "the run stopped; the results in {} are partial",
            spec.out.display()
        ));
    }
    let summary = finished.with_context(|| {
        format!(
            "the run ended, but its results could not be written; {} is marked partial where the disk allowed",
            spec.out.display()
        )
    })?;
    let mut end = vec![match &status {
        Status::Complete => format!("complete after {steps} coupling steps, {wall:.1} s"),
        Status::Partial(r) => format!("partial after {steps} coupling steps, {wall:.1} s: {r}"),
    }];
    end.extend(checkpoint_note);
    for line in end {
        if let Err(e) = results::log_line(&dir, &line) {
            eprintln!("warning: {e:#}");
        }
    }
    Ok(RunOutcome { status, summary })
}

/// A new run: the results folder, the backends, the single-phase start-up. `Err(outcome)`:
/// stopped by a signal during the start-up (the folder says partial).
fn fresh_start(
    spec: &RunSpec,
    stop: &StopToken,
    info: Value,
) -> Result<std::result::Result<Start, RunOutcome>> {
    let case = &spec.case;
    let results =
        ResultsFolder::create(&spec.out, case, Some(&spec.case_file), spec.overwrite, info)?;
    results.log(&format!(
        "fracseal {} run of {} ({} fluid, {} particles, {})",
        version(),
        spec.case_file.display(),
        spec.fluid.name(),
        spec.particles.name(),
        threads_phrase()
    ))?;
    for w in &case.derived().warnings {
        results.log(&format!("warning: `{}`: {}", w.key, w.message))?;
    }
    if spec.fluid == FluidBackend::Openfoam {
        results.log("OpenFOAM's case and logs: openfoam/ (log.fracsealFoam)")?;
    }
    if spec.particles == ParticleBackend::Liggghts {
        results.log("LIGGGHTS's inputs and log: liggghts/ (log.liggghts)")?;
        if case.particles.sleep {
            let w = "warning: `particles.sleep`: LIGGGHTS does not sleep; this run computes every particle (its summary says sleep: false)";
            eprintln!("{w}");
            results.log(w)?;
        }
    }
    let started = Instant::now();
    // The external backends write their cases inside the results folder.
    let backends = Backends::new(spec.fluid, spec.particles, &spec.out);
    let source = spec.case_file.display().to_string();
    let begun = backends.coupler(case, &source).and_then(|mut c| {
        let dp = c
            .initialise_fluid_until(START_UP_STEPS, START_UP_TOLERANCE, &|| stop.is_stopped())
            .context("starting the single-phase flow")?;
        Ok((c, dp))
    });
    let (coupler, single_phase_dp) = match begun {
        Ok(b) => b,
        Err(e) => {
            let reason = if stop.is_stopped() {
                format!("{} during the start-up", stop.reason())
            } else {
                format!("failed to start: {e:#}")
            };
            results.log(&format!("partial: {reason}"))?;
            results.finish(
                Status::Partial(reason.clone()),
                &case.sealing,
                None,
                json!({}),
                case,
            )?;
            if stop.is_stopped() {
                let summary = read_summary(&spec.out)?;
                return Ok(Err(RunOutcome {
                    status: Status::Partial(reason),
                    summary,
                }));
            }
            return Err(e).context(format!(
                "the run could not start; {} is marked partial",
                spec.out.display()
            ));
        }
    };
    results.log(&format!(
        "single-phase pressure difference {single_phase_dp:.6e} Pa; coupling starts"
    ))?;
    let mut checkpointer = checkpointer_for(spec, &coupler);
    if !checkpointer.enabled {
        results.log("checkpoints: these backends do not write them; this run cannot be resumed")?;
    }
    (checkpointer.single_phase_dp, checkpointer.started) = (single_phase_dp, started);
    let mut output = Output::new(results, case);
    output.initial_snapshot(&coupler.state())?;
    Ok(Ok(Start {
        coupler,
        output,
        monitor: new_monitor(case),
        steps: 0,
        checkpointer,
        pending: false,
    }))
}

/// A run that goes on from its folder's checkpoint. The checkpoint is read and the coupler
/// restored before the folder is touched, so a refused resume changes nothing.
fn resume_start(spec: &RunSpec, info: &mut Value) -> Result<Start> {
    let dir = &spec.out;
    // One writer: before anything reads the checkpoint (a second resume at once is refused
    // here, with the first named) or a backend writes its case into the folder.
    let lock = crate::io::lock::FolderLock::acquire(dir)?;
    let ckpt = checkpoint::find(dir)?;
    let manifest = checkpoint::manifest(&ckpt)?;
    // The checkpoint is of the folder's case as it stands, with its own end volume where
    // this resume changes it.
    let folder_case = spec
        .case_before
        .clone()
        .unwrap_or_else(|| spec.case.clone());
    let hash = case_hash(&folder_case);
    ensure!(
        manifest.case_hash == hash,
        "the checkpoint in {} is of case {} but {}/case.toml is now case {hash}: the case was changed since; restore it or start a new run",
        dir.display(),
        manifest.case_hash,
        dir.display()
    );
    ensure!(
        (
            manifest.fluid_backend.as_str(),
            manifest.particle_backend.as_str()
        ) == (spec.fluid.name(), spec.particles.name()),
        "the checkpoint in {} is of a run with --fluid {} --particles {}; resume it with those",
        dir.display(),
        manifest.fluid_backend,
        manifest.particle_backend
    );
    let state = checkpoint::loop_state(&ckpt)?;
    let backends = Backends::new(spec.fluid, spec.particles, dir);
    let source = spec.case_file.display().to_string();
    let mut coupler = backends.coupler(&spec.case, &source)?;
    ensure!(
        coupler.checkpoints(),
        "the {} and {} backends cannot resume from checkpoints",
        spec.fluid.name(),
        spec.particles.name()
    );
    coupler
        .load_checkpoint(&ckpt)
        .with_context(|| format!("restoring the run from {}", ckpt.display()))?;
    let mut resumed = state.resumed_at_steps.clone();
    resumed.push(state.steps);
    info["resumed_at_steps"] = json!(resumed);
    if !spec.previous_ends.is_empty() {
        info["previous_end_fracture_volumes"] = json!(spec.previous_ends);
    }
    if !spec.changed_keys.is_empty() {
        let mut changes = read_summary(dir)
            .ok()
            .and_then(|s| s["changed_on_resume"].as_array().cloned())
            .unwrap_or_default();
        for key in &spec.changed_keys {
            let value = |c: &Case| {
                let t: toml::Value = toml::from_str(&c.to_toml()).expect("a case reads back");
                key.split('.')
                    .try_fold(&t, |v, k| v.get(k))
                    .map_or_else(String::new, |v| v.to_string())
            };
            changes.push(json!({
                "coupling_step": state.steps,
                "key": key,
                "from": value(&folder_case),
                "to": value(&spec.case),
            }));
        }
        info["changed_on_resume"] = json!(changes);
    }
    if spec.case_before.is_some() {
        // Nothing was refused: from here on the folder is of the changed case.
        crate::io::write_atomic(&dir.join("case.toml"), spec.case.to_toml().as_bytes())?;
    }
    let checkpoint::LoopState {
        steps,
        monitor,
        output,
        single_phase_dp,
        wall_time_s,
        ..
    } = state;
    let output::OutputState {
        folder,
        immobile,
        next_view,
    } = output;
    let results = ResultsFolder::reopen(dir, info.clone(), folder, lock)?;
    results.log(&format!(
        "fracseal {} resumed the run from its checkpoint at coupling step {steps} (t = {:.6e} s, {:.4} fracture volumes; {} fluid, {} particles, {})",
        version(),
        manifest.time_s,
        manifest.injected_fracture_volumes,
        spec.fluid.name(),
        spec.particles.name(),
        threads_phrase()
    ))?;
    if let Some(end) = spec.end_before {
        results.log(&format!(
            "the end volume is now {} fracture volumes (was {end}; case.toml changed with it)",
            spec.case.time.fracture_volumes
        ))?;
    }
    for key in &spec.changed_keys {
        results.log(&format!(
            "`{key}` changed on this resume (case.toml changed with it; summary: changed_on_resume)"
        ))?;
    }
    let mut output = Output::resume(results, &spec.case, immobile, next_view);
    if spec.end_before.is_some() {
        output.respace_side_views(manifest.injected_fracture_volumes);
    }
    let mut checkpointer = checkpointer_for(spec, &coupler);
    checkpointer.single_phase_dp = single_phase_dp;
    checkpointer.wall_before = wall_time_s;
    checkpointer.resumed_at_steps = resumed;
    Ok(Start {
        coupler,
        output,
        monitor,
        steps,
        checkpointer,
        pending: manifest.final_step,
    })
}

fn checkpointer_for(spec: &RunSpec, coupler: &Coupler) -> checkpoint::Checkpointer {
    checkpoint::Checkpointer::new(
        &spec.out,
        spec.case.output.checkpoint_interval,
        case_hash(&spec.case),
        (spec.fluid.name(), spec.particles.name()),
        coupler.checkpoints(),
    )
}

fn new_monitor(case: &Case) -> SealingMonitor {
    SealingMonitor::new(
        case.sealing,
        &case.fracture,
        case.inlet.velocity,
        case.particles.diameter,
    )
}

/// Step the coupler to the end of the case (or until `stop` or an error), sampling the seal
/// every `output.sample_interval` and writing a checkpoint when one is due. Starts from the
/// monitor and step count of `from`, and with its flag first samples and writes the step the
/// coupler already made (a final checkpoint's). Returns the steps done, the error that ended
/// it if one did, and the monitor.
///
/// The last step is checkpointed after its coupling and before its sample and outputs (the
/// final checkpoint): whatever happens only because it is last (a sample off the interval,
/// the closing window means, a snapshot, a side view) then stays out of a run that is later
/// given a larger end volume, which therefore equals one given it from the start.
fn time_loop(
    coupler: &mut Coupler,
    case: &Case,
    stop: &StopToken,
    output: &mut Output,
    observers: &mut [&mut dyn Observer],
    from: (SealingMonitor, u64, bool),
    checkpointer: &mut checkpoint::Checkpointer,
) -> (u64, Option<anyhow::Error>, SealingMonitor) {
    let (mut monitor, mut steps, mut pending) = from;
    // The tests' fault hook for a bug: a panic at this coupling step.
    let panic_at: Option<u64> = std::env::var(FAULT_PANIC_AT_STEP)
        .ok()
        .and_then(|v| v.parse().ok());
    let sample_every = (case.output.sample_interval / case.time.cfd_step)
        .round()
        .max(1.0) as u64;
    let mut go = || -> Result<()> {
        while pending || (!coupler.finished() && !stop.is_stopped()) {
            let record = if std::mem::take(&mut pending) {
                *coupler.last_record()
            } else {
                let record = coupler.step()?;
                steps += 1;
                record
            };
            assert!(
                panic_at != Some(steps),
                "the fault hook {FAULT_PANIC_AT_STEP} at coupling step {steps}"
            );
            let last = coupler.finished();
            if last && checkpointer.enabled {
                if let Err(e) = checkpointer.write(coupler, steps, &monitor, output, true) {
                    // The run completes; it only cannot be given a larger end volume.
                    let w = format!("warning: writing the final checkpoint: {e:#}");
                    eprintln!("{w}");
                    output.folder.log(&w)?;
                }
            }
            // Means over the steps since the last row: the instantaneous pressure carries the
            // fluid's inertial answer to each step's change of void fraction.
            let sampled = steps % sample_every == 0 || last;
            let means = sampled.then(|| coupler.take_window_means());
            let step = Step {
                steps,
                record: &record,
                state: coupler.state(),
                last,
            };
            if let Some(means) = means {
                let seal = monitor.sample(record.time, &step.state.particles);
                let mut row = Row {
                    time_s: record.time,
                    injected_fracture_volumes: record.injected_volumes,
                    pressure_difference_pa: means.pressure_difference,
                    inlet_flow_m3_s: means.inlet_flow,
                    outlet_flow_m3_s: means.outlet_flow,
                    cumulative_loss_m3: record.cumulative_loss,
                    particles_in_fracture: record.particles_in_fracture,
                    particles_asleep: step
                        .state
                        .solver
                        .diagnostics()
                        .and_then(|d| d.sleep_counts())
                        .map(|c| c.0),
                    // The seal columns: all of them from the monitor's sample.
                    ..Row::default()
                };
                row.set_seal(&seal);
                let sample = Sample {
                    step: &step,
                    row: &row,
                    immobile: monitor.immobile(),
                };
                output.sample(&sample)?;
                for o in observers.iter_mut() {
                    o.sample(&sample)?;
                }
            }
            output.step(&step)?;
            for o in observers.iter_mut() {
                o.step(&step)?;
            }
            if !last && checkpointer.due() {
                if let Err(e) = checkpointer.write(coupler, steps, &monitor, output, false) {
                    // The run goes on; only its resume point is older.
                    let w = format!("warning: writing the checkpoint at step {steps}: {e:#}");
                    eprintln!("{w}");
                    output.folder.log(&w)?;
                }
            }
        }
        Ok(())
    };
    let failure = go().err();
    (steps, failure, monitor)
}

fn read_summary(dir: &Path) -> Result<Value> {
    let path = dir.join("summary.json");
    let text = std::fs::read(&path).with_context(|| format!("reading {}", path.display()))?;
    serde_json::from_slice(&text).with_context(|| format!("reading {}", path.display()))
}

/// "1 thread" or "N threads": the pool the run's log names.
fn threads_phrase() -> String {
    match rayon::current_num_threads() {
        1 => "1 thread".to_string(),
        n => format!("{n} threads"),
    }
}
