//! The coupled native run's cost on a state, measured (the library half of `fracseal bench
//! run`, which prints it, and of `fracseal check`, which measures a short one itself where no
//! saved cost model exists): a dense, wall-touching bed packed into the case's wedge with the
//! single-phase flow through it, or a run's checkpoint; a few coupling steps timed on a pool of
//! the given threads, split into the coupler's phases and the DEM's own.

use super::cost::CostModel;
use super::Backends;
use crate::analysis::sealing::SealingMonitor;
use crate::case::Case;
use crate::coupling::Coupler;
use crate::particles::packing::wedge_packing;
use crate::particles::NewParticle;
use anyhow::{Context, Result};
use serde::Serialize;
use std::path::PathBuf;
use std::time::Instant;

/// What a measurement starts from.
#[derive(Debug, Clone)]
pub enum BedStart {
    /// The checkpoint of the run in this results folder (its particles with their contact
    /// histories, its fluid; the injection going on as in the run).
    Checkpoint(PathBuf),
    /// `count` spheres packed from the bottom of the case's wedge (jitter from `seed`),
    /// the flow settled through them held in place.
    Packed { count: usize, seed: u64 },
}

/// One measurement's figures.
#[derive(Debug, Clone, Serialize)]
pub struct Figures {
    pub threads: usize,
    /// Whether resting particles slept, and the share of particles asleep at the end.
    pub sleep: bool,
    pub asleep_share: f64,
    pub particles: usize,
    pub dem_steps_per_coupling_step: usize,
    pub seconds: f64,
    pub wall_per_coupling_step_s: f64,
    pub particle_steps_per_second: f64,
    pub contacts_per_particle: f64,
    pub wall_contacts_per_particle: f64,
    /// (phase, share of the timed wall time).
    pub phases: Vec<(String, f64)>,
    /// The cost model's two figures: the per-particle phases (forces, DEM, insertion) per
    /// particle-step, and the per-cell ones (cell fields, fluid) per cell and coupling step.
    pub seconds_per_particle_step: f64,
    pub seconds_per_cell_step: f64,
}

