//! The concentration the coupler's insertion can deliver, which bounds
//! `injection.concentration` (`case::MAX_CONCENTRATION`).
//!
//! The insertion (`coupling::insertion`) places queued particles at random, non-overlapping
//! positions in a zone at the upstream end of the inlet channel, 30 tries each per step; what
//! finds no room stays queued. The stream leaves the zone at the inlet velocity, so the solids
//! fraction it can carry is that of a random sequential packing of the zone, refilled as the
//! stream moves on (3D random sequential adsorption saturates at 0.38; in a channel a few
//! diameters wide, less). Here the stream moves as a plug at the inlet velocity (no DEM), which
//! is the most the insertion can deliver: a slower stream only fills the zone sooner.

use fracseal::case::{Case, MAX_CONCENTRATION};
use fracseal::coupling::insertion::{Insertion, InsertionSettings};
use fracseal::particles::ParticleState;
use fracseal::Vec3;

/// Fraction of the scheduled particles created over the second half of `steps` coupling steps
/// of the case's inlet channel, with the stream moving as a plug at the inlet velocity.
fn delivered(case: &Case, steps: usize) -> f64 {
    let f = &case.fracture;
    let dt = case.time.cfd_step;
    let u = case.inlet.velocity;
    let mut ins = Insertion::new(InsertionSettings {
        channel_length: f.inlet_channel_length,
        channel_width: f.inlet_width,
        height: f.height,
        outlet_x: f.length,
        radius: case.particles.radius(),
        concentration: case.injection.concentration,
        velocity: Vec3::new(u, 0.0, 0.0),
        seed: case.injection.seed,
        attempts: 30,
        enabled: true,
        bounds_lo: Vec3::new(-f.inlet_channel_length, -f.inlet_width, 0.0),
        bounds_hi: Vec3::new(f.length, f.inlet_width, f.height),
    });
    let q = u * f.inlet_area();
    let (mut id, mut pos, mut vel, mut rad) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let (mut s0, mut c0) = (0.0, 0);
    for step in 0..steps {
        if step == steps / 2 {
            (s0, c0) = (ins.scheduled, ins.created);
        }
        ins.schedule(q, dt);
        let omega = vec![Vec3::zeros(); id.len()];
        ins.plan_insertions(&ParticleState {
            component: &[],
            id: &id,
            position: &pos,
            velocity: &vel,
            omega: &omega,
            radius: &rad,
        });
        for p in &ins.new_particles {
            id.push(p.id);
            pos.push(p.position);
            vel.push(p.velocity);
            rad.push(p.radius);
        }
        // The plug moves on; particles past the channel no longer matter to the zone.
        for x in pos.iter_mut() {
            x.x += u * dt;
        }
        let keep: Vec<bool> = pos.iter().map(|x| x.x < 0.0).collect();
        let mut k = keep.iter();
        id.retain(|_| *k.next().unwrap());
        for v in [&mut pos, &mut vel] {
            let mut k = keep.iter();
            v.retain(|_| *k.next().unwrap());
        }
        let mut k = keep.iter();
        rad.retain(|_| *k.next().unwrap());
    }
    (ins.created - c0) as f64 / (ins.scheduled - s0)
}

/// The baseline channel (W_fi = 1 mm, 2 mm long), 5 mm high to keep the test short.
fn channel(d: f64, c: f64) -> Case {
    let mut case = Case::default();
    case.fracture.height = 5e-3;
    case.fracture.inlet_channel_length = 2e-3f64.max(2.0 * d);
    case.particles.diameter = d;
    case.injection.concentration = c;
    case
}

#[test]
fn the_insertion_delivers_the_largest_accepted_concentration() {
    for d in [0.1e-3, 0.2e-3, 0.33e-3, 0.5e-3, 1.0e-3] {
        let got = delivered(&channel(d, MAX_CONCENTRATION), 1500);
        println!("d = {d:e} m, c = {MAX_CONCENTRATION}: delivered {got:.3}");
        assert!(
            got > 0.99,
            "d = {d}: only {got:.3} of the scheduled particles enter"
        );
    }
}

#[test]
#[ignore = "a survey of the deliverable concentration (prints a table)"]
fn survey_of_the_deliverable_concentration() {
    for d in [0.1e-3, 0.2e-3, 0.33e-3, 0.5e-3, 1.0e-3] {
        for c in [0.1, 0.2, 0.21, 0.22, 0.23, 0.25, 0.3, 0.4, 0.59] {
            let got = delivered(&channel(d, c), 1500);
            println!("d = {d:e} m, c = {c}: delivered {got:.3}");
        }
    }
}
