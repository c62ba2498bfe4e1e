//! Blends of several materials (issue 35): a collision of two particles of different
//! materials and sizes, and of each material on a wall of a third, against Hertz at the pair's
//! effective modulus (1/E* = (1 - nu_a^2)/E_a + (1 - nu_b^2)/E_b), radius and mass, and the
//! pair's restitution (the mixing rule's mean of the two materials' own), on the native DEM and
//! on LIGGGHTS through its generated `peratomtype`/`peratomtypepair` input; the tolerances of
//! tests/liggghts_collisions.rs (restitution within 1 %, contact time within 2 % of the damped
//! Hertz reference, and the two backends within 1 % and 2 % of each other).

mod support;
use support::liggghts::*;
use support::R;

use fracseal::particles::liggghts::{Friction, Setup};
use fracseal::particles::{NewParticle, ParticleSolver};
use fracseal::physics::contact::{pair_effective, Material};
use fracseal::physics::materials::{mix, MaterialTable, PairProperties};
use fracseal::Vec3;

const DT: f64 = 1e-9;

/// A stiff dense material (a ground carbonate) and a soft light one (graphite-like), and walls
/// of a third modulus.
fn table() -> MaterialTable {
    let a = Material {
        youngs_modulus: 70e9,
        poisson_ratio: 0.3,
        restitution: 0.4,
        density: 2700.0,
    };
    let b = Material {
        youngs_modulus: 10e9,
        poisson_ratio: 0.2,
        restitution: 0.6,
        density: 2200.0,
    };
    let wall = Material {
        youngs_modulus: 30e9,
        poisson_ratio: 0.25,
        ..a
    };
    let own = |m: &Material| PairProperties {
        friction: 0.5,
        restitution: m.restitution,
        rolling_friction: 0.0,
    };
    let ab = PairProperties {
        restitution: mix(a.restitution, b.restitution),
        ..own(&a)
    };
    MaterialTable {
        names: vec!["carbonate".into(), "graphite".into()],
        materials: vec![a, b],
        wall,
        pairs: vec![own(&a), ab, ab, own(&b)],
        wall_pairs: vec![own(&a), own(&b)],
    }
}

fn setup() -> Setup {
    let t = table();
    let size = 4e-3;
    let mut s = Setup::closed_box(
        Vec3::repeat(-0.5 * size),
        Vec3::repeat(size),
        t.materials[0],
        DT,
        2.0 * R,
    )
    .with_friction(Friction {
        particle: 0.5,
        wall: 0.5,
    })
    .with_gravity(Vec3::zeros());
    s.blend = Some(t);
    s
}

fn pct(a: f64, b: f64) -> f64 {
    100.0 * (a / b - 1.0)
}

/// Particle 1 (carbonate, R) and particle 2 (graphite, 2R) closing head-on at `v` each.
fn head_on_two(s: &mut dyn ParticleSolver, v: f64) -> Impact {
    let (r1, r2) = (R, 2.0 * R);
    let gap0 = 3.0 * 2.0 * v * DT;
    let mk = |id, x, vx, r, component| NewParticle {
        id,
        position: Vec3::new(x, 0.0, 0.0),
        velocity: Vec3::new(vx, 0.0, 0.0),
        radius: r,
        component,
    };
    s.insert(&[
        mk(1, -r1 - 0.5 * gap0, v, r1, 0),
        mk(2, r2 + 0.5 * gap0, -v, r2, 1),
    ])
    .unwrap();
    let gap = move |s: &dyn ParticleSolver| {
        let st = s.state();
        let (a, b) = (index(&st, 1), index(&st, 2));
        st.position[b].x - st.position[a].x - r1 - r2
    };
    measure_impact(s, DT, 1, 200_000, &gap)
}

