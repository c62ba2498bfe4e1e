//! Structured hexahedral meshes, numbered as blockMesh numbers them: cell (i, j, k) is
//! `i + nx (j + ny k)`, x fastest.
//!
//! Geometry (face area vectors and centres, cell volumes and centroids) is computed from the
//! vertices the way OpenFOAM's primitiveMesh does it (triangles about the face's mean point,
//! pyramids about the cell's mean face centre). For the planar faces of these meshes that is
//! exact, and it gives the same numbers as an OpenFOAM case of the same points.

use crate::case::Case;
use crate::Vec3;

/// One of the six sides of the block.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Side {
    XMin = 0,
    XMax = 1,
    YMin = 2,
    YMax = 3,
    ZMin = 4,
    ZMax = 5,
}

/// What a boundary patch is for the fluid.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PatchKind {
    /// Fixed velocity in, zeroGradient void fraction and pressure.
    Inlet,
    /// Fixed dynamic pressure p_rgh = 0, zeroGradient (inletOutlet) velocity.
    Outlet,
    /// No-slip wall.
    Wall,
}

/// A named boundary patch on one side of the block.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Patch {
    pub name: &'static str,
    pub kind: PatchKind,
}

/// The analytic shape behind a mesh, for locating points in cells.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Shape {
    /// The symmetric wedge: x in [0, length], |y| <= w(x)/2, z in [0, height].
    Wedge {
        length: f64,
        height: f64,
        inlet_width: f64,
        outlet_width: f64,
    },
    /// An axis-aligned box from `origin` with edge lengths `size`.
    Box { origin: Vec3, size: Vec3 },
}

impl Shape {
    /// The aperture (extent across y) at `x`; for the wedge, x is clamped to [0, length], so
    /// upstream of the inlet (the inlet channel) it is the inlet width (as
    /// [`super::aperture_along`]).
    #[inline]
    pub fn aperture(&self, x: f64) -> f64 {
        match *self {
            Shape::Wedge {
                length,
                inlet_width,
                outlet_width,
                ..
            } => super::wedge_aperture_at_fraction(
                inlet_width,
                outlet_width,
                x.clamp(0.0, length) / length,
            ),
            Shape::Box { size, .. } => size.y,
        }
    }

    /// Fractional coordinates of `p` (0..1 along each index direction from the block's start;
    /// outside the block below 0 or above 1). The one point-to-mesh mapping: [`Mesh::locate`],
    /// [`Mesh::index_coordinates`] and the void-fraction kernels use it. In the wedge the
    /// y fraction is taken across the aperture at the clamped x (the inlet channel has the
    /// inlet width).
    #[inline]
    pub fn fractions(&self, p: &Vec3) -> [f64; 3] {
        match *self {
            Shape::Wedge { length, height, .. } => {
                let w = self.aperture(p.x);
                [p.x / length, p.y / w + 0.5, p.z / height]
            }
            Shape::Box { origin, size } => {
                let d = p - origin;
                [d.x / size.x, d.y / size.y, d.z / size.z]
            }
        }
    }

    /// Per unit length along x, y, z: the change of the index fraction at `q` (1 / extent).
    #[inline]
    pub fn fractions_per_length(&self, q: &Vec3) -> [f64; 3] {
        match *self {
            Shape::Wedge { length, height, .. } => {
                [1.0 / length, 1.0 / self.aperture(q.x), 1.0 / height]
            }
            Shape::Box { size, .. } => [1.0 / size.x, 1.0 / size.y, 1.0 / size.z],
        }
    }
}

/// Faces normal to one index direction, with area vectors pointing towards increasing index.
#[derive(Debug, Clone, Default)]
pub struct FaceSet {
    /// Area vector S_f (|S_f| = face area), pointing towards +i, +j or +k.
    pub area: Vec<Vec3>,
    /// Face centroid.
    pub centre: Vec<Vec3>,
}

/// A structured hex mesh of nx x ny x nz cells.
#[derive(Debug, Clone)]
pub struct Mesh {
    pub nx: usize,
    pub ny: usize,
    pub nz: usize,
    /// Vertices, (nx+1)(ny+1)(nz+1), numbered i + (nx+1)(j + (ny+1) k).
    pub points: Vec<Vec3>,
    pub cell_centres: Vec<Vec3>,
    pub cell_volumes: Vec<f64>,
    /// Faces normal to x: (nx+1) x ny x nz, numbered i + (nx+1)(j + ny k).
    pub faces_x: FaceSet,
    /// Faces normal to y: nx x (ny+1) x nz, numbered i + nx (j + (ny+1) k).
    pub faces_y: FaceSet,
    /// Faces normal to z: nx x ny x (nz+1), numbered i + nx (j + ny k).
    pub faces_z: FaceSet,
    /// The patch on each side, indexed by `Side as usize`.
    pub patches: [Patch; 6],
    pub shape: Shape,
}

