//! Small test doubles of the solver traits: a fluid with a prescribed uniform flow and a
//! ballistic particle solver (no contacts) with the semi-implicit drag.

#![allow(dead_code)]

use fracseal::fluid::{CouplingFields, FluidSolver, FluidStepReport, InletBoundary};
use fracseal::geometry::mesh::PatchKind;
use fracseal::geometry::{Mesh, Side};
use fracseal::particles::{CouplingForces, NewParticle, ParticleSolver, ParticleState};
use fracseal::Vec3;

/// A fluid whose interstitial velocity is a fixed uniform `u` and whose grad p_rgh is a fixed
/// uniform vector. The inflow is sum over the inlet faces of eps_c u . S_f (eps of the first
/// column, zeroGradient), and the outflow closes the volume balance with the eps it was given
/// at this step and the step before (the same at the first step).
pub struct UniformFluid {
    pub mesh: Mesh,
    pub u: Vec<Vec3>,
    pub p: Vec<f64>,
    pub grad_p: Vec<Vec3>,
    pub div_tau: Vec<Vec3>,
    eps_old: Vec<f64>,
    started: bool,
}

impl UniformFluid {
    pub fn new(mesh: Mesh, u: Vec3, grad_p: Vec3) -> Self {
        let n = mesh.n_cells();
        UniformFluid {
            u: vec![u; n],
            p: vec![0.0; n],
            grad_p: vec![grad_p; n],
            div_tau: vec![Vec3::zeros(); n],
            eps_old: vec![1.0; n],
            started: false,
            mesh,
        }
    }
}

impl FluidSolver for UniformFluid {
    fn name(&self) -> &'static str {
        "uniform-double"
    }
    fn mesh(&self) -> &Mesh {
        &self.mesh
    }
    fn step(&mut self, dt: f64, f: &CouplingFields) -> anyhow::Result<FluidStepReport> {
        let m = &self.mesh;
        if !self.started {
            // eps^n = eps^(n+1) on the first step, as the native fluid takes it.
            self.eps_old.copy_from_slice(&f.void_fraction);
            self.started = true;
        }
        let mut q_in = 0.0;
        if m.patch(Side::XMin).kind == PatchKind::Inlet {
            for k in 0..m.nz {
                for j in 0..m.ny {
                    let c = m.cell(0, j, k);
                    q_in += f.void_fraction[c] * self.u[c].dot(&m.faces_x.area[m.face_x(0, j, k)]);
                }
            }
        }
        let held: f64 = (0..m.n_cells())
            .map(|c| (f.void_fraction[c] - self.eps_old[c]) * m.cell_volumes[c])
            .sum::<f64>()
            / dt;
        self.eps_old.copy_from_slice(&f.void_fraction);
        Ok(FluidStepReport {
            inlet_flow: q_in,
            outlet_flow: q_in - held,
            continuity_error: 0.0,
            pressure_iterations: 0,
        })
    }
    fn velocity(&self) -> &[Vec3] {
        &self.u
    }
    fn pressure(&self) -> &[f64] {
        &self.p
    }
    fn pressure_gradient(&self) -> &[Vec3] {
        &self.grad_p
    }
    fn viscous_stress_divergence(&self) -> &[Vec3] {
        &self.div_tau
    }
    /// The field is given: a velocity inlet changes nothing, a pressure inlet is refused.
    fn set_inlet(&mut self, inlet: InletBoundary) -> anyhow::Result<()> {
        match inlet {
            InletBoundary::Velocity(_) => Ok(()),
            InletBoundary::Pressure(_) => anyhow::bail!("the uniform double has no pressure inlet"),
        }
    }
}

/// Free particles under gravity and the coupling force, no contacts:
/// v' = (v + dt (F + m g + K u) / m) / (1 + dt K / m), x' = x + dt v'.
pub struct Ballistic {
    pub density: f64,
    pub gravity: Vec3,
    pub id: Vec<u64>,
    pub x: Vec<Vec3>,
    pub v: Vec<Vec3>,
    pub w: Vec<Vec3>,
    pub r: Vec<f64>,
    pub forces: CouplingForces,
    pub inserted: Vec<u64>,
    pub removed: Vec<u64>,
    /// Particles do not move at all.
    pub frozen: bool,
}

impl Ballistic {
    pub fn new(density: f64, gravity: Vec3) -> Self {
        Ballistic {
            density,
            gravity,
            id: vec![],
            x: vec![],
            v: vec![],
            w: vec![],
            r: vec![],
            forces: CouplingForces::default(),
            inserted: vec![],
            removed: vec![],
            frozen: false,
        }
    }
}

impl ParticleSolver for Ballistic {
    fn name(&self) -> &'static str {
        "ballistic-double"
    }
    fn insert(&mut self, ps: &[NewParticle]) -> anyhow::Result<()> {
        for p in ps {
            anyhow::ensure!(!self.id.contains(&p.id), "id {} reused", p.id);
            self.id.push(p.id);
            self.x.push(p.position);
            self.v.push(p.velocity);
            self.w.push(Vec3::zeros());
            self.r.push(p.radius);
            self.inserted.push(p.id);
        }
        Ok(())
    }
    fn remove(&mut self, ids: &[u64]) -> anyhow::Result<()> {
        let mut keep = 0;
        for i in 0..self.id.len() {
            if ids.contains(&self.id[i]) {
                self.removed.push(self.id[i]);
                continue;
            }
            self.id[keep] = self.id[i];
            self.x[keep] = self.x[i];
            self.v[keep] = self.v[i];
            self.w[keep] = self.w[i];
            self.r[keep] = self.r[i];
            keep += 1;
        }
        self.id.truncate(keep);
        self.x.truncate(keep);
        self.v.truncate(keep);
        self.w.truncate(keep);
        self.r.truncate(keep);
        Ok(())
    }
    fn set_coupling(&mut self, f: &CouplingForces) -> anyhow::Result<()> {
        anyhow::ensure!(f.drag_coefficient.len() == self.id.len(), "force count");
        self.forces = f.clone();
        Ok(())
    }
    fn advance(&mut self, dt: f64, steps: usize) -> anyhow::Result<()> {
        anyhow::ensure!(
            self.forces.drag_coefficient.len() == self.id.len(),
            "stale forces"
        );
        if self.frozen {
            return Ok(());
        }
        for _ in 0..steps {
            for i in 0..self.id.len() {
                let m = fracseal::physics::sphere_mass(self.density, self.r[i]);
                let k = self.forces.drag_coefficient[i];
                let f = self.forces.explicit_force[i] + m * self.gravity;
                let u = self.forces.fluid_velocity[i];
                self.v[i] = (self.v[i] + dt * (f + k * u) / m) / (1.0 + dt * k / m);
                self.x[i] += dt * self.v[i];
            }
        }
        Ok(())
    }
    fn state(&self) -> ParticleState<'_> {
        ParticleState {
            component: &[],
            id: &self.id,
            position: &self.x,
            velocity: &self.v,
            omega: &self.w,
            radius: &self.r,
        }
    }
}
