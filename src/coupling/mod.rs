//! The one coupler of fracseal, used by every pair of fluid and particle backends.
//!
//! [`Coupler::step`] does one coupling step in the order of DESIGN.md section 3:
//! 1. from the particle state at the coupling time: eps per cell ([`void_fraction`]), then Ksl
//!    and Us per cell with the drag coefficients K^n from the previous fluid field
//!    ([`exchange`]);
//! 2. one fluid step of `time.cfd_step` with eps, Ksl and Us;
//! 3. per particle from the new fluid field: u_i, K_i^(n+1) and the explicit force
//!    (-V_p (grad p_rgh + rho g) + V_p div tau), handed over with `set_coupling`;
//! 4. the DEM sub-steps: `dem_steps_per_coupling` steps of the derived DEM step;
//! 5. removal past the outlet and insertion in the inlet channel ([`insertion`]).
//!
//! **Frozen particles** ([`Coupler::freeze_particles`]): the particle solver advances zero
//! DEM steps per coupling step (it still takes the coupling forces and reports its state,
//! so an external DEM keeps the particles), and the coupler inserts and removes nothing. A
//! fixed packed bed then sees only the fluid, on every backend pair.
//!
//! Each step returns a [`StepRecord`]. [`Coupler::state`] gives read access to the particles,
//! the fluid fields and the mesh for results, metrics and VTK output.
//!
//! **Continuity check.** `StepRecord::continuity_error` is the coupler's own check of the fluid
//! step: |Q_in - Q_out - sum_c (eps_c^(n+1) - eps_c^n) V_c / dt| / Q_in, with eps^(n+1) the void
//! fraction handed to this fluid step (particles at the start of this coupling step) and eps^n
//! the one handed to the previous fluid step (on the first step eps^n = eps^(n+1), as the fluid
//! backends take it: no volume source from the initial state). The fluid backend's own figure
//! is in `fluid_continuity_error`.
//!
//! **Injected volume** is the slurry volume that the fluid inflow carries: the cumulative fluid
//! inflow divided by (1 - c), over V_fracture. The particle volume that has actually crossed the
//! fracture inlet (by centre, net) is in `particle_volume_entered`.

pub mod exchange;
pub mod inlet;
pub mod insertion;
pub mod self_response;
pub mod void_fraction;

use crate::case::{Case, Derived};
use crate::fluid::{CouplingFields, FluidProbe, FluidSolver, FluidStepReport, InletBoundary};
use crate::geometry::mesh::PatchKind;
use crate::geometry::{Mesh, Side};
use crate::particles::{CouplingForces, ParticleSolver, ParticleState};
use crate::Vec3;
use anyhow::Context;
use exchange::{Exchange, ExchangeSettings};
use inlet::{InletControl, PressureRamp};
use insertion::{Insertion, InsertionSettings};
use serde::Serialize;
use std::sync::Arc;
use void_fraction::VoidFraction;

/// What one coupling step reports (SI units).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, serde::Deserialize)]
pub struct StepRecord {
    /// Coupling steps done.
    pub step: u64,
    /// Simulated time at the end of the step, s.
    pub time: f64,
    /// Injected slurry volume over V_fracture.
    pub injected_volumes: f64,
    /// Inlet minus outlet dynamic pressure p_rgh, inlet-area weighted, Pa.
    pub pressure_difference: f64,
    /// Fluid volume flow in through the inlet patch, m3/s.
    pub inlet_flow: f64,
    /// Fluid volume flow out through the outlet patch, m3/s.
    pub outlet_flow: f64,
    /// Cumulative fluid volume in through the inlet, m3.
    pub cumulative_inflow: f64,
    /// Cumulative fluid loss: fluid volume out of the outlet, m3.
    pub cumulative_loss: f64,
    /// Particles in the particle solver.
    pub particles: usize,
    /// Particles with their centre in the fracture (0 <= x <= L).
    pub particles_in_fracture: usize,
    /// Particle volume that has crossed x = 0 (net, by centre): in the fracture now plus
    /// removed past the outlet, m3.
    pub particle_volume_entered: f64,
    /// Particles scheduled by the inflow so far (fractional).
    pub scheduled: f64,
    pub created: u64,
    pub queued: u64,
    pub removed: u64,
    pub lost: u64,
    /// Cells at the void-fraction clamp.
    pub clamped_cells: usize,
    /// The coupler's continuity error of the fluid step (module docs), relative to Q_in.
    pub continuity_error: f64,
    /// The fluid backend's own continuity figure.
    pub fluid_continuity_error: f64,
    pub pressure_iterations: usize,
}

