//! The Ergun packed bed (the paper's section 3.4, Fig. 4): a random bed of equal spheres is
//! poured with the particle solver into a square duct of side `width_d` diameters, settled and
//! frozen; fluid is then pushed through it at several superficial velocities (Re < 1).
//!
//! Decisions:
//! - **Pour.** The spheres start at random non-overlapping positions (random sequential
//!   addition, `particles::packing::random_box_packing`) at a volume fraction of 0.3 in a box as
//!   wide as the duct, and fall under `pour_gravity_g` (5) times gravity (down z) onto its
//!   floor, through the [`Backends`](crate::run::Backends) particle solver. The pour only makes a bed, so its material
//!   is chosen for that: restitution 0.1 (strong normal damping, the contact law's own), friction
//!   0.1 (it packs the bed to the paper's eps of 0.42; at 0.3 and 0.5 the bed is looser, 0.445
//!   and 0.46), Young's modulus 0.1 GPa (the softest of the paper's sweep: the overlaps under the
//!   bed's own weight at 5 g stay below 0.1 % of d, and the DEM step, 0.2 Rayleigh times with no
//!   1e-7 s cap since there is no fluid, is 2.5 us). The bed is at rest when its fastest sphere is
//!   below 1 % of sqrt(g d) (2.2 mm/s), after at least one fall time; a bed not at rest within 8
//!   fall times is an error. 2,500 spheres settle in about 0.1 s of pour (about 40,000 steps).
//!   The frozen bed is then turned so that its floor lies in the plane x = 0 and the flow runs
//!   along +x.
//! - **Freeze.** [`FrozenBed`] is a particle solver that holds the spheres where they are:
//!   the coupler computes eps, Ksl and Us from it through its production code path (divided
//!   void fraction, the case's drag law), and the bed does not move.
//! - **Mesh.** A box duct with cells of width / `cells_across` (3.3 d by default, as the paper's
//!   3-5 d); two clear cell columns upstream of the bed (x < 0) carry the plug inlet (U there is
//!   the superficial velocity); the outlet lies inside the bed, at least 2 d below its top
//!   (spheres wholly past it are removed by the coupler, as in production; the part inside the
//!   mesh of those that straddle it counts in eps, as everywhere). Walls on
//!   the four sides: their channelling is in the measured eps field, so in both the simulation
//!   and the drag law's value.
//! - **Measured section.** The bed columns after the first [`ENTRY_COLUMNS`] (2) up to the
//!   outlet. The drag acts on the collocated solver's cell-centred velocity, which answers the
//!   central pressure gradient (the mean of the cell's two face gradients), not the face flux:
//!   where the resistance changes from one column to the next, a column's cell velocity is off
//!   by about the change (eps 0.414 against 0.422 is 11 % in resistance, and the columns' cell
//!   velocities were 0.95 and 1.04 U). At the jump from clear fluid to bed it is about 0.77 U in
//!   the first bed column and 1.03-1.07 U in the second; the pour's floor also leaves a
//!   wall-ordered layer in the first. Those two columns are the entrance, left out of both the
//!   simulation's and the drag law's value. Inside the section the columns' own drops scatter by
//!   up to 5 % about the drag law's (the column CSV), but these errors alternate and cancel in
//!   the section's mean.
//! - **Simulated dp/L.** Per column, the drop between its two faces over its length, with the face
//!   pressures the finite volumes balance the drag with (the mean of the two neighbouring
//!   columns' mean p_rgh, and p_rgh = 0 on the outlet face); dp/L is the mean over the measured
//!   columns = (p_face_in - p_out) / L. Steady state: it changes by less than 1e-7 in 10 steps.
//! - **Drag-law implied value, cell by cell.** Per column, the cells act as parallel channels
//!   under one pressure gradient G: the superficial velocity U_c of each cell solves
//!   `DragLaw::bed_gradient(d, eps_c, rho, mu, U_c) = G` (for Di Felice the full C_d(Re_p) and chi(Re_p),
//!   `physics::drag::di_felice_bed_gradient`, model A: G = F / (eps V)), and G is the one for
//!   which the mean of U_c over the column is U. The implied dp/L is the mean of G over the
//!   measured columns. It uses the measured eps field alone, not the simulated flow. It neglects
//!   viscous shear between cells and at the walls (mu / h^2 is about 1e-3 of Ksl / eps here), and
//!   it lets the flow redistribute freely between columns: by the minimum-dissipation principle
//!   that is a lower bound on the pressure drop of the eps field, so the simulation sits about
//!   1 % above it where eps varies from cell to cell along the flow.
//! - **Ergun** at the mean eps of the measured columns (the mean of their cells' eps). The
//!   Gidaspow drag law (Ergun's form below eps 0.8) shows the same measurement against a law
//!   whose implied value for a uniform bed is Ergun itself; its gap to Ergun is the eps field's
//!   heterogeneity.

