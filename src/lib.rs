//! fracseal: unresolved CFD-DEM of lost-circulation material (LCM) sealing a drilling fracture.
//!
//! The layers point one way, bottom up:
//! - [`physics`]: closure laws shared by every backend (contact, drag, reference formulas);
//!   [`timing`]: the exchange counters of the external backends; [`steady`]: the one
//!   run-to-steady loop; [`wedge`]: the wedge's aperture formula;
//! - [`case`]: the case file, its defaults (the paper's baseline) and derived quantities;
//! - [`geometry`]: the wedge fracture and validation boxes as structured hex meshes, and the walls;
//! - [`io`]: file formats only (OpenFOAM fields, VTK, atomic writes);
//! - [`fluid`] and [`particles`]: the two solver traits and their backends;
//! - [`analysis`]: the sealing monitor and the time series (below the coupler), figures and
//!   comparisons of results folders;
//! - [`coupling`]: the one coupler over both traits (void fraction, exchange, insertion);
//! - [`run`]: the run loop, the backend factory, the results folder;
//! - [`validation`]: the paper's validation cases, on the same factory;
//! - [`bench`]: the benchmarks, on the same factory, as typed reports `fracseal bench` prints.

// Cell and particle loops index several arrays at one index, as the discretised equations
// read (`eps[c]`, `b[c]`, `x[c]`); an iterator over one of them would hide the others.
#![allow(clippy::needless_range_loop)]

pub mod analysis;
pub mod bench;
pub mod case;
pub mod coupling;
pub mod external;
pub mod fluid;
pub mod geometry;
pub mod io;
pub mod particles;
pub mod physics;
pub mod run;
pub mod steady;
pub mod sweep;
pub mod timing;
pub mod validation;
pub mod wedge;

/// Small 3-vectors: positions, velocities, forces (SI units).
pub type Vec3 = nalgebra::Vector3<f64>;
