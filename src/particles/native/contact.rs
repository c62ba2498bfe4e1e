//! The contact kernels: LIGGGHTS `model hertz tangential history` (DESIGN.md section 3), for a
//! particle pair and for a particle on a plane wall. The coefficients (k_n, k_t, gamma_n,
//! gamma_t) come from [`HertzMindlin::at_overlap`]; this file only applies them.
//!
//! Conventions (as LIGGGHTS):
//! - `en` is the unit normal from the other body to this particle; `dn` the overlap;
//! - the relative velocity of the contact point is `vr + en x (r_i w_i + r_j w_j)` with
//!   `vr = v_i - v_j`; its tangential part `vtr` is integrated into the shear displacement,
//!   which is then projected back onto the current tangent plane;
//! - F_n = k_n dn - gamma_n (vr . en), not clamped at zero;
//! - F_t = -k_t shear - gamma_t vtr while the spring force k_t |shear| stays within mu |F_n|;
//!   beyond it the spring is rescaled to mu |F_n| and the damping is dropped (sliding);
//! - the torque on this particle is -r_i en x F_t.
//!
//! Each particle evaluates its own side of every contact (full neighbour list). The
//! arithmetic is written so that the two sides are exact mirror images in floating point
//! (every expression either commutes or changes sign exactly), so the two copies of a pair's
//! history stay bitwise opposite and Newton's third law holds exactly.

use super::neighbours::NeighbourList;
use super::state::Particles;
use crate::geometry::Plane;
use crate::physics::contact::{pair_effective, HertzMindlin};
use crate::Vec3;
use rayon::prelude::*;

/// Material constants a contact needs, precomputed once.
#[derive(Debug, Clone, Copy)]
pub(crate) struct ContactLaw {
    /// Friction coefficient of this kind of contact.
    pub mu: f64,
    /// Rolling friction coefficient (constant-torque model); 0 = off.
    pub mu_roll: f64,
    /// [`HertzMindlin::at_overlap`] at R* dn = 1 m^2 and m* = 1 kg. The coefficients scale as
    /// k ~ sqrt(R* dn) and gamma ~ sqrt(sqrt(R* dn) m*), so a contact needs two square roots
    /// instead of three; [`ContactLaw::coefficients`] is tested against `at_overlap`.
    pub unit: HertzMindlin,
}

impl ContactLaw {
    pub fn new(e_eff: f64, g_eff: f64, beta: f64, mu: f64, mu_roll: f64) -> ContactLaw {
        ContactLaw {
            mu,
            mu_roll,
            unit: HertzMindlin::at_overlap(1.0, 1.0, 1.0, e_eff, g_eff, beta),
        }
    }

    /// The contact coefficients at overlap `dn`, equal to `HertzMindlin::at_overlap`.
    #[inline(always)]
    pub fn coefficients(&self, dn: f64, r_eff: f64, m_eff: f64) -> HertzMindlin {
        let s = (r_eff * dn).sqrt();
        let q = (s * m_eff).sqrt();
        HertzMindlin {
            kn: self.unit.kn * s,
            kt: self.unit.kt * s,
            gamma_n: self.unit.gamma_n * q,
            gamma_t: self.unit.gamma_t * q,
        }
    }
}

/// The other body of a contact, seen from particle i.
pub(crate) struct Other {
    /// Unit normal from the other body to particle i.
    pub en: Vec3,
    /// Normal overlap, m (> 0).
    pub dn: f64,
    /// Velocity of the other body's centre (zero for a wall).
    pub v: Vec3,
    /// r_j w_j (zero for a wall).
    pub r_omega: Vec3,
    /// Angular velocity (zero for a wall), for rolling friction.
    pub omega: Vec3,
    /// R*, m.
    pub r_eff: f64,
    /// m*, kg.
    pub m_eff: f64,
}

