//! The fluid solver's own response to a particle's force in its cell: what the
//! undisturbed-velocity estimate of [`super::exchange`] subtracts from the cell velocity.
//!
//! A lone particle's drag reaction F on the fluid moves its own cell: u_cell = u_und + G F.
//! G is that of the *discrete* operator at the run's time step, not of the continuum: a
//! continuum Stokeslet averaged over a cube about its centre gives G = 0.1263 / (mu h), the
//! native PISO solver in a 5 x 5-cell duct gives 0.136 / (mu h) at dt = 0.01 h^2/nu and 0.165
//! at dt = h^2/nu (the collocated pressure coupling without ddtCorr scales with 1/A, which holds
//! V/dt), and a particle that moves through the grid feeds its force into cells it then leaves,
//! so G also depends on its speed in cells per step and on where it sits in its cell.
//!
//! Decisions:
//! - **Measured, not modelled.** For a cell the coupler runs a fresh solver from the
//!   [`FluidProbe`] the backend factory hands it (the native solver for every pair: the same
//!   discretisation every fluid backend implements, so this holds for the OpenFOAM backend
//!   too, which needs nothing new) on the coupler's mesh at the coupling step: fluid at rest,
//!   a constant force (1, 1, 1) K in the cell through a tiny Ksl (K G ~ 1e-7, so the force
//!   K (Us - u) is constant and the response linear), and records the step response
//!   G_m(n) (velocity component a in the cell m cells away along axis a, per newton of force
//!   along a, after n steps) for |m| <= [`OFFSETS`], until it is steady (relative change per
//!   step below 1e-6) or [`MAX_STEPS`] steps. Cross-terms between axes are neglected (zero
//!   by symmetry for a cell on a box's symmetry lines).
//! - **Cell classes.** A measurement serves every cell with the same index distances to the
//!   six mesh sides, capped at [`CLASS_DISTANCE`], and the same cell size (2 % bins): in the
//!   validation box one class holds the whole central column. It is made lazily the first
//!   time a particle's cell needs it and cached for the run.
//! - **A particle moving through the grid.** Its force history is its past positions, for a
//!   particle moving along axis a at its slip speed (the speed relative to the fluid, the
//!   velocity the disturbance moves with relative to the particle) of c cells per step:
//!   G(zeta, c) = sum_n sum_k sum_j w_k(zeta) w_j(zeta - n c) (G_(k-j)(n+1) - G_(k-j)(n)),
//!   with w_j the particle's volume fractions in the cells along a (the divided model's
//!   satellite cubes projected on a, or the centre model's single cell) and zeta its position
//!   in its cell. This is exact for a steady motion along an axis; it is tabulated per class
//!   and particle radius (16 phases x 57 speeds from 1e-7 to 1 cell per step, per axis and
//!   direction) and interpolated. An oblique slip s gets sum_a s_a^2 G_a.
//! - Cost: one measurement is at most [`MAX_STEPS`] fluid steps on the mesh (the validation
//!   box: 1250 cells, about 2 s), one table a few million flops; per particle and step the
//!   estimate is a hash look-up and three interpolations.

use super::void_fraction::divided_offsets;
use crate::case::VoidFractionModel;
use crate::fluid::{CouplingFields, FluidProbe, FluidProperties};
use crate::geometry::Mesh;
use crate::Vec3;
use anyhow::{Context, Result};
use rayon::prelude::*;
use std::collections::HashMap;
use std::f64::consts::PI;
use std::sync::Arc;

/// Offsets (cells) along each axis the step response is recorded at.
pub const OFFSETS: usize = 8;
/// Most fluid steps of one measurement (the memory of the history sum).
pub const MAX_STEPS: usize = 2000;
/// Index distances to the mesh sides beyond this count as the same class.
pub const CLASS_DISTANCE: usize = 4;
const PHASES: usize = 16;
const SPEEDS_PER_DECADE: usize = 8;
const SPEED_DECADES: usize = 7;
const MIN_SPEED: f64 = 1e-7;

/// Cell class: capped index distances to the six sides and the cell size in 2 % bins.
type ClassKey = ([u8; 6], [i32; 3]);

