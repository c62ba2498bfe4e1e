//! Velocity Verlet, as LIGGGHTS `fix nve/sphere`: half kick, drift, forces, half kick; the
//! angular velocity gets the same half kicks with I = 2/5 m r^2.
//!
//! The coupling drag K (u - v) is implicit in each half kick (DESIGN.md section 3):
//! v' = (v + h (F + K u)/m) / (1 + h K/m), with h = dt/2 and F = contact + explicit + m g.
//! It is backward Euler on the drag, so it is stable for any K and relaxes monotonically to u
//! even when dt >> m/K; for dt << m/K its relaxation rate is K/m (1 - dt K / (4 m) + ...).

use super::state::Particles;
use crate::Vec3;
use rayon::prelude::*;

const MIN_LEN: usize = 512;

#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn kick_one(
    v: &mut Vec3,
    w: &mut Vec3,
    f: &Vec3,
    t: &Vec3,
    (inv_m, inv_i, k, u, f_ext): (f64, f64, f64, &Vec3, &Vec3),
    h: f64,
    gravity: &Vec3,
    lock_rotation: bool,
) {
    let a = h * inv_m;
    *v = (*v + (f + f_ext + u * k) * a + gravity * h) * (1.0 / (1.0 + a * k));
    if lock_rotation {
        *w = Vec3::zeros();
    } else {
        *w += t * (h * inv_i);
    }
}

/// The first half of a step: half kick, then drift by `dt`. Returns the largest squared
/// displacement since the last neighbour build (NaN if a position went bad).
pub(crate) fn kick_drift(
    p: &mut Particles,
    h: f64,
    dt: f64,
    gravity: Vec3,
    lock_rotation: bool,
) -> f64 {
    let (f, t, inv_m, inv_i, k, u, fx, xr) = (
        &p.force,
        &p.torque,
        &p.inv_mass,
        &p.inv_inertia,
        &p.drag_k,
        &p.fluid_u,
        &p.f_ext,
        &p.x_ref,
    );
    p.v.par_iter_mut()
        .zip(p.omega.par_iter_mut())
        .zip(p.x.par_iter_mut())
        .enumerate()
        .with_min_len(MIN_LEN)
        .map(|(i, ((v, w), x))| {
            kick_one(
                v,
                w,
                &f[i],
                &t[i],
                (inv_m[i], inv_i[i], k[i], &u[i], &fx[i]),
                h,
                &gravity,
                lock_rotation,
            );
            *x += *v * dt;
            let d2 = (*x - xr[i]).norm_squared();
            // Propagate NaN so a blown-up particle forces a (failing) rebuild.
            if d2.is_nan() {
                f64::INFINITY
            } else {
                d2
            }
        })
        .reduce(|| 0.0, f64::max)
}

/// The second half kick of a step.
pub(crate) fn kick(p: &mut Particles, h: f64, gravity: Vec3, lock_rotation: bool) {
    let (f, t, inv_m, inv_i, k, u, fx) = (
        &p.force,
        &p.torque,
        &p.inv_mass,
        &p.inv_inertia,
        &p.drag_k,
        &p.fluid_u,
        &p.f_ext,
    );
    p.v.par_iter_mut()
        .zip(p.omega.par_iter_mut())
        .enumerate()
        .with_min_len(MIN_LEN)
        .for_each(|(i, (v, w))| {
            kick_one(
                v,
                w,
                &f[i],
                &t[i],
                (inv_m[i], inv_i[i], k[i], &u[i], &fx[i]),
                h,
                &gravity,
                lock_rotation,
            );
        });
}
