//! The momentum exchange between the phases: per cell Ksl and Us for the fluid (step 1 of a
//! coupling step, DESIGN.md section 3), per particle u_i, K_i and the explicit forces for the
//! DEM (step 3).
//!
//! Decisions:
//! - **Fluid quantities at a particle** (u_i, eps_i, grad p, div tau) are the means of the cell
//!   values weighted by the particle's volume in each cell (the void-fraction weights), over its
//!   part inside the mesh: with the centre model that is the value of the cell holding the
//!   centre; with the divided model a particle crossing a cell face sees a blend that moves
//!   continuously with it. That is `coupling.fluid_at_particle = "cell"`, the default.
//! - **Interpolated** (`coupling.fluid_at_particle = "interpolated"`): the same quantities
//!   interpolated to the particle's centre, bilinear in the index coordinates along x and z
//!   between the cell centres (constant beyond the first and last centres), from the cells
//!   of the y-layer that holds the centre. Never to mesh points: with ny = 1 every mesh point
//!   lies on a no-slip wall. The drag reaction goes to the same four cells with the same
//!   weights (times the share of the particle inside the mesh), so the total drag on the
//!   particles is minus the total drag reaction on the fluid. With the cell values a particle
//!   crossing a face of the coarse wedge sees the fluid velocity jump (ramped only over its
//!   own diameter by the divided model) and is kicked at every face; in the paper's fracture
//!   that bunched particles 1.4-1.5 : 1 at the faces (DESIGN.md section 3).
//! - **Particles wholly outside the mesh.** The inlet channel is DEM-only (see
//!   `coupling::insertion`): there the fluid velocity is the inlet's interstitial velocity, eps and
//!   grad p are those of the nearest first-column cell, and div tau is zero (a plug). A particle
//!   wholly past the outlet (about to be removed) sees the nearest last-column cell.
//! - **Ksl** (kg m^-3 s^-1) of a cell is sum_i K_i w_ic / V_cell and **Us** (m/s) is
//!   sum_i K_i w_ic v_i / sum_i K_i w_ic, with w_ic the fraction of particle i's volume in the
//!   cell (only the part inside the mesh acts on the fluid). Us = 0 where Ksl = 0. K_i here uses
//!   the fluid field of the previous step (K^n), the current particle velocity and the new eps.
//! - **Explicit force** F_i = -V_p (grad p_rgh + rho_f g) + V_p div(tau): grad p = grad p_rgh +
//!   rho_f g carries the buoyancy, so there is no separate Archimedes force. The particle's own
//!   weight m g is the particle solver's (as LIGGGHTS's `fix gravity`): it is not in F_i.
//! - **Undisturbed velocity** (`coupling.undisturbed_velocity`, off by default). In unresolved
//!   CFD-DEM a lone particle drags the fluid of its own cell along, so the cell velocity is not
//!   the undisturbed velocity the drag law wants, and a settling particle falls too fast
//!   (+15 to +26 % in the Stokes regime with cells of 5 d). With the setting on:
//!   - the fluid receives the particle's own drag reaction K (v - u_und): Us carries the
//!     shift u_cell - u_und of each particle (Ksl (Us - u) = K (v - u_und) in a steady cell),
//!     so the momentum the particle loses is the momentum the fluid gains. (With the plain
//!     Ksl (v - u_cell) the fluid would get a factor 1/(1 + a) of it.) The shift is a
//!     coupler quantity: every fluid backend takes it through the usual Us field;
//!   - that force moves the cell by G K (v - u_und), so u_cell = u_und + a (v - u_und) and
//!     u_und = (u_cell - a v) / (1 - a) with a = K G (capped at [`MAX_SELF_FRACTION`]),
//!     solved by fixed point with K = K(|u_und - v|);
//!   - G is the fluid solver's own response at the run's coupling step, measured per cell
//!     class and summed over the particle's path through the grid ([`super::self_response`]):
//!     it holds the discrete operator (0.136 / (mu h) in the validation duct at dt = 0.01
//!     h^2/nu, against the continuum's 0.126 less the walls), the step (0.165 at dt =
//!     h^2/nu), the particle's place in its cell (on a face its force and its sample are
//!     shared by two cells) and its motion (at Re 0.8 it crosses a cell in 0.26 h^2/nu and
//!     sees half the steady response).
//!
//!   It is meant for isolated particles; in a dense packing the cell velocity is the true
//!   interstitial mean and the setting should stay off. The particles' eps (their own volume
//!   in the cell, 0.996 with cells of 5 d) is left as it is: it lowers Di Felice's terminal
//!   velocity by 0.6-1.1 %, which the settling validation reports inside its error.