/// The step response of one cell class: `g[a][m + OFFSETS][n]` is the velocity component a
/// at m cells along axis a after n steps (n = 0..=steps, g(0) = 0), per newton along a.
#[derive(Debug, Clone)]
pub struct StepResponse {
    pub g: [Vec<Vec<f64>>; 3],
    pub steps: usize,
    /// Cell size along each axis, m.
    pub h: Vec3,
}

/// G(zeta, c) of one axis and direction of motion.
#[derive(Debug, Clone)]
struct AxisTable {
    /// [phase][speed], m/s per N.
    values: Vec<[f64; SPEEDS_PER_DECADE * SPEED_DECADES + 1]>,
}

/// The tables of one class and particle radius: [axis][0: moving to -a, 1: to +a].
#[derive(Debug, Clone)]
pub struct ResponseTable {
    axes: [[AxisTable; 2]; 3],
    h: Vec3,
}

fn speed_of(i: usize) -> f64 {
    MIN_SPEED * 10f64.powf(i as f64 / SPEEDS_PER_DECADE as f64)
}

impl ResponseTable {
    /// G along the unit slip direction `s` (fluid relative to particle reversed: the particle
    /// moves along `s` relative to the fluid) at slip speed `w`, for a particle at index
    /// coordinates `zeta` (fraction of its cell along each axis, 0..1), with step `dt`.
    pub fn response(&self, zeta: [f64; 3], s: Vec3, w: f64, dt: f64) -> f64 {
        let mut g = 0.0;
        for a in 0..3 {
            let sa = s[a];
            if sa == 0.0 {
                continue;
            }
            let c = (w * sa.abs() * dt / self.h[a]).max(MIN_SPEED);
            let t = &self.axes[a][usize::from(sa > 0.0)];
            let fs = (c / MIN_SPEED).log10() * SPEEDS_PER_DECADE as f64;
            let n_speeds = SPEEDS_PER_DECADE * SPEED_DECADES;
            let fs = fs.clamp(0.0, n_speeds as f64);
            let i0 = (fs as usize).min(n_speeds - 1);
            let ws = fs - i0 as f64;
            let fp = zeta[a].rem_euclid(1.0) * PHASES as f64;
            let p0 = (fp as usize).min(PHASES - 1);
            let wp = fp - p0 as f64;
            let p1 = (p0 + 1) % PHASES;
            let at = |p: usize| t.values[p][i0] * (1.0 - ws) + t.values[p][i0 + 1] * ws;
            g += sa * sa * (at(p0) * (1.0 - wp) + at(p1) * wp);
        }
        g
    }
}

/// The particle's volume fractions in the cells along one axis, for its centre at index
/// coordinate `zeta` (cell 0 is [0, 1)): (cell offset, fraction), offsets -3..=3.
fn profile(
    model: VoidFractionModel,
    axis_offsets: &[f64],
    r_over_h: f64,
    zeta: f64,
    out: &mut [f64; 7],
) -> i64 {
    *out = [0.0; 7];
    let base = zeta.floor() as i64;
    match model {
        VoidFractionModel::Centre => {
            out[3] = 1.0;
        }
        VoidFractionModel::Divided => {
            // Satellite cubes of side s = (V_p/29)^(1/3) (module docs of void_fraction).
            let s = (4.0 / 3.0 * PI / 29.0).cbrt() * r_over_h;
            for &o in axis_offsets {
                let z = zeta + r_over_h * o;
                let (lo, hi) = (z - 0.5 * s, z + 0.5 * s);
                let mut cell = lo.floor() as i64;
                while (cell as f64) < hi {
                    let overlap = (hi.min(cell as f64 + 1.0) - lo.max(cell as f64)).max(0.0);
                    let idx = (cell - base + 3).clamp(0, 6) as usize;
                    out[idx] += overlap / s / 29.0;
                    cell += 1;
                }
            }
        }
    }
    base
}

