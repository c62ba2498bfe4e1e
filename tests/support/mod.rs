//! The one home of the integration tests' helpers (`mod support;` in a test file):
//! - here: the baseline particle material and radius;
//! - [`doubles`]: test doubles of the two solver traits;
//! - [`fluid`]: the native fluid tests' set-up;
//! - [`liggghts`]: starting LIGGGHTS, the impact and pour harnesses (against the trait);
//! - [`openfoam`]: the OpenFOAM tests' set-up;
//! - [`results`]: the `fracseal` binary and the cases folder for the CLI tests.
#![allow(dead_code, unused_imports)]

pub mod doubles;
pub mod fluid;
pub mod liggghts;
pub mod openfoam;
pub mod results;

use fracseal::physics::contact::Material;

/// The baseline material (the case file's defaults, the paper's Table 3).
pub fn baseline() -> Material {
    fracseal::case::Particles::default().material()
}

/// The baseline material with another restitution coefficient.
pub fn baseline_with_restitution(restitution: f64) -> Material {
    Material {
        restitution,
        ..baseline()
    }
}

/// Baseline particle radius, m (d = 0.33 mm; `Particles::default().radius()`).
pub const R: f64 = 0.165e-3;
