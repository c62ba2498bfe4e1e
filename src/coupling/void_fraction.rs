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
//!   satellites' mean is the centre exactly. Each satellite carries V_p / 29, spread as a small
//!   cube of that volume (side s = (V_p / 29)^(1/3), about 0.26 d) centred on the satellite and
//!   split among the cells by its exact overlap with them along each index direction. (The count
//!   matches CFDEM's divided model; the point set and the split are this project's own.) The
//!   split makes eps a continuous function of the particle positions: a satellite crossing a
//!   face moves its volume over s / v rather than in one step, which keeps the volume source
//!   d(eps)/dt of the pressure equation free of the spikes that point satellites cause (with
//!   point satellites the inlet-outlet pressure of a particle stream jumped by tens of kPa per
//!   step on the 2 mm cells of the wedge).
//! - **Boundaries**: the part of a satellite cube beyond an open patch (inlet or outlet) lies
//!   outside the mesh and is not counted: the part of a particle that straddles the inlet or the
//!   outlet and sits in the inlet channel or past the outlet is not in the mesh. The part beyond
//!   a wall (a particle slightly overlapping a wall) is put in the wall's cell, so no volume is
//!   lost through walls. With the centre model the same rule applies to the centre point.
//! - Coordinates: the split works on the mesh's index coordinates (x / L, y / w(x) + 1/2, z / H
//!   for the wedge), where the cell faces are uniform; a cube's half-side s/2 along y is s/(2 w).
//! - **Clamp**: eps = max(1 - V_solid / V_cell, min_void_fraction) (case key
//!   `coupling.min_void_fraction`, default 0.1). A clamped cell holds more particle volume than
//!   1 - min allows; `clamped` counts them each step, and the conservation identity
//!   sum (1 - eps) V_cell = particle volume in the mesh holds only where no cell is clamped.
//!   The unclamped solid volume is kept in `solid_volume`.

use crate::case::VoidFractionModel;
use crate::geometry::mesh::PatchKind;
use crate::geometry::Mesh;
use crate::particles::ParticleState;
use crate::Vec3;
use rayon::prelude::*;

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

/// Cell index from clamped fractions.
#[inline]
fn cell_of(mesh: &Mesh, f: [f64; 3]) -> usize {
    let idx = |f: f64, n: usize| ((f.clamp(0.0, 1.0) * n as f64) as usize).min(n - 1);
    mesh.cell(idx(f[0], mesh.nx), idx(f[1], mesh.ny), idx(f[2], mesh.nz))
}

/// The nearest cell to `p`, clamping every direction (for particles wholly outside the mesh).
#[inline]
pub fn nearest_cell(mesh: &Mesh, p: &Vec3) -> usize {
    let f = mesh.shape.fractions(p);
    cell_of(mesh, f.map(|v| if v.is_finite() { v } else { 0.0 }))
}

/// Particles per chunk of the parallel void-fraction pass.
const CHUNK: usize = 1024;

/// The entries of one chunk of particles: particle l's are `entries[start[l]..start[l + 1]]`.
#[derive(Debug, Clone, Default, serde::Serialize, serde::Deserialize)]
struct Chunk {
    entries: Vec<(u32, f64)>,
    start: Vec<usize>,
}

/// Void-fraction computation with its reusable buffers.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct VoidFraction {
    pub model: VoidFractionModel,
    pub min_void_fraction: f64,
    /// Satellite offsets on the unit sphere (one, the centre, for the centre model).
    offsets: Vec<Vec3>,
    /// The (cell, volume fraction) entries of particles `CHUNK * i ..`, chunk `i`.
    chunks: Vec<Chunk>,
    /// Per particle: the fraction of its volume inside the mesh.
    pub inside_fraction: Vec<f64>,
    /// Per cell: the particle volume counted in it (unclamped), m3.
    pub solid_volume: Vec<f64>,
    /// Per cell: eps, clamped below at `min_void_fraction`.
    pub eps: Vec<f64>,
    /// Cells at the clamp in the last computation.
    pub clamped: usize,
}

/// Overlaps of the interval [t - hw, t + hw] (index units along one direction of n cells) with
/// the cells, as (cell index, fraction of the interval) into `out`; parts beyond a wall side
/// go to the edge cell, parts beyond an open side are dropped. `hw = 0` is a point.
#[inline]
fn split_axis(
    t: f64,
    hw: f64,
    n: usize,
    wall_lo: bool,
    wall_hi: bool,
    out: &mut [(usize, f64); 8],
) -> usize {
    if !t.is_finite() {
        return 0;
    }
    let nf = n as f64;
    if hw <= 0.0 {
        if t < 0.0 && !wall_lo || t > nf && !wall_hi {
            return 0;
        }
        out[0] = ((t.max(0.0) as usize).min(n - 1), 1.0);
        return 1;
    }
    let (lo, hi) = (t - hw, t + hw);
    let inv = 1.0 / (hi - lo);
    let mut k = 0;
    let mut push = |c: usize, f: f64, k: &mut usize| {
        if f > 0.0 {
            if *k > 0 && out[*k - 1].0 == c {
                out[*k - 1].1 += f;
            } else if *k < out.len() {
                out[*k] = (c, f);
                *k += 1;
            }
        }
    };
    if lo < 0.0 && wall_lo {
        push(0, (hi.min(0.0) - lo) * inv, &mut k);
    }
    let first = lo.max(0.0).floor() as usize;
    let last = (hi.min(nf).ceil() as usize).min(n);
    for c in first..last {
        let a = lo.max(c as f64);
        let b = hi.min(c as f64 + 1.0);
        push(c, (b - a).max(0.0) * inv, &mut k);
    }
    if hi > nf && wall_hi {
        push(n - 1, (hi - lo.max(nf)) * inv, &mut k);
    }
    k
}

