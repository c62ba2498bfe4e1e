//! Sparse 7-point matrices on the structured grid and their solvers.
//!
//! A row c holds `diag[c]`, `upper[d][c]` (the coefficient of cell c + stride_d) and
//! `lower[d][c]` (the coefficient of cell c - stride_d), d = x, y, z with strides 1, nx, nx ny.
//! Coefficients towards a missing neighbour are zero and never read.
//!
//! Solvers follow OpenFOAM's so that iteration counts and stopping points compare:
//! - PCG with DIC (diagonal incomplete Cholesky) for the symmetric pressure matrix;
//! - BiCGStab with DILU for the momentum matrix.
//!
//! DIC/DILU in the natural (x fastest) order are exact for matrices coupled only along one grid
//! direction (no fill), so they handle the thin-aperture cells (coupling across the aperture
//! is 10^3..10^4 times stronger than along the fracture).
//!
//! The stopping test is OpenFOAM's normalised residual: sum|b - A x| / normFactor, with
//! normFactor = sum(|A x - A x_ref| + |b - A x_ref|) + 1e-20 and x_ref the mean of x.

use anyhow::{bail, Result};

/// A 7-point matrix on an nx x ny x nz grid.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct Matrix7 {
    pub nx: usize,
    pub ny: usize,
    pub nz: usize,
    pub diag: Vec<f64>,
    pub upper: [Vec<f64>; 3],
    pub lower: [Vec<f64>; 3],
}

impl Matrix7 {
    pub fn new(nx: usize, ny: usize, nz: usize) -> Self {
        let n = nx * ny * nz;
        Matrix7 {
            nx,
            ny,
            nz,
            diag: vec![0.0; n],
            upper: [vec![0.0; n], vec![0.0; n], vec![0.0; n]],
            lower: [vec![0.0; n], vec![0.0; n], vec![0.0; n]],
        }
    }

    pub fn n(&self) -> usize {
        self.diag.len()
    }

    pub fn clear(&mut self) {
        self.diag.fill(0.0);
        for d in 0..3 {
            self.upper[d].fill(0.0);
            self.lower[d].fill(0.0);
        }
    }

    #[inline]
    fn strides(&self) -> [usize; 3] {
        [1, self.nx, self.nx * self.ny]
    }

    /// y = A x.
    pub fn apply(&self, x: &[f64], y: &mut [f64]) {
        let (nx, ny, nz) = (self.nx, self.ny, self.nz);
        let [_, sy, sz] = self.strides();
        let mut c = 0;
        for k in 0..nz {
            for j in 0..ny {
                for i in 0..nx {
                    let mut a = self.diag[c] * x[c];
                    if i > 0 {
                        a += self.lower[0][c] * x[c - 1];
                    }
                    if i + 1 < nx {
                        a += self.upper[0][c] * x[c + 1];
                    }
                    if j > 0 {
                        a += self.lower[1][c] * x[c - sy];
                    }
                    if j + 1 < ny {
                        a += self.upper[1][c] * x[c + sy];
                    }
                    if k > 0 {
                        a += self.lower[2][c] * x[c - sz];
                    }
                    if k + 1 < nz {
                        a += self.upper[2][c] * x[c + sz];
                    }
                    y[c] = a;
                    c += 1;
                }
            }
        }
    }
}

/// Work arrays of the solvers, allocated once.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct Workspace {
    /// Reciprocal DIC/DILU diagonal.
    rd: Vec<f64>,
    r: Vec<f64>,
    r0: Vec<f64>,
    p: Vec<f64>,
    v: Vec<f64>,
    s: Vec<f64>,
    t: Vec<f64>,
    y: Vec<f64>,
    z: Vec<f64>,
}

/// Outcome of one linear solve.
#[derive(Debug, Clone, Copy, Default)]
pub struct SolveStats {
    pub iterations: usize,
    pub initial_residual: f64,
    pub final_residual: f64,
}

