//! The contact energy ledger: the energy balance of the DEM step study.
//!
//! Where the energy of the particles goes, summed over the sub-steps since the ledger was
//! switched on ([`super::NativeDem::set_energy_ledger`]). Every term is the **work** of a force
//! booked at the half kicks, h F . (v + v') / 2 (and h T . (w + w') / 2 for a torque), with the
//! force the kick applied:
//!
//! - the contact forces and torques (pairs and walls), split by the ledger into their parts:
//!   the elastic part (Hertz k_n dn along the normal and the tangential spring -k_t shear of a
//!   sticking contact), the normal damping -gamma_n vn, the tangential damping -gamma_t vtr of
//!   a sticking contact, and the Coulomb force of a sliding one; the dissipation of each
//!   dissipative part is minus its work;
//! - the coupling forces (the implicit drag K (u - v') and the explicit force) and gravity.
//!
//! All the work together is the change of kinetic energy (translation and rotation) exactly,
//! in real arithmetic: m (v' - v) / h is the total force of the kick (integrate.rs), so
//! 1/2 m (v'^2 - v^2) = h F . (v + v') / 2. [`EnergyLedger::kinetic_residual_j`] checks the
//! bookkeeping, [`EnergyLedger::unbooked_j`] that the parts add up to the kernel's force.
//!
//! The **elastic energy** stored in the contacts is Hertz 2/5 k_n dn^2 (k_n ~ sqrt(dn), so
//! k_n dn is its derivative) plus the spring's 1/2 k_t |shear|^2. The work of the elastic part
//! is what the store gives up: W_el = -dE_el for contacts integrated exactly.
//! [`EnergyLedger::contact_residual_j`] = W_el + dE_el is the energy the time integration
//! creates (> 0) or loses (< 0) in the contacts: it falls with the step (second order for
//! Verlet). The tangential spring is Mindlin's incremental one (as LIGGGHTS): k_t follows the
//! overlap and the history is turned into each new tangent plane, so 1/2 k_t |shear|^2 is not
//! an exact potential, and a bed whose contacts roll and change adds a part to the residual
//! that no step removes. The rolling friction (off in the paper's cases) is booked with no
//! part: it appears in `unbooked_j`.
//!
//! The ledger evaluates every contact a second time, before the kernel does, from the same
//! state with its own copy of the history (the kernel's results are not touched, bit for bit).
//! It watches the solver's one step loop (step.rs), which runs each step as separate passes
//! for it, the half kicks one by one ([`NativeDem::watched_step`]): it is a measurement,
//! several times slower than a plain run.

use super::contact::{hertz_contact, Contact, Laws, Other, Walls};
use super::integrate::{self, Then};
use super::neighbours::NeighbourList;
use super::state::Particles;
use super::NativeDem;
use crate::physics::contact::pair_effective;
use crate::Vec3;

/// The sums of the ledger, J (module docs).
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize)]
pub struct EnergyLedger {
    /// DEM sub-steps summed.
    pub sub_steps: u64,
    /// Work of the contact forces and torques, pairs and walls (the kernel's).
    pub contact_work_j: f64,
    /// Work of their elastic part: the Hertz normal force k_n dn.
    pub normal_elastic_work_j: f64,
    /// Work of the tangential spring -k_t shear of sticking contacts.
    pub tangential_spring_work_j: f64,
    /// Dissipated by the normal damping (minus its work).
    pub normal_damping_j: f64,
    /// Dissipated by the tangential damping of sticking contacts.
    pub tangential_damping_j: f64,
    /// Dissipated by Coulomb sliding.
    pub sliding_j: f64,
    /// Work of the coupling forces (drag and explicit).
    pub fluid_work_j: f64,
    /// Work of gravity.
    pub gravity_work_j: f64,
    /// Change of kinetic energy (translation and rotation) over the kicks.
    pub kinetic_change_j: f64,
    /// Change of the Hertz energy 2/5 k_n dn^2 in the contacts over the advances.
    pub normal_elastic_change_j: f64,
    /// Change of the spring energy 1/2 k_t |shear|^2.
    pub tangential_spring_change_j: f64,
    /// Elastic energy (both) in the contacts at the last force evaluation.
    pub elastic_now_j: f64,
    /// The largest overlap of a particle pair at any force evaluation, m.
    pub max_pair_overlap_m: f64,
    /// The largest overlap of a particle on a wall, m.
    pub max_wall_overlap_m: f64,
}

impl EnergyLedger {
    /// Everything the contacts dissipated.
    pub fn dissipated_j(&self) -> f64 {
        self.normal_damping_j + self.tangential_damping_j + self.sliding_j
    }

    /// The work of both elastic parts.
    pub fn elastic_work_j(&self) -> f64 {
        self.normal_elastic_work_j + self.tangential_spring_work_j
    }

    /// The change of both elastic energies.
    pub fn elastic_change_j(&self) -> f64 {
        self.normal_elastic_change_j + self.tangential_spring_change_j
    }

    /// W_el + dE_el of the Hertz normal force alone: the energy the time integration created
    /// in the contacts (module docs). It is a potential force: this is the step's error.
    pub fn normal_residual_j(&self) -> f64 {
        self.normal_elastic_work_j + self.normal_elastic_change_j
    }

