//! The sleeping rules on settling piles, loads, impacts and removals, against the same runs
//! awake.

use super::super::state::FROZEN;
use super::super::{NativeDem, NativeDemSettings};
use super::*;
use crate::geometry::Plane;
use crate::particles::{CouplingForces, NewParticle, ParticleSolver};
use crate::physics::contact::Material;
use rand::{Rng, SeedableRng};

/// Soft, millimetre grains (Rayleigh time about 1.2e-4 s), so that a pile settles in a
/// few thousand steps of 1e-5 s.
const R: f64 = 1e-3;
const DT: f64 = 1e-5;
/// Sub-steps per coupling step (an `advance`).
const SUB: usize = 100;

fn material() -> Material {
    Material {
        youngs_modulus: 5e6,
        poisson_ratio: 0.3,
        restitution: 0.5,
        density: 2500.0,
    }
}

fn sleeping() -> SleepSettings {
    SleepSettings {
        speed: 2e-3,
        time: 5e-3,
        wake_tolerance: 0.05,
        wake_fluid_tolerance: 0.2,
        near_limit_sleeps: false,
    }
}

/// A box 12 mm x 12 mm on a floor (open in +x where `open_x`), friction `mu` on grains
/// and walls, gravity down z, and `n` grains dropped from a jittered lattice.
fn pile(sleep: Option<SleepSettings>, mu: f64, n: usize, open_x: bool) -> NativeDem {
    let l = 12e-3;
    let mut walls = vec![
        Plane::new(Vec3::zeros(), Vec3::z(), "bottom"),
        Plane::new(Vec3::zeros(), Vec3::y(), "y-"),
        Plane::new(Vec3::new(0.0, l, 0.0), -Vec3::y(), "y+"),
        Plane::new(Vec3::zeros(), Vec3::x(), "x-"),
    ];
    if !open_x {
        walls.push(Plane::new(Vec3::new(l, 0.0, 0.0), -Vec3::x(), "x+"));
    }
    let mut s = NativeDemSettings::new(material());
    s.friction = mu;
    s.wall_friction = mu;
    s.gravity = Vec3::new(0.0, 0.0, -9.81);
    s.skin = 0.2 * R;
    s.walls = walls;
    s.sleep = sleep;
    let mut dem = NativeDem::new(s).unwrap();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
    let a = 2.3 * R;
    let m = 5;
    let ps: Vec<NewParticle> = (0..n)
        .map(|k| NewParticle {
            component: 0,
            id: k as u64,
            position: Vec3::new(
                1.2 * R + (k % m) as f64 * a + rng.gen_range(-0.1..0.1) * R,
                1.2 * R + ((k / m) % m) as f64 * a + rng.gen_range(-0.1..0.1) * R,
                1.2 * R + (k / (m * m)) as f64 * a,
            ),
            velocity: Vec3::new(rng.gen_range(-0.05..0.05), rng.gen_range(-0.05..0.05), 0.0),
            radius: R * rng.gen_range(0.9..1.0),
        })
        .collect();
    dem.insert(&ps).unwrap();
    dem
}

fn asleep(dem: &NativeDem) -> usize {
    dem.sleep_counts().map_or(0, |c| c.0)
}

/// Coupling steps until `done` or `limit`; returns the steps taken.
fn run_until(dem: &mut NativeDem, limit: usize, done: impl Fn(&NativeDem) -> bool) -> usize {
    for k in 0..limit {
        if done(dem) {
            return k;
        }
        dem.advance(DT, SUB).unwrap();
    }
    limit
}

fn by_id(dem: &NativeDem) -> Vec<(u64, [u64; 9])> {
    let st = dem.state();
    let mut v: Vec<_> = (0..st.len())
        .map(|i| {
            let (x, u, w) = (st.position[i], st.velocity[i], st.omega[i]);
            let b = [x.x, x.y, x.z, u.x, u.y, u.z, w.x, w.y, w.z].map(f64::to_bits);
            (st.id[i], b)
        })
        .collect();
    v.sort_by_key(|e| e.0);
    v
}

