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
//!   sliding: a contact near the limit stays live).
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

use super::contact::{hertz_contact, ContactLaw, Other, PairBuffer, Walls};
use super::neighbours::{NeighbourList, SECOND};
use super::state::{Particles, AWAKE, DROWSY, FROZEN};
use crate::physics::contact::pair_effective;
use crate::Vec3;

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
}

/// Contacts whose tangential force exceeds this fraction of their Coulomb limit keep the
/// particle awake.
pub const COULOMB_FRACTION: f64 = 0.9;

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

/// Counts of the rules that kept particles in contact awake, over the checks since the last
/// print: a tuning aid (`FRACSEAL_SLEEP_TRACE=1` prints them to stderr every 100 coupling
/// steps), not an output.
#[derive(Debug, Clone, Default)]
struct Trace {
    checks: u64,
    in_contact: u64,
    too_fast: u64,
    unbalanced: u64,
    near_coulomb: u64,
    calm: u64,
    held: u64,
    partners_restless: u64,
    speeds: Vec<f64>,
    /// Asleep particles' fluid force against its value at sleep, |F - F_sleep| / |F_sleep|.
    fluid_changes: Vec<f64>,
    fluid_wakes: u64,
}

/// What the sleep rules read of the contacts: the list, the pair buffer, the laws, the walls.
#[derive(Clone, Copy)]
pub(crate) struct Contacts<'a> {
    pub nl: &'a NeighbourList,
    pub buf: &'a PairBuffer,
    pub pair_law: &'a ContactLaw,
    pub walls: &'a Walls,
    pub wall_law: &'a ContactLaw,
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
        pair_law,
        walls,
        wall_law,
    } = *c;
    let (xi, ri, mi) = (p.x[i], p.radius[i], p.mass[i]);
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
        let c = pair_law.coefficients(dn.max(0.0), r_eff, m_eff);
        each(force, c.kt * nl.shear[k].norm(), c.kn * dn, pair_law.mu);
    }
    let nw = walls.planes.len();
    for (w, plane, dn) in walls.touching(&xi, ri, nl.wall_mask[i]) {
        let other = Other {
            en: plane.normal,
            dn,
            v: Vec3::zeros(),
            r_omega: Vec3::zeros(),
            omega: Vec3::zeros(),
            r_eff: ri,
            m_eff: mi,
        };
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

    fn wake(&mut self, p: &mut Particles, i: usize) {
        if p.sleep[i] != AWAKE {
            p.sleep[i] = AWAKE;
            p.calm_s[i] = 0.0;
            self.asleep -= 1;
            self.counts.wakes += 1;
            self.active_current = false;
        }
    }

    /// Wake every particle (gravity changed).
    pub fn wake_all(&mut self, p: &mut Particles) {
        for i in 0..p.len() {
            self.wake(p, i);
        }
    }

    /// Before a pass while some sleep: the rows it runs over. Over the active rows once more
    /// than half the particles sleep; below that, over every row (a frozen particle's row
    /// still skips its pairs with frozen partners, and its pass finds its force unchanged:
    /// the same results), which spares rebuilding the list at every sleep and wake while
    /// few are asleep and many change (measured on the paper's seal at 3.65 volumes: 4 %
    /// asleep, 80 sleeps and wakes a coupling step).
    pub fn prepare(&mut self, p: &Particles, nl: &NeighbourList) -> Option<&[u32]> {
        self.listed = 2 * self.asleep > p.len();
        if self.listed {
            self.refresh_active(p, nl);
            return Some(&self.active);
        }
        if self.signal.len() != p.len() {
            self.signal.clear();
            self.signal.resize(p.len(), 0);
        }
        None
    }

    /// The rows a sub-step computes: every particle not frozen, and every frozen one with a
    /// list partner that is not (its pairs with that partner change, and its force must be
    /// checked). Recomputed only when the sleep states or the list changed.
    pub fn refresh_active(&mut self, p: &Particles, nl: &NeighbourList) {
        if self.active_current {
            return;
        }
        let n = p.len();
        self.calm.clear();
        self.calm.resize(n, 0);
        let mark = &mut self.calm;
        for i in 0..n {
            let live_i = p.sleep[i] != FROZEN;
            mark[i] |= live_i as u8;
            for &j in &nl.j[nl.start[i] as usize..nl.start[i + 1] as usize] {
                let j = j as usize;
                if live_i || p.sleep[j] != FROZEN {
                    mark[i] = 1;
                    mark[j] = 1;
                }
            }
        }
        self.active.clear();
        self.active
            .extend((0..n as u32).filter(|&i| mark[i as usize] != 0));
        self.signal.clear();
        self.signal.resize(n, 0);
        self.active_current = true;
    }

    /// Between sub-steps: drowsy particles (just evaluated at rest) record their values at
    /// sleep and freeze; frozen ones that signalled wake. Counts the sub-step.
    pub fn after_pass(&mut self, p: &mut Particles, c: &Contacts, counted: bool) {
        let n = p.len() as u64;
        if counted {
            self.counts.particle_steps += n;
            self.counts.asleep_steps += self.asleep as u64;
        }
        if self.asleep == 0 {
            return;
        }
        if counted && self.listed {
            self.counts.skipped_rows += n - self.active.len() as u64;
        }
        let mut changed = false;
        let rows = if self.listed {
            self.active.len()
        } else {
            p.len()
        };
        for a in 0..rows {
            let i = if self.listed {
                self.active[a] as usize
            } else {
                a
            };
            match p.sleep[i] {
                DROWSY => {
                    let (mut scale, mut touching) = (0.0, 0u32);
                    contacts_of(i, p, c, |f, _, _, _| {
                        scale += f.norm();
                        touching += 1;
                    });
                    p.sleep_force[i] = p.force[i];
                    p.sleep_scale[i] = scale;
                    p.sleep_contacts[i] = touching;
                    p.sleep[i] = FROZEN;
                    changed = true;
                }
                FROZEN if self.signal[i] == WAKE => {
                    self.signal[i] = 0;
                    self.wake(p, i);
                }
                _ => {}
            }
        }
        if changed {
            self.active_current = false;
        }
    }

    /// At the end of a coupling step of `elapsed` seconds: book each awake particle's calm
    /// time, and put to sleep those calm for the hold time whose touching partners are all
    /// still or asleep (module docs).
    pub fn fall_asleep(&mut self, p: &mut Particles, c: &Contacts, gravity: Vec3, elapsed: f64) {
        let (nl, buf) = (c.nl, c.buf);
        let s = self.settings;
        let n = p.len();
        let mut calm = std::mem::take(&mut self.calm);
        calm.clear();
        calm.resize(n, 0);
        for i in 0..n {
            if p.sleep[i] != AWAKE {
                calm[i] = 1;
                continue;
            }
            let still = p.v[i].norm() < s.speed && p.omega[i].norm() * p.radius[i] < s.speed;
            let mut ok = still;
            if still || self.trace.is_some() {
                let (mut scale, mut touching, mut sliding) = (0.0, 0u32, false);
                contacts_of(i, p, c, |f, ft, fn_, mu| {
                    scale += f.norm();
                    touching += 1;
                    sliding |= ft > COULOMB_FRACTION * mu * fn_;
                });
                let fluid = p.drag_k[i] * (p.fluid_u[i] - p.v[i]) + p.f_ext[i];
                let net = p.force[i] + fluid + gravity * p.mass[i];
                let balanced = net.norm() < s.wake_tolerance * scale;
                ok = still && touching > 0 && !sliding && balanced;
                if let Some(t) = &mut self.trace {
                    t.checks += 1;
                    if touching >= 3 {
                        t.in_contact += 1;
                        t.too_fast += !still as u64;
                        t.unbalanced += !balanced as u64;
                        t.near_coulomb += sliding as u64;
                        t.calm += ok as u64;
                        if t.speeds.len() < 1_000_000 {
                            t.speeds.push(p.v[i].norm());
                        }
                    }
                }
            }
            // What a partner needs of it: to be still (its own contacts may be live).
            calm[i] = still as u8;
            p.calm_s[i] = if ok { p.calm_s[i] + elapsed } else { 0.0 };
            if let Some(t) = &mut self.trace {
                t.held += (ok && p.calm_s[i] >= s.time) as u64;
            }
        }
        for i in 0..n {
            if p.sleep[i] != AWAKE || p.calm_s[i] < s.time {
                continue;
            }
            let (a, b) = (nl.gather_start[i] as usize, nl.gather_start[i + 1] as usize);
            let partners_calm = nl.gather[a..b].iter().all(|&g| {
                let k = (g & !SECOND) as usize;
                buf.touching[k] == 0 || calm[partner(nl, g)] != 0
            });
            if !partners_calm {
                if let Some(t) = &mut self.trace {
                    t.partners_restless += 1;
                }
                continue;
            }
            p.v[i] = Vec3::zeros();
            p.omega[i] = Vec3::zeros();
            p.sleep[i] = DROWSY;
            p.sleep_fluid[i] = p.drag_k[i] * p.fluid_u[i] + p.f_ext[i];
            self.asleep += 1;
            self.counts.sleeps += 1;
            self.active_current = false;
        }
        self.calm = calm;
        if let Some(t) = &mut self.trace {
            TRACE_CALLS.with(|calls| {
                let k = calls.get() + 1;
                calls.set(k);
                if k % 100 == 0 {
                    t.speeds.sort_by(f64::total_cmp);
                    t.fluid_changes.sort_by(f64::total_cmp);
                    let q = |f: f64| t.speeds.get((f * t.speeds.len() as f64) as usize).copied();
                    let fq = |f: f64| {
                        let v = &t.fluid_changes;
                        v.get((f * v.len() as f64) as usize).copied().unwrap_or(f64::NAN)
                    };
                    eprintln!(
                        "sleep trace: fluid force of the asleep against its value at sleep, relative: median {:.3e}, 90 % {:.3e}, 99 % {:.3e}, 99.9 % {:.3e} over {} checks; {} fluid wakes; {} sleeps and {} wakes in all",
                        fq(0.5), fq(0.9), fq(0.99), fq(0.999), t.fluid_changes.len(), t.fluid_wakes, self.counts.sleeps, self.counts.wakes
                    );
                    eprintln!(
                        "sleep trace: {} asleep; of {} checks of particles with 3+ contacts: too fast {}, unbalanced {}, near Coulomb {}, calm {}; held {}, partners restless {}; speed quartiles {:?} {:?} {:?}",
                        self.asleep, t.in_contact, t.too_fast, t.unbalanced, t.near_coulomb, t.calm, t.held, t.partners_restless, q(0.25), q(0.5), q(0.75)
                    );
                    // What the sweep would run over now: the active rows (a frozen particle
                    // with an awake list partner stays a row), and the frozen ones whose
                    // every touching contact is with a frozen partner or a wall.
                    let n = p.len();
                    let mut active = vec![false; n];
                    for i in 0..n {
                        let live_i = p.sleep[i] != FROZEN;
                        active[i] |= live_i;
                        for &j in &c.nl.j[c.nl.start[i] as usize..c.nl.start[i + 1] as usize] {
                            if live_i || p.sleep[j as usize] != FROZEN {
                                active[i] = true;
                                active[j as usize] = true;
                            }
                        }
                    }
                    let rows = active.iter().filter(|&&a| a).count();
                    eprintln!(
                        "sleep trace: active rows {rows} of {n} ({:.1} %), {} frozen of them; listed {}",
                        100.0 * rows as f64 / n.max(1) as f64,
                        (0..n).filter(|&i| active[i] && p.sleep[i] == FROZEN).count(),
                        self.listed
                    );
                    *t = Trace::default();
                }
            });
        }
    }

    /// After the coupling forces were set: wake the asleep particles whose fluid force at rest
    /// moved from its value at sleep (module docs).
    pub fn wake_on_fluid(&mut self, p: &mut Particles) {
        if self.asleep == 0 {
            return;
        }
        let n = p.len();
        let fluid_at = |p: &Particles, i: usize| p.drag_k[i] * (p.fluid_u[i] - p.v[i]) + p.f_ext[i];
        let mean = (0..n).map(|i| fluid_at(p, i).norm()).sum::<f64>() / n.max(1) as f64;
        let tol = self.settings.wake_fluid_tolerance;
        for i in 0..n {
            if p.sleep[i] == AWAKE {
                continue;
            }
            let now = fluid_at(p, i);
            let then = p.sleep_fluid[i];
            let wake = (now - then).norm() > tol * then.norm().max(mean);
            if let Some(t) = &mut self.trace {
                if t.fluid_changes.len() < 1_000_000 {
                    t.fluid_changes
                        .push((now - then).norm() / then.norm().max(1e-300));
                }
                t.fluid_wakes += wake as u64;
            }
            if wake {
                self.wake(p, i);
            }
        }
    }

    /// After a neighbour build: wake the asleep particles whose pair set changed, and mark
    /// the rows stale (the build re-sorted the particles).
    pub fn wake_on_build(&mut self, p: &mut Particles, nl: &NeighbourList) {
        if self.asleep > 0 {
            for i in 0..p.len() {
                if nl.changed[i] != 0 {
                    self.wake(p, i);
                }
            }
        }
        self.active_current = false;
    }
}

