//! Shared by the tests/openfoam_*.rs tests. They need scripts/setup-openfoam.sh to have run:
//! without the installed solver or OpenFOAM they fail, saying so (they never skip).
#![allow(dead_code)]

use fracseal::case::Case;
use fracseal::fluid::native::{NativeFluid, NativeFluidSettings};
use fracseal::fluid::openfoam::{run_utility, solver_path, OpenFoamFluid};
use fracseal::fluid::FluidProperties;
use fracseal::fluid::{CouplingFields, FluidSolver};
use fracseal::geometry::Mesh;
use fracseal::Vec3;
use std::path::Path;

/// Panics (fails the test) with the set-up hint when the OpenFOAM route is not installed.
pub fn require_openfoam() {
    if let Err(e) = solver_path() {
        panic!("{e:#}");
    }
    let found = std::process::Command::new("blockMesh")
        .arg("-help")
        .env("WM_PROJECT_DIR", "/usr/share/openfoam")
        .output()
        .map(|o| o.status.success())
        .unwrap_or(false);
    assert!(
        found,
        "OpenFOAM's blockMesh does not run: run scripts/setup-openfoam.sh"
    );
}

/// fracsealFoam on the baseline case as `name`, in a fresh temporary folder (kept alive by the
/// return).
pub fn openfoam_on_baseline(name: &str) -> (OpenFoamFluid, tempfile::TempDir) {
    require_openfoam();
    let dir = tempfile::tempdir().unwrap();
    let fluid =
        OpenFoamFluid::new(&Case::default(), name, dir.path()).unwrap_or_else(|e| panic!("{e:#}"));
    (fluid, dir)
}

/// Inlet minus outlet pressure, Pa: the area-weighted mean over the inlet faces of the
/// first cells' pressure (p_rgh is zeroGradient there) minus the outlet's p_rgh = 0.
pub fn pressure_drop(mesh: &Mesh, p: &[f64]) -> f64 {
    let (mut sum, mut area) = (0.0, 0.0);
    for k in 0..mesh.nz {
        for j in 0..mesh.ny {
            let a = mesh.faces_x.area[mesh.face_x(0, j, k)].norm();
            sum += a * p[mesh.cell(0, j, k)];
            area += a;
        }
    }
    sum / area
}

/// Step a fluid backend with fixed coupling fields until the pressure drop settles
/// (relative change below `tol` per step over 20 steps). Returns (pressure drop, steps).
pub fn run_to_steady(
    fluid: &mut dyn FluidSolver,
    fields: &CouplingFields,
    dt: f64,
    max_steps: usize,
    tol: f64,
) -> (f64, usize) {
    let mut last = f64::NAN;
    let mut calm = 0;
    for n in 1..=max_steps {
        let r = fluid.step(dt, fields).unwrap_or_else(|e| panic!("{e:#}"));
        assert!(r.continuity_error < 1e-6, "step {n}: {r:?}");
        let dp = pressure_drop(fluid.mesh(), fluid.pressure());
        if ((dp - last) / dp).abs() < tol {
            calm += 1;
            if calm == 20 {
                return (dp, n);
            }
        } else {
            calm = 0;
        }
        last = dp;
    }
    panic!("no steady state within {max_steps} steps (last pressure drop {last} Pa)");
}

/// Set a dictionary entry of a generated case with OpenFOAM's foamDictionary.
pub fn foam_set(of: &Path, file: &str, entry: &str, value: &str) {
    let out = std::process::Command::new("foamDictionary")
        .env("WM_PROJECT_DIR", "/usr/share/openfoam")
        .arg(of.join(file))
        .args(["-entry", entry, "-set", value])
        .output()
        .expect("foamDictionary runs");
    assert!(
        out.status.success(),
        "foamDictionary {file} {entry}: {out:?}"
    );
}

/// The name of the latest time folder of the OpenFOAM case `of`.
pub fn latest_time(of: &Path) -> String {
    std::fs::read_dir(of)
        .unwrap()
        .filter_map(|e| {
            let name = e.ok()?.file_name().into_string().ok()?;
            let t: f64 = name.parse().ok()?;
            Some((t, name))
        })
        .max_by(|a, b| a.0.total_cmp(&b.0))
        .unwrap()
        .1
}

/// The p field (kinematic) of the latest time folder of `of`, times rho: Pa.
pub fn latest_pressure(case: &Case, of: &Path) -> Vec<f64> {
    let last = latest_time(of);
    let mesh = Mesh::wedge(case);
    let p = fracseal::io::foam::read_scalar_field(&of.join(&last).join("p"), mesh.n_cells())
        .unwrap_or_else(|e| panic!("{e:#}"));
    p.iter().map(|x| x * case.fluid.density).collect()
}

/// Debian's stock icoFoam (transient PISO, the same schemes) on the case generated for
/// `case` in `dir`, run for `end` seconds with steps of `dt`: p per cell, Pa.
pub fn ico_foam(case: &Case, dir: &Path, dt: f64, end: f64) -> Vec<f64> {
    let of = dir.join("openfoam");
    fracseal::fluid::openfoam::case::write_case(case, "test", &of).unwrap();
    run_utility("blockMesh", &[], &of).unwrap_or_else(|e| panic!("{e:#}"));
    foam_set(&of, "system/controlDict", "application", "icoFoam");
    foam_set(&of, "system/controlDict", "deltaT", &format!("{dt:?}"));
    foam_set(&of, "system/controlDict", "endTime", &format!("{end:?}"));
    foam_set(
        &of,
        "system/controlDict",
        "writeInterval",
        &format!("{end:?}"),
    );
    run_utility("icoFoam", &[], &of).unwrap_or_else(|e| panic!("{e:#}"));
    latest_pressure(case, &of)
}

/// Debian's stock simpleFoam (laminar) on the case generated for `case` in `dir`:
/// returns the converged kinematic p per cell times rho, Pa.
pub fn simple_foam(case: &Case, dir: &Path) -> Vec<f64> {
    let of = dir.join("openfoam");
    fracseal::fluid::openfoam::case::write_case(case, "test", &of).unwrap();
    run_utility("blockMesh", &[], &of).unwrap_or_else(|e| panic!("{e:#}"));
    let set = |file: &str, entry: &str, value: &str| foam_set(&of, file, entry, value);
    set("system/fvSchemes", "ddtSchemes/default", "steadyState");
    set("system/controlDict", "application", "simpleFoam");
    set("system/controlDict", "deltaT", "1");
    set("system/controlDict", "endTime", "5000");
    set("system/controlDict", "writeControl", "timeStep");
    set("system/controlDict", "writeInterval", "5000");
    let log = run_utility("simpleFoam", &[], &of).unwrap_or_else(|e| panic!("{e:#}"));
    assert!(
        log.contains("SIMPLE solution converged"),
        "simpleFoam did not converge: {}",
        log.lines().rev().take(15).collect::<Vec<_>>().join("\n")
    );
    // The last time folder holds the converged p.
    latest_pressure(case, &of)
}

/// The native backend for `case`, default settings.
pub fn native(case: &Case) -> NativeFluid {
    let props = FluidProperties {
        density: case.fluid.density,
        viscosity: case.fluid.viscosity,
        inlet_velocity: Vec3::new(case.inlet.velocity, 0.0, 0.0),
        gravity: Vec3::new(0.0, 0.0, -case.fluid.gravity),
    };
    NativeFluid::new(Mesh::wedge(case), props, NativeFluidSettings::default())
        .unwrap_or_else(|e| panic!("{e:#}"))
}
