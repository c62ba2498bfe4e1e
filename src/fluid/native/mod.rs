//! The native fluid solver: volume-averaged incompressible Navier-Stokes of CFDEM's "model A"
//! with PISO pressure-velocity coupling on the collocated structured hex mesh, discretised the
//! way OpenFOAM discretises it, so that an OpenFOAM solver with the same equations and schemes
//! gives the same cell values.
//!
//! # Equations (per CFD step, kinematic pressure p = p_rgh / rho inside)
//!
//! ```text
//! UEqn:  fvm::ddt(eps, U) - fvm::Sp(fvc::ddt(eps), U)
//!      + fvm::div(phi, U) - fvm::Sp(fvc::div(phi), U)
//!      - fvm::laplacian(nu*eps, U)
//!      + fvm::Sp(Ksl/rho, U)
//!     == Ksl/rho*Us                                   (part of UEqn, so H() carries it)
//! momentum predictor: solve(UEqn == -eps*fvc::grad(p))
//! PISO, nCorrectors times:
//!   rAU = 1/UEqn.A();  HbyA = rAU*UEqn.H()
//!   phiHbyA = fvc::flux(HbyA)
//!           + interpolate(rAU*eps^n/dt)*(phi^n/interpolate(eps^n) - fvc::flux(U^n))
//!                                                     (ddtCorr, coefficient 1, interstitial)
//!   solve(fvm::laplacian(fvc::interpolate(rAU*eps*eps), p)
//!         == fvc::div(fvc::interpolate(eps)*phiHbyA) + fvc::ddt(eps))
//!   phi = fvc::interpolate(eps)*phiHbyA - pEqn.flux()  (eps-weighted face flux)
//!   U = HbyA - eps*rAU*fvc::grad(p);  U.correctBoundaryConditions()
//! ```
//!
//! Decisions (the OpenFOAM backend must make the same ones):
//! - The viscous term is `-fvm::laplacian(nu*eps, U)` only; CFDEM's explicit transpose part
//!   `-fvc::div(nu*eps*dev2(T(fvc::grad(U))))` is left out (it vanishes for eps = 1 and constant
//!   nu, and it is a second explicit term to keep consistent).
//! - ddtCorr in phiHbyA with coefficient 1, on the interstitial face flux phi/eps_f, then
//!   weighted by eps_f (as cfdemSolverPiso applies it). It replaces the time part of the
//!   interpolated HbyA, interpolate(rAU eps^n/dt) interpolate(U^n) . S, by the same coefficient
//!   times the old interstitial face flux, so at a steady state the Rhie-Chow damping is
//!   that of the momentum matrix without its time diagonal (Choi 1999): it does not vanish
//!   as dt shrinks, and the steady state does not depend on the step. Without it the damping
//!   scales with rAU ~ dt/eps, and on wedges with few cells along x (the quick and CI cases:
//!   5) pressure and velocity decoupled into an odd-even ripple, the single-phase pressure
//!   difference 57 % above stock simpleFoam's. Applied to the eps-weighted flux instead, the
//!   correction would be a spurious source (eps_f - 1) U / dt wherever eps < 1. Stock
//!   `fvc::ddtCorr` scales it by 1 - |phi - U_f . S| / |phi|, which switches it off exactly
//!   where the fields decouple (stock pisoFoam still ripples there), and zeroes it on the
//!   inletOutlet outlet; here it is zero on the fixed-velocity patches (inlet, walls) only.
//! - Ksl/rho*Us sits in the UEqn source rather than in a separate `phi += rAUf*interpolate(Ksl/
//!   rho)*(interpolate(Us) & Sf)` as old CFDEM code has it.
//! - No under-relaxation (PISO), no non-orthogonal correction (see schemes).
//! - Time levels: eps^n is the void fraction of the previous step, eps^(n+1) the one passed to
//!   `step`; on the first step eps^n = eps^(n+1) (no volume source from the initial state).
//!
//! # Schemes (fvSchemes that reproduce this discretisation)
//!
//! ```text
//! ddtSchemes           { default Euler; }
//! gradSchemes          { default Gauss linear; }
//! divSchemes           { default none; div(phi,U) Gauss upwind; }
//! laplacianSchemes     { default Gauss linear uncorrected; }
//! interpolationSchemes { default linear; }
//! snGradSchemes        { default uncorrected; }
//! ```
//! - Convection: `Gauss upwind` ([`ConvectionScheme::Upwind`], the default). The production
//!   mesh has cell Peclet numbers up to ~300 along the fracture; upwind is bounded there, and
//!   its numerical diffusion along x (u dx / 2) acts on a flow whose x-curvature is tiny: the
//!   wedge's pressure drop is carried by the gradient across the aperture, and the momentum flux
//!   telescopes, so the inertia term is kept. [`ConvectionScheme::Linear`] (`Gauss linear`) is
//!   for cell Peclet numbers below 2 only.
//! - Laplacian: `Gauss linear uncorrected` (nonOrthDeltaCoeffs, no explicit correction). The
//!   wedge's faces are non-orthogonal by the half-taper slope 0.0033 (0.19 degrees); the
//!   correction's effect on the pressure drop is below 1e-5.
//! - Interpolation: linear, with OpenFOAM's weights from the face-normal distances.
//!
//! # Solvers (fvSolution)
//!
//! ```text
//! p      { solver PCG; preconditioner DIC; tolerance <pressure_tolerance>;
//!          relTol <pressure_rel_tol>; }
//! pFinal { $p; relTol 0; }
//! U    { solver PBiCGStab; preconditioner DILU; tolerance <momentum_tolerance>; relTol 0; }
//! PISO { nCorrectors 2; nNonOrthogonalCorrectors 0; momentumPredictor yes; }
//! ```
//! Tolerances are OpenFOAM's normalised L1 residuals. A solve that does not reach its
//! tolerance within `max_iterations` is an error, not a warning.
//!
//! # Known behaviour
//! - The steady state does not depend on the step: the quick case's single-phase pressure
//!   difference is 7,815 / 7,822 / 7,822 Pa at dt = 1e-4 / 1e-5 / 1e-6 s (stock simpleFoam on
//!   the same 5-cell mesh: 7,850 Pa at U relaxation 0.9), the default wedge's 29,719 Pa at
//!   1e-4 and 1e-5 s (tests/fluid_coarse_wedge.rs).
//! - Pseudo-time steps far above a cell's viscous time (dt nu / dy^2 >> 1) make 2-corrector
//!   PISO unstable (it degenerates into unrelaxed SIMPLE); steady runs with such steps need
//!   more correctors (the tests use 10). The production step (1e-5 s) is far inside the stable
//!   range with 2.
//! - No odd-even ripple along x on coarse meshes: the cell velocities follow stock
//!   simpleFoam's within 3 % from 5 cells along the wedge up (tests/fluid_coarse_wedge.rs).
//!
//! # Boundaries (DESIGN.md section 2)
//! - Inlet: fixedValue U = inlet_velocity; eps and p zeroGradient; the flux in is
//!   eps_P U_in . S.
//! - Outlet: p = 0 (fixedValue); U inletOutlet (zeroGradient where the flux leaves, 0 where it
//!   enters); eps zeroGradient.
//! - Wall: U = 0 with the half-cell wall gradient 1 / (n . (C_f - C_P)); p zeroGradient.
//!
//! Gravity drops out (p_rgh); `pressure()` returns p_rgh in Pa, `pressure_gradient()` its
//! Gauss linear gradient in Pa/m, `viscous_stress_divergence()` the explicit
//! `fvc::laplacian(mu, U)` (same face coefficients and wall gradients), N/m3.