/// Time means over the coupling steps since the last [`Coupler::take_window_means`]. The
/// instantaneous pressure difference carries the fluid's inertial answer to every change of
/// the void fraction (particles that collide or cross cells change d(eps)/dt from one 1e-5 s
/// step to the next), so results sampled every many steps should use these means.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, serde::Deserialize)]
pub struct WindowMeans {
    /// Coupling steps in the window.
    pub steps: u64,
    /// Length of the window, s.
    pub duration: f64,
    /// Mean inlet-outlet p_rgh difference, Pa.
    pub pressure_difference: f64,
    /// Mean inlet and outlet flows, m3/s.
    pub inlet_flow: f64,
    pub outlet_flow: f64,
}

/// Read access to the coupled state.
#[derive(Clone, Copy)]
pub struct CouplerState<'a> {
    pub time: f64,
    pub mesh: &'a Mesh,
    pub particles: ParticleState<'a>,
    /// Interstitial fluid velocity per cell, m/s.
    pub velocity: &'a [Vec3],
    /// Dynamic pressure p_rgh per cell, Pa.
    pub pressure: &'a [f64],
    /// The eps, Ksl (kg m^-3 s^-1) and Us (m/s) handed to the last fluid step.
    pub fields: &'a CouplingFields,
    /// Per-particle coupling forces of the last step, in the order of `particles` only until
    /// the next insertion or removal (use them before calling `step` again).
    pub forces: &'a CouplingForces,
    /// The particle backend, for what only some backends expose (contact and fluid forces
    /// per particle, in the order of `particles`).
    pub solver: &'a dyn ParticleSolver,
}

/// Wall-clock seconds in each phase of the coupling step, summed since the coupler was made
/// (`bench run` reads them; a few `Instant`s per coupling step).
#[derive(Debug, Clone, Copy, Default, Serialize, serde::Deserialize)]
pub struct PhaseSeconds {
    /// Phase 1: void fraction, Ksl, Us (with the self-response look-ups).
    pub cell_fields_s: f64,
    /// Phase 2: the fluid solve.
    pub fluid_s: f64,
    /// Phase 3: the per-particle forces from the new fluid field.
    pub particle_forces_s: f64,
    /// Phase 4: the DEM sub-steps.
    pub dem_s: f64,
    /// Phase 5: removal past the outlet and insertion at the inlet.
    pub insertion_s: f64,
    pub steps: u64,
}

/// The coupler: owns both backends and the case.
pub struct Coupler {
    case: Case,
    derived: Derived,
    mesh: Mesh,
    fluid: Box<dyn FluidSolver>,
    particles: Box<dyn ParticleSolver>,
    pub void_fraction: VoidFraction,
    pub exchange: Exchange,
    pub insertion: Insertion,
    fields: CouplingFields,
    forces: CouplingForces,
    eps_old: Vec<f64>,
    time: f64,
    step: u64,
    cumulative_in: f64,
    cumulative_out: f64,
    last: StepRecord,
    window: WindowMeans,
    frozen: bool,
    seconds: PhaseSeconds,
    /// The inlet's condition step by step (`[inlet] mode`, a pressure test's ramp).
    inlet: InletControl,
    /// The condition of the last fluid step.
    inlet_now: InletBoundary,
    /// Injected fracture volumes before the last step.
    injected_before: f64,
}

