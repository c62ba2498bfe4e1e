//! The native DEM: soft spheres with Hertz-Mindlin contacts and tangential history, exactly as
//! LIGGGHTS `pair_style gran model hertz tangential history` (DESIGN.md section 3), on plane
//! walls of the particles' own material.
//!
//! Decisions a user or the coupler must know:
//! - **Order.** [`ParticleSolver::state`] lists particles in the solver's order. It changes
//!   only inside `advance` (re-sort by cell at neighbour builds). `insert` appends particles at
//!   the end; `remove` deletes them keeping the others' order. [`ParticleSolver::set_coupling`]
//!   takes arrays in the current order (length = particle count, or empty for zero) and they
//!   stay in force, moving with their particles, until set again.
//! - **Coupling forces** K (u - v) + F are applied at every sub-step with the particle's current
//!   v, the drag implicit in the velocity update (see integrate.rs), stable for any K.
//! - **Step.** Velocity Verlet (LIGGGHTS `nve/sphere`). The contact forces are kept from the
//!   end of one advance to the start of the next; after an insert or remove they are recomputed
//!   without advancing the tangential history.
//! - **Neighbours.** Half Verlet lists (each pair once) with a skin, rebuilt when a particle
//!   has moved more than skin/2 since the last build (neighbours.rs).
//! - **Threads.** A sub-step is one sweep over the particles (each particle's pairs, then its
//!   contact gather, walls and integration: integrate.rs), cut into one block per thread of
//!   the current rayon pool (install a pool with `num_threads` to choose) with a short second
//!   pass where blocks meet, or serial below [`PARALLEL_MIN`] particles, where waking the other
//!   threads costs more than it gives. Each pair is computed once into a per-pair buffer and
//!   each particle sums its own contacts from it in a fixed order, so the results are bitwise
//!   the same for any thread count (and the same as the full list gave: contact.rs).
//! - **Walls** are infinite planes; the particle-wall contact uses E* = E / (2 (1 - nu^2)),
//!   R* = R, m* = m, the wall friction coefficient, and one tangential history per
//!   particle-wall pair. Where two nearly parallel walls meet (the inlet channel and the wedge
//!   face), a particle touching both feels only the deeper (contact.rs).
//! - **Rotation lock** ([`NativeDemSettings::lock_rotation`]): angular velocities are held at
//!   zero (a sliding-block test, not a physical option).
//! - **Rolling friction** (off by default): the constant-torque model of LIGGGHTS
//!   `rolling_friction cdt`, torque -mu_r |F_n| R* w_rel / |w_rel|.
//! - No allocation in the step loop once the arrays have grown: they grow on insert and, in a
//!   denser packing than seen before, at a neighbour build.

mod contact;
mod energy;
mod integrate;
mod neighbours;
mod sleep;
mod state;

use crate::case::Case;
use crate::geometry::walls::wedge_walls;
use crate::geometry::Plane;
use crate::particles::{CouplingForces, NewParticle, ParticleSolver, ParticleState};
use crate::physics::contact::Material;
use crate::Vec3;
use anyhow::{bail, ensure, Result};
use contact::Rows;
use contact::{ContactLaw, PairBuffer, Walls, MAX_WALLS};
pub use energy::EnergyLedger;
use integrate::{Kick, StepCtx, Then};
use neighbours::NeighbourList;
use sleep::Sleep;
pub use sleep::{SleepCounts, SleepSettings, COULOMB_FRACTION};
use state::Particles;
use std::borrow::Cow;
use std::collections::HashSet;
use std::time::Instant;

/// Below this many particles every pass runs serially on the calling thread.
pub const PARALLEL_MIN: usize = 2048;

/// Wall-clock time spent in each phase of the native DEM since it was created (see
/// [`NativeDem::phase_times`]): one `Instant` pair per pass.
///
/// A step normally runs as one fused sweep (contacts, walls and integration particle by
/// particle: `fused_s`); with [`NativeDem::set_split_phases`] it runs as separate passes,
/// timed as `contacts_s`, `walls_s` and `integration_s`, with bitwise the same results.
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PhaseTimes {
    /// Fused steps: contacts, walls and integration in one sweep, s.
    pub fused_s: f64,
    /// Split steps: the particle-particle contacts (each pair once), s.
    pub contacts_s: f64,
    /// Split steps: gathering each particle's contact forces, and its wall contacts, s.
    pub walls_s: f64,
    /// Split steps: the half kicks and the drift, s.
    pub integration_s: f64,
    /// Neighbour-list builds (with the re-sort by cell), s.
    pub neighbours_s: f64,
    /// The rest of `advance`: the first half kick of each advance, and the force pass after an
    /// insert or remove, s.
    pub other_s: f64,
    /// DEM steps and neighbour builds these times cover.
    pub steps: u64,
    pub neighbour_builds: u64,
}

impl PhaseTimes {
    /// The sum of the phases, s.
    pub fn total_s(&self) -> f64 {
        self.fused_s
            + self.contacts_s
            + self.walls_s
            + self.integration_s
            + self.neighbours_s
            + self.other_s
    }
}

impl std::ops::Sub for PhaseTimes {
    type Output = PhaseTimes;
    /// The times between two readings (`later - earlier`).
    fn sub(self, o: PhaseTimes) -> PhaseTimes {
        PhaseTimes {
            fused_s: self.fused_s - o.fused_s,
            contacts_s: self.contacts_s - o.contacts_s,
            walls_s: self.walls_s - o.walls_s,
            integration_s: self.integration_s - o.integration_s,
            neighbours_s: self.neighbours_s - o.neighbours_s,
            other_s: self.other_s - o.other_s,
            steps: self.steps - o.steps,
            neighbour_builds: self.neighbour_builds - o.neighbour_builds,
        }
    }
}