/// The one cell holding the interval [lo, hi] (index units) along a direction of n cells, if
/// there is one: parts beyond a wall side count in the edge cell; a part beyond an open side
/// means no.
#[inline]
fn single_cell(lo: f64, hi: f64, n: usize, wall_lo: bool, wall_hi: bool) -> Option<usize> {
    if !(lo.is_finite() && hi.is_finite()) || (lo < 0.0 && !wall_lo) || (hi > n as f64 && !wall_hi)
    {
        return None;
    }
    let a = (lo.max(0.0) as usize).min(n - 1);
    let b = (hi.max(0.0) as usize).min(n - 1);
    (a == b).then_some(a)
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
            chunks: Vec::new(),
            inside_fraction: Vec::new(),
            solid_volume: vec![0.0; n_cells],
            eps: vec![1.0; n_cells],
            clamped: 0,
        }
    }

    /// The (cell, fraction of the particle's volume) entries of particle `p`; the fractions
    /// sum to its `inside_fraction`. A cell may appear more than once.
    #[inline]
    pub fn weights(&self, p: usize) -> &[(u32, f64)] {
        let c = &self.chunks[p / CHUNK];
        let l = p % CHUNK;
        &c.entries[c.start[l]..c.start[l + 1]]
    }

    /// Recompute eps from the particle state. Allocation-free once the buffers have grown to
    /// the particle count. The per-particle work runs on rayon's threads in fixed chunks; the
    /// sums into the cells run in particle order, so the result does not depend on the thread
    /// count.
    pub fn compute(&mut self, mesh: &Mesh, state: &ParticleState) {
        let np = state.len();
        let n_chunks = np.div_ceil(CHUNK);
        self.chunks.resize_with(n_chunks, Chunk::default);
        self.inside_fraction.resize(np, 0.0);
        let model = self.model;
        let offsets = &self.offsets;
        self.chunks
            .par_iter_mut()
            .zip(self.inside_fraction.par_chunks_mut(CHUNK))
            .enumerate()
            .for_each(|(ci, (chunk, inside))| {
                chunk.entries.clear();
                chunk.start.clear();
                chunk.start.push(0);
                for (l, ins) in inside.iter_mut().enumerate() {
                    let p = ci * CHUNK + l;
                    *ins = particle_entries(
                        mesh,
                        model,
                        offsets,
                        &state.position[p],
                        state.radius[p],
                        &mut chunk.entries,
                    );
                    chunk.start.push(chunk.entries.len());
                }
            });
        self.solid_volume.iter_mut().for_each(|v| *v = 0.0);
        for (ci, chunk) in self.chunks.iter().enumerate() {
            for l in 0..chunk.start.len() - 1 {
                let r = state.radius[ci * CHUNK + l];
                let v_p = crate::physics::sphere_volume_stepwise(r);
                for &(c, w) in &chunk.entries[chunk.start[l]..chunk.start[l + 1]] {
                    self.solid_volume[c as usize] += w * v_p;
                }
            }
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

/// Append particle (x, r)'s (cell, volume fraction) entries to `out`; returns the fraction
/// of its volume inside the mesh.
fn particle_entries(
    mesh: &Mesh,
    model: VoidFractionModel,
    offsets: &[Vec3],
    x: &Vec3,
    r: f64,
    out: &mut Vec<(u32, f64)>,
) -> f64 {
    let w_sat = 1.0 / offsets.len() as f64;
    let wall = |side: usize| mesh.patches[side].kind == PatchKind::Wall;
    let walls = [(wall(0), wall(1)), (wall(2), wall(3)), (wall(4), wall(5))];
    let n = [mesh.nx, mesh.ny, mesh.nz];
    let mut parts = [[(0usize, 0.0f64); 8]; 3];
    let v_p = crate::physics::sphere_volume_stepwise(r);
    // Half side of a satellite cube (0: a point, the centre model).
    let half = match model {
        VoidFractionModel::Centre => 0.0,
        VoidFractionModel::Divided => 0.5 * (v_p * w_sat).cbrt(),
    };
    // Along each direction: does the whole particle (every satellite cube) fall in one
    // cell? Most particles sit inside a cell along most directions; that direction's
    // split is then trivial, and a particle inside one cell is one entry.
    let fc = mesh.shape.fractions(x);
    let sc = mesh.shape.fractions_per_length(x);
    let mut whole = [None; 3];
    for a in 0..3 {
        // 1 % margin: the wedge's index scale 1 / w(x) varies over the particle.
        let reach = (r + half) * sc[a] * n[a] as f64 * 1.01;
        let t = fc[a] * n[a] as f64;
        whole[a] = single_cell(t - reach, t + reach, n[a], walls[a].0, walls[a].1);
    }
    if let [Some(i), Some(j), Some(l)] = whole {
        out.push((mesh.cell(i, j, l) as u32, 1.0));
        return 1.0;
    }
    let mut inside = 0.0;
    for off in offsets {
        let q = x + r * off;
        let f = mesh.shape.fractions(&q);
        // Half side in index units along each direction.
        let scale = mesh.shape.fractions_per_length(&q);
        let mut k = [0usize; 3];
        for a in 0..3 {
            k[a] = match whole[a] {
                Some(c) => {
                    parts[a][0] = (c, 1.0);
                    1
                }
                None => split_axis(
                    f[a] * n[a] as f64,
                    half * scale[a] * n[a] as f64,
                    n[a],
                    walls[a].0,
                    walls[a].1,
                    &mut parts[a],
                ),
            };
        }
        for &(i, fi) in &parts[0][..k[0]] {
            for &(j, fj) in &parts[1][..k[1]] {
                for &(l, fl) in &parts[2][..k[2]] {
                    let w = w_sat * fi * fj * fl;
                    out.push((mesh.cell(i, j, l) as u32, w));
                    inside += w;
                }
            }
        }
    }
    inside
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
    fn nearest_cell_clamps_points_outside_the_mesh() {
        let m = Mesh::wedge(&Case::default());
        assert_eq!(m.ijk(nearest_cell(&m, &Vec3::new(0.05, 1e-3, 0.01))).0, 25);
        assert_eq!(m.ijk(nearest_cell(&m, &Vec3::new(-1e-3, 0.0, 0.01))).0, 0);
    }

    #[test]
    fn split_axis_conserves_and_respects_patches() {
        let mut out = [(0usize, 0.0); 8];
        // Inside, across the face between cells 2 and 3.
        let k = split_axis(2.9, 0.25, 5, false, false, &mut out);
        assert_eq!(k, 2);
        assert_eq!(out[0].0, 2);
        // [2.65, 3.15]: 0.35 of 0.5 in cell 2, 0.15 in cell 3.
        assert!((out[0].1 - 0.7).abs() < 1e-12 && (out[1].1 - 0.3).abs() < 1e-12);
        // Across an open low side: the outside part is dropped.
        let k = split_axis(0.1, 0.25, 5, false, false, &mut out);
        assert_eq!(k, 1);
        assert!((out[0].1 - 0.7).abs() < 1e-12);
        // Across a wall: kept in the edge cell.
        let k = split_axis(4.9, 0.25, 5, true, true, &mut out);
        assert_eq!(k, 1);
        assert_eq!(out[0].0, 4);
        assert!((out[0].1 - 1.0).abs() < 1e-12);
        // A point.
        assert_eq!(split_axis(-0.1, 0.0, 5, false, true, &mut out), 0);
        assert_eq!(split_axis(5.0, 0.0, 5, false, true, &mut out), 1);
    }

    #[test]
    fn divided_eps_moves_continuously() {
        let case = Case::default();
        let m = Mesh::wedge(&case);
        let r = case.particles.radius();
        let mut vf = VoidFraction::new(VoidFractionModel::Divided, 0.1, m.n_cells());
        let (id, v, rad) = ([0u64], [Vec3::zeros()], [r]);
        let mut prev: Option<Vec<f64>> = None;
        // March a particle across the face x = 2 mm in steps of 1 um (the slurry's 1 m/s
        // over 1e-6 s): eps never changes by more than the volume swept.
        let dx = 1e-6;
        let mut max_jump: f64 = 0.0;
        for n in 0..700 {
            let x = [Vec3::new(2e-3 - 0.35e-3 + n as f64 * dx, 0.0, 0.01)];
            let st = ParticleState {
                component: &[],
                id: &id,
                position: &x,
                velocity: &v,
                omega: &v,
                radius: &rad,
            };
            vf.compute(&m, &st);
            if let Some(p) = &prev {
                for ((e, q), v) in vf.eps.iter().zip(p).zip(&m.cell_volumes) {
                    max_jump = max_jump.max((e - q).abs() * v);
                }
            }
            prev = Some(vf.eps.clone());
        }
        // Bound: the 29 cubes' faces sweep at most 29 s^2 dx of volume, s^2 = (V_p/29)^(2/3).
        let v_p = crate::physics::sphere_volume(r);
        let bound = 29.0 * (v_p / 29.0).powf(2.0 / 3.0) * dx;
        assert!(max_jump <= bound * (1.0 + 1e-9), "{max_jump} {bound}");
        // That is about 1 % of V_p per 1 um; a point satellite moves V_p / 29 = 3.4 % of V_p
        // in one step, whatever the step.
        assert!(bound < 0.012 * v_p && max_jump > 0.0);
    }
}