#[test]
fn two_materials_collide_as_hertz_says_on_both_backends() {
    let t = table();
    let (a, b) = (t.materials[0], t.materials[1]);
    let v = 0.5;
    let (r1, r2) = (R, 2.0 * R);
    let (m1, m2) = (a.sphere_mass(r1), b.sphere_mass(r2));
    let (r_eff, m_eff) = pair_effective(r1, r2, m1, m2);
    let e_pair = t.pair(0, 1).restitution;
    assert_eq!(e_pair, 0.5, "the mixing rule's mean of 0.4 and 0.6");
    let e_eff = MaterialTable::effective_youngs(&a, &b);
    let (t_ref, e_ref, _) =
        hertz_normal_reference(m_eff, r_eff, e_eff, t.pair(0, 1).damping_beta(), 2.0 * v);
    let mut results = Vec::new();
    for backend in ["native", "liggghts"] {
        let imp = if backend == "native" {
            head_on_two(&mut native_on(&setup()), v)
        } else {
            let (mut s, _dir) = liggghts_on(&setup());
            head_on_two(&mut s, v)
        };
        let e = (imp.velocity[1].x - imp.velocity[0].x) / (2.0 * v);
        let p = m1 * imp.velocity[0].x + m2 * imp.velocity[1].x;
        println!(
            "{backend}: carbonate R on graphite 2R: restitution {e:.5} ({:+.3} % of {e_pair}; reference {e_ref:.5}), contact {:.4e} s against {t_ref:.4e} s ({:+.3} %), momentum {:+.1e} of m2 v",
            pct(e, e_pair),
            imp.contact_time,
            pct(imp.contact_time, t_ref),
            (p - (m1 - m2) * v) / (m2 * v)
        );
        assert!(pct(e, e_pair).abs() < 1.0, "{backend}: restitution {e}");
        assert!(
            pct(imp.contact_time, t_ref).abs() < 2.0,
            "{backend}: duration"
        );
        assert!(
            ((p - (m1 - m2) * v) / (m2 * v)).abs() < 1e-6,
            "{backend}: momentum"
        );
        results.push(imp);
    }
    let (n, l) = (&results[0], &results[1]);
    println!(
        "native against LIGGGHTS: rebound {:+.3} % and {:+.3} %, contact {:+.3} %",
        pct(n.velocity[0].x, l.velocity[0].x),
        pct(n.velocity[1].x, l.velocity[1].x),
        pct(n.contact_time, l.contact_time)
    );
    assert!(pct(n.velocity[1].x, l.velocity[1].x).abs() < 1.0);
    assert!(pct(n.contact_time, l.contact_time).abs() < 2.0);
}

#[test]
fn each_material_rebounds_from_a_wall_of_its_own_as_hertz_says() {
    let t = table();
    let v = 0.5;
    for (k, m) in t.materials.iter().enumerate() {
        let mass = m.sphere_mass(R);
        let e_eff = MaterialTable::effective_youngs(m, &t.wall);
        let (t_ref, _, _) =
            hertz_normal_reference(mass, R, e_eff, t.wall_pairs[k].damping_beta(), v);
        for backend in ["native", "liggghts"] {
            let run = |s: &mut dyn ParticleSolver| {
                // Towards the -x wall of the box, just clear of it.
                let x0 = -2e-3 + R + 3.0 * v * DT;
                s.insert(&[NewParticle {
                    id: 1,
                    position: Vec3::new(x0, 0.0, 0.0),
                    velocity: Vec3::new(-v, 0.0, 0.0),
                    radius: R,
                    component: k as u8,
                }])
                .unwrap();
                let gap = |s: &dyn ParticleSolver| s.state().position[0].x - R + 2e-3;
                measure_impact(s, DT, 1, 200_000, &gap)
            };
            let imp = if backend == "native" {
                run(&mut native_on(&setup()))
            } else {
                let (mut s, _dir) = liggghts_on(&setup());
                run(&mut s)
            };
            let e = imp.velocity[0].x / v;
            let want = t.wall_pairs[k].restitution;
            println!(
                "{backend}: {} on the wall: restitution {e:.5} ({:+.3} % of {want}), contact {:.4e} s against {t_ref:.4e} s ({:+.3} %)",
                t.names[k],
                pct(e, want),
                imp.contact_time,
                pct(imp.contact_time, t_ref)
            );
            assert!(
                pct(e, want).abs() < 1.0,
                "{backend} {}: restitution",
                t.names[k]
            );
            assert!(
                pct(imp.contact_time, t_ref).abs() < 2.0,
                "{backend}: duration"
            );
        }
    }
}

