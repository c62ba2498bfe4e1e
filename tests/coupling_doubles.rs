//! The coupler against test doubles of the two solver traits (a prescribed uniform flow and a
//! ballistic particle solver): void-fraction conservation, insertion counters and flux,
//! the continuity bookkeeping, and the force assembly of a settling particle.
//! Run with `cargo test --profile release-test --test coupling_doubles`.

mod support;

use fracseal::case::{Case, VoidFractionModel};
use fracseal::coupling::void_fraction::{divided_offsets, VoidFraction};
use fracseal::coupling::Coupler;
use fracseal::geometry::Mesh;
use fracseal::particles::{NewParticle, ParticleState};
use fracseal::physics::drag::DragLaw;
use fracseal::physics::sphere_volume;
use fracseal::Vec3;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use support::doubles::{Ballistic, UniformFluid};
use support::seed::{test_seed_or, NamedOnFailure};

/// The particle volume the divided model counts in a wedge of length `l`, computed here
/// independently of the mesh: each of the 29 satellites carries V_p / 29 as a cube of side
/// (V_p / 29)^(1/3) about its point, and the part of the cube with 0 <= x <= l counts (the
/// faces, bottom and top are walls, which keep the volume in the mesh).
fn inside_volume(x: &Vec3, r: f64, l: f64) -> f64 {
    let v = sphere_volume(r) / 29.0;
    let s = v.cbrt();
    divided_offsets()
        .iter()
        .map(|o| {
            let xs = x.x + r * o.x;
            let overlap = ((xs + 0.5 * s).min(l) - (xs - 0.5 * s).max(0.0)).max(0.0);
            v * overlap / s
        })
        .sum()
}

/// Random particle centres in the baseline wedge: `inner` wholly inside (clear of the inlet,
/// the outlet and the walls by r), plus `straddling` ones across the inlet and the outlet, and a
/// few overlapping a fracture face by 10 % of r; drawn from `seed`.
fn wedge_particles(
    case: &Case,
    inner: usize,
    straddling: usize,
    seed: u64,
) -> (Vec<Vec3>, Vec<f64>) {
    let f = &case.fracture;
    let r = case.particles.radius();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut pos = Vec::new();
    let at = |x: f64, rng: &mut ChaCha8Rng, overlap: bool| {
        let half = 0.5 * f.aperture(x.clamp(0.0, f.length));
        // The faces lean in by s = (w_out - w_in)/(2L); keep clear by r / cos.
        let clear = r * 1.0001;
        let y = if overlap {
            half - 0.9 * r
        } else {
            rng.gen_range(-(half - clear)..(half - clear))
        };
        Vec3::new(x, y, rng.gen_range(r..f.height - r))
    };
    for _ in 0..inner {
        // Clear of x = 0 and x = L by r; the aperture at the outlet (0.34 mm) still fits
        // d = 0.33 mm.
        let x = rng.gen_range(r..f.length - r);
        let p = at(x, &mut rng, false);
        pos.push(p);
    }
    for n in 0..straddling {
        let x = if n % 2 == 0 {
            rng.gen_range(-r..r)
        } else {
            f.length + rng.gen_range(-r..r)
        };
        let p = at(x, &mut rng, false);
        pos.push(p);
    }
    for _ in 0..5 {
        let x = rng.gen_range(0.2 * f.length..0.8 * f.length);
        let p = at(x, &mut rng, true);
        pos.push(p);
    }
    let n = pos.len();
    (pos, vec![r; n])
}

fn state<'a>(id: &'a [u64], pos: &'a [Vec3], vel: &'a [Vec3], rad: &'a [f64]) -> ParticleState<'a> {
    ParticleState {
        component: &[],
        id,
        position: pos,
        velocity: vel,
        omega: vel,
        radius: rad,
    }
}