use super::self_response::{ResponseTable, SelfResponses};
use super::void_fraction::{nearest_cell, VoidFraction};
use crate::case::{FluidAtParticle, VoidFractionModel};
use crate::fluid::{CouplingFields, FluidProbe, FluidProperties, FluidSolver};
use crate::geometry::Mesh;
use crate::particles::{CouplingForces, ParticleState};
use crate::physics::drag::DragLaw;
use crate::Vec3;
use anyhow::Result;
use rayon::prelude::*;
use std::sync::Arc;

/// Largest fraction K G of the slip the self-disturbance may take: u_und = (u_cell - a v) /
/// (1 - a) amplifies errors by 1 / (1 - a), and the lagged fluid feedback stays damped for
/// a below 1/2. Cells several particle diameters wide give a of 0.25 or less.
pub const MAX_SELF_FRACTION: f64 = 0.5;

/// Fixed-point iterations of the undisturbed-velocity estimate (it converges in a few).
const MAX_UNDISTURBED_ITERATIONS: usize = 30;

/// What the undisturbed-velocity estimate needs about one particle: the self-response table
/// of its cell and its place in the cell (index coordinates).
#[derive(Clone, Copy)]
pub struct SelfResponse<'a> {
    table: Option<&'a ResponseTable>,
    zeta: [f64; 3],
}

impl SelfResponse<'_> {
    pub fn none() -> Self {
        SelfResponse {
            table: None,
            zeta: [0.0; 3],
        }
    }
}

/// The physical settings of the exchange.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ExchangeSettings {
    pub drag_law: DragLaw,
    /// kg/m3.
    pub fluid_density: f64,
    /// Pa s.
    pub viscosity: f64,
    /// m/s2.
    pub gravity: Vec3,
    /// Interstitial velocity of the fluid in the inlet channel, m/s.
    pub inlet_velocity: Vec3,
    pub undisturbed_velocity: bool,
    pub fluid_at_particle: FluidAtParticle,
}

/// The interpolation kernel at `x` (module docs): four (cell, weight) pairs summing to 1,
/// bilinear along x and z between the cell centres, in the y-layer holding `x`.
pub fn interpolation_kernel(mesh: &Mesh, x: &Vec3) -> [(u32, f64); 4] {
    let f = mesh.index_coordinates(x);
    let axis = |f: f64, n: usize| -> [(usize, f64); 2] {
        if n < 2 {
            return [(0, 1.0), (0, 0.0)];
        }
        // Position among the centres: cell i's centre at i + 1/2.
        let xi = (f - 0.5).clamp(0.0, (n - 1) as f64);
        let i0 = (xi.floor() as usize).min(n - 2);
        let t = xi - i0 as f64;
        [(i0, 1.0 - t), (i0 + 1, t)]
    };
    let j = (f[1].floor().max(0.0) as usize).min(mesh.ny - 1);
    let (ax, az) = (axis(f[0], mesh.nx), axis(f[2], mesh.nz));
    let mut out = [(0u32, 0.0); 4];
    for (a, &(i, wi)) in ax.iter().enumerate() {
        for (b, &(k, wk)) in az.iter().enumerate() {
            out[2 * a + b] = (mesh.cell(i, j, k) as u32, wi * wk);
        }
    }
    out
}

/// The (cell, weight) pairs particle `p` samples the fluid with and gives its drag reaction
/// to: the void-fraction weights, or the interpolation kernel times the share inside the mesh
/// (empty when none is). `buf` holds the kernel.
#[inline]
fn sample_weights<'a>(
    how: FluidAtParticle,
    mesh: &Mesh,
    vf: &'a VoidFraction,
    state: &ParticleState,
    p: usize,
    buf: &'a mut [(u32, f64); 4],
) -> &'a [(u32, f64)] {
    match how {
        FluidAtParticle::Cell => vf.weights(p),
        FluidAtParticle::Interpolated => {
            let inside = vf.inside_fraction[p];
            if inside == 0.0 {
                return &[];
            }
            *buf = interpolation_kernel(mesh, &state.position[p]);
            for e in buf.iter_mut() {
                e.1 *= inside;
            }
            &buf[..]
        }
    }
}

