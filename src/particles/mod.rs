//! The particle phase: the [`ParticleSolver`] trait the coupler drives, and its backends.
//!
//! The coupler owns insertion and removal: it tells the solver which particles to create and
//! which ids to delete, so every backend sees the same particle stream.

pub mod native;
pub mod packing;

use crate::Vec3;

/// A particle the coupler asks the solver to create.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct NewParticle {
    /// Unique id, never reused in a run.
    pub id: u64,
    pub position: Vec3,
    pub velocity: Vec3,
    pub radius: f64,
}

/// A read-only view of the particle state, in the solver's current order. The order stays
/// fixed between one `advance` and the next, so per-particle arrays passed to
/// [`ParticleSolver::set_coupling`] use the order of the last `state()`.
#[derive(Debug, Clone, Copy)]
pub struct ParticleState<'a> {
    pub id: &'a [u64],
    pub position: &'a [Vec3],
    pub velocity: &'a [Vec3],
    pub omega: &'a [Vec3],
    pub radius: &'a [f64],
}

impl ParticleState<'_> {
    pub fn len(&self) -> usize {
        self.id.len()
    }
    pub fn is_empty(&self) -> bool {
        self.id.is_empty()
    }
}

/// Per-particle coupling forces, in the order of the last `state()`.
///
/// At every DEM sub-step the solver applies `drag_coefficient * (fluid_velocity - v) +
/// explicit_force`, with the particle's current v: the semi-implicit drag of DESIGN.md
/// section 3.
#[derive(Debug, Clone, Default, serde::Serialize, serde::Deserialize)]
pub struct CouplingForces {
    /// K_i, kg/s.
    pub drag_coefficient: Vec<f64>,
    /// u_i, the fluid velocity at the particle, m/s.
    pub fluid_velocity: Vec<Vec3>,
    /// Explicit force held fixed over the sub-steps (pressure gradient, viscous), N.
    pub explicit_force: Vec<Vec3>,
}

/// A particle backend.
pub trait ParticleSolver {
    /// "native" or "liggghts".
    fn name(&self) -> &'static str;
    /// Create particles (between advances).
    fn insert(&mut self, particles: &[NewParticle]) -> anyhow::Result<()>;
    /// Delete particles by id (between advances).
    fn remove(&mut self, ids: &[u64]) -> anyhow::Result<()>;
    /// Set the coupling forces for the next advance.
    fn set_coupling(&mut self, forces: &CouplingForces) -> anyhow::Result<()>;
    /// Advance `steps` DEM steps of `dt` seconds.
    fn advance(&mut self, dt: f64, steps: usize) -> anyhow::Result<()>;
    fn state(&self) -> ParticleState<'_>;
    /// Per particle, in the order of `state()`: the contact and wall force of the last force
    /// evaluation, N (None where the backend does not expose it: LIGGGHTS).
    fn contact_force(&self) -> Option<&[Vec3]> {
        None
    }
    /// Per particle: the fluid's force at the particle's current velocity, K (u - v) + F, N,
    /// from the coupling forces last set (None where the backend does not expose it).
    fn fluid_force(&self) -> Option<Vec<Vec3>> {
        None
    }
    /// Seconds in the DEM's own phases so far, named (empty where the backend does not time
    /// them), and its particle-particle and particle-wall contacts now.
    fn dem_phases(&self) -> Vec<(&'static str, f64)> {
        Vec::new()
    }
    fn contact_counts(&self) -> Option<(usize, usize)> {
        None
    }
    /// Sleeping (the native DEM, where it is on): particles asleep now and the sub-step
    /// counts so far (None where the backend does not sleep).
    fn sleep_counts(&self) -> Option<(usize, native::SleepCounts)> {
        None
    }
    /// Per particle, in the order of `state()`: whether it is asleep (None where the backend
    /// cannot sleep; the native DEM answers with sleeping off too, all false).
    fn asleep(&self) -> Option<Vec<bool>> {
        None
    }
    /// Keep the contact energy ledger from now on, from zero (`on`), or stop; false where
    /// the backend keeps none (the native DEM does: `native::EnergyLedger`).
    fn set_energy_ledger(&mut self, _on: bool) -> bool {
        false
    }
    /// The ledger's sums since it was switched on.
    fn energy_ledger(&self) -> Option<native::EnergyLedger> {
        None
    }
    /// The external program's version as it reports it (None for the native DEM).
    /// Whether [`ParticleSolver::save_checkpoint`] works on this backend.
    fn checkpoints(&self) -> bool {
        false
    }
    /// Write the solver's whole state into the folder `dir` (it exists and is empty): the
    /// particle order, positions, velocities, spins, the neighbour list with its contact
    /// histories, the wall histories and reference positions, the forces carried between
    /// advances (DESIGN.md section 5).
    fn save_checkpoint(&mut self, dir: &std::path::Path) -> anyhow::Result<()> {
        let _ = dir;
        anyhow::bail!(
            "the {} particle backend cannot write checkpoints",
            self.name()
        )
    }
    /// Restore what [`ParticleSolver::save_checkpoint`] wrote, into a solver made for the
    /// same case.
    fn load_checkpoint(&mut self, dir: &std::path::Path) -> anyhow::Result<()> {
        let _ = dir;
        anyhow::bail!(
            "the {} particle backend cannot resume from checkpoints",
            self.name()
        )
    }
    fn version(&self) -> Option<String> {
        None
    }
    /// Time spent on the exchange with an external program (None for the native DEM).
    fn exchange_timing(&self) -> Option<crate::timing::ExchangeTiming> {
        None
    }
}

/// The neighbour skin of both particle backends, in particle diameters (0.033 mm at the
/// baseline's 0.33 mm). A numerical setting, not physics: a thinner skin screens fewer pairs
/// that do not touch, and the list is rebuilt when a particle has moved half of it. At 0.1 d
/// the native DEM ran 10-15 % faster than at 0.3 d on a sealed and on a flowing state of the
/// paper's fracture, LIGGGHTS 7 % faster on the sealed one, and under 0.1 d there was little
/// more to gain (BENCHMARKS.md, "2026-12-17 (tenth session)"). The list is rebuilt more
/// often where particles flow (the builds' share of a flowing state's step rose from about
/// 4.5 % to 8 %), less often than the screening saves; a seal barely moves.
pub const SKIN_PER_DIAMETER: f64 = 0.1;

/// What both particle backends take from a case, read in one place: the material, the
/// friction coefficients (particle-particle and particle-wall), rolling friction, gravity
/// (down z) and the neighbour skin.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DemCase {
    pub material: crate::physics::contact::Material,
    pub friction: f64,
    pub wall_friction: f64,
    pub rolling_friction: f64,
    pub gravity: Vec3,
    pub skin: f64,
    /// Resting particles sleep (native DEM only), with these thresholds; None: off.
    pub sleep: Option<native::SleepSettings>,
}

impl DemCase {
    pub fn of(case: &crate::case::Case) -> DemCase {
        let p = &case.particles;
        DemCase {
            material: p.material(),
            friction: p.friction,
            wall_friction: p.wall_friction,
            rolling_friction: p.rolling_friction,
            gravity: Vec3::new(0.0, 0.0, -case.fluid.gravity),
            skin: SKIN_PER_DIAMETER * p.diameter,
            sleep: p.sleep.then_some(native::SleepSettings {
                speed: p.sleep_speed,
                time: p.sleep_time,
                wake_tolerance: p.wake_tolerance,
                wake_fluid_tolerance: p.wake_fluid_tolerance,
            }),
        }
    }
}

pub mod liggghts;