/// Settings of the native DEM.
#[derive(Debug, Clone, PartialEq)]
pub struct NativeDemSettings {
    pub material: Material,
    /// Particle-particle friction coefficient.
    pub friction: f64,
    /// Particle-wall friction coefficient.
    pub wall_friction: f64,
    /// Rolling friction coefficient (constant-torque model); 0 = off.
    pub rolling_friction: f64,
    /// Gravitational acceleration, m/s2.
    pub gravity: Vec3,
    /// Verlet skin, m.
    pub skin: f64,
    /// Plane walls (at most 8).
    pub walls: Vec<Plane>,
    /// Hold every angular velocity at zero.
    pub lock_rotation: bool,
    /// Resting particles sleep, with these thresholds (sleep.rs); None: off.
    pub sleep: Option<SleepSettings>,
}

impl NativeDemSettings {
    /// The paper's friction (0.6 particle and wall), no rolling friction, no gravity, no walls,
    /// a 0.1 mm skin (for the tests' own beds; a case's run takes
    /// [`crate::particles::SKIN_PER_DIAMETER`] through [`NativeDemSettings::from_case`]).
    pub fn new(material: Material) -> NativeDemSettings {
        NativeDemSettings {
            material,
            friction: 0.6,
            wall_friction: 0.6,
            rolling_friction: 0.0,
            gravity: Vec3::zeros(),
            skin: 0.1e-3,
            walls: Vec::new(),
            lock_rotation: false,
            sleep: None,
        }
    }

    /// Settings for a case: its material, friction, gravity (down z), the wedge walls, and a
    /// skin of [`crate::particles::SKIN_PER_DIAMETER`] particle diameters.
    pub fn from_case(case: &Case) -> NativeDemSettings {
        let d = crate::particles::DemCase::of(case);
        NativeDemSettings {
            material: d.material,
            friction: d.friction,
            wall_friction: d.wall_friction,
            rolling_friction: d.rolling_friction,
            gravity: d.gravity,
            skin: d.skin,
            walls: wedge_walls(&case.fracture),
            lock_rotation: false,
            sleep: d.sleep,
        }
    }

    fn validate(&self) -> Result<()> {
        let m = &self.material;
        ensure!(
            m.youngs_modulus > 0.0 && m.youngs_modulus.is_finite(),
            "Young's modulus must be positive, got {}",
            m.youngs_modulus
        );
        ensure!(
            m.poisson_ratio > -1.0 && m.poisson_ratio <= 0.5,
            "Poisson's ratio must lie in (-1, 0.5], got {}",
            m.poisson_ratio
        );
        ensure!(
            m.restitution > 0.0 && m.restitution <= 1.0,
            "restitution must lie in (0, 1], got {}",
            m.restitution
        );
        ensure!(
            m.density > 0.0 && m.density.is_finite(),
            "density must be positive, got {}",
            m.density
        );
        for (name, v) in [
            ("friction", self.friction),
            ("wall friction", self.wall_friction),
            ("rolling friction", self.rolling_friction),
        ] {
            ensure!(v >= 0.0 && v.is_finite(), "{name} must be >= 0, got {v}");
        }
        ensure!(
            self.skin > 0.0 && self.skin.is_finite(),
            "skin must be positive, got {}",
            self.skin
        );
        ensure!(
            self.gravity.iter().all(|g| g.is_finite()),
            "gravity must be finite"
        );
        if let Some(sl) = &self.sleep {
            for (name, v) in [
                ("sleep speed", sl.speed),
                ("sleep time", sl.time),
                ("wake tolerance", sl.wake_tolerance),
                ("wake fluid tolerance", sl.wake_fluid_tolerance),
            ] {
                ensure!(v >= 0.0 && v.is_finite(), "{name} must be >= 0, got {v}");
            }
        }
        ensure!(
            self.walls.len() <= MAX_WALLS,
            "at most {MAX_WALLS} walls, got {}",
            self.walls.len()
        );
        Ok(())
    }
}

/// What [`NativeDem::step_parts`] lends a step.
struct StepParts<'a> {
    ctx: StepCtx<'a>,
    p: &'a mut Particles,
    nl: &'a mut NeighbourList,
    buf: &'a mut PairBuffer,
    blocks: &'a mut Vec<(f64, usize)>,
    rows: Rows<'a>,
}

/// The native DEM solver.
#[derive(Debug, Clone)]
pub struct NativeDem {
    settings: NativeDemSettings,
    pair_law: ContactLaw,
    wall_law: ContactLaw,
    walls: Walls,
    p: Particles,
    nl: NeighbourList,
    buf: PairBuffer,
    kick: Kick,
    /// Per-block results of a fused sweep (one block per thread).
    blocks: Vec<(f64, usize)>,
    /// Run each step as separate timed passes (contacts, walls, integration).
    split_phases: bool,
    /// Serial below this many particles ([`PARALLEL_MIN`] unless set).
    parallel_min: usize,
    live: HashSet<u64>,
    times: PhaseTimes,
    /// Particles inserted or removed since the last neighbour build.
    dirty: bool,
    steps: u64,
    /// The contact energy ledger, where it is on ([`NativeDem::set_energy_ledger`]).
    ledger: Option<energy::Ledger>,
    /// Sleeping's bookkeeping, where it is on ([`NativeDemSettings::sleep`]).
    sleep: Option<Sleep>,
}

impl NativeDem {
    pub fn new(settings: NativeDemSettings) -> Result<NativeDem> {
        settings.validate()?;
        let m = &settings.material;
        let law = |mu: f64| {
            ContactLaw::new(
                m.effective_youngs(),
                m.effective_shear(),
                m.damping_beta(),
                mu,
                settings.rolling_friction,
            )
        };
        let pair_law = law(settings.friction);
        let wall_law = law(settings.wall_friction);
        let p = Particles {
            n_walls: settings.walls.len(),
            ..Default::default()
        };
        Ok(NativeDem {
            sleep: settings.sleep.map(Sleep::new),
            walls: Walls::new(&settings.walls),
            settings,
            pair_law,
            wall_law,
            p,
            nl: NeighbourList::default(),
            buf: PairBuffer::default(),
            kick: Kick::default(),
            blocks: Vec::new(),
            split_phases: false,
            parallel_min: PARALLEL_MIN,
            live: HashSet::new(),
            times: PhaseTimes::default(),
            dirty: true,
            steps: 0,
            ledger: None,
        })
    }

