//! Flat walls for the particles: planes with an inward normal. The fluid region of the wedge
//! plus its inlet channel is convex (the intersection of the half-spaces below), so every wall
//! is taken as an infinite plane. One exception: where the inlet channel's side wall meets the
//! wedge face at x = 0 (an angle of 0.19 degrees), a particle can overlap both planes at once;
//! the native DEM lets only the deeper of two nearly parallel touching walls act.

use crate::case::Fracture;
use crate::geometry::mesh::Shape;
use crate::Vec3;

/// An infinite plane wall; particles live on the side `normal` points to.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Plane {
    pub point: Vec3,
    /// Unit normal pointing into the particle region.
    pub normal: Vec3,
    /// For reports: "face+", "face-", "bottom", "top", "channel+", "channel-", "x-", ...
    pub name: &'static str,
}

impl Plane {
    pub fn new(point: Vec3, normal: Vec3, name: &'static str) -> Plane {
        Plane {
            point,
            normal: normal.normalize(),
            name,
        }
    }
    /// Signed distance of `p` from the plane, positive inside.
    #[inline]
    pub fn distance(&self, p: &Vec3) -> f64 {
        (p - self.point).dot(&self.normal)
    }
}

/// The walls of the wedge fracture: the two fracture faces, bottom and top, and (when the case
/// has one) the two side walls of the straight inlet channel upstream of x = 0.
pub fn wedge_walls(f: &Fracture) -> Vec<Plane> {
    // Face y = +(w_in/2 + s x) with s = (w_out - w_in) / (2 L) < 0.
    let s = super::face_slope(f.inlet_width, f.outlet_width, f.length);
    let half = 0.5 * f.inlet_width;
    let mut walls = vec![
        Plane::new(Vec3::new(0.0, half, 0.0), Vec3::new(s, -1.0, 0.0), "face+"),
        Plane::new(Vec3::new(0.0, -half, 0.0), Vec3::new(s, 1.0, 0.0), "face-"),
        Plane::new(Vec3::zeros(), Vec3::new(0.0, 0.0, 1.0), "bottom"),
        Plane::new(
            Vec3::new(0.0, 0.0, f.height),
            Vec3::new(0.0, 0.0, -1.0),
            "top",
        ),
    ];
    if f.inlet_channel_length > 0.0 {
        walls.push(Plane::new(
            Vec3::new(0.0, half, 0.0),
            Vec3::new(0.0, -1.0, 0.0),
            "channel+",
        ));
        walls.push(Plane::new(
            Vec3::new(0.0, -half, 0.0),
            Vec3::new(0.0, 1.0, 0.0),
            "channel-",
        ));
    }
    walls
}

/// The six walls of an axis-aligned box.
pub fn box_walls(origin: Vec3, size: Vec3) -> Vec<Plane> {
    let hi = origin + size;
    vec![
        Plane::new(origin, Vec3::x(), "x-"),
        Plane::new(hi, -Vec3::x(), "x+"),
        Plane::new(origin, Vec3::y(), "y-"),
        Plane::new(hi, -Vec3::y(), "y+"),
        Plane::new(origin, Vec3::z(), "z-"),
        Plane::new(hi, -Vec3::z(), "z+"),
    ]
}

/// Walls matching a mesh shape (a box mesh gets all six).
pub fn walls_of(shape: &Shape, fracture: Option<&Fracture>) -> Vec<Plane> {
    match (shape, fracture) {
        (_, Some(f)) => wedge_walls(f),
        (Shape::Box { origin, size }, None) => box_walls(*origin, *size),
        (
            Shape::Wedge {
                length,
                height,
                inlet_width,
                outlet_width,
            },
            None,
        ) => wedge_walls(&Fracture {
            length: *length,
            height: *height,
            inlet_width: *inlet_width,
            outlet_width: *outlet_width,
            inlet_channel_length: 0.0,
            ..Fracture::default()
        }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wedge_faces_sit_at_half_the_aperture() {
        let f = Fracture::default();
        let w = wedge_walls(&f);
        for x in [0.0, 0.03, 0.1] {
            let y = 0.5 * f.aperture(x);
            assert!(w[0].distance(&Vec3::new(x, y, 0.01)).abs() < 1e-15);
            assert!(w[1].distance(&Vec3::new(x, -y, 0.01)).abs() < 1e-15);
            assert!(w[0].distance(&Vec3::new(x, 0.0, 0.01)) > 0.0);
        }
    }
}
