//! Velocity Verlet, as LIGGGHTS `fix nve/sphere`: half kick, drift, forces, half kick; the
//! angular velocity gets the same half kicks with I = 2/5 m r^2.
//!
//! The coupling drag K (u - v) is implicit in each half kick (DESIGN.md section 3):
//! v' = (v + h (F + K u)/m) / (1 + h K/m), with h = dt/2 and F = contact + explicit + m g.
//! It is backward Euler on the drag, so it is stable for any K and relaxes monotonically to u
//! even when dt >> m/K; for dt << m/K its relaxation rate is K/m (1 - dt K / (4 m) + ...).
//!
//! A sub-step is one sweep ([`sweep`]): particle by particle, its pair contacts (contact.rs),
//! then its contact force gathered from the pair buffer, its walls, the second half kick of
//! this step and (unless it is the last step of the advance) the first half kick and the drift
//! of the next: the same operations in the same order as separate passes (which
//! `NativeDem::set_split_phases` runs, timed one by one).

use super::contact::{
    pair_row, pair_row_frozen, particle_forces, Laws, PairBuffer, Raw, Rows, SyncPtr, Walls,
    MIN_LEN,
};
use super::neighbours::NeighbourList;
use super::sleep::{SleepSettings, WAKE};
use super::state::{Particles, AWAKE, FROZEN};
use crate::Vec3;
use rayon::prelude::*;

/// The per-particle factors of a half kick, fixed over an advance (the coupling forces and the
/// step do not change inside it), computed once per advance and after each neighbour build
/// (which re-sorts the particles): the same numbers the kick would compute each time.
#[derive(Debug, Clone, Default, serde::Serialize, serde::Deserialize)]
pub(crate) struct Kick {
    /// h / m.
    a: Vec<f64>,
    /// 1 / (1 + h K / m): the implicit drag.
    damp: Vec<f64>,
    /// h / I.
    b: Vec<f64>,
    /// K u.
    ku: Vec<Vec3>,
    /// g h.
    gh: Vec3,
    lock_rotation: bool,
}

impl Kick {
    pub fn prepare(&mut self, p: &Particles, h: f64, gravity: Vec3, lock_rotation: bool) {
        self.a.clear();
        self.a.extend(p.inv_mass.iter().map(|&im| h * im));
        self.damp.clear();
        self.damp.extend(
            self.a
                .iter()
                .zip(&p.drag_k)
                .map(|(&a, &k)| 1.0 / (1.0 + a * k)),
        );
        self.b.clear();
        self.b.extend(p.inv_inertia.iter().map(|&ii| h * ii));
        self.ku.clear();
        self.ku
            .extend(p.fluid_u.iter().zip(&p.drag_k).map(|(u, &k)| u * k));
        self.gh = gravity * h;
        self.lock_rotation = lock_rotation;
    }

    pub fn bytes(&self) -> usize {
        (self.a.capacity() + self.damp.capacity() + self.b.capacity()) * 8
            + self.ku.capacity() * std::mem::size_of::<Vec3>()
    }

    /// One half kick of particle i: v' = (v + h (F + F_ext + K u) / m + g h) / (1 + h K / m).
    #[inline(always)]
    fn apply(&self, i: usize, v: &mut Vec3, w: &mut Vec3, f: &Vec3, t: &Vec3, f_ext: &Vec3) {
        let a = self.a[i];
        *v = (*v + (f + f_ext + self.ku[i]) * a + self.gh) * self.damp[i];
        if self.lock_rotation {
            *w = Vec3::zeros();
        } else {
            *w += t * self.b[i];
        }
    }
}

/// Squared displacement since the last build, NaN propagated as infinity so that a blown-up
/// particle forces a (failing) rebuild.
#[inline(always)]
fn moved2(x: &Vec3, x_ref: &Vec3) -> f64 {
    let d2 = (x - x_ref).norm_squared();
    if d2.is_nan() {
        f64::INFINITY
    } else {
        d2
    }
}

