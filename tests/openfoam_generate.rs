//! `fracseal generate cases/wedge-baseline.toml --out DIR`, then blockMesh and checkMesh in
//! DIR/openfoam pass, and OpenFOAM's cell centres and volumes (postProcess -func
//! writeCellCentres / writeCellVolumes) equal the native mesh's, cell by cell in the same order.

mod support;

use fracseal::case::Case;
use fracseal::fluid::openfoam::run_utility;
use fracseal::geometry::Mesh;
use fracseal::io::foam::{read_scalar_field, read_vector_field};
use std::process::Command;
use support::openfoam::require_openfoam;

#[test]
fn openfoam_generate_baseline_meshes_and_matches_native_geometry() {
    require_openfoam();
    let dir = tempfile::tempdir().unwrap();
    let case_file = concat!(env!("CARGO_MANIFEST_DIR"), "/cases/wedge-baseline.toml");
    let out = Command::new(env!("CARGO_BIN_EXE_fracseal"))
        .args(["generate", case_file, "--out"])
        .arg(dir.path())
        .output()
        .unwrap();
    assert!(out.status.success(), "fracseal generate: {out:?}");
    let of = dir.path().join("openfoam");
    for f in [
        "system/blockMeshDict",
        "system/controlDict",
        "system/fvSchemes",
        "system/fvSolution",
        "constant/transportProperties",
        "constant/g",
        "0/U",
        "0/p_rgh",
        "0/p",
        "0/voidfraction",
        "0/Ksl",
        "0/Us",
    ] {
        assert!(of.join(f).is_file(), "{f} missing");
    }
    run_utility("blockMesh", &[], &of).unwrap_or_else(|e| panic!("{e:#}"));
    let log = run_utility("checkMesh", &[], &of).unwrap_or_else(|e| panic!("{e:#}"));
    assert!(log.contains("Mesh OK."), "checkMesh:\n{log}");
    for patch in ["inlet", "outlet", "walls"] {
        assert!(log.contains(patch), "no patch {patch} in checkMesh:\n{log}");
    }

    run_utility("postProcess", &["-func", "writeCellCentres"], &of)
        .unwrap_or_else(|e| panic!("{e:#}"));
    run_utility("postProcess", &["-func", "writeCellVolumes"], &of)
        .unwrap_or_else(|e| panic!("{e:#}"));
    let case = Case::load(std::path::Path::new(case_file)).unwrap();
    let mesh = Mesh::wedge(&case);
    let n = mesh.n_cells();
    let c = read_vector_field(&of.join("0/C"), n).unwrap_or_else(|e| panic!("{e:#}"));
    let v = read_scalar_field(&of.join("0/V"), n).unwrap_or_else(|e| panic!("{e:#}"));
    // Relative to the extent in each direction (y ~ 0 at the centre plane).
    let f = &case.fracture;
    let scale = [f.length, f.inlet_width, f.height];
    let (mut worst_c, mut worst_v) = (0.0f64, 0.0f64);
    for i in 0..n {
        for d in 0..3 {
            worst_c = worst_c.max((c[i][d] - mesh.cell_centres[i][d]).abs() / scale[d]);
        }
        worst_v = worst_v.max((v[i] / mesh.cell_volumes[i] - 1.0).abs());
    }
    println!("cell centres: max relative difference {worst_c:.2e}; volumes {worst_v:.2e}");
    assert!(worst_c < 1e-12, "cell centres differ by {worst_c:e}");
    assert!(worst_v < 1e-12, "cell volumes differ by {worst_v:e}");
}

#[test]
fn openfoam_generate_reports_a_bad_case() {
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("bad.toml");
    std::fs::write(&bad, "[fluid]\nviscosity = -1\n").unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_fracseal"))
        .args(["generate"])
        .arg(&bad)
        .arg("--out")
        .arg(dir.path().join("out"))
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("fluid.viscosity"), "{err}");
    assert!(!dir.path().join("out/openfoam").exists());
}

