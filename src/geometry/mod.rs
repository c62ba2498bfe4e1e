//! The computational domains: the wedge fracture (with its inlet channel) and the rectangular
//! boxes of the validation cases, as structured hex meshes, and the flat walls the particles see.

pub mod aperture;
pub mod mesh;
pub mod walls;

pub use aperture::{
    aperture_along, face_slope, wedge_aperture, wedge_aperture_at_fraction, x_where_aperture_is,
};
pub use mesh::{Mesh, Patch, Side};
pub use walls::Plane;