#[test]
fn divided_void_fraction_conserves_particle_volume() {
    let case = Case::default();
    let mesh = Mesh::wedge(&case);
    let f = &case.fracture;
    let seed = test_seed_or(11, "divided_void_fraction_conserves_particle_volume");
    let _named = NamedOnFailure(seed);
    // 1000 inner particles: about 2 per cell on average, no cell near the clamp.
    let (pos, rad) = wedge_particles(&case, 1000, 0, seed);
    let n = pos.len();
    let id: Vec<u64> = (0..n as u64).collect();
    let vel = vec![Vec3::zeros(); n];
    let mut vf = VoidFraction::new(VoidFractionModel::Divided, 0.1, mesh.n_cells());
    vf.compute(&mesh, &state(&id, &pos, &vel, &rad));
    assert_eq!(vf.clamped, 0);
    let solid: f64 = (0..mesh.n_cells())
        .map(|c| (1.0 - vf.eps[c]) * mesh.cell_volumes[c])
        .sum();
    let exact: f64 = rad.iter().map(|&r| sphere_volume(r)).sum();
    let err = (solid / exact - 1.0).abs();
    println!("fully inside: {n} particles, relative error {err:.2e}");
    assert!(err < 1e-9, "{err}");

    // Straddling the inlet and outlet: the parts of the satellite cubes with 0 <= x <= L count.
    let (pos, rad) = wedge_particles(&case, 600, 200, seed);
    let n = pos.len();
    let id: Vec<u64> = (0..n as u64).collect();
    let vel = vec![Vec3::zeros(); n];
    vf.compute(&mesh, &state(&id, &pos, &vel, &rad));
    assert_eq!(vf.clamped, 0);
    let expected: f64 = pos
        .iter()
        .zip(&rad)
        .map(|(x, &r)| inside_volume(x, r, f.length))
        .sum();
    let solid: f64 = (0..mesh.n_cells())
        .map(|c| (1.0 - vf.eps[c]) * mesh.cell_volumes[c])
        .sum();
    let err = (solid / expected - 1.0).abs();
    let total: f64 = rad.iter().map(|&r| sphere_volume(r)).sum();
    println!(
        "with straddlers: in mesh {:.4} of the particle volume, relative error {err:.2e}",
        expected / total
    );
    assert!(expected < total * 0.99);
    assert!(err < 1e-9, "{err}");

    // The centre model counts whole particles by their centre.
    let mut vc = VoidFraction::new(VoidFractionModel::Centre, 0.1, mesh.n_cells());
    vc.compute(&mesh, &state(&id, &pos, &vel, &rad));
    let solid: f64 = (0..mesh.n_cells())
        .map(|c| (1.0 - vc.eps[c]) * mesh.cell_volumes[c])
        .sum();
    let expected: f64 = pos
        .iter()
        .zip(&rad)
        .filter(|(x, _)| (0.0..=f.length).contains(&x.x))
        .map(|(_, &r)| sphere_volume(r))
        .sum();
    assert!((solid / expected - 1.0).abs() < 1e-9);
}

#[test]
fn clamp_holds_eps_at_the_minimum() {
    let case = Case::default();
    let mesh = Mesh::wedge(&case);
    // 200 coincident particles in one cell: far more volume than the cell holds.
    let c0 = mesh.cell(10, 0, 6);
    let pos = vec![mesh.cell_centres[c0]; 200];
    let rad = vec![case.particles.radius(); 200];
    let id: Vec<u64> = (0..200).collect();
    let vel = vec![Vec3::zeros(); 200];
    let mut vf = VoidFraction::new(VoidFractionModel::Divided, 0.1, mesh.n_cells());
    vf.compute(&mesh, &state(&id, &pos, &vel, &rad));
    assert!(vf.clamped >= 1);
    assert_eq!(vf.eps[c0], 0.1);
    assert!(vf.eps.iter().all(|&e| (0.1..=1.0).contains(&e)));
}

/// A short wedge (1 cm, 5 columns) with the uniform flow double and ballistic particles that
/// ride the flow (no gravity, no pressure gradient).
fn stream_case() -> Case {
    let mut case = Case::default();
    case.fracture.length = 0.01;
    case.fracture.outlet_width = 0.934e-3;
    case.mesh.nx = 5;
    case.fluid.gravity = 0.0;
    case
}

#[test]
fn insertion_counters_flux_and_continuity() {
    let case = stream_case();
    let mesh = Mesh::wedge(&case);
    let fluid = UniformFluid::new(mesh, Vec3::new(1.0, 0.0, 0.0), Vec3::zeros());
    let dem = Ballistic::new(case.particles.density, Vec3::zeros());
    let mut cp = coupler(case.clone(), Box::new(fluid), Box::new(dem));
    let c = case.injection.concentration;
    let mut start = None;
    let mut last = None;
    let mut max_cont: f64 = 0.0;
    let t0 = std::time::Instant::now();
    for n in 0..3000 {
        let rec = cp.step().unwrap();
        // The counters balance the particle solver's own count: every created particle is
        // in the solver until it is removed (none is lost here).
        assert_eq!(rec.particles as u64, rec.created - rec.removed, "{rec:?}");
        // created + queued is within one particle of scheduled.
        assert!(rec.scheduled - (rec.created + rec.queued) as f64 >= 0.0);
        assert!(rec.scheduled - ((rec.created + rec.queued) as f64) < 1.0);
        assert_eq!(rec.lost, 0);
        // Continuity with eps^(n+1) (this step's) and eps^n (the previous step's).
        max_cont = max_cont.max(rec.continuity_error);
        if n == 999 {
            start = Some(rec);
        }
        last = Some(rec);
    }
    let (a, b) = (start.unwrap(), last.unwrap());
    let particles = b.particle_volume_entered - a.particle_volume_entered;
    let fluid = b.cumulative_inflow - a.cumulative_inflow;
    let ratio = particles / (c / (1.0 - c) * fluid);
    println!(
        "steps 1000-3000: particle volume in {particles:.4e} m3, c/(1-c) x fluid in {:.4e} m3, ratio {ratio:.4}; created {} queued {} removed {}; max continuity error {max_cont:.1e}; {:.2} s",
        c / (1.0 - c) * fluid,
        b.created,
        b.queued,
        b.removed,
        t0.elapsed().as_secs_f64()
    );
    assert!((ratio - 1.0).abs() < 0.02, "{ratio}");
    assert!(b.removed > 1000, "{}", b.removed);
    assert!(max_cont < 1e-9, "{max_cont}");
    // The fluid inflow fell below U A as the particles took part of the first column.
    let q0 = case.inlet.velocity * case.fracture.inlet_area();
    assert!(b.inlet_flow < q0 && b.inlet_flow > 0.8 * q0);
    // Ids are unique and increasing over the run.
    let st = cp.state();
    assert!(st.particles.id.windows(2).all(|w| w[1] > w[0]));
}