    pub fn settings(&self) -> &NativeDemSettings {
        &self.settings
    }

    /// Change gravity between advances (for example a stronger settle).
    pub fn set_gravity(&mut self, g: Vec3) {
        if g != self.settings.gravity {
            if let Some(sl) = &mut self.sleep {
                sl.wake_all(&mut self.p);
            }
        }
        self.settings.gravity = g;
    }

    /// Particles asleep now, and the counts of the sub-steps so far (None where sleeping is
    /// off).
    pub fn sleep_counts(&self) -> Option<(usize, SleepCounts)> {
        self.sleep.as_ref().map(|s| (s.asleep, s.counts))
    }

    /// DEM steps taken so far.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// Neighbour-list builds so far.
    pub fn neighbour_builds(&self) -> u64 {
        self.nl.builds
    }

    /// Neighbour-list entries, each pair counted twice (as a full list holds them; the list
    /// itself holds each pair once).
    pub fn neighbour_entries(&self) -> usize {
        self.nl.entries()
    }

    /// Run each step as separate passes (contacts; contact gather and walls; integration), so
    /// that [`NativeDem::phase_times`] can tell them apart. The results are bitwise the same;
    /// the fused sweep (the default) is faster.
    pub fn set_split_phases(&mut self, split: bool) {
        self.split_phases = split;
    }

    /// Keep the contact energy ledger from now on (energy.rs), from zero, or stop keeping it.
    /// The results are bitwise the same; the steps run as separate passes with every contact
    /// evaluated twice, so a run with the ledger is a measurement, several times slower.
    pub fn set_energy_ledger(&mut self, on: bool) {
        self.ledger = on.then(energy::Ledger::default);
    }

    /// The ledger's sums since it was switched on (None where it is off).
    pub fn energy_ledger(&self) -> Option<EnergyLedger> {
        self.ledger.as_ref().map(|l| l.sums)
    }

    /// Run the passes on the rayon pool from this many particles up ([`PARALLEL_MIN`] by
    /// default; 0 = always, on a pool of more than one thread). The results do not depend on
    /// it.
    pub fn set_parallel_min(&mut self, n: usize) {
        self.parallel_min = n;
    }

    /// Wall-clock time in each phase since the solver was created (subtract two readings for
    /// an interval). Cheap enough to be always on: a few `Instant`s per step.
    pub fn phase_times(&self) -> PhaseTimes {
        PhaseTimes {
            steps: self.steps,
            neighbour_builds: self.nl.builds,
            ..self.times
        }
    }

    /// Particle-particle pairs in contact now (overlap > 0), and particle-wall contacts.
    pub fn contact_counts(&self) -> (usize, usize) {
        let p = &self.p;
        let touch = |i: usize, j: usize| (p.x[i] - p.x[j]).norm() < p.radius[i] + p.radius[j];
        let mut pairs = 0;
        if !self.dirty {
            // Through the neighbour list, current except just after an insert or remove.
            for i in 0..p.len() {
                let (s, e) = (self.nl.start[i] as usize, self.nl.start[i + 1] as usize);
                pairs += self.nl.j[s..e]
                    .iter()
                    .filter(|&&j| touch(i, j as usize))
                    .count();
            }
        } else {
            // After an insert or remove (a run's step ends with them): bins as wide as the
            // largest diameter, each pair once.
            let width = 2.0 * p.radius.iter().cloned().fold(0.0, f64::max);
            let bin = |x: &Vec3| (x / width.max(1e-300)).map(|c| c.floor() as i64);
            let mut bins: std::collections::HashMap<_, Vec<usize>> = Default::default();
            for i in 0..p.len() {
                bins.entry(bin(&p.x[i])).or_default().push(i);
            }
            for i in 0..p.len() {
                let b = bin(&p.x[i]);
                for (dx, dy, dz) in neighbour_bin_offsets() {
                    let key = b + nalgebra::Vector3::new(dx, dy, dz);
                    if let Some(list) = bins.get(&key) {
                        pairs += list.iter().filter(|&&j| j > i && touch(i, j)).count();
                    }
                }
            }
        }
        let walls = (0..p.len())
            .map(|i| {
                self.settings
                    .walls
                    .iter()
                    .filter(|w| w.distance(&p.x[i]) < p.radius[i])
                    .count()
            })
            .sum();
        (pairs, walls)
    }

    /// Bytes of the particle arrays and of the neighbour lists with their histories.
    pub fn memory_bytes(&self) -> (usize, usize) {
        (
            self.p.bytes() + self.kick.bytes(),
            self.nl.bytes() + self.buf.bytes(),
        )
    }

    /// Whether the passes run on the pool (enough rows to compute, and more than one thread).
    fn parallel(&mut self) -> bool {
        let rows = match &mut self.sleep {
            Some(sl) if sl.asleep > 0 => sl
                .prepare(&self.p, &self.nl)
                .map_or(self.p.len(), |a| a.len()),
            _ => self.p.len(),
        };
        rows >= self.parallel_min && rayon::current_num_threads() > 1
    }

    /// Whether some particles sleep now.
    fn some_asleep(&self) -> bool {
        self.sleep.as_ref().is_some_and(|s| s.asleep > 0)
    }

