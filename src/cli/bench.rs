//! `fracseal bench dem`: the native DEM on a dense wedge packing (DESIGN.md section 7), timed
//! on one thread and on all threads in the same invocation. With `--particles liggghts`,
//! LIGGGHTS is then timed on the same settled packing (positions, velocities, radii) and the
//! same wedge, and the ratio is printed beside the native figures.

use anyhow::{Context, Result};
use fracseal::case::Case;
use fracseal::particles::liggghts::bench::{as_new_particles, time_liggghts, LiggghtsTiming};
use fracseal::particles::liggghts::Setup;
use fracseal::particles::native::{NativeDem, NativeDemSettings};
use fracseal::particles::packing::{packing_fraction, wedge_packing};
use fracseal::particles::ParticleSolver;
use fracseal::Vec3;
use serde::Serialize;
use std::io::Write;
use std::path::Path;
use std::time::Instant;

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

#[derive(Debug, Serialize)]
struct Timing {
    threads: usize,
    seconds: f64,
    /// Process CPU time over the run (all threads; idle rayon workers spin a little).
    cpu_seconds: f64,
    particle_steps_per_second: f64,
    /// Particle-steps per CPU second: the figure a loaded, shared machine distorts least.
    particle_steps_per_cpu_second: f64,
    neighbour_builds: u64,
    /// FNV-1a hash of the final state's bits (id, position, velocity, angular velocity, by id):
    /// equal hashes mean bitwise-equal results, across thread counts and across builds.
    state_hash: String,
}

#[derive(Debug, Serialize)]
struct Report {
    particles: usize,
    diameter_m: f64,
    dem_step_s: f64,
    skin_m: f64,
    settle_steps: usize,
    timed_steps: usize,
    packing_fraction: f64,
    contacts_per_particle: f64,
    wall_contacts_per_particle: f64,
    neighbours_per_particle: f64,
    runs: Vec<Timing>,
    speedup: f64,
    identical_across_thread_counts: bool,
    bytes_per_particle: f64,
    bytes_per_particle_arrays: f64,
    bytes_per_particle_neighbours: f64,
    cpu: String,
    logical_cpus: usize,
    /// LIGGGHTS on the same packing (with `--particles liggghts`).
    #[serde(skip_serializing_if = "Option::is_none")]
    liggghts: Option<LiggghtsTiming>,
    /// Native particle-steps/s (1 thread, then all threads) over LIGGGHTS's.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    native_over_liggghts: Vec<f64>,
    /// CPU time of the LIGGGHTS process over its whole life (start, set-up, timed run), s, and
    /// its wall time, s: their ratio is the share of a CPU it got on a shared machine.
    #[serde(skip_serializing_if = "Option::is_none")]
    liggghts_process_cpu_seconds: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    liggghts_process_wall_seconds: Option<f64>,
    /// Native particle-steps per CPU second (1 thread, then all threads) over LIGGGHTS's loop
    /// per CPU second, the loop's CPU time estimated as its wall time times the process's CPU
    /// share: the load-independent comparison.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    native_over_liggghts_per_cpu_second: Vec<f64>,
    /// One more 1-thread run of the timed steps as separate timed passes (bitwise the same
    /// results), for the phase shares.
    phases_1_thread: PhaseShares,
}

#[derive(Debug, Serialize)]
struct PhaseShares {
    seconds: f64,
    contacts: f64,
    contact_gather_and_walls: f64,
    integration: f64,
    neighbour_builds: f64,
    other: f64,
    state_hash: String,
}

