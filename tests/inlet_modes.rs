//! The inlet modes on the single-phase wedge (issue 34), on both fluid backends:
//! - a pressure inlet held at the pressure difference a velocity run produced gives that run's
//!   flow within 0.5 %, native and OpenFOAM;
//! - the OpenFOAM backend's pressure-inlet flow agrees with Debian's stock simpleFoam on the
//!   same mesh (the generated case, run by its Allrun) within 1 %.
//!
//! The mesh is the quick wedge refined along x (nx = 40). A velocity run's pressure difference
//! is its first cells' pressure (p_rgh is zeroGradient on a velocity inlet); a pressure inlet
//! fixes the pressure on the inlet faces, half a cell upstream of those centres, and carries
//! the cells' velocity. The two inlets' first cells differ at first order in dx: the pressure
//! inlet's flow at the velocity run's pressure difference was +2.78 / +1.07 / +0.47 / +0.22 %
//! above the velocity run's at nx = 5 / 10 / 20 / 40 (the test prints them). So the
//! comparison is made where the first cell is a fortieth of the wedge.
//!
//! Needs scripts/setup-openfoam.sh (the OpenFOAM tests fail, saying so, without it).

mod support;

use fracseal::case::{Case, InletMode};
use fracseal::fluid::openfoam::OpenFoamFluid;
use fracseal::fluid::{CouplingFields, FluidSolver, InletBoundary};
use fracseal::Vec3;
use std::path::Path;
use std::process::Command;
use support::openfoam::*;

/// Step at which both backends are taken to steady state (the steady state does not depend on
/// the step: tests/fluid_coarse_wedge.rs).
const DT: f64 = 5e-5;

fn quick(nx: usize) -> Case {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("cases/wedge-quick.toml");
    let mut case = Case::load(&path).unwrap_or_else(|e| panic!("{e}"));
    case.mesh.nx = nx;
    case.time.cfd_step = DT;
    case
}

/// Step `fluid` with clear fields and `inlet` until its inflow and pressure difference change
/// by less than 1e-9 (relative) per step over 50 steps: (pressure difference, inflow).
fn steady(fluid: &mut dyn FluidSolver, inlet: InletBoundary) -> (f64, f64) {
    let fields = CouplingFields::clear(fluid.mesh().n_cells());
    let (mut last_q, mut last_dp, mut calm) = (f64::NAN, f64::NAN, 0);
    for n in 0..40_000 {
        fluid.set_inlet(inlet).unwrap_or_else(|e| panic!("{e:#}"));
        let r = fluid.step(DT, &fields).unwrap_or_else(|e| panic!("{e:#}"));
        let dp = match inlet {
            InletBoundary::Pressure(p) => p,
            InletBoundary::Velocity(_) => pressure_drop(fluid.mesh(), fluid.pressure()),
        };
        let q = r.inlet_flow;
        if ((q - last_q) / q).abs() < 1e-9 && ((dp - last_dp) / dp).abs() < 1e-9 {
            calm += 1;
            if calm == 50 {
                return (dp, q);
            }
        } else {
            calm = 0;
        }
        (last_q, last_dp) = (q, dp);
        assert!(n < 39_999, "no steady state: inflow {q:e} m3/s, {dp} Pa");
    }
    unreachable!()
}

/// Velocity run, then a pressure run at its pressure difference, on the backend `make` builds
/// for a case: (velocity run's dp and flow, pressure run's flow).
fn velocity_then_pressure(
    nx: usize,
    make: &dyn Fn(&Case) -> Box<dyn FluidSolver>,
) -> ((f64, f64), f64) {
    let case = quick(nx);
    let u = Vec3::new(case.inlet.velocity, 0.0, 0.0);
    let (dp_v, q_v) = steady(make(&case).as_mut(), InletBoundary::Velocity(u));
    let mut pressure_case = case.clone();
    pressure_case.inlet.mode = InletMode::Pressure;
    pressure_case.inlet.pressure = dp_v;
    let (_, q_p) = steady(make(&pressure_case).as_mut(), InletBoundary::Pressure(dp_v));
    println!(
        "nx = {nx}: velocity inlet {dp_v:.2} Pa, {q_v:.6e} m3/s; pressure inlet at {dp_v:.2} Pa: \
         {q_p:.6e} m3/s ({:+.3} %)",
        100.0 * (q_p / q_v - 1.0)
    );
    ((dp_v, q_v), q_p)
}

