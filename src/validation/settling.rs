//! Single-sphere settling (the paper's section 3.4, Fig. 3): one sphere settles from rest in a
//! 25 d x 25 d x 250 d box of fluid at rest, with no-slip walls and an outlet on top that fixes
//! the pressure level. Cells are `cell_size_d` diameters (5 by default: 5 x 5 x 50 cells), so
//! the fluid can move around the particle.
//!
//! References: (a) the drag law's own terminal velocity, Di Felice at eps = 1 root-solved for
//! unbounded fluid (the Dallavalle curve); (b) Concha's closed form. The box walls' own effect
//! on settling (about 1 - 2.1 d/D for D = 25 d in the Stokes regime) is left out on purpose, as
//! in the paper: both references are for unbounded fluid.
//!
//! Decisions:
//! - **Duration.** The disturbance the particle makes in its own cell takes a few viscous times
//!   h^2 / nu of a cell to develop where viscosity spreads it; the run lasts 10 h^2 / nu, but
//!   never longer than the time to fall 180 d (the sphere starts at 225 d and stops 45 d above
//!   the floor). The step is the shorter of run / 1000 and the time to cross 1/20 of a cell.
//! - **Measurement.** The terminal velocity is the least-squares slope of the height over the
//!   last 30 % of the run; `drift` is the relative change of the mean speed between the two
//!   halves of that window (a check that it is terminal).
//! - **Start.** The sphere starts at rest at the centre of the cell that holds 225 d (x, y on
//!   the box axis). Where it starts matters for slow spheres, which stay where they start,
//!   without the correction: a sphere split between two cells disturbs each less (+15 % on a
//!   face against +26 % at a centre, at dt = 0.1 h^2/nu). The coupler's measured
//!   self-response (`coupling::self_response`) holds the place in the cell, so the corrected
//!   error does not depend on it (tests/coupling_native.rs checks both places). The setting
//!   `start_on_face` puts it on the face at 225 d instead.
//! - **What is left** with the correction: the sphere's own volume in its cell (eps 0.996)
//!   lowers Di Felice's terminal velocity by 0.6-1.1 %, counted in the error against the drag
//!   law at eps = 1; the measured response's own residual is about -0.3 % in the Stokes cases.
//! - **Cost.** The correction's measurement (one cell class: the central column) takes at
//!   most 2000 fluid steps on the box, about 1-4 s; a run is 1000 coupling steps.
//! - The DEM step is a tenth of the CFD step: a lone sphere has no contacts, and the native DEM
//!   takes the drag implicitly.

use super::percent;
use crate::case::{Case, DemStep};
use crate::coupling::Coupler;
use crate::fluid::FluidProperties;
use crate::geometry::Mesh;
use crate::particles::NewParticle;
use crate::physics::drag::di_felice_cd;
use crate::physics::reference::{concha_terminal_velocity, terminal_velocity};
use crate::run::Backends;
use crate::Vec3;
use anyhow::{ensure, Context, Result};
use serde::Serialize;

/// Gravity of the validation, m/s2.
pub const GRAVITY: f64 = 9.81;

/// The paper's mean error against Concha over its settling cases, %.
pub const PAPER_MEAN_CONCHA_ERROR: f64 = 7.30;

/// One settling case (SI units).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SettlingCase {
    pub diameter: f64,
    pub particle_density: f64,
    pub fluid_density: f64,
    pub viscosity: f64,
}

/// The six settling cases, terminal Re from about 1e-5 to 1e3.
pub fn cases() -> Vec<SettlingCase> {
    [
        (0.2e-3, 2700.0, 1000.0, 1.0),
        (1e-3, 2700.0, 1000.0, 1.0),
        (0.1e-3, 2700.0, 1000.0, 0.001),
        (1e-3, 2700.0, 1700.0, 0.01),
        (1e-3, 2500.0, 1000.0, 0.001),
        (3e-3, 2500.0, 1000.0, 0.001),
    ]
    .into_iter()
    .map(|(d, rp, rf, mu)| SettlingCase {
        diameter: d,
        particle_density: rp,
        fluid_density: rf,
        viscosity: mu,
    })
    .collect()
}

