//! The tangential spring of the Hertz-Mindlin history model: a sphere resting on a wall under
//! gravity, given a small tangential velocity below slip, oscillates on its tangential spring.
//!
//! The coupled translation + rotation mode. The contact point moves by s = x - R theta_y; the
//! tangential force F = -k_t s - gamma_t s' acts on the centre (m x'' = F) and, through the lever
//! arm R, on the rotation (I theta_y'' = -R F, I = 2/5 m R^2). So
//!   s'' = F (1/m + R^2/I) = 3.5 F / m, i.e. s'' + (3.5 gamma_t / m) s' + (3.5 k_t / m) s = 0:
//! undamped w0 = sqrt(3.5 k_t / m), decay rate delta = 1.75 gamma_t / m, damped
//! w_d = sqrt(w0^2 - delta^2), with k_t and gamma_t at the static overlap (m* = m for a wall).
//! A Coulomb-only model has no spring, hence no oscillation: the contact point would just stop.

use fracseal::geometry::Plane;
use fracseal::particles::native::{NativeDem, NativeDemSettings};
use fracseal::particles::{NewParticle, ParticleSolver};
use fracseal::physics::contact::HertzMindlin;
use fracseal::Vec3;
use std::f64::consts::PI;

mod support;
use support::R;
const G: f64 = 9.81;

fn run(e: f64, v0: f64, dt: f64) -> (f64, f64, f64, f64) {
    let mat = support::baseline_with_restitution(e);
    let m = mat.sphere_mass(R);
    let mut s = NativeDemSettings::new(mat);
    s.wall_friction = 0.6;
    s.gravity = Vec3::new(0.0, 0.0, -G);
    s.walls = vec![Plane::new(Vec3::zeros(), Vec3::z(), "floor")];
    let e_eff = mat.effective_youngs();
    let dn = (m * G / (4.0 / 3.0 * e_eff * R.sqrt())).powf(2.0 / 3.0);
    let c = HertzMindlin::at_overlap(dn, R, m, e_eff, mat.effective_shear(), mat.damping_beta());
    let w0 = (3.5 * c.kt / m).sqrt();
    let delta = 1.75 * c.gamma_t / m;
    let wd = (w0 * w0 - delta * delta).sqrt();
    // Below slip: the spring's peak force k_t v0 / w0 stays under mu m g.
    assert!(c.kt * v0 / w0 < 0.1 * 0.6 * m * G);

    let mut dem = NativeDem::new(s).unwrap();
    dem.insert(&[NewParticle {
        component: 0,
        id: 1,
        position: Vec3::new(0.0, 0.0, R - dn),
        velocity: Vec3::new(v0, 0.0, 0.0),
        radius: R,
    }])
    .unwrap();
    // Contact-point velocity s' = v_x - R w_y: zero crossings are half a damped period apart,
    // and |s'| peaks shrink by exp(-delta T_d / 2) from one half period to the next.
    let t_d = 2.0 * PI / wd;
    let n = (3.0 * t_d / dt) as usize;
    let mut crossings = Vec::new();
    let mut peaks = Vec::new();
    let mut peak: f64 = v0;
    let mut prev = v0;
    for k in 1..=n {
        dem.advance(dt, 1).unwrap();
        let st = dem.state();
        let sv = st.velocity[0].x - R * st.omega[0].y;
        if (prev > 0.0) != (sv > 0.0) {
            crossings.push((k - 1) as f64 * dt + dt * prev / (prev - sv));
            peaks.push(peak);
            peak = 0.0;
        }
        if sv.abs() > peak.abs() {
            peak = sv;
        }
        prev = sv;
    }
    assert!(crossings.len() >= 5, "{} zero crossings", crossings.len());
    // Period from crossings 1..5 (two full periods).
    let period = (crossings[4] - crossings[0]) / 2.0;
    // Decay from the peaks between crossings (peaks[k] precedes crossing k).
    let decay = (peaks[1].abs() / peaks[3].abs()).ln() / (crossings[3] - crossings[1]);
    println!(
        "e={e}: k_t {:.4e} N/m, gamma_t {:.4e} kg/s, w0 {w0:.5e}, delta {delta:.5e}, zeta {:.3}",
        c.kt,
        c.gamma_t,
        delta / w0
    );
    (period, t_d, decay, delta)
}

#[test]
fn damped_tangential_oscillation_period() {
    for e in [0.5, 0.9, 1.0] {
        let (period, expected, decay, delta) = run(e, 1e-6, 1e-9);
        let err = period / expected - 1.0;
        println!(
            "e={e}: damped period {period:.5e} s vs {expected:.5e} s ({:+.3} %); decay rate {decay:.4e} vs {delta:.4e} 1/s",
            100.0 * err
        );
        assert!(err.abs() < 0.02, "period error {err}");
        if delta > 0.0 {
            let derr = decay / delta - 1.0;
            println!("e={e}: decay rate error {:+.3} %", 100.0 * derr);
            assert!(derr.abs() < 0.05, "decay error {derr}");
        }
    }
}

#[test]
fn period_at_the_production_step() {
    let (period, expected, _, _) = run(0.5, 1e-6, 1e-7);
    let err = period / expected - 1.0;
    println!(
        "e=0.5, dt=1e-7: damped period {period:.5e} s vs {expected:.5e} s ({:+.3} %)",
        100.0 * err
    );
    assert!(err.abs() < 0.02);
}