mod fields;
pub mod linear;
mod p_eqn;
mod u_eqn;

use crate::fluid::{
    CouplingFields, FluidProbe, FluidProperties, FluidSolver, FluidStepReport, InletBoundary,
};
use crate::geometry::mesh::PatchKind;
use crate::geometry::Mesh;
use crate::Vec3;
use anyhow::{bail, ensure, Context, Result};
use fields::{Faces, State};
use linear::{Matrix7, Workspace};
use std::borrow::Cow;

/// A native fluid checkpoint: the fields with their old-time values and face fluxes, the
/// matrices and the solver work arrays (the linear solvers start from them), and the last
/// step's change: everything but the mesh and the settings, which the case gives.
#[derive(serde::Serialize, serde::Deserialize)]
struct Checkpoint<'a> {
    cells: usize,
    state: Cow<'a, State>,
    u_matrix: Cow<'a, Matrix7>,
    p_matrix: Cow<'a, Matrix7>,
    workspace: Cow<'a, Workspace>,
    last_change: f64,
}

/// Convection scheme for div(phi, U).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ConvectionScheme {
    /// `Gauss upwind`: bounded at any cell Peclet number.
    #[default]
    Upwind,
    /// `Gauss linear`: second order, for cell Peclet numbers below 2.
    Linear,
}