/// The two-material CI case (cases/wedge-ci-two-materials.toml) through the binary: with
/// sleeping on, one thread and two (every pass parallel) give the same bytes (time series and
/// particle VTK files, which carry each particle's `component`; the side view coloured by
/// component names them); the run stopped at 3 fracture
/// volumes and resumed on two threads to 6 equals the run to 6 from the start; the seal's
/// component shares sum to 1.
#[test]
fn a_two_material_blend_sleeps_resumes_and_runs_alike_on_any_thread_count() {
    let case = support::results::case_path("wedge-ci-two-materials.toml");
    let dir = tempfile::tempdir().unwrap();
    let run = |args: &[&str], out: &std::path::Path| {
        let o = std::process::Command::new(env!("CARGO_BIN_EXE_fracseal"))
            .env("FRACSEAL_PARALLEL_MIN", "0")
            .args(["run", "--quiet", "--set", "particles.sleep=true"])
            .args(["--set", "particles.sleep_speed=3e-2"])
            .args(args)
            .arg("--out")
            .arg(out)
            .arg(&case)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    };
    let (one, two, part) = (
        dir.path().join("one"),
        dir.path().join("two"),
        dir.path().join("part"),
    );
    run(
        &[
            "--threads",
            "1",
            "--set",
            "output.side_view_colour=component",
        ],
        &one,
    );
    run(&["--threads", "2"], &two);
    run(
        &["--threads", "1", "--set", "time.fracture_volumes=3"],
        &part,
    );
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_fracseal"))
        .env("FRACSEAL_PARALLEL_MIN", "0")
        .args(["run", "--quiet", "--threads", "2", "--resume"])
        .arg(&part)
        .args(["--fracture-volumes", "6"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let read = |d: &std::path::Path, n: &str| std::fs::read(d.join(n)).unwrap();
    assert!(read(&one, "timeseries.csv") == read(&two, "timeseries.csv"));
    assert!(
        read(&one, "timeseries.csv") == read(&part, "timeseries.csv"),
        "the resumed run differs"
    );
    let mut vtk = 0;
    for e in std::fs::read_dir(one.join("vtk")).unwrap() {
        let name = e.unwrap().file_name().to_string_lossy().into_owned();
        if name.starts_with("particles_") {
            let f = format!("vtk/{name}");
            assert!(read(&one, &f) == read(&two, &f), "{f} differs");
            vtk += 1;
        }
    }
    assert!(vtk > 3);
    let last = std::fs::read_to_string(
        one.join("vtk")
            .join(format!("particles_{:05}.vtp", vtk - 1)),
    )
    .unwrap();
    assert!(last.contains("Name=\"component\""), "no component array");
    let view = std::fs::read_to_string(one.join("side-view.svg")).unwrap();
    assert!(
        view.contains("calcite") && view.contains("graphite"),
        "the side view coloured by component names them"
    );
    let s: serde_json::Value = serde_json::from_slice(&read(&one, "summary.json")).unwrap();
    let asleep = s["particle_steps_asleep_fraction"].as_f64().unwrap();
    let shares = s["seal_component_shares"].as_object().expect("shares");
    let (calcite, graphite) = (
        shares["calcite"].as_f64().unwrap(),
        shares["graphite"].as_f64().unwrap(),
    );
    println!(
        "asleep {:.2} % of the particle-steps; seal {:.3} calcite, {:.3} graphite by volume; sealed {}",
        100.0 * asleep,
        calcite,
        graphite,
        s["sealed"]
    );
    assert!(asleep > 1e-3, "nothing slept");
    assert!((calcite + graphite - 1.0).abs() < 1e-12);
    assert_eq!(s["sealed"], serde_json::json!(true));
}
