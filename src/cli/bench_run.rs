//! `fracseal bench run`: the coupled native run's cost on a dense, wall-touching bed in the
//! baseline wedge with flow (issue 12, point 1, first form): `--count` spheres packed from the
//! bottom of the wedge (`particles::packing::wedge_packing`), the baseline fluid at its inlet
//! velocity, no injection, for `--steps` coupling steps at the case's automatic DEM step, on a
//! 1-thread pool and on an all-thread pool, from the same start. It prints particle-steps per
//! second, wall time per coupling step, contacts and wall contacts per particle, and the share
//! of each phase (the coupler's five phases, the DEM's own, the sealing analysis).
//!
//! `--from DIR` starts instead from the checkpoint of a run (a results folder, native pair):
//! its case, its particles with their contact histories, its fluid, with the injection going
//! on as in the run: the cost of the state a sealing run really reached.

use anyhow::{Context, Result};
use fracseal::analysis::sealing::SealingMonitor;
use fracseal::case::Case;
use fracseal::particles::packing::wedge_packing;
use fracseal::run::Backends;
use serde::Serialize;
use std::time::Instant;

#[derive(Debug, Clone, clap::Args)]
pub struct RunBenchArgs {
    /// Spheres packed into the baseline wedge (0.33 mm, the baseline material).
    #[arg(long, default_value_t = 15000)]
    pub count: usize,
    /// Coupling steps timed per thread count (after one untimed step).
    #[arg(long, default_value_t = 10)]
    pub steps: usize,
    /// Seed of the packing's jitter.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Start from the checkpoint of the run in this results folder (its case and state)
    /// instead of a packed bed; --count and --seed are then unused.
    #[arg(long, value_name = "DIR", conflicts_with_all = ["count", "seed"])]
    pub from: Option<std::path::PathBuf>,
    /// Print the figures as JSON.
    #[arg(long)]
    pub json: bool,
}

#[derive(Debug, Serialize)]
struct Figures {
    threads: usize,
    particles: usize,
    dem_steps_per_coupling_step: usize,
    seconds: f64,
    wall_per_coupling_step_s: f64,
    particle_steps_per_second: f64,
    contacts_per_particle: f64,
    wall_contacts_per_particle: f64,
    /// (phase, share of the timed wall time).
    phases: Vec<(String, f64)>,
    /// The cost model's two figures: the per-particle phases (forces, DEM, insertion) per
    /// particle-step, and the per-cell ones (cell fields, fluid) per cell and coupling step.
    seconds_per_particle_step: f64,
    seconds_per_cell_step: f64,
}

fn measure(case: &Case, args: &RunBenchArgs, threads: usize) -> Result<Figures> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .context("starting the worker threads")?;
    pool.install(|| {
        let mut c = Backends::native().coupler(case, "fracseal bench run")?;
        match &args.from {
            Some(dir) => {
                let ckpt = fracseal::run::checkpoint::find(dir)?;
                c.load_checkpoint(&ckpt)
                    .with_context(|| format!("restoring {}", ckpt.display()))?;
            }
            None => {
                let bed = wedge_packing(
                    &case.fracture,
                    case.particles.radius(),
                    args.count,
                    args.seed,
                )
                .context("packing the bed")?;
                c.insert_particles(&bed)?;
                c.initialise_fluid(20_000, 1e-6)?;
            }
        }
        let mut monitor = SealingMonitor::new(
            case.sealing,
            &case.fracture,
            case.inlet.velocity,
            case.particles.diameter,
        );
        c.step()?; // the first step builds the neighbour list
        let (p0, d0) = (c.phase_seconds(), c.particle_solver().dem_phases());
        let mut sealing_s = 0.0;
        let start = Instant::now();
        for _ in 0..args.steps {
            c.step()?;
            let t = Instant::now();
            let s = c.state();
            monitor.sample(s.time, &s.particles);
            sealing_s += t.elapsed().as_secs_f64();
        }
        let seconds = start.elapsed().as_secs_f64();
        let (p1, d1) = (c.phase_seconds(), c.particle_solver().dem_phases());
        let n = c.state().particles.len();
        let (pairs, walls) = c.particle_solver().contact_counts().unwrap_or((0, 0));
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
        let particle_steps = (n * steps_per * args.steps).max(1) as f64;
        Ok(Figures {
            seconds_per_particle_step: particle_s / particle_steps,
            seconds_per_cell_step: cell_s / (args.steps as f64 * c.mesh_cells() as f64).max(1.0),
            threads,
            particles: n,
            dem_steps_per_coupling_step: steps_per,
            seconds,
            wall_per_coupling_step_s: seconds / args.steps as f64,
            particle_steps_per_second: (n * steps_per * args.steps) as f64 / seconds,
            contacts_per_particle: 2.0 * pairs as f64 / n.max(1) as f64,
            wall_contacts_per_particle: walls as f64 / n.max(1) as f64,
            phases,
        })
    })
}

