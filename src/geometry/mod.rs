//! The computational domains: the wedge fracture (with its inlet channel) and the rectangular
//! boxes of the validation cases, as structured hex meshes, and the flat walls the particles see.

pub mod mesh;
pub mod walls;

pub use mesh::{Mesh, Patch, Side};

use crate::case::Fracture;

/// The aperture at `x` along the whole flow path: the wedge's ([`Fracture::aperture`], the one
/// definition), with the straight inlet channel upstream of the entrance (x < 0: the inlet
/// width) and the outlet width beyond the outlet. The mesh's shape, the void fraction and the
/// sealing monitor all use it.
#[inline]
pub fn aperture_along(f: &Fracture, x: f64) -> f64 {
    f.aperture(x.clamp(0.0, f.length))
}
pub use walls::Plane;
