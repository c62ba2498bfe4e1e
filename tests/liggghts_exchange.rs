//! The exchange itself: doubles round-trip exactly, ids survive LIGGGHTS's tag reuse, and
//! particles created or deleted between runs take part (or not) in the next run.

mod support;
use support::liggghts::*;

use fracseal::particles::liggghts::Setup;
use fracseal::particles::ParticleSolver;
use fracseal::Vec3;

fn quiet_box() -> Setup {
    small_box(1e-9, Vec3::zeros())
}

#[test]
fn state_round_trips_doubles_exactly() {
    let (mut s, _dir) = liggghts_on(&quiet_box());
    let x = Vec3::new(1.0 / 3.0 * 1e-3, -std::f64::consts::PI * 1e-4, 1e-3 / 7.0);
    let r = R * (1.0 + 1.0 / 3.0 * 1e-3);
    s.insert(&[particle(10, x, Vec3::zeros(), r)]).unwrap();
    s.advance(1e-9, 5).unwrap();
    let st = s.state();
    assert_eq!(st.id, &[10]);
    assert_eq!(st.position[0], x, "position bit for bit");
    assert_eq!(st.radius[0], r, "radius bit for bit");
    assert_eq!(st.velocity[0], Vec3::zeros());
}

#[test]
fn ids_survive_deletion_and_tag_reuse() {
    let (mut s, _dir) = liggghts_on(&quiet_box());
    let at = |i: f64| Vec3::new(-1.5e-3 + i * 0.6e-3, 0.0, 0.0);
    s.insert(&[
        particle(100, at(0.0), Vec3::zeros(), R),
        particle(101, at(1.0), Vec3::zeros(), R * 0.9),
        particle(102, at(2.0), Vec3::zeros(), R * 0.8),
    ])
    .unwrap();
    s.advance(1e-9, 2).unwrap();
    // Deleting the top tag makes LIGGGHTS reuse it for the next created atom.
    s.remove(&[102]).unwrap();
    s.insert(&[particle(103, at(3.0), Vec3::new(0.0, 0.1, 0.0), R * 0.7)])
        .unwrap();
    s.remove(&[100]).unwrap();
    s.insert(&[particle(104, at(4.0), Vec3::zeros(), R * 0.6)])
        .unwrap();
    assert!(s.remove(&[555]).is_err(), "unknown id");
    assert!(
        s.insert(&[particle(102, at(0.0), Vec3::zeros(), R)])
            .is_err(),
        "ids are never reused"
    );
    s.advance(1e-9, 2).unwrap();
    let st = s.state();
    assert_eq!(st.id, &[101, 103, 104]);
    assert_eq!(st.radius, &[R * 0.9, R * 0.7, R * 0.6]);
    assert_eq!(st.position[0], at(1.0));
    assert!((st.position[1] - at(3.0) - Vec3::new(0.0, 0.1 * 2e-9, 0.0)).norm() < 1e-15);
}

#[test]
fn particle_created_between_runs_collides_and_deleted_one_does_not() {
    let v = 1.0;
    let (mut s, _dir) = liggghts_on(&quiet_box());
    // A target at rest, and a projectile that would hit it: deleted before it gets there.
    s.insert(&[
        particle(1, Vec3::new(0.5e-3, 0.0, 0.0), Vec3::zeros(), R),
        particle(
            2,
            Vec3::new(0.5e-3 - 2.05 * R, 0.0, 0.0),
            Vec3::new(v, 0.0, 0.0),
            R,
        ),
    ])
    .unwrap();
    s.advance(1e-9, 100).unwrap();
    s.remove(&[2]).unwrap();
    s.advance(1e-9, 20_000).unwrap();
    assert_eq!(
        s.state().velocity[0],
        Vec3::zeros(),
        "the deleted one never hit"
    );
    // Now a projectile created between runs: equal masses, e = 0.5, so the target leaves at
    // (1 + e) v / 2 and the projectile keeps (1 - e) v / 2.
    let x1 = s.state().position[0];
    s.insert(&[particle(
        3,
        x1 - Vec3::new(2.02 * R, 0.0, 0.0),
        Vec3::new(v, 0.0, 0.0),
        R,
    )])
    .unwrap();
    s.advance(1e-9, 20_000).unwrap();
    let st = s.state();
    assert_eq!(st.id, &[1, 3]);
    let (vt, vp) = (st.velocity[0].x, st.velocity[1].x);
    println!("created between runs: target {vt:.5}, projectile {vp:.5}");
    assert!((vt / (0.75 * v) - 1.0).abs() < 0.01);
    assert!((vp / (0.25 * v) - 1.0).abs() < 0.01);
}

