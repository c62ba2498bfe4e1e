//! The native DEM's contact energy ledger (`NativeDem::set_energy_ledger`, energy.rs) against
//! analytic results:
//! - a damped head-on collision dissipates 1 - e^2 of its kinetic energy (e the restitution
//!   the collision realises), and the contact balance W_c + dE_el + D closes to second order
//!   in the step;
//! - a sphere sliding down an incline (rotation locked) dissipates mu m g cos(a) per metre;
//! - on a bed with walls, friction, drag and gravity the kinetic energy change equals the
//!   booked work to rounding, and the ledger leaves the results bitwise as they are.

use fracseal::geometry::walls::box_walls;
use fracseal::geometry::Plane;
use fracseal::particles::native::{EnergyLedger, NativeDem, NativeDemSettings};
use fracseal::particles::{CouplingForces, NewParticle, ParticleSolver};
use fracseal::Vec3;

mod support;
use support::R;

/// Two equal spheres of the baseline material (restitution `e`) approaching head-on at `v`
/// each, stepped through the whole contact at `dt`; returns the ledger and the kinetic
/// energies before and after.
fn collision(e: f64, v: f64, dt: f64) -> (EnergyLedger, f64, f64) {
    let mat = support::baseline_with_restitution(e);
    let mut s = NativeDemSettings::new(mat);
    s.friction = 0.6;
    let mut dem = NativeDem::new(s).unwrap();
    let gap = 20.0 * v * dt;
    dem.insert(&[
        NewParticle {
            component: 0,
            id: 1,
            position: Vec3::new(-R - gap, 0.0, 0.0),
            velocity: Vec3::new(v, 0.0, 0.0),
            radius: R,
        },
        NewParticle {
            component: 0,
            id: 2,
            position: Vec3::new(R + gap, 0.0, 0.0),
            velocity: Vec3::new(-v, 0.0, 0.0),
            radius: R,
        },
    ])
    .unwrap();
    let m = mat.sphere_mass(R);
    let ke = |dem: &NativeDem| {
        dem.state()
            .velocity
            .iter()
            .map(|u| 0.5 * m * u.norm_squared())
            .sum::<f64>()
    };
    let ke0 = ke(&dem);
    dem.set_energy_ledger(true);
    // The Hertz contact at 1 m/s lasts about 1 us: 40 us covers approach, contact and parting.
    let steps = (40e-6 / dt).round() as usize;
    dem.advance(dt, steps).unwrap();
    let x = dem.state().position;
    assert!(
        (x[1] - x[0]).norm() > 2.0 * R,
        "the spheres are still in contact"
    );
    (dem.energy_ledger().unwrap(), ke0, ke(&dem))
}

#[test]
fn a_damped_collision_dissipates_the_kinetic_energy_it_loses() {
    let (e, v) = (0.5, 1.0);
    let mut residuals = Vec::new();
    for dt in [4e-8, 2e-8, 1e-8] {
        let (l, ke0, ke1) = collision(e, v, dt);
        let lost = ke0 - ke1;
        let e_realised = (ke1 / ke0).sqrt();
        println!(
            "dt {dt:.0e}: e {e_realised:.4}, lost {:.4} KE0, dissipated {:.4} KE0 (normal {:.4}, tangential {:.2e}, sliding {:.2e}), residual {:.2e} KE0, unbooked {:.1e} KE0, elastic left {:.2e} J",
            lost / ke0,
            l.dissipated_j() / ke0,
            l.normal_damping_j / ke0,
            l.tangential_damping_j / ke0,
            l.sliding_j / ke0,
            l.normal_residual_j() / ke0,
            l.unbooked_j() / ke0,
            l.elastic_now_j
        );
        assert!(l.unbooked_j().abs() < 1e-12 * ke0);
        // The contact ended: nothing stored, and the contacts' work is the kinetic change.
        assert_eq!(l.elastic_now_j, 0.0);
        assert!((l.kinetic_change_j + lost).abs() < 1e-12 * ke0);
        assert!(l.kinetic_residual_j().abs() < 1e-12 * ke0);
        // Head-on: no tangential motion.
        assert!(l.tangential_damping_j.abs() + l.sliding_j.abs() < 1e-12 * ke0);
        // The model's restitution is e (tests/dem_collisions.rs, within 2 %); what it
        // loses is 1 - e^2 of the energy, and the ledger finds it as dissipation.
        assert!((e_realised / e - 1.0).abs() < 0.02, "e = {e_realised}");
        assert!(
            (l.dissipated_j() / lost - 1.0).abs() < 0.01,
            "dissipated {} of {} J lost",
            l.dissipated_j(),
            lost
        );
        residuals.push(l.normal_residual_j().abs() / ke0);
    }
    // Second order: halving the step quarters the residual (3x-5x allowed for the phase of
    // the contact's start within a step).
    println!("{residuals:?}");
    for w in residuals.windows(2) {
        let ratio = w[0] / w[1];
        assert!((2.5..6.0).contains(&ratio), "residuals {residuals:?}");
    }
}

