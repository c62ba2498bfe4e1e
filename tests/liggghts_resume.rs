//! Checkpoints of the LIGGGHTS backend (issue 14, point 1): `save_checkpoint` writes
//! LIGGGHTS's restart file and fracseal's side, and a backend started afresh for the same
//! set-up and given `load_checkpoint` goes on as the original does.
//!
//! The bed: 300 soft frictional spheres poured into a box whose x walls are STL meshes (the
//! others primitives), pushed along +x by a drag towards 0.05 m/s, so that at the checkpoint
//! they hold sticking and sliding contacts with each other, the floor and the mesh wall.
//! - Where the next run is a set-up anyway (particles were inserted or removed since the last
//!   run: LIGGGHTS sets up the first run after `read_restart` whatever it is told), the
//!   resumed backend gives the original's states bit for bit. That needs every history back:
//!   dropping the pair's, the primitive walls' or the mesh's histories changes the forces by
//!   15 to 160 % at the first step (the by-hand experiment in the README).
//! - Where the next run would have been `pre no`, the resumed one is a set-up all the same,
//!   which re-evaluates the velocity-dependent forces at the end-of-step velocities: the
//!   states differ, by far less than a particle radius after a run.
//! - A checkpoint of an empty box resumes too; a checkpoint of another box is refused.

mod support;
use support::liggghts::*;

use fracseal::particles::liggghts::{Friction, LiggghtsSolver, Setup};
use fracseal::particles::{CouplingForces, NewParticle, ParticleSolver};
use fracseal::Vec3;

const STEPS: usize = 200;

fn bed_setup() -> (Setup, support::liggghts::Pour) {
    let p = pour(300);
    let mut setup = Setup::closed_box(p.origin, p.size, p.material, p.dt, 2.0 * p.radius)
        .with_friction(Friction {
            particle: p.friction,
            wall: 0.5,
        })
        .with_gravity(Vec3::new(0.0, 0.0, -9.81));
    for w in &mut setup.walls {
        // The x walls as meshes: their histories live in the mesh's contact tracker.
        w.mesh = w.plane.normal.x != 0.0;
    }
    (setup, p)
}

/// The coupling of the bed: a drag K (u - v) towards u = 0.05 m/s along +x on every particle.
fn drive(s: &mut dyn ParticleSolver) {
    let n = s.state().len();
    let forces = CouplingForces {
        drag_coefficient: vec![1e-3; n],
        fluid_velocity: vec![Vec3::new(0.05, 0.0, 0.0); n],
        explicit_force: vec![Vec3::zeros(); n],
    };
    s.set_coupling(&forces).unwrap();
}

fn new_particle(id: u64, p: &support::liggghts::Pour) -> NewParticle {
    let x = p.origin + Vec3::new(0.5 * p.size.x, 0.5 * p.size.y, 0.9 * p.size.z);
    particle(id, x, Vec3::new(0.0, 0.0, -0.1), p.radius)
}

/// The next `runs` coupling steps of the bed: drive, advance, and insert a particle or
/// remove the highest id at the steps `churn` names.
fn go_on(s: &mut dyn ParticleSolver, p: &support::liggghts::Pour, runs: usize, next_id: &mut u64) {
    for k in 0..runs {
        drive(s);
        s.advance(p.dt, STEPS).unwrap();
        if k % 3 == 1 {
            s.insert(&[new_particle(*next_id, p)]).unwrap();
            *next_id += 1;
        }
        if k % 4 == 2 {
            let top = *s.state().id.iter().max().unwrap();
            s.remove(&[top]).unwrap();
        }
    }
}

/// Bit patterns of the state, by id.
fn bits(s: &dyn ParticleSolver) -> Vec<(u64, [u64; 10])> {
    let st = s.state();
    (0..st.len())
        .map(|i| {
            let (x, v, w) = (st.position[i], st.velocity[i], st.omega[i]);
            (
                st.id[i],
                [
                    x.x.to_bits(),
                    x.y.to_bits(),
                    x.z.to_bits(),
                    v.x.to_bits(),
                    v.y.to_bits(),
                    v.z.to_bits(),
                    w.x.to_bits(),
                    w.y.to_bits(),
                    w.z.to_bits(),
                    st.radius[i].to_bits(),
                ],
            )
        })
        .collect()
}

/// Largest position difference between two states of the same ids, m.
fn max_dx(a: &dyn ParticleSolver, b: &dyn ParticleSolver) -> f64 {
    let (a, b) = (a.state(), b.state());
    assert_eq!(a.id, b.id);
    (0..a.len())
        .map(|i| (a.position[i] - b.position[i]).norm())
        .fold(0.0, f64::max)
}

/// Particle-particle contacts (overlapping pairs) and particles touching the x+ mesh wall.
fn contacts(s: &dyn ParticleSolver, p: &support::liggghts::Pour) -> (usize, usize) {
    let st = s.state();
    let mut pairs = 0;
    for i in 0..st.len() {
        for j in i + 1..st.len() {
            if (st.position[i] - st.position[j]).norm() < st.radius[i] + st.radius[j] {
                pairs += 1;
            }
        }
    }
    let x_hi = p.origin.x + p.size.x;
    let wall = (0..st.len())
        .filter(|&i| st.position[i].x + st.radius[i] > x_hi)
        .count();
    (pairs, wall)
}

