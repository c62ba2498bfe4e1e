//! pEqn: one PISO corrector of model A.
//!
//! rAU = 1/A; HbyA = rAU H(U) (H includes Ksl/rho Us);
//! phiHbyA = interpolate(HbyA) . S (boundary: U_b on fixed-velocity patches, the cell's HbyA on
//! the outlet, whose velocity is zeroGradient);
//! laplacian(interpolate(rAU eps^2), p) == div(eps_f phiHbyA) + ddt(eps);
//! phi = eps_f phiHbyA - pEqn.flux();  U = HbyA - eps rAU grad(p).
//! phiHbyA carries ddtCorr with coefficient 1 on the interstitial flux (documented in mod.rs):
//! phiHbyA = interpolate(HbyA) . S + interpolate(rAU eps^n / dt) (phi^n / eps_f^n
//!           - interpolate(U^n) . S), zero on the fixed-velocity patches.

use super::fields::{inlet_pressure, pressure_gradient, State, StepInputs};
use super::linear::{Matrix7, Workspace};
use crate::fluid::InletBoundary;
use crate::geometry::mesh::PatchKind;
use anyhow::{Context, Result};

/// One corrector. `m` is the momentum matrix (unchanged), `pm` the pressure matrix (rebuilt).
/// Returns the pressure solver's iterations.
pub fn correct(
    inputs: &StepInputs,
    st: &mut State,
    m: &Matrix7,
    pm: &mut Matrix7,
    ws: &mut Workspace,
    final_corrector: bool,
) -> Result<usize> {
    let (mesh, faces, props, settings, dt, fields) = inputs.parts();
    let eps = &fields.void_fraction;
    let eps_old = st.eps_old.as_deref().unwrap_or(eps);
    let n_cells = mesh.n_cells();
    let (nx, ny, nz) = (mesh.nx, mesh.ny, mesh.nz);
    let (sy, sz) = (nx, nx * ny);

    // HbyA = (source - sum_nb a_nb U_nb) / diag.
    let mut c = 0;
    for k in 0..nz {
        for j in 0..ny {
            for i in 0..nx {
                let mut h =
                    nalgebra::Vector3::new(st.source[0][c], st.source[1][c], st.source[2][c]);
                if i > 0 {
                    h -= m.lower[0][c] * st.u[c - 1];
                }
                if i + 1 < nx {
                    h -= m.upper[0][c] * st.u[c + 1];
                }
                if j > 0 {
                    h -= m.lower[1][c] * st.u[c - sy];
                }
                if j + 1 < ny {
                    h -= m.upper[1][c] * st.u[c + sy];
                }
                if k > 0 {
                    h -= m.lower[2][c] * st.u[c - sz];
                }
                if k + 1 < nz {
                    h -= m.upper[2][c] * st.u[c + sz];
                }
                st.hbya[c] = h / m.diag[c];
                st.rau[c] = mesh.cell_volumes[c] / m.diag[c];
                st.rau_eps2[c] = st.rau[c] * eps[c] * eps[c];
                c += 1;
            }
        }
    }

    // Pressure matrix (positive form: -laplacian) and its right-hand side.
    pm.clear();
    for c in 0..n_cells {
        st.rhs[c] = -(eps[c] - eps_old[c]) * mesh.cell_volumes[c] / dt;
    }
    for (f, face) in faces.internal.iter().enumerate() {
        let (o, n, w) = (face.owner, face.neighbour, face.weight);
        let hf = w * st.hbya[o] + (1.0 - w) * st.hbya[n];
        let eps_f = w * eps[o] + (1.0 - w) * eps[n];
        // ddtCorr on the interstitial flux: the time part of interpolate(HbyA) . S,
        // interpolate(rAU eps^n / dt) interpolate(U^n) . S, is replaced by the same
        // coefficient times the old interstitial face flux phi^n / eps_f^n.
        let eps_old_f = w * eps_old[o] + (1.0 - w) * eps_old[n];
        let ddt_coeff = (w * st.rau[o] * eps_old[o] + (1.0 - w) * st.rau[n] * eps_old[n]) / dt;
        let u_old_f = w * st.u_old[o] + (1.0 - w) * st.u_old[n];
        let ddt_corr = ddt_coeff * (st.phi_old[f] / eps_old_f - u_old_f.dot(&face.s));
        let fs = eps_f * (hf.dot(&face.s) + ddt_corr);
        st.flux_star[f] = fs;
        st.rhs[o] -= fs;
        st.rhs[n] += fs;
        let a = (w * st.rau_eps2[o] + (1.0 - w) * st.rau_eps2[n]) * face.mag_s * face.delta_coeff;
        st.p_coeff[f] = a;
        pm.diag[o] += a;
        pm.diag[n] += a;
        pm.upper[face.dir][o] -= a;
        pm.lower[face.dir][n] -= a;
    }
    let inlet_p = inlet_pressure(inputs.inlet, props.density);
    for (b, face) in faces.boundary.iter().enumerate() {
        let c = face.cell;
        // ddtCorr as on internal faces where U is not fixed on the face (the outlet, a
        // pressure inlet); U^n on the face is its condition's value at the end of the last
        // step: zeroGradient where phi^n left (and everywhere on a pressure inlet), 0 where it
        // entered the outlet.
        let open_face = |u_old_b: crate::Vec3| {
            let ddt_corr = st.rau[c] * eps_old[c] / dt
                * (st.phi_b_old[b] / eps_old[c] - u_old_b.dot(&face.s_out));
            (
                eps[c] * (st.hbya[c].dot(&face.s_out) + ddt_corr),
                st.rau_eps2[c] * face.mag_s * face.delta_coeff,
            )
        };
        let (fs, a, pb) = match (face.kind, inputs.inlet) {
            (PatchKind::Wall, _) => (0.0, 0.0, 0.0),
            (PatchKind::Inlet, InletBoundary::Velocity(u)) => {
                (eps[c] * u.dot(&face.s_out), 0.0, 0.0)
            }
            (PatchKind::Inlet, InletBoundary::Pressure(_)) => {
                let (fs, a) = open_face(st.u_old[c]);
                (fs, a, inlet_p.expect("a pressure inlet"))
            }
            (PatchKind::Outlet, _) => {
                let u_old_b = if st.phi_b_old[b] >= 0.0 {
                    st.u_old[c]
                } else {
                    crate::Vec3::zeros()
                };
                let (fs, a) = open_face(u_old_b);
                (fs, a, 0.0)
            }
        };
        st.flux_star_b[b] = fs;
        st.p_coeff_b[b] = a;
        st.rhs[c] -= fs;
        // Fixed p_b: the face's part a (p_c - p_b) of the flux out, p_b on the right.
        st.rhs[c] += a * pb;
        pm.diag[c] += a;
    }

    let stats = ws
        .pcg(
            pm,
            &mut st.p,
            &st.rhs,
            settings.pressure_tolerance,
            if final_corrector {
                0.0
            } else {
                settings.pressure_rel_tol
            },
            settings.max_iterations,
        )
        .context("pressure equation")?;

    // Conservative fluxes from the solved pressure.
    for (f, face) in faces.internal.iter().enumerate() {
        st.phi[f] = st.flux_star[f] - st.p_coeff[f] * (st.p[face.neighbour] - st.p[face.owner]);
    }
    for (b, face) in faces.boundary.iter().enumerate() {
        // Fixed p_b on the outlet (0) and a pressure inlet; the other patches carry no
        // pressure flux (coefficient 0).
        let pb = match face.kind {
            PatchKind::Inlet => inlet_p.unwrap_or(0.0),
            _ => 0.0,
        };
        st.phi_b[b] = st.flux_star_b[b] + st.p_coeff_b[b] * (st.p[face.cell] - pb);
    }

    pressure_gradient(mesh, faces, &st.p, inlet_p, &mut st.grad_p);
    for c in 0..n_cells {
        st.u[c] = st.hbya[c] - eps[c] * st.rau[c] * st.grad_p[c];
    }
    Ok(stats.iterations)
}