impl Mesh {
    /// The wedge fracture of a case on the case's nx x ny x nz cells: x from the inlet (0) to the
    /// outlet (length), y across the aperture (symmetric about y = 0), z up from 0 to height.
    pub fn wedge(case: &Case) -> Mesh {
        let f = &case.fracture;
        Mesh::wedge_from(
            f.length,
            f.height,
            f.inlet_width,
            f.outlet_width,
            case.mesh.nx,
            case.mesh.ny,
            case.mesh.nz,
        )
    }

    /// A symmetric wedge with explicit dimensions.
    pub fn wedge_from(
        length: f64,
        height: f64,
        w_in: f64,
        w_out: f64,
        nx: usize,
        ny: usize,
        nz: usize,
    ) -> Mesh {
        let shape = Shape::Wedge {
            length,
            height,
            inlet_width: w_in,
            outlet_width: w_out,
        };
        let point = |i: usize, j: usize, k: usize| {
            let x = length * i as f64 / nx as f64;
            let w = super::wedge_aperture(w_in, w_out, x, length);
            Vec3::new(
                x,
                w * (j as f64 / ny as f64 - 0.5),
                height * k as f64 / nz as f64,
            )
        };
        let patches = [
            Patch {
                name: "inlet",
                kind: PatchKind::Inlet,
            },
            Patch {
                name: "outlet",
                kind: PatchKind::Outlet,
            },
            Patch {
                name: "faces",
                kind: PatchKind::Wall,
            },
            Patch {
                name: "faces",
                kind: PatchKind::Wall,
            },
            Patch {
                name: "bottom",
                kind: PatchKind::Wall,
            },
            Patch {
                name: "top",
                kind: PatchKind::Wall,
            },
        ];
        Mesh::from_points(nx, ny, nz, point, patches, shape)
    }

    /// An axis-aligned box of uniform cells with the given patches.
    pub fn cuboid(
        origin: Vec3,
        size: Vec3,
        nx: usize,
        ny: usize,
        nz: usize,
        patches: [Patch; 6],
    ) -> Mesh {
        let shape = Shape::Box { origin, size };
        let point = |i: usize, j: usize, k: usize| {
            origin
                + Vec3::new(
                    size.x * i as f64 / nx as f64,
                    size.y * j as f64 / ny as f64,
                    size.z * k as f64 / nz as f64,
                )
        };
        Mesh::from_points(nx, ny, nz, point, patches, shape)
    }

    /// Walls on all six sides.
    pub fn all_walls() -> [Patch; 6] {
        [Patch {
            name: "walls",
            kind: PatchKind::Wall,
        }; 6]
    }

    /// The settling box's patches: walls, and an outlet on top (z max) that fixes the
    /// pressure level.
    pub fn walls_with_outlet_on_top() -> [Patch; 6] {
        let mut patches = Mesh::all_walls();
        patches[Side::ZMax as usize] = Patch {
            name: "top",
            kind: PatchKind::Outlet,
        };
        patches
    }

    /// A duct's patches along x: inlet at x min, outlet at x max, walls on the four sides
    /// (the packed bed and the duct-flow tests).
    pub fn duct_patches() -> [Patch; 6] {
        let mut patches = Mesh::all_walls();
        patches[Side::XMin as usize] = Patch {
            name: "inlet",
            kind: PatchKind::Inlet,
        };
        patches[Side::XMax as usize] = Patch {
            name: "outlet",
            kind: PatchKind::Outlet,
        };
        patches
    }

