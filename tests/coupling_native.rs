//! The coupler with the native fluid and the native DEM (release profile:
//! `cargo test --profile release-test --test coupling_native`):
//! - a stream of particles that does not seal: particle volume flux across the fracture inlet
//!   against c / (1 - c) x the fluid flux, the insertion counters, the void-fraction
//!   conservation and the continuity of every step;
//! - single spheres settling in a box of fluid at rest against the Di Felice terminal velocity,
//!   with and without the undisturbed-velocity correction, the slow one both on a cell face and
//!   at a cell centre.

use fracseal::case::{Case, VoidFractionModel};
use fracseal::coupling::void_fraction::divided_offsets;
use fracseal::coupling::Coupler;
use fracseal::fluid::native::{NativeFluid, NativeFluidSettings};
use fracseal::fluid::FluidProperties;
use fracseal::geometry::walls::{box_walls, wedge_walls, Plane};
use fracseal::geometry::Mesh;
use fracseal::particles::native::{NativeDem, NativeDemSettings};
use fracseal::particles::NewParticle;
use fracseal::physics::drag::DragLaw;
use fracseal::Vec3;

/// The particle volume the divided model counts in a wedge of length `l`, independently of
/// the mesh: each satellite's cube (V_p / 29) counts by its part with 0 <= x <= l.
fn inside_volume(x: &Vec3, r: f64, l: f64) -> f64 {
    let v = fracseal::physics::sphere_volume(r) / 29.0;
    let s = v.cbrt();
    divided_offsets()
        .iter()
        .map(|o| {
            let xs = x.x + r * o.x;
            v * (((xs + 0.5 * s).min(l) - (xs - 0.5 * s).max(0.0)).max(0.0)) / s
        })
        .sum()
}

fn coupler(case: &Case, mesh: Mesh, walls: Vec<Plane>) -> Coupler {
    let props = FluidProperties {
        density: case.fluid.density,
        viscosity: case.fluid.viscosity,
        inlet_velocity: Vec3::new(case.inlet.velocity, 0.0, 0.0),
        gravity: Vec3::new(0.0, 0.0, -case.fluid.gravity),
    };
    let fluid = NativeFluid::new(mesh, props, NativeFluidSettings::default()).unwrap();
    let mut ds = NativeDemSettings::from_case(case);
    ds.walls = walls;
    let dem = NativeDem::new(ds).unwrap();
    Coupler::new(
        case.clone(),
        Box::new(fluid),
        Box::new(dem),
        std::sync::Arc::new(fracseal::fluid::native::NativeProbe),
    )
    .unwrap()
}

/// A short wedge (6 mm, 3 columns of 2 mm) with the baseline's taper, particles of 0.33 mm
/// that pass it freely, and a softer modulus (1 GPa) so that the DEM step is the 1e-7 s cap.
fn stream_case() -> Case {
    let mut case = Case::default();
    case.fracture.length = 6e-3;
    case.fracture.outlet_width = 1e-3 - 0.66e-3 * 0.06;
    case.mesh.nx = 3;
    case.particles.youngs_modulus = 1e9;
    case
}

