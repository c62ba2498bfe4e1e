//! `generate`: DIR/liggghts/ for the baseline wedge, with meshes inside the box, and a
//! standalone input that Debian's LIGGGHTS runs as it is (`liggghts -in in.standalone`).

mod support;
use support::liggghts::*;

use fracseal::case::Case;
use fracseal::geometry::walls::wedge_walls;
use fracseal::particles::liggghts::{generate, Setup};
use fracseal::Vec3;
use std::process::Command;

fn stl_vertices(text: &str) -> Vec<Vec3> {
    text.lines()
        .filter_map(|l| l.trim().strip_prefix("vertex "))
        .map(|v| {
            let c: Vec<f64> = v.split_whitespace().map(|x| x.parse().unwrap()).collect();
            Vec3::new(c[0], c[1], c[2])
        })
        .collect()
}

#[test]
fn baseline_wedge_inputs_and_meshes() {
    let case = Case::default();
    let tmp = tempfile::tempdir().unwrap();
    let dir = generate(&case, tmp.path()).unwrap();
    assert_eq!(dir, tmp.path().join("liggghts"));
    let setup = Setup::from_case(&case).unwrap();
    let input = std::fs::read_to_string(dir.join("in.setup")).unwrap();
    for needle in [
        "units           si",
        "atom_style      granular",
        "atom_modify     map array",
        "boundary        f f f",
        "newton          off",
        "communicate     single vel yes",
        "hard_particles  yes",
        "pair_style      gran model hertz tangential history",
        "coefficientFriction peratomtypepair 2 6e-1 6e-1 6e-1 6e-1",
        "youngsModulus peratomtype 7e10 7e10",
        "zplane 0e0",
        "neighbor        ",
    ] {
        assert!(
            input.contains(needle),
            "in.setup lacks `{needle}`:\n{input}"
        );
    }
    let coupling = std::fs::read_to_string(dir.join("in.coupling")).unwrap();
    // The addforce fix precedes every atomfile variable (the fix-index trap).
    let fix_at = coupling
        .find("\nfix             coupling all addforce")
        .unwrap();
    let var_at = coupling.find("\nvariable").unwrap();
    assert!(coupling[var_at..].contains(" atomfile exchange/K.pipe"));
    assert!(fix_at < var_at);

    // Two meshes, one per side: the channel wall (x <= 0) and the fracture face (x >= 0)
    // joined at the inlet bend, every vertex on its plane and inside the box.
    let walls = wedge_walls(&case.fracture);
    let plane = |name: &str| *walls.iter().find(|w| w.name == name).unwrap();
    let mut names = Vec::new();
    for entry in std::fs::read_dir(dir.join("meshes")).unwrap() {
        let path = entry.unwrap().path();
        let name = path.file_stem().unwrap().to_string_lossy().to_string();
        let text = std::fs::read_to_string(&path).unwrap();
        let verts = stl_vertices(&text);
        assert!(
            verts.len() >= 6 && verts.len() <= 24,
            "coarse: {} vertices",
            verts.len()
        );
        let sign = if name == "side_plus" { "+" } else { "-" };
        let (face, channel) = (
            plane(&format!("face{sign}")),
            plane(&format!("channel{sign}")),
        );
        for v in &verts {
            assert!(
                setup.in_box(v),
                "{} vertex {v:?} outside the box",
                path.display()
            );
            let on = if v.x > 0.0 {
                face
            } else if v.x < 0.0 {
                channel
            } else {
                face
            };
            assert!(
                on.distance(v).abs() < 1e-12,
                "{name}: {v:?} off {}",
                on.name
            );
            assert!(channel.distance(v).abs() < 1e-12 || v.x >= 0.0);
        }
        // The shared edge at the bend appears in both halves.
        assert!(
            verts.iter().filter(|v| v.x == 0.0).count() >= 4,
            "{name}: no joint at x = 0"
        );
        names.push(name);
    }
    names.sort();
    assert_eq!(names, ["side_minus", "side_plus"]);
    assert!(
        input.contains("n_meshes 2 meshes mesh_side_minus mesh_side_plus")
            || input.contains("n_meshes 2 meshes mesh_side_plus mesh_side_minus")
    );
}