    fn from_points(
        nx: usize,
        ny: usize,
        nz: usize,
        point: impl Fn(usize, usize, usize) -> Vec3,
        patches: [Patch; 6],
        shape: Shape,
    ) -> Mesh {
        assert!(nx > 0 && ny > 0 && nz > 0);
        let mut points = Vec::with_capacity((nx + 1) * (ny + 1) * (nz + 1));
        for k in 0..=nz {
            for j in 0..=ny {
                for i in 0..=nx {
                    points.push(point(i, j, k));
                }
            }
        }
        let p = |i: usize, j: usize, k: usize| points[i + (nx + 1) * (j + (ny + 1) * k)];
        let mut faces_x = FaceSet::default();
        for k in 0..nz {
            for j in 0..ny {
                for i in 0..=nx {
                    // Counter-clockwise seen from -x, so the area points to +x.
                    let (a, c) = quad(&[
                        p(i, j, k),
                        p(i, j + 1, k),
                        p(i, j + 1, k + 1),
                        p(i, j, k + 1),
                    ]);
                    faces_x.area.push(a);
                    faces_x.centre.push(c);
                }
            }
        }
        let mut faces_y = FaceSet::default();
        for k in 0..nz {
            for j in 0..=ny {
                for i in 0..nx {
                    let (a, c) = quad(&[
                        p(i, j, k),
                        p(i, j, k + 1),
                        p(i + 1, j, k + 1),
                        p(i + 1, j, k),
                    ]);
                    faces_y.area.push(a);
                    faces_y.centre.push(c);
                }
            }
        }
        let mut faces_z = FaceSet::default();
        for k in 0..=nz {
            for j in 0..ny {
                for i in 0..nx {
                    let (a, c) = quad(&[
                        p(i, j, k),
                        p(i + 1, j, k),
                        p(i + 1, j + 1, k),
                        p(i, j + 1, k),
                    ]);
                    faces_z.area.push(a);
                    faces_z.centre.push(c);
                }
            }
        }
        let mut mesh = Mesh {
            nx,
            ny,
            nz,
            points,
            cell_centres: Vec::with_capacity(nx * ny * nz),
            cell_volumes: Vec::with_capacity(nx * ny * nz),
            faces_x,
            faces_y,
            faces_z,
            patches,
            shape,
        };
        for k in 0..nz {
            for j in 0..ny {
                for i in 0..nx {
                    // Six faces with outward area vectors.
                    let fx0 = mesh.face_x(i, j, k);
                    let fx1 = mesh.face_x(i + 1, j, k);
                    let fy0 = mesh.face_y(i, j, k);
                    let fy1 = mesh.face_y(i, j + 1, k);
                    let fz0 = mesh.face_z(i, j, k);
                    let fz1 = mesh.face_z(i, j, k + 1);
                    let faces = [
                        (-mesh.faces_x.area[fx0], mesh.faces_x.centre[fx0]),
                        (mesh.faces_x.area[fx1], mesh.faces_x.centre[fx1]),
                        (-mesh.faces_y.area[fy0], mesh.faces_y.centre[fy0]),
                        (mesh.faces_y.area[fy1], mesh.faces_y.centre[fy1]),
                        (-mesh.faces_z.area[fz0], mesh.faces_z.centre[fz0]),
                        (mesh.faces_z.area[fz1], mesh.faces_z.centre[fz1]),
                    ];
                    let estimate = faces.iter().map(|f| f.1).sum::<Vec3>() / 6.0;
                    let mut volume = 0.0;
                    let mut moment = Vec3::zeros();
                    for (s, c) in faces {
                        let v = s.dot(&(c - estimate)) / 3.0;
                        volume += v;
                        moment += v * (0.75 * c + 0.25 * estimate);
                    }
                    mesh.cell_volumes.push(volume);
                    mesh.cell_centres.push(moment / volume);
                }
            }
        }
        mesh
    }

    pub fn n_cells(&self) -> usize {
        self.nx * self.ny * self.nz
    }
    /// Cell (i, j, k) -> i + nx (j + ny k).
    #[inline]
    pub fn cell(&self, i: usize, j: usize, k: usize) -> usize {
        i + self.nx * (j + self.ny * k)
    }
    /// Cell index -> (i, j, k).
    #[inline]
    pub fn ijk(&self, c: usize) -> (usize, usize, usize) {
        (
            c % self.nx,
            (c / self.nx) % self.ny,
            c / (self.nx * self.ny),
        )
    }
    /// x-face at the low-x side of cell (i, j, k); i runs to nx.
    #[inline]
    pub fn face_x(&self, i: usize, j: usize, k: usize) -> usize {
        i + (self.nx + 1) * (j + self.ny * k)
    }
    #[inline]
    pub fn face_y(&self, i: usize, j: usize, k: usize) -> usize {
        i + self.nx * (j + (self.ny + 1) * k)
    }
    #[inline]
    pub fn face_z(&self, i: usize, j: usize, k: usize) -> usize {
        i + self.nx * (j + self.ny * k)
    }
    pub fn patch(&self, side: Side) -> Patch {
        self.patches[side as usize]
    }
    pub fn total_volume(&self) -> f64 {
        self.cell_volumes.iter().sum()
    }