impl SettlingCase {
    pub fn label(&self) -> String {
        format!(
            "d {:.1} mm, {:.0}/{:.0} kg/m3, mu {} Pa s",
            self.diameter * 1e3,
            self.particle_density,
            self.fluid_density,
            self.viscosity
        )
    }
    /// Di Felice at eps = 1, root-solved (unbounded fluid), m/s.
    pub fn drag_law_velocity(&self) -> f64 {
        terminal_velocity(
            self.diameter,
            self.particle_density,
            self.fluid_density,
            self.viscosity,
            GRAVITY,
            di_felice_cd,
        )
    }
    /// Concha's closed form, m/s.
    pub fn concha_velocity(&self) -> f64 {
        concha_terminal_velocity(
            self.diameter,
            self.particle_density,
            self.fluid_density,
            self.viscosity,
            GRAVITY,
        )
    }
    pub fn reynolds(&self, u: f64) -> f64 {
        self.fluid_density * u * self.diameter / self.viscosity
    }
}

/// Numerical settings of a settling run.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SettlingSettings {
    /// Cell size in particle diameters (25 / cell_size_d cells across).
    pub cell_size_d: f64,
    /// Run length in viscous times of a cell, h^2 / nu (capped by the fall, module docs).
    pub viscous_times: f64,
    /// Steps per run at most.
    pub steps: usize,
    /// The coupler setting `coupling.undisturbed_velocity`.
    pub undisturbed_velocity: bool,
    /// Start on the cell face at 225 d (the sphere split between two cells) instead of the
    /// centre of the cell holding 225 d (module docs: the correction depends on it).
    pub start_on_face: bool,
}

impl Default for SettlingSettings {
    fn default() -> Self {
        SettlingSettings {
            cell_size_d: 5.0,
            viscous_times: 10.0,
            steps: 1000,
            undisturbed_velocity: true,
            start_on_face: false,
        }
    }
}

/// What one settling run measured.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SettlingRun {
    /// Measured terminal velocity, m/s.
    pub velocity: f64,
    /// Mean eps at the particle over the window.
    pub eps: f64,
    /// Relative change of the mean speed between the window's halves.
    pub drift: f64,
    pub steps: usize,
    pub cfd_step: f64,
    /// Simulated time, s.
    pub duration: f64,
    /// Wall-clock time, s.
    pub seconds: f64,
    /// Cell classes whose self-response the coupler measured, and the fluid steps it spent
    /// on them (0 without the correction).
    pub self_response_classes: usize,
    pub self_response_steps: usize,
}

/// One row of the settling table.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SettlingResult {
    pub case: SettlingCase,
    /// Reynolds number at the drag law's terminal velocity.
    pub reynolds: f64,
    pub drag_law_velocity: f64,
    pub concha_velocity: f64,
    /// With the undisturbed-velocity correction.
    pub corrected: SettlingRun,
    /// Without it.
    pub uncorrected: SettlingRun,
    /// Errors in %: simulated against the drag law, with and without the correction.
    pub error_drag_law: f64,
    pub error_drag_law_uncorrected: f64,
    /// Simulated (corrected) against Concha, %.
    pub error_concha: f64,
    /// The drag law's own terminal velocity against Concha, %.
    pub drag_law_vs_concha: f64,
}

/// The case file of one settling run.
fn settling_case(c: &SettlingCase, dt: f64, undisturbed: bool) -> Case {
    let mut case = Case {
        title: "settling".into(),
        ..Case::default()
    };
    case.particles.diameter = c.diameter;
    case.particles.density = c.particle_density;
    case.fluid.density = c.fluid_density;
    case.fluid.viscosity = c.viscosity;
    case.fluid.gravity = GRAVITY;
    case.fracture.inlet_width = c.diameter.max(case.fracture.inlet_width);
    case.time.cfd_step = dt;
    case.time.dem_step = DemStep::Fixed(0.1 * dt);
    case.injection.concentration = 0.0;
    case.inlet.velocity = 0.0;
    case.coupling.undisturbed_velocity = undisturbed;
    case
}

/// Run one sphere (module docs).
pub fn run(c: &SettlingCase, s: &SettlingSettings, backends: &Backends) -> Result<SettlingRun> {
    let runs = run_spheres(c, &[(c.diameter, None)], s, backends)?;
    Ok(runs[0])
}