#[test]
fn coupling_stays_in_force_until_cleared() {
    use fracseal::particles::CouplingForces;
    let (mut s, _dir) = liggghts_on(&quiet_box());
    s.insert(&[particle(5, Vec3::zeros(), Vec3::zeros(), R)])
        .unwrap();
    let m = baseline().sphere_mass(R);
    let f = Vec3::new(1e-6, 0.0, 0.0);
    s.set_coupling(&CouplingForces {
        drag_coefficient: vec![0.0],
        fluid_velocity: vec![Vec3::zeros()],
        explicit_force: vec![f],
    })
    .unwrap();
    s.advance(1e-9, 1000).unwrap();
    s.advance(1e-9, 1000).unwrap();
    let v1 = s.state().velocity[0].x;
    let expected = f.x / m * 2e-6;
    assert!((v1 / expected - 1.0).abs() < 1e-3, "{v1} vs {expected}");
    s.set_coupling(&CouplingForces::default()).unwrap();
    s.advance(1e-9, 1000).unwrap();
    let v2 = s.state().velocity[0].x;
    // Half a step of the old force at most (the run starts from the stored force).
    assert!((v2 - v1).abs() < 1e-3 * expected, "{v2} vs {v1}");
}

#[test]
fn churn_in_the_wedge_keeps_the_bookkeeping() {
    // A coupler's pattern: every coupling step inserts particles in the inlet channel, removes
    // the oldest, and sets coupling forces, for 300 steps of 100 sub-steps in the baseline
    // wedge. Every id the coupler holds must come back with its own radius.
    use fracseal::case::Case;
    use fracseal::particles::CouplingForces;
    use std::collections::BTreeSet;
    let case = Case::default();
    let mut setup = Setup::from_case(&case).unwrap();
    setup.dt = 5e-8;
    let (mut s, _dir) = liggghts_on(&setup);
    let r = case.particles.radius();
    let mut alive: BTreeSet<u64> = BTreeSet::new();
    let mut next_id = 1u64;
    let t0 = std::time::Instant::now();
    for step in 0..300u64 {
        let mut new = Vec::new();
        for k in 0..2u64 {
            // 120 slots (2 across the channel, 60 up) refilled every 60 steps, by when the
            // previous occupant has moved 0.6 mm downstream: no overlaps at insertion.
            let slot = (step % 60) as f64;
            let y = if k == 0 { -0.25e-3 } else { 0.25e-3 };
            let z = 1e-3 + slot * 0.39e-3;
            let rad = r * (1.0 - 0.001 * ((next_id % 7) as f64));
            new.push(particle(
                next_id,
                Vec3::new(-1.5e-3, y, z),
                Vec3::new(2.0, 0.0, 0.0),
                rad,
            ));
            alive.insert(next_id);
            next_id += 1;
        }
        s.insert(&new).unwrap();
        if step % 2 == 1 {
            let oldest = *alive.iter().next().unwrap();
            s.remove(&[oldest]).unwrap();
            alive.remove(&oldest);
        }
        let n = s.state().len();
        s.set_coupling(&CouplingForces {
            drag_coefficient: vec![1e-6; n],
            fluid_velocity: vec![Vec3::new(2.0, 0.0, 0.0); n],
            explicit_force: vec![Vec3::zeros(); n],
        })
        .unwrap();
        s.advance(5e-8, 100).unwrap();
    }
    let per_step = t0.elapsed().as_secs_f64() / 300.0;
    let st = s.state();
    let ids: BTreeSet<u64> = st.id.iter().copied().collect();
    println!(
        "churn: {} particles alive, {} lost, {:.2} ms per coupling step",
        st.len(),
        s.lost().len(),
        1e3 * per_step
    );
    assert!(s.lost().is_empty(), "lost {:?}", s.lost());
    assert_eq!(ids, alive);
    for i in 0..st.len() {
        let expected = r * (1.0 - 0.001 * ((st.id[i] % 7) as f64));
        assert_eq!(st.radius[i], expected, "particle {}", st.id[i]);
        assert!(
            st.position[i].x > -2e-3,
            "particle {} moves downstream",
            st.id[i]
        );
    }
}

