//! The resolved wedge (50 x 16 x 41 cells) of the native fluid solver against lubrication +
//! side walls + inertia (src/physics/flow_reference.rs), and its ratio to the one-cell mesh.
//! A file of its own: it is the slowest fluid test. Run with `cargo test --profile release-test`.

use fracseal::case::Case;
use fracseal::fluid::native::{NativeFluid, NativeFluidSettings};
use fracseal::fluid::{CouplingFields, FluidProperties, FluidSolver};
use fracseal::geometry::Mesh;
use fracseal::physics::flow_reference::Wedge;
use fracseal::Vec3;
use std::time::Instant;

fn props(density: f64, viscosity: f64, u: f64) -> FluidProperties {
    FluidProperties {
        density,
        viscosity,
        inlet_velocity: Vec3::new(u, 0.0, 0.0),
        gravity: Vec3::new(0.0, 0.0, -9.81),
    }
}

fn baseline_wedge(viscosity: f64) -> Wedge {
    let f = Case::default().fracture;
    Wedge {
        length: f.length,
        height: f.height,
        w_in: f.inlet_width,
        w_out: f.outlet_width,
        u_in: 1.0,
        density: 1700.0,
        viscosity,
    }
}

/// Settings for pseudo-time runs to a steady state: time steps far above the cells' viscous
/// time need more PISO correctors to stay stable (2 suffice at the production step).
fn steady_settings(n_correctors: usize) -> NativeFluidSettings {
    NativeFluidSettings {
        n_correctors,
        pressure_rel_tol: if n_correctors > 2 { 0.01 } else { 0.0 },
        ..Default::default()
    }
}

/// Steady pressure drop of the baseline wedge on nx x ny x nz cells.
fn wedge_drop(
    viscosity: f64,
    ny: usize,
    nz: usize,
    dt: f64,
    n_correctors: usize,
    tol: f64,
) -> (f64, NativeFluid) {
    let mut case = Case::default();
    case.mesh.ny = ny;
    case.mesh.nz = nz;
    let mesh = Mesh::wedge(&case);
    let mut fluid = NativeFluid::new(
        mesh,
        props(1700.0, viscosity, 1.0),
        steady_settings(n_correctors),
    )
    .unwrap();
    let fields = CouplingFields::clear(fluid.mesh().n_cells());
    let t = Instant::now();
    let r = fluid.run_to_steady(dt, &fields, tol, 3000).unwrap();
    let q_in = case.fracture.inlet_area();
    assert!((r.last.inlet_flow / q_in - 1.0).abs() < 1e-12);
    assert!((r.last.outlet_flow / q_in - 1.0).abs() < 1e-8);
    let dp = fluid.inlet_outlet_pressure_difference();
    println!(
        "wedge mu {viscosity} Pa s, {}x{ny}x{nz}: {} steps of {dt} s ({n_correctors} PISO correctors) \
         in {:.2} s, dp = {dp:.1} Pa",
        case.mesh.nx,
        r.steps,
        t.elapsed().as_secs_f64()
    );
    (dp, fluid)
}

#[test]
fn resolved_wedge_matches_lubrication_side_walls_and_inertia() {
    let mu = 0.15;
    let (dp, _) = wedge_drop(mu, 16, 41, 1e-3, 10, 1e-6);
    let w = baseline_wedge(mu);
    let reference = w.resolved_drop();
    let err = dp / reference - 1.0;
    println!(
        "resolved wedge: dp {dp:.0} Pa; reference {reference:.0} Pa = lubrication {:.0} + side \
         walls {:.0} + inertia {:.0}; error {:+.3} %",
        w.lubrication_drop(),
        w.side_wall_correction(),
        w.inertia_drop(),
        100.0 * err
    );
    assert!(
        err.abs() < 0.02,
        "resolved wedge off by {:.3} %",
        100.0 * err
    );
    let (one, _) = wedge_drop(mu, 1, 13, 0.01, 2, 1e-8);
    println!(
        "resolved (50x16x41) / one-cell (50x1x13) pressure drop at {mu} Pa s: {:.3}",
        dp / one
    );
}
