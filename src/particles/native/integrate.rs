//! Velocity Verlet, as LIGGGHTS `fix nve/sphere`: half kick, drift, forces, half kick; the
//! angular velocity gets the same half kicks with I = 2/5 m r^2.
//!
//! The coupling drag K (u - v) is implicit in each half kick (DESIGN.md section 3):
//! v' = (v + h (F + K u)/m) / (1 + h K/m), with h = dt/2 and F = contact + explicit + m g.
//! It is backward Euler on the drag, so it is stable for any K and relaxes monotonically to u
//! even when dt >> m/K; for dt << m/K its relaxation rate is K/m (1 - dt K / (4 m) + ...).
//!
//! A sub-step is two passes: the pair contacts (contact.rs), then one pass over the particles
//! that gathers each particle's contact force, adds its walls, and applies the second half
//! kick of this step and (unless it is the last step of the advance) the first half kick and
//! the drift of the next: the same operations in the same order as separate passes, with one
//! parallel region instead of three.

use super::contact::{particle_forces, ContactLaw, PairBuffer, SyncPtr, Walls, MIN_LEN};
use super::neighbours::NeighbourList;
use super::state::Particles;
use crate::Vec3;
use rayon::prelude::*;

/// The per-particle factors of a half kick, fixed over an advance (the coupling forces and the
/// step do not change inside it), computed once per advance and after each neighbour build
/// (which re-sorts the particles): the same numbers the kick would compute each time.
#[derive(Debug, Clone, Default)]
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

/// The first half of a step: half kick, then drift by `dt`. Returns the largest squared
/// displacement since the last neighbour build (infinite if a position went bad).
pub(crate) fn kick_drift(p: &mut Particles, kick: &Kick, dt: f64, parallel: bool) -> f64 {
    let (f, t, fx, xr) = (&p.force, &p.torque, &p.f_ext, &p.x_ref);
    let one = |(i, ((v, w), x)): (usize, ((&mut Vec3, &mut Vec3), &mut Vec3))| {
        kick.apply(i, v, w, &f[i], &t[i], &fx[i]);
        *x += *v * dt;
        moved2(x, &xr[i])
    };
    if parallel {
        p.v.par_iter_mut()
            .zip(p.omega.par_iter_mut())
            .zip(p.x.par_iter_mut())
            .enumerate()
            .with_min_len(MIN_LEN)
            .map(one)
            .reduce(|| 0.0, f64::max)
    } else {
        p.v.iter_mut()
            .zip(p.omega.iter_mut())
            .zip(p.x.iter_mut())
            .enumerate()
            .map(one)
            .fold(0.0, f64::max)
    }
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

/// Everything a step needs besides the particles.
pub(crate) struct StepCtx<'a> {
    pub nl: &'a NeighbourList,
    pub buf: &'a PairBuffer,
    pub pair_rolling: bool,
    pub walls: &'a Walls,
    pub wall_law: &'a ContactLaw,
    pub dt_shear: f64,
    pub kick: &'a Kick,
    pub dt: f64,
}

/// The per-particle pass: contact force (gathered from the pair buffer) and walls into
/// `p.force`/`p.torque`, then what `then` says. Returns the largest squared displacement since
/// the last neighbour build after a drift (0 without one).
pub(crate) fn particle_pass(p: &mut Particles, c: &StepCtx, then: Then, parallel: bool) -> f64 {
    let n = p.len();
    let nw = c.walls.planes.len();
    debug_assert_eq!(p.wall_shear.len(), n * nw);
    let wall_shear = SyncPtr(p.wall_shear.as_mut_ptr());
    let xs = SyncPtr(p.x.as_mut_ptr());
    let vs = SyncPtr(p.v.as_mut_ptr());
    let ws = SyncPtr(p.omega.as_mut_ptr());
    let fs = SyncPtr(p.force.as_mut_ptr());
    let ts = SyncPtr(p.torque.as_mut_ptr());
    let (radius, mass, fx, xr) = (&p.radius, &p.mass, &p.f_ext, &p.x_ref);
    let one = |i: usize| -> f64 {
        // SAFETY: task i reads and writes particle i's entries only (the pair buffer and the
        // neighbour list are read-only here).
        unsafe {
            let x = &mut *xs.get().add(i);
            let v = &mut *vs.get().add(i);
            let w = &mut *ws.get().add(i);
            let ri = radius[i];
            let (f, t) = particle_forces(
                i,
                x,
                v,
                w,
                ri,
                mass[i],
                c.nl,
                c.buf,
                c.pair_rolling,
                c.walls,
                c.wall_law,
                wall_shear,
                c.dt_shear,
            );
            *fs.get().add(i) = f;
            *ts.get().add(i) = t;
            if then == Then::Nothing {
                return 0.0;
            }
            c.kick.apply(i, v, w, &f, &t, &fx[i]);
            if then == Then::Kick {
                return 0.0;
            }
            c.kick.apply(i, v, w, &f, &t, &fx[i]);
            *x += *v * c.dt;
            moved2(x, &xr[i])
        }
    };
    if parallel {
        (0..n)
            .into_par_iter()
            .with_min_len(MIN_LEN)
            .map(one)
            .reduce(|| 0.0, f64::max)
    } else {
        (0..n).map(one).fold(0.0, f64::max)
    }
}