/// Tabulate G(zeta, c) from a step response (module docs).
fn tabulate(sr: &StepResponse, model: VoidFractionModel, radius: f64) -> ResponseTable {
    let make = |a: usize, dir: f64| {
        // The divided model's satellite offsets projected on the axis.
        let axis_offsets: Vec<f64> = divided_offsets().iter().map(|o| o[a]).collect();
        let r_over_h = radius / sr.h[a];
        let g = &sr.g[a];
        let n_speeds = SPEEDS_PER_DECADE * SPEED_DECADES + 1;
        let mut values = vec![[0.0; SPEEDS_PER_DECADE * SPEED_DECADES + 1]; PHASES];
        // The profile on a fine grid of positions in a cell (it repeats from cell to cell).
        const GRID: usize = 512;
        let grid: Vec<[f64; 7]> = (0..=GRID)
            .map(|q| {
                let mut w = [0.0; 7];
                profile(
                    model,
                    &axis_offsets,
                    r_over_h,
                    q as f64 / GRID as f64 * (1.0 - 1e-12),
                    &mut w,
                );
                w
            })
            .collect();
        let lookup = |zeta: f64, out: &mut [f64; 7]| -> i64 {
            let base = zeta.floor();
            let f = (zeta - base) * GRID as f64;
            let q = (f as usize).min(GRID - 1);
            let t = f - q as f64;
            for (o, (a, b)) in out.iter_mut().zip(grid[q].iter().zip(&grid[q + 1])) {
                *o = a * (1.0 - t) + b * t;
            }
            base as i64
        };
        let (mut wk, mut wj) = ([0.0; 7], [0.0; 7]);
        for (p, row) in values.iter_mut().enumerate() {
            let zeta = (p as f64) / PHASES as f64;
            let bk = profile(model, &axis_offsets, r_over_h, zeta, &mut wk);
            for (i, v) in row.iter_mut().enumerate().take(n_speeds) {
                let c = speed_of(i);
                let mut sum = 0.0;
                for n in 0..sr.steps {
                    // The force of age n was applied n steps back along the motion.
                    let bj = lookup(zeta - dir * n as f64 * c, &mut wj);
                    let mut any = false;
                    for (k, &wkv) in wk.iter().enumerate() {
                        if wkv == 0.0 {
                            continue;
                        }
                        for (j, &wjv) in wj.iter().enumerate() {
                            if wjv == 0.0 {
                                continue;
                            }
                            let m = (bk + k as i64) - (bj + j as i64);
                            if m.unsigned_abs() as usize > OFFSETS {
                                continue;
                            }
                            any = true;
                            let gm = &g[(m + OFFSETS as i64) as usize];
                            sum += wkv * wjv * (gm[n + 1] - gm[n]);
                        }
                    }
                    if !any && (n as f64) * c > (OFFSETS + 3) as f64 {
                        break;
                    }
                }
                *v = sum;
            }
        }
        AxisTable { values }
    };
    let mut tables: Vec<AxisTable> = (0..6)
        .into_par_iter()
        .map(|i| make(i / 2, if i % 2 == 0 { -1.0 } else { 1.0 }))
        .collect();
    let mut next = || tables.remove(0);
    let axes = std::array::from_fn(|_| [next(), next()]);
    ResponseTable { axes, h: sr.h }
}

/// Cell size along each index direction: volume over the face area normal to it.
fn cell_size(mesh: &Mesh, c: usize) -> Vec3 {
    let (i, j, k) = mesh.ijk(c);
    let v = mesh.cell_volumes[c];
    Vec3::new(
        v / mesh.faces_x.area[mesh.face_x(i, j, k)].norm(),
        v / mesh.faces_y.area[mesh.face_y(i, j, k)].norm(),
        v / mesh.faces_z.area[mesh.face_z(i, j, k)].norm(),
    )
}

