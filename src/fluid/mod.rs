//! The fluid phase: the [`FluidSolver`] trait the coupler drives, and its backends.
//!
//! Every backend solves the volume-averaged incompressible Navier-Stokes equations of CFDEM's
//! "model A" (DESIGN.md section 3) for the dynamic pressure p_rgh = p - rho g.x:
//!
//! - d(eps)/dt + div(eps u) = 0
//! - d(eps u)/dt + div(eps u u) = -eps grad(p_rgh)/rho - Ksl/rho (u - Us) + div(eps nu grad u)
//!
//! Gravity drops out of the fluid equations for a constant-density fluid; the particles get
//! grad p = grad p_rgh + rho g, which carries buoyancy.
//!
//! Units at this interface are SI and dynamic: pressures in Pa, Ksl in kg m^-3 s^-1.

pub mod native;
pub mod openfoam;

use crate::case::Case;
use crate::geometry::Mesh;
use crate::Vec3;

/// Per-cell fields the coupler hands the fluid solver each coupling step.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct CouplingFields {
    /// Void fraction eps (fluid volume fraction), clamped below by the coupler.
    pub void_fraction: Vec<f64>,
    /// Momentum exchange coefficient Ksl, kg m^-3 s^-1: the drag per unit volume on the fluid
    /// is Ksl (u - Us).
    pub ksl: Vec<f64>,
    /// Drag-weighted mean particle velocity Us in the cell, m/s.
    pub us: Vec<Vec3>,
}

impl CouplingFields {
    /// The one check of the fields a fluid backend is handed: one value per cell of each
    /// field, eps in (0, 1], Ksl finite and non-negative, Us finite. Every backend calls it
    /// before its step.
    pub fn check(&self, n_cells: usize) -> anyhow::Result<()> {
        let n = n_cells;
        for (name, len) in [
            ("void fraction", self.void_fraction.len()),
            ("Ksl", self.ksl.len()),
            ("Us", self.us.len()),
        ] {
            anyhow::ensure!(
                len == n,
                "the {name} field has {len} values, the mesh has {n} cells"
            );
        }
        if let Some(c) = self
            .void_fraction
            .iter()
            .position(|e| !(e.is_finite() && *e > 0.0 && *e <= 1.0))
        {
            anyhow::bail!(
                "void fraction {} in cell {c} is outside (0, 1]",
                self.void_fraction[c]
            );
        }
        if let Some(c) = self.ksl.iter().position(|k| !(k.is_finite() && *k >= 0.0)) {
            anyhow::bail!("Ksl {} in cell {c} is negative or not finite", self.ksl[c]);
        }
        if let Some(c) = self
            .us
            .iter()
            .position(|u| !u.iter().all(|x| x.is_finite()))
        {
            anyhow::bail!("particle velocity Us in cell {c} is not finite");
        }
        Ok(())
    }

    /// Clear fluid: eps = 1, no particles.
    pub fn clear(n_cells: usize) -> Self {
        CouplingFields {
            void_fraction: vec![1.0; n_cells],
            ksl: vec![0.0; n_cells],
            us: vec![Vec3::zeros(); n_cells],
        }
    }
}

/// The inlet patch's condition for the next fluid step. The coupler sets it before every
/// step from the case's `[inlet] mode` (`coupling::inlet`); both backends apply it the same
/// way (src/fluid/native/mod.rs, Boundaries).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum InletBoundary {
    /// U fixedValue: the interstitial velocity, m/s; p_rgh zeroGradient. The flux in is
    /// eps_P U . S.
    Velocity(Vec3),
    /// p_rgh fixedValue: the dynamic pressure on the inlet faces over the outlet's, Pa; U
    /// zeroGradient (either way through the face).
    Pressure(f64),
}

/// Physical settings of a fluid solve.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FluidProperties {
    /// Density, kg/m3.
    pub density: f64,
    /// Dynamic viscosity, Pa s.
    pub viscosity: f64,
    /// Interstitial velocity on the inlet patch, m/s.
    pub inlet_velocity: Vec3,
    /// Gravity vector, m/s2 (only the particles' grad p uses it).
    pub gravity: Vec3,
}

