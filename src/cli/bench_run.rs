//! `fracseal bench run`: its arguments, and the figures of [`fracseal::bench::coupled`]
//! printed. The coupled native run's cost on a dense, wall-touching bed in the baseline wedge
//! with flow: `--count` spheres packed from the bottom of the wedge
//! (`particles::packing::wedge_packing`), the baseline fluid at its inlet velocity, no
//! injection, for `--steps` coupling steps at the case's automatic DEM step, on a 1-thread pool
//! and on an all-thread pool, from the same start. It prints particle-steps per second, wall
//! time per coupling step, contacts and wall contacts per particle, and the share of each phase
//! (the coupler's five phases, the DEM's own, the sealing analysis).
//!
//! `--from DIR` starts instead from the checkpoint of a run (a results folder, native pair):
//! its case, its particles with their contact histories, its fluid, with the injection going
//! on as in the run: the cost of the state a sealing run really reached.
//!
//! `--particles liggghts` then times LIGGGHTS's loop on the same state (the library's
//! [`fracseal::bench::coupled`] says how); the exchange (writing the coupling data, the
//! handshake, reading the state) is printed beside it.
//!
//! `--set KEY=VALUE` changes the bench case (for example `--set fracture.height=0.0508` for a
//! wedge twice as tall, which holds about twice the baseline wedge's 47,000 particles).

use anyhow::Result;
use fracseal::bench::CoupledSpec;
use fracseal::run::ParticleBackend;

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
    /// Particle backend: `native` alone, or `liggghts` to also time LIGGGHTS's loop on the
    /// same state and print the ratio.
    #[arg(long, value_parser = super::backends::particles(), default_value = "native")]
    pub particles: ParticleBackend,
    /// Set a key of the bench case (the baseline case without injection), as `run --set`
    /// does: `--set fracture.height=0.0508` for a taller wedge. With --from, only the keys a
    /// resume may change (the sleep keys: `--set particles.sleep_near_limit=margin` times
    /// the checkpoint's state with those rules).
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

pub fn run(args: &RunBenchArgs) -> Result<()> {
    let report = fracseal::bench::coupled(&CoupledSpec {
        count: args.count,
        steps: args.steps,
        seed: args.seed,
        from: args.from.clone(),
        set: args.set.clone(),
        sleep_compare: args.sleep_compare,
        liggghts: args.particles == ParticleBackend::Liggghts,
    })?;
    if args.json {
        return super::print_json(&serde_json::to_value(&report)?);
    }
    let (figures, asleep) = (&report.runs, &report.asleep);
    for f in figures.iter().chain(asleep) {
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
    for (off, on) in figures.iter().zip(asleep) {
        outln!(
            "sleeping: {:.2}x faster per coupling step on {} thread(s) ({:.1} % of the particles asleep)",
            off.wall_per_coupling_step_s / on.wall_per_coupling_step_s,
            on.threads,
            100.0 * on.asleep_share
        );
    }
    if let Some(l) = &report.liggghts {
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
    match &report.cost_model_saved {
        Ok(path) => outln!(
            "cost model for `fracseal check`: {} ({:.1} ns per particle-step on 1 thread)",
            path.display(),
            1e9 * figures[0].seconds_per_particle_step
        ),
        Err(e) => eprintln!("warning: the cost model was not saved: {e}"),
    }
    Ok(())
}