impl Workspace {
    pub fn new(n: usize) -> Self {
        let z = || vec![0.0; n];
        Workspace {
            rd: z(),
            r: z(),
            r0: z(),
            p: z(),
            v: z(),
            s: z(),
            t: z(),
            y: z(),
            z: z(),
        }
    }

    /// Reciprocal diagonal of the incomplete LU (DILU; DIC when A is symmetric).
    fn factorise(&mut self, a: &Matrix7) {
        let (nx, ny, nz) = (a.nx, a.ny, a.nz);
        let (sy, sz) = (nx, nx * ny);
        let rd = &mut self.rd;
        let mut c = 0;
        for k in 0..nz {
            for j in 0..ny {
                for i in 0..nx {
                    let mut d = a.diag[c];
                    if i > 0 {
                        d -= a.lower[0][c] * a.upper[0][c - 1] * rd[c - 1];
                    }
                    if j > 0 {
                        d -= a.lower[1][c] * a.upper[1][c - sy] * rd[c - sy];
                    }
                    if k > 0 {
                        d -= a.lower[2][c] * a.upper[2][c - sz] * rd[c - sz];
                    }
                    rd[c] = 1.0 / d;
                    c += 1;
                }
            }
        }
    }

    /// w = M^-1 r with the factorised preconditioner.
    fn precondition(a: &Matrix7, rd: &[f64], r: &[f64], w: &mut [f64]) {
        let (nx, ny, nz) = (a.nx, a.ny, a.nz);
        let (sy, sz) = (nx, nx * ny);
        let mut c = 0;
        for k in 0..nz {
            for j in 0..ny {
                for i in 0..nx {
                    let mut s = r[c];
                    if i > 0 {
                        s -= a.lower[0][c] * w[c - 1];
                    }
                    if j > 0 {
                        s -= a.lower[1][c] * w[c - sy];
                    }
                    if k > 0 {
                        s -= a.lower[2][c] * w[c - sz];
                    }
                    w[c] = rd[c] * s;
                    c += 1;
                }
            }
        }
        for k in (0..nz).rev() {
            for j in (0..ny).rev() {
                for i in (0..nx).rev() {
                    let c = i + nx * (j + ny * k);
                    let mut s = 0.0;
                    if i + 1 < nx {
                        s += a.upper[0][c] * w[c + 1];
                    }
                    if j + 1 < ny {
                        s += a.upper[1][c] * w[c + sy];
                    }
                    if k + 1 < nz {
                        s += a.upper[2][c] * w[c + sz];
                    }
                    w[c] -= rd[c] * s;
                }
            }
        }
    }

    /// OpenFOAM's normFactor; leaves A x in `self.y`.
    fn norm_factor(&mut self, a: &Matrix7, x: &[f64], b: &[f64]) -> f64 {
        let n = x.len();
        let x_ref = x.iter().sum::<f64>() / n as f64;
        a.apply(x, &mut self.y);
        // The row sums of A: A applied to a field of ones (exact, as x * 1 = x).
        self.t.fill(1.0);
        a.apply(&self.t, &mut self.z);
        let mut s = 0.0;
        for c in 0..n {
            let pa = self.z[c] * x_ref;
            s += (self.y[c] - pa).abs() + (b[c] - pa).abs();
        }
        s + 1e-20
    }

    /// The start of a Krylov solve: the residual r = b - A x into `self.r`, and the
    /// normalisation factor with the statistics before the first iteration.
    fn start(&mut self, a: &Matrix7, x: &[f64], b: &[f64]) -> (f64, SolveStats) {
        let norm = self.norm_factor(a, x, b);
        for c in 0..x.len() {
            self.r[c] = b[c] - self.y[c];
        }
        let res = l1(&self.r) / norm;
        let stats = SolveStats {
            iterations: 0,
            initial_residual: res,
            final_residual: res,
        };
        (norm, stats)
    }

