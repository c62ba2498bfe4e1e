//! The generated box cases (the validation's settling box and packed-bed duct) solve the same
//! flow as the native solver on the same mesh, cell by cell:
//! - a duct (inlet at x min, outlet at x max, walls around, off the origin as the Ergun duct)
//!   at Re 0.5 through a packed stretch with a non-uniform void fraction and drag, stepped to
//!   its steady state: p_rgh, U, grad p_rgh and div tau of the openfoam backend equal the
//!   native backend's to 1e-6 of their largest values, and so do the inflow and outflow;
//! - the settling box (walls, outlet on top) with fluid at rest, stirred by a drag blob
//!   moving down (what a settling sphere does to its cell): the transient from rest, compared
//!   at every step, to 1e-6.
//!
//! Both solvers converge each solve to 1e-10 (pressure) and 1e-9 (momentum) normalised
//! residuals, which bounds their difference far below 1e-6.

mod support;

use fracseal::case::Case;
use fracseal::fluid::native::{NativeFluid, NativeFluidSettings};
use fracseal::fluid::openfoam::{OpenFoamFluid, Timeouts};
use fracseal::fluid::{CouplingFields, FluidProperties, FluidSolver};
use fracseal::geometry::Mesh;
use fracseal::Vec3;
use support::openfoam::require_openfoam;

fn both(
    mesh: &Mesh,
    props: FluidProperties,
    dt: f64,
    dir: &std::path::Path,
) -> (NativeFluid, OpenFoamFluid) {
    let mut case = Case::default();
    case.time.cfd_step = dt;
    let native = NativeFluid::new(mesh.clone(), props, NativeFluidSettings::default())
        .unwrap_or_else(|e| panic!("{e:#}"));
    let of = OpenFoamFluid::on_mesh(
        &case,
        mesh.clone(),
        props,
        "box flow test",
        dir,
        Timeouts::default(),
    )
    .unwrap_or_else(|e| panic!("{e:#}"));
    (native, of)
}

/// max |a - b| / max |b| over the cells, for each field.
fn differences(a: &dyn FluidSolver, b: &dyn FluidSolver) -> [f64; 4] {
    let rel3 = |x: &[Vec3], y: &[Vec3]| {
        let scale = y.iter().map(|v| v.norm()).fold(0.0, f64::max);
        x.iter()
            .zip(y)
            .map(|(p, q)| (p - q).norm())
            .fold(0.0, f64::max)
            / scale
    };
    let p_scale = b.pressure().iter().map(|v| v.abs()).fold(0.0, f64::max);
    let dp = a
        .pressure()
        .iter()
        .zip(b.pressure())
        .map(|(p, q)| (p - q).abs())
        .fold(0.0, f64::max)
        / p_scale;
    [
        dp,
        rel3(a.velocity(), b.velocity()),
        rel3(a.pressure_gradient(), b.pressure_gradient()),
        rel3(a.viscous_stress_divergence(), b.viscous_stress_divergence()),
    ]
}