/// Force and torque on particle i from one contact; updates the pair's shear history by
/// `dt_shear` (0 for a pass that must not advance the history).
#[inline(always)]
pub(crate) fn hertz_history(
    law: &ContactLaw,
    vi: &Vec3,
    omega_i: &Vec3,
    ri: f64,
    o: &Other,
    shear: &mut Vec3,
    dt_shear: f64,
) -> (Vec3, Vec3) {
    let c = law.coefficients(o.dn, o.r_eff, o.m_eff);
    let en = o.en;
    let vr = vi - o.v;
    let vn = vr.dot(&en);
    let vt = vr - en * vn;
    let wr = omega_i * ri + o.r_omega;
    let vtr = vt + en.cross(&wr);

    let fn_ = c.kn * o.dn - c.gamma_n * vn;

    if dt_shear != 0.0 {
        *shear += vtr * dt_shear;
        let rsht = shear.dot(&en);
        *shear -= en * rsht;
    }
    let shrmag = shear.norm();
    let ft_spring = c.kt * shrmag;
    let ft_max = law.mu * fn_.abs();
    let ft = if ft_spring > ft_max {
        if shrmag != 0.0 {
            // Sliding: the spring is held at the Coulomb limit.
            let ratio = ft_max / ft_spring;
            *shear *= ratio;
            -(*shear) * c.kt
        } else {
            Vec3::zeros()
        }
    } else {
        -(*shear) * c.kt - vtr * c.gamma_t
    };
    let force = en * fn_ + ft;
    let mut torque = -(en.cross(&ft)) * ri;
    if law.mu_roll > 0.0 {
        // Constant-torque rolling resistance (LIGGGHTS `rolling_friction cdt`).
        let w_rel = omega_i - o.omega;
        let w_mag = w_rel.norm();
        if w_mag > 0.0 {
            torque -= w_rel * (law.mu_roll * fn_.abs() * o.r_eff / w_mag);
        }
    }
    (force, torque)
}

/// Walls whose inward normals are closer than this (cos of 30 degrees) shadow each other: a
/// particle touching both (near the bend where the inlet channel meets the wedge face) feels
/// only the deeper one. Infinite planes would otherwise double the wall force at the bend.
const SHADOW_COS: f64 = 0.866;

/// The most walls a solver takes (the wedge has six).
pub(crate) const MAX_WALLS: usize = 8;

/// A raw pointer that rayon tasks share; each task writes only its own particle's entries.
#[derive(Clone, Copy)]
struct SyncPtr<T>(*mut T);
unsafe impl<T> Send for SyncPtr<T> {}
unsafe impl<T> Sync for SyncPtr<T> {}
impl<T> SyncPtr<T> {
    /// A method (not the field) so closures capture the whole Sync wrapper.
    #[inline(always)]
    fn get(self) -> *mut T {
        self.0
    }
}

