//! The validation suite of the paper's section 3.4 (DESIGN.md section 6), as library code so that
//! `fracseal validate` and the tests run the same set-ups:
//! - [`settling`]: single spheres settling in a 25 d x 25 d x 250 d box of fluid at rest, against
//!   the drag law's own terminal velocity and Concha's;
//! - [`ergun`]: a poured, frozen random bed of spheres in a duct, against the pressure gradient
//!   the drag law implies for the measured void fraction field and against Ergun;
//! - [`figures`]: the paper's Figs. 3 and 4 (simulated points on the reference curves).
//!
//! The set-ups take their solvers from the one backend factory, [`crate::run::Backends`], so
//! that the command line can swap in the external programs (`fracseal validate --fluid
//! openfoam --particles liggghts`); [`crate::run::Backends::native`] is the built-in pair.

pub mod ergun;
pub mod figures;
pub mod settling;

/// 100 (a / b - 1).
pub fn percent(a: f64, b: f64) -> f64 {
    100.0 * (a / b - 1.0)
}