/// Spheres settling side by side in the box of `c` (sized, timed and meshed by `c`'s
/// diameter): each `(diameter, x)` starts at rest at height 225 d (the cell centre that holds
/// it, or its face with `start_on_face`), at `x` across the box (None: its axis), y on the
/// axis; each has `c`'s densities and fluid. Returns each sphere's run, in order. With one
/// sphere on the axis this is the single-sphere validation.
pub fn run_spheres(
    c: &SettlingCase,
    spheres: &[(f64, Option<f64>)],
    s: &SettlingSettings,
    backends: &Backends,
) -> Result<Vec<SettlingRun>> {
    let t0 = std::time::Instant::now();
    let d = c.diameter;
    let n_across = (25.0 / s.cell_size_d).round().max(1.0) as usize;
    ensure!(s.steps >= 50, "a settling run needs at least 50 steps");
    let h = 25.0 * d / n_across as f64;
    let w = c.drag_law_velocity();
    let nu = c.viscosity / c.fluid_density;
    let duration = (s.viscous_times * h * h / nu).min(180.0 * d / w);
    let dt = (duration / s.steps as f64).min(0.05 * h / w);
    let steps = (duration / dt).ceil() as usize;
    let case = settling_case(c, dt, s.undisturbed_velocity);
    let size = Vec3::new(25.0 * d, 25.0 * d, 250.0 * d);
    let patches = Mesh::walls_with_outlet_on_top();
    let mesh = Mesh::cuboid(
        Vec3::zeros(),
        size,
        n_across,
        n_across,
        10 * n_across,
        patches,
    );
    let fluid = backends.box_fluid(&case, mesh, FluidProperties::of_case(&case))?;
    let particles = backends.box_particles(&case, Vec3::zeros(), size, 0.1 * dt)?;
    let mut cp = Coupler::new(case, fluid, particles, backends.probe())?;
    let z0 = if s.start_on_face {
        225.0 * d
    } else {
        ((225.0 * d / h).floor() + 0.5) * h
    };
    let new: Vec<NewParticle> = spheres
        .iter()
        .enumerate()
        .map(|(k, (dk, x))| NewParticle {
            component: 0,
            id: k as u64 + 1,
            position: Vec3::new(x.unwrap_or(12.5 * d), 12.5 * d, z0),
            velocity: Vec3::zeros(),
            radius: 0.5 * dk,
        })
        .collect();
    cp.insert_particles(&new)?;
    let from = steps * 7 / 10;

    let n = spheres.len();
    let mut samples: Vec<Vec<(f64, f64)>> = vec![Vec::with_capacity(steps - from + 1); n];
    let mut eps = vec![0.0; n];
    for step in 0..steps {
        cp.step()
            .with_context(|| format!("settling {}, step {}", c.label(), step + 1))?;
        if step + 1 >= from {
            let st = cp.state();
            ensure!(st.particles.len() == n, "a settling sphere was lost");
            for k in 0..n {
                let i = st
                    .particles
                    .id
                    .iter()
                    .position(|&id| id == k as u64 + 1)
                    .expect("every sphere is in the state");
                samples[k].push((st.time, st.particles.position[i].z));
                eps[k] += cp.exchange.eps_p[i];
            }
        }
    }
    let slope = |s: &[(f64, f64)]| {
        let n = s.len() as f64;
        let (mt, mz) = s
            .iter()
            .fold((0.0, 0.0), |(a, b), p| (a + p.0 / n, b + p.1 / n));
        let (num, den) = s.iter().fold((0.0, 0.0), |(a, b), p| {
            (a + (p.0 - mt) * (p.1 - mz), b + (p.0 - mt).powi(2))
        });
        -num / den
    };
    let mut out = Vec::with_capacity(n);
    for k in 0..n {
        let samples = &samples[k];
        let velocity = slope(samples);
        let half = samples.len() / 2;
        let drift = slope(&samples[half..]) / slope(&samples[..=half]) - 1.0;
        ensure!(
            velocity.is_finite() && velocity > 0.0,
            "settling {}: sphere {} did not fall (velocity {velocity})",
            c.label(),
            k + 1
        );
        out.push(SettlingRun {
            velocity,
            eps: eps[k] / samples.len() as f64,
            drift,
            steps,
            cfd_step: dt,
            duration: steps as f64 * dt,
            seconds: t0.elapsed().as_secs_f64(),
            self_response_classes: cp.exchange.self_responses.classes(),
            self_response_steps: cp.exchange.self_responses.measured_steps,
        });
    }
    Ok(out)
}