pub fn run_dem(args: &DemBenchArgs) -> Result<()> {
    anyhow::ensure!(args.count > 0, "--count must be at least 1");
    anyhow::ensure!(args.steps > 0, "--steps must be at least 1");
    let case = Case::default();
    let d = case.derived();
    let dt = d.dem_step_s;
    let settings = NativeDemSettings::from_case(&case);
    let g = settings.gravity;
    let radius = case.particles.radius();
    let packing = wedge_packing(&case.fracture, radius, args.count, args.seed)
        .context("building the packing")?;
    let mut dem = NativeDem::new(settings)?;
    if let Some(n) = args.parallel_min {
        dem.set_parallel_min(n);
    }
    dem.insert(&packing)?;
    let all = rayon::current_num_threads();
    let pool = |n: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .context("starting a thread pool")
    };
    // Settle: ten times gravity closes the packing's nanometre gaps, then normal gravity.
    if !args.json {
        eprintln!(
            "packed {} spheres; settling {} steps of {dt:.3e} s ...",
            args.count, args.settle_steps
        );
    }
    pool(all)?.install(|| -> Result<()> {
        dem.set_gravity(g * 10.0);
        dem.advance(dt, args.settle_steps)?;
        dem.set_gravity(g);
        dem.advance(dt, args.settle_steps / 4 + 1)
    })?;
    if let Some(path) = &args.positions {
        let ours = std::fs::read_to_string(path).is_ok_and(|t| t.starts_with(POSITIONS_HEADER));
        anyhow::ensure!(
            !path.exists() || ours || args.overwrite,
            "{} exists and is not a packing of bench dem; choose another --positions or pass --overwrite",
            path.display()
        );
        write_positions(path, &dem).with_context(|| format!("writing {}", path.display()))?;
    }
    let (pairs, wall_contacts) = dem.contact_counts();
    let n = dem.state().len();
    let mut runs = Vec::new();
    let mut finals = Vec::new();
    for threads in [1, all] {
        let mut copy = dem.clone();
        let builds0 = copy.neighbour_builds();
        let p = pool(threads)?;
        let c0 = fracseal::timing::process_cpu_seconds();
        let t0 = Instant::now();
        p.install(|| copy.advance(dt, args.steps))?;
        let seconds = t0.elapsed().as_secs_f64();
        let cpu_seconds = fracseal::timing::process_cpu_seconds() - c0;
        runs.push(Timing {
            threads,
            seconds,
            cpu_seconds,
            particle_steps_per_second: (n * args.steps) as f64 / seconds,
            particle_steps_per_cpu_second: (n * args.steps) as f64 / cpu_seconds,
            neighbour_builds: copy.neighbour_builds() - builds0,
            state_hash: format!("{:016x}", state_hash(&copy)),
        });
        finals.push(copy.state().position.to_vec());
        if all == 1 {
            break;
        }
    }
    // The phase shares: the same steps as separate timed passes, on one thread.
    let phases_1_thread = {
        let mut copy = dem.clone();
        copy.set_split_phases(true);
        let t0 = copy.phase_times();
        pool(1)?.install(|| copy.advance(dt, args.steps))?;
        let t = copy.phase_times() - t0;
        let total = t.total_s();
        PhaseShares {
            seconds: total,
            contacts: t.contacts_s / total,
            contact_gather_and_walls: t.walls_s / total,
            integration: t.integration_s / total,
            neighbour_builds: t.neighbours_s / total,
            other: (t.other_s + t.fused_s) / total,
            state_hash: format!("{:016x}", state_hash(&copy)),
        }
    };
    let identical = finals.windows(2).all(|w| w[0] == w[1]);
    let (arrays, lists) = dem.memory_bytes();
    let (c0, t0) = (fracseal::timing::children_cpu_seconds(), Instant::now());
    let liggghts = match args.particles {
        ParticleBackend::Native => None,
        ParticleBackend::Liggghts => Some(bench_liggghts(&case, &dem, dt, args)?),
    };
    let (lig_cpu, lig_wall) = match liggghts {
        Some(_) => (
            Some(fracseal::timing::children_cpu_seconds() - c0),
            Some(t0.elapsed().as_secs_f64()),
        ),
        None => (None, None),
    };
    let native_over_liggghts_per_cpu_second = match (&liggghts, lig_cpu, lig_wall) {
        (Some(l), Some(cpu), Some(wall)) if cpu > 0.0 => {
            let loop_cpu = l.loop_seconds * (cpu / wall).min(1.0);
            let lig = (l.particles * l.steps) as f64 / loop_cpu;
            runs.iter()
                .map(|r| r.particle_steps_per_cpu_second / lig)
                .collect()
        }
        _ => Vec::new(),
    };
    let native_over_liggghts = liggghts
        .as_ref()
        .map(|l| {
            runs.iter()
                .map(|r| r.particle_steps_per_second / l.particle_steps_per_second)
                .collect()
        })
        .unwrap_or_default();
    let report = Report {
        particles: n,
        diameter_m: 2.0 * radius,
        dem_step_s: dt,
        skin_m: dem.settings().skin,
        settle_steps: args.settle_steps,
        timed_steps: args.steps,
        packing_fraction: packing_fraction(&case.fracture, &packing),
        contacts_per_particle: 2.0 * pairs as f64 / n as f64,
        wall_contacts_per_particle: wall_contacts as f64 / n as f64,
        neighbours_per_particle: dem.neighbour_entries() as f64 / n as f64,
        speedup: runs[0].seconds / runs.last().map(|r| r.seconds).unwrap_or(runs[0].seconds),
        runs,
        identical_across_thread_counts: identical,
        bytes_per_particle: (arrays + lists) as f64 / n as f64,
        bytes_per_particle_arrays: arrays as f64 / n as f64,
        bytes_per_particle_neighbours: lists as f64 / n as f64,
        cpu: cpu_model(),
        logical_cpus: std::thread::available_parallelism()
            .map(|n| n.get())
            .unwrap_or(1),
        liggghts,
        native_over_liggghts,
        liggghts_process_cpu_seconds: lig_cpu,
        liggghts_process_wall_seconds: lig_wall,
        native_over_liggghts_per_cpu_second,
        phases_1_thread,
    };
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
        args.steps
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