/// `liggghts -in in.standalone` in `dir`: its log, the run checked clean and complete.
fn run_standalone(dir: &std::path::Path) -> String {
    let out = Command::new(fracseal::particles::liggghts::process::program())
        .args([
            "-in",
            "in.standalone",
            "-log",
            "log.standalone",
            "-echo",
            "none",
        ])
        .current_dir(dir)
        .output()
        .unwrap();
    let log = std::fs::read_to_string(dir.join("log.standalone")).unwrap_or_default();
    assert!(out.status.success(), "liggghts failed:\n{log}");
    assert!(!log.contains("ERROR"), "{log}");
    assert!(log.contains("Loop time"), "{log}");
    log
}

#[test]
fn standalone_input_runs_in_liggghts() {
    require_liggghts();
    let case = Case {
        title: "standalone test".into(),
        ..Default::default()
    };
    let tmp = tempfile::tempdir().unwrap();
    let dir = generate(&case, tmp.path()).unwrap();
    let log = run_standalone(&dir);
    // It inserted particles and kept them: the last thermo line reports the atom count.
    let atoms: Vec<usize> = log
        .lines()
        .filter_map(|l| {
            let f: Vec<&str> = l.split_whitespace().collect();
            (f.len() == 4 && f[0].parse::<u64>().is_ok())
                .then(|| f[1].parse().ok())
                .flatten()
        })
        .collect();
    println!("atoms over the run: {atoms:?}");
    let last = *atoms.last().expect("thermo output");
    assert!(last > 100, "only {last} particles");
    let dumps = std::fs::read_dir(dir.join("post")).unwrap().count();
    assert!(dumps >= 2);
}

