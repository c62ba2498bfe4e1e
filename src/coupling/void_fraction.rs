//! Void fraction eps per cell from the particle state: a centre model and a divided
//! (satellite-point) model.
//!
//! Decisions:
//! - **Centre model**: a particle's whole volume goes to the cell holding its centre.
//! - **Divided model**: the sphere is cut into 29 parts of equal volume, each represented by one
//!   satellite point: the centre (the inner ball r^3 < R^3/29), 8 points at r = (5/29)^(1/3) R
//!   (the shell R^3/29 < r^3 < 9 R^3/29, directions of a cube turned 45 degrees about z) and
//!   20 points at r = (19/29)^(1/3) R (the outer shell, directions of a regular dodecahedron).
//!   Each radius halves its shell's volume. Both direction sets are centrally symmetric, so the
//!   satellites' mean is the centre exactly. Each satellite carries V_p / 29 into its cell.
//!   (The count matches CFDEM's divided model; the point set is this project's own.)
//! - **Boundaries**: a satellite beyond an open patch (inlet or outlet) lies outside the mesh and
//!   is not counted: the part of a particle that straddles the inlet or the outlet and sits in
//!   the inlet channel or past the outlet is not in the mesh. A satellite beyond a wall (a
//!   particle slightly overlapping a wall) is moved onto the wall, into the nearest cell, so no
//!   volume is lost through walls. With the centre model the same rule applies to the centre.
//! - **Clamp**: eps = max(1 - V_solid / V_cell, min_void_fraction) (case key
//!   `coupling.min_void_fraction`, default 0.1). A clamped cell holds more particle volume than
//!   1 - min allows; `clamped` counts them each step, and the conservation identity
//!   sum (1 - eps) V_cell = particle volume in the mesh holds only where no cell is clamped.
//!   The unclamped solid volume is kept in `solid_volume`.

use crate::case::VoidFractionModel;
use crate::geometry::mesh::{PatchKind, Shape};
use crate::geometry::Mesh;
use crate::particles::ParticleState;
use crate::Vec3;

/// Marks a satellite outside the mesh.
pub const OUTSIDE: u32 = u32::MAX;

/// Unit-sphere satellite offsets (times the radius) of the divided model.
pub fn divided_offsets() -> Vec<Vec3> {
    let mut pts = vec![Vec3::zeros()];
    let r1 = (5.0f64 / 29.0).cbrt();
    let r2 = (19.0f64 / 29.0).cbrt();
    // Cube directions, turned 45 degrees about z so that none coincides with a dodecahedron's.
    let s = std::f64::consts::FRAC_1_SQRT_2;
    for &sx in &[-1.0, 1.0] {
        for &sy in &[-1.0, 1.0] {
            for &sz in &[-1.0, 1.0] {
                let v = Vec3::new(sx, sy, sz) / 3f64.sqrt();
                let turned = Vec3::new(s * (v.x - v.y), s * (v.x + v.y), v.z);
                pts.push(r1 * turned);
            }
        }
    }
    let phi = 0.5 * (1.0 + 5f64.sqrt());
    let mut dodeca = Vec::with_capacity(20);
    for &a in &[-1.0, 1.0] {
        for &b in &[-1.0, 1.0] {
            for &c in &[-1.0, 1.0] {
                dodeca.push(Vec3::new(a, b, c));
            }
            dodeca.push(Vec3::new(0.0, a / phi, b * phi));
            dodeca.push(Vec3::new(a / phi, b * phi, 0.0));
            dodeca.push(Vec3::new(a * phi, 0.0, b / phi));
        }
    }
    for d in dodeca {
        pts.push(r2 * d.normalize());
    }
    debug_assert_eq!(pts.len(), 29);
    pts
}

/// Fractional coordinates (0..1 along each index direction) of a point in a mesh's shape.
#[inline]
fn fractions(shape: &Shape, p: &Vec3) -> [f64; 3] {
    match *shape {
        Shape::Wedge {
            length,
            height,
            inlet_width,
            outlet_width,
        } => {
            // Outside [0, L] the aperture is taken as the nearest end's (the inlet channel has
            // the inlet width).
            let x = p.x.clamp(0.0, length);
            let w = inlet_width + (outlet_width - inlet_width) * x / length;
            [p.x / length, p.y / w + 0.5, p.z / height]
        }
        Shape::Box { origin, size } => {
            let d = p - origin;
            [d.x / size.x, d.y / size.y, d.z / size.z]
        }
    }
}

/// Cell index from clamped fractions.
#[inline]
fn cell_of(mesh: &Mesh, f: [f64; 3]) -> usize {
    let idx = |f: f64, n: usize| ((f.clamp(0.0, 1.0) * n as f64) as usize).min(n - 1);
    mesh.cell(idx(f[0], mesh.nx), idx(f[1], mesh.ny), idx(f[2], mesh.nz))
}

/// The cell that counts point `p` (module docs): beyond a wall -> clamped into the nearest
/// cell; beyond an inlet or outlet patch -> `None`.
#[inline]
pub fn locate_counted(mesh: &Mesh, p: &Vec3) -> Option<usize> {
    let f = fractions(&mesh.shape, p);
    for (axis, &fa) in f.iter().enumerate() {
        let side = if fa < 0.0 {
            2 * axis
        } else if fa > 1.0 {
            2 * axis + 1
        } else {
            continue;
        };
        if mesh.patches[side].kind != PatchKind::Wall || !fa.is_finite() {
            return None;
        }
    }
    Some(cell_of(mesh, f))
}

