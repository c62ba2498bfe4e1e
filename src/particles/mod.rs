//! The particle phase: the [`ParticleSolver`] trait the coupler drives, and its backends.
//!
//! The coupler owns insertion and removal: it tells the solver which particles to create and
//! which ids to delete, so every backend sees the same particle stream.

pub mod native;
pub mod packing;

use crate::Vec3;
pub use native::DemDiagnostics;

/// A particle the coupler asks the solver to create.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct NewParticle {
    /// Unique id, never reused in a run.
    pub id: u64,
    pub position: Vec3,
    pub velocity: Vec3,
    pub radius: f64,
    /// The blend component (material) it is made of: an index into the run's materials
    /// (0 for a case of one material).
    pub component: u8,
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
    /// Each particle's blend component; empty: every particle is of component 0.
    pub component: &'a [u8],
}

impl ParticleState<'_> {
    /// Particle i's blend component (0 where the state lists none: one material).
    pub fn component_of(&self, i: usize) -> u8 {
        self.component.get(i).copied().unwrap_or(0)
    }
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

/// What an external particle program reports ([`ParticleSolver::external`]).
#[derive(Debug, Clone, Default)]
pub struct ExternalReport {
    /// The program's version as it reports it (None where it did not).
    pub version: Option<String>,
    /// Time spent on the exchange with it.
    pub exchange: crate::timing::ExchangeTiming,
}

/// A particle backend: what the coupler drives (insert, remove, set_coupling, advance, state,
/// checkpoints), and the backend's reports beside it.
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

    // What a backend reports beside its state, for the outputs and the measurements; the
    // coupler reads none of it.

    /// The native DEM's report on its inside: per-particle contact and fluid forces, phase
    /// times, contact and sleep counts, the energy ledger (None for the other backends).
    fn diagnostics(&self) -> Option<DemDiagnostics<'_>> {
        None
    }
    /// Keep the contact energy ledger from now on, from zero (`on`), or stop; false where
    /// the backend keeps none (the native DEM does: its sums are in
    /// [`DemDiagnostics::energy_ledger`]).
    fn set_energy_ledger(&mut self, _on: bool) -> bool {
        false
    }
    /// An external program's report: its version and the time of the exchange with it (None
    /// for the native DEM).
    fn external(&self) -> Option<ExternalReport> {
        None
    }
}

/// The neighbour skin of both particle backends, in particle diameters (of a blend, in D50 by
/// volume: one length for every pair, as the list needs) (0.033 mm at the
/// baseline's 0.33 mm). A numerical setting, not physics: a thinner skin screens fewer pairs
/// that do not touch, and the list is rebuilt when a particle has moved half of it. 0.1 d is
/// where a thinner skin stopped paying on both backends, on a sealed and on a flowing state
/// of the paper's fracture (BENCHMARKS.md, "a thinner neighbour skin"): where particles
/// flow the list is rebuilt more often, which the screening saves several times over; a
/// seal barely moves.
pub const SKIN_PER_DIAMETER: f64 = 0.1;

/// What both particle backends take from a case, read in one place: the material, the
/// friction coefficients (particle-particle and particle-wall), rolling friction, gravity
/// (down z) and the neighbour skin.
#[derive(Debug, Clone, PartialEq)]
pub struct DemCase {
    pub material: crate::physics::contact::Material,
    pub friction: f64,
    pub wall_friction: f64,
    pub rolling_friction: f64,
    pub gravity: Vec3,
    pub skin: f64,
    /// Resting particles sleep (native DEM only), with these thresholds; None: off.
    pub sleep: Option<native::SleepSettings>,
    /// A blend's materials, or walls of their own material: every pair's properties; None:
    /// one material, the fields above.
    pub blend: Option<crate::physics::materials::MaterialTable>,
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
            skin: SKIN_PER_DIAMETER * p.median_diameter(),
            sleep: p.sleep.then_some(native::SleepSettings {
                speed: p.sleep_speed,
                time: p.sleep_time,
                wake_tolerance: p.wake_tolerance,
                wake_fluid_tolerance: p.wake_fluid_tolerance,
                near_limit_sleeps: p.sleep_near_limit == crate::case::NearLimit::Margin,
            }),
            blend: case.has_own_materials().then(|| case.materials()),
        }
    }
}

pub mod liggghts;