/// `one(i, v, omega, x)` for every particle, in parallel or in index order, and the largest
/// value it returns (0 if there are no particles): the same either way, since each particle's
/// value depends on its own state only.
fn max_over_particles<F>(
    v: &mut [Vec3],
    omega: &mut [Vec3],
    x: &mut [Vec3],
    parallel: bool,
    one: F,
) -> f64
where
    F: Fn(usize, &mut Vec3, &mut Vec3, &mut Vec3) -> f64 + Sync + Send,
{
    let one = |(i, ((v, w), x)): (usize, ((&mut Vec3, &mut Vec3), &mut Vec3))| one(i, v, w, x);
    if parallel {
        v.par_iter_mut()
            .zip(omega.par_iter_mut())
            .zip(x.par_iter_mut())
            .enumerate()
            .with_min_len(MIN_LEN)
            .map(one)
            .reduce(|| 0.0, f64::max)
    } else {
        v.iter_mut()
            .zip(omega.iter_mut())
            .zip(x.iter_mut())
            .enumerate()
            .map(one)
            .fold(0.0, f64::max)
    }
}

/// The first half of a step: half kick, then drift by `dt`. Returns the largest squared
/// displacement since the last neighbour build (infinite if a position went bad).
/// Sleeping particles (`sleeping`) stay where they are, at rest.
pub(crate) fn kick_drift(
    p: &mut Particles,
    kick: &Kick,
    dt: f64,
    parallel: bool,
    sleeping: bool,
) -> f64 {
    let (f, t, fx, xr) = (&p.force, &p.torque, &p.f_ext, &p.x_ref);
    let asleep = &p.sleep;
    let one = |i: usize, v: &mut Vec3, w: &mut Vec3, x: &mut Vec3| {
        if sleeping && asleep[i] != AWAKE {
            return 0.0;
        }
        kick.apply(i, v, w, &f[i], &t[i], &fx[i]);
        *x += *v * dt;
        moved2(x, &xr[i])
    };
    max_over_particles(&mut p.v, &mut p.omega, &mut p.x, parallel, one)
}

/// What the per-particle pass does after gathering the forces.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Then {
    /// Nothing (forces only, at the start of a run or after an insert or remove).
    Nothing,
    /// The second half kick (the last step of an advance).
    Kick,
    /// The second half kick, then the next step's first half kick and drift.
    KickDrift,
}

/// Everything a step needs besides the particles, the list and the pair buffer.
pub(crate) struct StepCtx<'a> {
    pub laws: &'a Laws,
    pub walls: &'a Walls,
    pub dt_shear: f64,
    pub kick: &'a Kick,
    pub dt: f64,
    /// Where some particles sleep: the sleep settings (their wake tolerances), and where each
    /// asleep particle's pass signals that it wakes (sleep.rs); None while every particle is
    /// awake.
    pub sleep: Option<(SleepSettings, SyncPtr<u8>)>,
}

/// Particle i's forces from the pair buffer and its walls into `force`/`torque`, then what
/// `then` says; returns its squared displacement since the last build after a drift (else 0).
///
/// # Safety
/// Every pair of i is computed, and no other thread reads or writes particle i's state.
#[inline(always)]
unsafe fn finish(
    i: usize,
    r: Raw,
    p: ReadOnly,
    nl: &NeighbourList,
    c: &StepCtx,
    then: Then,
) -> f64 {
    let x = &mut *r.x.get().add(i);
    let v = &mut *r.v.get().add(i);
    let w = &mut *r.omega.get().add(i);
    let rolling = c.laws.pair_rolling;
    let asleep = p.sleep.is_some_and(|s| s.state[i] != AWAKE);
    // An asleep particle is at rest: its wall histories stay as they were at sleep.
    let dt_wall = if asleep { 0.0 } else { c.dt_shear };
    let (f, t, touching) = particle_forces(
        i,
        x,
        v,
        w,
        p.radius[i],
        p.mass[i],
        nl,
        r,
        rolling,
        c.walls,
        c.laws.wall(c.laws.of(p.component, i)),
        dt_wall,
    );
    *r.force.get().add(i) = f;
    *r.torque.get().add(i) = t;
    if asleep {
        let s = p.sleep.expect("asleep implies sleeping");
        // Wake against the value at sleep (never step to step, which lets a drift through):
        // a contact force moved by more than the tolerance, or a contact gained.
        if s.state[i] == FROZEN
            && ((f - s.force[i]).norm() > s.settings.tolerances(s.margin[i]).0 * s.scale[i]
                || touching > s.contacts[i])
        {
            *s.signal.get().add(i) = WAKE;
        }
        return 0.0;
    }
    if then == Then::Nothing {
        return 0.0;
    }
    let fx = &p.f_ext[i];
    c.kick.apply(i, v, w, &f, &t, fx);
    if then == Then::Kick {
        return 0.0;
    }
    c.kick.apply(i, v, w, &f, &t, fx);
    *x += *v * c.dt;
    moved2(x, &p.x_ref[i])
}