impl Coupler {
    /// A coupler over two backends for a (validated) case. The fluid backend's mesh is the one
    /// the coupler uses; `probe` makes the fresh fluid solvers the self-response is measured
    /// on (the backend factory, `run::Backends`, picks it).
    pub fn new(
        case: Case,
        fluid: Box<dyn FluidSolver>,
        particles: Box<dyn ParticleSolver>,
        probe: Arc<dyn FluidProbe>,
    ) -> anyhow::Result<Coupler> {
        let mesh = fluid.mesh().clone();
        let n = mesh.n_cells();
        let derived = case.derived();
        let cp = &case.coupling;
        let void_fraction = VoidFraction::new(cp.void_fraction, cp.min_void_fraction, n);
        let inlet_velocity = Vec3::new(case.inlet.velocity, 0.0, 0.0);
        let mut exchange = Exchange::new(
            ExchangeSettings {
                drag_law: cp.drag_law,
                fluid_density: case.fluid.density,
                viscosity: case.fluid.viscosity,
                gravity: Vec3::new(0.0, 0.0, -case.fluid.gravity),
                inlet_velocity,
                undisturbed_velocity: cp.undisturbed_velocity,
                fluid_at_particle: cp.fluid_at_particle,
            },
            n,
        );
        exchange.configure_self_response(case.time.cfd_step, cp.void_fraction, probe);
        let mut lo = Vec3::repeat(f64::INFINITY);
        let mut hi = Vec3::repeat(f64::NEG_INFINITY);
        for p in &mesh.points {
            lo = lo.inf(p);
            hi = hi.sup(p);
        }
        let x_max = hi.x;
        let has_inlet = mesh.patch(Side::XMin).kind == PatchKind::Inlet;
        let f = &case.fracture;
        if has_inlet {
            // The DEM-only inlet channel upstream of the mesh.
            lo.x -= f.inlet_channel_length;
        }
        let insertion = Insertion::with_sizes(
            InsertionSettings {
                channel_length: f.inlet_channel_length,
                channel_width: f.inlet_width,
                height: hi.z - lo.z,
                outlet_x: if mesh.patch(Side::XMax).kind == PatchKind::Outlet {
                    x_max
                } else {
                    f64::INFINITY
                },
                radius: 0.5 * case.particles.largest_diameter(),
                concentration: case.injection.concentration,
                velocity: inlet_velocity,
                seed: case.injection.seed,
                attempts: 30,
                enabled: has_inlet && case.injection.concentration > 0.0,
                bounds_lo: lo,
                bounds_hi: hi,
            },
            case.particles.sizes(),
        );
        if derived.dem_steps_per_coupling == 0
            || derived.dem_step_s.is_nan()
            || derived.dem_step_s <= 0.0
        {
            anyhow::bail!(
                "the derived DEM step {} s is not usable",
                derived.dem_step_s
            );
        }
        let inlet = InletControl::new(&case, &mesh);
        let inlet_now = inlet.boundary(0.0, &vec![1.0; n]);
        Ok(Coupler {
            inlet,
            inlet_now,
            injected_before: 0.0,
            fields: CouplingFields::clear(n),
            forces: CouplingForces::default(),
            eps_old: vec![1.0; n],
            case,
            derived,
            mesh,
            fluid,
            particles,
            void_fraction,
            exchange,
            insertion,
            time: 0.0,
            step: 0,
            cumulative_in: 0.0,
            cumulative_out: 0.0,
            last: StepRecord::default(),
            window: WindowMeans::default(),
            frozen: false,
            seconds: PhaseSeconds::default(),
        })
    }