/// Both runs of a case and its table row.
pub fn validate(
    c: &SettlingCase,
    s: &SettlingSettings,
    backends: &Backends,
) -> Result<SettlingResult> {
    let on = run(
        c,
        &SettlingSettings {
            undisturbed_velocity: true,
            ..*s
        },
        backends,
    )?;
    let off = run(
        c,
        &SettlingSettings {
            undisturbed_velocity: false,
            ..*s
        },
        backends,
    )?;
    let w = c.drag_law_velocity();
    let wc = c.concha_velocity();
    Ok(SettlingResult {
        case: *c,
        reynolds: c.reynolds(w),
        drag_law_velocity: w,
        concha_velocity: wc,
        corrected: on,
        uncorrected: off,
        error_drag_law: percent(on.velocity, w),
        error_drag_law_uncorrected: percent(off.velocity, w),
        error_concha: percent(on.velocity, wc),
        drag_law_vs_concha: percent(w, wc),
    })
}

/// Means of |error| over the cases, %: (simulated vs Concha, drag law vs Concha).
pub fn mean_concha_gaps(rows: &[SettlingResult]) -> (f64, f64) {
    let n = rows.len().max(1) as f64;
    (
        rows.iter().map(|r| r.error_concha.abs()).sum::<f64>() / n,
        rows.iter().map(|r| r.drag_law_vs_concha.abs()).sum::<f64>() / n,
    )
}

/// The table as text.
pub fn table(rows: &[SettlingResult]) -> String {
    let mut t = String::new();
    t.push_str("Single-sphere settling in a 25 d x 25 d x 250 d box (the box walls' own effect on settling is left out on purpose, as in the paper: both references are for unbounded fluid)\n");
    t.push_str(&format!(
        "{:<38} {:>9} {:>11} {:>11} {:>11} {:>9} {:>9} {:>9} {:>9}\n",
        "case",
        "Re",
        "sim (m/s)",
        "DiFelice",
        "Concha",
        "err DF %",
        "no corr %",
        "vs Concha",
        "DF-Concha"
    ));
    for r in rows {
        t.push_str(&format!(
            "{:<38} {:>9.2e} {:>11.4e} {:>11.4e} {:>11.4e} {:>+9.2} {:>+9.2} {:>+9.2} {:>+9.2}\n",
            r.case.label(),
            r.reynolds,
            r.corrected.velocity,
            r.drag_law_velocity,
            r.concha_velocity,
            r.error_drag_law,
            r.error_drag_law_uncorrected,
            r.error_concha,
            r.drag_law_vs_concha
        ));
    }
    let (sim, law) = mean_concha_gaps(rows);
    t.push_str(&format!(
        "mean |gap to Concha|: simulated {sim:.2} %, the drag law itself {law:.2} % (the paper: {PAPER_MEAN_CONCHA_ERROR:.2} %)\n"
    ));
    t
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::physics::reference;

    #[test]
    fn concha_closed_form_matches_the_force_balance_root() {
        // The six settling cases of the validation (here, above the physics layer it checks).
        for c in cases() {
            let (d, rp, rf, mu) = (c.diameter, c.particle_density, c.fluid_density, c.viscosity);
            let closed = reference::concha_terminal_velocity(d, rp, rf, mu, 9.81);
            let root = reference::terminal_velocity(d, rp, rf, mu, 9.81, reference::concha_cd);
            let err = closed / root - 1.0;
            println!(
                "d {d:e} mu {mu}: closed {closed:.6e} root {root:.6e} ({:.4} %)",
                100.0 * err
            );
            assert!(err.abs() < 1e-3, "{d} {mu}: {closed} vs {root}");
        }
    }
}