#[test]
fn advancing_with_no_particles_is_fine() {
    // The coupler advances before its first insertion, and after the last removal.
    let (mut s, _dir) = liggghts_on(&quiet_box());
    s.advance(1e-9, 100).unwrap();
    assert!(s.state().is_empty());
    s.insert(&[particle(1, Vec3::zeros(), Vec3::new(1.0, 0.0, 0.0), R)])
        .unwrap();
    s.advance(1e-9, 100).unwrap();
    assert!((s.state().position[0].x - 1e-7).abs() < 1e-18);
    s.remove(&[1]).unwrap();
    s.advance(1e-9, 100).unwrap();
    assert!(s.state().is_empty());
    s.insert(&[particle(2, Vec3::zeros(), Vec3::zeros(), R)])
        .unwrap();
    s.advance(1e-9, 100).unwrap();
    assert_eq!(s.state().id, &[2]);
}

#[test]
fn coupling_data_reach_liggghts_bit_for_bit() {
    // K and G = K u + F as LIGGGHTS holds them after the run (its atomfile variables, dumped
    // in binary) are the doubles fracseal computed, for awkward values: thirds, tiny and
    // large magnitudes, negative zero's neighbour, a subnormal.
    use fracseal::particles::CouplingForces;
    let (mut s, _dir) = liggghts_on(&quiet_box());
    s.insert(&[
        particle(3, Vec3::new(-1e-3, 0.0, 0.0), Vec3::zeros(), R),
        particle(8, Vec3::new(1e-3, 0.0, 0.0), Vec3::zeros(), R),
    ])
    .unwrap();
    s.advance(1e-9, 1).unwrap();
    let k = [1.0 / 3.0 * 1e-6, 7.0e-5 / 9.0];
    let u = [
        Vec3::new(1.0 / 7.0, -2.0 / 3.0, 5e-300),
        Vec3::new(
            -1e-3 / 3.0,
            123.456_789_012_345_68,
            -f64::MIN_POSITIVE / 8.0,
        ),
    ];
    let f = [
        Vec3::new(-1e-9 / 3.0, std::f64::consts::PI * 1e-8, 2.0e-7 / 11.0),
        Vec3::new(1e-12, -1e-20 / 7.0, 0.1 + 0.2),
    ];
    s.set_coupling(&CouplingForces {
        drag_coefficient: k.to_vec(),
        fluid_velocity: u.to_vec(),
        explicit_force: f.to_vec(),
    })
    .unwrap();
    s.advance(1e-9, 1).unwrap();
    let out = s.dir().join("check.bin");
    s.command("write_dump all custom check.tmp.bin id v_K v_Gx v_Gy v_Gz\nshell mv check.tmp.bin check.bin")
        .unwrap();
    let t0 = std::time::Instant::now();
    while !out.exists() {
        assert!(
            t0.elapsed().as_secs() < 30,
            "LIGGGHTS wrote no {}",
            out.display()
        );
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    // Binary dump: 100-byte header (5 values per atom at byte 92), one chunk: i32 count, doubles.
    let b = std::fs::read(&out).unwrap();
    let i32_at = |at: usize| i32::from_ne_bytes(b[at..at + 4].try_into().unwrap());
    assert_eq!(i32_at(92), 5, "values per atom");
    let n = i32_at(100) as usize;
    assert_eq!(n, 2 * 5);
    let vals: Vec<f64> = b[104..104 + 8 * n]
        .chunks_exact(8)
        .map(|c| f64::from_ne_bytes(c.try_into().unwrap()))
        .collect();
    for row in vals.chunks_exact(5) {
        // LIGGGHTS tags in creation order: id 3 is tag 1, id 8 tag 2.
        let i = row[0] as usize - 1;
        let tag = row[0];
        let g = k[i] * u[i] + f[i];
        assert_eq!(row[1].to_bits(), k[i].to_bits(), "K of tag {tag}");
        for c in 0..3 {
            assert_eq!(
                row[2 + c].to_bits(),
                g[c].to_bits(),
                "G[{c}] of tag {tag}: {} vs {}",
                row[2 + c],
                g[c]
            );
        }
    }
}