/// The read-only per-particle arrays [`finish`] takes, and the sleep state where some sleep.
#[derive(Clone, Copy)]
struct ReadOnly<'a> {
    radius: &'a [f64],
    mass: &'a [f64],
    component: &'a [u8],
    f_ext: &'a [Vec3],
    x_ref: &'a [Vec3],
    sleep: Option<Sleeping<'a>>,
}

/// What an asleep particle's pass reads (its state and its values at sleep) and writes (its
/// wake signal).
#[derive(Clone, Copy)]
struct Sleeping<'a> {
    state: &'a [u8],
    force: &'a [Vec3],
    scale: &'a [f64],
    contacts: &'a [u32],
    margin: &'a [f64],
    settings: SleepSettings,
    signal: SyncPtr<u8>,
}

/// What a pass over the particles works through: their count, the raw views of the state it
/// writes, the arrays it only reads and the list.
fn views<'a>(
    p: &'a mut Particles,
    nl: &'a mut NeighbourList,
    buf: &mut PairBuffer,
    c: &StepCtx,
) -> (usize, Raw, ReadOnly<'a>, &'a NeighbourList) {
    let n = p.len();
    debug_assert_eq!(p.wall_shear.len(), n * c.walls.planes.len());
    let r = Raw::new(p, nl, buf);
    let p = &*p;
    let ro = ReadOnly {
        radius: &p.radius,
        mass: &p.mass,
        component: &p.component,
        f_ext: &p.f_ext,
        x_ref: &p.x_ref,
        sleep: c.sleep.map(|(settings, signal)| Sleeping {
            state: &p.sleep,
            force: &p.sleep_force,
            scale: &p.sleep_scale,
            contacts: &p.sleep_contacts,
            margin: &p.sleep_margin,
            settings,
            signal,
        }),
    };
    (n, r, ro, &*nl)
}

/// The per-particle pass on its own (after [`super::contact::pair_pass`]): the timed, split
/// form of a step.
pub(crate) fn particle_pass(
    p: &mut Particles,
    nl: &mut NeighbourList,
    buf: &mut PairBuffer,
    c: &StepCtx,
    then: Then,
    parallel: bool,
    rows: Rows,
) -> f64 {
    let (n, r, ro, nl) = views(p, nl, buf, c);
    // SAFETY: task i touches particle i's state only; the pair buffer is read-only here.
    let one = |i: usize| unsafe { finish(i, r, ro, nl, c, then) };
    match rows {
        Rows::All if parallel => (0..n)
            .into_par_iter()
            .with_min_len(MIN_LEN)
            .map(one)
            .reduce(|| 0.0, f64::max),
        Rows::All => (0..n).map(one).fold(0.0, f64::max),
        Rows::Listed(l) if parallel => l
            .par_iter()
            .with_min_len(MIN_LEN)
            .map(|&i| one(i as usize))
            .reduce(|| 0.0, f64::max),
        Rows::Listed(l) => l.iter().map(|&i| one(i as usize)).fold(0.0, f64::max),
    }
}

/// A whole step in one sweep per block of particles (plus a short second pass where blocks
/// meet): for each particle in index order, its pairs, then its forces, walls and kicks.
///
/// A particle's state is read by its own pairs and by the pairs of lower indices it belongs
/// to (`NeighbourList::low`); once those are computed nobody needs it in this step, so it can
/// be integrated at once. Within a block that holds for every particle whose lowest partner
/// lies in the block; the others (the first layer or so of each block after the first) wait
/// for the second pass. Every pair is computed from the state at the start of the step and
/// every particle gathers in the same order, so the result is the same for any number of
/// blocks (any thread count) and the same as the separate passes.
///
/// Where some particles sleep, the sweep runs over the active rows only (`rows`), and a frozen
/// particle's row skips its pairs with other frozen ones (sleep.rs); the blocks cut the list,
/// so the awake particles are shared evenly between the threads.
pub(crate) fn sweep(
    p: &mut Particles,
    nl: &mut NeighbourList,
    buf: &mut PairBuffer,
    c: &StepCtx,
    then: Then,
    blocks: &mut [(f64, usize)],
    rows: Rows,
) -> f64 {
    match rows {
        Rows::All => {
            let n = p.len();
            sweep_rows(p, nl, buf, c, then, blocks, n, |k| k)
        }
        Rows::Listed(l) => sweep_rows(p, nl, buf, c, then, blocks, l.len(), |k| l[k] as usize),
    }
}