/// Time `steps` coupling steps of `case` from `start` on a pool of `threads` (after one
/// untimed step that builds the neighbour list; with sleeping, after the hold time too).
pub fn measure(case: &Case, from: &BedStart, steps: usize, threads: usize) -> Result<Figures> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .context("starting the worker threads")?;
    pool.install(|| {
        let mut c = Backends::native().coupler(case, "fracseal bench")?;
        start(&mut c, case, from, None)?;
        let mut monitor = SealingMonitor::new(
            case.sealing,
            &case.fracture,
            crate::case::expected_inlet_velocity(case),
            case.particles.diameter,
        );
        c.step()?; // the first step builds the neighbour list
        if case.particles.sleep {
            // Time to fall asleep (a checkpoint of a run that slept is asleep at once).
            let hold = (case.particles.sleep_time / case.time.cfd_step).ceil() as usize + 20;
            for _ in 0..hold {
                c.step()?;
            }
        }
        let (p0, d0) = (
            c.phase_seconds(),
            c.particle_solver()
                .diagnostics()
                .map(|d| d.phases())
                .unwrap_or_default(),
        );
        let mut sealing_s = 0.0;
        let start = Instant::now();
        for _ in 0..steps {
            c.step()?;
            let t = Instant::now();
            let s = c.state();
            monitor.sample(s.time, &s.particles);
            sealing_s += t.elapsed().as_secs_f64();
        }
        let seconds = start.elapsed().as_secs_f64();
        let (p1, d1) = (
            c.phase_seconds(),
            c.particle_solver()
                .diagnostics()
                .map(|d| d.phases())
                .unwrap_or_default(),
        );
        let n = c.state().particles.len();
        let (pairs, walls) = c
            .particle_solver()
            .diagnostics()
            .map_or((0, 0), |d| d.contact_counts());
        let share = |x: f64| x / seconds;
        let mut phases = vec![
            (
                "void fraction, Ksl, Us".to_string(),
                share(p1.cell_fields_s - p0.cell_fields_s),
            ),
            ("fluid solve".to_string(), share(p1.fluid_s - p0.fluid_s)),
            (
                "particle forces (drag, exchange)".to_string(),
                share(p1.particle_forces_s - p0.particle_forces_s),
            ),
            ("DEM sub-steps".to_string(), share(p1.dem_s - p0.dem_s)),
        ];
        for ((name, b), (_, a)) in d1.iter().zip(&d0) {
            if b - a > 0.0 {
                phases.push((format!("  of which {name}"), share(b - a)));
            }
        }
        phases.push((
            "insertion and removal".into(),
            share(p1.insertion_s - p0.insertion_s),
        ));
        phases.push(("sealing analysis".into(), share(sealing_s)));
        let steps_per = c.derived().dem_steps_per_coupling;
        let particle_s = (p1.particle_forces_s - p0.particle_forces_s)
            + (p1.dem_s - p0.dem_s)
            + (p1.insertion_s - p0.insertion_s);
        let cell_s = (p1.cell_fields_s - p0.cell_fields_s) + (p1.fluid_s - p0.fluid_s);
        let particle_steps = (n * steps_per * steps).max(1) as f64;
        let asleep = c
            .particle_solver()
            .diagnostics()
            .and_then(|d| d.sleep_counts())
            .map_or(0, |c| c.0);
        Ok(Figures {
            sleep: case.particles.sleep,
            asleep_share: asleep as f64 / n.max(1) as f64,
            seconds_per_particle_step: particle_s / particle_steps,
            seconds_per_cell_step: cell_s / (steps as f64 * c.mesh_cells() as f64).max(1.0),
            threads,
            particles: n,
            dem_steps_per_coupling_step: steps_per,
            seconds,
            wall_per_coupling_step_s: seconds / steps as f64,
            particle_steps_per_second: (n * steps_per * steps) as f64 / seconds,
            contacts_per_particle: 2.0 * pairs as f64 / n.max(1) as f64,
            wall_contacts_per_particle: walls as f64 / n.max(1) as f64,
            phases,
        })
    })
}

/// Bring a fresh coupler to the benchmark's start: the run's checkpoint (`--from`) or the
/// packed bed with its single-phase flow. `particles` replaces the checkpoint's particle
/// state with these particles (another particle backend on the same state).
pub fn start(
    c: &mut Coupler,
    case: &Case,
    from: &BedStart,
    particles: Option<&[NewParticle]>,
) -> Result<()> {
    match from {
        BedStart::Checkpoint(dir) => {
            let ckpt = super::checkpoint::find(dir)?;
            match particles {
                None => c.load_checkpoint(&ckpt),
                Some(p) => c.load_checkpoint_with_particles(&ckpt, p),
            }
            .with_context(|| format!("restoring {}", ckpt.display()))?;
        }
        BedStart::Packed { count, seed } => {
            c.insert_particles(&packed_bed(case, *count, *seed)?)?;
            flow_through_held_bed(c)?;
        }
    }
    Ok(())
}

/// Let the fluid find its flow through the packed bed with the particles held in place
/// ([`Coupler::freeze_particles`]), from rest, until the pressure
/// difference changes by less than 1e-4 (relative) over 10 steps.
///
/// The fluid's first step is through the bed (it takes eps^n = eps^(n+1): no volume source).
/// A bed that appears in a flow already settled without it drops the void fraction from 1 to
/// about 0.45 within one CFD step, a volume source of about 0.55 V / dt: with the particles
/// free it blew the whole bed out of the wedge, and held, 100,000 spheres in a wedge three
/// times as tall sent the fluid to 1e11 Pa on the first step and NaN by step 160. (A run's
/// bed grows over thousands of steps instead.)
fn flow_through_held_bed(c: &mut Coupler) -> Result<()> {
    const MAX_STEPS: usize = 5_000;
    c.freeze_particles(true);
    let mut previous = f64::NAN;
    let mut settled = false;
    for n in 1..=MAX_STEPS {
        let dp = c.step()?.pressure_difference;
        if n % 10 == 0 {
            if (dp - previous).abs() <= 1e-4 * dp.abs() {
                settled = true;
                break;
            }
            previous = dp;
        }
    }
    c.freeze_particles(false);
    anyhow::ensure!(
        settled,
        "the flow through the packed bed did not settle within {MAX_STEPS} coupling steps"
    );
    Ok(())
}