use super::percent;
use crate::fluid::FluidProperties;
use crate::run::Backends;
use crate::case::{Case, DemStep};
use crate::coupling::Coupler;
use crate::fluid::FluidSolver;
use crate::geometry::mesh::{Patch, PatchKind};
use crate::geometry::Mesh;
use crate::particles::packing::random_box_packing;
use crate::particles::{CouplingForces, NewParticle, ParticleSolver, ParticleState};
use crate::physics::drag::DragLaw;
use crate::physics::reference::ergun_dp_dl;
use crate::physics::{bisect, Midpoint};
use crate::steady::{relative_change_within, run_to_steady};
use crate::Vec3;
use anyhow::{ensure, Context, Result};
use serde::Serialize;

/// Settings of the packed-bed validation (SI units).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ErgunSettings {
    pub diameter: f64,
    pub particles: usize,
    /// Duct side in diameters.
    pub width_d: f64,
    pub cells_across: usize,
    pub particle_density: f64,
    pub youngs_modulus: f64,
    pub friction: f64,
    /// Restitution during the pour (only to make a bed: low, so that it comes to rest soon).
    pub pour_restitution: f64,
    pub pour_gravity_g: f64,
    /// The bed is at rest when its fastest sphere is below this fraction of sqrt(g d).
    pub rest_fraction: f64,
    pub fluid_density: f64,
    pub viscosity: f64,
    /// Superficial velocities, m/s.
    pub velocities: Vec<f64>,
    pub drag_law: DragLaw,
    pub seed: u64,
}

impl Default for ErgunSettings {
    /// 2,500 glass spheres of 1 mm in a 10 mm duct, the paper's 15 mPa s fluid, Re 0.07 to
    /// 0.33; the pour's material as in the module docs.
    fn default() -> Self {
        ErgunSettings {
            diameter: 1e-3,
            particles: 2500,
            width_d: 10.0,
            cells_across: 3,
            particle_density: 2500.0,
            youngs_modulus: 1e8,
            friction: 0.1,
            pour_restitution: 0.1,
            pour_gravity_g: 5.0,
            rest_fraction: 0.01,
            fluid_density: 1000.0,
            viscosity: 0.015,
            velocities: vec![1e-3, 2e-3, 3.5e-3, 5e-3],
            drag_law: DragLaw::DiFelice,
            seed: 1,
        }
    }
}

/// One velocity of the bed.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ErgunPoint {
    pub superficial_velocity: f64,
    /// rho U d / mu.
    pub reynolds: f64,
    /// Simulated dp/L, Pa/m.
    pub simulated: f64,
    /// The drag law's value for the measured eps field, Pa/m (the bed's own drag law: Di
    /// Felice, or Gidaspow where chosen).
    pub di_felice_implied: f64,
    /// Ergun at the mean eps, Pa/m.
    pub ergun: f64,
    pub error_implied: f64,
    pub error_ergun: f64,
    /// The implied value's own gap to Ergun, %.
    pub implied_vs_ergun: f64,
    pub steps: usize,
}