/// Contact and wall forces and torques of every particle, into `p.force` and `p.torque`.
/// Each particle sums its own contacts in neighbour-list order, then its walls in wall
/// order, so the result does not depend on the thread count.
pub(crate) fn compute_forces(
    p: &mut Particles,
    nl: &mut NeighbourList,
    walls: &[Plane],
    pair_law: &ContactLaw,
    wall_law: &ContactLaw,
    dt_shear: f64,
) {
    let nw = walls.len();
    debug_assert!(nw <= MAX_WALLS && p.n_walls == nw);
    debug_assert_eq!(nl.start.len(), p.len() + 1);
    let shear = SyncPtr(nl.shear.as_mut_ptr());
    let wall_shear = SyncPtr(p.wall_shear.as_mut_ptr());
    let (x, v, omega, radius, mass) = (&p.x, &p.v, &p.omega, &p.radius, &p.mass);
    let (start, nbr, wall_mask) = (&nl.start, &nl.j, &nl.wall_mask);
    p.force
        .par_iter_mut()
        .zip(p.torque.par_iter_mut())
        .enumerate()
        .with_min_len(256)
        .for_each(|(i, (f_out, t_out))| {
            let xi = x[i];
            let vi = v[i];
            let wi = omega[i];
            let ri = radius[i];
            let mi = mass[i];
            let mut f = Vec3::zeros();
            let mut t = Vec3::zeros();
            let (s, e) = (start[i] as usize, start[i + 1] as usize);
            for (k, &j) in nbr[s..e].iter().enumerate() {
                let j = j as usize;
                // SAFETY: entries s..e belong to particle i alone, and k < e - s.
                let sh = unsafe { &mut *shear.get().add(s + k) };
                let d = xi - x[j];
                let rj = radius[j];
                let rsum = ri + rj;
                let dist2 = d.norm_squared();
                if dist2 >= rsum * rsum {
                    // Contact over (or never begun): LIGGGHTS forgets the history.
                    if sh.x != 0.0 || sh.y != 0.0 || sh.z != 0.0 {
                        *sh = Vec3::zeros();
                    }
                    continue;
                }
                let dist = dist2.sqrt();
                let (r_eff, m_eff) = pair_effective(ri, rj, mi, mass[j]);
                let other = Other {
                    en: d / dist,
                    dn: rsum - dist,
                    v: v[j],
                    r_omega: omega[j] * rj,
                    omega: omega[j],
                    r_eff,
                    m_eff,
                };
                let (df, dt) = hertz_history(pair_law, &vi, &wi, ri, &other, sh, dt_shear);
                f += df;
                t += dt;
            }
            let mask = wall_mask[i];
            if mask != 0 {
                let mut overlap = [0.0; MAX_WALLS];
                for (w, plane) in walls.iter().enumerate() {
                    if mask & (1 << w) != 0 {
                        overlap[w] = ri - plane.distance(&xi);
                    }
                }
                for (w, plane) in walls.iter().enumerate() {
                    if mask & (1 << w) == 0 {
                        continue;
                    }
                    // SAFETY: wall entries i*nw..(i+1)*nw belong to particle i alone.
                    let sh = unsafe { &mut *wall_shear.get().add(i * nw + w) };
                    let ov = overlap[w];
                    if ov <= 0.0 {
                        *sh = Vec3::zeros();
                        continue;
                    }
                    let shadowed = (0..nw).any(|m| {
                        m != w
                            && overlap[m] > 0.0
                            && walls[m].normal.dot(&plane.normal) > SHADOW_COS
                            && (overlap[m] > ov || (overlap[m] == ov && m < w))
                    });
                    if shadowed {
                        *sh = Vec3::zeros();
                        continue;
                    }
                    let other = Other {
                        en: plane.normal,
                        dn: ov,
                        v: Vec3::zeros(),
                        r_omega: Vec3::zeros(),
                        omega: Vec3::zeros(),
                        r_eff: ri,
                        m_eff: mi,
                    };
                    let (df, dt) = hertz_history(wall_law, &vi, &wi, ri, &other, sh, dt_shear);
                    f += df;
                    t += dt;
                }
            }
            *f_out = f;
            *t_out = t;
        });
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scaled_coefficients_equal_at_overlap() {
        let (e, g, beta) = (3.846e10, 7.9e9, -0.2155);
        let law = ContactLaw::new(e, g, beta, 0.6, 0.0);
        for (dn, r, m) in [
            (1e-10, 1.65e-4, 5.08e-8),
            (3e-7, 8.25e-5, 2.54e-8),
            (1e-6, 1e-3, 1e-5),
        ] {
            let a = law.coefficients(dn, r, m);
            let b = HertzMindlin::at_overlap(dn, r, m, e, g, beta);
            for (x, y) in [
                (a.kn, b.kn),
                (a.kt, b.kt),
                (a.gamma_n, b.gamma_n),
                (a.gamma_t, b.gamma_t),
            ] {
                assert!((x / y - 1.0).abs() < 1e-13, "{x} vs {y}");
            }
        }
    }
}