    /// Preconditioned conjugate gradients (DIC) for a symmetric positive definite A. Stops at
    /// the normalised residual max(tolerance, rel_tol x initial), as OpenFOAM's relTol.
    pub fn pcg(
        &mut self,
        a: &Matrix7,
        x: &mut [f64],
        b: &[f64],
        tolerance: f64,
        rel_tol: f64,
        max_iterations: usize,
    ) -> Result<SolveStats> {
        let n = x.len();
        let (norm, mut stats) = self.start(a, x, b);
        let tolerance = tolerance.max(rel_tol * stats.initial_residual);
        if stats.initial_residual < tolerance {
            return Ok(stats);
        }
        self.factorise(a);
        let mut rho_old = 1.0;
        self.p.fill(0.0);
        while stats.iterations < max_iterations {
            Self::precondition(a, &self.rd, &self.r, &mut self.z);
            let rho = dot(&self.r, &self.z);
            let beta = if stats.iterations == 0 {
                0.0
            } else {
                rho / rho_old
            };
            rho_old = rho;
            for c in 0..n {
                self.p[c] = self.z[c] + beta * self.p[c];
            }
            a.apply(&self.p, &mut self.y);
            let py = dot(&self.p, &self.y);
            if py == 0.0 || !py.is_finite() {
                break;
            }
            let alpha = rho / py;
            for c in 0..n {
                x[c] += alpha * self.p[c];
                self.r[c] -= alpha * self.y[c];
            }
            stats.iterations += 1;
            let res = l1(&self.r) / norm;
            stats.final_residual = res;
            if res < tolerance {
                return Ok(stats);
            }
        }
        check(stats, tolerance, "PCG")
    }

    /// Preconditioned BiCGStab (DILU) for a general A.
    pub fn bicgstab(
        &mut self,
        a: &Matrix7,
        x: &mut [f64],
        b: &[f64],
        tolerance: f64,
        max_iterations: usize,
    ) -> Result<SolveStats> {
        let n = x.len();
        let (norm, mut stats) = self.start(a, x, b);
        if stats.initial_residual < tolerance {
            return Ok(stats);
        }
        self.factorise(a);
        self.r0.copy_from_slice(&self.r);
        self.p.fill(0.0);
        self.v.fill(0.0);
        let (mut rho_old, mut alpha, mut omega) = (1.0, 1.0, 1.0);
        while stats.iterations < max_iterations {
            let rho = dot(&self.r0, &self.r);
            if rho == 0.0 || !rho.is_finite() {
                break;
            }
            let beta = (rho / rho_old) * (alpha / omega);
            rho_old = rho;
            for c in 0..n {
                self.p[c] = self.r[c] + beta * (self.p[c] - omega * self.v[c]);
            }
            // y = M^-1 p, v = A y
            Self::precondition(a, &self.rd, &self.p, &mut self.y);
            a.apply(&self.y, &mut self.v);
            let r0v = dot(&self.r0, &self.v);
            if r0v == 0.0 {
                break;
            }
            alpha = rho / r0v;
            for c in 0..n {
                self.s[c] = self.r[c] - alpha * self.v[c];
            }
            stats.iterations += 1;
            let sres = l1(&self.s) / norm;
            if sres < tolerance {
                for c in 0..n {
                    x[c] += alpha * self.y[c];
                }
                stats.final_residual = sres;
                return Ok(stats);
            }
            // z = M^-1 s, t = A z
            Self::precondition(a, &self.rd, &self.s, &mut self.z);
            a.apply(&self.z, &mut self.t);
            let tt = dot(&self.t, &self.t);
            omega = if tt > 0.0 {
                dot(&self.t, &self.s) / tt
            } else {
                0.0
            };
            for c in 0..n {
                x[c] += alpha * self.y[c] + omega * self.z[c];
                self.r[c] = self.s[c] - omega * self.t[c];
            }
            let res = l1(&self.r) / norm;
            stats.final_residual = res;
            if res < tolerance {
                return Ok(stats);
            }
            if omega == 0.0 {
                break;
            }
        }
        check(stats, tolerance, "BiCGStab")
    }
}

