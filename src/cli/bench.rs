//! `fracseal bench dem` and `fracseal bench exchange`: their arguments, and the figures of
//! [`fracseal::bench::dem`] (the native DEM on a dense wedge packing, on one thread and on
//! all; with `--particles liggghts`, LIGGGHTS on the same settled packing and the ratio) and
//! [`fracseal::bench::exchange`] (the LIGGGHTS backend's exchange overhead) printed.

use anyhow::Result;
use fracseal::bench::{DemSpec, ExchangeReport, ExchangeSpec};
use serde::Serialize;

#[derive(Debug, Clone, clap::Args)]
pub struct DemBenchArgs {
    /// Number of spheres (0.33 mm, the baseline).
    #[arg(long, default_value_t = 15000)]
    pub count: usize,
    /// Particle backend: `native` alone, or `liggghts` to also time LIGGGHTS on the same
    /// settled packing and print the ratio.
    #[arg(long, value_enum, default_value = "native")]
    pub particles: ParticleBackend,
    /// DEM steps timed per thread count.
    #[arg(long, default_value_t = 2000)]
    pub steps: usize,
    /// Settling steps before timing (at ten times gravity).
    #[arg(long, default_value_t = 2000)]
    pub settle_steps: usize,
    /// Seed of the packing's jitter.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Print the figures as JSON.
    #[arg(long)]
    pub json: bool,
    /// Write the settled packing (id x y z radius, one per line) to this file (a new file,
    /// or one an earlier `bench dem --positions` wrote, unless --overwrite).
    #[arg(long)]
    pub positions: Option<std::path::PathBuf>,
    /// Replace the --positions file even if bench dem did not write it.
    #[arg(long)]
    pub overwrite: bool,
    /// Run the DEM's passes serially below this many particles (the solver's default is
    /// `particles::native::PARALLEL_MIN`, 2048): to measure where threads start to pay.
    #[arg(long, value_name = "N")]
    pub parallel_min: Option<usize>,
}

/// `--particles native|liggghts`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum ParticleBackend {
    Native,
    Liggghts,
}

pub fn run_dem(args: &DemBenchArgs) -> Result<()> {
    let report = fracseal::bench::dem(&DemSpec {
        count: args.count,
        steps: args.steps,
        settle_steps: args.settle_steps,
        seed: args.seed,
        liggghts: args.particles == ParticleBackend::Liggghts,
        positions: args.positions.clone(),
        overwrite: args.overwrite,
        parallel_min: args.parallel_min,
        progress: !args.json,
    })?;
    let n = report.particles;
    let dt = report.dem_step_s;
    if args.json {
        outln!("{}", serde_json::to_string_pretty(&report)?);
        return Ok(());
    }
    outln!("native DEM benchmark: dense wedge packing, Hertz-Mindlin with tangential history");
    outln!(
        "  cpu                   {} ({} logical)",
        report.cpu,
        report.logical_cpus
    );
    outln!(
        "  particles             {} of {:.2} mm, packing fraction {:.3}",
        n,
        1e3 * report.diameter_m,
        report.packing_fraction
    );
    outln!(
        "  contacts / particle   {:.2} particle + {:.2} wall; {:.1} neighbours in the list",
        report.contacts_per_particle,
        report.wall_contacts_per_particle,
        report.neighbours_per_particle
    );
    outln!(
        "  DEM step              {:.3e} s, skin {:.2} mm, {} steps timed",
        dt,
        1e3 * report.skin_m,
        report.timed_steps
    );
    for r in &report.runs {
        outln!(
            "  {} thread(s)          {:.3} s wall, {:.3} M particle-steps/s; {:.3} s CPU, {:.3} M per CPU second ({} neighbour builds; state {})",
            r.threads,
            r.seconds,
            1e-6 * r.particle_steps_per_second,
            r.cpu_seconds,
            1e-6 * r.particle_steps_per_cpu_second,
            r.neighbour_builds,
            r.state_hash
        );
    }
    outln!(
        "  speedup               {:.2}x; results identical across thread counts: {}",
        report.speedup,
        report.identical_across_thread_counts
    );
    if let Some(l) = &report.liggghts {
        outln!(
            "  LIGGGHTS 3.8.0        {:.3} s loop, {:.3} M particle-steps/s ({:.3} M with the dump and exchange, {:.3} s), 1 process",
            l.loop_seconds,
            1e-6 * l.particle_steps_per_second,
            1e-6 * l.particle_steps_per_second_with_exchange,
            l.seconds
        );
        for (r, ratio) in report.runs.iter().zip(&report.native_over_liggghts) {
            outln!(
                "  native / LIGGGHTS     {ratio:.2}x ({} thread(s), wall-clock figures)",
                r.threads
            );
        }
        if let (Some(cpu), Some(wall)) = (
            report.liggghts_process_cpu_seconds,
            report.liggghts_process_wall_seconds,
        ) {
            outln!(
                "  LIGGGHTS process      {cpu:.3} s CPU in {wall:.3} s wall ({:.0} % of a CPU)",
                100.0 * cpu / wall
            );
        }
        for (r, ratio) in report
            .runs
            .iter()
            .zip(&report.native_over_liggghts_per_cpu_second)
        {
            outln!(
                "  native / LIGGGHTS     {ratio:.2}x per CPU second ({} thread(s); LIGGGHTS's loop at its process's CPU share)",
                r.threads
            );
        }
    }
    let ph = &report.phases_1_thread;
    outln!(
        "  phases, 1 thread      contacts {:.1} %, contact gather + walls {:.1} %, integration {:.1} %, neighbour builds {:.1} %, other {:.1} % of {:.3} s (split passes; state {})",
        100.0 * ph.contacts,
        100.0 * ph.contact_gather_and_walls,
        100.0 * ph.integration,
        100.0 * ph.neighbour_builds,
        100.0 * ph.other,
        ph.seconds,
        ph.state_hash
    );
    outln!(
        "  memory / particle     {:.0} B ({:.0} B arrays + {:.0} B neighbour lists and histories)",
        report.bytes_per_particle,
        report.bytes_per_particle_arrays,
        report.bytes_per_particle_neighbours
    );
    Ok(())
}

