//! fracseal: unresolved CFD-DEM of lost-circulation material (LCM) sealing a drilling fracture.
//!
//! The layers point one way (see DESIGN.md in the shared folder):
//! - [`case`]: the case file, its defaults (the paper's baseline) and derived quantities;
//! - [`geometry`]: the wedge fracture and validation boxes as structured hex meshes, and the walls;
//! - [`physics`]: closure laws shared by every backend (contact, drag, reference formulas);
//! - [`fluid`]: the `FluidSolver` trait and its backends;
//! - [`particles`]: the `ParticleSolver` trait and its backends;
//! - [`coupling`]: the one coupler over both traits (void fraction, exchange, insertion, loop).
//! - [`io`]: files exchanged with external programs (OpenFOAM fields, ...);
//! - [`particles`]: the `ParticleSolver` trait and its backends.

pub mod analysis;
pub mod case;
pub mod coupling;
pub mod fluid;
pub mod geometry;
pub mod io;
pub mod particles;
pub mod physics;
pub mod validation;

/// Small 3-vectors: positions, velocities, forces (SI units).
pub type Vec3 = nalgebra::Vector3<f64>;
