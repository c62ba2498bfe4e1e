//! A prescribed packed slab across the fracture (eps = 0.45, Ksl = 5e6 kg m^-3 s^-1, Us = 0
//! in the cells 40 mm <= x < 50 mm, clear fluid elsewhere): the steady pressure fields of the
//! native and the openfoam backends agree within 2 % cell by cell wherever |p| is at least
//! 2 % of max |p|, and the velocities within 2 % of the inlet velocity's scale.

mod support;

use fracseal::case::Case;
use fracseal::fluid::{CouplingFields, FluidSolver};
use fracseal::Vec3;
use support::openfoam::*;

#[test]
fn openfoam_packed_slab_matches_native_cell_by_cell() {
    let case = Case::default();
    let (mut of, _dir) = openfoam_on_baseline("packed slab");
    let mesh = of.mesh().clone();
    let mut fields = CouplingFields::clear(mesh.n_cells());
    let mut in_slab = 0;
    for c in 0..mesh.n_cells() {
        let x = mesh.cell_centres[c].x;
        if (0.04..0.05).contains(&x) {
            fields.void_fraction[c] = 0.45;
            fields.ksl[c] = 5e6;
            fields.us[c] = Vec3::zeros();
            in_slab += 1;
        }
    }
    assert_eq!(in_slab, 5 * mesh.nz);
    let dt = 1e-4;
    let (dp_of, n_of) = run_to_steady(&mut of, &fields, dt, 3000, 1e-7);
    let mut nat = native(&case);
    let (dp_nat, n_nat) = run_to_steady(&mut nat, &fields, dt, 3000, 1e-7);
    let clear_case_dp = 29.8e3;
    assert!(
        dp_nat > 1.5 * clear_case_dp,
        "the slab adds resistance: {dp_nat}"
    );

    let (po, pn) = (of.pressure(), nat.pressure());
    let pmax = pn.iter().fold(0.0f64, |m, p| m.max(p.abs()));
    let (mut worst, mut compared) = (0.0f64, 0);
    for c in 0..mesh.n_cells() {
        if pn[c].abs() >= 0.02 * pmax {
            worst = worst.max((po[c] - pn[c]).abs() / pn[c].abs());
            compared += 1;
        }
    }
    let umax = nat.velocity().iter().fold(0.0f64, |m, u| m.max(u.norm()));
    let worst_u = of
        .velocity()
        .iter()
        .zip(nat.velocity())
        .map(|(a, b)| (a - b).norm() / umax)
        .fold(0.0f64, f64::max);
    println!(
        "packed slab: dp openfoam {dp_of:.1} Pa ({n_of} steps), native {dp_nat:.1} Pa ({n_nat} steps), {:+.4} %; \
         p cell by cell: worst {:.4} % over {compared} cells; U: worst {:.4} % of max |U|",
        100.0 * (dp_of / dp_nat - 1.0),
        100.0 * worst,
        100.0 * worst_u
    );
    assert!(worst < 0.02, "pressure differs by {:.3} %", 100.0 * worst);
    assert!(
        worst_u < 0.02,
        "velocity differs by {:.3} %",
        100.0 * worst_u
    );
    of.finish().unwrap_or_else(|e| panic!("{e:#}"));
}
