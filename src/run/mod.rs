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
use anyhow::{bail, Context, Result};
use output::Output;
use serde_json::{json, Value};
use std::path::{Path, PathBuf};
use std::time::Instant;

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
}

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

/// A short, stable fingerprint of the resolved case (FNV-1a 64 of its TOML).
pub fn case_hash(case: &Case) -> String {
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
    match spec.threads {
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
    }
}

fn run_on_current_pool(
    spec: &RunSpec,
    stop: &StopToken,
    observers: &mut [&mut dyn Observer],
) -> Result<RunOutcome> {
    let case = &spec.case;
    let derived = case.derived();
    let info = json!({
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
    let results =
        ResultsFolder::create(&spec.out, case, Some(&spec.case_file), spec.overwrite, info)?;
    let started = Instant::now();
    results.log(&format!(
        "fracseal {} run of {} ({} fluid, {} particles, {} threads)",
        env!("CARGO_PKG_VERSION"),
        spec.case_file.display(),
        spec.fluid.name(),
        spec.particles.name(),
        rayon::current_num_threads()
    ))?;
    for w in &derived.warnings {
        results.log(&format!("warning: `{}`: {}", w.key, w.message))?;
    }
    if spec.fluid == FluidBackend::Openfoam {
        results.log("OpenFOAM's case and logs: openfoam/ (log.fracsealFoam)")?;
    }
    if spec.particles == ParticleBackend::Liggghts {
        results.log("LIGGGHTS's inputs and log: liggghts/ (log.liggghts)")?;
    }
    // The external backends write their cases inside the results folder.
    let backends = Backends::new(spec.fluid, spec.particles, &spec.out);
    let source = spec.case_file.display().to_string();
    let start = backends.coupler(case, &source).and_then(|mut c| {
        let dp = c
            .initialise_fluid_until(START_UP_STEPS, START_UP_TOLERANCE, &|| stop.is_stopped())
            .context("starting the single-phase flow")?;
        Ok((c, dp))
    });
    let (mut coupler, single_phase_dp) = match start {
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
                return Ok(RunOutcome {
                    status: Status::Partial(reason),
                    summary,
                });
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
    let mut output = Output::new(results, case);
    let (steps, failure) = time_loop(&mut coupler, case, stop, &mut output, observers);
    for o in observers.iter_mut() {
        o.finish();
    }
    let wall = started.elapsed().as_secs_f64();
    let rec = *coupler.last_record();
    let status = match (&failure, stop.is_stopped()) {
        (Some(e), _) => Status::Partial(format!("failed: {e:#}")),
        (None, true) => Status::Partial(stop.reason()),
        (None, false) => Status::Complete,
    };
    let extra = json!({
        "fluid_version": coupler.fluid().version(),
        "particle_version": coupler.particle_solver().version(),
        "fluid_exchange": coupler.fluid().exchange_timing().map(|t| t.to_json()),
        "particle_exchange": coupler.particle_solver().exchange_timing().map(|t| t.to_json()),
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
    if rec.queued > 0 {
        let w = format!(
            "warning: {} particles were still queued for room in the inlet channel at the end (particles_queued): the injected concentration fell short",
            rec.queued
        );
        eprintln!("{w}");
        output.folder.log(&w)?;
    }
    output.folder.log(&match &status {
        Status::Complete => format!("complete after {steps} coupling steps, {wall:.1} s"),
        Status::Partial(r) => format!("partial after {steps} coupling steps, {wall:.1} s: {r}"),
    })?;
    let summary = output.folder.finish(
        status.clone(),
        &case.sealing,
        Some(single_phase_dp),
        extra,
        case,
    )?;
    if let Some(e) = failure {
        return Err(e).context(format!(
            "the run stopped; the results in {} are partial",
            spec.out.display()
        ));
    }
    Ok(RunOutcome { status, summary })
}

/// Step the coupler to the end of the case (or until `stop` or an error), sampling the seal
/// every `output.sample_interval`. Returns the steps taken and the error that ended it, if
/// one did.
fn time_loop(
    coupler: &mut Coupler,
    case: &Case,
    stop: &StopToken,
    output: &mut Output,
    observers: &mut [&mut dyn Observer],
) -> (u64, Option<anyhow::Error>) {
    let mut monitor = SealingMonitor::new(
        case.sealing,
        &case.fracture,
        case.inlet.velocity,
        case.particles.diameter,
    );
    let sample_every = (case.output.sample_interval / case.time.cfd_step)
        .round()
        .max(1.0) as u64;
    let mut steps = 0u64;
    if let Err(e) = output.initial_snapshot(&coupler.state()) {
        return (0, Some(e));
    }
    let mut go = || -> Result<()> {
        while !coupler.finished() && !stop.is_stopped() {
            let record = coupler.step()?;
            steps += 1;
            let last = coupler.finished();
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
        }
        Ok(())
    };
    let failure = go().err();
    (steps, failure)
}

fn read_summary(dir: &Path) -> Result<Value> {
    let path = dir.join("summary.json");
    let text = std::fs::read(&path).with_context(|| format!("reading {}", path.display()))?;
    serde_json::from_slice(&text).with_context(|| format!("reading {}", path.display()))
}