/// `fracseal bench exchange`: the LIGGGHTS backend's exchange overhead on the
/// baseline wedge, as tests/external_overhead.rs measures it.
#[derive(Debug, Clone, clap::Args)]
pub struct ExchangeBenchArgs {
    /// Spheres packed at the bottom of the wedge.
    #[arg(long, default_value_t = 5100)]
    pub count: usize,
    /// Coupling steps timed without insertion (after the first, which creates the bed).
    #[arg(long, default_value_t = 29)]
    pub steps: usize,
    /// Coupling steps timed that each insert one particle in the inlet channel.
    #[arg(long, default_value_t = 10)]
    pub insert_steps: usize,
    /// Print the figures as JSON.
    #[arg(long)]
    pub json: bool,
}

pub fn run_exchange(args: &ExchangeBenchArgs) -> Result<()> {
    let report = fracseal::bench::exchange(&ExchangeSpec {
        count: args.count,
        steps: args.steps,
        insert_steps: args.insert_steps,
    })?;
    if args.json {
        outln!("{}", serde_json::to_string_pretty(&report)?);
        return Ok(());
    }
    print_exchange(&report)
}

fn print_exchange(report: &ExchangeReport) -> Result<()> {
    outln!(
        "LIGGGHTS exchange overhead: {} particles in the baseline wedge, {} DEM steps per coupling step ({}; {}, {} logical CPUs)",
        report.particles,
        report.dem_steps_per_coupling_step,
        report.liggghts_version.as_deref().unwrap_or("LIGGGHTS"),
        report.cpu,
        report.logical_cpus
    );
    outln!(
        "{:<28} {:>6} {:>10} {:>9} {:>10} {:>8} {:>10} {:>9}",
        "per coupling step (ms)",
        "steps",
        "loop",
        "write",
        "handshake",
        "read",
        "exchange",
        "of loop"
    );
    for (what, f) in [
        ("first (creates the bed)", &report.first_step),
        ("without insertion", &report.without_insertion),
        ("with one insertion", &report.with_insertion),
    ] {
        outln!(
            "{:<28} {:>6} {:>10.1} {:>9.2} {:>10.2} {:>8.2} {:>10.2} {:>8.2} %",
            what,
            f.steps,
            f.liggghts_loop_ms,
            f.write_ms,
            f.handshake_ms,
            f.read_ms,
            f.exchange_ms,
            100.0 * f.exchange_over_loop
        );
    }
    Ok(())
}
