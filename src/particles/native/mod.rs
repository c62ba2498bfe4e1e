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

mod checkpoint;
mod contact;
mod coupling;
mod diagnostics;
mod energy;
mod integrate;
mod neighbours;
mod phase_times;
mod settings;
mod sleep;
mod state;
mod step;
#[cfg(test)]
mod testing;

use crate::particles::{CouplingForces, NewParticle, ParticleSolver, ParticleState};
use crate::Vec3;
use anyhow::{bail, ensure, Result};
use contact::{Laws, PairBuffer, Walls};
pub use diagnostics::DemDiagnostics;
pub use energy::EnergyLedger;
use integrate::Kick;
use neighbours::NeighbourList;
pub use phase_times::PhaseTimes;
pub use settings::NativeDemSettings;
use sleep::Sleep;
pub use sleep::{SleepCounts, SleepSettings, COULOMB_FRACTION};
use state::Particles;
use std::collections::HashSet;

/// Below this many particles every pass runs serially on the calling thread.
pub const PARALLEL_MIN: usize = 2048;

/// The native DEM solver.
#[derive(Debug, Clone)]
pub struct NativeDem {
    settings: NativeDemSettings,
    /// The contact law of every pair of materials and of each on the walls.
    laws: Laws,
    /// Each material's density, kg/m3.
    densities: Vec<f64>,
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
        let materials = settings.materials();
        let laws = Laws::new(&materials);
        let densities = materials.materials.iter().map(|m| m.density).collect();
        let p = Particles {
            n_walls: settings.walls.len(),
            ..Default::default()
        };
        Ok(NativeDem {
            sleep: settings.sleep.map(Sleep::new),
            walls: Walls::new(&settings.walls),
            settings,
            densities,
            laws,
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
}

impl ParticleSolver for NativeDem {
    fn name(&self) -> &'static str {
        "native"
    }

    fn checkpoints(&self) -> bool {
        true
    }

    /// The raw state, nothing rebuilt (checkpoint.rs).
    fn save_checkpoint(&mut self, dir: &std::path::Path) -> Result<()> {
        self.write_checkpoint(dir)
    }

    fn load_checkpoint(&mut self, dir: &std::path::Path) -> Result<()> {
        self.read_checkpoint(dir)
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
        let n_materials = self.densities.len();
        for np in particles {
            ensure!(
                (np.component as usize) < n_materials,
                "particle {}: component {} of {n_materials}",
                np.id,
                np.component
            );
        }
        for np in particles {
            let rho = self.densities[np.component as usize];
            self.p.push(
                np.id,
                np.position,
                np.velocity,
                np.radius,
                rho,
                np.component,
            );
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
        self.apply_coupling(forces)
    }

    fn advance(&mut self, dt: f64, steps: usize) -> Result<()> {
        self.advance_steps(dt, steps)
    }

    fn state(&self) -> ParticleState<'_> {
        ParticleState {
            component: &self.p.component,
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

    fn diagnostics(&self) -> Option<DemDiagnostics<'_>> {
        Some(DemDiagnostics::of(self))
    }
}

#[cfg(test)]
mod tests {
    use super::testing::cluster;
    use super::*;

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
            component: 0,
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
