//! Sleeping particles (DESIGN.md section 7): a particle that rests in a static pack stops being
//! integrated, and a contact between two such particles stops being recomputed. Recomputing it
//! would give the same force every sub-step; skipping it is the lever on a sealed fracture,
//! where nearly every particle-step is spent on particles at rest.
//!
//! The rules, per particle (after rapier's and Box2D's sleeping, with Lethe's lesson that a
//! pack must wake from its boundary and from the fluid):
//! - **Calm** at the end of a coupling step (an `advance`): speed, and spin times radius, under
//!   `sleep_speed`; at least one contact; the net force (contacts, fluid, gravity) under
//!   `wake_tolerance` times its own contact-force scale (the sum of its contacts' force
//!   magnitudes: in a 3 MPa seal the contact forces are about 1e6 m g, so m g is no scale);
//!   and no contact, pair or wall, above 0.9 of its Coulomb limit (a seal at f = 0.2 fails by
//!   sliding: a contact near the limit stays live). With `sleep_near_limit = "margin"` such a
//!   particle may sleep, and its two wake tolerances narrow to its margin, what is left of
//!   its closest contact's limit (1 - |F_t| / (mu |F_n|), at least 1 %): a contact at 0.97 of
//!   its limit wakes when its load moves by 3 %, before it could slide, so a pack near failure
//!   wakes as the load that fails it arrives. That rule exists because the Coulomb rule keeps
//!   a third of the paper's static seal awake (a pack compacted by sliding keeps its slid
//!   springs at the limit), which leaves nearly every sleeper an awake neighbour.
//! - **Falling asleep:** calm for `sleep_time` in a row, with every touching partner still
//!   (under `sleep_speed`) or asleep. A still partner with a contact near its Coulomb limit
//!   stays awake itself, and the contact between them stays computed every sub-step, so a
//!   slip there wakes the sleeper by its force; requiring the partners to be calm in every
//!   rule would keep the neighbours of every such contact awake (in the paper's forming seal
//!   40 % of the particles with three contacts or more have one above 0.9 of its limit). Its velocity and spin are set to zero (state [`DROWSY`]); the next sub-step
//!   evaluates its pairs at rest and records its contact force, contact-force scale and
//!   touching contacts ([`FROZEN`]). From then on a pair of two frozen particles is skipped:
//!   its force, history and touching flag keep the values of that evaluation, which is what
//!   recomputing it would give (at rest the relative velocity is zero, so nothing changes; the
//!   frozen particle's walls are evaluated without advancing their history for the same
//!   reason).
//! - **Waking**, always against the values at sleep time, never step to step (a slow drift
//!   would pass a step-to-step test):
//!   - every sub-step, a frozen particle with an awake partner in its list (an *active* row)
//!     is evaluated and wakes when its contact force moved by more than `wake_tolerance` times
//!     its contact-force scale, or when it touches more bodies than at sleep;
//!   - every coupling step ([`Sleep::wake_on_fluid`]), when the fluid's force on it (at rest:
//!     K u + F) moved from its value at sleep by more than `wake_fluid_tolerance` times that
//!     value, with a floor of `wake_fluid_tolerance` times the mean fluid force on a particle
//!     (a stagnant particle's own value is no scale);
//!   - at a neighbour build, when its pair set changed (a pair gained or lost: an insertion, a
//!     removal, a particle passing by); on a change of gravity, all wake.
//!
//!   A woken particle moves; its partners wake when their forces move. So waking spreads one
//!   contact ring a sub-step, as the disturbance itself does, and stops where it fades.
//! - **Determinism:** every decision reads the state at the start of a sub-step (or of the
//!   check) and is applied in a serial pass between sub-steps, in index order; a particle's
//!   own pass writes only its own signal. So a run stays bitwise the same on any thread
//!   count, and a checkpoint (the states and values at sleep live in the particle arrays)
//!   resumes byte-identically.
//! - **Cost:** while some particles sleep, the sweep runs over the active rows only (a frozen
//!   particle all of whose list partners are frozen computes nothing), and the parallel
//!   threshold counts those rows.

mod fall_asleep;
mod rows;
#[cfg(test)]
mod tests;
mod trace;
mod wake;