/// One measured cell column (at one velocity).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ColumnRecord {
    /// Centre along the flow, m (the bed's floor at 0).
    pub x: f64,
    /// Mean eps of its cells.
    pub eps: f64,
    /// Simulated dp/L across the column (face to face), Pa/m.
    pub simulated: f64,
    /// The drag law's value for its cells' eps, Pa/m.
    pub implied: f64,
    /// Mean over its cells of the cell-centred superficial velocity eps u, over U.
    pub cell_superficial: f64,
}

/// The whole bed.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ErgunResult {
    pub drag_law: DragLaw,
    pub particles: usize,
    pub diameter: f64,
    pub fluid_density: f64,
    pub viscosity: f64,
    /// Mean eps of the measured columns.
    pub mean_eps: f64,
    /// Length over which dp/L is measured, m.
    pub measured_length: f64,
    pub pour_seconds: f64,
    pub pour: PourRecord,
    /// The measured columns at the highest velocity, along the flow.
    pub columns: Vec<ColumnRecord>,
    pub points: Vec<ErgunPoint>,
}

impl ErgunResult {
    pub fn ergun_at(&self, u: f64) -> f64 {
        ergun_dp_dl(
            u,
            self.mean_eps,
            self.diameter,
            self.fluid_density,
            self.viscosity,
        )
    }
}

/// A particle solver that holds its spheres fixed (module docs).
pub struct FrozenBed {
    id: Vec<u64>,
    position: Vec<Vec3>,
    velocity: Vec<Vec3>,
    omega: Vec<Vec3>,
    radius: Vec<f64>,
}

impl FrozenBed {
    pub fn new(p: &[NewParticle]) -> FrozenBed {
        FrozenBed {
            id: p.iter().map(|p| p.id).collect(),
            position: p.iter().map(|p| p.position).collect(),
            velocity: vec![Vec3::zeros(); p.len()],
            omega: vec![Vec3::zeros(); p.len()],
            radius: p.iter().map(|p| p.radius).collect(),
        }
    }
}

impl ParticleSolver for FrozenBed {
    fn name(&self) -> &'static str {
        "frozen"
    }
    fn insert(&mut self, p: &[NewParticle]) -> Result<()> {
        ensure!(p.is_empty(), "a frozen bed takes no new particles");
        Ok(())
    }
    fn remove(&mut self, ids: &[u64]) -> Result<()> {
        let keep: Vec<bool> = self.id.iter().map(|i| !ids.contains(i)).collect();
        let mut k = keep.iter();
        self.id.retain(|_| *k.next().unwrap_or(&true));
        for v in [&mut self.position, &mut self.velocity, &mut self.omega] {
            let mut k = keep.iter();
            v.retain(|_| *k.next().unwrap_or(&true));
        }
        let mut k = keep.iter();
        self.radius.retain(|_| *k.next().unwrap_or(&true));
        Ok(())
    }
    fn set_coupling(&mut self, _forces: &CouplingForces) -> Result<()> {
        Ok(())
    }
    fn advance(&mut self, _dt: f64, _steps: usize) -> Result<()> {
        Ok(())
    }
    fn state(&self) -> ParticleState<'_> {
        ParticleState {
            id: &self.id,
            position: &self.position,
            velocity: &self.velocity,
            omega: &self.omega,
            radius: &self.radius,
        }
    }
}

fn base_case(s: &ErgunSettings) -> Case {
    let mut case = Case::default();
    case.title = "ergun".into();
    case.particles.diameter = s.diameter;
    case.particles.density = s.particle_density;
    case.particles.youngs_modulus = s.youngs_modulus;
    case.particles.friction = s.friction;
    case.fracture.inlet_width = s.diameter.max(case.fracture.inlet_width);
    case.fluid.density = s.fluid_density;
    case.fluid.viscosity = s.viscosity;
    case.injection.concentration = 0.0;
    case.coupling.drag_law = s.drag_law;
    case.coupling.undisturbed_velocity = false;
    case
}

