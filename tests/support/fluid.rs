//! Shared set-up of the native fluid tests: properties, the baseline wedge reference, steady
//! runs of the wedge.
#![allow(dead_code, unused_imports)]

pub use fracseal::case::Case;
pub use fracseal::fluid::native::{NativeFluid, NativeFluidSettings};
pub use fracseal::fluid::{CouplingFields, FluidProperties, FluidSolver};
pub use fracseal::geometry::mesh::{Patch, PatchKind};
pub use fracseal::geometry::Mesh;
pub use fracseal::physics::flow_reference::{duct_pressure_gradient, Wedge};
pub use fracseal::Vec3;
pub use std::time::Instant;

pub fn props(density: f64, viscosity: f64, u: f64) -> FluidProperties {
    FluidProperties {
        density,
        viscosity,
        inlet_velocity: Vec3::new(u, 0.0, 0.0),
        gravity: Vec3::new(0.0, 0.0, -9.81),
    }
}

pub fn baseline_wedge(viscosity: f64) -> Wedge {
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
pub fn steady_settings(n_correctors: usize) -> NativeFluidSettings {
    NativeFluidSettings {
        n_correctors,
        pressure_rel_tol: if n_correctors > 2 { 0.01 } else { 0.0 },
        ..Default::default()
    }
}

/// Steady pressure drop of the baseline wedge on nx x ny x nz cells.
pub fn wedge_drop(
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