    /// The index coordinates of `p`: cells along each axis from the mesh's start
    /// ([`Shape::fractions`] times the cell counts).
    pub fn index_coordinates(&self, p: &Vec3) -> [f64; 3] {
        let f = self.shape.fractions(p);
        [
            f[0] * self.nx as f64,
            f[1] * self.ny as f64,
            f[2] * self.nz as f64,
        ]
    }

    /// The cell holding point `p`, if it lies inside the mesh.
    pub fn locate(&self, p: &Vec3) -> Option<usize> {
        let [fx, fy, fz] = self.shape.fractions(p);
        let idx = |f: f64, n: usize| -> Option<usize> {
            if (0.0..=1.0).contains(&f) {
                Some(((f * n as f64) as usize).min(n - 1))
            } else {
                None
            }
        };
        Some(self.cell(idx(fx, self.nx)?, idx(fy, self.ny)?, idx(fz, self.nz)?))
    }
}

/// Area vector and centroid of a planar (or nearly planar) quad, as OpenFOAM computes them.
fn quad(p: &[Vec3; 4]) -> (Vec3, Vec3) {
    let mean = (p[0] + p[1] + p[2] + p[3]) / 4.0;
    let mut area = Vec3::zeros();
    let mut weighted = Vec3::zeros();
    let mut total = 0.0;
    for n in 0..4 {
        let a = p[n];
        let b = p[(n + 1) % 4];
        let s = 0.5 * (b - a).cross(&(mean - a));
        let m = s.norm();
        area += s;
        weighted += m * (a + b + mean) / 3.0;
        total += m;
    }
    (area, weighted / total)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wedge_volume_is_exact() {
        let m = Mesh::wedge(&Case::default());
        let exact = Case::default().fracture.volume();
        assert!((m.total_volume() / exact - 1.0).abs() < 1e-12);
        // Cell volume: dz dx (w(x_i) + w(x_i+1)) / 2 / ny.
        let (dx, dz) = (0.1 / 50.0, 0.0254 / 13.0);
        let w = |x: f64| 1e-3 + (0.34e-3 - 1e-3) * x / 0.1;
        for i in [0, 17, 49] {
            let c = m.cell(i, 0, 5);
            let v = dz * dx * 0.5 * (w(i as f64 * dx) + w((i + 1) as f64 * dx));
            assert!((m.cell_volumes[c] / v - 1.0).abs() < 1e-12);
            // Trapezoid centroid along x.
            let (a, b) = (w(i as f64 * dx), w((i + 1) as f64 * dx));
            let xc = i as f64 * dx + dx * (a + 2.0 * b) / (3.0 * (a + b));
            assert!((m.cell_centres[c].x - xc).abs() < 1e-15);
        }
    }

    #[test]
    fn faces_close_every_cell() {
        let mut case = Case::default();
        case.mesh.ny = 4;
        let m = Mesh::wedge(&case);
        for k in 0..m.nz {
            for j in 0..m.ny {
                for i in 0..m.nx {
                    let s = m.faces_x.area[m.face_x(i + 1, j, k)]
                        - m.faces_x.area[m.face_x(i, j, k)]
                        + m.faces_y.area[m.face_y(i, j + 1, k)]
                        - m.faces_y.area[m.face_y(i, j, k)]
                        + m.faces_z.area[m.face_z(i, j, k + 1)]
                        - m.faces_z.area[m.face_z(i, j, k)];
                    assert!(s.norm() < 1e-18, "open cell {i} {j} {k}: {s}");
                }
            }
        }
        // The inlet face area is W_fi H.
        let inlet: f64 = (0..m.nz)
            .flat_map(|k| (0..m.ny).map(move |j| (j, k)))
            .map(|(j, k)| m.faces_x.area[m.face_x(0, j, k)].x)
            .sum();
        assert!((inlet / (1e-3 * 0.0254) - 1.0).abs() < 1e-12);
    }

    #[test]
    fn locate_finds_the_cell() {
        let mut case = Case::default();
        case.mesh.ny = 3;
        let m = Mesh::wedge(&case);
        for c in [0, 7, 100, m.n_cells() - 1] {
            assert_eq!(m.locate(&m.cell_centres[c]), Some(c));
        }
        assert_eq!(m.locate(&Vec3::new(-1e-4, 0.0, 0.01)), None);
        assert_eq!(m.locate(&Vec3::new(0.05, 0.6e-3, 0.01)), None);
    }
}