/// What the pour did.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PourRecord {
    /// Simulated time of the pour, s.
    pub simulated_s: f64,
    pub dem_step_s: f64,
    pub dem_steps: usize,
    /// Fastest sphere at the end, m/s, and the rest threshold it had to fall below.
    pub final_max_speed: f64,
    pub rest_speed: f64,
    /// Height of the loose random start and of the settled bed's top sphere centre, m.
    pub start_height: f64,
    pub bed_top: f64,
}

/// Volume fraction of the loose random start (random sequential addition, below its jamming
/// limit of about 0.38 so that placement takes few attempts).
const START_FRACTION: f64 = 0.3;

/// The longest pour, in fall times sqrt(2 H / g) from the start's height H.
const MAX_POUR_FALL_TIMES: f64 = 8.0;

/// Pour and settle the bed (module docs); positions with the floor at z = 0.
pub fn pour(s: &ErgunSettings, backends: &Backends) -> Result<(Vec<NewParticle>, PourRecord)> {
    let d = s.diameter;
    let r = 0.5 * d;
    let w = s.width_d * d;
    ensure!(s.width_d >= 2.0, "the duct is too narrow for the spheres");
    let v_p = crate::physics::sphere_volume(r);
    let height = s.particles as f64 * v_p / (START_FRACTION * w * w) + d;
    let start = random_box_packing(Vec3::new(w, w, height), r, s.particles, s.seed)
        .context("placing the loose random start of the bed")?;
    let mut case = base_case(s);
    case.fluid.gravity = s.pour_gravity_g * 9.81;
    case.particles.restitution = s.pour_restitution;
    // No fluid in the pour: the step is the Rayleigh fraction alone, not the 1e-7 s cap.
    case.time.dem_step_max = 1.0;
    let dem_step = case.derived().dem_step_s;
    let mut dem = backends.box_particles(&case, Vec3::zeros(), Vec3::new(w, w, height), dem_step)?;
    dem.insert(&start)?;
    dem.set_coupling(&CouplingForces::default())?;
    let g = case.fluid.gravity;
    let chunk = (1e-3 / dem_step).ceil() as usize;
    let chunk_s = chunk as f64 * dem_step;
    let fall = (2.0 * height / g).sqrt();
    let max_chunks = (MAX_POUR_FALL_TIMES * fall / chunk_s).ceil() as usize;
    let rest_speed = s.rest_fraction * (g * d).sqrt();
    let mut vmax = f64::INFINITY;
    let mut n = 0;
    while n < max_chunks {
        dem.advance(dem_step, chunk).context("pouring the bed")?;
        n += 1;
        vmax = dem
            .state()
            .velocity
            .iter()
            .map(|v| v.norm())
            .fold(0.0, f64::max);
        ensure!(vmax.is_finite(), "the pour diverged");
        if n as f64 * chunk_s > fall && vmax < rest_speed {
            break;
        }
    }
    ensure!(
        vmax < rest_speed,
        "the bed did not come to rest within {:.0} ms ({MAX_POUR_FALL_TIMES} fall times): fastest sphere {vmax:.3e} m/s, rest below {rest_speed:.3e} m/s",
        max_chunks as f64 * chunk_s * 1e3
    );
    let st = dem.state();
    let bed: Vec<NewParticle> = (0..st.len())
        .map(|i| NewParticle {
            id: st.id[i],
            position: st.position[i],
            velocity: Vec3::zeros(),
            radius: st.radius[i],
        })
        .collect();
    let record = PourRecord {
        simulated_s: n as f64 * chunk_s,
        dem_step_s: dem_step,
        dem_steps: n * chunk,
        final_max_speed: vmax,
        rest_speed,
        start_height: height,
        bed_top: bed.iter().map(|p| p.position.z).fold(0.0, f64::max),
    };
    Ok((bed, record))
}