/// A settled pile, most of it asleep.
fn settled(mu: f64, open_x: bool) -> NativeDem {
    settled_with(sleeping(), mu, open_x)
}

/// [`settled`] under these sleep settings.
fn settled_with(sleep: SleepSettings, mu: f64, open_x: bool) -> NativeDem {
    let mut dem = pile(Some(sleep), mu, 150, open_x);
    let steps = run_until(&mut dem, 600, |d| asleep(d) >= 140);
    assert!(
        steps < 600,
        "only {} of 150 asleep after 0.6 s",
        asleep(&dem)
    );
    dem
}

#[test]
fn thresholds_that_never_trigger_change_nothing() {
    let never = SleepSettings {
        speed: 0.0,
        ..sleeping()
    };
    let mut a = pile(None, 0.5, 150, false);
    let mut b = pile(Some(never), 0.5, 150, false);
    for _ in 0..80 {
        a.advance(DT, SUB).unwrap();
        b.advance(DT, SUB).unwrap();
    }
    assert_eq!(asleep(&b), 0);
    assert_eq!(by_id(&a), by_id(&b));
}

#[test]
fn identical_to_sleep_off_until_the_first_particle_sleeps() {
    let mut a = pile(None, 0.5, 150, false);
    let mut b = pile(Some(sleeping()), 0.5, 150, false);
    let mut k = 0;
    while asleep(&b) == 0 {
        assert_eq!(by_id(&a), by_id(&b), "coupling step {k}");
        a.advance(DT, SUB).unwrap();
        b.advance(DT, SUB).unwrap();
        k += 1;
        assert!(k < 600, "nothing fell asleep");
    }
    println!("first sleeper after {k} coupling steps");
    assert!(k > 5);
}

#[test]
fn a_static_pack_stays_asleep_and_its_frozen_forces_equal_recomputed_ones() {
    let mut dem = settled(0.5, false);
    let frozen_bits = |d: &NativeDem| -> std::collections::HashMap<u64, [u64; 9]> {
        let all = by_id(d);
        all.into_iter()
            .filter(|(id, _)| {
                let i = d.p.id.iter().position(|x| x == id).unwrap();
                d.p.sleep[i] == FROZEN
            })
            .collect()
    };
    let wakes = dem.sleep_counts().unwrap().1.wakes;
    // Under the same load, another 0.2 s: a particle frozen before and after a coupling
    // step (it cannot wake and freeze again within one) has not moved by a bit.
    let mut checked = 0;
    for _ in 0..200 {
        let before = frozen_bits(&dem);
        dem.advance(DT, SUB).unwrap();
        let after = frozen_bits(&dem);
        for (id, bits) in &after {
            if let Some(b) = before.get(id) {
                assert_eq!(b, bits, "frozen particle {id} moved");
                checked += 1;
            }
        }
    }
    let woke = dem.sleep_counts().unwrap().1.wakes - wakes;
    println!(
        "{checked} frozen particle-steps unmoved; {woke} wakes; {} asleep of {}",
        asleep(&dem),
        dem.p.len()
    );
    assert!(checked > 200 * 130, "{checked}");
    assert!(woke < 15, "{woke} wakes in a static pack");
    let c = dem.sleep_counts().unwrap().1;
    assert!(c.skipped_rows > 0, "no row skipped: {c:?}");
    // Every pair of two frozen particles, recomputed at rest without advancing its
    // history, gives bitwise the force the buffer holds.
    let mut fresh = dem.clone();
    let (p, nl, buf) = (&mut fresh.p, &mut fresh.nl, &mut fresh.buf);
    super::super::contact::pair_pass(
        p,
        nl,
        buf,
        &dem.laws,
        0.0,
        false,
        super::super::contact::Rows::All,
    );
    let mut checked = 0;
    for i in 0..dem.p.len() {
        for k in dem.nl.start[i] as usize..dem.nl.start[i + 1] as usize {
            let j = dem.nl.j[k] as usize;
            if dem.p.sleep[i] == FROZEN && dem.p.sleep[j] == FROZEN && dem.buf.touching[k] == 1 {
                let (a, b) = (&dem.buf.out[k], &fresh.buf.out[k]);
                assert_eq!(fresh.buf.touching[k], 1);
                assert_eq!(a.force.map(f64::to_bits), b.force.map(f64::to_bits));
                assert_eq!(a.cross.map(f64::to_bits), b.cross.map(f64::to_bits));
                checked += 1;
            }
        }
    }
    println!("{checked} frozen pairs recomputed");
    assert!(checked > 100);
}