    pub fn case(&self) -> &Case {
        &self.case
    }
    /// Cells of the fluid mesh.
    pub fn mesh_cells(&self) -> usize {
        self.mesh.n_cells()
    }
    pub fn derived(&self) -> &Derived {
        &self.derived
    }
    /// The fluid backend (for backend-specific reports).
    pub fn fluid(&self) -> &dyn FluidSolver {
        self.fluid.as_ref()
    }
    /// The particle backend.
    pub fn particle_solver(&self) -> &dyn ParticleSolver {
        self.particles.as_ref()
    }
    /// The particle backend, to switch a measurement on (the energy ledger).
    pub fn particle_solver_mut(&mut self) -> &mut dyn ParticleSolver {
        self.particles.as_mut()
    }
    pub fn fluid_name(&self) -> &'static str {
        self.fluid.name()
    }
    pub fn particle_name(&self) -> &'static str {
        self.particles.name()
    }
    /// The record of the last step (zeros before the first).
    pub fn last_record(&self) -> &StepRecord {
        &self.last
    }
    /// True once the case's fracture volumes of slurry have been injected.
    pub fn finished(&self) -> bool {
        self.last.injected_volumes >= self.case.time.fracture_volumes
    }

    /// True where the last step is the one that finished the injection.
    pub fn finished_at_last_step(&self) -> bool {
        self.finished() && self.injected_before < self.case.time.fracture_volumes
    }

    pub fn state(&self) -> CouplerState<'_> {
        CouplerState {
            time: self.time,
            mesh: &self.mesh,
            particles: self.particles.state(),
            velocity: self.fluid.velocity(),
            pressure: self.fluid.pressure(),
            fields: &self.fields,
            forces: &self.forces,
            solver: self.particles.as_ref(),
        }
    }

    /// Freeze the particles in place (module docs): zero DEM steps per coupling step, no
    /// insertion or removal.
    pub fn freeze_particles(&mut self, frozen: bool) {
        self.frozen = frozen;
    }

    /// Insert particles directly (initial packings, validation cases). Ids must be new.
    pub fn insert_particles(&mut self, p: &[crate::particles::NewParticle]) -> anyhow::Result<()> {
        self.particles.insert(p).context("inserting particles")
    }

    /// One coupling step (module docs): the phases in their order.
    pub fn step(&mut self) -> anyhow::Result<StepRecord> {
        let dt = self.case.time.cfd_step;
        let mut clock = std::time::Instant::now();
        let mut lap = |slot: &mut f64| {
            let now = std::time::Instant::now();
            *slot += (now - clock).as_secs_f64();
            clock = now;
        };
        let mut t = self.seconds;
        self.prepare_cell_fields()?;
        lap(&mut t.cell_fields_s);
        let report = self.advance_fluid(dt)?;
        lap(&mut t.fluid_s);
        self.hand_forces_to_particles()?;
        lap(&mut t.particle_forces_s);
        self.advance_particles()?;
        lap(&mut t.dem_s);
        if !self.frozen {
            self.remove_and_insert(report.inlet_flow, dt)?;
        }
        lap(&mut t.insertion_s);
        t.steps += 1;
        self.seconds = t;
        Ok(self.record(&report, dt))
    }

    /// Wall-clock seconds in each phase so far.
    pub fn phase_seconds(&self) -> PhaseSeconds {
        self.seconds
    }

    /// Phase 1: eps, Ksl, Us from the particles at the coupling time and the previous fluid
    /// field.
    fn prepare_cell_fields(&mut self) -> anyhow::Result<()> {
        let state = self.particles.state();
        self.void_fraction.compute(&self.mesh, &state);
        self.exchange
            .prepare_self_response(&self.mesh, &self.void_fraction, &state)
            .context("measuring the fluid's self-response (coupling.undisturbed_velocity)")?;
        self.exchange.cell_fields(
            &self.mesh,
            &self.void_fraction,
            &state,
            self.fluid.velocity(),
            &mut self.fields,
        );
        Ok(())
    }

    /// Phase 2: the inlet's condition for the step, and the fluid step on those fields; its
    /// flows must be finite. Where the inlet's velocity is not fixed, the inlet channel's
    /// drag and the new particles follow the inlet's velocity of this step.
    fn advance_fluid(&mut self, dt: f64) -> anyhow::Result<FluidStepReport> {
        if self.inlet.has_inlet() {
            self.inlet_now = self
                .inlet
                .boundary(self.time + dt, &self.fields.void_fraction);
            self.fluid
                .set_inlet(self.inlet_now)
                .with_context(|| format!("setting the inlet for fluid step {}", self.step + 1))?;
        }
        let report: FluidStepReport = self
            .fluid
            .step(dt, &self.fields)
            .with_context(|| format!("fluid step {} at t = {:.6e} s", self.step + 1, self.time))?;
        if !(report.inlet_flow.is_finite() && report.outlet_flow.is_finite()) {
            anyhow::bail!(
                "the fluid solver ({}) returned non-finite flows at step {}",
                self.fluid.name(),
                self.step + 1
            );
        }
        if !self.inlet.fixed_velocity() {
            let u = self.inlet.interstitial_velocity(
                self.inlet_now,
                report.inlet_flow,
                &self.fields.void_fraction,
            );
            self.exchange.settings.inlet_velocity = u;
            self.insertion.settings.velocity = u;
        }
        Ok(report)
    }

    /// Start a pressure test (src/run/pressure_test.rs): from the next step on, the inlet
    /// pressure rises from `start_pressure` at `rate` (Pa/s), and no more particles are
    /// inserted (clean fluid).
    pub fn start_pressure_ramp(&mut self, start_pressure: f64, rate: f64) {
        self.inlet.start_ramp(PressureRamp {
            start_time: self.time,
            start_pressure,
            rate,
        });
        self.insertion.settings.enabled = false;
    }

    /// The condition of the last fluid step (before the first: of the start).
    pub fn inlet_boundary(&self) -> InletBoundary {
        self.inlet_now
    }

    /// Phase 3: per-particle forces from the new fluid field, handed to the particle solver.
    fn hand_forces_to_particles(&mut self) -> anyhow::Result<()> {
        {
            let state = self.particles.state();
            self.exchange.particle_forces(
                &self.mesh,
                &self.void_fraction,
                &state,
                self.fluid.as_ref(),
                &mut self.forces,
            );
        }
        self.particles
            .set_coupling(&self.forces)
            .context("handing the coupling forces to the particle solver")
    }

    /// Phase 4: the DEM sub-steps (none while the particles are frozen).
    fn advance_particles(&mut self) -> anyhow::Result<()> {
        let sub_steps = if self.frozen {
            0
        } else {
            self.derived.dem_steps_per_coupling
        };
        self.particles
            .advance(self.derived.dem_step_s, sub_steps)
            .with_context(|| format!("DEM sub-steps of coupling step {}", self.step + 1))
    }

    /// Phase 5: schedule insertion from the inlet flow, remove the particles that left, insert
    /// the new ones (none while the inflow is not positive).
    fn remove_and_insert(&mut self, inlet_flow: f64, dt: f64) -> anyhow::Result<()> {
        self.insertion.schedule(inlet_flow, dt);
        self.insertion.plan_removals(&self.particles.state());
        if !self.insertion.remove_ids.is_empty() {
            self.particles
                .remove(&self.insertion.remove_ids)
                .context("removing particles")?;
        }
        if inlet_flow > 0.0 {
            self.insertion.plan_insertions(&self.particles.state());
        } else {
            // No inflow (a pressure inlet the fluid leaves through): the queue waits.
            self.insertion.new_particles.clear();
        }
        if !self.insertion.new_particles.is_empty() {
            self.particles
                .insert(&self.insertion.new_particles)
                .context("inserting particles")?;
        }
        Ok(())
    }

    /// Bookkeeping after the step: time, cumulative flows, the continuity balance, the
    /// particle counts, the step record and the window means.
    fn record(&mut self, report: &FluidStepReport, dt: f64) -> StepRecord {
        self.step += 1;
        self.time = self.step as f64 * dt;
        self.cumulative_in += report.inlet_flow * dt;
        self.cumulative_out += report.outlet_flow * dt;
        if self.step == 1 {
            // As the fluid solvers do: eps^n = eps^(n+1) on the first step.
            self.eps_old.copy_from_slice(&self.fields.void_fraction);
        }
        let held_change: f64 = self
            .fields
            .void_fraction
            .iter()
            .zip(&self.eps_old)
            .zip(&self.mesh.cell_volumes)
            .map(|((new, old), v)| (new - old) * v)
            .sum::<f64>()
            / dt;
        self.eps_old.copy_from_slice(&self.fields.void_fraction);
        let imbalance = report.inlet_flow - report.outlet_flow - held_change;
        let continuity_error = imbalance.abs() / report.inlet_flow.abs().max(1e-300);
        let state = self.particles.state();
        let length = self.case.fracture.length;
        let mut in_fracture = 0usize;
        let mut volume_in = 0.0;
        for p in 0..state.len() {
            let x = state.position[p].x;
            if x >= 0.0 && x <= length {
                in_fracture += 1;
            }
            if x >= 0.0 {
                volume_in += crate::physics::sphere_volume(state.radius[p]);
            }
        }
        let c = self.case.injection.concentration;
        self.injected_before = self.last.injected_volumes;
        self.last = StepRecord {
            step: self.step,
            time: self.time,
            injected_volumes: self.cumulative_in / (1.0 - c) / self.case.fracture.volume(),
            pressure_difference: self.pressure_difference(),
            inlet_flow: report.inlet_flow,
            outlet_flow: report.outlet_flow,
            cumulative_inflow: self.cumulative_in,
            cumulative_loss: self.cumulative_out,
            particles: state.len(),
            particles_in_fracture: in_fracture,
            particle_volume_entered: volume_in + self.insertion.removed_volume,
            scheduled: self.insertion.scheduled,
            created: self.insertion.created,
            queued: self.insertion.queued(),
            removed: self.insertion.removed,
            lost: self.insertion.lost,
            clamped_cells: self.void_fraction.clamped,
            continuity_error,
            fluid_continuity_error: report.continuity_error,
            pressure_iterations: report.pressure_iterations,
        };
        let w = &mut self.window;
        w.steps += 1;
        w.duration += dt;
        w.pressure_difference += self.last.pressure_difference * dt;
        w.inlet_flow += report.inlet_flow * dt;
        w.outlet_flow += report.outlet_flow * dt;
        self.last
    }

    /// Whether both backends write checkpoints.
    pub fn checkpoints(&self) -> bool {
        self.fluid.checkpoints() && self.particles.checkpoints()
    }

    /// Write the coupled state into the empty folder `dir`: the coupler's own (`coupler.bin`:
    /// the fields handed to the fluid, the forces, the old void fraction, time and step,
    /// the cumulative flows, the window accumulators, the void-fraction entries, the
    /// exchange's arrays, the insertion's RNG position, queue and counters, a pressure test's
    /// ramp and the inlet's last condition), then each
    /// backend's in `fluid/` and `particles/`.
    pub fn save_checkpoint(&mut self, dir: &std::path::Path) -> anyhow::Result<()> {
        for sub in ["fluid", "particles"] {
            std::fs::create_dir_all(dir.join(sub))
                .with_context(|| format!("creating {}", dir.join(sub).display()))?;
        }
        self.fluid
            .save_checkpoint(&dir.join("fluid"))
            .context("writing the fluid's checkpoint")?;
        self.particles
            .save_checkpoint(&dir.join("particles"))
            .context("writing the particles' checkpoint")?;
        let state = (
            self.mesh.n_cells(),
            (&self.fields, &self.forces, &self.eps_old),
            (
                self.time,
                self.step,
                self.cumulative_in,
                self.cumulative_out,
            ),
            (&self.last, &self.window, self.frozen, &self.seconds),
            (&self.void_fraction, &self.exchange, &self.insertion),
            (self.inlet.ramp(), &self.inlet_now, self.injected_before),
        );
        crate::io::write_state(&dir.join("coupler.bin"), &state)
    }

    /// Restore what [`Coupler::save_checkpoint`] wrote, into a coupler made for the same case
    /// (instead of [`Coupler::initialise_fluid`]).
    pub fn load_checkpoint(&mut self, dir: &std::path::Path) -> anyhow::Result<()> {
        self.restore(dir, None)
    }

    /// [`Coupler::load_checkpoint`] with the particles given instead of read from
    /// `dir/particles`: the fluid and the coupler's own state from `dir`, and `particles`
    /// created in this coupler's particle solver, which need not be the backend that wrote the
    /// checkpoint. For timing another particle backend on the state a run reached (`fracseal
    /// bench run --particles liggghts`); spins and contact histories are not carried over.
    /// The coupler's per-particle arrays are recomputed from the particles at every step, so
    /// a solver that orders its particles differently is fine.
    pub fn load_checkpoint_with_particles(
        &mut self,
        dir: &std::path::Path,
        particles: &[crate::particles::NewParticle],
    ) -> anyhow::Result<()> {
        self.restore(dir, Some(particles))
    }

    fn restore(
        &mut self,
        dir: &std::path::Path,
        particles: Option<&[crate::particles::NewParticle]>,
    ) -> anyhow::Result<()> {
        type Saved = (
            usize,
            (CouplingFields, CouplingForces, Vec<f64>),
            (f64, u64, f64, f64),
            (StepRecord, WindowMeans, bool, PhaseSeconds),
            (VoidFraction, Exchange, Insertion),
            (Option<PressureRamp>, InletBoundary, f64),
        );
        let path = dir.join("coupler.bin");
        let (n, fields, clock, records, parts, inlet): Saved = crate::io::read_state(&path)?;
        anyhow::ensure!(
            n == self.mesh.n_cells() && fields.0.void_fraction.len() == n,
            "{} holds a coupling of {n} cells; this case's mesh has {}",
            path.display(),
            self.mesh.n_cells()
        );
        self.fluid
            .load_checkpoint(&dir.join("fluid"))
            .context("restoring the fluid")?;
        match particles {
            None => self
                .particles
                .load_checkpoint(&dir.join("particles"))
                .context("restoring the particles")?,
            Some(p) => self.insert_particles(p)?,
        }
        (self.fields, self.forces, self.eps_old) = fields;
        (
            self.time,
            self.step,
            self.cumulative_in,
            self.cumulative_out,
        ) = clock;
        (self.last, self.window, self.frozen, self.seconds) = records;
        let (void_fraction, exchange, insertion) = parts;
        self.void_fraction = void_fraction;
        self.exchange.restore(exchange);
        self.insertion = insertion;
        // The mode is the case's (a resume may change it); a pressure test's ramp is the run's.
        let (ramp, inlet_now, injected_before) = inlet;
        self.injected_before = injected_before;
        if let Some(r) = ramp {
            self.inlet.start_ramp(r);
        }
        self.inlet_now = inlet_now;
        Ok(())
    }

    /// Bring the fluid to its single-phase steady state before the run: the fracture already
    /// carries drilling fluid when the LCM arrives, and the start-up from rest (a pressure
    /// spike that accelerates the fluid) is not part of the sealing history. Steps the fluid
    /// alone with clear fields (eps = 1) at the CFD step until the pressure difference changes
    /// by less than `tol` (relative) over 10 steps; simulated time does not advance. Returns
    /// the steady single-phase pressure difference, Pa.
    pub fn initialise_fluid(&mut self, max_steps: usize, tol: f64) -> anyhow::Result<f64> {
        self.initialise_fluid_until(max_steps, tol, &|| false)
    }

    /// [`Coupler::initialise_fluid`] that gives up with an error as soon as `stop()` says so
    /// (a run interrupted during its start-up).
    pub fn initialise_fluid_until(
        &mut self,
        max_steps: usize,
        tol: f64,
        stop: &dyn Fn() -> bool,
    ) -> anyhow::Result<f64> {
        let dt = self.case.time.cfd_step;
        let clear = CouplingFields::clear(self.mesh.n_cells());
        let steady = crate::steady::run_to_steady(
            self,
            max_steps,
            10,
            |cp, n| {
                if stop() {
                    anyhow::bail!("interrupted during the single-phase start-up (step {n})");
                }
                if cp.inlet.has_inlet() {
                    cp.inlet_now = cp.inlet.boundary(0.0, &clear.void_fraction);
                    cp.fluid
                        .set_inlet(cp.inlet_now)
                        .context("setting the inlet for the single-phase start-up")?;
                }
                cp.fluid
                    .step(dt, &clear)
                    .with_context(|| format!("single-phase start-up step {}", n + 1))?;
                Ok(())
            },
            |cp| {
                let dp = cp.pressure_difference();
                anyhow::ensure!(
                    dp.is_finite(),
                    "the single-phase start-up diverged (pressure difference {dp})"
                );
                Ok(dp)
            },
            crate::steady::relative_change_within(tol),
        )?;
        if steady.settled {
            return Ok(steady.value);
        }
        anyhow::bail!(
            "the single-phase flow did not settle within {max_steps} steps of {dt} s (last pressure difference {:.6e} Pa)",
            steady.previous
        )
    }

    /// The means since the last call (or the start), and a new window.
    pub fn take_window_means(&mut self) -> WindowMeans {
        let mut w = std::mem::take(&mut self.window);
        if w.duration > 0.0 {
            w.pressure_difference /= w.duration;
            w.inlet_flow /= w.duration;
            w.outlet_flow /= w.duration;
        }
        w
    }

    /// Inlet minus outlet p_rgh: the inlet-face-area weighted mean over the first cell column
    /// (the inlet pressure is zeroGradient) minus the outlet's fixed p_rgh = 0 (or the last
    /// column's mean where the x+ side is not an outlet).
    ///
    /// At a pressure inlet the inlet's value is the pressure fixed on its faces.
    pub fn pressure_difference(&self) -> f64 {
        let m = &self.mesh;
        let p = self.fluid.pressure();
        // Cells of column `i` weighted by the areas of their x-faces at `face_i`.
        let mean_column = |i: usize, face_i: usize| {
            let (mut sum, mut area) = (0.0, 0.0);
            for k in 0..m.nz {
                for j in 0..m.ny {
                    let a = m.faces_x.area[m.face_x(face_i, j, k)].norm();
                    sum += a * p[m.cell(i, j, k)];
                    area += a;
                }
            }
            sum / area
        };
        let outlet = if m.patch(Side::XMax).kind == PatchKind::Outlet {
            0.0
        } else {
            mean_column(m.nx - 1, m.nx)
        };
        let inlet = match self.inlet_now {
            InletBoundary::Pressure(p) if m.patch(Side::XMin).kind == PatchKind::Inlet => p,
            _ => mean_column(0, 0),
        };
        inlet - outlet
    }
}
