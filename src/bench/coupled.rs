//! The coupled native run's cost (`fracseal bench run`): a dense, wall-touching bed packed
//! into the baseline wedge with the flow through it, or a run's checkpoint, timed on a 1-thread
//! pool and on an all-thread pool from the same start ([`crate::run::bench::measure`]), with
//! sleeping off and on where asked; the cost model `check` estimates with, saved.
//!
//! With [`CoupledSpec::liggghts`], LIGGGHTS's loop is then timed on the same state: the same
//! coupler with the native fluid and LIGGGHTS particles, started from the same fluid and
//! coupler state and the same particles (positions, velocities, radii, ids; spins and contact
//! histories are not carried over), in the case's walls at the same DEM step, with the
//! per-particle coupling forces the coupler computes at every step, as in a coupled run. The
//! ratio compares LIGGGHTS's own loop time (its `Loop time`, which includes applying the
//! coupling forces) with the native DEM sub-steps on one thread, per particle-step.

use crate::case::{Case, Override};
use crate::particles::liggghts::bench::as_new_particles;
use crate::particles::NewParticle;
use crate::run::bench::{self, BedStart, Figures};
use crate::run::cost::CostModel;
use crate::run::{Backends, FluidBackend, ParticleBackend};
use anyhow::{Context, Result};
use serde::Serialize;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// What [`coupled`] measures.
#[derive(Debug, Clone)]
pub struct CoupledSpec {
    /// Spheres packed into the wedge (without `from`).
    pub count: usize,
    /// Coupling steps timed per thread count (after one untimed step).
    pub steps: usize,
    /// Seed of the packing's jitter.
    pub seed: u64,
    /// Start from the checkpoint of the run in this results folder (its case and state)
    /// instead of a packed bed.
    pub from: Option<PathBuf>,
    /// Keys set on the bench case (the baseline case without injection), without `from`.
    pub set: Vec<Override>,
    /// Also time the state with resting particles asleep.
    pub sleep_compare: bool,
    /// Also time LIGGGHTS's loop on the same state.
    pub liggghts: bool,
}

impl CoupledSpec {
    /// Where the measurement starts: `from`'s checkpoint or the packed bed.
    fn bed_start(&self) -> BedStart {
        match &self.from {
            Some(dir) => BedStart::Checkpoint(dir.clone()),
            None => BedStart::Packed {
                count: self.count,
                seed: self.seed,
            },
        }
    }
}

/// LIGGGHTS's loop on the benchmark's state (module docs).
#[derive(Debug, Serialize)]
pub struct LiggghtsFigures {
    pub version: Option<String>,
    pub particles: usize,
    pub seconds: f64,
    pub wall_per_coupling_step_s: f64,
    /// LIGGGHTS's own loop time over the timed steps.
    pub loop_seconds: f64,
    pub loop_particle_steps_per_second: f64,
    pub exchange_seconds: f64,
    pub exchange_over_loop: f64,
    /// Native DEM sub-steps per particle-step on 1 thread over LIGGGHTS's loop's.
    pub native_over_liggghts_loop: f64,
    /// The whole coupled step, native pair on 1 thread against native fluid + LIGGGHTS.
    pub native_over_liggghts_coupled_step: f64,
}

/// The figures of [`coupled`].
#[derive(Debug, Serialize)]
pub struct CoupledReport {
    /// On 1 thread, then on all (where there are several).
    pub runs: Vec<Figures>,
    /// With [`CoupledSpec::sleep_compare`]: the same runs with resting particles asleep.
    pub asleep: Vec<Figures>,
    pub liggghts: Option<LiggghtsFigures>,
    /// Where the cost model was saved, or why not.
    #[serde(skip)]
    pub cost_model_saved: Result<PathBuf, String>,
}

/// Measure (module docs) and save the cost model.
pub fn coupled(spec: &CoupledSpec) -> Result<CoupledReport> {
    anyhow::ensure!(
        spec.count > 0 && spec.steps > 0,
        "--count and --steps must be at least 1"
    );
    let mut case = bench_case(spec)?;
    let cpus = super::logical_cpus();
    if spec.sleep_compare {
        case.particles.sleep = false;
    }
    let from = spec.bed_start();
    let mut runs = vec![bench::measure(&case, &from, spec.steps, 1)?];
    if cpus > 1 {
        runs.push(bench::measure(&case, &from, spec.steps, cpus)?);
    }
    let mut asleep = Vec::new();
    if spec.sleep_compare {
        let mut on = case.clone();
        on.particles.sleep = true;
        asleep.push(bench::measure(&on, &from, spec.steps, 1)?);
        if cpus > 1 {
            asleep.push(bench::measure(&on, &from, spec.steps, cpus)?);
        }
    }
    // The cost model `check` uses (a sealed bed or a run's state: the costly end).
    let model: CostModel = bench::cost_model(
        &runs,
        &asleep,
        match &spec.from {
            Some(dir) => format!("the checkpoint of {}", dir.display()),
            None => format!(
                "a packed bed of {} spheres in the baseline wedge",
                spec.count
            ),
        },
    );
    let cost_model_saved = model.save().map_err(|e| format!("{e:#}"));
    let liggghts = match spec.liggghts {
        false => None,
        true => Some(
            measure_liggghts(&case, spec, &runs[0]).context("timing LIGGGHTS on the same state")?,
        ),
    };
    Ok(CoupledReport {
        runs,
        asleep,
        liggghts,
        cost_model_saved,
    })
}

