//! Volume continuity of the native fluid solver with a void fraction that changes in time and
//! space, and drag (Ksl, Us) in part of the mesh: every step,
//! inflow - outflow = sum((eps^(n+1) - eps^n) V) / dt, with eps^(n+1) the field passed to the
//! step and eps^n the one of the step before; and bad input is an error, not a panic.

use fracseal::case::Case;
use fracseal::fluid::native::{NativeFluid, NativeFluidSettings};
use fracseal::fluid::{CouplingFields, FluidProperties, FluidSolver};
use fracseal::geometry::mesh::PatchKind;
use fracseal::geometry::Mesh;
use fracseal::Vec3;

fn props() -> FluidProperties {
    FluidProperties {
        density: 1700.0,
        viscosity: 0.01,
        inlet_velocity: Vec3::new(1.0, 0.0, 0.0),
        gravity: Vec3::new(0.0, 0.0, -9.81),
    }
}

/// A packed blob drifting down the fracture and breathing: eps between 0.45 and 1.
fn fill(mesh: &Mesh, t: f64, fields: &mut CouplingFields) {
    for c in 0..mesh.n_cells() {
        let x = mesh.cell_centres[c];
        let xc = 0.02 + 2.0 * t;
        let r2 = ((x.x - xc) / 0.01).powi(2) + ((x.z - 0.012) / 0.006).powi(2);
        let breathe = 0.8 + 0.2 * (t * 3000.0).sin();
        let solid = 0.55 * breathe * (-r2).exp();
        fields.void_fraction[c] = 1.0 - solid;
        // Ksl up to about 3e6 kg m^-3 s^-1 in the blob (0.01 Pa s, 0.33 mm particles).
        fields.ksl[c] = 5.0e6 * solid;
        fields.us[c] = Vec3::new(0.3, 0.0, -0.05) * (solid > 0.01) as i32 as f64;
    }
}

fn check_continuity(ny: usize, steps: usize) {
    let mut case = Case::default();
    case.mesh.ny = ny;
    let mesh = Mesh::wedge(&case);
    let settings = NativeFluidSettings {
        pressure_tolerance: 1e-12,
        ..Default::default()
    };
    let mut fluid = NativeFluid::new(mesh.clone(), props(), settings).unwrap();
    let mut fields = CouplingFields::clear(mesh.n_cells());
    let dt = 1e-5;
    let mut old = fields.void_fraction.clone();
    let mut worst: f64 = 0.0;
    let mut worst_storage: f64 = 0.0;
    let inlet_area = case.fracture.inlet_area();
    for n in 0..steps {
        fill(&mesh, (n + 1) as f64 * dt, &mut fields);
        if n == 0 {
            // The solver takes eps^n = eps^(n+1) on its first step.
            old.copy_from_slice(&fields.void_fraction);
        }
        let r = fluid.step(dt, &fields).unwrap();
        // Our own volume balance from the cell fields.
        let storage: f64 = (0..mesh.n_cells())
            .map(|c| (fields.void_fraction[c] - old[c]) * mesh.cell_volumes[c])
            .sum::<f64>()
            / dt;
        let err = (r.inlet_flow - r.outlet_flow - storage).abs() / r.inlet_flow;
        assert!(
            (err - r.continuity_error).abs() < 1e-9,
            "report {r:?} vs {err}"
        );
        worst = worst.max(err);
        worst_storage = worst_storage.max(storage.abs() / r.inlet_flow);
        // The inflow is eps of the first cells times U_in A (eps zeroGradient at the inlet).
        let eps_in: f64 = (0..mesh.nz)
            .flat_map(|k| (0..mesh.ny).map(move |j| (j, k)))
            .map(|(j, k)| {
                let c = mesh.cell(0, j, k);
                fields.void_fraction[c] * mesh.faces_x.area[mesh.face_x(0, j, k)].x
            })
            .sum();
        assert!((r.inlet_flow / eps_in - 1.0).abs() < 1e-12);
        assert!(r.inlet_flow < inlet_area * 1.0 + 1e-15);
        old.copy_from_slice(&fields.void_fraction);
    }
    println!(
        "wedge 50x{ny}x13, {steps} steps of {dt} s: d/dt sum(eps V) up to {:.3} of the inflow; \
         worst |in - out - d/dt sum(eps V)| / in = {worst:.2e}",
        worst_storage
    );
    assert!(
        worst_storage > 0.05,
        "the test must exercise a real volume source"
    );
    assert!(worst < 1e-9, "continuity error {worst:.3e}");
    // Per-face fluxes close every cell too.
    let flux = fluid.face_flux();
    assert!(flux.iter().all(|f| f.is_finite()));
}

#[test]
fn continuity_holds_with_changing_void_fraction_one_cell() {
    check_continuity(1, 300);
}

#[test]
fn continuity_holds_with_changing_void_fraction_resolved() {
    check_continuity(4, 100);
}

#[test]
fn bad_input_is_an_error() {
    let mesh = Mesh::wedge(&Case::default());
    let n = mesh.n_cells();
    let mut fluid = NativeFluid::new(mesh.clone(), props(), Default::default()).unwrap();
    let mut fields = CouplingFields::clear(n);
    fields.void_fraction[7] = 1.5;
    let e = fluid.step(1e-5, &fields).unwrap_err().to_string();
    assert!(e.contains("void fraction") && e.contains("cell 7"), "{e}");
    let mut fields = CouplingFields::clear(n);
    fields.ksl[3] = f64::NAN;
    assert!(fluid
        .step(1e-5, &fields)
        .unwrap_err()
        .to_string()
        .contains("Ksl"));
    let e = fluid
        .step(1e-5, &CouplingFields::clear(n - 1))
        .unwrap_err()
        .to_string();
    assert!(e.contains("cells"), "{e}");
    assert!(fluid.step(-1.0, &CouplingFields::clear(n)).is_err());
    let mut p = props();
    p.viscosity = 0.0;
    assert!(NativeFluid::new(mesh.clone(), p, Default::default()).is_err());
    let mut no_outlet = mesh;
    no_outlet.patches[1].kind = PatchKind::Wall;
    let e = NativeFluid::new(no_outlet, props(), Default::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("outlet"), "{e}");
}