    /// W_el + dE_el of both elastic parts; the spring's part includes what its incremental
    /// form does not conserve (module docs), which no step removes.
    pub fn contact_residual_j(&self) -> f64 {
        self.elastic_work_j() + self.elastic_change_j()
    }

    /// The contact work the parts do not account for: rounding, the rolling friction, and
    /// the first kick after the ledger was switched on between two evaluations.
    pub fn unbooked_j(&self) -> f64 {
        self.contact_work_j - (self.elastic_work_j() - self.dissipated_j())
    }

    /// dKE - (W_c + W_fluid + W_g): zero up to rounding (the kicks' identity).
    pub fn kinetic_residual_j(&self) -> f64 {
        self.kinetic_change_j - (self.contact_work_j + self.fluid_work_j + self.gravity_work_j)
    }
}

/// Per-particle force and torque of one part of the contact forces.
#[derive(Debug, Clone, Default)]
struct Part {
    force: Vec<Vec3>,
    torque: Vec<Vec3>,
}

impl Part {
    fn reset(&mut self, n: usize) {
        self.force.clear();
        self.force.resize(n, Vec3::zeros());
        self.torque.clear();
        self.torque.resize(n, Vec3::zeros());
    }

    /// `f` on i at its contact point (the torque -r_i en x f), and its mirror on j.
    fn add(&mut self, i: usize, ri: f64, en: &Vec3, f: Vec3, j: Option<(usize, f64)>) {
        let cross = en.cross(&f);
        self.force[i] += f;
        self.torque[i] -= cross * ri;
        if let Some((j, rj)) = j {
            self.force[j] -= f;
            self.torque[j] -= cross * rj;
        }
    }

    fn work(&self, i: usize, vm: &Vec3, wm: &Vec3) -> f64 {
        self.force[i].dot(vm) + self.torque[i].dot(wm)
    }
}

/// The ledger's running state: the sums, and the parts of the contact forces the next kicks
/// apply (from the last evaluation).
#[derive(Debug, Clone, Default)]
pub(crate) struct Ledger {
    pub sums: EnergyLedger,
    normal_elastic: Part,
    tangential_spring: Part,
    normal_damping: Part,
    tangential_damping: Part,
    sliding: Part,
    /// Whether the parts are those of the forces in the particles (same particles, same
    /// order, evaluated as the kernel did).
    pub current: bool,
    /// The Hertz and spring energies of the last evaluation.
    stored: (f64, f64),
    /// Those when the current advance began.
    stored_at_start: (f64, f64),
    /// The velocities and spins before the current half kick.
    v_before: Vec<Vec3>,
    omega_before: Vec<Vec3>,
}

impl Ledger {
    /// Evaluate every contact of the state as the next force pass does (the same inputs, the
    /// history advanced by `dt_shear` on a copy) into the parts; returns the Hertz and the
    /// spring energy stored after it. Serial: the ledger is a measurement.
    pub fn evaluate(
        &mut self,
        p: &Particles,
        nl: &NeighbourList,
        laws: &Laws,
        walls: &Walls,
        dt_shear: f64,
    ) -> (f64, f64) {
        let n = p.len();
        for part in [
            &mut self.normal_elastic,
            &mut self.tangential_spring,
            &mut self.normal_damping,
            &mut self.tangential_damping,
            &mut self.sliding,
        ] {
            part.reset(n);
        }
        let mut stored = (0.0, 0.0);
        let mut add =
            |l: &mut Ledger, i: usize, ri: f64, o: &Other, c: &Contact, shear: &Vec3, j| {
                let k = &c.coefficients;
                let en = &o.en;
                stored.0 += 0.4 * k.kn * o.dn * o.dn;
                stored.1 += 0.5 * k.kt * shear.norm_squared();
                l.normal_elastic.add(i, ri, en, en * (k.kn * o.dn), j);
                l.normal_damping.add(i, ri, en, en * (-k.gamma_n * c.vn), j);
                if c.sliding {
                    l.sliding.add(i, ri, en, c.ft, j);
                } else {
                    l.tangential_spring.add(i, ri, en, -shear * k.kt, j);
                    l.tangential_damping.add(i, ri, en, -c.vtr * k.gamma_t, j);
                }
            };
        for i in 0..n {
            let (xi, vi, wi, ri, mi) = (p.x[i], p.v[i], p.omega[i], p.radius[i], p.mass[i]);
            let ci = laws.of(&p.component, i);
            for k in nl.start[i] as usize..nl.start[i + 1] as usize {
                let j = nl.j[k] as usize;
                let rj = p.radius[j];
                let d = xi - p.x[j];
                let rsum = ri + rj;
                if d.norm_squared() >= rsum * rsum {
                    continue;
                }
                let dist = d.norm_squared().sqrt();
                let (r_eff, m_eff) = pair_effective(ri, rj, mi, p.mass[j]);
                let other = Other {
                    en: d / dist,
                    dn: rsum - dist,
                    v: p.v[j],
                    r_omega: p.omega[j] * rj,
                    omega: p.omega[j],
                    r_eff,
                    m_eff,
                };
                let mut shear = nl.shear[k];
                let law = laws.pair(ci, &p.component, j);
                let c = hertz_contact(law, &vi, &wi, ri, &other, &mut shear, dt_shear);
                add(self, i, ri, &other, &c, &shear, Some((j, rj)));
                self.sums.max_pair_overlap_m = self.sums.max_pair_overlap_m.max(other.dn);
            }
            let nw = walls.planes.len();
            for (w, plane, dn) in walls.touching(&xi, ri, nl.wall_mask[i]) {
                let other = Other::wall(plane.normal, dn, ri, mi);
                let mut shear = p.wall_shear[i * nw + w];
                let c = hertz_contact(laws.wall(ci), &vi, &wi, ri, &other, &mut shear, dt_shear);
                add(self, i, ri, &other, &c, &shear, None);
                self.sums.max_wall_overlap_m = self.sums.max_wall_overlap_m.max(other.dn);
            }
        }
        self.current = true;
        self.stored = stored;
        stored
    }

