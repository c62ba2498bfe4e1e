//! createFields: the face addressing and interpolation geometry of the mesh, the boundary
//! faces with their patch kinds, and the state arrays of the solver.
//!
//! Geometry follows OpenFOAM's surfaceInterpolation:
//! - linear weight of the owner w = |S.(C_N - C_f)| / (|S.(C_f - C_P)| + |S.(C_N - C_f)|);
//! - nonOrthDeltaCoeffs 1 / max(n.d, 0.05 |d|) with d = C_N - C_P (used by "uncorrected");
//! - on a boundary face, delta coefficient 1 / (n.(C_f - C_P)): the half-cell wall gradient.

use crate::geometry::mesh::{FaceSet, PatchKind, Side};
use crate::geometry::Mesh;
use crate::Vec3;

/// A face between two cells; `owner` has the lower index, S points from owner to neighbour.
#[derive(Debug, Clone, Copy)]
pub struct InternalFace {
    pub owner: usize,
    pub neighbour: usize,
    /// 0, 1, 2 for faces normal to x, y, z (the matrix direction).
    pub dir: usize,
    pub s: Vec3,
    pub mag_s: f64,
    /// Linear interpolation weight of the owner.
    pub weight: f64,
    pub delta_coeff: f64,
}

/// A face on the boundary of the block.
#[derive(Debug, Clone, Copy)]
pub struct BoundaryFace {
    pub cell: usize,
    pub kind: PatchKind,
    /// Outward area vector.
    pub s_out: Vec3,
    pub mag_s: f64,
    /// 1 / (n . (C_f - C_P)).
    pub delta_coeff: f64,
}

/// Internal and boundary faces of a mesh.
/// What one PISO step reads and never changes: the mesh and its faces, the fluid, the solver
/// settings, the step and the coupling fields. The momentum assembly and every pressure
/// corrector take it as one argument.
#[derive(Clone, Copy)]
pub struct StepInputs<'a> {
    pub mesh: &'a Mesh,
    pub faces: &'a Faces,
    pub props: &'a crate::fluid::FluidProperties,
    pub settings: &'a super::NativeFluidSettings,
    pub dt: f64,
    pub fields: &'a crate::fluid::CouplingFields,
    /// The inlet's condition for this step.
    pub inlet: crate::fluid::InletBoundary,
}

impl<'a> StepInputs<'a> {
    /// All six, in the order of the fields, for a `let (mesh, faces, ...) =` at the top of a
    /// kernel.
    #[allow(clippy::type_complexity)]
    pub fn parts(
        &self,
    ) -> (
        &'a Mesh,
        &'a Faces,
        &'a crate::fluid::FluidProperties,
        &'a super::NativeFluidSettings,
        f64,
        &'a crate::fluid::CouplingFields,
    ) {
        (
            self.mesh,
            self.faces,
            self.props,
            self.settings,
            self.dt,
            self.fields,
        )
    }
}

#[derive(Debug, Clone)]
pub struct Faces {
    pub internal: Vec<InternalFace>,
    pub boundary: Vec<BoundaryFace>,
}

impl Faces {
    pub fn new(mesh: &Mesh) -> Faces {
        let (nx, ny, nz) = (mesh.nx, mesh.ny, mesh.nz);
        let cc = &mesh.cell_centres;
        let mut internal = Vec::new();
        let mut boundary = Vec::new();
        let sets: [(&FaceSet, [usize; 3]); 3] = [
            (&mesh.faces_x, [nx + 1, ny, nz]),
            (&mesh.faces_y, [nx, ny + 1, nz]),
            (&mesh.faces_z, [nx, ny, nz + 1]),
        ];
        let sides = [
            (Side::XMin, Side::XMax),
            (Side::YMin, Side::YMax),
            (Side::ZMin, Side::ZMax),
        ];
        for (dir, (set, dims)) in sets.iter().enumerate() {
            for k in 0..dims[2] {
                for j in 0..dims[1] {
                    for i in 0..dims[0] {
                        let f = i + dims[0] * (j + dims[1] * k);
                        let s = set.area[f];
                        let cf = set.centre[f];
                        let idx = [i, j, k];
                        let n_cells = [nx, ny, nz][dir];
                        // Cell on the +side of the face (index idx) and on the -side (idx - 1).
                        let plus = (idx[dir] < n_cells).then(|| mesh.cell(i, j, k));
                        let minus = (idx[dir] > 0).then(|| {
                            let mut m = idx;
                            m[dir] -= 1;
                            mesh.cell(m[0], m[1], m[2])
                        });
                        match (minus, plus) {
                            (Some(o), Some(n)) => {
                                let d_own = s.dot(&(cf - cc[o])).abs();
                                let d_nei = s.dot(&(cc[n] - cf)).abs();
                                let d = cc[n] - cc[o];
                                let nf = s / s.norm();
                                internal.push(InternalFace {
                                    owner: o,
                                    neighbour: n,
                                    dir,
                                    s,
                                    mag_s: s.norm(),
                                    weight: d_nei / (d_own + d_nei),
                                    delta_coeff: 1.0 / nf.dot(&d).max(0.05 * d.norm()),
                                });
                            }
                            (None, Some(c)) => {
                                boundary.push(boundary_face(mesh, sides[dir].0, c, -s, cf));
                            }
                            (Some(c), None) => {
                                boundary.push(boundary_face(mesh, sides[dir].1, c, s, cf));
                            }
                            (None, None) => unreachable!("a face without cells"),
                        }
                    }
                }
            }
        }
        // Owner order, as OpenFOAM's upper-triangular face order (sums come out the same).
        internal.sort_by_key(|f| (f.owner, f.neighbour));
        Faces { internal, boundary }
    }
}

