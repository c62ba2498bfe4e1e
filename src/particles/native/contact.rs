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
//! Each pair is computed once (half neighbour list), from its lower index i, into a per-pair
//! buffer: the force on i, `en x F_t`, and the rolling torque. Particle i's side and
//! particle j's are exact mirror images in floating point (every expression either commutes or
//! changes sign exactly under i <-> j: d, en, vr, vt, vtr, F and the shear change sign; dn, R*,
//! m*, r_i w_i + r_j w_j, vn, F_n, |shear| and en x F_t do not), so j's force is exactly minus
//! i's and its torque is -(en x F_t) r_j: the very numbers j would compute for itself.
//! Then every particle sums its contacts in a fixed order (neighbours.rs), then its walls in
//! wall order, so the results do not depend on the thread count.

use super::neighbours::{NeighbourList, SECOND};
use super::state::{Particles, FROZEN};
use crate::geometry::Plane;
use crate::physics::contact::{pair_effective, HertzMindlin, Material};
use crate::physics::materials::{MaterialTable, PairProperties};
use crate::Vec3;
use rayon::prelude::*;

/// The particles a pass works on: all, or the listed ones (the active rows while some sleep: sleep.rs),
/// in increasing index order.
#[derive(Clone, Copy)]
pub(crate) enum Rows<'a> {
    All,
    Listed(&'a [u32]),
}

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

/// The contact laws of every pair of materials (blend components) and of each material on
/// the walls, built once from the run's [`MaterialTable`].
#[derive(Debug, Clone)]
pub(crate) struct Laws {
    /// The number of materials.
    n: usize,
    /// The law of materials a and b at `a * n + b`.
    pair: Vec<ContactLaw>,
    /// The law of material a on the walls.
    wall: Vec<ContactLaw>,
    /// Any pair law with rolling friction (the pair buffer then holds the rolling terms).
    pub pair_rolling: bool,
}

impl Laws {
    pub fn new(t: &MaterialTable) -> Laws {
        let n = t.len();
        let law = |a: &Material, b: &Material, p: &PairProperties| {
            ContactLaw::new(
                MaterialTable::effective_youngs(a, b),
                MaterialTable::effective_shear(a, b),
                p.damping_beta(),
                p.friction,
                p.rolling_friction,
            )
        };
        let mut pair = Vec::with_capacity(n * n);
        for a in 0..n {
            for b in 0..n {
                pair.push(law(&t.materials[a], &t.materials[b], t.pair(a, b)));
            }
        }
        let wall: Vec<ContactLaw> = (0..n)
            .map(|a| law(&t.materials[a], &t.wall, &t.wall_pairs[a]))
            .collect();
        Laws {
            n,
            pair_rolling: pair.iter().any(|l| l.mu_roll > 0.0),
            pair,
            wall,
        }
    }

    /// The law of particle i's material `ci` with particle j's (of `component`); one
    /// material reads no component.
    #[inline(always)]
    pub fn pair(&self, ci: u8, component: &[u8], j: usize) -> &ContactLaw {
        if self.n == 1 {
            &self.pair[0]
        } else {
            &self.pair[ci as usize * self.n + component[j] as usize]
        }
    }

    /// The law of a particle of material `ci` on the walls.
    #[inline(always)]
    pub fn wall(&self, ci: u8) -> &ContactLaw {
        if self.n == 1 {
            &self.wall[0]
        } else {
            &self.wall[ci as usize]
        }
    }