impl FluidProperties {
    /// The fluid of a case: its density and viscosity, the inlet velocity along x, gravity
    /// down z.
    pub fn of_case(case: &Case) -> Self {
        FluidProperties {
            density: case.fluid.density,
            viscosity: case.fluid.viscosity,
            inlet_velocity: Vec3::new(case.inlet.velocity, 0.0, 0.0),
            gravity: Vec3::new(0.0, 0.0, -case.fluid.gravity),
        }
    }
}

/// Makes fresh fluid solvers for the coupler's side measurements (the self-response of a
/// cell, `coupling/self_response.rs`). The backend factory chooses which solver answers; the
/// coupler names none.
pub trait FluidProbe: Send + Sync + std::fmt::Debug {
    /// A new solver on `mesh` with `props`, at rest.
    fn fresh(&self, mesh: Mesh, props: FluidProperties) -> anyhow::Result<Box<dyn FluidSolver>>;
}

/// What one fluid step reports.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct FluidStepReport {
    /// Fluid volume flux in through the inlet patch, sum of eps_f u_f . S_f, m3/s.
    pub inlet_flow: f64,
    /// Fluid volume flux out through the outlet patch, m3/s.
    pub outlet_flow: f64,
    /// Relative continuity error of the step: |in - out - d/dt sum(eps V)| / max(in, tiny),
    /// with eps at the new and old time levels of this step.
    pub continuity_error: f64,
    /// Pressure solver iterations summed over the correctors.
    pub pressure_iterations: usize,
}

/// A fluid backend. The coupler calls `step` once per coupling step, then reads the fields.
pub trait FluidSolver {
    /// "native" or "openfoam".
    fn name(&self) -> &'static str;
    fn mesh(&self) -> &Mesh;
    /// Advance one CFD step of `dt` seconds with the particles' eps, Ksl and Us.
    fn step(&mut self, dt: f64, fields: &CouplingFields) -> anyhow::Result<FluidStepReport>;
    /// Interstitial fluid velocity u per cell, m/s.
    fn velocity(&self) -> &[Vec3];
    /// Dynamic pressure p_rgh per cell, Pa.
    fn pressure(&self) -> &[f64];
    /// grad p_rgh per cell, Pa/m.
    fn pressure_gradient(&self) -> &[Vec3];
    /// div(tau) per cell (the viscous stress divergence of the interstitial flow), N/m3.
    fn viscous_stress_divergence(&self) -> &[Vec3];
    /// The inlet condition from the next step on (until set again). A backend whose case
    /// fixes the inlet's boundary type (OpenFOAM) refuses the other type with an error.
    fn set_inlet(&mut self, inlet: InletBoundary) -> anyhow::Result<()>;
    /// Whether [`FluidSolver::save_checkpoint`] works on this backend.
    fn checkpoints(&self) -> bool {
        false
    }
    /// Write the solver's whole state into the folder `dir` (it exists and is empty): what the
    /// next step depends on, old-time fields and face fluxes included (DESIGN.md section 5).
    fn save_checkpoint(&mut self, dir: &std::path::Path) -> anyhow::Result<()> {
        let _ = dir;
        anyhow::bail!("the {} fluid backend cannot write checkpoints", self.name())
    }
    /// Restore what [`FluidSolver::save_checkpoint`] wrote, into a solver made for the same
    /// case.
    fn load_checkpoint(&mut self, dir: &std::path::Path) -> anyhow::Result<()> {
        let _ = dir;
        anyhow::bail!(
            "the {} fluid backend cannot resume from checkpoints",
            self.name()
        )
    }
    /// The external program's version as it reports it (None for the native solver).
    fn version(&self) -> Option<String> {
        None
    }
    /// Time spent on the exchange with an external program (None for the native solver).
    fn exchange_timing(&self) -> Option<crate::timing::ExchangeTiming> {
        None
    }
}