thread_local! {
    static TRACE_CALLS: std::cell::Cell<u64> = const { std::cell::Cell::new(0) };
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

#[cfg(test)]
mod tests {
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
        let mut dem = pile(Some(sleeping()), mu, 150, open_x);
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
            &dem.pair_law,
            0.0,
            false,
            super::super::contact::Rows::All,
        );
        let mut checked = 0;
        for i in 0..dem.p.len() {
            for k in dem.nl.start[i] as usize..dem.nl.start[i + 1] as usize {
                let j = dem.nl.j[k] as usize;
                if dem.p.sleep[i] == FROZEN && dem.p.sleep[j] == FROZEN && dem.buf.touching[k] == 1
                {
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
        let mut s = NativeDemSettings::new(material());
        (s.friction, s.wall_friction) = (0.2, 0.2);
        s.gravity = Vec3::new(0.0, 0.0, -9.81);
        s.skin = 0.2 * R;
        s.walls = vec![Plane::new(Vec3::zeros(), Vec3::z(), "bottom")];
        s.lock_rotation = true;
        s.sleep = sleep.then(sleeping);
        let mut dem = NativeDem::new(s).unwrap();
        let ps: Vec<NewParticle> = (0..25)
            .map(|k| NewParticle {
                id: k as u64,
                position: Vec3::new((k % 5) as f64 * 2.0 * R, (k / 5) as f64 * 2.0 * R, R),
                velocity: Vec3::zeros(),
                radius: R,
            })
            .collect();
        dem.insert(&ps).unwrap();
        for _ in 0..50 {
            dem.advance(DT, SUB).unwrap();
        }
        if sleep {
            assert_eq!(asleep(&dem), 25, "the raft did not fall asleep");
        }
        let mut lambda = 0.0;
        let mut slept_under_load = 0;
        loop {
            lambda += 0.005;
            push(&mut dem, lambda);
            dem.advance(DT, SUB).unwrap();
            slept_under_load = slept_under_load.max(asleep(&dem));
            let st = dem.state();
            let mean: Vec3 = st.velocity.iter().sum::<Vec3>() / st.len() as f64;
            if mean.x > 1e-3 {
                assert!(!sleep || slept_under_load == 25, "never asleep under load");
                return lambda;
            }
            assert!(lambda < 1.0, "never slid");
        }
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
        let run = |threads: usize| {
            let mut dem = settled(0.5, false);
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
}