#[test]
fn a_sliding_sphere_dissipates_coulomb_friction_times_distance() {
    let mat = support::baseline();
    let (g, mu, a) = (9.81, 0.3, 0.5f64);
    let mut s = NativeDemSettings::new(mat);
    s.wall_friction = mu;
    s.gravity = Vec3::new(g * a.sin(), 0.0, -g * a.cos());
    s.walls = vec![Plane::new(Vec3::zeros(), Vec3::z(), "incline")];
    s.lock_rotation = true;
    let m = mat.sphere_mass(R);
    let dn = (m * g * a.cos() / (4.0 / 3.0 * mat.effective_youngs() * R.sqrt())).powf(2.0 / 3.0);
    let mut dem = NativeDem::new(s).unwrap();
    dem.insert(&[NewParticle {
        component: 0,
        id: 1,
        position: Vec3::new(0.0, 0.0, R - dn),
        velocity: Vec3::zeros(),
        radius: R,
    }])
    .unwrap();
    let dt = 1e-7;
    // Past the start-up of the tangential spring (tests/dem_incline.rs).
    dem.advance(dt, 10_000).unwrap();
    let x0 = dem.state().position[0].x;
    dem.set_energy_ledger(true);
    dem.advance(dt, 20_000).unwrap();
    let distance = dem.state().position[0].x - x0;
    let l = dem.energy_ledger().unwrap();
    let coulomb = mu * m * g * a.cos() * distance;
    println!(
        "slid {distance:.3e} m: sliding {:.6e} J against mu N d = {coulomb:.6e} J, normal damping {:.2e} J, residual {:.2e} J",
        l.sliding_j,
        l.normal_damping_j,
        l.normal_residual_j()
    );
    assert!(distance > 1e-6, "it did not slide: {distance}");
    assert!((l.sliding_j / coulomb - 1.0).abs() < 1e-3);
    // The contact sticks only in the odd step where the spring falls just short of the limit
    // (its damping is 0.15 % of the sliding here).
    assert!(
        l.tangential_damping_j < 1e-2 * l.sliding_j,
        "tangential damping {} J",
        l.tangential_damping_j
    );
    // Work-energy: gravity's work less the friction's is the kinetic energy gained.
    assert!(l.kinetic_residual_j().abs() < 1e-9 * l.gravity_work_j);
    assert!(l.normal_residual_j().abs() < 1e-3 * l.sliding_j);
}

/// A bed of `n` spheres poured into a box with friction, gravity and a drag towards a flow.
fn bed(ledger_from_step: Option<usize>) -> (NativeDem, Option<EnergyLedger>) {
    let mat = support::baseline();
    let mut s = NativeDemSettings::new(mat);
    s.friction = 0.5;
    s.wall_friction = 0.4;
    s.gravity = Vec3::new(0.0, 0.0, -9.81);
    s.walls = box_walls(Vec3::zeros(), Vec3::new(2e-3, 1e-3, 4e-3));
    let mut dem = NativeDem::new(s).unwrap();
    let mut particles = Vec::new();
    let mut id = 0;
    for k in 0..6 {
        for j in 0..3 {
            for i in 0..6 {
                let jitter = ((id * 7919) % 13) as f64 * 1e-6;
                particles.push(NewParticle {
                    component: 0,
                    id,
                    position: Vec3::new(
                        (0.17 + 0.33 * i as f64) * 1e-3 + jitter,
                        (0.17 + 0.33 * j as f64) * 1e-3,
                        (0.17 + 0.34 * k as f64) * 1e-3,
                    ),
                    velocity: Vec3::new(0.0, 0.0, -0.05),
                    radius: R * (1.0 - 0.02 * (id % 3) as f64),
                });
                id += 1;
            }
        }
    }
    dem.insert(&particles).unwrap();
    let n = particles.len();
    dem.set_coupling(&CouplingForces {
        drag_coefficient: vec![2e-5; n],
        fluid_velocity: vec![Vec3::new(0.02, 0.0, 0.0); n],
        explicit_force: vec![Vec3::new(0.0, 1e-7, 0.0); n],
    })
    .unwrap();
    let dt = 3e-8;
    let mut ledger = None;
    for step in 0..40 {
        if ledger_from_step == Some(step) {
            dem.set_energy_ledger(true);
        }
        dem.advance(dt, 250).unwrap();
        ledger = dem.energy_ledger();
    }
    (dem, ledger)
}

