//! `generate`: DIR/liggghts/ for the baseline wedge, with meshes inside the box, and a
//! standalone input that Debian's LIGGGHTS runs as it is (`liggghts -in in.standalone`).

mod liggghts_common;
use liggghts_common::*;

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

    // Four meshes: both fracture faces and both channel walls, each on its plane, inside the box.
    let walls = wedge_walls(&case.fracture);
    let mut n_meshes = 0;
    for entry in std::fs::read_dir(dir.join("meshes")).unwrap() {
        let path = entry.unwrap().path();
        let text = std::fs::read_to_string(&path).unwrap();
        let verts = stl_vertices(&text);
        assert!(
            verts.len() >= 3 && verts.len() <= 12,
            "coarse: {} vertices",
            verts.len()
        );
        for v in &verts {
            assert!(
                setup.in_box(v),
                "{} vertex {v:?} outside the box",
                path.display()
            );
        }
        let on_some_plane = walls
            .iter()
            .any(|w| verts.iter().all(|v| w.distance(v).abs() < 1e-12));
        assert!(on_some_plane, "{} lies on no wall", path.display());
        n_meshes += 1;
    }
    assert_eq!(n_meshes, 4);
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
    let out = Command::new(fracseal::particles::liggghts::process::program())
        .args([
            "-in",
            "in.standalone",
            "-log",
            "log.standalone",
            "-echo",
            "none",
        ])
        .current_dir(&dir)
        .output()
        .unwrap();
    let log = std::fs::read_to_string(dir.join("log.standalone")).unwrap_or_default();
    assert!(out.status.success(), "liggghts failed:\n{log}");
    assert!(!log.contains("ERROR"), "{log}");
    assert!(log.contains("Loop time"), "{log}");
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