/// Invert a monotone increasing f: the x with f(x) = y, x in (0, hi].
fn invert(f: impl Fn(f64) -> f64, y: f64, mut hi: f64) -> f64 {
    // Bounded: a cell without resistance (eps = 1) takes any flow.
    for _ in 0..2000 {
        if f(hi) >= y || !hi.is_finite() {
            break;
        }
        hi *= 2.0;
    }
    bisect(0.0, hi, Midpoint::Arithmetic, 0.0, 100, |x| f(x) < y)
}

/// Pour, freeze, and measure every velocity (module docs).
pub fn validate(s: &ErgunSettings, backends: &Backends) -> Result<ErgunResult> {
    let t0 = std::time::Instant::now();
    let (bed, pour_record) = pour(s, backends)?;
    let pour_seconds = t0.elapsed().as_secs_f64();
    measure(s, &bed, pour_record, pour_seconds, backends)
}

/// Clear cell columns upstream of the bed (the plug inlet).
const CLEAR_COLUMNS: usize = 2;

/// Bed columns at the entry left out of the measured section (module docs).
pub const ENTRY_COLUMNS: usize = 2;

/// Mean of `f` over the cross-section cells of column `i`.
fn column_mean(m: &Mesh, i: usize, f: impl Fn(usize) -> f64) -> f64 {
    let mut sum = 0.0;
    for k in 0..m.nz {
        for j in 0..m.ny {
            sum += f(m.cell(i, j, k));
        }
    }
    sum / (m.ny * m.nz) as f64
}

/// The pressure drop per length of each measured column, from the face pressures the finite
/// volumes balance the drag with: the linear interpolation of the column-mean p_rgh between
/// neighbouring columns, and p_rgh = 0 on the outlet face.
fn column_drops(m: &Mesh, pressure: &[f64], first: usize, h: f64) -> Vec<f64> {
    let p: Vec<f64> = (0..m.nx)
        .map(|i| column_mean(m, i, |c| pressure[c]))
        .collect();
    let face = |i: usize| {
        if i == m.nx {
            0.0
        } else {
            0.5 * (p[i - 1] + p[i])
        }
    };
    (first..m.nx).map(|i| (face(i) - face(i + 1)) / h).collect()
}

/// The drag law's pressure gradient for the columns of a measured eps field at superficial
/// velocity `u` (module docs: parallel cells under one gradient per column).
fn implied_column_gradient(s: &ErgunSettings, eps: &[f64], u: f64) -> f64 {
    let (d, rho, mu) = (s.diameter, s.fluid_density, s.viscosity);
    let mean_u = |gr: f64| {
        eps.iter()
            .map(|&e| invert(|x| s.drag_law.bed_gradient(d, e, rho, mu, x), gr, u))
            .sum::<f64>()
            / eps.len() as f64
    };
    invert(mean_u, u, s.drag_law.bed_gradient(d, 0.4, rho, mu, u))
}