/// The nearest cell to `p`, clamping every direction (for particles wholly outside the mesh).
#[inline]
pub fn nearest_cell(mesh: &Mesh, p: &Vec3) -> usize {
    let f = fractions(&mesh.shape, p);
    cell_of(mesh, f.map(|v| if v.is_finite() { v } else { 0.0 }))
}

/// Void-fraction computation with its reusable buffers.
#[derive(Debug, Clone)]
pub struct VoidFraction {
    pub model: VoidFractionModel,
    pub min_void_fraction: f64,
    /// Satellite offsets on the unit sphere (one, the centre, for the centre model).
    offsets: Vec<Vec3>,
    /// Per particle and satellite (particle-major): the counting cell or [`OUTSIDE`].
    pub cells: Vec<u32>,
    /// Per particle: the fraction of its volume inside the mesh.
    pub inside_fraction: Vec<f64>,
    /// Per cell: the particle volume counted in it (unclamped), m3.
    pub solid_volume: Vec<f64>,
    /// Per cell: eps, clamped below at `min_void_fraction`.
    pub eps: Vec<f64>,
    /// Cells at the clamp in the last computation.
    pub clamped: usize,
}

impl VoidFraction {
    pub fn new(model: VoidFractionModel, min_void_fraction: f64, n_cells: usize) -> Self {
        let offsets = match model {
            VoidFractionModel::Centre => vec![Vec3::zeros()],
            VoidFractionModel::Divided => divided_offsets(),
        };
        VoidFraction {
            model,
            min_void_fraction,
            offsets,
            cells: Vec::new(),
            inside_fraction: Vec::new(),
            solid_volume: vec![0.0; n_cells],
            eps: vec![1.0; n_cells],
            clamped: 0,
        }
    }

    /// Satellites per particle.
    #[inline]
    pub fn n_satellites(&self) -> usize {
        self.offsets.len()
    }

    /// Volume weight of one satellite (1 / n).
    #[inline]
    pub fn weight(&self) -> f64 {
        1.0 / self.offsets.len() as f64
    }

    /// The counting cells of particle `p`'s satellites.
    #[inline]
    pub fn satellites(&self, p: usize) -> &[u32] {
        let n = self.offsets.len();
        &self.cells[p * n..(p + 1) * n]
    }

    /// Recompute eps from the particle state. Allocation-free once the buffers have grown to
    /// the particle count.
    pub fn compute(&mut self, mesh: &Mesh, state: &ParticleState) {
        let n_sat = self.offsets.len();
        let w = self.weight();
        let np = state.len();
        self.cells.resize(np * n_sat, OUTSIDE);
        self.inside_fraction.resize(np, 0.0);
        self.solid_volume.iter_mut().for_each(|v| *v = 0.0);
        for p in 0..np {
            let x = state.position[p];
            let r = state.radius[p];
            let v_p = std::f64::consts::PI * 4.0 / 3.0 * r * r * r;
            let mut inside = 0usize;
            for (s, off) in self.offsets.iter().enumerate() {
                let cell = locate_counted(mesh, &(x + r * off));
                self.cells[p * n_sat + s] = match cell {
                    Some(c) => {
                        self.solid_volume[c] += w * v_p;
                        inside += 1;
                        c as u32
                    }
                    None => OUTSIDE,
                };
            }
            self.inside_fraction[p] = inside as f64 * w;
        }
        self.clamped = 0;
        for (c, eps) in self.eps.iter_mut().enumerate() {
            let e = 1.0 - self.solid_volume[c] / mesh.cell_volumes[c];
            if e < self.min_void_fraction {
                self.clamped += 1;
                *eps = self.min_void_fraction;
            } else {
                *eps = e;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::case::Case;

    #[test]
    fn divided_points_are_balanced_and_inside_the_sphere() {
        let pts = divided_offsets();
        assert_eq!(pts.len(), 29);
        let mean: Vec3 = pts.iter().sum::<Vec3>() / 29.0;
        assert!(mean.norm() < 1e-15);
        // Isotropic second moment (both sets are spherical 3-designs).
        let m2: nalgebra::Matrix3<f64> = pts.iter().map(|p| p * p.transpose()).sum();
        let tr = m2.trace() / 3.0;
        assert!((m2 - nalgebra::Matrix3::identity() * tr).norm() < 1e-12 * tr);
        assert!(pts.iter().all(|p| p.norm() < 1.0));
        // No two points coincide.
        for a in 0..29 {
            for b in 0..a {
                assert!((pts[a] - pts[b]).norm() > 0.1);
            }
        }
    }

    #[test]
    fn walls_clamp_open_patches_drop() {
        let m = Mesh::wedge(&Case::default());
        // Beyond a fracture face (y) at x = 5 cm: clamped into the edge cell.
        let c = locate_counted(&m, &Vec3::new(0.05, 1e-3, 0.01)).unwrap();
        assert_eq!(m.ijk(c).0, 25);
        // Below the bottom: clamped.
        assert_eq!(
            m.ijk(locate_counted(&m, &Vec3::new(0.05, 0.0, -1e-4)).unwrap())
                .2,
            0
        );
        // In the inlet channel or past the outlet: not in the mesh.
        assert_eq!(locate_counted(&m, &Vec3::new(-1e-5, 0.0, 0.01)), None);
        assert_eq!(locate_counted(&m, &Vec3::new(0.10001, 0.0, 0.01)), None);
        assert_eq!(m.ijk(nearest_cell(&m, &Vec3::new(-1e-3, 0.0, 0.01))).0, 0);
    }
}