#[test]
fn native_pressure_inlet_gives_the_velocity_runs_flow() {
    let make = |case: &Case| -> Box<dyn FluidSolver> { Box::new(native(case)) };
    // The coarser meshes, for the record: the first cell's part in the difference.
    for nx in [5, 10, 20] {
        velocity_then_pressure(nx, &make);
    }
    let ((_, q_v), q_p) = velocity_then_pressure(40, &make);
    assert!(
        (q_p / q_v - 1.0).abs() < 0.005,
        "pressure inlet {q_p:e} against velocity inlet {q_v:e} m3/s"
    );
}

#[test]
fn openfoam_pressure_inlet_gives_the_velocity_runs_flow_and_stock_simplefoams() {
    require_openfoam();
    let dirs = std::cell::RefCell::new(Vec::new());
    let make = |case: &Case| -> Box<dyn FluidSolver> {
        let dir = tempfile::tempdir().unwrap();
        let f = OpenFoamFluid::new(case, "test", dir.path()).unwrap_or_else(|e| panic!("{e:#}"));
        dirs.borrow_mut().push(dir);
        Box::new(f)
    };
    let ((dp_v, q_v), q_p) = velocity_then_pressure(40, &make);
    assert!(
        (q_p / q_v - 1.0).abs() < 0.005,
        "pressure inlet {q_p:e} against velocity inlet {q_v:e} m3/s"
    );
    // The native solver on the same pressure inlet: the same discretisation.
    let mut case = quick(40);
    case.inlet.mode = InletMode::Pressure;
    case.inlet.pressure = dp_v;
    let (_, q_native) = steady(&mut native(&case), InletBoundary::Pressure(dp_v));
    assert!(
        (q_native / q_p - 1.0).abs() < 1e-4,
        "native {q_native:e} against OpenFOAM {q_p:e} m3/s on the pressure inlet"
    );

    // Stock simpleFoam through the generated Allrun, on the same pressure inlet.
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("case.toml");
    std::fs::write(&file, case.to_toml()).unwrap();
    let out = dir.path().join("gen");
    let o = Command::new(env!("CARGO_BIN_EXE_fracseal"))
        .arg("generate")
        .arg(&file)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "fracseal generate: {o:?}");
    let of = out.join("openfoam");
    // ASCII output, for foamDictionary to read phi's patch values.
    foam_set(&of, "system/controlDict", "writeFormat", "ascii");
    let o = Command::new(of.join("Allrun"))
        .env("WM_PROJECT_DIR", "/usr/share/openfoam")
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "Allrun: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    let sp = of.join("single-phase");
    let faces = case.mesh.ny * case.mesh.nz;
    let q_stock = -inlet_flux(&sp.join(latest_time(&sp)).join("phi"), faces);
    println!(
        "pressure inlet at {dp_v:.2} Pa: fracsealFoam {q_p:.6e}, native {q_native:.6e}, stock \
         simpleFoam {q_stock:.6e} m3/s (OpenFOAM backend {:+.3} % against stock)",
        100.0 * (q_p / q_stock - 1.0)
    );
    assert!(
        (q_p / q_stock - 1.0).abs() < 0.01,
        "OpenFOAM backend {q_p:e} against stock simpleFoam {q_stock:e} m3/s"
    );
}

/// The sum of phi over the `faces` faces of the inlet patch of a phi file (out of the domain
/// positive), m3/s.
fn inlet_flux(phi: &Path, faces: usize) -> f64 {
    let o = Command::new("foamDictionary")
        .env("WM_PROJECT_DIR", "/usr/share/openfoam")
        .arg(phi)
        .args(["-entry", "boundaryField/inlet/value", "-value"])
        .output()
        .expect("foamDictionary runs");
    assert!(
        o.status.success(),
        "foamDictionary {}: {o:?}",
        phi.display()
    );
    let text = String::from_utf8_lossy(&o.stdout).to_string();
    // `nonuniform List<scalar> N ( a b ... )` or `uniform a`.
    let parse = |v: &str| -> f64 { v.parse().unwrap_or_else(|_| panic!("`{v}` in {text}")) };
    match text.find('(') {
        Some(open) => {
            let values: Vec<f64> = text[open + 1..text.rfind(')').expect("a closed list")]
                .split_whitespace()
                .map(parse)
                .collect();
            assert_eq!(values.len(), faces, "{text}");
            values.iter().sum()
        }
        None => faces as f64 * parse(text.trim().trim_start_matches("uniform").trim()),
    }
}