/// Measure the step response of cell `c` (module docs).
pub fn measure(
    probe: &dyn FluidProbe,
    mesh: &Mesh,
    props: &FluidProperties,
    dt: f64,
    c: usize,
) -> Result<StepResponse> {
    let props = FluidProperties {
        inlet_velocity: Vec3::zeros(),
        gravity: Vec3::zeros(),
        ..*props
    };
    let mut fluid = probe
        .fresh(mesh.clone(), props)
        .context("the self-response measurement's fluid solver")?;
    let h = cell_size(mesh, c);
    let hmin = h.min();
    // K G ~ 1e-7: the force K (Us - u) stays constant to that.
    let k = 1e-7 * props.viscosity * hmin / 0.2;
    let mut fields = CouplingFields::clear(mesh.n_cells());
    fields.ksl[c] = k / mesh.cell_volumes[c];
    fields.us[c] = Vec3::repeat(1.0);
    let (ci, cj, ck) = mesh.ijk(c);
    let dims = [mesh.nx, mesh.ny, mesh.nz];
    let cell_at = |a: usize, m: i64| -> Option<usize> {
        let mut ijk = [ci as i64, cj as i64, ck as i64];
        ijk[a] += m;
        if ijk[a] < 0 || ijk[a] >= dims[a] as i64 {
            None
        } else {
            Some(mesh.cell(ijk[0] as usize, ijk[1] as usize, ijk[2] as usize))
        }
    };
    let mut g: [Vec<Vec<f64>>; 3] = std::array::from_fn(|_| {
        (0..=2 * OFFSETS)
            .map(|_| Vec::with_capacity(MAX_STEPS + 1))
            .collect()
    });
    for ga in g.iter_mut() {
        for gm in ga.iter_mut() {
            gm.push(0.0);
        }
    }
    let mut steps = 0;
    for n in 1..=MAX_STEPS {
        fluid
            .step(dt, &fields)
            .with_context(|| format!("self-response measurement, step {n}"))?;
        let u = fluid.velocity();
        let mut change = 0.0f64;
        for (a, ga) in g.iter_mut().enumerate() {
            let f = k * (1.0 - u[c][a]);
            for (mi, gm) in ga.iter_mut().enumerate() {
                let m = mi as i64 - OFFSETS as i64;
                let val = cell_at(a, m).map_or(0.0, |cell| u[cell][a] / f);
                gm.push(val);
            }
            let g0 = &ga[OFFSETS];
            change = change.max((g0[n] - g0[n - 1]).abs() / g0[n].abs().max(1e-300));
        }
        steps = n;
        if n >= 20 && change < 1e-6 {
            break;
        }
    }
    Ok(StepResponse { g, steps, h })
}

/// Lazily measured responses and their tables, per cell class (and particle radius).
#[derive(Debug, Clone, Default)]
pub struct SelfResponses {
    steps: HashMap<ClassKey, Arc<StepResponse>>,
    tables: HashMap<(ClassKey, i64), Arc<ResponseTable>>,
    /// Fluid steps spent on measurements so far.
    pub measured_steps: usize,
}

fn class_key(mesh: &Mesh, c: usize) -> ClassKey {
    let (i, j, k) = mesh.ijk(c);
    let cap = |d: usize| d.min(CLASS_DISTANCE) as u8;
    let h = cell_size(mesh, c);
    let bin = |x: f64| (x.ln() / 0.02).round() as i32;
    (
        [
            cap(i),
            cap(mesh.nx - 1 - i),
            cap(j),
            cap(mesh.ny - 1 - j),
            cap(k),
            cap(mesh.nz - 1 - k),
        ],
        [bin(h.x), bin(h.y), bin(h.z)],
    )
}

fn radius_bin(r: f64) -> i64 {
    (r.ln() / 0.01).round() as i64
}

impl SelfResponses {
    /// Make sure the table for a particle of `radius` in cell `c` exists.
    #[allow(clippy::too_many_arguments)]
    pub fn prepare(
        &mut self,
        probe: &dyn FluidProbe,
        mesh: &Mesh,
        props: &FluidProperties,
        dt: f64,
        model: VoidFractionModel,
        c: usize,
        radius: f64,
    ) -> Result<()> {
        let key = class_key(mesh, c);
        let tkey = (key, radius_bin(radius));
        if self.tables.contains_key(&tkey) {
            return Ok(());
        }
        let sr = match self.steps.get(&key) {
            Some(sr) => sr.clone(),
            None => {
                let sr = Arc::new(measure(probe, mesh, props, dt, c)?);
                self.measured_steps += sr.steps;
                self.steps.insert(key, sr.clone());
                sr
            }
        };
        self.tables
            .insert(tkey, Arc::new(tabulate(&sr, model, radius)));
        Ok(())
    }

    /// The table for a particle of `radius` in cell `c` (after `prepare`).
    pub fn table(&self, mesh: &Mesh, c: usize, radius: f64) -> Option<&ResponseTable> {
        self.tables
            .get(&(class_key(mesh, c), radius_bin(radius)))
            .map(|t| t.as_ref())
    }