    /// After a pass: freeze the drowsy particles and wake those that signalled (sleep.rs).
    /// `counted`: the pass was a sub-step.
    fn after_pass(&mut self, counted: bool) {
        if let Some(sl) = &mut self.sleep {
            let c = sleep::Contacts {
                nl: &self.nl,
                buf: &self.buf,
                pair_law: &self.pair_law,
                walls: &self.walls,
                wall_law: &self.wall_law,
            };
            sl.after_pass(&mut self.p, &c, counted);
        }
    }

    /// Rebuild the neighbour list (re-sorting the particles), size the pair buffer, and
    /// re-gather the kick factors for step `dt`.
    fn build(&mut self, dt: f64) -> Result<()> {
        let t0 = Instant::now();
        self.nl
            .build(&mut self.p, self.settings.skin, &self.settings.walls)?;
        if let Some(sl) = &mut self.sleep {
            sl.wake_on_build(&mut self.p, &self.nl);
        }
        self.buf
            .resize(self.nl.pairs(), self.pair_law.mu_roll > 0.0);
        self.prepare_kick(dt);
        self.times.neighbours_s += t0.elapsed().as_secs_f64();
        Ok(())
    }

    fn prepare_kick(&mut self, dt: f64) {
        let s = &self.settings;
        self.kick
            .prepare(&self.p, 0.5 * dt, s.gravity, s.lock_rotation);
    }

    /// One step's contacts, forces and kicks (`then`), fused or split as set; returns the
    /// largest squared displacement since the last build after a drift.
    fn step_passes(&mut self, dt_shear: f64, dt: f64, then: Then, parallel: bool) -> f64 {
        if self.split_phases {
            self.split_step(dt_shear, dt, then, parallel)
        } else {
            self.fused_step(dt_shear, dt, then, parallel)
        }
    }

    /// A step's read-only context beside the arrays its passes write (disjoint fields, so
    /// both forms of a step hold them at once).
    fn step_parts(&mut self, dt_shear: f64, dt: f64) -> StepParts<'_> {
        let (rows, sleep) = match &mut self.sleep {
            Some(sl) if sl.asleep > 0 => {
                let tolerance = sl.settings.wake_tolerance;
                let listed = sl.prepare(&self.p, &self.nl).is_some();
                let signal = contact::SyncPtr(sl.signal.as_mut_ptr());
                let rows = if listed {
                    Rows::Listed(&sl.active)
                } else {
                    Rows::All
                };
                (rows, Some((tolerance, signal)))
            }
            _ => (Rows::All, None),
        };
        StepParts {
            ctx: StepCtx {
                pair_law: &self.pair_law,
                walls: &self.walls,
                wall_law: &self.wall_law,
                dt_shear,
                kick: &self.kick,
                dt,
                sleep,
            },
            p: &mut self.p,
            nl: &mut self.nl,
            buf: &mut self.buf,
            blocks: &mut self.blocks,
            rows,
        }
    }

    /// [`NativeDem::step_passes`] as one fused sweep (timed as `fused_s`).
    fn fused_step(&mut self, dt_shear: f64, dt: f64, then: Then, parallel: bool) -> f64 {
        let t0 = Instant::now();
        let d2 = self.fused_sweep(dt_shear, dt, then, parallel);
        self.times.fused_s += t0.elapsed().as_secs_f64();
        d2
    }

    /// The fused sweep itself, untimed (the caller books it).
    fn fused_sweep(&mut self, dt_shear: f64, dt: f64, then: Then, parallel: bool) -> f64 {
        let nb = if parallel {
            rayon::current_num_threads()
        } else {
            1
        };
        let s = self.step_parts(dt_shear, dt);
        if s.blocks.len() != nb {
            // Only when the thread count changes.
            s.blocks.resize(nb, (0.0, 0));
        }
        integrate::sweep(s.p, s.nl, s.buf, &s.ctx, then, s.blocks, s.rows)
    }

    /// [`NativeDem::step_passes`] as separate passes, each timed.
    fn split_step(&mut self, dt_shear: f64, dt: f64, then: Then, parallel: bool) -> f64 {
        let s = self.step_parts(dt_shear, dt);
        let sleeping = s.ctx.sleep.is_some();
        let t0 = Instant::now();
        contact::pair_pass(s.p, s.nl, s.buf, s.ctx.pair_law, dt_shear, parallel, s.rows);
        let t1 = Instant::now();
        integrate::particle_pass(s.p, s.nl, s.buf, &s.ctx, Then::Nothing, parallel, s.rows);
        let t2 = Instant::now();
        let d2 = integrate::kick_pass(s.p, s.ctx.kick, dt, then, parallel, sleeping);
        let t3 = Instant::now();
        self.times.contacts_s += (t1 - t0).as_secs_f64();
        self.times.walls_s += (t2 - t1).as_secs_f64();
        self.times.integration_s += (t3 - t2).as_secs_f64();
        d2
    }
}