/// The case timed: the checkpoint's (with a warning where it changed since), or the baseline
/// without injection and with `spec.set`.
fn bench_case(spec: &CoupledSpec) -> Result<Case> {
    let Some(dir) = &spec.from else {
        return Ok(Case::from_toml_with(
            "[injection]\nconcentration = 0.0\n",
            "bench run",
            &spec.set,
        )?);
    };
    for o in &spec.set {
        anyhow::ensure!(
            crate::run::RESUME_KEYS.contains(&o.key.as_str()),
            "{}: bench run --from times the run's own case; --set may change only the keys a resume may: {}",
            o.reference(),
            crate::run::RESUME_KEYS.join(", ")
        );
    }
    let case = Case::load(&dir.join("case.toml"))?;
    let ckpt = crate::run::checkpoint::find(dir)?;
    let m = crate::run::checkpoint::manifest(&ckpt)?;
    m.ensure_native_pair(&ckpt, "bench run times the native pair")?;
    // A benchmark changes nothing in the folder: a case that hashes differently (edited
    // since, or written by another fracseal version with other keys) is timed as it is now,
    // with a warning; a state that does not fit it (another mesh) is an error when the
    // checkpoint is restored.
    if m.case_hash != crate::run::case_hash(&case) {
        eprintln!(
            "warning: {}/case.toml is not the case of its checkpoint (case hash {} against {}): edited since, or written by another fracseal version; timing the checkpoint's state with the case as it is now",
            dir.display(),
            crate::run::case_hash(&case),
            m.case_hash
        );
    }
    eprintln!(
        "from {}: coupling step {}, {:.3} fracture volumes injected",
        ckpt.display(),
        m.coupling_steps,
        m.injected_fracture_volumes
    );
    if spec.set.is_empty() {
        return Ok(case);
    }
    Ok(Case::load_with(&dir.join("case.toml"), &spec.set)?)
}

fn measure_liggghts(case: &Case, spec: &CoupledSpec, native: &Figures) -> Result<LiggghtsFigures> {
    // The same particles the native measurement started from.
    let particles = match &spec.from {
        Some(dir) => {
            let mut c = Backends::native().coupler(case, "fracseal bench run")?;
            let ckpt = crate::run::checkpoint::find(dir)?;
            c.load_checkpoint(&ckpt)
                .with_context(|| format!("restoring {}", ckpt.display()))?;
            as_new_particles(&c.state().particles)
        }
        None => bench::packed_bed(case, spec.count, spec.seed)?,
    };
    let dir = std::env::temp_dir().join(format!(
        "fracseal-bench-run-liggghts-{}",
        std::process::id()
    ));
    let result = time_liggghts_steps(case, spec, native, &particles, &dir);
    let _ = std::fs::remove_dir_all(&dir);
    result
}

fn time_liggghts_steps(
    case: &Case,
    spec: &CoupledSpec,
    native: &Figures,
    particles: &[NewParticle],
    dir: &Path,
) -> Result<LiggghtsFigures> {
    let backends = Backends::new(FluidBackend::Native, ParticleBackend::Liggghts, dir);
    let mut c = backends.coupler(case, "fracseal bench run")?;
    match &spec.from {
        Some(_) => bench::start(&mut c, case, &spec.bed_start(), Some(particles))?,
        None => bench::start(&mut c, case, &spec.bed_start(), None)?,
    }
    eprintln!(
        "timing LIGGGHTS on the same {} particles, {} coupling steps, in {} ...",
        particles.len(),
        spec.steps,
        dir.display()
    );
    c.step()?; // creates the particles in LIGGGHTS and sets its run up
    let t0 = c
        .particle_solver()
        .external()
        .map(|e| e.exchange)
        .context("the LIGGGHTS backend reports no exchange timing")?;
    let n0 = c.state().particles.len();
    let start = Instant::now();
    for _ in 0..spec.steps {
        c.step()?;
    }
    let seconds = start.elapsed().as_secs_f64();
    let t1 = c
        .particle_solver()
        .external()
        .map(|e| e.exchange)
        .unwrap_or_default();
    let n1 = c.state().particles.len();
    anyhow::ensure!(
        n1 + 100 >= n0,
        "LIGGGHTS lost {} of the {n0} particles during the benchmark",
        n0 - n1
    );
    let steps_per = c.derived().dem_steps_per_coupling;
    let particle_steps = 0.5 * (n0 + n1) as f64 * (steps_per * spec.steps) as f64;
    let timed = t1 - t0;
    let (loop_seconds, exchange_seconds) = (timed.solver_s, timed.exchange_s());
    let native_dem_s = native
        .phases
        .iter()
        .find(|(name, _)| name == "DEM sub-steps")
        .map_or(0.0, |(_, share)| share * native.seconds);
    let native_particle_steps =
        (native.particles * native.dem_steps_per_coupling_step * spec.steps) as f64;
    Ok(LiggghtsFigures {
        version: c.particle_solver().external().and_then(|e| e.version),
        particles: n1,
        seconds,
        wall_per_coupling_step_s: seconds / spec.steps as f64,
        loop_seconds,
        loop_particle_steps_per_second: particle_steps / loop_seconds,
        exchange_seconds,
        exchange_over_loop: exchange_seconds / loop_seconds,
        native_over_liggghts_loop: (loop_seconds / particle_steps)
            / (native_dem_s / native_particle_steps),
        native_over_liggghts_coupled_step: (seconds / particle_steps)
            / (native.seconds / native_particle_steps),
    })
}