/// Fluid through a settled bed (floor at z = 0) at every velocity of `s` (module docs).
pub fn measure(
    s: &ErgunSettings,
    bed: &[NewParticle],
    pour_record: PourRecord,
    pour_seconds: f64,
    backends: &Backends,
) -> Result<ErgunResult> {
    ensure!(
        !s.velocities.is_empty() && s.velocities.iter().all(|u| *u > 0.0 && u.is_finite()),
        "the packed bed needs positive superficial velocities, got {:?}",
        s.velocities
    );
    ensure!(s.cells_across >= 1, "cells_across must be at least 1");
    let d = s.diameter;
    let w = s.width_d * d;
    let h = w / s.cells_across as f64;
    let top = bed.iter().map(|p| p.position.z).fold(0.0, f64::max);
    let n_bed = ((top - 2.0 * d) / h).floor() as usize;
    ensure!(
        n_bed >= ENTRY_COLUMNS + 2,
        "the bed ({top:.3e} m high) is too short for {} cell columns of {h:.3e} m ({ENTRY_COLUMNS} entry columns and two measured): pour more spheres",
        ENTRY_COLUMNS + 2
    );
    // Turn the bed: floor at x = 0, flow along +x.
    let turned: Vec<NewParticle> = bed
        .iter()
        .map(|p| NewParticle {
            position: Vec3::new(p.position.z, p.position.y, w - p.position.x),
            ..*p
        })
        .collect();
    let nx = CLEAR_COLUMNS + n_bed;
    let origin = Vec3::new(-(CLEAR_COLUMNS as f64) * h, 0.0, 0.0);
    let size = Vec3::new(nx as f64 * h, w, w);
    let mut patches = Mesh::all_walls();
    patches[0] = Patch {
        name: "inlet",
        kind: PatchKind::Inlet,
    };
    patches[1] = Patch {
        name: "outlet",
        kind: PatchKind::Outlet,
    };
    let (rho, mu) = (s.fluid_density, s.viscosity);
    // The measured columns: every bed column after the entry.
    let first = CLEAR_COLUMNS + ENTRY_COLUMNS;
    let n_measured = nx - first;
    let measured_length = n_measured as f64 * h;
    let mut points = Vec::new();
    let mut mean_eps = 0.0;
    let mut columns = Vec::new();
    for &u in &s.velocities {
        let mut case = base_case(s);
        case.inlet.velocity = u;
        // Pseudo-time steps of a fraction of the fluid's drag relaxation.
        let dt = 2e-4;
        case.time.cfd_step = dt;
        case.time.dem_step = DemStep::Fixed(dt);
        let mesh = Mesh::cuboid(origin, size, nx, s.cells_across, s.cells_across, patches);
        let fluid: Box<dyn FluidSolver> = backends.box_fluid(&case, mesh, FluidProperties::of_case(&case))?;
        let mut cp = Coupler::new(case, fluid, Box::new(FrozenBed::new(&turned)), backends.probe())?;
        let simulated_of = |cp: &Coupler| {
            let st = cp.state();
            column_drops(st.mesh, st.pressure, first, h)
                .iter()
                .sum::<f64>()
                / n_measured as f64
        };
        let steady = run_to_steady(
            &mut cp,
            5000,
            10,
            |cp, n| {
                cp.step()
                    .with_context(|| format!("packed bed at U = {u} m/s, step {}", n + 1))?;
                Ok(())
            },
            |cp| {
                let simulated = simulated_of(cp);
                ensure!(simulated.is_finite(), "the bed flow diverged at U = {u}");
                Ok(simulated)
            },
            relative_change_within(1e-7),
        )?;
        let (simulated, previous, steps) = (steady.value, steady.previous, steady.steps);
        ensure!(
            (simulated - previous).abs() <= 1e-5 * simulated.abs(),
            "the bed flow at U = {u} m/s did not reach a steady state in {steps} steps"
        );
        // The drag law's value for the measured eps field, column by column.
        let st = cp.state();
        let m = st.mesh;
        let eps = &st.fields.void_fraction;
        let drops = column_drops(m, st.pressure, first, h);
        columns = (first..nx)
            .zip(&drops)
            .map(|(i, &sim)| {
                let cells: Vec<f64> = (0..m.nz)
                    .flat_map(|k| (0..m.ny).map(move |j| m.cell(i, j, k)))
                    .map(|c| eps[c])
                    .collect();
                ColumnRecord {
                    x: origin.x + (i as f64 + 0.5) * h,
                    eps: cells.iter().sum::<f64>() / cells.len() as f64,
                    simulated: sim,
                    implied: implied_column_gradient(s, &cells, u),
                    cell_superficial: column_mean(m, i, |c| eps[c] * st.velocity[c].x) / u,
                }
            })
            .collect();
        mean_eps = columns.iter().map(|c| c.eps).sum::<f64>() / n_measured as f64;
        let implied = columns.iter().map(|c| c.implied).sum::<f64>() / n_measured as f64;
        let ergun = ergun_dp_dl(u, mean_eps, d, rho, mu);
        points.push(ErgunPoint {
            superficial_velocity: u,
            reynolds: rho * u * d / mu,
            simulated,
            di_felice_implied: implied,
            ergun,
            error_implied: percent(simulated, implied),
            error_ergun: percent(simulated, ergun),
            implied_vs_ergun: percent(implied, ergun),
            steps,
        });
    }
    Ok(ErgunResult {
        drag_law: s.drag_law,
        particles: bed.len(),
        diameter: d,
        fluid_density: rho,
        viscosity: mu,
        mean_eps,
        measured_length,
        pour_seconds,
        pour: pour_record,
        columns,
        points,
    })
}