impl NativeDem {
    /// [`ParticleSolver::advance`] with the energy ledger: the same passes in the same order
    /// as the split form of a step, each half kick on its own so that its work can be booked,
    /// and every contact evaluated by the ledger before the kernel computes it.
    /// `reevaluated`: the forces were just recomputed from this state (after an insert or
    /// remove), without advancing any history.
    fn advance_with_ledger(
        &mut self,
        dt: f64,
        steps: usize,
        parallel: bool,
        reevaluated: bool,
    ) -> Result<()> {
        let half_skin2 = 0.25 * self.settings.skin * self.settings.skin;
        let (h, gravity) = (0.5 * dt, self.settings.gravity);
        let mut ledger = self.ledger.take().unwrap_or_default();
        let evaluate = |dem: &NativeDem, l: &mut energy::Ledger, dt_shear: f64| {
            l.evaluate(
                &dem.p,
                &dem.nl,
                &dem.pair_law,
                &dem.walls,
                &dem.wall_law,
                dt_shear,
            )
        };
        // What the contacts hold now (insertions and removals since the last advance changed
        // it outside the ledger), and the parts of the forces the first kick applies: the
        // last evaluation's, unless the particles changed since.
        let mut stored = if reevaluated || !ledger.current {
            evaluate(self, &mut ledger, 0.0)
        } else {
            ledger.stored
        };
        let stored_at_start = stored;
        self.prepare_kick(dt);
        ledger.before_kick(&self.p);
        let mut d2 = integrate::kick_drift(&mut self.p, &self.kick, dt, parallel, false);
        ledger.book(&self.p, h, gravity);
        for s in 0..steps {
            if d2 > half_skin2 {
                self.build(dt)?;
            }
            stored = evaluate(self, &mut ledger, dt);
            // The contacts and the forces as the split form of a step computes them; the
            // kicks follow one by one below.
            self.split_step(dt, dt, Then::Nothing, parallel);
            ledger.before_kick(&self.p);
            integrate::kick_pass(&mut self.p, &self.kick, dt, Then::Kick, parallel, false);
            ledger.book(&self.p, h, gravity);
            if s + 1 < steps {
                ledger.before_kick(&self.p);
                d2 = integrate::kick_drift(&mut self.p, &self.kick, dt, parallel, false);
                ledger.book(&self.p, h, gravity);
            }
            self.steps += 1;
            ledger.sums.sub_steps += 1;
        }
        ledger.sums.normal_elastic_change_j += stored.0 - stored_at_start.0;
        ledger.sums.tangential_spring_change_j += stored.1 - stored_at_start.1;
        ledger.sums.elastic_now_j = stored.0 + stored.1;
        self.ledger = Some(ledger);
        Ok(())
    }
}

/// The 27 offsets of a bin and its neighbours.
fn neighbour_bin_offsets() -> impl Iterator<Item = (i64, i64, i64)> {
    (-1..=1).flat_map(|x| (-1..=1).flat_map(move |y| (-1..=1).map(move |z| (x, y, z))))
}

/// The file of a native DEM checkpoint.
const CHECKPOINT_FILE: &str = "native-dem.bin";

/// A native DEM checkpoint: the raw state, nothing rebuilt (a rebuild would re-sort the
/// particles and change the summation order). The particle arrays in their order (with the
/// forces, torques and coupling data carried between advances, the reference positions, the
/// wall histories and the sleep states with their values at sleep), the neighbour list with
/// its shear histories (not its scratch), the pair buffer (the frozen pairs' forces live
/// there), the live ids, the dirty flag, the step count and the sleep counts. Left out: the
/// kick factors (each advance prepares them), the block scratch, the wall-clock phase times.
#[derive(serde::Serialize, serde::Deserialize)]
struct Checkpoint<'a> {
    walls: usize,
    particles: Cow<'a, Particles>,
    neighbours: Cow<'a, NeighbourList>,
    pairs: Cow<'a, PairBuffer>,
    live: Cow<'a, HashSet<u64>>,
    dirty: bool,
    steps: u64,
    sleep_counts: Option<SleepCounts>,
}

