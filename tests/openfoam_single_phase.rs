//! Single-phase flow (eps = 1) through the wedge on the default mesh, mu = 0.01 and 0.15 Pa s:
//! the openfoam backend's steady pressure drop against
//! - the native backend's at the same step (within 1e-5: the same discretisation; measured
//!   3e-8 and 2e-7),
//! - the one-cell-thick analytic value (DESIGN.md section 3; within 1 %),
//! - Debian's stock icoFoam (PISO, same schemes, same step) on the same generated mesh: at
//!   eps = 1 fracsealFoam is the same algorithm but for the ddtCorr of the face flux, which
//!   fracsealFoam applies with coefficient 1 and on the outlet, and stock scales by
//!   1 - |phiCorr|/|phi| and leaves off the outlet: icoFoam's steady state still moves with
//!   the step (+0.58 % at 10 mPa s and dt = 1e-4 s), so within 1 %,
//! - Debian's stock simpleFoam (laminar, steady SIMPLEC) on the same mesh (within 0.2 %;
//!   measured -0.02 % at both viscosities).
//!
//! The steady state of fracsealFoam does not depend on its step (tests/fluid_coarse_wedge.rs
//! for the native solver, which it equals); the comparison runs at dt = 1e-4 s, which
//! reaches the steady state in a few hundred steps.

mod support;

use fracseal::case::Case;
use fracseal::fluid::openfoam::OpenFoamFluid;
use fracseal::fluid::{CouplingFields, FluidSolver};
use fracseal::geometry::Mesh;
use std::time::Instant;
use support::openfoam::*;

const DT: f64 = 1e-4;

/// One-cell-thick wedge: (1/3) of the lubrication value plus (1/2) rho q^2 (w_out^-2 - w_in^-2).
fn one_cell_analytic(case: &Case) -> f64 {
    let f = &case.fracture;
    let (mu, rho, u) = (
        case.fluid.viscosity,
        case.fluid.density,
        case.inlet.velocity,
    );
    let q = u * f.inlet_width;
    // Lubrication: dP/dx = 12 mu q / w^3, integrated over the linear wedge.
    let lubrication = 12.0 * mu * q * f.length / (f.inlet_width - f.outlet_width)
        * 0.5
        * (f.outlet_width.powi(-2) - f.inlet_width.powi(-2));
    lubrication / 3.0 + 0.5 * rho * q * q * (f.outlet_width.powi(-2) - f.inlet_width.powi(-2))
}

fn check(mu: f64, expected_analytic: f64) {
    require_openfoam();
    let mut case = Case::default();
    case.fluid.viscosity = mu;
    let analytic = one_cell_analytic(&case);
    assert!(
        (analytic / expected_analytic - 1.0).abs() < 2e-3,
        "{analytic}"
    );
    let mesh = Mesh::wedge(&case);

    let dir = tempfile::tempdir().unwrap();
    let t0 = Instant::now();
    let mut fluid = OpenFoamFluid::new(&case, "single-phase test", dir.path())
        .unwrap_or_else(|e| panic!("{e:#}"));
    let fields = CouplingFields::clear(fluid.mesh().n_cells());
    let (dp, steps) = run_to_steady(&mut fluid, &fields, DT, 3000, 1e-7);
    let wall = t0.elapsed().as_secs_f64();
    fluid.finish().unwrap_or_else(|e| panic!("{e:#}"));
    let err = dp / analytic - 1.0;
    println!(
        "mu = {mu}: openfoam backend dp = {dp:.1} Pa after {steps} steps of {DT} s \
         ({wall:.2} s with start-up, {:.2} ms/step); analytic one-cell {analytic:.1} Pa: {:+.3} %",
        1e3 * wall / steps as f64,
        100.0 * err
    );

    let mut nat = native(&case);
    let (dp_native, nsteps) = run_to_steady(&mut nat, &fields, DT, 3000, 1e-7);
    let err_native = dp / dp_native - 1.0;
    println!(
        "mu = {mu}: native dp = {dp_native:.1} Pa after {nsteps} steps: openfoam backend {:+.2e} relative",
        err_native
    );

    let idir = tempfile::tempdir().unwrap();
    let dp_ico = pressure_drop(&mesh, &ico_foam(&case, idir.path(), DT, 0.05));
    let err_ico = dp / dp_ico - 1.0;
    println!(
        "mu = {mu}: icoFoam dp = {dp_ico:.1} Pa: openfoam backend {:+.4} %",
        100.0 * err_ico
    );

    let sdir = tempfile::tempdir().unwrap();
    let dp_simple = pressure_drop(&mesh, &simple_foam(&case, sdir.path()));
    let err_simple = dp / dp_simple - 1.0;
    println!(
        "mu = {mu}: simpleFoam dp = {dp_simple:.1} Pa: openfoam backend {:+.3} %",
        100.0 * err_simple
    );
    assert!(
        err_native.abs() < 1e-5,
        "openfoam vs native: {:+.4} %",
        100.0 * err_native
    );
    assert!(
        err.abs() < 0.01,
        "openfoam vs analytic: {:+.3} %",
        100.0 * err
    );
    assert!(
        err_ico.abs() < 0.01,
        "openfoam vs icoFoam: {:+.4} %",
        100.0 * err_ico
    );
    assert!(
        err_simple.abs() < 2e-3,
        "openfoam vs simpleFoam: {:+.3} %",
        100.0 * err_simple
    );
}

#[test]
fn openfoam_single_phase_10_mpa_s() {
    check(0.01, 29.69e3);
}

#[test]
fn openfoam_single_phase_150_mpa_s() {
    check(0.15, 354.3e3);
}
