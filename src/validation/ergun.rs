//! The Ergun packed bed (the paper's section 3.4, Fig. 4): a random bed of equal spheres is
//! poured with the particle solver into a square duct of side `width_d` diameters, settled and
//! frozen; fluid is then pushed through it at several superficial velocities (Re < 1).
//!
//! Decisions:
//! - **Pour.** The spheres start on a loose jittered lattice (spacing 1.15 d) and fall under
//!   `pour_gravity_g` times gravity (down z) onto the floor of the box; the particle solver runs
//!   until the bed is still (the fastest sphere under 5 % of sqrt(g d), within 6 fall times). A frozen bed is then
//!   turned so that its floor lies in the plane x = 0 and the flow runs along +x.
//! - **Freeze.** [`FrozenBed`] is a particle solver that holds the spheres where they are:
//!   the coupler computes eps, Ksl and Us from it through its production code path, and the
//!   bed does not move.
//! - **Mesh.** A box duct with cells of width / `cells_across`; two clear cell columns upstream
//!   of the bed (x < 0) carry the plug inlet (U there is the superficial velocity), the outlet
//!   lies inside the bed, about 2 d below its top (spheres with their centre past it are
//!   removed by the coupler, as in production). Walls on the four sides.
//! - **Measurement.** dp/L between the centres of the first and the last bed column (the
//!   columns with x > 0), from the columns' mean p_rgh, at steady state.
//! - **Drag-law implied value.** Per bed column, the cells act as parallel channels under one
//!   pressure gradient G: the superficial velocity U_c of each cell solves
//!   `di_felice_bed_gradient(d, eps_c, rho, mu, U_c) = G` (full C_d(Re_p) and chi(Re_p)), and G is
//!   the one for which the mean of U_c is U. The implied dp/L is the trapezoidal mean of G over
//!   the same columns. It neglects viscous shear between cells and at the walls (mu / h^2 is
//!   about 1e-3 of Ksl / eps here).
//! - **Ergun** at the mean eps of the measured columns.

use super::{fluid_properties, percent, Backends};
use crate::case::{Case, DemStep};
use crate::coupling::Coupler;
use crate::fluid::FluidSolver;
use crate::geometry::mesh::{Patch, PatchKind};
use crate::geometry::Mesh;
use crate::particles::{CouplingForces, NewParticle, ParticleSolver, ParticleState};
use crate::physics::drag::{di_felice_bed_gradient, DragLaw};
use crate::physics::reference::ergun_dp_dl;
use crate::Vec3;
use anyhow::{ensure, Context, Result};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::Serialize;
use std::f64::consts::PI;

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
    pub pour_gravity_g: f64,
    pub fluid_density: f64,
    pub viscosity: f64,
    /// Superficial velocities, m/s.
    pub velocities: Vec<f64>,
    pub drag_law: DragLaw,
    pub seed: u64,
}