/// Numerical settings of the native solver.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NativeFluidSettings {
    /// PISO correctors per step (OpenFOAM nCorrectors).
    pub n_correctors: usize,
    /// Normalised residual the pressure solve must reach (every corrector).
    pub pressure_tolerance: f64,
    /// Relative reduction that ends the pressure solve of the non-final correctors (OpenFOAM
    /// `p { relTol }`; the final corrector uses `pFinal { relTol 0; }`). 0 solves every
    /// corrector to `pressure_tolerance`. Continuity is set by the final corrector alone.
    pub pressure_rel_tol: f64,
    /// Normalised residual the momentum predictor must reach.
    pub momentum_tolerance: f64,
    /// Iteration limit of every linear solve; reaching it is an error.
    pub max_iterations: usize,
    pub convection: ConvectionScheme,
}

impl Default for NativeFluidSettings {
    fn default() -> Self {
        NativeFluidSettings {
            n_correctors: 2,
            pressure_tolerance: 1e-10,
            pressure_rel_tol: 0.0,
            momentum_tolerance: 1e-9,
            max_iterations: 2000,
            convection: ConvectionScheme::Upwind,
        }
    }
}

/// The native volume-averaged PISO solver.
#[derive(Debug, Clone)]
pub struct NativeFluid {
    mesh: Mesh,
    props: FluidProperties,
    settings: NativeFluidSettings,
    faces: Faces,
    st: State,
    u_matrix: Matrix7,
    p_matrix: Matrix7,
    ws: Workspace,
    last_change: f64,
    /// The inlet's condition (the properties' velocity until the coupler sets it).
    inlet: InletBoundary,
}

/// The native solver with default settings as the coupler's [`FluidProbe`].
#[derive(Debug, Clone, Copy, Default)]
pub struct NativeProbe;

impl FluidProbe for NativeProbe {
    fn fresh(&self, mesh: Mesh, props: FluidProperties) -> Result<Box<dyn FluidSolver>> {
        Ok(Box::new(NativeFluid::new(
            mesh,
            props,
            NativeFluidSettings::default(),
        )?))
    }
}

/// Outcome of [`NativeFluid::run_to_steady`].
#[derive(Debug, Clone, Copy)]
pub struct SteadyReport {
    pub steps: usize,
    /// max |U^(n+1) - U^n| / max |U| of the last step.
    pub change: f64,
    pub last: FluidStepReport,
}

impl NativeFluid {
    pub fn new(mesh: Mesh, props: FluidProperties, settings: NativeFluidSettings) -> Result<Self> {
        ensure!(
            props.density.is_finite() && props.density > 0.0,
            "fluid density must be positive, got {}",
            props.density
        );
        ensure!(
            props.viscosity.is_finite() && props.viscosity > 0.0,
            "fluid viscosity must be positive, got {}",
            props.viscosity
        );
        ensure!(
            props.inlet_velocity.iter().all(|v| v.is_finite()),
            "inlet velocity must be finite"
        );
        ensure!(
            settings.n_correctors >= 1,
            "PISO needs at least one corrector"
        );
        ensure!(
            settings.pressure_tolerance > 0.0 && settings.momentum_tolerance > 0.0,
            "solver tolerances must be positive"
        );
        ensure!(
            (0.0..1.0).contains(&settings.pressure_rel_tol),
            "pressure_rel_tol must lie in [0, 1)"
        );
        ensure!(
            settings.max_iterations >= 1,
            "max_iterations must be at least 1"
        );
        ensure!(
            mesh.patches.iter().any(|p| p.kind == PatchKind::Outlet),
            "the native fluid solver needs an outlet patch (it fixes the pressure level)"
        );
        ensure!(
            mesh.cell_volumes.iter().all(|v| *v > 0.0),
            "the mesh has cells of non-positive volume"
        );
        let faces = Faces::new(&mesh);
        let n = mesh.n_cells();
        let st = State::new(n, &faces);
        let (nx, ny, nz) = (mesh.nx, mesh.ny, mesh.nz);
        Ok(NativeFluid {
            props,
            settings,
            faces,
            st,
            u_matrix: Matrix7::new(nx, ny, nz),
            p_matrix: Matrix7::new(nx, ny, nz),
            ws: Workspace::new(n),
            last_change: f64::INFINITY,
            inlet: InletBoundary::Velocity(props.inlet_velocity),
            mesh,
        })
    }

    pub fn settings(&self) -> &NativeFluidSettings {
        &self.settings
    }

    pub fn properties(&self) -> &FluidProperties {
        &self.props
    }

