//! Single-phase flow (eps = 1) through the wedge on the default mesh: the openfoam backend's
//! pressure drop against the one-cell-thick analytic value (DESIGN.md section 3) and against
//! Debian's stock simpleFoam (laminar) on the same generated mesh.

mod openfoam_support;

use fracseal::case::Case;
use fracseal::fluid::openfoam::OpenFoamFluid;
use fracseal::fluid::{CouplingFields, FluidSolver};
use openfoam_support::*;
use std::time::Instant;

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

    let dir = tempfile::tempdir().unwrap();
    let t0 = Instant::now();
    let mut fluid = OpenFoamFluid::new(&case, "single-phase test", dir.path())
        .unwrap_or_else(|e| panic!("{e:#}"));
    let fields = CouplingFields::clear(fluid.mesh().n_cells());
    let (dp, steps) = run_to_steady(&mut fluid, &fields, 1e-4, 3000, 1e-7);
    let wall = t0.elapsed().as_secs_f64();
    let err = dp / analytic - 1.0;
    println!(
        "mu = {mu}: openfoam dp = {dp:.1} Pa after {steps} steps of 1e-4 s ({wall:.2} s, {:.2} ms/step); analytic one-cell {analytic:.1} Pa: {:+.3} %",
        1e3 * wall / steps as f64,
        100.0 * err
    );
    fluid.finish().unwrap_or_else(|e| panic!("{e:#}"));

    let sdir = tempfile::tempdir().unwrap();
    let p = simple_foam(&case, sdir.path());
    let dp_simple = pressure_drop(fluid_mesh(&case), &p);
    let err_simple = dp / dp_simple - 1.0;
    println!(
        "mu = {mu}: simpleFoam dp = {dp_simple:.1} Pa: openfoam backend {:+.3} %",
        100.0 * err_simple
    );
    assert!(
        err.abs() < 0.01,
        "openfoam vs analytic: {:+.3} %",
        100.0 * err
    );
    assert!(
        err_simple.abs() < 0.01,
        "openfoam vs simpleFoam: {:+.3} %",
        100.0 * err_simple
    );
}

fn fluid_mesh(case: &Case) -> &'static fracseal::geometry::Mesh {
    Box::leak(Box::new(fracseal::geometry::Mesh::wedge(case)))
}

#[test]
fn openfoam_single_phase_10_mpa_s() {
    check(0.01, 29.69e3);
}

#[test]
fn openfoam_single_phase_150_mpa_s() {
    check(0.15, 354.3e3);
}