/// FNV-1a over the bits of every particle's id, position, velocity and angular velocity, in id
/// order (so the solver's internal order does not enter).
fn state_hash(dem: &NativeDem) -> u64 {
    let st = dem.state();
    let mut order: Vec<usize> = (0..st.len()).collect();
    order.sort_by_key(|&i| st.id[i]);
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    let mut eat = |w: u64| {
        for b in w.to_le_bytes() {
            h ^= b as u64;
            h = h.wrapping_mul(0x0000_0100_0000_01b3);
        }
    };
    for i in order {
        eat(st.id[i]);
        for v in [&st.position[i], &st.velocity[i], &st.omega[i]] {
            for c in v.iter() {
                eat(c.to_bits());
            }
        }
    }
    h
}

/// The first line of a packing `bench dem --positions` writes.
const POSITIONS_HEADER: &str = "# id x y z radius (m): fracseal bench dem packing, settled";

fn write_positions(path: &Path, dem: &NativeDem) -> Result<()> {
    let st = dem.state();
    let mut out = std::io::BufWriter::new(std::fs::File::create(path)?);
    writeln!(out, "{POSITIONS_HEADER}")?;
    let mut order: Vec<usize> = (0..st.len()).collect();
    order.sort_by_key(|&i| st.id[i]);
    for i in order {
        let p: Vec3 = st.position[i];
        writeln!(
            out,
            "{} {:.17e} {:.17e} {:.17e} {:.17e}",
            st.id[i], p.x, p.y, p.z, st.radius[i]
        )?;
    }
    out.flush()?;
    Ok(())
}

fn cpu_model() -> String {
    std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split(':').nth(1))
                .map(|m| m.trim().to_string())
        })
        .unwrap_or_else(|| "unknown".into())
}