    /// At the start of an advance's steps, after the evaluation of the contacts as they are:
    /// remember what they hold.
    pub fn begin(&mut self) {
        self.stored_at_start = self.stored;
    }

    /// At the end of an advance's steps: book the change of the elastic energies over it.
    pub fn end(&mut self) {
        let (stored, at_start) = (self.stored, self.stored_at_start);
        self.sums.normal_elastic_change_j += stored.0 - at_start.0;
        self.sums.tangential_spring_change_j += stored.1 - at_start.1;
        self.sums.elastic_now_j = stored.0 + stored.1;
    }

    /// Remember the velocities before a half kick, to weigh its work against (module docs);
    /// the buffers are kept between kicks.
    pub fn before_kick(&mut self, p: &Particles) {
        self.v_before.clear();
        self.v_before.extend_from_slice(&p.v);
        self.omega_before.clear();
        self.omega_before.extend_from_slice(&p.omega);
    }

    /// Book the work of the half kick of step `h` that took the particles from the
    /// velocities of [`Ledger::before_kick`] to those of `p`.
    pub fn book(&mut self, p: &Particles, h: f64, gravity: Vec3) {
        let s = &mut self.sums;
        for i in 0..p.len() {
            let (v0, v1) = (self.v_before[i], p.v[i]);
            let (w0, w1) = (self.omega_before[i], p.omega[i]);
            let (vm, wm) = ((v0 + v1) * 0.5, (w0 + w1) * 0.5);
            let m = p.mass[i];
            let inertia = 1.0 / p.inv_inertia[i];
            s.contact_work_j += h * (p.force[i].dot(&vm) + p.torque[i].dot(&wm));
            s.normal_elastic_work_j += h * self.normal_elastic.work(i, &vm, &wm);
            s.tangential_spring_work_j += h * self.tangential_spring.work(i, &vm, &wm);
            s.normal_damping_j -= h * self.normal_damping.work(i, &vm, &wm);
            s.tangential_damping_j -= h * self.tangential_damping.work(i, &vm, &wm);
            s.sliding_j -= h * self.sliding.work(i, &vm, &wm);
            let fluid = p.f_ext[i] + (p.fluid_u[i] - v1) * p.drag_k[i];
            s.fluid_work_j += h * fluid.dot(&vm);
            s.gravity_work_j += h * m * gravity.dot(&vm);
            s.kinetic_change_j += 0.5 * m * (v1.norm_squared() - v0.norm_squared())
                + 0.5 * inertia * (w1.norm_squared() - w0.norm_squared());
        }
    }
}

impl NativeDem {
    /// Evaluate every contact into the ledger's parts ([`Ledger::evaluate`]).
    pub(super) fn evaluate_ledger(&self, l: &mut Ledger, dt_shear: f64) {
        l.evaluate(&self.p, &self.nl, &self.laws, &self.walls, dt_shear);
    }

    /// One step of the step loop as the ledger watches it: every contact evaluated by the
    /// ledger before the kernel computes it, the contacts and forces as the split form of a
    /// step computes them, then each half kick of `then` on its own so that its work can be
    /// booked: the same passes in the same order as the split step. Returns the largest
    /// squared displacement after a drift (else 0).
    pub(super) fn watched_step(
        &mut self,
        l: &mut Ledger,
        dt: f64,
        then: Then,
        parallel: bool,
    ) -> f64 {
        let (h, gravity) = (0.5 * dt, self.settings.gravity);
        self.evaluate_ledger(l, dt);
        self.split_step(dt, dt, Then::Nothing, parallel);
        l.before_kick(&self.p);
        integrate::kick_pass(&mut self.p, &self.kick, dt, Then::Kick, parallel, false);
        l.book(&self.p, h, gravity);
        let mut d2 = 0.0;
        if then == Then::KickDrift {
            l.before_kick(&self.p);
            d2 = integrate::kick_drift(&mut self.p, &self.kick, dt, parallel, false);
            l.book(&self.p, h, gravity);
        }
        l.sums.sub_steps += 1;
        d2
    }
}
