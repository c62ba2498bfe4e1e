//! The validation suite of the paper's section 3.4 (DESIGN.md section 6), as library code so that
//! `fracseal validate` and the tests run the same set-ups:
//! - [`settling`]: single spheres settling in a 25 d x 25 d x 250 d box of fluid at rest, against
//!   the drag law's own terminal velocity and Concha's;
//! - [`ergun`]: a poured, frozen random bed of spheres in a duct, against the pressure gradient
//!   the drag law implies for the measured void fraction field and against Ergun;
//! - [`figures`]: the paper's Figs. 3 and 4 (simulated points on the reference curves).
//!
//! The set-ups take their backends from a [`Backends`] so that the command line can swap in
//! the external programs; [`NativeBackends`] is the built-in pair, [`SelectedBackends`] any pair
//! (`fracseal validate --fluid openfoam --particles liggghts`).

pub mod ergun;
pub mod figures;
pub mod settling;

use crate::case::Case;
use crate::fluid::native::{NativeFluid, NativeFluidSettings};
use crate::fluid::{FluidProperties, FluidSolver};
use crate::geometry::walls::box_walls;
use crate::geometry::Mesh;
use crate::particles::native::{NativeDem, NativeDemSettings};
use crate::particles::ParticleSolver;
use crate::Vec3;
use anyhow::{Context, Result};
use std::path::PathBuf;

/// Builds the two solvers of a validation run on a box.
pub trait Backends {
    /// A fluid solver on `mesh` (a box mesh) with `props`.
    fn fluid(
        &self,
        case: &Case,
        mesh: Mesh,
        props: FluidProperties,
    ) -> Result<Box<dyn FluidSolver>>;
    /// A particle solver for the case's material, friction and gravity (along -z), with the
    /// six walls of the box [origin, origin + size] and the DEM step `dem_step`.
    fn particles(
        &self,
        case: &Case,
        origin: Vec3,
        size: Vec3,
        dem_step: f64,
    ) -> Result<Box<dyn ParticleSolver>>;
}

/// The native fluid and the native DEM.
pub struct NativeBackends;

impl Backends for NativeBackends {
    fn fluid(
        &self,
        _case: &Case,
        mesh: Mesh,
        props: FluidProperties,
    ) -> Result<Box<dyn FluidSolver>> {
        Ok(Box::new(NativeFluid::new(
            mesh,
            props,
            NativeFluidSettings::default(),
        )?))
    }

    fn particles(
        &self,
        case: &Case,
        origin: Vec3,
        size: Vec3,
        _dem_step: f64,
    ) -> Result<Box<dyn ParticleSolver>> {
        let mut s = NativeDemSettings::from_case(case);
        s.walls = box_walls(origin, size);
        Ok(Box::new(NativeDem::new(s)?))
    }
}

/// Any pair: the native fluid or OpenFOAM's fracsealFoam, the native DEM or LIGGGHTS (closed
/// box walls). The external programs run in `dir/openfoam` and `dir/liggghts`, one run at a
/// time: each new run replaces the previous run's folder (the set-ups drop a run's solvers
/// before they build the next).
#[derive(Debug, Clone)]
pub struct SelectedBackends {
    pub openfoam: bool,
    pub liggghts: bool,
    pub dir: PathBuf,
}

/// The output interval of the validation's OpenFOAM cases: they read nothing but the exchange
/// fields, so no full-field folders are written before the end.
const NO_FIELD_OUTPUT: f64 = 1e30;

impl Backends for SelectedBackends {
    fn fluid(
        &self,
        case: &Case,
        mesh: Mesh,
        props: FluidProperties,
    ) -> Result<Box<dyn FluidSolver>> {
        if !self.openfoam {
            return NativeBackends.fluid(case, mesh, props);
        }
        use crate::fluid::openfoam::{OpenFoamFluid, Timeouts};
        let of = self.dir.join("openfoam");
        if of.exists() {
            std::fs::remove_dir_all(&of)
                .with_context(|| format!("cannot remove the previous run's {}", of.display()))?;
        }
        let mut case = case.clone();
        case.output.field_interval = NO_FIELD_OUTPUT;
        let fluid = OpenFoamFluid::on_mesh(
            &case,
            mesh,
            props,
            "fracseal validate",
            &self.dir,
            Timeouts::uniform(case.external.timeout_s),
        )
        .context("starting the openfoam fluid backend (scripts/setup-openfoam.sh installs it)")?;
        Ok(Box::new(fluid))
    }

    fn particles(
        &self,
        case: &Case,
        origin: Vec3,
        size: Vec3,
        dem_step: f64,
    ) -> Result<Box<dyn ParticleSolver>> {
        if !self.liggghts {
            return NativeBackends.particles(case, origin, size, dem_step);
        }
        use crate::particles::liggghts::{LiggghtsSolver, Options, Setup};
        let p = &case.particles;
        let setup = Setup::closed_box(
            origin,
            size,
            p.material(),
            p.friction,
            p.friction,
            Vec3::new(0.0, 0.0, -case.fluid.gravity),
            dem_step,
            p.diameter,
        );
        let dir = self.dir.join("liggghts");
        Ok(Box::new(
            LiggghtsSolver::start(&setup, &dir, Options::default())
                .context("starting LIGGGHTS (scripts/setup-liggghts.sh installs it)")?,
        ))
    }
}

/// The fluid properties of a case (gravity down z, inlet velocity along x).
pub fn fluid_properties(case: &Case) -> FluidProperties {
    FluidProperties {
        density: case.fluid.density,
        viscosity: case.fluid.viscosity,
        inlet_velocity: Vec3::new(case.inlet.velocity, 0.0, 0.0),
        gravity: Vec3::new(0.0, 0.0, -case.fluid.gravity),
    }
}

/// 100 (a / b - 1).
pub fn percent(a: f64, b: f64) -> f64 {
    100.0 * (a / b - 1.0)
}