/// Per-particle exchange quantities and reusable per-cell sums.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct Exchange {
    pub settings: ExchangeSettings,
    /// Per particle (order of the last state): eps at the particle.
    pub eps_p: Vec<f64>,
    /// Per cell: sum of K w (kg/s), scratch.
    k_sum: Vec<f64>,
    /// Per cell: sum of K w v, scratch.
    kv_sum: Vec<Vec3>,
    /// Per particle: K^n of step 1 and the shift u_cell - u_und of its Us (zero with the
    /// setting off), scratch.
    k_n: Vec<(f64, Vec3)>,
    /// The coupling step and void-fraction model the self-response is measured for, and the
    /// probe that measures it (set by the coupler; `None`: no correction even with the
    /// setting on).
    /// Not in a checkpoint: the coupler configures it again on resume.
    #[serde(skip)]
    self_response_for: Option<(f64, VoidFractionModel, Arc<dyn FluidProbe>)>,
    /// The measured self-responses (module docs of `self_response`). Not in a checkpoint:
    /// a resumed run measures them again on demand (a measurement is a deterministic function
    /// of the mesh, the cell class and the radius, so the forces are the same).
    #[serde(skip)]
    pub self_responses: SelfResponses,
    /// Per particle: (K, u, explicit force, eps) of step 3, scratch.
    scratch: Vec<(f64, Vec3, Vec3, f64)>,
}

/// Volume-weighted mean of a per-cell quantity over the particle's part inside the mesh;
/// `None` when none is inside.
#[inline]
fn weighted_mean<T>(entries: &[(u32, f64)], f: impl Fn(usize) -> T) -> Option<T>
where
    T: std::ops::Add<Output = T> + std::ops::Mul<f64, Output = T> + Copy,
{
    let mut acc: Option<T> = None;
    let mut total = 0.0;
    for &(c, w) in entries {
        let v = f(c as usize) * w;
        acc = Some(match acc {
            Some(a) => a + v,
            None => v,
        });
        total += w;
    }
    if total > 0.0 {
        acc.map(|a| a * (1.0 / total))
    } else {
        None
    }
}

impl Exchange {
    /// Take the state of a checkpoint (`saved`, read back), keeping this exchange's probe
    /// configuration and measured self-responses, which a checkpoint does not hold.
    pub fn restore(&mut self, mut saved: Exchange) {
        saved.self_response_for = self.self_response_for.take();
        saved.self_responses = std::mem::take(&mut self.self_responses);
        *self = saved;
    }

    pub fn new(settings: ExchangeSettings, n_cells: usize) -> Self {
        Exchange {
            settings,
            eps_p: Vec::new(),
            k_sum: vec![0.0; n_cells],
            kv_sum: vec![Vec3::zeros(); n_cells],
            k_n: Vec::new(),
            self_response_for: None,
            self_responses: SelfResponses::default(),
            scratch: Vec::new(),
        }
    }

    /// The coupling step (s) and void-fraction model the self-response is measured for.
    pub fn configure_self_response(
        &mut self,
        cfd_step: f64,
        model: VoidFractionModel,
        probe: Arc<dyn FluidProbe>,
    ) {
        self.self_response_for = Some((cfd_step, model, probe));
    }

    /// With the setting on: measure (once per cell class) the self-response of every cell
    /// that holds a particle centre. Call before `cell_fields` each step.
    pub fn prepare_self_response(
        &mut self,
        mesh: &Mesh,
        vf: &VoidFraction,
        state: &ParticleState,
    ) -> Result<()> {
        let Some((dt, model, probe)) = self.self_response_for.clone() else {
            return Ok(());
        };
        if !self.settings.undisturbed_velocity {
            return Ok(());
        }
        let props = FluidProperties {
            density: self.settings.fluid_density,
            viscosity: self.settings.viscosity,
            inlet_velocity: Vec3::zeros(),
            gravity: Vec3::zeros(),
        };
        for p in 0..state.len() {
            if vf.inside_fraction[p] == 0.0 {
                continue;
            }
            if let Some(c) = mesh.locate(&state.position[p]) {
                self.self_responses.prepare(
                    probe.as_ref(),
                    mesh,
                    &props,
                    dt,
                    model,
                    c,
                    state.radius[p],
                )?;
            }
        }
        Ok(())
    }