fn bits(dem: &NativeDem) -> Vec<u64> {
    let s = dem.state();
    s.position
        .iter()
        .chain(s.velocity)
        .chain(s.omega)
        .flat_map(|v| v.iter().map(|c| c.to_bits()).collect::<Vec<_>>())
        .collect()
}

#[test]
fn on_a_bed_the_ledger_books_every_joule_and_changes_nothing() {
    let (plain, _) = bed(None);
    let (with, ledger) = bed(Some(10));
    assert!(
        bits(&plain) == bits(&with),
        "the ledger changed the results"
    );
    let l = ledger.unwrap();
    println!("{l:#?}");
    println!(
        "contact residual {:.3e} of {:.3e} J dissipated, unbooked {:.3e}; kinetic residual {:.3e} of {:.3e} J",
        l.normal_residual_j(),
        l.dissipated_j(),
        l.unbooked_j(),
        l.kinetic_residual_j(),
        l.kinetic_change_j.abs()
    );
    assert_eq!(l.sub_steps, 30 * 250);
    let scale = l.gravity_work_j.abs() + l.fluid_work_j.abs() + l.contact_work_j.abs();
    assert!(l.kinetic_residual_j().abs() < 1e-10 * scale);
    assert!(l.dissipated_j() > 0.0 && l.sliding_j > 0.0 && l.tangential_damping_j > 0.0);
    // The parts add up to the kernel's contact force, but for the first kick (the ledger
    // came on between two evaluations and weighs its damping at the velocity after the kick).
    assert!(
        l.unbooked_j().abs() < 1e-3 * l.dissipated_j(),
        "unbooked {}",
        l.unbooked_j()
    );
    // The integration error is small against what the bed dissipates at 0.17 t_Rayleigh.
    assert!(l.normal_residual_j().abs() < 1e-2 * l.dissipated_j());
}

/// Particles inserted, then an advance of no steps (the force pass alone), then steps: the
/// ledger evaluates the new particles' contacts before it books (it read the old particle
/// count and indexed past its parts before).
#[test]
fn an_insertion_followed_by_an_advance_of_no_steps_keeps_the_ledger() {
    let (mut dem, _) = bed(Some(0));
    let n = dem.state().len() as u64;
    dem.insert(&[NewParticle {
        component: 0,
        id: n,
        position: Vec3::new(1e-3, 0.5e-3, 3.7e-3),
        velocity: Vec3::zeros(),
        radius: R,
    }])
    .unwrap();
    dem.set_coupling(&CouplingForces {
        drag_coefficient: vec![2e-5; n as usize + 1],
        fluid_velocity: vec![Vec3::new(0.02, 0.0, 0.0); n as usize + 1],
        explicit_force: vec![Vec3::new(0.0, 1e-7, 0.0); n as usize + 1],
    })
    .unwrap();
    dem.advance(3e-8, 0).unwrap();
    dem.advance(3e-8, 250).unwrap();
    let l = dem.energy_ledger().expect("the ledger is on");
    // The balance still closes: the kinetic energy change is the booked work.
    let scale = l.gravity_work_j.abs() + l.fluid_work_j.abs() + l.contact_work_j.abs();
    assert!(
        l.kinetic_residual_j().abs() < 1e-10 * scale,
        "kinetic residual {:e} of {scale:e} J",
        l.kinetic_residual_j()
    );
}
