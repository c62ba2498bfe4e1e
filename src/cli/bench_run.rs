//! `fracseal bench run`: the coupled native run's cost on a dense, wall-touching bed in the
//! baseline wedge with flow: `--count` spheres packed from the
//! bottom of the wedge (`particles::packing::wedge_packing`), the baseline fluid at its inlet
//! velocity, no injection, for `--steps` coupling steps at the case's automatic DEM step, on a
//! 1-thread pool and on an all-thread pool, from the same start. It prints particle-steps per
//! second, wall time per coupling step, contacts and wall contacts per particle, and the share
//! of each phase (the coupler's five phases, the DEM's own, the sealing analysis).
//!
//! `--from DIR` starts instead from the checkpoint of a run (a results folder, native pair):
//! its case, its particles with their contact histories, its fluid, with the injection going
//! on as in the run: the cost of the state a sealing run really reached.
//!
//! `--particles liggghts` then times LIGGGHTS's loop on the same state: the same coupler with
//! the native fluid and LIGGGHTS particles, started from the same fluid and coupler state and
//! the same particles (positions, velocities, radii, ids; spins and contact histories are not
//! carried over), in the case's walls (the STL faces and channel walls of the `liggghts`
//! backend) at the same DEM step, with the per-particle coupling forces the coupler computes
//! at every step, as in a coupled run. The ratio compares LIGGGHTS's own loop time (its `Loop
//! time`, which includes applying the coupling forces) with the native DEM sub-steps on one
//! thread, per particle-step; the exchange (writing the coupling data, the handshake, reading
//! the state) is printed beside it.
//!
//! `--set KEY=VALUE` changes the bench case (for example `--set fracture.height=0.0508` for a
//! wedge twice as tall, which holds about twice the baseline wedge's 47,000 particles).

use anyhow::{Context, Result};
use fracseal::case::Case;
use fracseal::particles::liggghts::bench::as_new_particles;
use fracseal::particles::NewParticle;
use fracseal::run::bench::{self, BedStart, Figures};
use fracseal::run::{Backends, FluidBackend, ParticleBackend};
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
    #[arg(long, value_name = "DIR", conflicts_with_all = ["count", "seed", "set"])]
    pub from: Option<std::path::PathBuf>,
    /// Particle backend: `native` alone, or `liggghts` to also time LIGGGHTS's loop on the
    /// same state and print the ratio.
    #[arg(long, value_enum, default_value = "native")]
    pub particles: ParticleBackend,
    /// Set a key of the bench case (the baseline case without injection), as `run --set`
    /// does: `--set fracture.height=0.0508` for a taller wedge.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<fracseal::case::Override>,
    /// Time the state with resting particles asleep (`particles.sleep`, the case's
    /// thresholds) against awake, in this one invocation: after the sleep hold time (plus 20
    /// coupling steps, untimed) from a checkpoint of a run that did not sleep.
    #[arg(long)]
    pub sleep_compare: bool,
    /// Print the figures as JSON.
    #[arg(long)]
    pub json: bool,
}

/// LIGGGHTS's loop on the benchmark's state (module docs).
#[derive(Debug, Serialize)]
struct LiggghtsFigures {
    version: Option<String>,
    particles: usize,
    seconds: f64,
    wall_per_coupling_step_s: f64,
    /// LIGGGHTS's own loop time over the timed steps.
    loop_seconds: f64,
    loop_particle_steps_per_second: f64,
    exchange_seconds: f64,
    exchange_over_loop: f64,
    /// Native DEM sub-steps per particle-step on 1 thread over LIGGGHTS's loop's.
    native_over_liggghts_loop: f64,
    /// The whole coupled step, native pair on 1 thread against native fluid + LIGGGHTS.
    native_over_liggghts_coupled_step: f64,
}

/// Where the measurement starts: `--from`'s checkpoint or the packed bed.
fn bed_start(args: &RunBenchArgs) -> BedStart {
    match &args.from {
        Some(dir) => BedStart::Checkpoint(dir.clone()),
        None => BedStart::Packed {
            count: args.count,
            seed: args.seed,
        },
    }
}

fn measure_liggghts(case: &Case, args: &RunBenchArgs, native: &Figures) -> Result<LiggghtsFigures> {
    // The same particles the native measurement started from.
    let particles = match &args.from {
        Some(dir) => {
            let mut c = Backends::native().coupler(case, "fracseal bench run")?;
            let ckpt = fracseal::run::checkpoint::find(dir)?;
            c.load_checkpoint(&ckpt)
                .with_context(|| format!("restoring {}", ckpt.display()))?;
            as_new_particles(&c.state().particles)
        }
        None => bench::packed_bed(case, args.count, args.seed)?,
    };
    let dir = std::env::temp_dir().join(format!(
        "fracseal-bench-run-liggghts-{}",
        std::process::id()
    ));
    let result = time_liggghts_steps(case, args, native, &particles, &dir);
    let _ = std::fs::remove_dir_all(&dir);
    result
}