/// A blend's standalone input (cases/wedge-ci-two-materials.toml): one template per component
/// and size, the distribution by mass; LIGGGHTS runs it and inserts both components (each
/// radius present in the last dump).
#[test]
fn a_blend_standalone_input_inserts_every_component() {
    require_liggghts();
    let path =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("cases/wedge-ci-two-materials.toml");
    let case = Case::from_toml(&std::fs::read_to_string(&path).unwrap(), "two").unwrap();
    let tmp = tempfile::tempdir().unwrap();
    let dir = generate(&case, tmp.path()).unwrap();
    let input = std::fs::read_to_string(dir.join("in.standalone")).unwrap();
    assert!(
        input.contains("particledistribution/discrete 32452843 2 pts1 6.48e-1 pts2 3.52e-1"),
        "{input}"
    );
    run_standalone(&dir);
    let last = std::fs::read_dir(dir.join("post"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .max_by_key(|p| {
            let n = p.file_name().unwrap().to_string_lossy().into_owned();
            n.trim_start_matches("particles_")
                .trim_end_matches(".liggghts")
                .parse::<u64>()
                .unwrap_or(0)
        })
        .unwrap();
    let text = std::fs::read_to_string(&last).unwrap();
    let radii: Vec<f64> = text
        .split("ITEM: ATOMS")
        .nth(1)
        .unwrap()
        .lines()
        .skip(1)
        .filter_map(|l| l.split_whitespace().last()?.parse().ok())
        .collect();
    let coarse = radii.iter().filter(|r| (**r - 2e-4).abs() < 1e-9).count();
    let fine = radii
        .iter()
        .filter(|r| (**r - 1.25e-4).abs() < 1e-9)
        .count();
    println!(
        "{} particles: {coarse} of 0.4 mm, {fine} of 0.25 mm",
        radii.len()
    );
    assert!(coarse > 0 && fine > 0 && coarse + fine == radii.len());
}

#[test]
fn rolling_friction_input_runs() {
    // The optional rolling friction (LIGGGHTS `rolling_friction cdt`) renders and acts: a
    // sphere sliding on the floor spins up under sliding friction; the rolling torque
    // mu_r m g R opposes it, taking (5/2) mu_r g t / R off the spin after a time t. (The
    // spin-up itself runs 13 % above (5/2) mu g t / R: LIGGGHTS adds the tangential damping
    // while the spring is under the cap, as in the sliding impact of liggghts_collisions.)
    use fracseal::particles::ParticleSolver;
    let spin = |mu_r: f64| {
        let mut case = Case::default();
        case.particles.rolling_friction = mu_r;
        let mut setup = Setup::from_case(&case).unwrap();
        setup.dt = 1e-8;
        if mu_r > 0.0 {
            let dir = tempfile::tempdir().unwrap();
            fracseal::particles::liggghts::generate::write_inputs(&setup, dir.path()).unwrap();
            let text = std::fs::read_to_string(dir.path().join("in.setup")).unwrap();
            assert!(text.contains("tangential history rolling_friction cdt"));
            assert!(text.contains("coefficientRollingFriction peratomtypepair 2 3e-1"));
        }
        let (mut s, _dir) = liggghts_on(&setup);
        let r = case.particles.radius();
        // On the bottom (z = 0) at its static overlap, sliding along x at 0.1 m/s.
        let m = case.particles.material().sphere_mass(r);
        let e_star = case.particles.material().effective_youngs();
        let overlap = (3.0 * m * 9.81 / (4.0 * e_star * r.sqrt())).powf(2.0 / 3.0);
        let x0 = Vec3::new(0.05, 0.0, r - overlap);
        s.insert(&[particle(1, x0, Vec3::new(0.1, 0.0, 0.0), r)])
            .unwrap();
        for _ in 0..20 {
            s.advance(1e-8, 500).unwrap();
        }
        s.state().omega[0].y
    };
    let (w0, w1) = (spin(0.0), spin(0.3));
    println!("spin-up after 0.1 ms: {w0:.3} rad/s without, {w1:.3} rad/s with rolling friction (ratio {:.3})", w1 / w0);
    let r = Case::default().particles.radius();
    let expected = 2.5 * 0.3 * 9.81 * 1e-4 / r;
    println!(
        "rolling torque took {:.4} rad/s, (5/2) mu_r g t / R = {expected:.4}",
        w0 - w1
    );
    assert!(w0 > 0.0);
    assert!(((w0 - w1) / expected - 1.0).abs() < 0.03);
}

#[test]
fn resume_input_reads_the_restart_file_and_keeps_every_fix_id_and_style() {
    // LIGGGHTS gives a fix its per-atom restart data only when it is defined again with the
    // same id and style (the histories): in.resume must define in.setup's fixes, in order.
    let case = Case::default();
    let setup = Setup::from_case(&case).unwrap();
    let tmp = tempfile::tempdir().unwrap();
    generate::write_resume_inputs(&setup, tmp.path(), "checkpoint.restart").unwrap();
    let fresh = std::fs::read_to_string(tmp.path().join("in.setup")).unwrap();
    let resume = std::fs::read_to_string(tmp.path().join(generate::RESUME_INPUT)).unwrap();
    let commands = |text: &str, word: &str| -> Vec<String> {
        text.lines()
            .filter(|l| l.split_whitespace().next() == Some(word))
            .map(|l| l.split_whitespace().collect::<Vec<_>>().join(" "))
            .collect()
    };
    assert!(fresh.contains("create_box") && !fresh.contains("read_restart"));
    assert_eq!(
        commands(&resume, "read_restart"),
        ["read_restart checkpoint.restart"]
    );
    assert!(commands(&resume, "create_box").is_empty());
    assert!(commands(&resume, "region").is_empty());
    let fixes = commands(&fresh, "fix");
    assert!(fixes.len() >= 8, "{fixes:?}");
    assert_eq!(commands(&resume, "fix"), fixes, "the same fixes, in order");
    for word in [
        "pair_style",
        "timestep",
        "neighbor",
        "neigh_modify",
        "thermo_modify",
    ] {
        assert_eq!(commands(&resume, word), commands(&fresh, word), "{word}");
    }
    for bad in ["with blank.restart", "a$b", "x#y", ""] {
        assert!(
            generate::write_resume_inputs(&setup, tmp.path(), bad).is_err(),
            "`{bad}` accepted"
        );
    }
}