/// `count` spheres of the case's particles packed into its wedge.
pub fn packed_bed(case: &Case, count: usize, seed: u64) -> Result<Vec<NewParticle>> {
    wedge_packing(&case.fracture, case.particles.radius(), count, seed).context("packing the bed")
}

/// The cost model of this machine from measurements on 1 and on all threads (and, for
/// sleeping, the same asleep): what `fracseal check` estimates with.
pub fn cost_model(figures: &[Figures], asleep: &[Figures], state: String) -> CostModel {
    CostModel {
        host: super::results::host_name(),
        measured_utc: super::results::utc_now(),
        state,
        seconds_per_particle_step: figures
            .iter()
            .map(|f| (f.threads, f.seconds_per_particle_step))
            .collect(),
        seconds_per_cell_step: figures
            .iter()
            .map(|f| f.seconds_per_cell_step)
            .fold(f64::INFINITY, f64::min),
        // The all-thread pair, as `check` estimates on all threads.
        sleeping: figures
            .last()
            .zip(asleep.last())
            .map(|(off, on)| super::cost::SleepingCost {
                ratio: on.wall_per_coupling_step_s / off.wall_per_coupling_step_s,
                asleep_share: on.asleep_share,
            }),
    }
}

/// The most spheres [`quick_cost_model`] packs: above the native DEM's threshold for
/// threads, so that both thread counts are measured as a run uses them.
pub const QUICK_BED: usize = 2 * crate::particles::native::PARALLEL_MIN;

/// A short measurement (a few seconds) for `fracseal check` where no saved model exists, on
/// the case itself: its wedge, material and DEM step, packed with as many spheres as its full
/// seal holds ([`super::cost::seal_capacity`], at most [`QUICK_BED`]), 3 coupling steps on 1
/// thread and on `threads`. A bed the size the run reaches costs per particle-step what the
/// run's does (a small bed's fixed costs per DEM step weigh more; a bed of the paper's wedge
/// measured for a 10 mm wedge underestimated its run by 2x). Not saved: `fracseal bench run`
/// measures longer and saves its model.
pub fn quick_cost_model(case: &Case, threads: usize) -> Result<CostModel> {
    let mut bed_case = case.clone();
    bed_case.injection.concentration = 0.0;
    let count = (super::cost::seal_capacity(case).round() as usize).clamp(256, QUICK_BED);
    let from = BedStart::Packed { count, seed: 1 };
    let mut figures = vec![measure(&bed_case, &from, 3, 1)?];
    if threads > 1 && count >= crate::particles::native::PARALLEL_MIN {
        figures.push(measure(&bed_case, &from, 3, threads)?);
    }
    Ok(cost_model(
        &figures,
        &[],
        format!("a packed bed of {count} spheres in this case's wedge, measured by `fracseal check` just now"),
    ))
}

/// The cost model `check`, `generate` and `sweep --emit` estimate with: this machine's saved
/// one, else [`quick_cost_model`] of `case` measured now (`who` says so on stderr first: the
/// few seconds are the caller's).
pub fn cost_model_here(case: &Case, threads: usize, who: &str) -> Result<CostModel> {
    if let Some(m) = CostModel::load()? {
        return Ok(m);
    }
    eprintln!(
        "{who}: no saved cost model here (`fracseal bench run` saves one); measuring a bed in this case's wedge for a few seconds ..."
    );
    quick_cost_model(case, threads)
}