fn time_liggghts_steps(
    case: &Case,
    args: &RunBenchArgs,
    native: &Figures,
    particles: &[NewParticle],
    dir: &std::path::Path,
) -> Result<LiggghtsFigures> {
    let backends = Backends::new(FluidBackend::Native, ParticleBackend::Liggghts, dir);
    let mut c = backends.coupler(case, "fracseal bench run")?;
    match &args.from {
        Some(_) => bench::start(&mut c, case, &bed_start(args), Some(particles))?,
        None => bench::start(&mut c, case, &bed_start(args), None)?,
    }
    eprintln!(
        "timing LIGGGHTS on the same {} particles, {} coupling steps, in {} ...",
        particles.len(),
        args.steps,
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
    for _ in 0..args.steps {
        c.step()?;
    }
    let seconds = start.elapsed().as_secs_f64();
    let t1 = c.particle_solver().external().unwrap_or_default().exchange;
    let n1 = c.state().particles.len();
    anyhow::ensure!(
        n1 + 100 >= n0,
        "LIGGGHTS lost {} of the {n0} particles during the benchmark",
        n0 - n1
    );
    let steps_per = c.derived().dem_steps_per_coupling;
    let particle_steps = 0.5 * (n0 + n1) as f64 * (steps_per * args.steps) as f64;
    let timed = t1 - t0;
    let (loop_seconds, exchange_seconds) = (timed.solver_s, timed.exchange_s());
    let native_dem_s = native
        .phases
        .iter()
        .find(|(name, _)| name == "DEM sub-steps")
        .map_or(0.0, |(_, share)| share * native.seconds);
    let native_particle_steps =
        (native.particles * native.dem_steps_per_coupling_step * args.steps) as f64;
    Ok(LiggghtsFigures {
        version: c.particle_solver().external().and_then(|e| e.version),
        particles: n1,
        seconds,
        wall_per_coupling_step_s: seconds / args.steps as f64,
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

#[derive(Debug, Serialize)]
struct Report<'a> {
    runs: &'a [Figures],
    /// With --sleep-compare: the same runs with resting particles asleep.
    asleep: &'a [Figures],
    liggghts: Option<&'a LiggghtsFigures>,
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
            m.ensure_native_pair(&ckpt, "bench run times the native pair")?;
            // A benchmark changes nothing in the folder: a case that hashes differently (edited
            // since, or written by another fracseal version with other keys) is timed as it
            // is now, with a warning; a state that does not fit it (another mesh) is an error
            // when the checkpoint is restored.
            if m.case_hash != fracseal::run::case_hash(&case) {
                eprintln!(
                    "warning: {}/case.toml is not the case of its checkpoint (case hash {} against {}): edited since, or written by another fracseal version; timing the checkpoint's state with the case as it is now",
                    dir.display(),
                    fracseal::run::case_hash(&case),
                    m.case_hash
                );
            }
            eprintln!(
                "from {}: coupling step {}, {:.3} fracture volumes injected",
                ckpt.display(),
                m.coupling_steps,
                m.injected_fracture_volumes
            );
            case
        }
        None => Case::from_toml_with("[injection]\nconcentration = 0.0\n", "bench run", &args.set)?,
    };
    let cpus = std::thread::available_parallelism().map_or(1, |n| n.get());
    let mut case = case;
    if args.sleep_compare {
        case.particles.sleep = false;
    }
    let mut figures = vec![bench::measure(&case, &bed_start(args), args.steps, 1)?];
    if cpus > 1 {
        figures.push(bench::measure(&case, &bed_start(args), args.steps, cpus)?);
    }
    let mut asleep = Vec::new();
    if args.sleep_compare {
        let mut on = case.clone();
        on.particles.sleep = true;
        asleep.push(bench::measure(&on, &bed_start(args), args.steps, 1)?);
        if cpus > 1 {
            asleep.push(bench::measure(&on, &bed_start(args), args.steps, cpus)?);
        }
    }
    // The cost model `check` uses (a sealed bed or a run's state: the costly end).
    let model = bench::cost_model(
        &figures,
        &asleep,
        match &args.from {
            Some(dir) => format!("the checkpoint of {}", dir.display()),
            None => format!(
                "a packed bed of {} spheres in the baseline wedge",
                args.count
            ),
        },
    );
    let saved = model.save();
    let liggghts = match args.particles {
        ParticleBackend::Native => None,
        ParticleBackend::Liggghts => Some(
            measure_liggghts(&case, args, &figures[0])
                .context("timing LIGGGHTS on the same state")?,
        ),
    };
    if args.json {
        return super::print_json(&serde_json::to_value(Report {
            runs: &figures,
            asleep: &asleep,
            liggghts: liggghts.as_ref(),
        })?);
    }
    for f in figures.iter().chain(&asleep) {
        outln!(
            "{} thread(s){}: {} particles, {} DEM steps per coupling step; {:.3} s for {} coupling steps, {:.3} s each; {:.3} M particle-steps/s",
            f.threads,
            if f.sleep { format!(", sleeping ({:.1} % asleep)", 100.0 * f.asleep_share) } else { String::new() },
            f.particles, f.dem_steps_per_coupling_step, f.seconds, args.steps,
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
    for (off, on) in figures.iter().zip(&asleep) {
        outln!(
            "sleeping: {:.2}x faster per coupling step on {} thread(s) ({:.1} % of the particles asleep)",
            off.wall_per_coupling_step_s / on.wall_per_coupling_step_s,
            on.threads,
            100.0 * on.asleep_share
        );
    }
    if let Some(l) = &liggghts {
        outln!(
            "{} (native fluid): {} particles; {:.3} s for {} coupling steps, {:.3} s each; its loop {:.3} s, {:.3} M particle-steps/s; exchange {:.1} % of the loop",
            l.version.as_deref().unwrap_or("LIGGGHTS"),
            l.particles,
            l.seconds,
            args.steps,
            l.wall_per_coupling_step_s,
            l.loop_seconds,
            1e-6 * l.loop_particle_steps_per_second,
            100.0 * l.exchange_over_loop
        );
        outln!(
            "native / LIGGGHTS per thread: {:.2}x for the DEM loop, {:.2}x for the whole coupled step",
            l.native_over_liggghts_loop,
            l.native_over_liggghts_coupled_step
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