fn boundary_face(mesh: &Mesh, side: Side, cell: usize, s_out: Vec3, cf: Vec3) -> BoundaryFace {
    let mag_s = s_out.norm();
    let nf = s_out / mag_s;
    BoundaryFace {
        cell,
        kind: mesh.patch(side).kind,
        s_out,
        mag_s,
        delta_coeff: 1.0 / nf.dot(&(cf - mesh.cell_centres[cell])),
    }
}

/// The solver's fields (kinematic pressure inside) and work arrays, all allocated here.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct State {
    /// Interstitial velocity U, new and old time level.
    pub u: Vec<Vec3>,
    pub u_old: Vec<Vec3>,
    /// Kinematic p_rgh, m2/s2.
    pub p: Vec<f64>,
    /// Gauss linear grad of the kinematic p_rgh, m/s2.
    pub grad_p: Vec<Vec3>,
    /// Void fraction of the previous step (eps^n); `None` until the first step.
    pub eps_old: Option<Vec<f64>>,
    /// eps-weighted volume flux on internal faces (owner to neighbour), m3/s.
    pub phi: Vec<f64>,
    /// eps-weighted volume flux out through each boundary face, m3/s.
    pub phi_b: Vec<f64>,
    /// phi and phi_b of the previous step (phi^n), for ddtCorr. Copied from phi at the start
    /// of every step, so not part of a checkpoint.
    #[serde(skip)]
    pub phi_old: Vec<f64>,
    #[serde(skip)]
    pub phi_b_old: Vec<f64>,

    // Outputs in SI dynamic units.
    pub p_pa: Vec<f64>,
    pub grad_p_pa: Vec<Vec3>,
    pub viscous: Vec<Vec3>,

    // Work arrays.
    /// Momentum source without the pressure gradient, per component (m4/s2 per cell).
    pub source: [Vec<f64>; 3],
    pub rhs: Vec<f64>,
    pub x: Vec<f64>,
    /// 1/A = V / diag of the momentum matrix.
    pub rau: Vec<f64>,
    pub hbya: Vec<Vec3>,
    /// rAU eps^2 per cell (the pressure Laplacian's coefficient before interpolation).
    pub rau_eps2: Vec<f64>,
    /// eps_f HbyA_f . S_f on internal and boundary faces.
    pub flux_star: Vec<f64>,
    pub flux_star_b: Vec<f64>,
    /// Face coefficient of the pressure Laplacian, internal and boundary (outlet) faces.
    pub p_coeff: Vec<f64>,
    pub p_coeff_b: Vec<f64>,
}

impl State {
    pub fn new(n_cells: usize, faces: &Faces) -> State {
        let nf = faces.internal.len();
        let nb = faces.boundary.len();
        let zv = || vec![Vec3::zeros(); n_cells];
        let z = || vec![0.0; n_cells];
        State {
            u: zv(),
            u_old: zv(),
            p: z(),
            grad_p: zv(),
            eps_old: None,
            phi: vec![0.0; nf],
            phi_b: vec![0.0; nb],
            phi_old: vec![0.0; nf],
            phi_b_old: vec![0.0; nb],
            p_pa: z(),
            grad_p_pa: zv(),
            viscous: zv(),
            source: [z(), z(), z()],
            rhs: z(),
            x: z(),
            rau: z(),
            hbya: zv(),
            rau_eps2: z(),
            flux_star: vec![0.0; nf],
            flux_star_b: vec![0.0; nb],
            p_coeff: vec![0.0; nf],
            p_coeff_b: vec![0.0; nb],
        }
    }
}

/// The kinematic p_rgh fixed on the inlet faces (m2/s2), where the inlet is a pressure
/// inlet.
pub fn inlet_pressure(inlet: crate::fluid::InletBoundary, density: f64) -> Option<f64> {
    match inlet {
        crate::fluid::InletBoundary::Pressure(p) => Some(p / density),
        crate::fluid::InletBoundary::Velocity(_) => None,
    }
}

/// Gauss linear gradient of a cell scalar with the pressure's boundary values (zeroGradient
/// on walls and a velocity inlet, `inlet_p` on a pressure inlet, 0 on the outlet).
pub fn pressure_gradient(
    mesh: &Mesh,
    faces: &Faces,
    p: &[f64],
    inlet_p: Option<f64>,
    grad: &mut [Vec3],
) {
    grad.fill(Vec3::zeros());
    for f in &faces.internal {
        let pf = f.weight * p[f.owner] + (1.0 - f.weight) * p[f.neighbour];
        grad[f.owner] += pf * f.s;
        grad[f.neighbour] -= pf * f.s;
    }
    for b in &faces.boundary {
        let pb = match b.kind {
            PatchKind::Outlet => 0.0,
            PatchKind::Inlet => inlet_p.unwrap_or(p[b.cell]),
            PatchKind::Wall => p[b.cell],
        };
        grad[b.cell] += pb * b.s_out;
    }
    for (g, v) in grad.iter_mut().zip(&mesh.cell_volumes) {
        *g /= *v;
    }
}