#[test]
fn openfoam_duct_through_a_packed_stretch_equals_native() {
    require_openfoam();
    // 1 mm square duct, 12 cells of 0.25 mm along x from x = -0.5 mm.
    let h = 0.25e-3;
    let (nx, n) = (12, 4);
    let patches = Mesh::duct_patches();
    let mesh = Mesh::cuboid(
        Vec3::new(-2.0 * h, 0.0, 0.0),
        Vec3::new(nx as f64 * h, n as f64 * h, n as f64 * h),
        nx,
        n,
        n,
        patches,
    );
    let (rho, mu, u) = (1000.0, 0.01, 5e-3);
    println!("Re = {:.2}", rho * u * (n as f64 * h) / mu);
    let props = FluidProperties {
        density: rho,
        viscosity: mu,
        inlet_velocity: Vec3::new(u, 0.0, 0.0),
        gravity: Vec3::new(0.0, 0.0, -9.81),
    };
    // A packed stretch (cells 3..9 along x) with eps 0.40-0.50 varying cell by cell, the
    // drag coefficient of a 0.2 mm bed there and a slowly creeping solid.
    let mut fields = CouplingFields::clear(mesh.n_cells());
    for c in 0..mesh.n_cells() {
        let (i, j, k) = mesh.ijk(c);
        if (3..9).contains(&i) {
            let eps = 0.40 + 0.05 * ((i + 2 * j + k) % 3) as f64;
            fields.void_fraction[c] = eps;
            fields.ksl[c] = 150.0 * mu * (1.0 - eps) / (eps * 0.2e-3f64.powi(2));
            fields.us[c] = Vec3::new(1e-4, 0.0, 0.0);
        }
    }
    let dir = tempfile::tempdir().unwrap();
    let dt = 1e-3;
    let (mut native, mut of) = both(&mesh, props, dt, dir.path());
    let t0 = std::time::Instant::now();
    let steps = 400;
    let (mut rn, mut ro) = Default::default();
    let mut change = f64::INFINITY;
    for _ in 0..steps {
        let before = of.velocity().to_vec();
        rn = native.step(dt, &fields).unwrap_or_else(|e| panic!("{e:#}"));
        ro = of.step(dt, &fields).unwrap_or_else(|e| panic!("{e:#}"));
        change = of
            .velocity()
            .iter()
            .zip(&before)
            .map(|(a, b)| (a - b).norm())
            .fold(0.0, f64::max)
            / u;
    }
    let wall = t0.elapsed().as_secs_f64();
    let d = differences(&of, &native);
    of.finish().unwrap_or_else(|e| panic!("{e:#}"));
    let dp = native.inlet_outlet_pressure_difference();
    println!(
        "duct: {steps} steps of {dt} s ({wall:.1} s both), last step's max |dU|/U {change:.1e}; \
         pressure difference {dp:.3} Pa; openfoam vs native: p {:.2e}, U {:.2e}, grad p {:.2e}, \
         div tau {:.2e}; inflow {:.6e} / {:.6e}, outflow {:.6e} / {:.6e} m3/s",
        d[0], d[1], d[2], d[3], ro.inlet_flow, rn.inlet_flow, ro.outlet_flow, rn.outlet_flow
    );
    // The step-to-step change stops at the linear solvers' tolerance floor: with ddtCorr the
    // face flux carries the previous step's (3e-8 after 400 steps and still after 2000).
    assert!(change < 1e-7, "not steady: {change:e}");
    // The flow is what the inlet sets: eps U A with the first cells' eps = 1.
    let area = (n as f64 * h).powi(2);
    assert!((rn.inlet_flow / (u * area) - 1.0).abs() < 1e-9, "{rn:?}");
    for (name, x) in ["p_rgh", "U", "grad p_rgh", "div tau"].iter().zip(d) {
        assert!(x < 1e-6, "{name}: openfoam vs native {x:e}");
    }
    for (a, b) in [
        (ro.inlet_flow, rn.inlet_flow),
        (ro.outlet_flow, rn.outlet_flow),
    ] {
        assert!((a / b - 1.0).abs() < 1e-6, "flows {ro:?} vs {rn:?}");
    }
}

#[test]
fn openfoam_settling_box_stirred_from_rest_equals_native() {
    require_openfoam();
    // The settling box of a 1 mm sphere on 5 x 5 x 50 cells of 5 mm, water.
    let d = 1e-3;
    let patches = Mesh::walls_with_outlet_on_top();
    let mesh = Mesh::cuboid(
        Vec3::zeros(),
        Vec3::new(25.0 * d, 25.0 * d, 250.0 * d),
        5,
        5,
        50,
        patches,
    );
    let props = FluidProperties {
        density: 1000.0,
        viscosity: 1e-3,
        inlet_velocity: Vec3::zeros(),
        gravity: Vec3::new(0.0, 0.0, -9.81),
    };
    // The sphere's cell (centre column, 45th layer): its volume taken out of eps and its drag
    // pulling the fluid down at 0.15 m/s.
    let mut fields = CouplingFields::clear(mesh.n_cells());
    let c = mesh.cell(2, 2, 44);
    let v_p = fracseal::physics::sphere_volume(0.5 * d);
    fields.void_fraction[c] = 1.0 - v_p / mesh.cell_volumes[c];
    let k_sphere = 3.0 * std::f64::consts::PI * props.viscosity * d * 3.0;
    fields.ksl[c] = k_sphere / mesh.cell_volumes[c];
    fields.us[c] = Vec3::new(0.0, 0.0, -0.15);
    let dir = tempfile::tempdir().unwrap();
    let dt = 2e-3;
    let (mut native, mut of) = both(&mesh, props, dt, dir.path());
    let t0 = std::time::Instant::now();
    let mut worst = [0.0f64; 4];
    let steps = 100;
    for _ in 0..steps {
        native.step(dt, &fields).unwrap_or_else(|e| panic!("{e:#}"));
        of.step(dt, &fields).unwrap_or_else(|e| panic!("{e:#}"));
        let d = differences(&of, &native);
        for n in 0..4 {
            worst[n] = worst[n].max(d[n]);
        }
    }
    let wall = t0.elapsed().as_secs_f64();
    let u_max = native
        .velocity()
        .iter()
        .map(|v| v.norm())
        .fold(0.0, f64::max);
    of.finish().unwrap_or_else(|e| panic!("{e:#}"));
    println!(
        "settling box: {steps} steps of {dt} s ({wall:.1} s both), max |U| {u_max:.3e} m/s; \
         worst over the steps, openfoam vs native: p {:.2e}, U {:.2e}, grad p {:.2e}, div tau {:.2e}",
        worst[0], worst[1], worst[2], worst[3]
    );
    assert!(u_max > 1e-3, "the blob did not stir the fluid: {u_max:e}");
    for (name, x) in ["p_rgh", "U", "grad p_rgh", "div tau"].iter().zip(worst) {
        assert!(x < 1e-6, "{name}: openfoam vs native {x:e}");
    }
}