/// Sets a horizontal explicit force of `lambda m g` on every particle.
fn push(dem: &mut NativeDem, lambda: f64) {
    let st = dem.state();
    let f: Vec<Vec3> = (0..st.len())
        .map(|i| Vec3::x() * (lambda * material().sphere_mass(st.radius[i]) * 9.81))
        .collect();
    dem.set_coupling(&CouplingForces {
        explicit_force: f,
        ..Default::default()
    })
    .unwrap();
}

#[test]
fn a_step_of_the_fluid_load_wakes_the_pack_and_it_settles_again() {
    let mut dem = settled(0.5, false);
    let mean_x = |d: &NativeDem| {
        let st = d.state();
        st.position.iter().map(|x| x.x).sum::<f64>() / st.len() as f64
    };
    let x0 = mean_x(&dem);
    push(&mut dem, 0.3);
    assert!(
        asleep(&dem) < 10,
        "{} still asleep after the load step",
        asleep(&dem)
    );
    dem.advance(DT, SUB).unwrap();
    let steps = run_until(&mut dem, 600, |d| asleep(d) >= 100);
    println!("asleep again after {steps} coupling steps");
    assert!(steps < 600, "only {} asleep again", asleep(&dem));
    // The push moved the pack towards the x+ wall before it slept again.
    let x1 = mean_x(&dem);
    println!("mean x {x0:.6e} -> {x1:.6e} m");
    assert!(x1 > x0 + 1e-3 * R, "mean x {x0} -> {x1}");
}

#[test]
fn a_removed_support_wakes_what_rests_on_it() {
    let mut dem = settled(0.5, false);
    // Remove the lowest layer under the middle of the pile.
    let st = dem.state();
    let gone: Vec<u64> = (0..st.len())
        .filter(|&i| st.position[i].z < 1.5 * R && (st.position[i].x - 6e-3).abs() < 3e-3)
        .map(|i| st.id[i])
        .collect();
    assert!(gone.len() >= 3, "{} removed", gone.len());
    let top = |d: &NativeDem| -> Vec<(u64, f64)> {
        let st = d.state();
        let mut v: Vec<_> = (0..st.len())
            .filter(|&i| (st.position[i].x - 6e-3).abs() < 2e-3)
            .map(|i| (st.id[i], st.position[i].z))
            .collect();
        v.sort_by_key(|e| e.0);
        v
    };
    let before = top(&dem);
    dem.remove(&gone).unwrap();
    for _ in 0..20 {
        dem.advance(DT, SUB).unwrap();
    }
    let after = top(&dem);
    let fell = before
        .iter()
        .filter(|(id, z)| {
            after
                .iter()
                .find(|a| a.0 == *id)
                .is_some_and(|a| a.1 < z - 0.2 * R)
        })
        .count();
    println!("{fell} of {} particles above the hole fell", before.len());
    assert!(fell >= 3);
}

#[test]
fn a_change_of_gravity_wakes_everyone() {
    let mut dem = settled(0.5, false);
    dem.set_gravity(Vec3::new(3.0, 0.0, -9.81));
    assert_eq!(asleep(&dem), 0);
}

/// The same state with sleeping off and every particle awake where it rests.
fn woken(mut dem: NativeDem) -> NativeDem {
    dem.sleep = None;
    dem.settings.sleep = None;
    dem.p.sleep.iter_mut().for_each(|s| *s = AWAKE);
    dem
}