/// [`sweep`] over the rows `at(0), .., at(count - 1)` (increasing particle indices).
#[allow(clippy::too_many_arguments)]
fn sweep_rows<F: Fn(usize) -> usize + Sync>(
    p: &mut Particles,
    nl: &mut NeighbourList,
    buf: &mut PairBuffer,
    c: &StepCtx,
    then: Then,
    blocks: &mut [(f64, usize)],
    count: usize,
    at: F,
) -> f64 {
    let (_, r, ro, nl) = views(p, nl, buf, c);
    let (radius, mass) = (ro.radius, ro.mass);
    let (start, nbr, low) = (&nl.start[..], &nl.j[..], &nl.low[..]);
    let nb = blocks.len().clamp(1, count.max(1));
    let bounds = |b: usize| (b * count / nb, (b + 1) * count / nb);
    // The lowest particle whose row a block starting at list position k0 owns: one past the
    // previous block's last row (the rows between are left out and read nothing), 0 for the
    // first block. A particle whose readers all lie at or above it needs no second pass.
    let lowest = |k0: usize| if k0 == 0 { 0 } else { at(k0 - 1) + 1 };
    let row = |i: usize| match ro.sleep {
        Some(s) if s.state[i] == FROZEN => unsafe {
            pair_row_frozen(
                i,
                r,
                radius,
                mass,
                start,
                nbr,
                c.laws,
                ro.component,
                c.dt_shear,
                s.state,
            )
        },
        _ => unsafe {
            pair_row(
                i,
                r,
                radius,
                mass,
                start,
                nbr,
                c.laws,
                ro.component,
                c.dt_shear,
            )
        },
    };
    // SAFETY (both passes): see the function's notes; a block's first pass integrates only
    // particles whose every reader is in the block and already done, and the second pass
    // runs after every first pass. A row left out (a frozen particle all of whose partners
    // are frozen) computes nothing, and nothing it would read changes.
    let first = |b: usize| -> (f64, usize) {
        let (k0, k1) = bounds(b);
        let mut d2: f64 = 0.0;
        let mut last_waiting = k0;
        if k0 == k1 {
            return (d2, last_waiting);
        }
        let s = lowest(k0);
        for k in k0..k1 {
            let i = at(k);
            row(i);
            if (low[i] as usize) < s {
                last_waiting = k + 1;
            } else {
                d2 = d2.max(unsafe { finish(i, r, ro, nl, c, then) });
            }
        }
        (d2, last_waiting)
    };
    if nb == 1 {
        return first(0).0;
    }
    let firsts = &mut blocks[..nb];
    firsts
        .par_iter_mut()
        .enumerate()
        .for_each(|(b, out)| *out = first(b));
    let mut d2 = firsts.iter().map(|f| f.0).fold(0.0, f64::max);
    for (b, &(_, last)) in firsts.iter().enumerate().skip(1) {
        let k0 = bounds(b).0;
        if k0 >= last {
            continue;
        }
        let s = lowest(k0);
        let rest = (k0..last)
            .into_par_iter()
            .with_min_len(MIN_LEN / 2)
            .filter(|&k| (low[at(k)] as usize) < s)
            .map(|k| unsafe { finish(at(k), r, ro, nl, c, then) })
            .reduce(|| 0.0, f64::max);
        d2 = d2.max(rest);
    }
    d2
}

/// The kicks and drift of [`Then`] on their own (the split form of a step), from the forces in
/// `p.force`/`p.torque`; returns the largest squared displacement after a drift (else 0).
pub(crate) fn kick_pass(
    p: &mut Particles,
    kick: &Kick,
    dt: f64,
    then: Then,
    parallel: bool,
    sleeping: bool,
) -> f64 {
    let (f, t, fx, xr) = (&p.force, &p.torque, &p.f_ext, &p.x_ref);
    let asleep = &p.sleep;
    let one = |i: usize, v: &mut Vec3, w: &mut Vec3, x: &mut Vec3| {
        if then == Then::Nothing || (sleeping && asleep[i] != AWAKE) {
            return 0.0;
        }
        kick.apply(i, v, w, &f[i], &t[i], &fx[i]);
        if then == Then::Kick {
            return 0.0;
        }
        kick.apply(i, v, w, &f[i], &t[i], &fx[i]);
        *x += *v * dt;
        moved2(x, &xr[i])
    };
    max_over_particles(&mut p.v, &mut p.omega, &mut p.x, parallel, one)
}
