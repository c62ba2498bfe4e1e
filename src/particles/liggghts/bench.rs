//! Timing LIGGGHTS on a given packing, for `fracseal bench dem --particles liggghts`: the same
//! particles (positions, velocities, radii) the native benchmark times, on the case's wedge.

use super::{LiggghtsSolver, Options, Setup};
use crate::particles::{NewParticle, ParticleSolver, ParticleState};
use anyhow::{Context, Result};
use std::path::Path;
use std::time::Instant;

/// Figures of one LIGGGHTS benchmark run.
#[derive(Debug, Clone, serde::Serialize)]
pub struct LiggghtsTiming {
    pub particles: usize,
    pub steps: usize,
    /// Wall time of the timed `advance` (run, dump, exchange), s.
    pub seconds: f64,
    /// LIGGGHTS's own "Loop time" of the timed run, s.
    pub loop_seconds: f64,
    /// Particle-steps per second of LIGGGHTS's loop.
    pub particle_steps_per_second: f64,
    /// Particle-steps per second including the exchange.
    pub particle_steps_per_second_with_exchange: f64,
}

/// The state as particles to create (ids kept).
pub fn as_new_particles(st: &ParticleState) -> Vec<NewParticle> {
    (0..st.len())
        .map(|i| NewParticle {
            component: 0,
            id: st.id[i],
            position: st.position[i],
            velocity: st.velocity[i],
            radius: st.radius[i],
        })
        .collect()
}

/// Create `particles` in LIGGGHTS on `setup` (in `dir`), set it up with one step, then time
/// `steps` steps of `dt` in one run.
pub fn time_liggghts(
    setup: &Setup,
    particles: &[NewParticle],
    dt: f64,
    steps: usize,
    dir: &Path,
) -> Result<LiggghtsTiming> {
    let mut s = LiggghtsSolver::start(setup, dir, Options::default())?;
    s.insert(particles)?;
    s.advance(dt, 1).context("LIGGGHTS set-up run")?;
    let t0 = Instant::now();
    s.advance(dt, steps).context("LIGGGHTS timed run")?;
    let seconds = t0.elapsed().as_secs_f64();
    let (loop_seconds, loop_steps) = s
        .last_loop_time()
        .context("no `Loop time` line in the LIGGGHTS log")?;
    anyhow::ensure!(
        loop_steps == steps,
        "the LIGGGHTS log's last loop ran {loop_steps} steps, not {steps}"
    );
    let n = s.state().len();
    let work = (n * steps) as f64;
    Ok(LiggghtsTiming {
        particles: n,
        steps,
        seconds,
        loop_seconds,
        particle_steps_per_second: work / loop_seconds,
        particle_steps_per_second_with_exchange: work / seconds,
    })
}

/// Parse the last `Loop time of T on P procs for N steps` line of a LIGGGHTS log.
pub fn parse_loop_time(log: &str) -> Option<(f64, usize)> {
    let line = log.lines().rev().find(|l| l.starts_with("Loop time of "))?;
    let f: Vec<&str> = line.split_whitespace().collect();
    // Loop time of T on P procs for N steps ...
    let t = f.get(3)?.parse().ok()?;
    let n = f.get(8)?.parse().ok()?;
    Some((t, n))
}

#[cfg(test)]
mod tests {
    #[test]
    fn loop_time_line_parses() {
        let log = "x\nLoop time of 0.000157288 on 1 procs for 400 steps with 2 atoms, finish\n";
        assert_eq!(super::parse_loop_time(log), Some((0.000157288, 400)));
    }
}
