//! OpenFOAM field files: volScalarField and volVectorField, ASCII or binary.
//!
//! What is written (and what OpenFOAM v1912 reads back, DESIGN.md appendix):
//!
//! ```text
//! FoamFile { version 2.0; format binary; arch "LSB;label=32;scalar=64";
//!            class volScalarField; location "0.001"; object voidfraction; }
//! dimensions      [0 0 0 0 0 0 0];
//! internalField   nonuniform List<scalar> 650 (<650 raw little-endian doubles>);
//! boundaryField { ".*" { type zeroGradient; } }
//! ```
//!
//! In ASCII the list holds one value per line (vectors as `(x y z)`) with 17 significant
//! digits, so both formats carry every bit of a double. Files are written atomically: a
//! temporary file beside the target, then a rename, so a reader never sees half a file.
//!
//! The reader takes what OpenFOAM writes: either format, `uniform` values, lists written as
//! `N{value}` (OpenFOAM's short form for a uniform list in ASCII), comments. It reads the
//! header, `dimensions` and `internalField` and ignores the boundary field.

mod labels;
mod read;
mod scanner;
mod write;

pub use labels::{parse_label_list, read_label_list};
pub use read::{parse_field, read_field, read_scalar_field, read_vector_field};
pub use write::{
    write_scalar_field, write_scalar_field_with, write_vector_field, write_vector_field_with,
};

use crate::Vec3;

/// How the list of values is stored.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    Ascii,
    Binary,
}

/// The values of a field's internalField.
#[derive(Debug, Clone, PartialEq)]
pub enum Values {
    Scalars(Vec<f64>),
    Vectors(Vec<Vec3>),
}

/// A field file as read: header entries, dimensions and the cell values.
#[derive(Debug, Clone, PartialEq)]
pub struct FieldFile {
    pub format: Format,
    /// `volScalarField` or `volVectorField`.
    pub class: String,
    pub object: String,
    /// The seven SI exponents [kg m s K mol A cd].
    pub dimensions: [f64; 7],
    /// `internalField uniform V`, or a list written `N{V}`: `values` holds the one value (a
    /// forged `N` allocates nothing).
    pub uniform: bool,
    /// The list size the file states (`None` for `uniform V`).
    pub size: Option<usize>,
    pub values: Values,
}

/// Dimensions of the exchanged fields.
pub mod dims {
    pub const NONE: [f64; 7] = [0.0; 7];
    /// Ksl, kg m^-3 s^-1.
    pub const KSL: [f64; 7] = [1.0, -3.0, -1.0, 0.0, 0.0, 0.0, 0.0];
    /// Velocity, m/s.
    pub const VELOCITY: [f64; 7] = [0.0, 1.0, -1.0, 0.0, 0.0, 0.0, 0.0];
    /// Kinematic pressure, m2/s2.
    pub const KINEMATIC_PRESSURE: [f64; 7] = [0.0, 2.0, -2.0, 0.0, 0.0, 0.0, 0.0];
    /// Acceleration (kinematic pressure gradient, kinematic stress divergence), m/s2.
    pub const ACCELERATION: [f64; 7] = [0.0, 1.0, -2.0, 0.0, 0.0, 0.0, 0.0];
}

/// The boundaryField of a written field.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Boundary {
    /// `".*" { type zeroGradient; }`: every patch.
    ZeroGradient,
    /// The same, and `processor { type processor; }` for the processor patches of a
    /// decomposed case (`processor` is their patch group; a processor patch refuses any other
    /// type, and takes its value from the neighbouring rank).
    Decomposed,
}