pub fn run(args: &RunBenchArgs) -> Result<()> {
    anyhow::ensure!(
        args.count > 0 && args.steps > 0,
        "--count and --steps must be at least 1"
    );
    let case = match &args.from {
        Some(dir) => {
            let case = Case::load(&dir.join("case.toml"))?;
            let ckpt = fracseal::run::checkpoint::find(dir)?;
            let m = fracseal::run::checkpoint::manifest(&ckpt)?;
            anyhow::ensure!(
                (m.fluid_backend.as_str(), m.particle_backend.as_str()) == ("native", "native"),
                "{} is a checkpoint of the {} and {} backends; bench run times the native pair",
                ckpt.display(),
                m.fluid_backend,
                m.particle_backend
            );
            anyhow::ensure!(
                m.case_hash == fracseal::run::case_hash(&case),
                "{}/case.toml was changed since its checkpoint",
                dir.display()
            );
            eprintln!(
                "from {}: coupling step {}, {:.3} fracture volumes injected",
                ckpt.display(),
                m.coupling_steps,
                m.injected_fracture_volumes
            );
            case
        }
        None => Case::from_toml("[injection]\nconcentration = 0.0\n", "bench run")?,
    };
    let cpus = std::thread::available_parallelism().map_or(1, |n| n.get());
    let mut figures = vec![measure(&case, args, 1)?];
    if cpus > 1 {
        figures.push(measure(&case, args, cpus)?);
    }
    // The cost model `check` uses (a sealed bed or a run's state: the costly end).
    let model = fracseal::run::cost::CostModel {
        host: fracseal::run::results::host_name(),
        measured_utc: fracseal::run::results::utc_now(),
        state: match &args.from {
            Some(dir) => format!("the checkpoint of {}", dir.display()),
            None => format!(
                "a packed bed of {} spheres in the baseline wedge",
                args.count
            ),
        },
        seconds_per_particle_step: figures
            .iter()
            .map(|f| (f.threads, f.seconds_per_particle_step))
            .collect(),
        seconds_per_cell_step: figures
            .iter()
            .map(|f| f.seconds_per_cell_step)
            .fold(f64::INFINITY, f64::min),
    };
    let saved = model.save();
    if args.json {
        return super::print_json(&serde_json::to_value(&figures)?);
    }
    for f in &figures {
        outln!(
            "{} thread(s): {} particles, {} DEM steps per coupling step; {:.3} s for {} coupling steps, {:.3} s each; {:.3} M particle-steps/s",
            f.threads, f.particles, f.dem_steps_per_coupling_step, f.seconds, args.steps,
            f.wall_per_coupling_step_s, 1e-6 * f.particle_steps_per_second
        );
        outln!(
            "  contacts per particle {:.2}, wall contacts per particle {:.2}",
            f.contacts_per_particle,
            f.wall_contacts_per_particle
        );
        for (name, share) in &f.phases {
            outln!("  {name:<60} {:>6.1} %", 100.0 * share);
        }
    }
    if figures.len() == 2 {
        outln!(
            "speedup {:.2}x on {} threads",
            figures[0].seconds / figures[1].seconds,
            figures[1].threads
        );
    }
    match saved {
        Ok(path) => outln!(
            "cost model for `fracseal check`: {} ({:.1} ns per particle-step on 1 thread)",
            path.display(),
            1e9 * figures[0].seconds_per_particle_step
        ),
        Err(e) => eprintln!("warning: the cost model was not saved: {e:#}"),
    }
    Ok(())
}
