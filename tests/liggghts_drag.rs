//! The semi-implicit drag through the exchange pipes: a particle with drag coefficient K in a
//! constant fluid velocity u relaxes as v(t) = u (1 - exp(-t K / m)), applied by LIGGGHTS as
//! K (u - v) + F at every sub-step.

mod support;
use support::liggghts::*;

use fracseal::particles::{CouplingForces, ParticleSolver};
use fracseal::Vec3;

/// Relaxation rate fitted from v(t): -ln(1 - v/u) / t at each coupling step.
fn relax(
    s: &mut dyn ParticleSolver,
    k: f64,
    u: Vec3,
    f: Vec3,
    dt: f64,
    sub: usize,
    n: usize,
) -> Vec<(f64, Vec3)> {
    let mut out = Vec::new();
    for i in 0..n {
        let len = s.state().len();
        s.set_coupling(&CouplingForces {
            drag_coefficient: vec![k; len],
            fluid_velocity: vec![u; len],
            explicit_force: vec![f; len],
        })
        .unwrap();
        s.advance(dt, sub).unwrap();
        out.push(((i + 1) as f64 * sub as f64 * dt, s.state().velocity[0]));
    }
    out
}

#[test]
fn particle_relaxes_to_the_fluid_velocity_at_rate_k_over_m() {
    let m = baseline().sphere_mass(R);
    let tau = 1e-5; // m / K
    let k = m / tau;
    let dt = 1e-8;
    let setup = small_box(dt, Vec3::zeros());
    let (mut s, _dir) = liggghts_on(&setup);
    s.insert(&[particle(1, Vec3::zeros(), Vec3::zeros(), R)])
        .unwrap();
    let u = Vec3::new(0.2, -0.1, 0.05);
    // 100 sub-steps per coupling step, 30 coupling steps = 3 tau.
    let hist = relax(&mut s, k, u, Vec3::zeros(), dt, 100, 30);
    let mut worst: f64 = 0.0;
    for &(t, v) in &hist[4..] {
        for c in 0..3 {
            let rate = -(1.0 - v[c] / u[c]).ln() / t;
            worst = worst.max((rate * tau - 1.0).abs());
        }
    }
    let (t, v) = hist[hist.len() - 1];
    println!(
        "drag: v({t:.1e}) = {v:?}, analytic {:?}, worst rate error {:.3} %",
        u * (1.0 - (-t / tau).exp()),
        100.0 * worst
    );
    // The first coupling step starts from the force of the end of the previous run (pre no),
    // half a sub-step late; from the 5th step on, the fitted rate is within 0.1 %.
    assert!(worst < 1e-3, "rate error {worst}");
}

#[test]
fn explicit_force_adds_a_constant_acceleration() {
    // With K = 0, F alone: v = F t / m exactly (constant force, velocity Verlet).
    let m = baseline().sphere_mass(R);
    let dt = 1e-8;
    let setup = small_box(dt, Vec3::zeros());
    let (mut s, _dir) = liggghts_on(&setup);
    s.insert(&[particle(7, Vec3::zeros(), Vec3::zeros(), R)])
        .unwrap();
    let f = Vec3::new(0.0, 0.0, 1e-6); // 20 m/s2
    let hist = relax(&mut s, 0.0, Vec3::zeros(), f, dt, 100, 10);
    let (t, v) = hist[hist.len() - 1];
    let expected = f.z / m * t;
    println!(
        "explicit force: v_z = {:.6e}, F t / m = {expected:.6e}",
        v.z
    );
    // The very first half-kick of the first run used zero force (the pre-yes set-up ran before
    // the first block), so allow half a sub-step in 1000.
    assert!((v.z / expected - 1.0).abs() < 1e-3);
    assert!(v.x.abs() < 1e-15 && v.y.abs() < 1e-15);
}

#[test]
fn native_relaxes_at_the_same_rate() {
    let m = baseline().sphere_mass(R);
    let tau = 1e-5;
    let k = m / tau;
    let dt = 1e-8;
    let setup = small_box(dt, Vec3::zeros());
    let u = Vec3::new(0.2, -0.1, 0.05);
    let rate = |s: &mut dyn ParticleSolver| {
        s.insert(&[particle(1, Vec3::zeros(), Vec3::zeros(), R)])
            .unwrap();
        let hist = relax(s, k, u, Vec3::zeros(), dt, 100, 30);
        // Least-squares slope of -ln(1 - v_x/u_x) against t, through the origin.
        let (num, den) = hist.iter().fold((0.0, 0.0), |(a, b), &(t, v)| {
            (a + t * -(1.0 - v.x / u.x).ln(), b + t * t)
        });
        num / den
    };
    let (mut lig, _dir) = liggghts_on(&setup);
    let rl = rate(&mut lig);
    let rn = rate(&mut native_on(&setup));
    println!(
        "drag rate: LIGGGHTS {rl:.2} 1/s, native {rn:.2} 1/s ({:+.4} %), K/m {:.2} 1/s",
        100.0 * (rn / rl - 1.0),
        1.0 / tau
    );
    assert!((rn / rl - 1.0).abs() < 0.01);
    assert!((rl * tau - 1.0).abs() < 0.01);
}
