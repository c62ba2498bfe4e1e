//! Head-on collisions of the native DEM against Hertz: restitution and contact duration, for a
//! particle pair and a particle on a wall (DESIGN.md sections 3 and 6).
//!
//! The contact starts and ends where the overlap changes sign, found by linear interpolation
//! between steps. Hertz's elastic duration is 2.87 (m*^2 / (R* E*^2 v))^(1/5) with v the
//! relative normal speed; the LIGGGHTS damping (gamma ~ sqrt(S_n m*)) with e = 0.5 lengthens it
//! by 1.0934.

use fracseal::geometry::walls::box_walls;
use fracseal::particles::native::{NativeDem, NativeDemSettings};
use fracseal::particles::{NewParticle, ParticleSolver};
use fracseal::physics::contact::{hertz_contact_time, pair_effective, Material};
use fracseal::Vec3;

mod support;
use support::R;
/// Duration factor of the damped contact at e = 0.5 relative to Hertz's elastic one.
const DAMPED_FACTOR_E05: f64 = 1.0934;

fn material(e: f64) -> Material {
    support::baseline_with_restitution(e)
}

#[derive(Debug, Clone, Copy)]
struct Impact {
    restitution: f64,
    duration: f64,
    expected_duration: f64,
}

impl Impact {
    fn restitution_error(&self, e: f64) -> f64 {
        self.restitution / e - 1.0
    }
    fn duration_error(&self) -> f64 {
        self.duration / self.expected_duration - 1.0
    }
}

/// Two equal spheres approaching at `v` each (relative speed 2 v), or one sphere hitting a
/// wall at `v` when `wall`.
fn impact(e: f64, v: f64, dt: f64, wall: bool) -> Impact {
    impact_at(e, v, dt, wall, 0.0)
}

/// `phase` in [0, 1) shifts where the contact starts within a step.
fn impact_at(e: f64, v: f64, dt: f64, wall: bool, phase: f64) -> Impact {
    let mat = material(e);
    let mut s = NativeDemSettings::new(mat);
    s.friction = 0.6;
    let gap = (3.0 + phase) * v * dt;
    let m = mat.sphere_mass(R);
    let (v_rel, r_eff, m_eff);
    let mut dem;
    if wall {
        s.walls = box_walls(Vec3::new(-1e-3, -1e-3, 0.0), Vec3::new(2e-3, 2e-3, 2e-3));
        dem = NativeDem::new(s).unwrap();
        dem.insert(&[NewParticle {
            component: 0,
            id: 1,
            position: Vec3::new(0.0, 0.0, R + gap),
            velocity: Vec3::new(0.0, 0.0, -v),
            radius: R,
        }])
        .unwrap();
        (v_rel, r_eff, m_eff) = (v, R, m);
    } else {
        dem = NativeDem::new(s).unwrap();
        dem.insert(&[
            NewParticle {
                component: 0,
                id: 1,
                position: Vec3::new(-R - 0.5 * gap, 0.0, 0.0),
                velocity: Vec3::new(v, 0.0, 0.0),
                radius: R,
            },
            NewParticle {
                component: 0,
                id: 2,
                position: Vec3::new(R + 0.5 * gap, 0.0, 0.0),
                velocity: Vec3::new(-v, 0.0, 0.0),
                radius: R,
            },
        ])
        .unwrap();
        let (re, me) = pair_effective(R, R, m, m);
        (v_rel, r_eff, m_eff) = (2.0 * v, re, me);
    }
    // The gap (negative in contact), whatever the order of the state.
    let gap = move |s: &dyn ParticleSolver| -> f64 {
        let st = s.state();
        if wall {
            st.position[0].z - R
        } else {
            let (a, b) = if st.id[0] == 1 { (0, 1) } else { (1, 0) };
            st.position[b].x - st.position[a].x - 2.0 * R
        }
    };
    let max_steps = (20.0 * hertz_contact_time(m_eff, r_eff, mat.effective_youngs(), v_rel) / dt)
        as usize
        + 100;
    // One step at a time; the state after the step that ends the contact is free flight.
    let i = support::liggghts::measure_impact(&mut dem, dt, 1, max_steps, &gap);
    // Relative normal speed after the contact (positive when separating).
    let v_out = if wall {
        i.velocity[0].z
    } else {
        i.velocity[1].x - i.velocity[0].x
    };
    let elastic = hertz_contact_time(m_eff, r_eff, mat.effective_youngs(), v_rel);
    Impact {
        restitution: v_out / v_rel,
        duration: i.contact_time,
        expected_duration: if e < 1.0 {
            assert_eq!(e, 0.5, "the damped factor is for e = 0.5");
            DAMPED_FACTOR_E05 * elastic
        } else {
            elastic
        },
    }
}

fn rayleigh() -> f64 {
    material(0.5).rayleigh_time(R)
}

fn check(wall: bool) {
    let what = if wall { "wall" } else { "pair" };
    for v in [1.0, 0.1] {
        for e in [1.0, 0.5] {
            let dt = 1e-8;
            let i = impact(e, v, dt, wall);
            println!(
                "{what} v={v} m/s e={e} dt={dt:.0e}: restitution {:.5} ({:+.3} %), duration {:.4e} s vs {:.4e} s ({:+.3} %)",
                i.restitution,
                100.0 * i.restitution_error(e),
                i.duration,
                i.expected_duration,
                100.0 * i.duration_error()
            );
            assert!(
                i.restitution_error(e).abs() < 0.01,
                "{what} v={v} e={e}: restitution {} vs {e}",
                i.restitution
            );
            assert!(
                i.duration_error().abs() < 0.01,
                "{what} v={v} e={e}: duration {} vs {}",
                i.duration,
                i.expected_duration
            );
        }
    }
}

