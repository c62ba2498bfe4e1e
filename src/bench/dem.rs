//! The native DEM benchmark (`fracseal bench dem`): a dense wedge packing settled, then timed
//! on one thread and on all threads from the same state, its phases split on one thread, and
//! optionally LIGGGHTS timed on the same settled packing (positions, velocities, radii) in the
//! same wedge.

use super::{cpu_model, logical_cpus};
use crate::case::Case;
use crate::particles::liggghts::bench::{as_new_particles, time_liggghts, LiggghtsTiming};
use crate::particles::liggghts::Setup;
use crate::particles::native::{NativeDem, NativeDemSettings};
use crate::particles::packing::{packing_fraction, wedge_packing};
use crate::particles::ParticleSolver;
use crate::Vec3;
use anyhow::{Context, Result};
use serde::Serialize;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// What [`dem`] measures.
#[derive(Debug, Clone)]
pub struct DemSpec {
    /// Spheres of the baseline material packed into the baseline wedge.
    pub count: usize,
    /// DEM steps timed per thread count.
    pub steps: usize,
    /// Settling steps before timing (at ten times gravity; a quarter more at normal gravity).
    pub settle_steps: usize,
    /// Seed of the packing's jitter.
    pub seed: u64,
    /// Also time LIGGGHTS on the same settled packing.
    pub liggghts: bool,
    /// Write the settled packing here (id x y z radius, one per line).
    pub positions: Option<PathBuf>,
    /// Replace a `positions` file that another program wrote.
    pub overwrite: bool,
    /// The native DEM's parallel threshold instead of its default.
    pub parallel_min: Option<usize>,
    /// Say on stderr what is being done.
    pub progress: bool,
}

/// One timed run of the native DEM.
#[derive(Debug, Serialize)]
pub struct ThreadTiming {
    pub threads: usize,
    pub seconds: f64,
    /// Process CPU time over the run (all threads; idle rayon workers spin a little).
    pub cpu_seconds: f64,
    pub particle_steps_per_second: f64,
    /// Particle-steps per CPU second: the figure a loaded, shared machine distorts least.
    pub particle_steps_per_cpu_second: f64,
    pub neighbour_builds: u64,
    /// FNV-1a hash of the final state's bits (id, position, velocity, angular velocity, by id):
    /// equal hashes mean bitwise-equal results, across thread counts and across builds.
    pub state_hash: String,
}

/// The figures of [`dem`].
#[derive(Debug, Serialize)]
pub struct DemReport {
    pub particles: usize,
    pub diameter_m: f64,
    pub dem_step_s: f64,
    pub skin_m: f64,
    pub settle_steps: usize,
    pub timed_steps: usize,
    pub packing_fraction: f64,
    pub contacts_per_particle: f64,
    pub wall_contacts_per_particle: f64,
    pub neighbours_per_particle: f64,
    pub runs: Vec<ThreadTiming>,
    pub speedup: f64,
    pub identical_across_thread_counts: bool,
    pub bytes_per_particle: f64,
    pub bytes_per_particle_arrays: f64,
    pub bytes_per_particle_neighbours: f64,
    pub cpu: String,
    pub logical_cpus: usize,
    /// LIGGGHTS on the same packing (with [`DemSpec::liggghts`]).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub liggghts: Option<LiggghtsTiming>,
    /// Native particle-steps/s (1 thread, then all threads) over LIGGGHTS's.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub native_over_liggghts: Vec<f64>,
    /// CPU time of the LIGGGHTS process over its whole life (start, set-up, timed run), s, and
    /// its wall time, s: their ratio is the share of a CPU it got on a shared machine.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub liggghts_process_cpu_seconds: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub liggghts_process_wall_seconds: Option<f64>,
    /// Native particle-steps per CPU second (1 thread, then all threads) over LIGGGHTS's loop
    /// per CPU second, the loop's CPU time estimated as its wall time times the process's CPU
    /// share: the load-independent comparison.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub native_over_liggghts_per_cpu_second: Vec<f64>,
    /// One more 1-thread run of the timed steps as separate timed passes (bitwise the same
    /// results), for the phase shares.
    pub phases_1_thread: PhaseShares,
}

/// The shares of the DEM's phases in one split-pass run.
#[derive(Debug, Serialize)]
pub struct PhaseShares {
    pub seconds: f64,
    pub contacts: f64,
    pub contact_gather_and_walls: f64,
    pub integration: f64,
    pub neighbour_builds: f64,
    pub other: f64,
    pub state_hash: String,
}

