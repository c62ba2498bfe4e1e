//! UEqn: assembly of the momentum matrix of model A, and the momentum predictor.
//!
//! ```text
//! fvm::ddt(eps, U) - fvm::Sp(fvc::ddt(eps), U) + fvm::div(phi, U) - fvm::Sp(fvc::div(phi), U)
//!   - fvm::laplacian(nu eps, U) + fvm::Sp(Ksl/rho, U) == Ksl/rho Us      [matrix, source]
//! predictor: solve(UEqn == -eps grad(p))
//! ```
//!
//! The two Sp terms (as in CFDEM's cfdemSolverPiso) turn the conservative operators into
//! eps_old dU/dt + (influx-weighted) u.grad U: with Euler, the time part of the diagonal is
//! eps^n V / dt, and with upwind the convective diagonal is the sum of the face inflows.
//! Ksl/rho Us is part of the matrix source, so HbyA carries it (see p_eqn).

use super::fields::{State, StepInputs};
use super::linear::{Matrix7, Workspace};
use super::{ConvectionScheme, NativeFluidSettings};
use crate::fluid::{CouplingFields, InletBoundary};
use crate::geometry::mesh::PatchKind;
use crate::geometry::Mesh;
use anyhow::{Context, Result};

/// Assemble the momentum matrix and its source (without the pressure gradient) into `m` and
/// `st.source`.
pub fn assemble(inputs: &StepInputs, st: &mut State, m: &mut Matrix7) {
    let (mesh, faces, props, settings, dt, fields) = inputs.parts();
    let nu = props.viscosity / props.density;
    let rho = props.density;
    let eps = &fields.void_fraction;
    let eps_old = st.eps_old.as_deref().unwrap_or(eps);
    m.clear();
    for s in st.source.iter_mut() {
        s.fill(0.0);
    }
    for c in 0..mesh.n_cells() {
        let v = mesh.cell_volumes[c];
        // ddt(eps, U) - Sp(ddt(eps), U): diagonal eps^n V/dt, source eps^n U^n V/dt.
        let a_t = eps_old[c] * v / dt;
        let k = fields.ksl[c] / rho * v;
        m.diag[c] += a_t + k;
        for d in 0..3 {
            st.source[d][c] += a_t * st.u_old[c][d] + k * fields.us[c][d];
        }
    }
    for (f, face) in faces.internal.iter().enumerate() {
        let (o, n) = (face.owner, face.neighbour);
        let flux = st.phi[f];
        let wc = match settings.convection {
            ConvectionScheme::Upwind => {
                if flux >= 0.0 {
                    1.0
                } else {
                    0.0
                }
            }
            ConvectionScheme::Linear => face.weight,
        };
        let eps_f = face.weight * eps[o] + (1.0 - face.weight) * eps[n];
        let a = nu * eps_f * face.mag_s * face.delta_coeff;
        // div(phi, U): lower = -w F, upper = (1 - w) F, negSumDiag; then -Sp(div(phi), U).
        m.diag[o] += wc * flux - flux + a;
        m.diag[n] += -(1.0 - wc) * flux + flux + a;
        m.upper[face.dir][o] += (1.0 - wc) * flux - a;
        m.lower[face.dir][n] += -wc * flux - a;
    }
    for (b, face) in faces.boundary.iter().enumerate() {
        let c = face.cell;
        let flux = st.phi_b[b];
        let a = nu * eps[c] * face.mag_s * face.delta_coeff;
        // -Sp(div(phi), U)
        m.diag[c] -= flux;
        match face.kind {
            PatchKind::Wall => {
                // Fixed U = 0: no convective source, half-cell wall gradient.
                m.diag[c] += a;
            }
            PatchKind::Inlet => match inputs.inlet {
                InletBoundary::Velocity(ub) => {
                    m.diag[c] += a;
                    for d in 0..3 {
                        st.source[d][c] += -flux * ub[d] + a * ub[d];
                    }
                }
                // Pressure inlet, U zeroGradient either way through the face: the face
                // carries the cell's U (upwind or not), and no viscous flux.
                InletBoundary::Pressure(_) => m.diag[c] += flux,
            },
            PatchKind::Outlet => {
                if flux >= 0.0 {
                    // inletOutlet, outflow: zeroGradient.
                    m.diag[c] += flux;
                } else {
                    // inletOutlet, inflow: fixed U = 0.
                    m.diag[c] += a;
                }
            }
        }
    }
}

/// The momentum predictor: solve UEqn == -eps grad(p) for each component, from the current U.
pub fn predict(
    mesh: &Mesh,
    settings: &NativeFluidSettings,
    fields: &CouplingFields,
    st: &mut State,
    m: &Matrix7,
    ws: &mut Workspace,
) -> Result<()> {
    let eps = &fields.void_fraction;
    for d in 0..3 {
        for c in 0..mesh.n_cells() {
            st.rhs[c] = st.source[d][c] - eps[c] * st.grad_p[c][d] * mesh.cell_volumes[c];
            st.x[c] = st.u[c][d];
        }
        ws.bicgstab(
            m,
            &mut st.x,
            &st.rhs,
            settings.momentum_tolerance,
            settings.max_iterations,
        )
        .with_context(|| format!("momentum predictor, U component {d}"))?;
        for c in 0..mesh.n_cells() {
            st.u[c][d] = st.x[c];
        }
    }
    Ok(())
}
