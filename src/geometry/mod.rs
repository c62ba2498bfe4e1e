//! The computational domains: the wedge fracture (with its inlet channel) and the rectangular
//! boxes of the validation cases, as structured hex meshes, and the flat walls the particles see.

pub mod mesh;
pub mod walls;

pub use mesh::{Mesh, Patch, Side};
pub use walls::Plane;