fn check(stats: SolveStats, tolerance: f64, what: &str) -> Result<SolveStats> {
    if stats.final_residual < tolerance {
        return Ok(stats);
    }
    bail!(
        "{what} did not converge: normalised residual {:.3e} (tolerance {:.1e}) after {} \
         iterations, initial {:.3e}",
        stats.final_residual,
        tolerance,
        stats.iterations,
        stats.initial_residual
    )
}

#[inline]
fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

#[inline]
fn l1(a: &[f64]) -> f64 {
    a.iter().map(|x| x.abs()).sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An anisotropic Laplacian-like SPD matrix plus a non-symmetric convection part.
    fn matrix(nx: usize, ny: usize, nz: usize, conv: f64) -> Matrix7 {
        let mut a = Matrix7::new(nx, ny, nz);
        let coef = [1.0, 1.0e4, 3.0];
        let strides = [1, nx, nx * ny];
        let dims = [nx, ny, nz];
        for c in 0..a.n() {
            let idx = [c % nx, (c / nx) % ny, c / (nx * ny)];
            a.diag[c] = 1e-3;
            for d in 0..3 {
                if idx[d] + 1 < dims[d] {
                    let u = -coef[d] - if d == 0 { conv } else { 0.0 };
                    a.upper[d][c] = -coef[d];
                    a.lower[d][c + strides[d]] = u;
                    a.diag[c] += coef[d];
                    a.diag[c + strides[d]] += -u;
                }
            }
        }
        a
    }

    fn check_solution(a: &Matrix7, x: &[f64], b: &[f64]) -> f64 {
        let mut y = vec![0.0; x.len()];
        a.apply(x, &mut y);
        let e: f64 = y.iter().zip(b).map(|(p, q)| (p - q).abs()).sum();
        e / b.iter().map(|v| v.abs()).sum::<f64>()
    }

    /// Solve the 12 x 8 x 10 test system of [`matrix`] with convection `conv` and right-hand
    /// side `rhs(c)`, from x = 0, with `solver`; returns its outcome and the relative residual
    /// of the solution.
    fn solve_test_system(
        conv: f64,
        rhs: impl Fn(usize) -> f64,
        solver: impl FnOnce(&mut Workspace, &Matrix7, &mut [f64], &[f64]) -> Result<SolveStats>,
    ) -> (Result<SolveStats>, f64) {
        let a = matrix(12, 8, 10, conv);
        let n = a.n();
        let b: Vec<f64> = (0..n).map(rhs).collect();
        let mut x = vec![0.0; n];
        let mut ws = Workspace::new(n);
        let st = solver(&mut ws, &a, &mut x, &b);
        (st, check_solution(&a, &x, &b))
    }

    #[test]
    fn pcg_solves_anisotropic_spd() {
        let (st, err) = solve_test_system(
            0.0,
            |c| ((c * 7919) % 13) as f64 - 6.0,
            |ws, a, x, b| ws.pcg(a, x, b, 1e-12, 0.0, 1000),
        );
        let st = st.unwrap();
        assert!(st.iterations > 0 && st.iterations < 200, "{st:?}");
        assert!(err < 1e-10);
    }

    #[test]
    fn bicgstab_solves_nonsymmetric() {
        let (st, err) = solve_test_system(
            5.0,
            |c| ((c * 31) % 11) as f64 - 5.0,
            |ws, a, x, b| ws.bicgstab(a, x, b, 1e-12, 1000),
        );
        let st = st.unwrap();
        assert!(st.iterations < 300, "{st:?}");
        assert!(err < 1e-10);
    }

    #[test]
    fn non_convergence_is_an_error() {
        let (st, _) = solve_test_system(0.0, |_| 1.0, |ws, a, x, b| ws.pcg(a, x, b, 1e-14, 0.0, 1));
        let e = st.unwrap_err();
        assert!(e.to_string().contains("did not converge"), "{e}");
    }
}
