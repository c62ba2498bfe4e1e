//! `fracseal generate cases/wedge-baseline.toml --out DIR`, then blockMesh and checkMesh in
//! DIR/openfoam pass, and OpenFOAM's cell centres and volumes (postProcess -func
//! writeCellCentres / writeCellVolumes) equal the native mesh's, cell by cell in the same order.

mod openfoam_support;

use fracseal::case::Case;
use fracseal::fluid::openfoam::run_utility;
use fracseal::geometry::Mesh;
use fracseal::io::foam::{read_scalar_field, read_vector_field};
use openfoam_support::require_openfoam;
use std::process::Command;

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