/// Pack, settle and time the native DEM (module docs).
pub fn dem(spec: &DemSpec) -> Result<DemReport> {
    anyhow::ensure!(spec.count > 0, "--count must be at least 1");
    anyhow::ensure!(spec.steps > 0, "--steps must be at least 1");
    let case = Case::default();
    let d = case.derived();
    let dt = d.dem_step_s;
    let settings = NativeDemSettings::from_case(&case);
    let g = settings.gravity;
    let radius = case.particles.radius();
    let packing = wedge_packing(&case.fracture, radius, spec.count, spec.seed)
        .context("building the packing")?;
    let mut dem = NativeDem::new(settings)?;
    if let Some(n) = spec.parallel_min {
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
    if spec.progress {
        eprintln!(
            "packed {} spheres; settling {} steps of {dt:.3e} s ...",
            spec.count, spec.settle_steps
        );
    }
    pool(all)?.install(|| -> Result<()> {
        dem.set_gravity(g * 10.0);
        dem.advance(dt, spec.settle_steps)?;
        dem.set_gravity(g);
        dem.advance(dt, spec.settle_steps / 4 + 1)
    })?;
    if let Some(path) = &spec.positions {
        let ours = std::fs::read_to_string(path).is_ok_and(|t| t.starts_with(POSITIONS_HEADER));
        anyhow::ensure!(
            !path.exists() || ours || spec.overwrite,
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
        let c0 = crate::timing::process_cpu_seconds();
        let t0 = Instant::now();
        p.install(|| copy.advance(dt, spec.steps))?;
        let seconds = t0.elapsed().as_secs_f64();
        let cpu_seconds = crate::timing::process_cpu_seconds() - c0;
        runs.push(ThreadTiming {
            threads,
            seconds,
            cpu_seconds,
            particle_steps_per_second: (n * spec.steps) as f64 / seconds,
            particle_steps_per_cpu_second: (n * spec.steps) as f64 / cpu_seconds,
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
        pool(1)?.install(|| copy.advance(dt, spec.steps))?;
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
    let (c0, t0) = (crate::timing::children_cpu_seconds(), Instant::now());
    let liggghts = match spec.liggghts {
        false => None,
        true => Some(bench_liggghts(&case, &dem, dt, spec)?),
    };
    let (lig_cpu, lig_wall) = match liggghts {
        Some(_) => (
            Some(crate::timing::children_cpu_seconds() - c0),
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
    Ok(DemReport {
        particles: n,
        diameter_m: 2.0 * radius,
        dem_step_s: dt,
        skin_m: dem.settings().skin,
        settle_steps: spec.settle_steps,
        timed_steps: spec.steps,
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
        logical_cpus: logical_cpus(),
        liggghts,
        native_over_liggghts,
        liggghts_process_cpu_seconds: lig_cpu,
        liggghts_process_wall_seconds: lig_wall,
        native_over_liggghts_per_cpu_second,
        phases_1_thread,
    })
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

/// Time LIGGGHTS on the native benchmark's settled packing, in the case's wedge (its STL faces
/// and channel walls), at the same step, in a scratch folder removed afterwards.
fn bench_liggghts(case: &Case, dem: &NativeDem, dt: f64, spec: &DemSpec) -> Result<LiggghtsTiming> {
    let mut setup = Setup::from_case(case)?;
    setup.dt = dt;
    let particles = as_new_particles(&dem.state());
    let dir = std::env::temp_dir().join(format!("fracseal-bench-liggghts-{}", std::process::id()));
    if spec.progress {
        eprintln!(
            "timing LIGGGHTS on the same {} particles, {} steps, in {} ...",
            particles.len(),
            spec.steps,
            dir.display()
        );
    }
    let result = time_liggghts(&setup, &particles, dt, spec.steps, &dir)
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

#[cfg(test)]
mod tests {
    use super::*;

    /// A small packing: the same state on every thread count and in the split-pass run, a
    /// positions file that reads back, and phase shares that add up (no timing asserted).
    #[test]
    fn a_small_packing_times_the_same_state_on_every_pool() {
        let dir = tempfile::tempdir().unwrap();
        let positions = dir.path().join("packing.txt");
        let spec = DemSpec {
            count: 60,
            steps: 5,
            settle_steps: 8,
            seed: 1,
            liggghts: false,
            positions: Some(positions.clone()),
            overwrite: false,
            parallel_min: Some(0),
            progress: false,
        };
        let r = dem(&spec).unwrap();
        assert_eq!(r.particles, 60);
        assert_eq!((r.settle_steps, r.timed_steps), (8, 5));
        assert!(r.identical_across_thread_counts);
        assert!(r
            .runs
            .iter()
            .all(|t| t.state_hash == r.phases_1_thread.state_hash));
        let ph = &r.phases_1_thread;
        let sum = ph.contacts + ph.contact_gather_and_walls + ph.integration;
        let sum = sum + ph.neighbour_builds + ph.other;
        assert!((sum - 1.0).abs() < 1e-12, "{ph:?}");
        assert!(r.liggghts.is_none() && r.native_over_liggghts.is_empty());
        let text = std::fs::read_to_string(&positions).unwrap();
        assert!(text.starts_with(POSITIONS_HEADER));
        assert_eq!(text.lines().count(), 61);
        // Its own file is replaced; another program's is not, without `overwrite`.
        assert!(dem(&spec).is_ok());
        std::fs::write(&positions, "someone else's\n").unwrap();
        let e = dem(&spec).unwrap_err().to_string();
        assert!(e.contains("not a packing of bench dem"), "{e}");
    }
}