/// The validation boxes: a box mesh with per-side patch kinds (the settling box: walls and an
/// outlet on top; the Ergun duct: inlet at x min, outlet at x max, off the origin) generates a
/// case that blockMesh and checkMesh pass, with OpenFOAM's cell centres and volumes equal to
/// the native mesh's, cell by cell in the same order, and the patches of the sides' kinds.
#[test]
fn openfoam_generate_boxes_match_native_geometry() {
    use fracseal::fluid::openfoam::case::write_mesh_case;
    use fracseal::fluid::FluidProperties;
    use fracseal::Vec3;
    require_openfoam();
    let d = 1e-3;
    let settling = Mesh::walls_with_outlet_on_top();
    let duct = Mesh::duct_patches();
    let h = 10.0 * d / 3.0;
    let boxes = [
        (
            "settling",
            Mesh::cuboid(
                Vec3::zeros(),
                Vec3::new(25.0 * d, 25.0 * d, 250.0 * d),
                5,
                5,
                50,
                settling,
            ),
            vec![
                ("outlet", "patch", 25usize),
                ("walls", "wall", 25 + 4 * 250),
            ],
        ),
        (
            "duct",
            Mesh::cuboid(
                Vec3::new(-2.0 * h, 0.0, 0.0),
                Vec3::new(9.0 * h, 3.0 * h, 3.0 * h),
                9,
                3,
                3,
                duct,
            ),
            vec![
                ("inlet", "patch", 9),
                ("outlet", "patch", 9),
                ("walls", "wall", 4 * 27),
            ],
        ),
    ];
    for (name, mesh, patches) in boxes {
        let dir = tempfile::tempdir().unwrap();
        let of = dir.path().join("openfoam");
        let case = Case::default();
        write_mesh_case(&case, &mesh, &FluidProperties::of_case(&case), name, &of)
            .unwrap_or_else(|e| panic!("{e:#}"));
        run_utility("blockMesh", &[], &of).unwrap_or_else(|e| panic!("{name}: {e:#}"));
        let log = run_utility("checkMesh", &[], &of).unwrap_or_else(|e| panic!("{e:#}"));
        assert!(log.contains("Mesh OK."), "{name}: checkMesh:\n{log}");
        // constant/polyMesh/boundary: each patch with its type and face count.
        let boundary = std::fs::read_to_string(of.join("constant/polyMesh/boundary")).unwrap();
        let n_patches = boundary.matches("nFaces").count();
        assert_eq!(n_patches, patches.len(), "{name}: {boundary}");
        for (patch, kind, faces) in &patches {
            let at = boundary
                .find(&format!("    {patch}\n"))
                .unwrap_or_else(|| panic!("{name}: no patch {patch} in {boundary}"));
            let entry = &boundary[at..at + boundary[at..].find('}').unwrap()];
            assert!(
                entry.contains(&format!("type            {kind};")),
                "{entry}"
            );
            assert!(
                entry.contains(&format!("nFaces          {faces};")),
                "{entry}"
            );
        }
        run_utility("postProcess", &["-func", "writeCellCentres"], &of)
            .unwrap_or_else(|e| panic!("{e:#}"));
        run_utility("postProcess", &["-func", "writeCellVolumes"], &of)
            .unwrap_or_else(|e| panic!("{e:#}"));
        let n = mesh.n_cells();
        let c = read_vector_field(&of.join("0/C"), n).unwrap_or_else(|e| panic!("{e:#}"));
        let v = read_scalar_field(&of.join("0/V"), n).unwrap_or_else(|e| panic!("{e:#}"));
        let fracseal::geometry::mesh::Shape::Box { size, .. } = mesh.shape else {
            panic!("not a box")
        };
        let (mut worst_c, mut worst_v) = (0.0f64, 0.0f64);
        for i in 0..n {
            for d in 0..3 {
                worst_c = worst_c.max((c[i][d] - mesh.cell_centres[i][d]).abs() / size[d]);
            }
            worst_v = worst_v.max((v[i] / mesh.cell_volumes[i] - 1.0).abs());
        }
        println!(
            "{name} ({n} cells): cell centres max relative difference {worst_c:.2e}; volumes {worst_v:.2e}"
        );
        assert!(
            worst_c < 1e-12,
            "{name}: cell centres differ by {worst_c:e}"
        );
        assert!(
            worst_v < 1e-12,
            "{name}: cell volumes differ by {worst_v:e}"
        );
    }
}

/// The generated case's Allrun meshes it, checks the mesh and runs simpleFoam's single-phase
/// flow to convergence in a copy (single-phase/), leaving the case as generated.
#[test]
fn openfoam_generate_allrun_meshes_and_runs_the_single_phase_check() {
    require_openfoam();
    let dir = tempfile::tempdir().unwrap();
    let case_file = concat!(env!("CARGO_MANIFEST_DIR"), "/cases/wedge-ci.toml");
    let out = Command::new(env!("CARGO_BIN_EXE_fracseal"))
        .args(["generate", case_file, "--out"])
        .arg(dir.path())
        .output()
        .unwrap();
    assert!(out.status.success(), "fracseal generate: {out:?}");
    let of = dir.path().join("openfoam");
    let controls = std::fs::read_to_string(of.join("system/controlDict")).unwrap();
    let run = Command::new(of.join("Allrun")).output().unwrap();
    let said =
        String::from_utf8_lossy(&run.stdout).into_owned() + &String::from_utf8_lossy(&run.stderr);
    assert!(run.status.success(), "Allrun: {said}");
    let check = std::fs::read_to_string(of.join("log.checkMesh")).unwrap();
    assert!(check.contains("Mesh OK."), "{check}");
    let simple = std::fs::read_to_string(of.join("single-phase/log.simpleFoam")).unwrap();
    assert!(simple.contains("SIMPLE solution converged"), "{simple}");
    assert_eq!(
        std::fs::read_to_string(of.join("system/controlDict")).unwrap(),
        controls,
        "Allrun changed the generated case"
    );
}

/// Job requests SLURM would refuse, or that leave no time for the warning, are refused before
/// anything is written.
#[test]
fn openfoam_generate_refuses_bad_job_requests() {
    let dir = tempfile::tempdir().unwrap();
    let case_file = concat!(env!("CARGO_MANIFEST_DIR"), "/cases/wedge-ci.toml");
    for (flag, value, says) in [
        ("--time", "4", "at least 5 minutes"),
        ("--time", "1h", "HH:MM:SS"),
        ("--mem", "4GB", "--mem 4GB"),
        ("--cpus", "0", "--cpus"),
    ] {
        let out = dir.path().join("out");
        let o = Command::new(env!("CARGO_BIN_EXE_fracseal"))
            .args(["generate", case_file, flag, value, "--out"])
            .arg(&out)
            .output()
            .unwrap();
        assert!(!o.status.success(), "{flag} {value} was accepted");
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains(says), "{flag} {value}: {err}");
        assert!(!out.exists(), "{flag} {value}: the folder was written");
    }
}
