//! The native DEM's rolling friction (`particles.rolling_friction`, LIGGGHTS's `rolling_friction
//! cdt`: a torque mu_r |F_n| R* against the relative spin) against its analytic effect on a
//! sphere launched sliding along a horizontal wall under gravity:
//! - while it slides, sliding friction spins it up at (5/2) mu g / R and the rolling torque
//!   takes (5/2) mu_r g / R off that: after a time t the spin is (5/2) mu_r g t / R lower than
//!   without rolling friction;
//! - once it rolls without slip, the rolling torque brakes it at (5/7) mu_r g (the sliding
//!   friction holding the contact point at rest: m a = -F, (2/5) m R a / R = F - mu_r m g),
//!   where without rolling friction it rolls on at a constant speed.

use fracseal::geometry::Plane;
use fracseal::particles::native::{NativeDem, NativeDemSettings};
use fracseal::particles::{NewParticle, ParticleSolver};
use fracseal::Vec3;

mod support;
use support::R;
const G: f64 = 9.81;
const MU: f64 = 0.6;
const DT: f64 = 1e-7;
const V0: f64 = 0.1;

/// A sphere at its static overlap on the wall z = 0, sliding along x at V0, no spin.
fn launched(mu_roll: f64) -> NativeDem {
    let mat = support::baseline();
    let mut s = NativeDemSettings::new(mat);
    s.wall_friction = MU;
    s.rolling_friction = mu_roll;
    s.gravity = Vec3::new(0.0, 0.0, -G);
    s.walls = vec![Plane::new(Vec3::zeros(), Vec3::z(), "floor")];
    let m = mat.sphere_mass(R);
    let dn = (m * G / (4.0 / 3.0 * mat.effective_youngs() * R.sqrt())).powf(2.0 / 3.0);
    let mut dem = NativeDem::new(s).unwrap();
    dem.insert(&[NewParticle {
        component: 0,
        id: 1,
        position: Vec3::new(0.0, 0.0, R - dn),
        velocity: Vec3::new(V0, 0.0, 0.0),
        radius: R,
    }])
    .unwrap();
    dem
}

fn advance_to(dem: &mut NativeDem, t: &mut f64, to: f64) {
    let n = ((to - *t) / DT).round() as usize;
    dem.advance(DT, n).unwrap();
    *t += n as f64 * DT;
}

#[test]
fn rolling_friction_slows_the_spin_up_by_its_torque() {
    let mu_r = 0.05;
    let t_end = 1e-3; // well inside the sliding phase (it ends near 2 V0 / (7 mu g) = 4.9 ms)
    let spin = |mu_roll: f64| {
        let mut dem = launched(mu_roll);
        let mut t = 0.0;
        advance_to(&mut dem, &mut t, t_end);
        let st = dem.state();
        assert!(
            st.velocity[0].x - R * st.omega[0].y > 0.01,
            "no longer sliding"
        );
        st.omega[0].y
    };
    let (w0, w1) = (spin(0.0), spin(mu_r));
    let expected = 2.5 * mu_r * G * t_end / R;
    println!(
        "spin after {t_end} s: {w0:.3} rad/s without, {w1:.3} with mu_r = {mu_r}: {:.4} less, (5/2) mu_r g t / R = {expected:.4}",
        w0 - w1
    );
    assert!(w0 > 0.0);
    // Measured 0.005 %: the torque is applied exactly; 0.5 % leaves room for the wall
    // spring's start-up.
    assert!(((w0 - w1) / expected - 1.0).abs() < 0.005);
}

#[test]
fn a_rolling_sphere_is_braked_at_five_sevenths_mu_r_g() {
    let mu_r = 0.05;
    // Rolling from about 5 ms; measured over 8..18 ms.
    let braking = |mu_roll: f64| {
        let mut dem = launched(mu_roll);
        let mut t = 0.0;
        advance_to(&mut dem, &mut t, 8e-3);
        let v1 = dem.state().velocity[0].x;
        let slip = v1 - R * dem.state().omega[0].y;
        assert!(
            slip.abs() < 1e-4 * v1,
            "still slipping at 8 ms: {slip:e} m/s"
        );
        advance_to(&mut dem, &mut t, 18e-3);
        let v2 = dem.state().velocity[0].x;
        assert!(v2 > 0.0, "stopped");
        (v2 - v1) / 10e-3
    };
    let (free, braked) = (braking(0.0), braking(mu_r));
    let expected = -5.0 / 7.0 * mu_r * G;
    println!(
        "rolling: a = {free:.2e} m/s2 without, {braked:.5} with mu_r = {mu_r}; -(5/7) mu_r g = {expected:.5} ({:+.2} %)",
        100.0 * (braked / expected - 1.0)
    );
    assert!(
        free.abs() < 0.01 * expected.abs(),
        "a free roll slows: {free}"
    );
    assert!((braked / expected - 1.0).abs() < 0.005);
}