impl ParticleSolver for NativeDem {
    fn name(&self) -> &'static str {
        "native"
    }

    fn checkpoints(&self) -> bool {
        true
    }

    /// The raw state, nothing rebuilt ([`Checkpoint`]).
    fn save_checkpoint(&mut self, dir: &std::path::Path) -> Result<()> {
        let state = Checkpoint {
            walls: self.settings.walls.len(),
            particles: Cow::Borrowed(&self.p),
            neighbours: Cow::Borrowed(&self.nl),
            pairs: Cow::Borrowed(&self.buf),
            live: Cow::Borrowed(&self.live),
            dirty: self.dirty,
            steps: self.steps,
            sleep_counts: self.sleep.as_ref().map(|s| s.counts),
        };
        crate::io::write_state(&dir.join(CHECKPOINT_FILE), &state)
    }

    fn load_checkpoint(&mut self, dir: &std::path::Path) -> Result<()> {
        let path = dir.join(CHECKPOINT_FILE);
        let c: Checkpoint = crate::io::read_state(&path)?;
        ensure!(
            c.walls == self.settings.walls.len() && c.particles.n_walls == c.walls,
            "{} holds particles with {} walls; this case has {}",
            path.display(),
            c.walls,
            self.settings.walls.len()
        );
        self.p = c.particles.into_owned();
        if self.sleep.is_none() {
            // A state that slept, resumed with sleeping off (a branch): every particle wakes
            // where it rests.
            self.p.sleep.iter_mut().for_each(|s| *s = state::AWAKE);
        }
        self.nl = c.neighbours.into_owned();
        self.buf = c.pairs.into_owned();
        self.live = c.live.into_owned();
        (self.dirty, self.steps) = (c.dirty, c.steps);
        if let Some(sl) = &mut self.sleep {
            sl.counts = c.sleep_counts.unwrap_or_default();
            sl.recount(&self.p);
        }
        Ok(())
    }

    fn insert(&mut self, particles: &[NewParticle]) -> Result<()> {
        for np in particles {
            ensure!(
                np.radius > 0.0 && np.radius.is_finite(),
                "particle {}: radius must be positive, got {}",
                np.id,
                np.radius
            );
            ensure!(
                np.position
                    .iter()
                    .chain(np.velocity.iter())
                    .all(|c| c.is_finite()),
                "particle {}: position and velocity must be finite",
                np.id
            );
        }
        let mut seen = HashSet::with_capacity(particles.len());
        for np in particles {
            if self.live.contains(&np.id) || !seen.insert(np.id) {
                bail!("particle id {} is already in use", np.id);
            }
        }
        ensure!(
            self.p.len() + particles.len() < state::NONE as usize,
            "too many particles"
        );
        self.p.reserve(particles.len());
        let rho = self.settings.material.density;
        for np in particles {
            self.p.push(np.id, np.position, np.velocity, np.radius, rho);
            self.live.insert(np.id);
        }
        if !particles.is_empty() {
            self.dirty = true;
        }
        Ok(())
    }

    fn remove(&mut self, ids: &[u64]) -> Result<()> {
        if ids.is_empty() {
            return Ok(());
        }
        let mut gone = HashSet::with_capacity(ids.len());
        for &id in ids {
            ensure!(
                self.live.contains(&id),
                "no particle with id {id} to remove"
            );
            gone.insert(id);
        }
        let keep: Vec<bool> = self.p.id.iter().map(|id| !gone.contains(id)).collect();
        self.p.retain(&keep);
        for id in gone {
            self.live.remove(&id);
        }
        if let Some(sl) = &mut self.sleep {
            sl.recount(&self.p);
        }
        self.dirty = true;
        Ok(())
    }

    fn set_coupling(&mut self, forces: &CouplingForces) -> Result<()> {
        let n = self.p.len();
        for (name, len) in [
            ("drag_coefficient", forces.drag_coefficient.len()),
            ("fluid_velocity", forces.fluid_velocity.len()),
            ("explicit_force", forces.explicit_force.len()),
        ] {
            ensure!(
                len == n || len == 0,
                "coupling {name} has {len} values for {n} particles"
            );
        }
        let bad = |i: usize, what: &str| {
            anyhow::anyhow!("coupling {what} of particle {} is not finite", self.p.id[i])
        };
        for (i, &k) in forces.drag_coefficient.iter().enumerate() {
            if !(k.is_finite() && k >= 0.0) {
                return Err(bad(i, "drag coefficient (finite, >= 0)"));
            }
        }
        for (i, u) in forces.fluid_velocity.iter().enumerate() {
            if !u.iter().all(|c| c.is_finite()) {
                return Err(bad(i, "fluid velocity"));
            }
        }
        for (i, f) in forces.explicit_force.iter().enumerate() {
            if !f.iter().all(|c| c.is_finite()) {
                return Err(bad(i, "explicit force"));
            }
        }
        let p = &mut self.p;
        if forces.drag_coefficient.is_empty() {
            p.drag_k.iter_mut().for_each(|k| *k = 0.0);
        } else {
            p.drag_k.copy_from_slice(&forces.drag_coefficient);
        }
        if forces.fluid_velocity.is_empty() {
            p.fluid_u.iter_mut().for_each(|u| *u = Vec3::zeros());
        } else {
            p.fluid_u.copy_from_slice(&forces.fluid_velocity);
        }
        if forces.explicit_force.is_empty() {
            p.f_ext.iter_mut().for_each(|f| *f = Vec3::zeros());
        } else {
            p.f_ext.copy_from_slice(&forces.explicit_force);
        }
        if let Some(sl) = &mut self.sleep {
            sl.wake_on_fluid(&mut self.p);
        }
        Ok(())
    }

    fn advance(&mut self, dt: f64, steps: usize) -> Result<()> {
        ensure!(
            dt > 0.0 && dt.is_finite(),
            "the DEM step must be positive, got {dt}"
        );
        if self.p.len() == 0 {
            self.steps += steps as u64;
            return Ok(());
        }
        let skin = self.settings.skin;
        let reevaluated = self.dirty;
        if self.dirty {
            // Forces of the current state without advancing any history.
            self.build(dt)?;
        }
        let parallel = self.parallel();
        if self.dirty {
            // Booked once, as other work (not a step's sweep): one clock read.
            let t0 = Instant::now();
            self.fused_sweep(0.0, dt, Then::Nothing, parallel);
            self.after_pass(false);
            self.times.other_s += t0.elapsed().as_secs_f64();
            self.dirty = false;
        }
        if steps == 0 {
            return Ok(());
        }
        if self.ledger.is_some() {
            ensure!(
                self.sleep.is_none(),
                "the contact energy ledger does not book sleeping particles (their contacts are not evaluated): turn sleeping off (particles.sleep = false) to keep the ledger"
            );
            return self.advance_with_ledger(dt, steps, parallel, reevaluated);
        }
        let half_skin2 = 0.25 * skin * skin;
        // Each step: half kick and drift (done by the previous step's last pass, or here for
        // the first), a rebuild where a particle has moved half the skin, the contacts, then
        // the forces and the second half kick (with the next step's first half kick and drift,
        // unless this is the last).
        let t0 = Instant::now();
        self.prepare_kick(dt);
        let sleeping = self.some_asleep();
        let mut d2 = integrate::kick_drift(&mut self.p, &self.kick, dt, parallel, sleeping);
        self.times.other_s += t0.elapsed().as_secs_f64();
        for s in 0..steps {
            if d2 > half_skin2 {
                self.build(dt)?;
            }
            let then = if s + 1 == steps {
                Then::Kick
            } else {
                Then::KickDrift
            };
            d2 = self.step_passes(dt, dt, then, parallel);
            self.after_pass(true);
            self.steps += 1;
        }
        if let Some(sl) = &mut self.sleep {
            let c = sleep::Contacts {
                nl: &self.nl,
                buf: &self.buf,
                pair_law: &self.pair_law,
                walls: &self.walls,
                wall_law: &self.wall_law,
            };
            sl.fall_asleep(&mut self.p, &c, self.settings.gravity, dt * steps as f64);
        }
        Ok(())
    }

    fn state(&self) -> ParticleState<'_> {
        ParticleState {
            id: &self.p.id,
            position: &self.p.x,
            velocity: &self.p.v,
            omega: &self.p.omega,
            radius: &self.p.radius,
        }
    }

    fn set_energy_ledger(&mut self, on: bool) -> bool {
        NativeDem::set_energy_ledger(self, on);
        true
    }

    fn energy_ledger(&self) -> Option<EnergyLedger> {
        NativeDem::energy_ledger(self)
    }

    fn contact_force(&self) -> Option<&[Vec3]> {
        Some(&self.p.force)
    }

    fn dem_phases(&self) -> Vec<(&'static str, f64)> {
        let t = self.phase_times();
        vec![
            ("DEM fused sweep (contacts, walls, integration)", t.fused_s),
            ("DEM contacts (split)", t.contacts_s),
            ("DEM contact gather and walls (split)", t.walls_s),
            ("DEM integration (split)", t.integration_s),
            ("DEM neighbour builds", t.neighbours_s),
            (
                "DEM other (first kick, force pass after insert/remove)",
                t.other_s,
            ),
        ]
    }

    fn contact_counts(&self) -> Option<(usize, usize)> {
        Some(NativeDem::contact_counts(self))
    }

    fn sleep_counts(&self) -> Option<(usize, SleepCounts)> {
        NativeDem::sleep_counts(self)
    }

    fn asleep(&self) -> Option<Vec<bool>> {
        // All false with sleeping off: the native DEM's snapshots always hold the array.
        Some(self.p.sleep.iter().map(|&s| s != state::AWAKE).collect())
    }

    fn fluid_force(&self) -> Option<Vec<Vec3>> {
        let p = &self.p;
        Some(
            (0..p.len())
                .map(|i| p.drag_k[i] * (p.fluid_u[i] - p.v[i]) + p.f_ext[i])
                .collect(),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    fn material() -> Material {
        Material {
            youngs_modulus: 70e9,
            poisson_ratio: 0.3,
            restitution: 0.5,
            density: 2700.0,
        }
    }

    /// A jostling cluster: random positions with slight overlaps and random velocities, so
    /// that contacts form, slide, break and the lists are rebuilt.
    fn cluster(skin: f64, n: usize) -> NativeDem {
        let mut s = NativeDemSettings::new(material());
        s.skin = skin;
        let mut dem = NativeDem::new(s).unwrap();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let r = 0.165e-3;
        // A cubic lattice with neighbours overlapping by 1e-4 d, jiggled by random velocities.
        let m = (n as f64).cbrt().ceil() as usize;
        let a = 2.0 * r * (1.0 - 1e-4);
        let ps: Vec<NewParticle> = (0..n)
            .map(|k| NewParticle {
                id: 100 + k as u64,
                position: Vec3::new(
                    (k % m) as f64 * a,
                    ((k / m) % m) as f64 * a,
                    (k / (m * m)) as f64 * a,
                ),
                velocity: Vec3::new(
                    rng.gen_range(-0.5..0.5),
                    rng.gen_range(-0.5..0.5),
                    rng.gen_range(-0.5..0.5),
                ),
                radius: r,
            })
            .collect();
        dem.insert(&ps).unwrap();
        dem
    }

    fn by_id(dem: &NativeDem) -> Vec<(u64, Vec3, Vec3, Vec3)> {
        let st = dem.state();
        let mut v: Vec<_> = (0..st.len())
            .map(|i| (st.id[i], st.position[i], st.velocity[i], st.omega[i]))
            .collect();
        v.sort_by_key(|e| e.0);
        v
    }

    /// The counts right after an insert (no current list: counted from bins) equal the
    /// list's count before it.
    #[test]
    fn contact_counts_hold_after_an_insert() {
        let mut dem = cluster(0.02e-3, 200);
        dem.advance(2e-8, 20).unwrap();
        let (pairs, walls) = dem.contact_counts();
        assert!(pairs > 20, "{pairs} pairs in a jostling cluster");
        let far = NewParticle {
            id: 1,
            position: Vec3::new(1.0, 1.0, 1.0),
            velocity: Vec3::zeros(),
            radius: 0.165e-3,
        };
        dem.insert(&[far]).unwrap();
        assert_eq!(dem.contact_counts(), (pairs, walls));
    }

    #[test]
    fn momentum_is_conserved_exactly_by_the_pair_buffer() {
        let mut dem = cluster(0.02e-3, 200);
        let momentum = |d: &NativeDem| -> Vec3 {
            let st = d.state();
            (0..st.len())
                .map(|i| st.velocity[i] * material().sphere_mass(st.radius[i]))
                .sum()
        };
        let p0 = momentum(&dem);
        dem.advance(2e-8, 3000).unwrap();
        let p1 = momentum(&dem);
        assert!(
            dem.neighbour_builds() > 2,
            "{} builds",
            dem.neighbour_builds()
        );
        let scale = 200.0 * material().sphere_mass(0.165e-3) * 0.5;
        assert!((p1 - p0).norm() < 1e-12 * scale, "{p0} -> {p1}");
    }

    fn run_on(dem: &mut NativeDem, threads: usize, steps: usize) {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| dem.advance(2e-8, steps).unwrap());
    }

    #[test]
    fn bitwise_identical_for_any_thread_count() {
        // Parallel from any size, so the small cluster runs on 1, 2 and 3 blocks, fused and
        // split, with neighbour rebuilds.
        let run = |threads: usize, split: bool| {
            let mut dem = cluster(0.02e-3, 300);
            dem.set_parallel_min(0);
            dem.set_split_phases(split);
            run_on(&mut dem, threads, 1000);
            assert!(dem.neighbour_builds() > 1, "no rebuild while stepping");
            by_id(&dem)
        };
        let one = run(1, false);
        assert_eq!(one, run(3, false));
        assert_eq!(one, run(2, false));
        assert_eq!(one, run(2, true));
        assert_eq!(one, run(1, true));
    }

    #[test]
    fn bitwise_identical_for_any_thread_count_above_the_serial_size() {
        let run = |threads: usize| {
            let mut dem = cluster(0.02e-3, PARALLEL_MIN + 500);
            run_on(&mut dem, threads, 150);
            by_id(&dem)
        };
        assert_eq!(run(1), run(2));
    }

    #[test]
    fn phase_times_cover_the_steps() {
        let mut dem = cluster(0.02e-3, 200);
        run_on(&mut dem, 1, 100);
        let a = dem.phase_times();
        assert_eq!(a.steps, 100);
        assert!(a.fused_s > 0.0 && a.contacts_s == 0.0);
        dem.set_split_phases(true);
        // An insertion re-evaluates the forces before the next step: booked as other work,
        // once, so that split mode books nothing as fused (it once went negative here).
        let far = dem.state().position.iter().map(|p| p.x).fold(0.0, f64::max) + 1e-3;
        dem.insert(&[NewParticle {
            id: 1_000_000,
            position: Vec3::new(far, 0.0, 0.0),
            velocity: Vec3::zeros(),
            radius: dem.state().radius[0],
        }])
        .unwrap();
        run_on(&mut dem, 1, 100);
        let b = dem.phase_times() - a;
        assert_eq!(b.steps, 100);
        assert!(b.contacts_s > 0.0 && b.walls_s > 0.0 && b.integration_s > 0.0);
        assert!(b.other_s > 0.0);
        assert_eq!(b.fused_s, 0.0);
    }

    #[test]
    fn history_survives_neighbour_rebuilds() {
        // A tiny skin rebuilds (and re-sorts) every few steps, a large one almost never: if the
        // tangential history were lost at a rebuild, the runs would part by far more than
        // round-off.
        let mut a = cluster(0.002e-3, 200);
        let mut b = cluster(0.2e-3, 200);
        a.advance(2e-8, 2000).unwrap();
        b.advance(2e-8, 2000).unwrap();
        println!(
            "builds: {} vs {}",
            a.neighbour_builds(),
            b.neighbour_builds()
        );
        assert!(a.neighbour_builds() > 5 * b.neighbour_builds().max(1));
        let (ra, rb) = (by_id(&a), by_id(&b));
        let mut worst: f64 = 0.0;
        for (x, y) in ra.iter().zip(&rb) {
            worst = worst
                .max((x.2 - y.2).norm())
                .max(((x.3 - y.3) * 0.165e-3).norm());
        }
        println!("largest velocity difference {worst:.3e} m/s");
        assert!(worst < 1e-9, "velocities differ by {worst} m/s");
    }

    /// The checkpoint's layout is tied to [`crate::run::checkpoint::FORMAT`]: a field added,
    /// removed or retyped in [`Checkpoint`] or the types it holds changes the bytes of a fixed
    /// state, and this test asks for the format to be bumped with it.
    #[test]
    fn the_checkpoint_layout_is_that_of_its_format() {
        let mut s = NativeDemSettings::new(material());
        s.walls = vec![Plane::new(Vec3::zeros(), Vec3::z(), "bottom")];
        s.sleep = Some(SleepSettings {
            speed: 1.0,
            time: 0.0,
            wake_tolerance: 0.05,
            wake_fluid_tolerance: 0.2,
        });
        let mut dem = NativeDem::new(s).unwrap();
        let r = 0.165e-3;
        let ps: Vec<NewParticle> = (0..3)
            .map(|k| NewParticle {
                id: k,
                position: Vec3::new(k as f64 * 1.9 * r, 0.0, 0.99 * r),
                velocity: Vec3::zeros(),
                radius: r,
            })
            .collect();
        dem.insert(&ps).unwrap();
        dem.advance(1e-9, 3).unwrap();
        dem.advance(1e-9, 3).unwrap();
        assert_eq!(dem.sleep_counts().unwrap().0, 3, "the fixed state sleeps");
        let dir = tempfile::tempdir().unwrap();
        dem.save_checkpoint(dir.path()).unwrap();
        let bytes = std::fs::read(dir.path().join(CHECKPOINT_FILE)).unwrap();
        let layout = (crate::run::checkpoint::FORMAT, bytes.len());
        assert_eq!(
            layout,
            (4, 1594),
            "the native DEM's checkpoint layout changed: bump checkpoint::FORMAT and record its new length here"
        );
        let mut back = NativeDem::new(dem.settings.clone()).unwrap();
        back.load_checkpoint(dir.path()).unwrap();
        assert_eq!(by_id(&back), by_id(&dem));
        let kept = |d: &NativeDem| {
            let (n, c) = d.sleep_counts().unwrap();
            (n, c.particle_steps, c.asleep_steps, c.skipped_rows)
        };
        assert_eq!(kept(&back), kept(&dem));
    }

    #[test]
    fn insert_and_remove_keep_order_and_reject_bad_ids() {
        let mut dem = cluster(0.02e-3, 50);
        dem.advance(2e-8, 10).unwrap();
        let before: Vec<u64> = dem.state().id.to_vec();
        let gone = [before[3], before[17]];
        dem.remove(&gone).unwrap();
        let after: Vec<u64> = dem.state().id.to_vec();
        let expected: Vec<u64> = before
            .iter()
            .copied()
            .filter(|i| !gone.contains(i))
            .collect();
        assert_eq!(after, expected);
        assert!(dem.remove(&[gone[0]]).is_err());
        let np = NewParticle {
            id: before[0],
            position: Vec3::new(1.0, 1.0, 1.0),
            velocity: Vec3::zeros(),
            radius: 1e-4,
        };
        assert!(dem.insert(&[np]).is_err());
        let fresh = NewParticle { id: 9999, ..np };
        dem.insert(&[fresh]).unwrap();
        assert_eq!(*dem.state().id.last().unwrap(), 9999);
        assert!(dem
            .set_coupling(&CouplingForces {
                drag_coefficient: vec![1.0; 3],
                ..Default::default()
            })
            .is_err());
        dem.advance(2e-8, 10).unwrap();
        assert_eq!(dem.state().len(), 49);
        assert!(dem.advance(f64::NAN, 1).is_err());
    }
}