/// Adds a grain above the pile's middle, `gap` radii over its top, falling at 0.5 m/s.
fn drop_grain(dem: &mut NativeDem, gap: f64) {
    let st = dem.state();
    let top = st.position.iter().map(|x| x.z).fold(0.0, f64::max);
    dem.insert(&[NewParticle {
        component: 0,
        id: 999,
        position: Vec3::new(6e-3, 6e-3, top + gap * R),
        velocity: Vec3::new(0.0, 0.0, -0.5),
        radius: R,
    }])
    .unwrap();
}

/// Fires a grain down onto the pile's middle at 0.5 m/s; returns, every coupling step for
/// 10 ms, the pile's momentum (without the grain) and the grain's velocity.
fn impact(mut dem: NativeDem) -> Vec<(Vec3, Vec3)> {
    drop_grain(&mut dem, 2.5);
    (0..10)
        .map(|_| {
            dem.advance(DT, SUB).unwrap();
            let st = dem.state();
            let m = |i: usize| material().sphere_mass(st.radius[i]);
            let pile: Vec3 = (0..st.len())
                .filter(|&i| st.id[i] != 999)
                .map(|i| st.velocity[i] * m(i))
                .sum();
            let grain = (0..st.len()).find(|&i| st.id[i] == 999).unwrap();
            (pile, st.velocity[grain])
        })
        .collect()
}

#[test]
fn an_impact_on_a_sleeping_pack_transfers_momentum_as_the_awake_pack_does() {
    let asleep_pack = settled(0.5, false);
    let awake_pack = woken(asleep_pack.clone());
    let on = impact(asleep_pack);
    let off = impact(awake_pack);
    // The grain's momentum (0.5 m/s) is the scale: over the impact and the rebound the
    // pile's momentum and the grain's velocity follow the awake pack's within 10 % of it.
    let m = material().sphere_mass(R) * 0.5;
    let (mut dp, mut dv): (f64, f64) = (0.0, 0.0);
    for (a, b) in on.iter().zip(&off) {
        dp = dp.max((a.0 - b.0).norm());
        dv = dv.max((a.1 - b.1).norm());
    }
    let hit = off.iter().map(|o| (o.1.z + 0.5).abs()).fold(0.0, f64::max);
    println!("largest differences: pile momentum {:.3} of the grain's, grain velocity {:.3} m/s; the grain's velocity changed by up to {hit:.3} m/s", dp / m, dv);
    assert!(hit > 0.3, "the grain never hit the pile");
    assert!(dp < 0.1 * m && dv < 0.1 * 0.5);
}

/// A raft of 5 x 5 grains on a floor, friction 0.2, rotation locked (a sliding-block test:
/// free spheres would roll), under a horizontal load raised by 0.005 m g each coupling
/// step once it has settled; returns the load at which it slid (mean speed over 1 mm/s).
fn failure_load(sleep: bool) -> f64 {
    failure_load_from(sleep.then(sleeping), 0.0).0
}

/// [`failure_load`] from a raft settled under `preload` m g (held for 50 coupling steps),
/// with these sleep settings; also returns how many of the 25 slept under the preload.
fn failure_load_from(sleep: Option<SleepSettings>, preload: f64) -> (f64, usize) {
    let mut s = NativeDemSettings::new(material());
    (s.friction, s.wall_friction) = (0.2, 0.2);
    s.gravity = Vec3::new(0.0, 0.0, -9.81);
    s.skin = 0.2 * R;
    s.walls = vec![Plane::new(Vec3::zeros(), Vec3::z(), "bottom")];
    s.lock_rotation = true;
    s.sleep = sleep;
    let mut dem = NativeDem::new(s).unwrap();
    let ps: Vec<NewParticle> = (0..25)
        .map(|k| NewParticle {
            component: 0,
            id: k as u64,
            position: Vec3::new((k % 5) as f64 * 2.0 * R, (k / 5) as f64 * 2.0 * R, R),
            velocity: Vec3::zeros(),
            radius: R,
        })
        .collect();
    dem.insert(&ps).unwrap();
    for _ in 0..50 {
        if preload > 0.0 {
            push(&mut dem, preload);
        }
        dem.advance(DT, SUB).unwrap();
    }
    let preloaded_asleep = asleep(&dem);
    if sleep.is_some() && preload == 0.0 {
        assert_eq!(preloaded_asleep, 25, "the raft did not fall asleep");
    }
    let mut lambda = preload;
    let mut slept_under_load = 0;
    loop {
        lambda += 0.005;
        push(&mut dem, lambda);
        dem.advance(DT, SUB).unwrap();
        slept_under_load = slept_under_load.max(asleep(&dem));
        let st = dem.state();
        let mean: Vec3 = st.velocity.iter().sum::<Vec3>() / st.len() as f64;
        if mean.x > 1e-3 {
            assert!(
                sleep.is_none() || slept_under_load == 25 || preload > 0.0,
                "never asleep under load"
            );
            return (lambda, preloaded_asleep);
        }
        assert!(lambda < 1.0, "never slid");
    }
}