fn start(setup: &Setup) -> (LiggghtsSolver, tempfile::TempDir) {
    liggghts_on(setup)
}

/// The bed, poured and pushed against the x+ wall: 60 coupling steps of 200 sub-steps.
fn packed_bed(setup: &Setup, p: &support::liggghts::Pour) -> (LiggghtsSolver, tempfile::TempDir) {
    let (mut s, dir) = start(setup);
    s.insert(&p.particles).unwrap();
    for _ in 0..60 {
        drive(&mut s);
        s.advance(p.dt, STEPS).unwrap();
    }
    (s, dir)
}

#[test]
fn resumed_backend_continues_bit_for_bit_where_the_next_run_is_a_set_up() {
    let (setup, p) = bed_setup();
    let (mut a, _dir_a) = packed_bed(&setup, &p);
    let (pairs, wall) = contacts(&a, &p);
    println!("at the checkpoint: {pairs} particle contacts, {wall} particles on the x+ mesh wall");
    assert!(pairs > 300, "a packed bed: {pairs} contacts");
    assert!(wall > 10, "the bed leans on the mesh wall: {wall}");
    // An insertion and a removal since the last run: the next run is a set-up.
    let mut next_id = 1000;
    a.insert(&[new_particle(next_id, &p)]).unwrap();
    next_id += 1;
    a.remove(&[7]).unwrap();
    let ckpt = tempfile::tempdir().unwrap();
    a.save_checkpoint(ckpt.path()).unwrap();
    for f in ["liggghts.restart", "liggghts.bin"] {
        let len = std::fs::metadata(ckpt.path().join(f)).unwrap().len();
        assert!(len > 0, "{f} is empty");
    }

    let (mut b, _dir_b) = start(&setup);
    b.load_checkpoint(ckpt.path()).unwrap();
    assert_eq!(bits(&a), bits(&b), "the restored state");
    let mut ids = (next_id, next_id);
    go_on(&mut a, &p, 12, &mut ids.0);
    go_on(&mut b, &p, 12, &mut ids.1);
    // The log after the runs (LIGGGHTS flushes it at the end of a run; the pair's history
    // fix is made by the first run).
    let log = std::fs::read_to_string(b.dir().join("log.liggghts")).unwrap();
    for fix in [
        "contacthistory",
        "history_wall_z_minus4",
        "tracker_mesh_x_plus1",
    ] {
        assert!(
            log.contains(&format!("Resetting per-atom state of Fix {fix} ")),
            "LIGGGHTS did not restore the per-atom data of fix {fix}:\n{log}"
        );
    }

    let dx = max_dx(&a, &b);
    assert!(
        bits(&a) == bits(&b),
        "after 12 coupling steps the resumed backend differs (max |dx| {dx:.3e} m)"
    );
}

#[test]
fn resumed_backend_differs_only_a_little_where_the_next_run_would_have_been_pre_no() {
    let (setup, p) = bed_setup();
    let (mut a, _dir_a) = packed_bed(&setup, &p);
    let ckpt = tempfile::tempdir().unwrap();
    a.save_checkpoint(ckpt.path()).unwrap();
    let (mut b, _dir_b) = start(&setup);
    b.load_checkpoint(ckpt.path()).unwrap();
    assert_eq!(bits(&a), bits(&b), "the restored state");
    for s in [&mut a as &mut dyn ParticleSolver, &mut b] {
        drive(s);
        s.advance(p.dt, STEPS).unwrap();
    }
    let dx = max_dx(&a, &b);
    println!(
        "after one run: max |dx| {dx:.3e} m ({:.2e} radii)",
        dx / p.radius
    );
    assert!(
        dx > 0.0,
        "the set-up after read_restart changes the first sub-step"
    );
    assert!(dx < 1e-3 * p.radius, "max |dx| {dx:.3e} m");
}

#[test]
fn empty_box_resumes_and_another_box_is_refused() {
    let (setup, p) = bed_setup();
    let (mut a, _dir_a) = start(&setup);
    // A particle that comes and goes: LIGGGHTS is empty again, at step 200.
    a.insert(&p.particles[50..51]).unwrap();
    a.advance(p.dt, STEPS).unwrap();
    a.remove(&[p.particles[50].id]).unwrap();
    a.advance(p.dt, STEPS).unwrap();
    assert_eq!(a.state().len(), 0);
    let ckpt = tempfile::tempdir().unwrap();
    a.save_checkpoint(ckpt.path()).unwrap();
    let (mut b, _dir_b) = start(&setup);
    b.load_checkpoint(ckpt.path()).unwrap();
    for s in [&mut a as &mut dyn ParticleSolver, &mut b] {
        s.insert(&p.particles[..20]).unwrap();
        drive(s);
        s.advance(p.dt, STEPS).unwrap();
    }
    assert!(bits(&a) == bits(&b), "an empty box resumed differs");

    let mut other = setup.clone();
    other.box_hi.z *= 2.0;
    let (mut c, _dir_c) = start(&other);
    let e = c.load_checkpoint(ckpt.path()).unwrap_err();
    let msg = format!("{e:#}");
    assert!(
        msg.contains("liggghts.bin") && msg.contains("box"),
        "the refusal names the file and the box: {msg}"
    );
}