    /// The material of particle i (0 with one material).
    #[inline(always)]
    pub fn of(&self, component: &[u8], i: usize) -> u8 {
        if self.n == 1 {
            0
        } else {
            component[i]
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

impl Other {
    /// A wall at rest with unit normal `en` (towards the particle), overlapping a particle
    /// of radius `r` and mass `m` by `dn`: a wall's effective radius and mass are the
    /// particle's own.
    #[inline(always)]
    pub(crate) fn wall(en: Vec3, dn: f64, r: f64, m: f64) -> Other {
        Other {
            en,
            dn,
            v: Vec3::zeros(),
            r_omega: Vec3::zeros(),
            omega: Vec3::zeros(),
            r_eff: r,
            m_eff: m,
        }
    }
}

/// What one contact computes, seen from particle i: the force on i, `en x F_t` (i's torque is
/// `-(en x F_t) r_i`), the rolling-friction term `w_rel |...|` that i's torque loses (zero
/// without rolling friction or at zero relative spin), and the parts the energy ledger
/// (energy.rs) weighs: the coefficients, the normal force, the normal and tangential relative
/// velocities, the tangential force and whether the contact slides.
pub(crate) struct Contact {
    pub force: Vec3,
    pub cross: Vec3,
    pub roll: Vec3,
    pub coefficients: HertzMindlin,
    pub vn: f64,
    pub vtr: Vec3,
    pub ft: Vec3,
    pub sliding: bool,
}

/// One contact seen from particle i ([`Contact`]). Updates the shear history by `dt_shear`
/// (0 for a pass that must not advance the history).
#[inline(always)]
pub(crate) fn hertz_contact(
    law: &ContactLaw,
    vi: &Vec3,
    omega_i: &Vec3,
    ri: f64,
    o: &Other,
    shear: &mut Vec3,
    dt_shear: f64,
) -> Contact {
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
    let sliding = ft_spring > ft_max;
    let ft = if sliding {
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
    let cross = en.cross(&ft);
    let mut roll = Vec3::zeros();
    if law.mu_roll > 0.0 {
        // Constant-torque rolling resistance (LIGGGHTS `rolling_friction cdt`).
        let w_rel = omega_i - o.omega;
        let w_mag = w_rel.norm();
        if w_mag > 0.0 {
            roll = w_rel * (law.mu_roll * fn_.abs() * o.r_eff / w_mag);
        }
    }
    Contact {
        force,
        cross,
        roll,
        coefficients: c,

        vn,
        vtr,
        ft,
        sliding,
    }
}

/// [`hertz_contact`]'s force, `en x F_t` and rolling term: what the kernels use (the rest is
/// computed for the ledger alone and optimised away here).
#[inline(always)]
pub(crate) fn hertz_core(
    law: &ContactLaw,
    vi: &Vec3,
    omega_i: &Vec3,
    ri: f64,
    o: &Other,
    shear: &mut Vec3,
    dt_shear: f64,
) -> (Vec3, Vec3, Vec3) {
    let c = hertz_contact(law, vi, omega_i, ri, o, shear, dt_shear);
    (c.force, c.cross, c.roll)
}

/// Force and torque on particle i from one contact (a wall), given [`hertz_core`]'s result.
#[inline(always)]
pub(crate) fn force_and_torque(
    law: &ContactLaw,
    ri: f64,
    (force, cross, roll): (Vec3, Vec3, Vec3),
) -> (Vec3, Vec3) {
    let mut torque = -cross * ri;
    if law.mu_roll > 0.0 {
        // Subtracting +0 (no rolling term) leaves any value as it is.
        torque -= roll;
    }
    (force, torque)
}

/// Walls whose inward normals are closer than this (cos of 30 degrees) shadow each other: a
/// particle touching both (near the bend where the inlet channel meets the wedge face) feels
/// only the deeper one. Infinite planes would otherwise double the wall force at the bend.
const SHADOW_COS: f64 = 0.866;

/// The most walls a solver takes (the wedge has six).
pub(crate) const MAX_WALLS: usize = 8;

/// The walls and, per wall, the mask of the walls that can shadow it (computed once).
#[derive(Debug, Clone, Default)]
pub(crate) struct Walls {
    pub planes: Vec<Plane>,
    shadow: [u8; MAX_WALLS],
}

impl Walls {
    /// Whether wall `w` (overlapped) is shadowed for a particle with wall mask `mask` and the
    /// overlaps `overlap` (0 outside the mask): a deeper wall that can shadow it overlaps, or
    /// one as deep with a lower index.
    #[inline(always)]
    pub fn shadowed(&self, w: usize, mask: u8, overlap: &[f64; MAX_WALLS]) -> bool {
        let ov = overlap[w];
        let mut rivals = mask & self.shadow[w];
        while rivals != 0 {
            let m = rivals.trailing_zeros() as usize;
            rivals &= rivals - 1;
            if overlap[m] > 0.0 && (overlap[m] > ov || (overlap[m] == ov && m < w)) {
                return true;
            }
        }
        false
    }

    /// The walls a particle at `x` of radius `r` with wall mask `mask` touches and is not
    /// shadowed from, as (wall, plane, overlap): the contacts [`particle_forces`] computes.
    pub fn touching(
        &self,
        x: &Vec3,
        r: f64,
        mask: u8,
    ) -> impl Iterator<Item = (usize, &Plane, f64)> + '_ {
        let mut overlap = [0.0; MAX_WALLS];
        for (w, plane) in self.planes.iter().enumerate() {
            if mask & (1 << w) != 0 {
                overlap[w] = r - plane.distance(x);
            }
        }
        self.planes
            .iter()
            .enumerate()
            .filter_map(move |(w, plane)| {
                let touch = mask & (1 << w) != 0 && overlap[w] > 0.0;
                (touch && !self.shadowed(w, mask, &overlap)).then_some((w, plane, overlap[w]))
            })
    }

    pub fn new(planes: &[Plane]) -> Walls {
        debug_assert!(planes.len() <= MAX_WALLS);
        let mut shadow = [0u8; MAX_WALLS];
        for (w, a) in planes.iter().enumerate() {
            for (m, b) in planes.iter().enumerate() {
                if m != w && b.normal.dot(&a.normal) > SHADOW_COS {
                    shadow[w] |= 1 << m;
                }
            }
        }
        Walls {
            planes: planes.to_vec(),
            shadow,
        }
    }
}

/// A raw pointer that rayon tasks share; each task writes only its own entries.
#[derive(Clone, Copy)]
pub(crate) struct SyncPtr<T>(pub *mut T);
unsafe impl<T> Send for SyncPtr<T> {}
unsafe impl<T> Sync for SyncPtr<T> {}
impl<T> SyncPtr<T> {
    /// A method (not the field) so closures capture the whole Sync wrapper.
    #[inline(always)]
    pub fn get(self) -> *mut T {
        self.0
    }
}

/// One pair's result, seen from its lower index: the force on it and `en x F_t`.
#[derive(Debug, Clone, Copy, Default, serde::Serialize, serde::Deserialize)]
pub(crate) struct PairOut {
    pub force: Vec3,
    pub cross: Vec3,
}

/// The per-pair results of a contact pass (sized at each neighbour build). `out` and `roll`
/// are current only where `touching` is 1; the gather reads only those (skipping a pair out of
/// contact is what the full list's `continue` did).
#[derive(Debug, Clone, Default, serde::Serialize, serde::Deserialize)]
pub(crate) struct PairBuffer {
    pub out: Vec<PairOut>,
    /// Rolling-friction term per pair (only with rolling friction).
    pub roll: Vec<Vec3>,
    /// 1 where the pair is in contact.
    pub touching: Vec<u8>,
}

impl PairBuffer {
    pub fn resize(&mut self, pairs: usize, rolling: bool) {
        self.out.resize(pairs, PairOut::default());
        self.touching.resize(pairs, 0);
        self.roll
            .resize(if rolling { pairs } else { 0 }, Vec3::zeros());
    }

    pub fn bytes(&self) -> usize {
        self.out.capacity() * std::mem::size_of::<PairOut>()
            + self.roll.capacity() * std::mem::size_of::<Vec3>()
            + self.touching.capacity()
    }
}

/// Pairs a contact pass screens at a time before it computes the touching ones.
const SCREEN: usize = 32;

/// Particles per rayon task, at least.
pub(crate) const MIN_LEN: usize = 512;

/// Raw views of the arrays a contact pass reads and writes. The fused sweep (integrate.rs)
/// integrates some particles while other threads still read others, so every access to the
/// particle state goes through these pointers, never through a slice of the whole array.
#[derive(Clone, Copy)]
pub(crate) struct Raw {
    pub x: SyncPtr<Vec3>,
    pub v: SyncPtr<Vec3>,
    pub omega: SyncPtr<Vec3>,
    pub shear: SyncPtr<Vec3>,
    pub out: SyncPtr<PairOut>,
    pub roll: SyncPtr<Vec3>,
    pub touching: SyncPtr<u8>,
    pub wall_shear: SyncPtr<Vec3>,
    pub force: SyncPtr<Vec3>,
    pub torque: SyncPtr<Vec3>,
}

impl Raw {
    pub fn new(p: &mut Particles, nl: &mut NeighbourList, buf: &mut PairBuffer) -> Raw {
        Raw {
            x: SyncPtr(p.x.as_mut_ptr()),
            v: SyncPtr(p.v.as_mut_ptr()),
            omega: SyncPtr(p.omega.as_mut_ptr()),
            shear: SyncPtr(nl.shear.as_mut_ptr()),
            out: SyncPtr(buf.out.as_mut_ptr()),
            roll: SyncPtr(buf.roll.as_mut_ptr()),
            touching: SyncPtr(buf.touching.as_mut_ptr()),
            wall_shear: SyncPtr(p.wall_shear.as_mut_ptr()),
            force: SyncPtr(p.force.as_mut_ptr()),
            torque: SyncPtr(p.torque.as_mut_ptr()),
        }
    }
}

/// The contacts of particle i's pairs (those it is the lower index of) into the pair buffer,
/// advancing their histories by `dt_shear`.
///
/// # Safety
/// `r` points at live arrays of the right lengths; no other thread writes particle i's pairs,
/// or the state of i and of its partners, during the call.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub(crate) unsafe fn pair_row(
    i: usize,
    r: Raw,
    radius: &[f64],
    mass: &[f64],
    start: &[u32],
    nbr: &[u32],
    laws: &Laws,
    component: &[u8],
    dt_shear: f64,
) {
    let xi = *r.x.get().add(i);
    let vi = *r.v.get().add(i);
    let wi = *r.omega.get().add(i);
    let ri = radius[i];
    let mi = mass[i];
    let ci = laws.of(component, i);
    let (s, e) = (start[i] as usize, start[i + 1] as usize);
    // Screen the pairs first, without a branch on the outcome (in a dense bed about half the
    // neighbours touch, a coin toss for the branch predictor), then compute the touching ones.
    let mut touching = [0u32; SCREEN];
    let mut b0 = s;
    while b0 < e {
        let b1 = (b0 + SCREEN).min(e);
        let mut nt = 0;
        for k in b0..b1 {
            let j = nbr[k] as usize;
            let rsum = ri + radius[j];
            let touch = (xi - *r.x.get().add(j)).norm_squared() < rsum * rsum;
            touching[nt] = k as u32;
            nt += touch as usize;
            *r.touching.get().add(k) = touch as u8;
            let sh = &mut *r.shear.get().add(k);
            // Contact over (or never begun): LIGGGHTS forgets the history.
            let nonzero = sh.x != 0.0 || sh.y != 0.0 || sh.z != 0.0;
            if !touch & nonzero {
                *sh = Vec3::zeros();
            }
        }
        for &k in &touching[..nt] {
            let law = laws.pair(ci, component, nbr[k as usize] as usize);
            pair_contact(
                k as usize,
                r,
                &xi,
                &vi,
                &wi,
                ri,
                mi,
                radius,
                mass,
                nbr,
                law,
                laws.pair_rolling,
                dt_shear,
            );
        }
        b0 = b1;
    }
}

/// Pair `k` (touching) of a particle at `xi` with velocity `vi`, spin `wi`, radius `ri` and
/// mass `mi` into the pair buffer, advancing its history by `dt_shear`.
///
/// # Safety
/// As [`pair_row`].
#[inline(always)]
#[allow(clippy::too_many_arguments)]
unsafe fn pair_contact(
    k: usize,
    r: Raw,
    xi: &Vec3,
    vi: &Vec3,
    wi: &Vec3,
    ri: f64,
    mi: f64,
    radius: &[f64],
    mass: &[f64],
    nbr: &[u32],
    law: &ContactLaw,
    rolling: bool,
    dt_shear: f64,
) {
    let j = nbr[k] as usize;
    let sh = &mut *r.shear.get().add(k);
    let d = xi - *r.x.get().add(j);
    let rj = radius[j];
    let rsum = ri + rj;
    let dist2 = d.norm_squared();
    let dist = dist2.sqrt();
    let (r_eff, m_eff) = pair_effective(ri, rj, mi, mass[j]);
    let wj = *r.omega.get().add(j);
    let other = Other {
        en: d / dist,
        dn: rsum - dist,
        v: *r.v.get().add(j),
        r_omega: wj * rj,
        omega: wj,
        r_eff,
        m_eff,
    };
    let (force, cross, rl) = hertz_core(law, vi, wi, ri, &other, sh, dt_shear);
    *r.out.get().add(k) = PairOut { force, cross };
    if rolling {
        *r.roll.get().add(k) = rl;
    }
}

/// [`pair_row`] for a frozen particle i (sleep.rs): its pairs with other frozen particles are
/// skipped (their buffer entries, histories and touching flags hold their values at rest, the
/// very numbers a computation would give), the others computed as [`pair_row`] does.
///
/// # Safety
/// As [`pair_row`].
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub(crate) unsafe fn pair_row_frozen(
    i: usize,
    r: Raw,
    radius: &[f64],
    mass: &[f64],
    start: &[u32],
    nbr: &[u32],
    laws: &Laws,
    component: &[u8],
    dt_shear: f64,
    sleep: &[u8],
) {
    let xi = *r.x.get().add(i);
    let vi = *r.v.get().add(i);
    let wi = *r.omega.get().add(i);
    let (ri, mi) = (radius[i], mass[i]);
    let ci = laws.of(component, i);
    for k in start[i] as usize..start[i + 1] as usize {
        let j = nbr[k] as usize;
        if sleep[j] == FROZEN {
            continue;
        }
        let rsum = ri + radius[j];
        let touch = (xi - *r.x.get().add(j)).norm_squared() < rsum * rsum;
        *r.touching.get().add(k) = touch as u8;
        if touch {
            let law = laws.pair(ci, component, j);
            pair_contact(
                k,
                r,
                &xi,
                &vi,
                &wi,
                ri,
                mi,
                radius,
                mass,
                nbr,
                law,
                laws.pair_rolling,
                dt_shear,
            );
        } else {
            *r.shear.get().add(k) = Vec3::zeros();
        }
    }
}

/// The particle-particle contacts, each pair once, into `buf`; advances the histories by
/// `dt_shear` (a pass of its own: the timed, split form of a step).
pub(crate) fn pair_pass(
    p: &mut Particles,
    nl: &mut NeighbourList,
    buf: &mut PairBuffer,
    laws: &Laws,
    dt_shear: f64,
    parallel: bool,
    rows: Rows,
) {
    let n = p.len();
    debug_assert_eq!(nl.start.len(), n + 1);
    debug_assert_eq!(buf.out.len(), nl.j.len());
    let r = Raw::new(p, nl, buf);
    let (radius, mass, start, nbr) = (&p.radius, &p.mass, &nl.start, &nl.j);
    let (sleep, comp) = (&p.sleep, &p.component);
    // SAFETY: row i writes only pair entries of i and reads the state (written by no one).
    let row = |i: usize| unsafe { pair_row(i, r, radius, mass, start, nbr, laws, comp, dt_shear) };
    let listed = |i: &u32| {
        let i = *i as usize;
        if sleep[i] == FROZEN {
            unsafe { pair_row_frozen(i, r, radius, mass, start, nbr, laws, comp, dt_shear, sleep) }
        } else {
            row(i)
        }
    };
    // A frozen row skips its pairs with frozen partners in either form (a row of every
    // particle with none frozen is `row`).
    let any = |i: usize| listed(&(i as u32));
    match rows {
        Rows::All if parallel => (0..n).into_par_iter().with_min_len(MIN_LEN).for_each(any),
        Rows::All => (0..n).for_each(any),
        Rows::Listed(l) if parallel => l.par_iter().with_min_len(MIN_LEN).for_each(listed),
        Rows::Listed(l) => l.iter().for_each(listed),
    }
}

/// The contact force and torque on particle i: its pairs in gather order, then its walls in
/// wall order (advancing the wall histories by `dt_shear`), and its touching contacts.
///
/// # Safety
/// `r` points at live arrays; every pair of i is computed and no thread writes it, and no
/// other thread touches particle i's wall histories.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub(crate) unsafe fn particle_forces(
    i: usize,
    xi: &Vec3,
    vi: &Vec3,
    wi: &Vec3,
    ri: f64,
    mi: f64,
    nl: &NeighbourList,
    r: Raw,
    pair_rolling: bool,
    walls: &Walls,
    wall_law: &ContactLaw,
    dt_shear: f64,
) -> (Vec3, Vec3, u32) {
    let mut f = Vec3::zeros();
    let mut t = Vec3::zeros();
    let mut touching = 0;
    let (s, e) = (nl.gather_start[i] as usize, nl.gather_start[i + 1] as usize);
    // Pick the touching entries first without a branch on each (about half touch in a
    // dense bed), then add them in order.
    let mut hits = [0u32; SCREEN];
    for chunk in nl.gather[s..e].chunks(SCREEN) {
        let mut nh = 0;
        for &g in chunk {
            hits[nh] = g;
            nh += *r.touching.get().add((g & !SECOND) as usize) as usize;
        }
        touching += nh as u32;
        for &g in &hits[..nh] {
            let k = (g & !SECOND) as usize;
            // +1 for the lower index, -1 for the upper: the upper index's side is the exact
            // mirror image (x * -1 = -x, and a + (-b) = a - b, exactly).
            let sign = f64::from_bits(1.0f64.to_bits() | (((g & SECOND) as u64) << 32));
            let o = &*r.out.get().add(k);
            f += o.force * sign;
            let mut dt = -o.cross * ri;
            if pair_rolling {
                dt -= *r.roll.get().add(k) * sign;
            }
            t += dt;
        }
    }
    let mask = nl.wall_mask[i];
    if mask != 0 {
        let planes = &walls.planes;
        let nw = planes.len();
        let mut overlap = [0.0; MAX_WALLS];
        for (w, plane) in planes.iter().enumerate() {
            if mask & (1 << w) != 0 {
                overlap[w] = ri - plane.distance(xi);
            }
        }
        for (w, plane) in planes.iter().enumerate() {
            if mask & (1 << w) == 0 {
                continue;
            }
            // Wall entries i*nw..(i+1)*nw belong to particle i alone.
            let sh = &mut *r.wall_shear.get().add(i * nw + w);
            let ov = overlap[w];
            if ov <= 0.0 {
                *sh = Vec3::zeros();
                continue;
            }
            if walls.shadowed(w, mask, &overlap) {
                *sh = Vec3::zeros();
                continue;
            }
            let other = Other::wall(plane.normal, ov, ri, mi);
            let core = hertz_core(wall_law, vi, wi, ri, &other, sh, dt_shear);
            let (df, dt) = force_and_torque(wall_law, ri, core);
            f += df;
            t += dt;
            touching += 1;
        }
    }
    (f, t, touching)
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