use super::contact::{hertz_contact, Laws, Other, PairBuffer, Walls};
use super::neighbours::{NeighbourList, SECOND};
use super::state::{Particles, AWAKE};
use crate::physics::contact::pair_effective;
use crate::Vec3;
use trace::Trace;

/// The thresholds of sleeping (the case keys `particles.sleep_*` and `particles.wake_*`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SleepSettings {
    /// Speed (and spin times radius) under which a particle is calm, m/s.
    pub speed: f64,
    /// Time a particle must stay calm before it sleeps, s.
    pub time: f64,
    /// Contact-force change that wakes, and net force a calm particle may carry, as a fraction
    /// of its contact-force scale.
    pub wake_tolerance: f64,
    /// Fluid-force change that wakes, as a fraction of the fluid force at sleep.
    pub wake_fluid_tolerance: f64,
    /// A calm particle with a contact above [`COULOMB_FRACTION`] of its Coulomb limit sleeps,
    /// its wake tolerances narrowed to its [`coulomb_margin`] at sleep (`particles.sleep_near_limit =
    /// "margin"`); false: it stays awake.
    pub near_limit_sleeps: bool,
}

impl SleepSettings {
    /// The contact-force and fluid-force wake tolerances of a sleeper whose contacts leave
    /// `margin` to their Coulomb limit: the settings' own, or where the margin is narrower
    /// (near-limit sleepers only) the margin, at least [`MARGIN_FLOOR`].
    pub fn tolerances(&self, margin: f64) -> (f64, f64) {
        let (c, f) = (self.wake_tolerance, self.wake_fluid_tolerance);
        if !self.near_limit_sleeps {
            return (c, f);
        }
        let m = margin.max(MARGIN_FLOOR);
        (c.min(m), f.min(m))
    }
}

/// Contacts whose tangential force exceeds this fraction of their Coulomb limit keep the
/// particle awake (unless near-limit particles sleep).
pub const COULOMB_FRACTION: f64 = 0.9;

/// The narrowest wake tolerance of a near-limit sleeper: a contact at its limit wakes at a 1 %
/// change of its load. Above the fluid force's rest-to-rest noise on a sleeper in the paper's
/// static seal (99th percentile 0.26-0.62 %, studies/sleeping/README.md), so noise alone does
/// not wake it; a load rising by more wakes it before its contacts could have slid far.
pub const MARGIN_FLOOR: f64 = 0.01;

/// What is left of a contact's Coulomb limit `limit` (mu |F_n|) with `ft` on its tangential
/// spring, counting the particle's unbalanced force `net` as load the contact may have to
/// take (a calm particle is balanced only to the wake tolerance, 5 % of its contact forces,
/// which is a quarter of an f = 0.2 contact's limit): 1 - (|F_t| + |net|) / limit, in [0, 1]
/// (1 without friction and load).
pub(crate) fn coulomb_margin(ft: f64, net: f64, limit: f64) -> f64 {
    let load = ft + net;
    if limit > 0.0 {
        (1.0 - load / limit).clamp(0.0, 1.0)
    } else if load > 0.0 {
        0.0
    } else {
        1.0
    }
}

/// An asleep particle's pass signals that it wakes.
pub(crate) const WAKE: u8 = 1;

/// How much of a run slept: sub-steps of every particle, of asleep ones, and rows the sweep
/// left out (frozen particles whose partners were all frozen).
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SleepCounts {
    pub particle_steps: u64,
    pub asleep_steps: u64,
    pub skipped_rows: u64,
    /// Particles put to sleep, and woken, since this process started or resumed the run (for
    /// tests and tuning: not in a checkpoint, not an output).
    #[serde(skip)]
    pub sleeps: u64,
    #[serde(skip)]
    pub wakes: u64,
}