    /// Cell classes measured so far.
    pub fn classes(&self) -> usize {
        self.steps.len()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A step response that lives in the cell alone, G_0(n) = G (1 - exp(-n / tau)).
    fn synthetic(steps: usize, tau: f64, g_inf: f64) -> StepResponse {
        let g = std::array::from_fn(|_| {
            (0..=2 * OFFSETS)
                .map(|m| {
                    (0..=steps)
                        .map(|n| {
                            if m == OFFSETS {
                                g_inf * (1.0 - (-(n as f64) / tau).exp())
                            } else {
                                0.0
                            }
                        })
                        .collect()
                })
                .collect()
        });
        StepResponse {
            g,
            steps,
            h: Vec3::repeat(1e-3),
        }
    }

    #[test]
    fn history_sum_of_a_synthetic_response() {
        let (steps, tau, g_inf) = (400, 50.0, 2.0);
        let sr = synthetic(steps, tau, g_inf);
        let t = tabulate(&sr, VoidFractionModel::Centre, 1e-4);
        let dt = 1e-3;
        // At rest (the slowest speed): the whole step response, G_0(N).
        let full = g_inf * (1.0 - (-(steps as f64) / tau).exp());
        let at_rest = t.response([0.5; 3], Vec3::z(), 1e-12, dt);
        assert!((at_rest / full - 1.0).abs() < 1e-6, "{at_rest} {full}");
        // One cell per step: only the latest step's force is in the particle's cell.
        let one = t.response([0.5; 3], -Vec3::z(), 1e-3 / dt, dt);
        let g1 = g_inf * (1.0 - (-1.0 / tau).exp());
        assert!((one / g1 - 1.0).abs() < 1e-9, "{one} {g1}");
        // A tenth of a cell per step from the centre of the cell: 5 steps of force in it.
        let tenth = t.response([0.5; 3], -Vec3::z(), 1e-4 / dt, dt);
        let g5 = g_inf * (1.0 - (-6.0 / tau).exp());
        let g4 = g_inf * (1.0 - (-5.0 / tau).exp());
        assert!(tenth > 0.99 * g4 && tenth < 1.01 * g5, "{tenth} {g4} {g5}");
        // Oblique slip: the squared components weight the axes.
        let s = Vec3::new(0.6, 0.0, 0.8);
        assert!((t.response([0.5; 3], s, 1e-12, dt) / full - 1.0).abs() < 1e-6);
    }

    #[test]
    fn measured_response_of_a_duct_cell() {
        let patches = Mesh::walls_with_outlet_on_top();
        let h = 1e-3;
        let mesh = Mesh::cuboid(
            Vec3::zeros(),
            Vec3::new(5.0 * h, 5.0 * h, 12.0 * h),
            5,
            5,
            12,
            patches,
        );
        let props = FluidProperties {
            density: 1000.0,
            viscosity: 1.0,
            inlet_velocity: Vec3::zeros(),
            gravity: Vec3::zeros(),
        };
        let c = mesh.cell(2, 2, 5);
        // dt = 0.01 h^2 / nu.
        let dt = 0.01 * h * h * 1000.0;
        let sr = measure(&crate::fluid::native::NativeProbe, &mesh, &props, dt, c).unwrap();
        assert!(sr.steps < MAX_STEPS, "steady within the cap");
        let c_of = |a: usize, m: usize| sr.g[a][m][sr.steps] * 1.0 * h;
        // The square duct's symmetry: x and y alike; the along-axis force z differs.
        assert!((c_of(0, OFFSETS) / c_of(1, OFFSETS) - 1.0).abs() < 1e-6);
        // The discrete self-response mu h G: of the order of the continuum 0.126 less the
        // walls 2.5 cells away; the neighbours get less, and the response decays along z.
        for a in 0..3 {
            let g0 = c_of(a, OFFSETS);
            assert!(g0 > 0.08 && g0 < 0.2, "axis {a}: {g0}");
            assert!(c_of(a, OFFSETS + 1) < 0.5 * g0);
        }
        assert!(c_of(2, OFFSETS + 3).abs() < 0.1 * c_of(2, OFFSETS));
        println!(
            "mu h G: x {:.4}, z {:.4}; z neighbour {:.4}; {} steps",
            c_of(0, OFFSETS),
            c_of(2, OFFSETS),
            c_of(2, OFFSETS + 1),
            sr.steps
        );
    }
}