#[test]
fn non_sealing_stream_flux_counters_conservation_continuity() {
    let case = stream_case();
    let mesh = Mesh::wedge(&case);
    let mut cp = coupler(&case, mesh.clone(), wedge_walls(&case.fracture));
    let c = case.injection.concentration;
    let t0 = std::time::Instant::now();
    let (mut max_cont, mut max_fluid_cont, mut max_cons) = (0.0f64, 0.0f64, 0.0f64);
    let mut start = None;
    let steps = 2000;
    assert_eq!(case.coupling.void_fraction, VoidFractionModel::Divided);
    for n in 0..steps {
        let rec = cp.step().unwrap();
        // (b) created + queued = floor(scheduled), within one particle of scheduled.
        assert_eq!(rec.created + rec.queued, rec.scheduled.floor() as u64);
        assert!(rec.scheduled - ((rec.created + rec.queued) as f64) < 1.0);
        assert_eq!(rec.lost, 0, "step {n}");
        // (d) continuity of every step, eps^(n+1) and eps^n (module docs of coupling).
        max_cont = max_cont.max(rec.continuity_error);
        max_fluid_cont = max_fluid_cont.max(rec.fluid_continuity_error);
        if n == steps / 2 - 1 {
            start = Some(rec);
            cp.take_window_means();
        }
        // (c) conservation, every 100 steps.
        if n % 100 == 99 {
            let st = cp.state();
            let p = st.particles;
            // The divided model on the current particles against `inside_volume`.
            let mut vf2 = fracseal::coupling::void_fraction::VoidFraction::new(
                VoidFractionModel::Divided,
                case.coupling.min_void_fraction,
                mesh.n_cells(),
            );
            vf2.compute(&mesh, &p);
            let by_x: f64 = (0..p.len())
                .map(|i| inside_volume(&p.position[i], p.radius[i], case.fracture.length))
                .sum();
            if vf2.clamped == 0 && by_x > 0.0 {
                let solid2: f64 = (0..mesh.n_cells())
                    .map(|c| (1.0 - vf2.eps[c]) * mesh.cell_volumes[c])
                    .sum();
                max_cons = max_cons.max((solid2 / by_x - 1.0).abs());
            }
        }
    }
    let b = *cp.last_record();
    let a = start.unwrap();
    let means = cp.take_window_means();
    assert_eq!(means.steps as usize, steps / 2);
    assert!(
        ((means.inlet_flow * means.duration) / (b.cumulative_inflow - a.cumulative_inflow) - 1.0)
            .abs()
            < 1e-9
    );
    println!(
        "pressure difference: last step {:.1} Pa, mean over the window {:.1} Pa",
        b.pressure_difference, means.pressure_difference
    );
    let particles = b.particle_volume_entered - a.particle_volume_entered;
    let fluid = b.cumulative_inflow - a.cumulative_inflow;
    let ratio = particles / (c / (1.0 - c) * fluid);
    println!(
        "steps {}-{steps}: particle volume across the inlet {particles:.4e} m3, c/(1-c) x fluid {:.4e} m3, ratio {ratio:.4} ({:+.2} %)",
        steps / 2,
        c / (1.0 - c) * fluid,
        100.0 * (ratio - 1.0)
    );
    println!(
        "created {} queued {} removed {} in fracture {}; max continuity error: coupler {max_cont:.2e}, fluid {max_fluid_cont:.2e}; conservation {max_cons:.2e}; dp {:.1} Pa; {:.1} s",
        b.created,
        b.queued,
        b.removed,
        b.particles_in_fracture,
        b.pressure_difference,
        t0.elapsed().as_secs_f64()
    );
    assert!((ratio - 1.0).abs() < 0.02, "{ratio}");
    assert!(b.removed > 500, "the stream passes: {}", b.removed);
    assert!(max_cons < 1e-9, "{max_cons}");
    assert!(max_cont < 1e-6, "{max_cont}");
}

/// Terminal velocity of one sphere settling from rest in a 25 d x 25 d x 250 d box of fluid
/// at rest (cells 5 d; walls, with an outlet on top that fixes the pressure level), starting
/// at height `z0_d` diameters.
#[allow(clippy::too_many_arguments)]
fn settle(
    d: f64,
    rho_p: f64,
    rho_f: f64,
    mu: f64,
    dt: f64,
    steps: usize,
    undisturbed: bool,
    z0_d: f64,
) -> (f64, f64) {
    let mut case = Case::default();
    case.particles.diameter = d;
    case.particles.density = rho_p;
    case.fluid.density = rho_f;
    case.fluid.viscosity = mu;
    case.fracture.inlet_width = d.max(case.fracture.inlet_width);
    case.time.cfd_step = dt;
    case.injection.concentration = 0.0;
    case.coupling.undisturbed_velocity = undisturbed;
    let size = Vec3::new(25.0 * d, 25.0 * d, 250.0 * d);
    let patches = Mesh::walls_with_outlet_on_top();
    let mesh = Mesh::cuboid(Vec3::zeros(), size, 5, 5, 50, patches);
    let mut cp = coupler(&case, mesh, box_walls(Vec3::zeros(), size));
    cp.insert_particles(&[NewParticle {
        component: 0,
        id: 0,
        position: Vec3::new(12.5 * d, 12.5 * d, z0_d * d),
        velocity: Vec3::zeros(),
        radius: 0.5 * d,
    }])
    .unwrap();
    let mut z_at = 0.0;
    let mut eps = 0.0;
    let measure_from = steps * 4 / 5;
    for n in 0..steps {
        cp.step().unwrap();
        if n + 1 == measure_from {
            z_at = cp.state().particles.position[0].z;
        }
        if n >= measure_from {
            eps += cp.exchange.eps_p[0] / (steps - measure_from) as f64;
        }
    }
    let z = cp.state().particles.position[0].z;
    let v = (z_at - z) / ((steps - measure_from) as f64 * dt);
    (v, eps)
}