/// The native DEM's sleep bookkeeping.
#[derive(Debug, Clone)]
pub(crate) struct Sleep {
    pub settings: SleepSettings,
    /// Particles not awake.
    pub asleep: usize,
    /// The rows to compute while some sleep (current while `active_current`).
    pub active: Vec<u32>,
    pub active_current: bool,
    /// Per particle, what its last pass signalled ([`WAKE`] or 0).
    pub signal: Vec<u8>,
    /// Whether the passes run over the active rows (`active`) or over every row.
    pub listed: bool,
    pub counts: SleepCounts,
    /// Scratch: per particle 1 where still (or asleep) at the end of a coupling step.
    calm: Vec<u8>,
    /// Why particles in contact stayed awake, where `FRACSEAL_SLEEP_TRACE` is set.
    trace: Option<Trace>,
}

/// What the sleep rules read of the contacts: the list, the pair buffer, the laws, the walls.
#[derive(Clone, Copy)]
pub(crate) struct Contacts<'a> {
    pub nl: &'a NeighbourList,
    pub buf: &'a PairBuffer,
    pub laws: &'a Laws,
    pub walls: &'a Walls,
}

/// Every touching contact of particle i as `(force on i, |F_t|, |F_n|, friction coefficient)`,
/// the force as the last pass computed it (pairs from the pair buffer, walls evaluated at
/// their current history without advancing it), the two magnitudes as the contact would hold
/// them at rest: the tangential spring k_t |shear| and the normal spring k_n dn, the forces a
/// frozen contact keeps (the damping terms vanish at rest).
pub(crate) fn contacts_of(
    i: usize,
    p: &Particles,
    c: &Contacts,
    mut each: impl FnMut(Vec3, f64, f64, f64),
) {
    let Contacts {
        nl,
        buf,
        laws,
        walls,
    } = *c;
    let (xi, ri, mi) = (p.x[i], p.radius[i], p.mass[i]);
    let ci = laws.of(&p.component, i);
    let wall_law = laws.wall(ci);
    let (s, e) = (nl.gather_start[i] as usize, nl.gather_start[i + 1] as usize);
    for &g in &nl.gather[s..e] {
        let k = (g & !SECOND) as usize;
        if buf.touching[k] == 0 {
            continue;
        }
        let o = &buf.out[k];
        let force = if g & SECOND != 0 { -o.force } else { o.force };
        let j = partner(nl, g);
        let dn = ri + p.radius[j] - (xi - p.x[j]).norm();
        let (r_eff, m_eff) = pair_effective(ri, p.radius[j], mi, p.mass[j]);
        let pair_law = laws.pair(ci, &p.component, j);
        let c = pair_law.coefficients(dn.max(0.0), r_eff, m_eff);
        each(force, c.kt * nl.shear[k].norm(), c.kn * dn, pair_law.mu);
    }
    let nw = walls.planes.len();
    for (w, plane, dn) in walls.touching(&xi, ri, nl.wall_mask[i]) {
        let other = Other::wall(plane.normal, dn, ri, mi);
        let mut shear = p.wall_shear[i * nw + w];
        let c = hertz_contact(wall_law, &p.v[i], &p.omega[i], ri, &other, &mut shear, 0.0);
        let kt = c.coefficients.kt;
        each(
            c.force,
            kt * shear.norm(),
            c.coefficients.kn * dn,
            wall_law.mu,
        );
    }
}

impl Sleep {
    pub fn new(settings: SleepSettings) -> Sleep {
        Sleep {
            settings,
            asleep: 0,
            active: Vec::new(),
            active_current: false,
            signal: Vec::new(),
            listed: false,
            counts: SleepCounts::default(),
            calm: Vec::new(),
            trace: std::env::var_os("FRACSEAL_SLEEP_TRACE").map(|_| Trace::default()),
        }
    }

    /// Recount the asleep particles (after a removal or a resume) and mark the rows stale.
    pub fn recount(&mut self, p: &Particles) {
        self.asleep = p.sleep.iter().filter(|&&s| s != AWAKE).count();
        self.active_current = false;
    }
}

/// The other particle of particle i's gather entry `g`.
fn partner(nl: &NeighbourList, g: u32) -> usize {
    let k = (g & !SECOND) as usize;
    if g & SECOND == 0 {
        return nl.j[k] as usize;
    }
    // i is the pair's upper index: its lower index is the row holding k (rows are sorted).
    nl.start.partition_point(|&s| s as usize <= k) - 1
}