impl Default for ErgunSettings {
    /// 1 mm glass spheres in a 10 mm duct, the paper's 15 mPa s fluid, Re_p 0.07 to 0.33.
    fn default() -> Self {
        ErgunSettings {
            diameter: 1e-3,
            particles: 1500,
            width_d: 10.0,
            cells_across: 3,
            particle_density: 2500.0,
            youngs_modulus: 1e9,
            friction: 0.5,
            pour_gravity_g: 5.0,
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
    /// The drag law's value for the measured eps field, Pa/m.
    pub di_felice_implied: f64,
    /// Ergun at the mean eps, Pa/m.
    pub ergun: f64,
    pub error_implied: f64,
    pub error_ergun: f64,
    /// The implied value's own gap to Ergun, %.
    pub implied_vs_ergun: f64,
    pub steps: usize,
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

/// Pour and settle the bed (module docs); positions with the floor at z = 0.
pub fn pour(s: &ErgunSettings, backends: &dyn Backends) -> Result<Vec<NewParticle>> {
    let d = s.diameter;
    let w = s.width_d * d;
    let spacing = 1.15 * d;
    let per_row = ((w - d) / spacing).floor() as usize + 1;
    ensure!(per_row >= 2, "the duct is too narrow for the spheres");
    let per_layer = per_row * per_row;
    let layers = s.particles.div_ceil(per_layer);
    let height = (layers as f64 + 2.0) * spacing;
    let mut case = base_case(s);
    case.fluid.gravity = s.pour_gravity_g * 9.81;
    let derived = case.derived();
    let dem_step = derived.dem_step_s;
    let mut dem = backends.particles(&case, Vec3::zeros(), Vec3::new(w, w, height), dem_step)?;
    let mut rng = ChaCha8Rng::seed_from_u64(s.seed);
    let offset = 0.5 * (w - (per_row - 1) as f64 * spacing);
    let mut new = Vec::with_capacity(s.particles);
    for n in 0..s.particles {
        let (l, r) = (n / per_layer, n % per_layer);
        let (i, j) = (r % per_row, r / per_row);
        let jitter = |rng: &mut ChaCha8Rng| 0.06 * d * rng.gen_range(-1.0..1.0);
        new.push(NewParticle {
            id: n as u64 + 1,
            position: Vec3::new(
                offset + i as f64 * spacing + jitter(&mut rng),
                offset + j as f64 * spacing + jitter(&mut rng),
                0.5 * d + 0.1 * d + l as f64 * spacing + jitter(&mut rng),
            ),
            velocity: Vec3::zeros(),
            radius: 0.5 * d,
        });
    }
    dem.insert(&new)?;
    dem.set_coupling(&CouplingForces::default())?;
    let g = case.fluid.gravity;
    let chunk = (1e-3 / dem_step).ceil() as usize;
    let fall = (2.0 * height / g).sqrt();
    let max_chunks = ((6.0 * fall) / (chunk as f64 * dem_step)).ceil() as usize + 10;
    let still = 0.05 * (g * d).sqrt();
    let mut settled = false;
    for n in 0..max_chunks {
        dem.advance(dem_step, chunk).context("pouring the bed")?;
        let vmax = dem
            .state()
            .velocity
            .iter()
            .map(|v| v.norm())
            .fold(0.0, f64::max);
        ensure!(vmax.is_finite(), "the pour diverged");
        if (n as f64) * chunk as f64 * dem_step > fall && vmax < still {
            settled = true;
            break;
        }
    }
    ensure!(
        settled,
        "the bed did not come to rest within {max_chunks} ms"
    );
    let st = dem.state();
    Ok((0..st.len())
        .map(|i| NewParticle {
            id: st.id[i],
            position: st.position[i],
            velocity: Vec3::zeros(),
            radius: st.radius[i],
        })
        .collect())
}

/// The implied bed gradient of `law` at superficial velocity `u`.
fn bed_gradient(law: DragLaw, d: f64, eps: f64, rho: f64, mu: f64, u: f64) -> f64 {
    match law {
        DragLaw::DiFelice => di_felice_bed_gradient(d, eps, rho, mu, u),
        _ => {
            let v_p = PI / 6.0 * d.powi(3);
            let ui = u / eps;
            (1.0 - eps) / v_p * law.coefficient(d, eps, rho, mu, ui.abs()) * ui / eps
        }
    }
}

/// Invert a monotone increasing f: the x with f(x) = y, x in (0, hi].
fn invert(f: impl Fn(f64) -> f64, y: f64, mut hi: f64) -> f64 {
    while f(hi) < y {
        hi *= 2.0;
    }
    let mut lo = 0.0;
    for _ in 0..100 {
        let mid = 0.5 * (lo + hi);
        if f(mid) < y {
            lo = mid
        } else {
            hi = mid
        }
    }
    0.5 * (lo + hi)
}

/// Pour, freeze, and measure every velocity (module docs).
pub fn validate(s: &ErgunSettings, backends: &dyn Backends) -> Result<ErgunResult> {
    let t0 = std::time::Instant::now();
    let bed = pour(s, backends)?;
    let pour_seconds = t0.elapsed().as_secs_f64();
    let d = s.diameter;
    let w = s.width_d * d;
    let h = w / s.cells_across as f64;
    let top = bed.iter().map(|p| p.position.z).fold(0.0, f64::max);
    let n_bed = ((top - 2.0 * d) / h).floor() as usize;
    ensure!(
        n_bed >= 3,
        "the bed ({top:.3e} m) is too short for three cell columns of {h:.3e} m"
    );
    // Turn the bed: floor at x = 0, flow along +x.
    let turned: Vec<NewParticle> = bed
        .iter()
        .map(|p| NewParticle {
            position: Vec3::new(p.position.z, p.position.y, w - p.position.x),
            ..*p
        })
        .collect();
    let n_clear = 2;
    let nx = n_clear + n_bed;
    let origin = Vec3::new(-(n_clear as f64) * h, 0.0, 0.0);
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
    let mut points = Vec::new();
    let mut mean_eps = 0.0;
    let (a, b) = (n_clear, nx - 1);
    let measured_length = (b - a) as f64 * h;
    for &u in &s.velocities {
        let mut case = base_case(s);
        case.inlet.velocity = u;
        // Pseudo-time steps of a fraction of the fluid's drag relaxation.
        let dt = 2e-4;
        case.time.cfd_step = dt;
        case.time.dem_step = DemStep::Fixed(dt);
        let mesh = Mesh::cuboid(origin, size, nx, s.cells_across, s.cells_across, patches);
        let fluid: Box<dyn FluidSolver> = backends.fluid(&case, mesh, fluid_properties(&case))?;
        let mut cp = Coupler::new(case, fluid, Box::new(FrozenBed::new(&turned)))?;
        let column_p = |cp: &Coupler| -> Vec<f64> {
            let st = cp.state();
            let m = st.mesh;
            (0..m.nx)
                .map(|i| {
                    let mut sum = 0.0;
                    for k in 0..m.nz {
                        for j in 0..m.ny {
                            sum += st.pressure[m.cell(i, j, k)];
                        }
                    }
                    sum / (m.ny * m.nz) as f64
                })
                .collect()
        };
        let mut previous = f64::NAN;
        let mut steps = 0;
        let mut simulated = f64::NAN;
        for n in 0..5000 {
            cp.step()
                .with_context(|| format!("packed bed at U = {u} m/s, step {}", n + 1))?;
            steps = n + 1;
            if n % 10 == 9 {
                let p = column_p(&cp);
                simulated = (p[a] - p[b]) / measured_length;
                ensure!(simulated.is_finite(), "the bed flow diverged at U = {u}");
                if (simulated - previous).abs() <= 1e-7 * simulated.abs() {
                    break;
                }
                previous = simulated;
            }
        }
        ensure!(
            (simulated - previous).abs() <= 1e-5 * simulated.abs(),
            "the bed flow at U = {u} m/s did not reach a steady state in {steps} steps"
        );
        // The drag law's value for the measured eps field.
        let st = cp.state();
        let m = st.mesh;
        let eps = &st.fields.void_fraction;
        let mut g = Vec::new();
        let mut eps_sum = 0.0;
        for i in a..=b {
            let cells: Vec<f64> = (0..m.nz)
                .flat_map(|k| (0..m.ny).map(move |j| (j, k)))
                .map(|(j, k)| eps[m.cell(i, j, k)])
                .collect();
            eps_sum += cells.iter().sum::<f64>() / cells.len() as f64;
            let mean_u = |gr: f64| {
                cells
                    .iter()
                    .map(|&e| invert(|x| bed_gradient(s.drag_law, d, e, rho, mu, x), gr, u))
                    .sum::<f64>()
                    / cells.len() as f64
            };
            let guess = bed_gradient(s.drag_law, d, 0.4, rho, mu, u);
            g.push(invert(mean_u, u, guess));
        }
        mean_eps = eps_sum / g.len() as f64;
        let implied = g.windows(2).map(|w| 0.5 * (w[0] + w[1])).sum::<f64>() / (g.len() - 1) as f64;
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
        points,
    })
}

/// The table as text.
pub fn table(r: &ErgunResult) -> String {
    let mut t = format!(
        "Packed bed ({:?} drag): {} spheres of {:.1} mm, mean eps {:.4} over {:.1} mm, mu {} Pa s\n",
        r.drag_law,
        r.particles,
        r.diameter * 1e3,
        r.mean_eps,
        r.measured_length * 1e3,
        r.viscosity
    );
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
    t.push_str("the paper: within 10 % of Ergun\n");
    t
}