#[test]
fn pair_collision_matches_hertz() {
    check(false);
}

#[test]
fn wall_collision_matches_hertz() {
    check(true);
}

/// The errors at the production step and at fractions of the Rayleigh time, printed: the
/// automatic step's default fraction (case::DEFAULT_RAYLEIGH_FRACTION) is chosen from these.
/// Each figure is the worst over five positions of the contact start within a step.
#[test]
fn step_size_study() {
    let t_r = rayleigh();
    println!("Rayleigh time {t_r:.4e} s; worst error over 5 start phases");
    let mut steps: Vec<(String, f64)> = vec![("1e-9 s".into(), 1e-9), ("1e-7 s".into(), 1e-7)];
    for f in [0.2, 0.25, 0.3, 0.35, 0.4, 0.5] {
        steps.push((format!("{f} t_R"), f * t_r));
    }
    let worst = |e: f64, v: f64, dt: f64, wall: bool| -> (f64, f64) {
        let mut w = (0.0f64, 0.0f64);
        for k in 0..5 {
            let i = impact_at(e, v, dt, wall, 0.2 * k as f64);
            // Sanity only: the step is below the Rayleigh time, so nothing blows up.
            assert!(i.restitution > 0.0 && i.restitution < 1.2, "{i:?}");
            assert!(i.duration_error().abs() < 0.5, "{i:?}");
            if i.restitution_error(e).abs() > w.0.abs() {
                w.0 = i.restitution_error(e);
            }
            if i.duration_error().abs() > w.1.abs() {
                w.1 = i.duration_error();
            }
        }
        w
    };
    for wall in [false, true] {
        let what = if wall { "wall" } else { "pair" };
        for (label, dt) in &steps {
            for v in [1.0, 0.1] {
                let mut row = format!("{what} {label:>8} ({dt:.2e} s) v={v:>3}:");
                for e in [1.0, 0.5] {
                    let (re, de) = worst(e, v, *dt, wall);
                    row += &format!(
                        "  e={e}: rest {:+6.2} % dur {:+6.2} %",
                        100.0 * re,
                        100.0 * de
                    );
                }
                println!("{row}");
            }
        }
    }
    // The default fraction must keep the 1 m/s collisions within 2 %.
    let dt = fracseal::case::DEFAULT_RAYLEIGH_FRACTION * t_r;
    for wall in [false, true] {
        for e in [1.0, 0.5] {
            let (re, de) = worst(e, 1.0, dt, wall);
            assert!(
                re.abs() < 0.02 && de.abs() < 0.02,
                "default fraction: wall {wall} e {e}: restitution {re:+.4}, duration {de:+.4}"
            );
        }
    }
}

/// Two spheres of different sizes (a blend's pair: R and 2 R, one material) head-on: the
/// restitution within 1 % of the set one and the duration within 1 % of Hertz's at the pair's
/// R* and m* (elastic, and damped at e = 0.5), as for equal spheres.
#[test]
fn two_sizes_collide_as_hertz_says() {
    for e in [1.0, 0.5] {
        let mat = material(e);
        let (r1, r2) = (R, 2.0 * R);
        let (m1, m2) = (mat.sphere_mass(r1), mat.sphere_mass(r2));
        let (v1, v2) = (0.5, -0.5);
        let dt = 1e-8;
        let gap = 3.0 * (v1 - v2) * dt;
        let mut dem = NativeDem::new(NativeDemSettings::new(mat)).unwrap();
        dem.insert(&[
            NewParticle {
                component: 0,
                id: 1,
                position: Vec3::new(-r1 - 0.5 * gap, 0.0, 0.0),
                velocity: Vec3::new(v1, 0.0, 0.0),
                radius: r1,
            },
            NewParticle {
                component: 0,
                id: 2,
                position: Vec3::new(r2 + 0.5 * gap, 0.0, 0.0),
                velocity: Vec3::new(v2, 0.0, 0.0),
                radius: r2,
            },
        ])
        .unwrap();
        let gap = move |s: &dyn ParticleSolver| -> f64 {
            let st = s.state();
            let (a, b) = if st.id[0] == 1 { (0, 1) } else { (1, 0) };
            st.position[b].x - st.position[a].x - r1 - r2
        };
        let (r_eff, m_eff) = pair_effective(r1, r2, m1, m2);
        let v_rel = v1 - v2;
        let elastic = hertz_contact_time(m_eff, r_eff, mat.effective_youngs(), v_rel);
        let max_steps = (20.0 * elastic / dt) as usize + 100;
        let i = support::liggghts::measure_impact(&mut dem, dt, 1, max_steps, &gap);
        let restitution = (i.velocity[1].x - i.velocity[0].x) / v_rel;
        let expected = if e < 1.0 {
            DAMPED_FACTOR_E05 * elastic
        } else {
            elastic
        };
        // Momentum: the pair's is kept (the forces are equal and opposite).
        let p_after = m1 * i.velocity[0].x + m2 * i.velocity[1].x;
        let p_before = m1 * v1 + m2 * v2;
        println!(
            "R and 2R, e = {e}: restitution {restitution:.5}, duration {:.4e} s vs {expected:.4e} s ({:+.3} %), momentum {:+.2e} of m2 v",
            i.contact_time,
            100.0 * (i.contact_time / expected - 1.0),
            (p_after - p_before) / (m2 * v1)
        );
        assert!(
            (restitution / e - 1.0).abs() < 0.01,
            "restitution {restitution} vs {e}"
        );
        assert!(
            (i.contact_time / expected - 1.0).abs() < 0.01,
            "duration {} vs {expected}",
            i.contact_time
        );
        assert!(((p_after - p_before) / (m2 * v1)).abs() < 1e-9, "momentum");
    }
}