#[test]
fn full_channel_queues_instead_of_dropping() {
    // Frozen particles as wide as the channel (d = W_fi) fill the insertion zone; further
    // insertions find no room and are queued and counted, never dropped.
    let mut case = stream_case();
    case.particles.diameter = case.fracture.inlet_width;
    case.injection.concentration = 0.5;
    let mesh = Mesh::wedge(&case);
    let fluid = UniformFluid::new(mesh, Vec3::new(1.0, 0.0, 0.0), Vec3::zeros());
    let mut dem = Ballistic::new(case.particles.density, Vec3::zeros());
    dem.frozen = true;
    let mut cp = coupler(case, Box::new(fluid), Box::new(dem));
    let mut rec = *cp.last_record();
    for _ in 0..300 {
        rec = cp.step().unwrap();
        // Frozen and never removed: every created particle stays in the solver.
        assert_eq!(rec.particles as u64, rec.created, "{rec:?}");
        assert!(rec.scheduled - ((rec.created + rec.queued) as f64) < 1.0);
    }
    println!(
        "scheduled {:.2}, created {}, queued {}",
        rec.scheduled, rec.created, rec.queued
    );
    assert!(rec.created >= 5 && rec.queued > 50, "{rec:?}");
    let st = cp.state();
    let p = st.particles;
    for a in 0..p.len() {
        assert!(p.position[a].y.abs() < 1e-15 && p.position[a].x < 0.0);
        for b in 0..a {
            assert!((p.position[a] - p.position[b]).norm() >= 2.0 * p.radius[a] * (1.0 - 1e-9));
        }
    }
}

/// One particle settling in a box of fluid at rest: the coupler's forces (drag, and the
/// buoyancy through grad p = rho_f g) bring the ballistic double to the Di Felice terminal
/// velocity at the eps it sees.
#[test]
fn settling_force_balance_reaches_terminal_velocity() {
    for (d, rho_p, rho_f, mu, dt, steps) in [
        (0.2e-3, 2700.0, 1000.0, 1.0, 1e-5, 300),
        (1e-3, 2500.0, 1000.0, 1e-3, 1e-4, 3000),
    ] {
        let mut case = Case::default();
        case.particles.diameter = d;
        case.particles.density = rho_p;
        case.fluid.density = rho_f;
        case.fluid.viscosity = mu;
        case.time.cfd_step = dt;
        case.injection.concentration = 0.0;
        let size = Vec3::new(25.0 * d, 25.0 * d, 250.0 * d);
        let mesh = Mesh::cuboid(Vec3::zeros(), size, 6, 6, 60, Mesh::all_walls());
        let fluid = UniformFluid::new(mesh, Vec3::zeros(), Vec3::zeros());
        let g = Vec3::new(0.0, 0.0, -case.fluid.gravity);
        let dem = Ballistic::new(rho_p, g);
        let mut cp = coupler(case.clone(), Box::new(fluid), Box::new(dem));
        cp.insert_particles(&[NewParticle {
            component: 0,
            id: 0,
            position: Vec3::new(12.5 * d, 12.5 * d, 240.0 * d),
            velocity: Vec3::zeros(),
            radius: 0.5 * d,
        }])
        .unwrap();
        for _ in 0..steps {
            cp.step().unwrap();
        }
        let v = cp.state().particles.velocity[0].z;
        let eps = cp.exchange.eps_p[0];
        let w = DragLaw::DiFelice.terminal_velocity(d, rho_p, rho_f, mu, case.fluid.gravity, eps);
        let err = (-v / w - 1.0).abs();
        println!(
            "d {d} mu {mu}: eps {eps:.5}, v {:.5e}, Di Felice {w:.5e}, error {:.3} %",
            -v,
            100.0 * err
        );
        assert!(err < 2e-3, "{err}");
    }
}

/// A coupler over two test doubles, with the native fluid probe (as the backend factory gives).
fn coupler(
    case: fracseal::case::Case,
    fluid: Box<dyn fracseal::fluid::FluidSolver>,
    particles: Box<dyn fracseal::particles::ParticleSolver>,
) -> Coupler {
    Coupler::new(
        case,
        fluid,
        particles,
        fracseal::run::Backends::native().probe(),
    )
    .unwrap()
}