/// Time LIGGGHTS on the native benchmark's settled packing, in the case's wedge (its STL faces
/// and channel walls), at the same step, in a scratch folder removed afterwards.
fn bench_liggghts(
    case: &Case,
    dem: &NativeDem,
    dt: f64,
    args: &DemBenchArgs,
) -> Result<LiggghtsTiming> {
    let mut setup = Setup::from_case(case)?;
    setup.dt = dt;
    let particles = as_new_particles(&dem.state());
    let dir = std::env::temp_dir().join(format!("fracseal-bench-liggghts-{}", std::process::id()));
    if !args.json {
        eprintln!(
            "timing LIGGGHTS on the same {} particles, {} steps, in {} ...",
            particles.len(),
            args.steps,
            dir.display()
        );
    }
    let result = time_liggghts(&setup, &particles, dt, args.steps, &dir)
        .context("timing LIGGGHTS on the same packing");
    let _ = std::fs::remove_dir_all(&dir);
    let t = result?;
    anyhow::ensure!(
        t.particles == particles.len(),
        "LIGGGHTS lost {} of the {} particles during the benchmark",
        particles.len() - t.particles,
        particles.len()
    );
    Ok(t)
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

#[derive(Debug, Serialize)]
struct ExchangeFigures {
    steps: u64,
    liggghts_loop_ms: f64,
    write_ms: f64,
    handshake_ms: f64,
    read_ms: f64,
    exchange_ms: f64,
    exchange_over_loop: f64,
}

impl ExchangeFigures {
    fn new(t: &fracseal::timing::ExchangeTiming) -> Self {
        let per = |x: f64| 1e3 * x / t.steps.max(1) as f64;
        ExchangeFigures {
            steps: t.steps,
            liggghts_loop_ms: per(t.solver_s),
            write_ms: per(t.write_s),
            handshake_ms: per(t.handshake_s),
            read_ms: per(t.read_s),
            exchange_ms: per(t.exchange_s()),
            exchange_over_loop: t.exchange_s() / t.solver_s,
        }
    }
}

#[derive(Debug, Serialize)]
struct ExchangeReport {
    particles: usize,
    dem_steps_per_coupling_step: usize,
    /// The first step, which creates the bed in LIGGGHTS (one-off).
    first_step: ExchangeFigures,
    without_insertion: ExchangeFigures,
    with_insertion: ExchangeFigures,
    liggghts_version: Option<String>,
    cpu: String,
    logical_cpus: usize,
}

pub fn run_exchange(args: &ExchangeBenchArgs) -> Result<()> {
    use fracseal::coupling::Coupler;
    use fracseal::fluid::native::{NativeFluid, NativeFluidSettings, NativeProbe};
    use fracseal::fluid::FluidProperties;
    use fracseal::geometry::Mesh;
    use fracseal::particles::liggghts::{LiggghtsSolver, Options};
    use std::sync::Arc;
    anyhow::ensure!(args.count > 0, "--count must be at least 1");
    anyhow::ensure!(
        args.steps > 0 && args.insert_steps > 0,
        "--steps and --insert-steps must be at least 1"
    );
    // The baseline case without injection: the bed is the only source of particles.
    let case = Case::from_toml("[injection]\nconcentration = 0.0\n", "bench exchange")?;
    let fluid = NativeFluid::new(
        Mesh::wedge(&case),
        FluidProperties::of_case(&case),
        NativeFluidSettings::default(),
    )?;
    let setup = Setup::from_case(&case)?;
    let dir = std::env::temp_dir().join(format!("fracseal-bench-exchange-{}", std::process::id()));
    let result = (|| {
        let lig = LiggghtsSolver::start(&setup, &dir, Options::default())?;
        let c = Coupler::new(
            case.clone(),
            Box::new(fluid),
            Box::new(lig),
            Arc::new(NativeProbe),
        )?;
        measure_exchange(c, &case, args)
    })();
    let _ = std::fs::remove_dir_all(&dir);
    let report = result?;
    if args.json {
        outln!("{}", serde_json::to_string_pretty(&report)?);
        return Ok(());
    }
    print_exchange(&report)
}

/// Run the bed's first step, `args.steps` plain ones, then `args.insert_steps` inserting ones.
fn measure_exchange(
    mut c: fracseal::coupling::Coupler,
    case: &Case,
    args: &ExchangeBenchArgs,
) -> Result<ExchangeReport> {
    use fracseal::coupling::Coupler;
    use fracseal::particles::NewParticle;
    let r = case.particles.radius();
    let bed = wedge_packing(&case.fracture, r, args.count, 3)?;
    c.insert_particles(&bed)?;
    let timing = |c: &Coupler| {
        c.particle_solver()
            .external()
            .map(|e| e.exchange)
            .context("the LIGGGHTS backend reports no exchange timing")
    };
    let zero = fracseal::timing::ExchangeTiming::default();
    c.step()?;
    let first = timing(&c)?;
    for _ in 0..args.steps {
        c.step()?;
    }
    let plain = timing(&c)?;
    // Insertions in the inlet channel (DEM-only, upstream of the bed), one per step, on a
    // column of slots 0.5 mm apart that the previous ones have left by the time it wraps.
    let slots = ((case.fracture.height - 2.0 * r) / 0.5e-3).floor().max(1.0) as u64;
    for k in 0..args.insert_steps as u64 {
        c.insert_particles(&[NewParticle {
            id: 1 << 40 | k,
            position: Vec3::new(
                -0.75 * case.fracture.inlet_channel_length,
                0.0,
                r + (k % slots) as f64 * 0.5e-3,
            ),
            velocity: Vec3::new(case.inlet.velocity, 0.0, 0.0),
            radius: r,
        }])?;
        c.step()?;
    }
    let inserting = timing(&c)?;
    Ok(ExchangeReport {
        particles: c.state().particles.len(),
        dem_steps_per_coupling_step: c.derived().dem_steps_per_coupling,
        first_step: ExchangeFigures::new(&(first - zero)),
        without_insertion: ExchangeFigures::new(&(plain - first)),
        with_insertion: ExchangeFigures::new(&(inserting - plain)),
        liggghts_version: c.particle_solver().external().and_then(|e| e.version),
        cpu: cpu_model(),
        logical_cpus: std::thread::available_parallelism().map_or(1, |n| n.get()),
    })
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
