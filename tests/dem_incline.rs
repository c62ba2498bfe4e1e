//! A sphere on an inclined wall (the incline is the gravity vector tilted by `a` against a
//! horizontal wall). Measured after the start-up transients (the tangential spring settles in
//! about 20 us; the figures use 1 ms .. 5 ms):
//! - rotation locked: sticks while tan a < mu, slides at g (sin a - mu cos a) above;
//! - free: rolls at (5/7) g sin a while tan a < 3.5 mu, and slides with a spin-up above.

use fracseal::geometry::Plane;
use fracseal::particles::native::{NativeDem, NativeDemSettings};
use fracseal::particles::{NewParticle, ParticleSolver};
use fracseal::physics::contact::Material;
use fracseal::Vec3;

mod support;
use support::R;
const G: f64 = 9.81;
const MU: f64 = 0.6;
const DT: f64 = 1e-7;

fn material() -> Material {
    support::baseline()
}

/// A sphere resting at its static overlap on the wall z = 0 under gravity tilted by `a`.
fn sphere_on_incline(a: f64, lock_rotation: bool) -> NativeDem {
    let mat = material();
    let mut s = NativeDemSettings::new(mat);
    s.wall_friction = MU;
    s.gravity = Vec3::new(G * a.sin(), 0.0, -G * a.cos());
    s.walls = vec![Plane::new(Vec3::zeros(), Vec3::z(), "incline")];
    s.lock_rotation = lock_rotation;
    let m = mat.sphere_mass(R);
    // Hertz: (4/3) E* sqrt(R) dn^1.5 = m g cos a.
    let dn = (m * G * a.cos() / (4.0 / 3.0 * mat.effective_youngs() * R.sqrt())).powf(2.0 / 3.0);
    let mut dem = NativeDem::new(s).unwrap();
    dem.insert(&[NewParticle {
        component: 0,
        id: 7,
        position: Vec3::new(0.0, 0.0, R - dn),
        velocity: Vec3::zeros(),
        radius: R,
    }])
    .unwrap();
    dem
}

/// Down-slope position and velocity at 1 ms and 5 ms; returns (x1, v1, x2, v2).
fn measure(dem: &mut NativeDem) -> (f64, f64, f64, f64) {
    let n1 = (1e-3 / DT).round() as usize;
    let n2 = (4e-3 / DT).round() as usize;
    dem.advance(DT, n1).unwrap();
    let (x1, v1) = (dem.state().position[0].x, dem.state().velocity[0].x);
    dem.advance(DT, n2).unwrap();
    let (x2, v2) = (dem.state().position[0].x, dem.state().velocity[0].x);
    (x1, v1, x2, v2)
}

fn acceleration(a: f64, lock: bool) -> f64 {
    let mut dem = sphere_on_incline(a, lock);
    let (_, v1, _, v2) = measure(&mut dem);
    (v2 - v1) / 4e-3
}

#[test]
fn locked_sphere_sticks_below_the_friction_angle() {
    for ratio in [0.5, 0.9, 0.98] {
        let a = (ratio * MU).atan();
        let mut dem = sphere_on_incline(a, true);
        let (x1, v1, x2, v2) = measure(&mut dem);
        println!(
            "locked, tan a = {ratio} mu: creep {:.3e} m over 4 ms, v {v1:.2e} -> {v2:.2e} m/s",
            x2 - x1
        );
        // A slide would cover 0.5 g (sin a - mu cos a) t^2: at least microns. The spring's
        // stretch is ~1e-11 m.
        assert!((x2 - x1).abs() < 1e-12, "crept {} m", x2 - x1);
        assert!(v2.abs() < 1e-8, "v = {v2}");
    }
}

#[test]
fn locked_sphere_slides_at_coulomb_acceleration() {
    for ratio in [1.1, 1.5, 3.0] {
        let a = (ratio * MU).atan();
        let expected = G * (a.sin() - MU * a.cos());
        let acc = acceleration(a, true);
        let err = acc / expected - 1.0;
        println!(
            "locked, tan a = {ratio} mu: a = {acc:.5} m/s2 vs g (sin a - mu cos a) = {expected:.5} ({:+.3} %)",
            100.0 * err
        );
        assert!(err.abs() < 0.01);
    }
}

#[test]
fn free_sphere_rolls_at_five_sevenths() {
    for tan_a in [0.2, 0.577, 1.0, 0.9 * 3.5 * MU] {
        let a = f64::atan(tan_a);
        let expected = 5.0 / 7.0 * G * a.sin();
        let mut dem = sphere_on_incline(a, false);
        let (_, v1, _, v2) = measure(&mut dem);
        let acc = (v2 - v1) / 4e-3;
        let err = acc / expected - 1.0;
        // Rolling without slip: the contact point is at rest, v = w R.
        let st = dem.state();
        let slip = st.velocity[0].x - R * st.omega[0].y;
        println!(
            "free, tan a = {tan_a:.3} (3.5 mu = {:.2}): a = {acc:.5} m/s2 vs (5/7) g sin a = {expected:.5} ({:+.3} %), slip {slip:.2e} m/s",
            3.5 * MU,
            100.0 * err
        );
        assert!(err.abs() < 0.01);
        assert!(slip.abs() < 1e-6 * v2.abs().max(1e-3));
    }
}

#[test]
fn free_sphere_slides_above_the_rolling_limit() {
    // tan a > 3.5 mu: sliding; the centre accelerates at g (sin a - mu cos a) whatever the spin.
    let a = f64::atan(1.5 * 3.5 * MU);
    let expected = G * (a.sin() - MU * a.cos());
    let acc = acceleration(a, false);
    let err = acc / expected - 1.0;
    println!(
        "free, tan a = {:.2}: a = {acc:.5} vs {expected:.5} ({:+.3} %)",
        a.tan(),
        100.0 * err
    );
    assert!(err.abs() < 0.01);
}