    /// Fluid velocity and eps at particle `p` from the cell fields (module docs), and the
    /// size h of its cell.
    #[inline]
    fn local(
        &self,
        mesh: &Mesh,
        vf: &VoidFraction,
        state: &ParticleState,
        p: usize,
        velocity: &[Vec3],
    ) -> (Vec3, f64, SelfResponse<'_>) {
        let mut buf = [(0, 0.0); 4];
        let sats = sample_weights(
            self.settings.fluid_at_particle,
            mesh,
            vf,
            state,
            p,
            &mut buf,
        );
        match weighted_mean(sats, |c| velocity[c]) {
            Some(u) => {
                let eps = weighted_mean(sats, |c| vf.eps[c]).unwrap_or(1.0);
                // The table of the cell holding the centre (module docs of self_response).
                let x = &state.position[p];
                let resp = match mesh.locate(x) {
                    Some(c) if self.settings.undisturbed_velocity => SelfResponse {
                        table: self.self_responses.table(mesh, c, state.radius[p]),
                        zeta: mesh.index_coordinates(x),
                    },
                    _ => SelfResponse::none(),
                };
                (u, eps, resp)
            }
            None => {
                let c = nearest_cell(mesh, &state.position[p]);
                let u = if state.position[p].x < mesh.cell_centres[c].x {
                    self.settings.inlet_velocity
                } else {
                    velocity[c]
                };
                (u, vf.eps[c], SelfResponse::none())
            }
        }
    }

    /// Drag coefficient and the fluid velocity the drag uses, with the undisturbed-velocity
    /// correction where `resp` holds a table (setting on, particle in the mesh): the fluid
    /// receives the particle's drag reaction K (v - u_und) (see `cell_fields`), which moves the
    /// cell by G K (v - u_und), so u_und = (u_cell - a v) / (1 - a) with a = K G, G the
    /// measured self-response at the slip, solved by fixed point.
    #[inline]
    fn drag(&self, d: f64, eps: f64, u_cell: Vec3, v: Vec3, resp: &SelfResponse) -> (f64, Vec3) {
        let s = &self.settings;
        let law = |w: f64| {
            s.drag_law
                .coefficient(d, eps, s.fluid_density, s.viscosity, w)
        };
        let (Some(table), Some((dt, _, _))) = (resp.table, &self.self_response_for) else {
            return (law((u_cell - v).norm()), u_cell);
        };
        let mut u = u_cell;
        let mut k = law((u - v).norm());
        for _ in 0..MAX_UNDISTURBED_ITERATIONS {
            let slip = v - u;
            let w = slip.norm();
            if w == 0.0 {
                break;
            }
            let g = table.response(resp.zeta, slip / w, w, *dt);
            let a = (k * g).clamp(0.0, MAX_SELF_FRACTION);
            let next = (u_cell - a * v) / (1.0 - a);
            let moved = (next - u).norm();
            u = next;
            k = law((u - v).norm());
            if moved <= 1e-12 * (u_cell - v).norm() {
                break;
            }
        }
        (k, u)
    }

    /// Step 1: Ksl and Us per cell from the particles (after `vf.compute`) and the fluid
    /// velocity of the previous step. Fills `fields` (eps from `vf`).
    pub fn cell_fields(
        &mut self,
        mesh: &Mesh,
        vf: &VoidFraction,
        state: &ParticleState,
        velocity: &[Vec3],
        fields: &mut CouplingFields,
    ) {
        let n = mesh.n_cells();
        fields.void_fraction.resize(n, 1.0);
        fields.ksl.resize(n, 0.0);
        fields.us.resize(n, Vec3::zeros());
        fields.void_fraction.copy_from_slice(&vf.eps);
        self.k_sum.iter_mut().for_each(|k| *k = 0.0);
        self.kv_sum.iter_mut().for_each(|k| *k = Vec3::zeros());
        // K^n per particle on the threads, then the sums into cells in particle order.
        let mut k_n = std::mem::take(&mut self.k_n);
        k_n.resize(state.len(), (0.0, Vec3::zeros()));
        {
            let this = &*self;
            k_n.par_iter_mut().enumerate().for_each(|(p, k)| {
                *k = if vf.inside_fraction[p] == 0.0 {
                    (0.0, Vec3::zeros())
                } else {
                    let (u, eps, resp) = this.local(mesh, vf, state, p, velocity);
                    let (k, u_und) =
                        this.drag(2.0 * state.radius[p], eps, u, state.velocity[p], &resp);
                    (k, u - u_und)
                };
            });
        }
        for (p, &(k, shift)) in k_n.iter().enumerate() {
            // With the correction the fluid receives K (v - u_und): Us carries the shift
            // u_cell - u_und, so Ksl (Us - u) = K (v - u_und) in a steady cell.
            let v = state.velocity[p] + shift;
            let mut buf = [(0, 0.0); 4];
            let how = self.settings.fluid_at_particle;
            for &(c, w) in sample_weights(how, mesh, vf, state, p, &mut buf) {
                self.k_sum[c as usize] += k * w;
                self.kv_sum[c as usize] += k * w * v;
            }
        }
        self.k_n = k_n;
        for c in 0..n {
            let k = self.k_sum[c];
            fields.ksl[c] = k / mesh.cell_volumes[c];
            fields.us[c] = if k > 0.0 {
                self.kv_sum[c] / k
            } else {
                Vec3::zeros()
            };
        }
    }

