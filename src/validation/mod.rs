//! The validation suite of the paper's section 3.4 (DESIGN.md section 6), as library code so that
//! `fracseal validate` and the tests run the same set-ups:
//! - [`settling`]: single spheres settling in a 25 d x 25 d x 250 d box of fluid at rest, against
//!   the drag law's own terminal velocity and Concha's;
//! - [`ergun`]: a poured, frozen random bed of spheres in a duct, against the pressure gradient
//!   the drag law implies for the measured void fraction field and against Ergun;
//! - [`figures`]: the paper's Figs. 3 and 4 (simulated points on the reference curves).
//!
//! The set-ups take their backends from a [`Backends`] so that the command line can swap in
//! the external programs; [`NativeBackends`] is the built-in pair.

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
use anyhow::Result;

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
