//! The semi-implicit coupling drag of the native DEM: K (u - v) + F applied at every sub-step,
//! implicit in each half kick, v' = (v + h (F + K u)/m) / (1 + h K/m).
//! - For dt << m/K the particle relaxes to u exponentially with time constant m/K (the scheme's
//!   rate is K/m (1 - dt K/(4 m) + ...), 0.25 % slow at dt = m/(100 K)).
//! - For dt >> m/K it stays stable and approaches u + F/K monotonically.

use fracseal::particles::native::{NativeDem, NativeDemSettings};
use fracseal::particles::{CouplingForces, NewParticle, ParticleSolver};
use fracseal::Vec3;

mod support;
use support::R;

fn particle(k: f64, u: Vec3, f: Vec3) -> (NativeDem, f64) {
    let mat = support::baseline();
    let mut dem = NativeDem::new(NativeDemSettings::new(mat)).unwrap();
    dem.insert(&[NewParticle {
        component: 0,
        id: 3,
        position: Vec3::zeros(),
        velocity: Vec3::zeros(),
        radius: R,
    }])
    .unwrap();
    dem.set_coupling(&CouplingForces {
        drag_coefficient: vec![k],
        fluid_velocity: vec![u],
        explicit_force: vec![f],
    })
    .unwrap();
    (dem, mat.sphere_mass(R))
}

#[test]
fn relaxes_to_the_fluid_velocity_with_time_constant_m_over_k() {
    // The Stokes drag of the baseline particle in 10 mPa s: K = 3 pi mu d.
    let k = 3.0 * std::f64::consts::PI * 0.01 * 2.0 * R;
    let u = Vec3::new(1.0, -0.5, 0.25);
    let (mut dem, m) = particle(k, u, Vec3::zeros());
    let tau = m / k;
    let dt = tau / 100.0;
    let mut worst: f64 = 0.0;
    for j in 1..=5 {
        // Advance in coupling-sized chunks of 20 sub-steps, as the coupler would.
        for _ in 0..5 {
            dem.advance(dt, 20).unwrap();
        }
        let t = j as f64 * tau;
        let v = dem.state().velocity[0];
        for c in 0..3 {
            let tau_measured = -t / (1.0 - v[c] / u[c]).ln();
            worst = worst.max((tau_measured / tau - 1.0).abs());
        }
        println!(
            "t = {j} tau: v/u = {:.6} (exact {:.6}), tau measured / tau - 1 = {:+.4} %",
            v.x / u.x,
            1.0 - (-(j as f64)).exp(),
            100.0 * (-t / (1.0 - v.x / u.x).ln() / tau - 1.0)
        );
    }
    assert!(worst < 0.005, "time constant off by {:.3} %", 100.0 * worst);
}

#[test]
fn stable_far_above_the_relaxation_time() {
    let k = 1e-3;
    let u = Vec3::new(0.3, 0.0, 0.0);
    let f = Vec3::new(0.0, 0.0, 2e-4);
    let (mut dem, m) = particle(k, u, f);
    let tau = m / k;
    let dt = 100.0 * tau;
    let target = u + f / k;
    let mut prev = (dem.state().velocity[0] - target).norm();
    for step in 0..10 {
        dem.advance(dt, 1).unwrap();
        let gap = (dem.state().velocity[0] - target).norm();
        println!("dt = 100 tau, step {step}: |v - (u + F/K)| = {gap:.3e}");
        assert!(
            gap < prev || gap < 1e-15,
            "not monotonic: {gap} after {prev}"
        );
        // No overshoot: every component stays between its start (0) and the target.
        let v = dem.state().velocity[0];
        for c in 0..3 {
            assert!(v[c] * target[c] >= 0.0 && v[c].abs() <= target[c].abs() * (1.0 + 1e-12));
        }
        prev = gap;
    }
    assert!(prev < 1e-6 * target.norm());
}