    /// Area-weighted mean p_rgh on the inlet patch faces minus that on the outlet's, Pa.
    /// The inlet's face values are the cells' (zeroGradient) at a velocity inlet and the set
    /// pressure at a pressure inlet; the outlet's are 0.
    pub fn inlet_outlet_pressure_difference(&self) -> f64 {
        let inlet_p = fields::inlet_pressure(self.inlet, self.props.density);
        let mean = |kind: PatchKind| {
            let (mut s, mut a) = (0.0, 0.0);
            for face in self.faces.boundary.iter().filter(|f| f.kind == kind) {
                let pb = match kind {
                    PatchKind::Outlet => 0.0,
                    PatchKind::Inlet => inlet_p.unwrap_or(self.st.p[face.cell]),
                    PatchKind::Wall => self.st.p[face.cell],
                };
                s += pb * face.mag_s;
                a += face.mag_s;
            }
            if a > 0.0 {
                s / a
            } else {
                0.0
            }
        };
        self.props.density * (mean(PatchKind::Inlet) - mean(PatchKind::Outlet))
    }

    /// eps-weighted volume flux through each internal face (owner to neighbour), m3/s.
    pub fn face_flux(&self) -> &[f64] {
        &self.st.phi
    }

    /// Steps with `fields` until max |dU| / max |U| over a step falls below `tol`. Returns
    /// an error when `max_steps` pass first.
    pub fn run_to_steady(
        &mut self,
        dt: f64,
        fields: &CouplingFields,
        tol: f64,
        max_steps: usize,
    ) -> Result<SteadyReport> {
        let mut last = FluidStepReport::default();
        let steady = crate::steady::run_to_steady(
            self,
            max_steps,
            1,
            |fluid, _| {
                last = fluid.step(dt, fields)?;
                Ok(())
            },
            |fluid| Ok(fluid.last_change),
            |change, _| change < tol,
        )?;
        if steady.settled {
            return Ok(SteadyReport {
                steps: steady.steps,
                change: steady.value,
                last,
            });
        }
        bail!(
            "no steady state after {max_steps} steps of {dt} s: relative velocity change {:.3e} \
             per step (tolerance {tol:.1e})",
            self.last_change
        )
    }

    fn check_fields(&self, dt: f64, fields: &CouplingFields) -> Result<()> {
        ensure!(
            dt.is_finite() && dt > 0.0,
            "time step must be positive, got {dt}"
        );
        fields.check(self.mesh.n_cells())
    }

    /// Explicit fvc::laplacian(mu, U) with the momentum equation's face coefficients, N/m3.
    fn update_outputs(&mut self) {
        let mu = self.props.viscosity;
        let rho = self.props.density;
        let st = &mut self.st;
        st.viscous.fill(Vec3::zeros());
        for f in &self.faces.internal {
            let g = mu * f.mag_s * f.delta_coeff * (st.u[f.neighbour] - st.u[f.owner]);
            st.viscous[f.owner] += g;
            st.viscous[f.neighbour] -= g;
        }
        for (b, f) in self.faces.boundary.iter().enumerate() {
            let ub = match (f.kind, self.inlet) {
                (PatchKind::Wall, _) => Vec3::zeros(),
                (PatchKind::Inlet, InletBoundary::Velocity(u)) => u,
                // zeroGradient: no viscous flux through the face.
                (PatchKind::Inlet, InletBoundary::Pressure(_)) => continue,
                (PatchKind::Outlet, _) if st.phi_b[b] >= 0.0 => continue,
                (PatchKind::Outlet, _) => Vec3::zeros(),
            };
            st.viscous[f.cell] += mu * f.mag_s * f.delta_coeff * (ub - st.u[f.cell]);
        }
        for c in 0..self.mesh.n_cells() {
            st.viscous[c] /= self.mesh.cell_volumes[c];
            st.p_pa[c] = rho * st.p[c];
            st.grad_p_pa[c] = rho * st.grad_p[c];
        }
    }
}

/// The file of a native fluid checkpoint.
const CHECKPOINT_FILE: &str = "native-fluid.bin";