/// The table as text.
pub fn table(r: &ErgunResult) -> String {
    let mut t = format!(
        "Packed bed ({:?} drag): {} spheres of {:.1} mm, mean eps {:.4} over {} columns ({:.1} mm), mu {} Pa s\n",
        r.drag_law,
        r.particles,
        r.diameter * 1e3,
        r.mean_eps,
        r.columns.len(),
        r.measured_length * 1e3,
        r.viscosity
    );
    t.push_str(&format!(
        "pour: {:.3} s in {} DEM steps of {:.2e} s, at rest (fastest sphere {:.2e} m/s < {:.2e}), {:.1} s wall\n",
        r.pour.simulated_s,
        r.pour.dem_steps,
        r.pour.dem_step_s,
        r.pour.final_max_speed,
        r.pour.rest_speed,
        r.pour_seconds
    ));
    t.push_str(&format!(
        "{:>10} {:>8} {:>12} {:>12} {:>12} {:>10} {:>10} {:>10}\n",
        "U (m/s)", "Re", "sim (Pa/m)", "implied", "Ergun", "vs impl %", "vs Ergun %", "impl-Ergun"
    ));
    for p in &r.points {
        t.push_str(&format!(
            "{:>10.2e} {:>8.3} {:>12.5e} {:>12.5e} {:>12.5e} {:>+10.2} {:>+10.2} {:>+10.2}\n",
            p.superficial_velocity,
            p.reynolds,
            p.simulated,
            p.di_felice_implied,
            p.ergun,
            p.error_implied,
            p.error_ergun,
            p.implied_vs_ergun
        ));
    }
    let range = |f: fn(&ErgunPoint) -> f64| {
        r.points
            .iter()
            .map(f)
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
                (a.min(x), b.max(x))
            })
    };
    let (s0, s1) = range(|p| p.error_ergun);
    let (l0, l1) = range(|p| p.implied_vs_ergun);
    t.push_str(&format!(
        "gap to Ergun: simulated {s0:+.1} to {s1:+.1} %, of which the drag law's own {l0:+.1} to {l1:+.1} %; the paper: within 10 %\n"
    ));
    t
}

/// Pour one bed and measure it with each drag law in `laws` (the other settings from `s`).
pub fn validate_laws(
    s: &ErgunSettings,
    laws: &[DragLaw],
    backends: &Backends,
) -> Result<Vec<ErgunResult>> {
    let t0 = std::time::Instant::now();
    let (bed, pour_record) = pour(s, backends)?;
    let pour_seconds = t0.elapsed().as_secs_f64();
    laws.iter()
        .map(|&law| {
            let s = ErgunSettings {
                drag_law: law,
                ..s.clone()
            };
            measure(&s, &bed, pour_record, pour_seconds, backends)
                .with_context(|| format!("the packed bed with {law:?} drag"))
        })
        .collect()
}