    /// Step 3: per particle u_i, K_i^(n+1) and the explicit force from the new fluid field.
    pub fn particle_forces(
        &mut self,
        mesh: &Mesh,
        vf: &VoidFraction,
        state: &ParticleState,
        fluid: &dyn FluidSolver,
        forces: &mut CouplingForces,
    ) {
        let np = state.len();
        let s = self.settings;
        forces.drag_coefficient.resize(np, 0.0);
        forces.fluid_velocity.resize(np, Vec3::zeros());
        forces.explicit_force.resize(np, Vec3::zeros());
        self.eps_p.resize(np, 1.0);
        let velocity = fluid.velocity();
        let grad_p = fluid.pressure_gradient();
        let div_tau = fluid.viscous_stress_divergence();
        let mut out = std::mem::take(&mut self.scratch);
        out.resize(np, (0.0, Vec3::zeros(), Vec3::zeros(), 1.0));
        {
            let this = &*self;
            out.par_iter_mut().enumerate().for_each(|(p, o)| {
                let r = state.radius[p];
                let v_p = crate::physics::sphere_volume_stepwise(r);
                let (u_cell, eps, resp) = this.local(mesh, vf, state, p, velocity);
                let (k, u) = this.drag(2.0 * r, eps, u_cell, state.velocity[p], &resp);
                let mut buf = [(0, 0.0); 4];
                let sats = sample_weights(s.fluid_at_particle, mesh, vf, state, p, &mut buf);
                let (gp, div_tau_p) = match weighted_mean(sats, |c| grad_p[c]) {
                    Some(g) => (g, weighted_mean(sats, |c| div_tau[c]).unwrap_or_default()),
                    None => (
                        grad_p[nearest_cell(mesh, &state.position[p])],
                        Vec3::zeros(),
                    ),
                };
                let force = -v_p * (gp + s.fluid_density * s.gravity) + v_p * div_tau_p;
                *o = (k, u, force, eps);
            });
        }
        for (p, &(k, u, force, eps)) in out.iter().enumerate() {
            self.eps_p[p] = eps;
            forces.drag_coefficient[p] = k;
            forces.fluid_velocity[p] = u;
            forces.explicit_force[p] = force;
        }
        self.scratch = out;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fluid::native::NativeProbe;
    use crate::particles::ParticleState;

    fn settings(on: bool) -> ExchangeSettings {
        ExchangeSettings {
            drag_law: DragLaw::DiFelice,
            fluid_density: 1000.0,
            viscosity: 0.01,
            gravity: Vec3::new(0.0, 0.0, -9.81),
            inlet_velocity: Vec3::x(),
            undisturbed_velocity: on,
            fluid_at_particle: FluidAtParticle::Cell,
        }
    }

    /// A wedge of 5 x 1 x 4 cells with a sheared, converging flow and particles everywhere:
    /// across faces, past the last centres, straddling the inlet.
    fn sheared_wedge() -> (Mesh, Vec<Vec3>, Vec<u64>, Vec<Vec3>, Vec<Vec3>, Vec<f64>) {
        let mut case = crate::case::Case::default();
        case.fracture.length = 0.01;
        case.fracture.height = 0.008;
        case.mesh.nx = 5;
        case.mesh.nz = 4;
        let mesh = Mesh::wedge(&case);
        let velocity: Vec<Vec3> = mesh
            .cell_centres
            .iter()
            .map(|c| Vec3::new(1.0 + 80.0 * c.x, 0.1 * c.z / 0.008, 50.0 * c.x * c.z))
            .collect();
        let pos: Vec<Vec3> = (0..40)
            .map(|i| {
                let t = i as f64 / 40.0;
                Vec3::new(
                    -0.3e-3 + 10.4e-3 * t,
                    0.0,
                    0.2e-3 + 7.6e-3 * ((7.0 * t) % 1.0),
                )
            })
            .collect();
        let id: Vec<u64> = (0..40).collect();
        let vel: Vec<Vec3> = (0..40)
            .map(|i| Vec3::new(0.5 + 0.01 * i as f64, 0.0, -0.02))
            .collect();
        let r = vec![0.15e-3; 40];
        (mesh, velocity, id, pos, vel, r)
    }

    #[test]
    fn the_drag_on_the_particles_is_minus_the_reaction_on_the_fluid() {
        let (mesh, velocity, id, pos, vel, r) = sheared_wedge();
        let omega = vec![Vec3::zeros(); id.len()];
        let state = ParticleState {
            component: &[],
            id: &id,
            position: &pos,
            velocity: &vel,
            omega: &omega,
            radius: &r,
        };
        let mut vf = VoidFraction::new(VoidFractionModel::Divided, 0.1, mesh.n_cells());
        vf.compute(&mesh, &state);
        for how in [FluidAtParticle::Cell, FluidAtParticle::Interpolated] {
            let mut ex = Exchange::new(
                ExchangeSettings {
                    fluid_at_particle: how,
                    ..settings(false)
                },
                mesh.n_cells(),
            );
            let mut fields = CouplingFields::clear(mesh.n_cells());
            ex.cell_fields(&mesh, &vf, &state, &velocity, &mut fields);
            // On the particles: K (u_p - v), with the share inside the mesh acting on the fluid.
            let mut on_particles = Vec3::zeros();
            for p in 0..id.len() {
                let (u, _, _) = ex.local(&mesh, &vf, &state, p, &velocity);
                on_particles += ex.k_n[p].0 * vf.inside_fraction[p] * (u - vel[p]);
            }
            let mut on_fluid = Vec3::zeros();
            for c in 0..mesh.n_cells() {
                on_fluid += fields.ksl[c] * mesh.cell_volumes[c] * (fields.us[c] - velocity[c]);
            }
            let scale = on_particles.norm();
            assert!(scale > 0.0);
            assert!(
                (on_particles + on_fluid).norm() < 1e-12 * scale,
                "{how:?}: {on_particles} against {on_fluid}"
            );
        }
    }

    #[test]
    fn the_kernel_is_bilinear_between_centres_and_continuous_across_faces() {
        let (mesh, _, _, _, _, _) = sheared_wedge();
        // A field linear in the index coordinates (cell (i, k)'s value at i + 1/2, k + 1/2:
        // the wedge's centroids sit slightly off the index centres) is reproduced inside the
        // hull of the centres.
        let linear = |f: [f64; 3]| 3.0 + 2.0 * f[0] - 0.7 * f[2];
        let at = |x: Vec3| -> f64 {
            interpolation_kernel(&mesh, &x)
                .iter()
                .map(|&(c, w)| {
                    let (i, _, k) = mesh.ijk(c as usize);
                    w * linear([i as f64 + 0.5, 0.0, k as f64 + 0.5])
                })
                .sum()
        };
        for (x, z) in [
            (1.0e-3, 1.0e-3),
            (2.7e-3, 3.3e-3),
            (8.99e-3, 6.9e-3),
            (5.0e-3, 4.0e-3),
        ] {
            let p = Vec3::new(x, 0.0, z);
            let want = linear(mesh.index_coordinates(&p));
            assert!((at(p) - want).abs() < 1e-9, "{p}: {} vs {want}", at(p));
        }
        // Across the face at x = 4 mm: no jump; the weights sum to 1.
        let (a, b) = (
            Vec3::new(4e-3 - 1e-9, 0.0, 3e-3),
            Vec3::new(4e-3 + 1e-9, 0.0, 3e-3),
        );
        // 2e-9 m apart on a gradient of 1 per mm: 2e-6.
        assert!((at(a) - at(b)).abs() < 3e-6, "{} {}", at(a), at(b));
        let sum: f64 = interpolation_kernel(&mesh, &a).iter().map(|e| e.1).sum();
        assert!((sum - 1.0).abs() < 1e-15);
        // Beyond the last centre: the last column's values.
        let edge = Vec3::new(9.8e-3, 0.0, 1.0e-3);
        assert!((at(edge) - linear([4.5, 0.0, 0.5])).abs() < 1e-9);
    }

    #[test]
    fn undisturbed_velocity_removes_the_measured_self_disturbance() {
        let h = 4e-3;
        let patches = Mesh::walls_with_outlet_on_top();
        let mesh = Mesh::cuboid(
            Vec3::zeros(),
            Vec3::new(5.0 * h, 5.0 * h, 10.0 * h),
            5,
            5,
            10,
            patches,
        );
        let dt = 0.02 * h * h * 1000.0 / 0.01;
        let mut ex = Exchange::new(settings(true), mesh.n_cells());
        ex.configure_self_response(dt, VoidFractionModel::Divided, Arc::new(NativeProbe));
        let x = Vec3::new(2.5 * h, 2.5 * h, 5.5 * h);
        let (id, r) = ([1u64], [0.4e-3]);
        let (pos, vel) = ([x], [Vec3::new(0.0, 0.0, -0.01)]);
        let state = ParticleState {
            component: &[],
            id: &id,
            position: &pos,
            velocity: &vel,
            omega: &[Vec3::zeros()],
            radius: &r,
        };
        let mut vf = VoidFraction::new(VoidFractionModel::Divided, 0.1, mesh.n_cells());
        vf.compute(&mesh, &state);
        ex.prepare_self_response(&mesh, &vf, &state).unwrap();
        assert_eq!(ex.self_responses.classes(), 1);
        let c = mesh.locate(&x).unwrap();
        let resp = SelfResponse {
            table: ex.self_responses.table(&mesh, c, r[0]),
            zeta: mesh.index_coordinates(&x),
        };
        let table = resp.table.expect("prepared");
        let (d, eps, v) = (0.8e-3, 0.99, vel[0]);
        // The cell was dragged down by the particle: u_cell points along v.
        let u_cell = Vec3::new(0.0, 0.0, -0.001);
        let (k, u) = ex.drag(d, eps, u_cell, v, &resp);
        // Fixed point: u_cell - u = K G (v - u), G the table's at the slip.
        let w = (v - u).norm();
        let g = table.response(resp.zeta, (v - u) / w, w, dt);
        let a = k * g;
        assert!(a > 0.01 && a < MAX_SELF_FRACTION, "{a}");
        let resid = (u_cell - u) - a * (v - u);
        assert!(resid.norm() < 1e-10 * u_cell.norm(), "{resid}");
        // The undisturbed velocity lies beyond the cell's, away from v; K is Di Felice's at it.
        assert!(u.z > u_cell.z);
        assert!((k / DragLaw::DiFelice.coefficient(d, eps, 1000.0, 0.01, w) - 1.0).abs() < 1e-14);
        // Off, or without a table: the cell velocity as it is, and Us is the particle's.
        let off = Exchange::new(settings(false), 1);
        assert_eq!(off.drag(d, eps, u_cell, v, &SelfResponse::none()).1, u_cell);
        let mut fields = CouplingFields::clear(mesh.n_cells());
        let velocity = vec![u_cell; mesh.n_cells()];
        let mut off = Exchange::new(settings(false), mesh.n_cells());
        off.configure_self_response(dt, VoidFractionModel::Divided, Arc::new(NativeProbe));
        off.prepare_self_response(&mesh, &vf, &state).unwrap();
        assert_eq!(off.self_responses.classes(), 0);
        off.cell_fields(&mesh, &vf, &state, &velocity, &mut fields);
        assert!((fields.us[c] - v).norm() < 1e-15);
        // On: the fluid gets K (v - u_und): Us shifted by u_cell - u_und.
        let u_on = {
            let (u_c, eps_p, resp_p) = ex.local(&mesh, &vf, &state, 0, &velocity);
            assert!(resp_p.table.is_some());
            ex.drag(d, eps_p, u_c, v, &resp_p).1
        };
        ex.cell_fields(&mesh, &vf, &state, &velocity, &mut fields);
        let kc = fields.ksl[c] * mesh.cell_volumes[c];
        assert!(
            (fields.us[c] - (v + u_cell - u_on)).norm() < 1e-9 * v.norm(),
            "{}",
            fields.us[c]
        );
        assert!(kc > 0.0);
    }
}
