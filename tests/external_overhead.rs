//! The exchange overhead of the LIGGGHTS backend at 5,000 particles (issue 7): averaged over
//! the run, the time per coupling step spent on the exchange (writing the commands and pipes,
//! the handshake: LIGGGHTS's input handling, set-up and state dump, and reading the dump)
//! must be under 10 % of LIGGGHTS's own step time (its `Loop time`).
//!
//! The baseline case (70 GPa, the automatic DEM step: 0.2 Rayleigh times, 286 DEM steps per
//! coupling step) with 5,000 spheres packed at the bottom of its wedge at the start
//! (particles::packing, inserted with Coupler::insert_particles), no injection, native fluid,
//! 30 coupling steps. The first step also creates the 5,000 particles in LIGGGHTS (one
//! `create_atoms` + `set` each, and the first `pre yes` set-up): a one-off start-up cost,
//! printed, and left out of the asserted average over steps 2..=30.
//!
//! Then, for information (printed, not asserted), 6 more steps of which every other one
//! inserts a particle in the inlet channel, as an injecting run does: creating an atom needs
//! LIGGGHTS's `pre yes` set-up (neighbour lists, including the mesh walls' bin lists), which
//! the handshake carries.

use fracseal::case::Case;
use fracseal::coupling::Coupler;
use fracseal::fluid::native::{NativeFluid, NativeFluidSettings};
use fracseal::fluid::FluidProperties;
use fracseal::geometry::Mesh;
use fracseal::particles::liggghts::{LiggghtsSolver, Options, Setup};
use fracseal::particles::packing::wedge_packing;
use fracseal::particles::NewParticle;
use fracseal::timing::ExchangeTiming;
use fracseal::Vec3;
use std::time::Instant;

/// `op(a, b)` field by field over the times of two timings, with `steps` steps.
fn zip(
    a: &ExchangeTiming,
    b: &ExchangeTiming,
    steps: u64,
    op: impl Fn(f64, f64) -> f64,
) -> ExchangeTiming {
    ExchangeTiming {
        steps,
        write_s: op(a.write_s, b.write_s),
        handshake_s: op(a.handshake_s, b.handshake_s),
        read_s: op(a.read_s, b.read_s),
        solver_s: op(a.solver_s, b.solver_s),
    }
}

/// The LIGGGHTS loop and the exchange per step of `t`, and the exchange's share of the loop.
fn per_step(t: &ExchangeTiming) -> String {
    let per = |x: f64| 1e3 * x / t.steps as f64;
    format!(
        "LIGGGHTS loop {:.1} ms, exchange {:.2} ms (write {:.2}, handshake {:.2}, read {:.2}) = {:.2} % of the loop",
        per(t.solver_s),
        per(t.exchange_s()),
        per(t.write_s),
        per(t.handshake_s),
        per(t.read_s),
        100.0 * t.exchange_s() / t.solver_s
    )
}

#[test]
fn liggghts_exchange_is_under_10_percent_of_its_step_at_5000_particles() {
    let case = Case::from_toml("[injection]\nconcentration = 0.0\n", "overhead").unwrap();
    let dir = tempfile::tempdir().unwrap();
    let props = FluidProperties {
        density: case.fluid.density,
        viscosity: case.fluid.viscosity,
        inlet_velocity: Vec3::new(case.inlet.velocity, 0.0, 0.0),
        gravity: Vec3::new(0.0, 0.0, -case.fluid.gravity),
    };
    let fluid =
        NativeFluid::new(Mesh::wedge(&case), props, NativeFluidSettings::default()).unwrap();
    let setup = Setup::from_case(&case).unwrap();
    let lig = LiggghtsSolver::start(&setup, &dir.path().join("liggghts"), Options::default())
        .expect("scripts/setup-liggghts.sh installs LIGGGHTS");
    let mut c = Coupler::new(
        case.clone(),
        Box::new(fluid),
        Box::new(lig),
        std::sync::Arc::new(fracseal::fluid::native::NativeProbe),
    )
    .unwrap();
    let bed = wedge_packing(&case.fracture, case.particles.radius(), 5100, 3).unwrap();
    c.insert_particles(&bed).unwrap();
    let t = Instant::now();
    c.step().unwrap();
    let first = c.particle_solver().external().unwrap().exchange;
    println!(
        "first step (creates the particles): exchange {:.1} ms, LIGGGHTS loop {:.1} ms",
        1e3 * first.exchange_s(),
        1e3 * first.solver_s
    );
    for _ in 1..30 {
        c.step().unwrap();
    }
    let wall = t.elapsed().as_secs_f64();
    let n = c.state().particles.len();
    let all = c.particle_solver().external().unwrap().exchange;
    println!(
        "whole run incl. the first step: exchange {:.2} % of the loop",
        100.0 * all.exchange_s() / all.solver_s
    );
    let timing = zip(&all, &first, all.steps - first.steps, |a, b| a - b);
    println!(
        "{n} particles, {} DEM steps per coupling step, {} coupling steps in {wall:.1} s: per step {}",
        c.derived().dem_steps_per_coupling,
        timing.steps,
        per_step(&timing)
    );
    println!(
        "{} particles inserted, {} left the LIGGGHTS box",
        bed.len(),
        bed.len() - n
    );

    // Insertion steps, for information: every other step creates one particle upstream.
    let r = case.particles.radius();
    let mut ins = ExchangeTiming::default();
    let mut plain = ins;
    for k in 0..6u64 {
        let t0 = c.particle_solver().external().unwrap().exchange;
        let insert = k % 2 == 0;
        if insert {
            c.insert_particles(&[NewParticle {
                id: 1_000_000 + k,
                position: Vec3::new(-1.5e-3, 0.0, 1e-3 + k as f64 * 0.5e-3),
                velocity: Vec3::new(case.inlet.velocity, 0.0, 0.0),
                radius: r,
            }])
            .unwrap();
        }
        c.step().unwrap();
        let t1 = c.particle_solver().external().unwrap().exchange;
        let sum = if insert { &mut ins } else { &mut plain };
        let step = zip(&t1, &t0, 1, |a, b| a - b);
        *sum = zip(sum, &step, sum.steps + 1, |a, b| a + b);
    }
    for (what, t) in [("with an insertion", ins), ("without", plain)] {
        println!("steps {what}: {}", per_step(&t));
    }

    assert!(n >= 5000, "{n} particles");
    assert_eq!(timing.steps, 29);
    assert!(timing.solver_s > 0.0);
    assert!(
        timing.exchange_s() < 0.1 * timing.solver_s,
        "exchange {:.4} s vs LIGGGHTS loop {:.4} s",
        timing.exchange_s(),
        timing.solver_s
    );
}