impl FluidSolver for NativeFluid {
    fn name(&self) -> &'static str {
        "native"
    }

    fn checkpoints(&self) -> bool {
        true
    }

    /// The fields with their old-time values and face fluxes, the matrices and the solver
    /// work arrays (the linear solvers start from them): everything but the mesh and the
    /// settings, which the case gives.
    fn save_checkpoint(&mut self, dir: &std::path::Path) -> Result<()> {
        let state = Checkpoint {
            cells: self.mesh.n_cells(),
            state: Cow::Borrowed(&self.st),
            u_matrix: Cow::Borrowed(&self.u_matrix),
            p_matrix: Cow::Borrowed(&self.p_matrix),
            workspace: Cow::Borrowed(&self.ws),
            last_change: self.last_change,
        };
        crate::io::write_state(&dir.join(CHECKPOINT_FILE), &state)
    }

    fn load_checkpoint(&mut self, dir: &std::path::Path) -> Result<()> {
        let path = dir.join(CHECKPOINT_FILE);
        let c: Checkpoint = crate::io::read_state(&path)?;
        let n = c.cells;
        ensure!(
            n == self.mesh.n_cells() && c.state.u.len() == n,
            "{} holds a fluid of {n} cells; this case's mesh has {}",
            path.display(),
            self.mesh.n_cells()
        );
        self.st = c.state.into_owned();
        self.u_matrix = c.u_matrix.into_owned();
        self.p_matrix = c.p_matrix.into_owned();
        self.ws = c.workspace.into_owned();
        self.last_change = c.last_change;
        Ok(())
    }

    fn mesh(&self) -> &Mesh {
        &self.mesh
    }

    fn step(&mut self, dt: f64, fields: &CouplingFields) -> Result<FluidStepReport> {
        self.check_fields(dt, fields)?;
        if self.st.eps_old.is_none() {
            // First step: eps^n = eps^(n+1). This one allocation happens once.
            self.st.eps_old = Some(fields.void_fraction.clone());
        }
        // phi^n for ddtCorr (no allocation after the first step, or after a resume).
        self.st.phi_old.clone_from(&self.st.phi);
        self.st.phi_b_old.clone_from(&self.st.phi_b);
        let mesh = &self.mesh;
        let inputs = fields::StepInputs {
            mesh,
            faces: &self.faces,
            props: &self.props,
            settings: &self.settings,
            dt,
            fields,
            inlet: self.inlet,
        };
        u_eqn::assemble(&inputs, &mut self.st, &mut self.u_matrix);
        u_eqn::predict(
            mesh,
            &self.settings,
            fields,
            &mut self.st,
            &self.u_matrix,
            &mut self.ws,
        )?;
        let mut iterations = 0;
        for corr in 0..self.settings.n_correctors {
            iterations += p_eqn::correct(
                &inputs,
                &mut self.st,
                &self.u_matrix,
                &mut self.p_matrix,
                &mut self.ws,
                corr + 1 == self.settings.n_correctors,
            )
            .with_context(|| format!("PISO corrector {}", corr + 1))?;
        }

        // Fluxes through the patches and the volume balance of the step.
        let (mut inflow, mut outflow) = (0.0, 0.0);
        for (b, f) in self.faces.boundary.iter().enumerate() {
            match f.kind {
                PatchKind::Inlet => inflow -= self.st.phi_b[b],
                PatchKind::Outlet => outflow += self.st.phi_b[b],
                PatchKind::Wall => {}
            }
        }
        let eps_old = self.st.eps_old.as_mut().expect("set above");
        let mut storage = 0.0;
        for c in 0..mesh.n_cells() {
            storage += (fields.void_fraction[c] - eps_old[c]) * mesh.cell_volumes[c];
        }
        storage /= dt;
        let continuity_error = (inflow - outflow - storage).abs() / inflow.abs().max(1e-300);

        // Change over the step, then roll the time levels.
        let (mut du, mut umax) = (0.0f64, 0.0f64);
        for c in 0..mesh.n_cells() {
            du = du.max((self.st.u[c] - self.st.u_old[c]).norm());
            umax = umax.max(self.st.u[c].norm());
        }
        self.last_change = du / umax.max(1e-300);
        if !(self.last_change.is_finite() && self.st.p.iter().all(|p| p.is_finite())) {
            bail!("the fluid solution is not finite (dt = {dt} s)");
        }
        self.st.u_old.copy_from_slice(&self.st.u);
        eps_old.copy_from_slice(&fields.void_fraction);
        self.update_outputs();

        Ok(FluidStepReport {
            inlet_flow: inflow,
            outlet_flow: outflow,
            continuity_error,
            pressure_iterations: iterations,
        })
    }

    fn velocity(&self) -> &[Vec3] {
        &self.st.u
    }

    fn pressure(&self) -> &[f64] {
        &self.st.p_pa
    }

    fn pressure_gradient(&self) -> &[Vec3] {
        &self.st.grad_p_pa
    }

    fn viscous_stress_divergence(&self) -> &[Vec3] {
        &self.st.viscous
    }

    fn set_inlet(&mut self, inlet: InletBoundary) -> Result<()> {
        match inlet {
            InletBoundary::Velocity(u) => ensure!(
                u.iter().all(|x| x.is_finite()),
                "inlet velocity must be finite, got {u:?}"
            ),
            InletBoundary::Pressure(p) => {
                ensure!(p.is_finite(), "inlet pressure must be finite, got {p}")
            }
        }
        self.inlet = inlet;
        Ok(())
    }
}