/// A raft resting at 0.95 of its Coulomb limit (0.19 m g on f = 0.2): the Coulomb rule
/// keeps it awake; with near-limit sleepers it sleeps, and its wake tolerance narrowed to
/// its margin (5 %, against the 20 % it would otherwise have on the fluid's force) wakes it
/// as the rising load reaches the limit, so it fails at the load the awake raft fails at.
#[test]
fn a_raft_asleep_near_its_coulomb_limit_fails_at_the_awake_load() {
    // Still means under 1e-4 m/s here, the case's default: the test piles' 2e-3 m/s would
    // call the raft still while it slides at 3e-4 m/s past its limit.
    let rule = SleepSettings {
        speed: 1e-4,
        ..sleeping()
    };
    let near = SleepSettings {
        near_limit_sleeps: true,
        ..rule
    };
    let (off, _) = failure_load_from(None, 0.19);
    let (rule, rule_asleep) = failure_load_from(Some(rule), 0.19);
    let (on, on_asleep) = failure_load_from(Some(near), 0.19);
    println!("failure load from 0.19 m g: awake {off}, Coulomb rule {rule} ({rule_asleep} asleep), near-limit sleepers {on} ({on_asleep} asleep)");
    assert!(off > 0.2 && off < 0.25, "{off}");
    assert_eq!(
        rule_asleep, 0,
        "the Coulomb rule let a near-limit raft sleep"
    );
    assert_eq!(on_asleep, 25, "the near-limit raft did not sleep");
    assert!((on - off).abs() <= 0.005 + 1e-12, "{on} vs {off}");
    assert!((rule - off).abs() <= 1e-12, "{rule} vs {off}");
}

#[test]
fn a_low_friction_pack_under_a_rising_load_fails_at_the_same_load_asleep_or_awake() {
    let on = failure_load(true);
    let off = failure_load(false);
    println!("failure load {on} m g (sleeping) vs {off} m g (awake)");
    // Coulomb: the raft slides from 0.2 m g on; at 5 m g/s it reaches 1 mm/s about 6 ms
    // later, at about 0.23 m g. A step of the ramp is 0.005 m g.
    assert!(off > 0.2 && off < 0.25, "{off}");
    assert!((on - off).abs() <= 0.005 + 1e-12, "{on} vs {off}");
}

#[test]
fn bitwise_identical_for_any_thread_count_while_some_sleep() {
    bitwise_identical_for_any_thread_count_with(sleeping());
    // Near-limit sleepers: their margins are taken in the same serial check.
    bitwise_identical_for_any_thread_count_with(SleepSettings {
        near_limit_sleeps: true,
        ..sleeping()
    });
}

fn bitwise_identical_for_any_thread_count_with(sleep: SleepSettings) {
    let run = |threads: usize| {
        let mut dem = settled_with(sleep, 0.5, false);
        dem.set_parallel_min(0);
        drop_grain(&mut dem, 3.0);
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| {
                for _ in 0..60 {
                    dem.advance(DT, SUB).unwrap();
                }
            });
        (by_id(&dem), dem.sleep_counts().unwrap())
    };
    let one = run(1);
    assert!(one.1 .1.skipped_rows > 0);
    assert_eq!(one, run(2));
    assert_eq!(one, run(3));
}