/// The points of every bed as CSV.
pub fn csv(results: &[ErgunResult]) -> String {
    let mut s = String::from("drag_law,superficial_velocity_m_s,reynolds,mean_eps,simulated_pa_m,implied_pa_m,ergun_pa_m,error_implied_pct,error_ergun_pct,implied_vs_ergun_pct,steps\n");
    for r in results {
        for p in &r.points {
            s.push_str(&format!(
                "{:?},{:.6e},{:.5},{:.5},{:.6e},{:.6e},{:.6e},{:.4},{:.4},{:.4},{}\n",
                r.drag_law,
                p.superficial_velocity,
                p.reynolds,
                r.mean_eps,
                p.simulated,
                p.di_felice_implied,
                p.ergun,
                p.error_implied,
                p.error_ergun,
                p.implied_vs_ergun,
                p.steps
            ));
        }
    }
    s
}

/// The measured columns of every bed (at its highest velocity) as CSV.
pub fn columns_csv(results: &[ErgunResult]) -> String {
    let mut s = String::from("drag_law,superficial_velocity_m_s,x_m,eps,simulated_pa_m,implied_pa_m,error_pct,cell_superficial_over_u\n");
    for r in results {
        let u = r.points.last().map_or(f64::NAN, |p| p.superficial_velocity);
        for c in &r.columns {
            s.push_str(&format!(
                "{:?},{:.6e},{:.6e},{:.5},{:.6e},{:.6e},{:.4},{:.5}\n",
                r.drag_law,
                u,
                c.x,
                c.eps,
                c.simulated,
                c.implied,
                percent(c.simulated, c.implied),
                c.cell_superficial
            ));
        }
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::physics::drag::di_felice_bed_gradient;

    #[test]
    fn implied_gradient_of_a_uniform_column_is_the_drag_law_value() {
        let s = ErgunSettings::default();
        let (u, e) = (2e-3, 0.42);
        let g = implied_column_gradient(&s, &[e; 9], u);
        let own = di_felice_bed_gradient(s.diameter, e, s.fluid_density, s.viscosity, u);
        assert!((g / own - 1.0).abs() < 1e-9, "{g} vs {own}");
    }

    #[test]
    fn a_heterogeneous_column_lets_the_flow_channel() {
        // Parallel cells under one gradient: the open cells carry more, so G is below the
        // gradient at the mean eps, and the flows still average to U.
        let s = ErgunSettings::default();
        let u = 2e-3;
        let eps = [0.38, 0.42, 0.46];
        let g = implied_column_gradient(&s, &eps, u);
        let at_mean = di_felice_bed_gradient(s.diameter, 0.42, s.fluid_density, s.viscosity, u);
        assert!(g < at_mean, "{g} vs {at_mean}");
        let (d, rho, mu) = (s.diameter, s.fluid_density, s.viscosity);
        let mean_u: f64 = eps
            .iter()
            .map(|&e| invert(|x| di_felice_bed_gradient(d, e, rho, mu, x), g, u))
            .sum::<f64>()
            / 3.0;
        assert!((mean_u / u - 1.0).abs() < 1e-9);
        // A cell without resistance takes any flow and does not hang the inversion.
        assert!(implied_column_gradient(&s, &[1.0, 0.42], u).is_finite());
    }

    #[test]
    fn column_drops_use_face_pressures_and_the_outlet() {
        // p = G (L - x) sampled at the cell centres: every column drops G, the last one to
        // p = 0 on the outlet face.
        let (nx, h, g) = (5, 1e-3, 1234.0);
        let m = Mesh::cuboid(
            Vec3::zeros(),
            Vec3::new(nx as f64 * h, 2.0 * h, 2.0 * h),
            nx,
            2,
            2,
            Mesh::all_walls(),
        );
        let p: Vec<f64> = (0..m.n_cells())
            .map(|c| g * (nx as f64 - (c % nx) as f64 - 0.5) * h)
            .collect();
        for drop in column_drops(&m, &p, 2, h) {
            assert!((drop / g - 1.0).abs() < 1e-9, "{drop}");
        }
    }
}