/// The slow sphere (Re 8e-6) stays where it starts: once on a cell face (225 d, split between
/// two cells: its force and its velocity sample are shared) and once at a cell centre
/// (227.5 d, all in one cell). The measured self-response must hold in both places.
#[test]
fn settling_sphere_reaches_the_di_felice_terminal_velocity() {
    let g = 9.81;
    let mut worst_on: f64 = 0.0;
    for (d, rho_p, rho_f, mu, dt, steps, z0_d) in [
        (0.2e-3, 2700.0, 1000.0, 1.0, 1e-4, 100, 225.0),
        (0.2e-3, 2700.0, 1000.0, 1.0, 1e-4, 100, 227.5),
        (1e-3, 2700.0, 1700.0, 0.01, 5e-4, 2000, 225.0),
        (3e-3, 2500.0, 1000.0, 0.001, 1e-3, 400, 225.0),
    ] {
        let w = DragLaw::DiFelice.terminal_velocity(d, rho_p, rho_f, mu, g, 1.0);
        let re = rho_f * w * d / mu;
        let (v_off, eps) = settle(d, rho_p, rho_f, mu, dt, steps, false, z0_d);
        let (v_on, _) = settle(d, rho_p, rho_f, mu, dt, steps, true, z0_d);
        let w_eps = DragLaw::DiFelice.terminal_velocity(d, rho_p, rho_f, mu, g, eps);
        let e_off = 100.0 * (v_off / w - 1.0);
        let e_on = 100.0 * (v_on / w - 1.0);
        let e_eps = 100.0 * (v_on / w_eps - 1.0);
        println!(
            "d {d:.1e} m, start {z0_d} d, Re {re:.2e}: Di Felice (eps 1) {w:.4e} m/s, at eps {eps:.4} {w_eps:.4e}; simulated without correction {v_off:.4e} ({e_off:+.2} %), with {v_on:.4e} ({e_on:+.2} %, {e_eps:+.2} % against Di Felice at eps)"
        );
        worst_on = worst_on.max(e_on.abs());
        // The self-disturbance makes the uncorrected sphere fall too fast where viscosity
        // spreads it (Re << 1); the correction removes it, to within 1 % of the drag law at
        // the sphere's own eps (the measured response's residual, about -0.5 %).
        if re < 1.0 {
            assert!(e_off > 10.0 && e_eps.abs() < 1.0, "{e_off} {e_eps}");
        }
    }
    // Issue 4's bound, against Di Felice at eps = 1 (the eps effect, about -0.4 to -1.1 %,
    // included).
    assert!(worst_on < 2.0, "{worst_on}");
}

/// Particles as wide as the inlet (d = W_fi) cannot enter the narrowing wedge: they stop at
/// the entrance, in the DEM-only channel, and take part of the first cell column (the part of
/// each that reaches past x = 0), so the fluid inflow eps U A falls.
#[test]
fn inlet_wide_particles_stop_outside_the_inlet() {
    let mut case = stream_case();
    case.particles.diameter = case.fracture.inlet_width;
    case.injection.concentration = 0.3;
    let mesh = Mesh::wedge(&case);
    let mut cp = coupler(&case, mesh, wedge_walls(&case.fracture));
    let q0 = case.inlet.velocity * case.fracture.inlet_area();
    let mut rec = *cp.last_record();
    for _ in 0..1500 {
        rec = cp.step().unwrap();
        assert_eq!(rec.created + rec.queued, rec.scheduled.floor() as u64);
    }
    let st = cp.state();
    let x_max = st
        .particles
        .position
        .iter()
        .map(|p| p.x)
        .fold(f64::MIN, f64::max);
    println!(
        "d = W_fi: created {} queued {} in fracture {}; largest centre x {x_max:.3e} m; inflow {:.4} of U A; dp {:.1} Pa",
        rec.created,
        rec.queued,
        rec.particles_in_fracture,
        rec.inlet_flow / q0,
        rec.pressure_difference
    );
    assert!(rec.created > 50);
    // They wedge in a little (the faces close in by only 0.0066 per unit length, and the modulus
    // here is a soft 1 GPa), but no centre passes half a diameter into the fracture.
    assert!(x_max < 0.5 * case.particles.diameter, "{x_max}");
    assert_eq!(rec.removed, 0);
    assert!(rec.inlet_flow < 0.95 * q0);
}
