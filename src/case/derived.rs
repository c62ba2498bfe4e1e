//! Quantities that follow from a case: volumes, rates, time scales, size ratios, the DEM step,
//! and warnings where a choice lies outside what the models are valid for.

use super::{Case, DemStep};
use crate::physics::contact::{hertz_contact_time, pair_effective};
use serde::Serialize;

/// Bytes the run holds per fluid cell, at least. Measured on the native pair (single phase,
/// one thread, peak RSS of 100 x 1 x 100 and 200 x 1 x 200 cells: 20.5 and 61.9 MB): about
/// 1,380 B per cell; rounded down so that the memory check refuses only what cannot run.
pub const BYTES_PER_CELL: f64 = 1000.0;
/// Bytes the run holds per particle, at least: state, forces and torques, the neighbour list
/// with its shear histories (some 40 doubles; a lower bound, not measured).
pub const BYTES_PER_PARTICLE: f64 = 300.0;
/// Random close packing: the most particles the fracture and channel hold at once.
pub const CLOSE_PACKING: f64 = 0.64;
/// Warn above this many cells (the native solver's work grows with them; the baseline has 650).
pub const WARN_CELLS: f64 = 1e6;
/// Warn above this many particles per fracture volume (Table 3's d = 0.1 mm: about 330,000).
pub const WARN_PARTICLES_PER_FRACTURE_VOLUME: f64 = 1e6;
/// Warn above this many DEM steps per coupling step (Table 3's d = 0.1 mm at 100 GPa: about
/// 1,100).
pub const WARN_DEM_STEPS_PER_COUPLING: f64 = 1e4;
/// Warn above this many coupling steps in the run (the baseline: about 60,000).
pub const WARN_COUPLING_STEPS: f64 = 1e7;
/// Warn above this many time-series rows or VTK snapshots (output that outgrows a disk).
pub const WARN_TIMESERIES_ROWS: f64 = 1e7;
pub const WARN_VTK_SNAPSHOTS: f64 = 1e4;
/// CFDEM's `checkCouplingInterval`: warn when the coupling interval exceeds this fraction of
/// the particle relaxation time rho_p d^2 / (18 mu) (the acceleration number).
pub const WARN_ACCELERATION_NUMBER: f64 = 0.1;
/// CFDEM's `minAllowedVcellByVparcel`: warn when the smallest cell holds fewer particle volumes.
pub const WARN_CELL_PER_PARTICLE_VOLUME: f64 = 10.0;
/// Warn when the inlet channel is shorter than this many diameters: the insertion zone is then
/// shorter than its full 2 d.
pub const WARN_CHANNEL_DIAMETERS: f64 = 3.0;

/// Total memory of this machine (`MemTotal` of /proc/meminfo), bytes; None where unreadable.
pub fn machine_memory_bytes() -> Option<f64> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = text.lines().find(|l| l.starts_with("MemTotal:"))?;
    let kb: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024.0)
}

/// A choice outside the models' range. Runs go on; `fracseal check` prints these.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Warning {
    pub key: String,
    pub message: String,
}

/// Derived quantities of a case, SI units.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Derived {
    /// V_fracture = L H (w_in + w_out) / 2, m3.
    pub fracture_volume_m3: f64,
    /// Fluid inflow eps U A at the inlet with eps = 1, m3/s.
    pub fluid_inflow_m3_s: f64,
    /// Slurry injection rate: fluid plus particles, Q_f / (1 - c), m3/s.
    pub slurry_rate_m3_s: f64,
    /// Particle insertion rate c / (1 - c) Q_f / V_p, 1/s.
    pub particle_rate_per_s: f64,
    /// Particles carried by one fracture volume of slurry, c V_fracture / V_p.
    pub particles_per_fracture_volume: f64,
    /// Simulated time to inject the case's fracture volumes, s.
    pub end_time_s: f64,
    /// Particle volume, m3.
    pub particle_volume_m3: f64,
    /// Rayleigh time of one particle, s.
    pub rayleigh_time_s: f64,
    /// Hertz contact time of a head-on particle pair at the inlet velocity, s.
    pub hertz_time_s: f64,
    /// Drag relaxation time rho_p d^2 eps^(chi-1) / (17.28 mu) at the void-fraction clamp
    /// (Stokes limit, chi = 3.7): the shortest the fluid can pull a particle to its speed, s.
    pub drag_relaxation_time_s: f64,
    /// The DEM step the run uses, s.
    pub dem_step_s: f64,
    /// Where the automatic step came from: "dem_step_max", "rayleigh_fraction", "drag" or "fixed".
    pub dem_step_limit: String,
    /// The DEM step as a fraction of the Rayleigh time.
    pub dem_step_rayleigh_fraction: f64,
    /// DEM steps per contact at the inlet velocity (Hertz time / DEM step).
    pub dem_steps_per_contact: f64,
    /// DEM sub-steps per coupling (CFD) step.
    pub dem_steps_per_coupling: usize,
    /// Cell size along x over the particle diameter.
    pub cell_x_over_d: f64,
    /// Cell size along z over the particle diameter.
    pub cell_z_over_d: f64,
    /// Inlet aperture per cell across over the particle diameter.
    pub cell_y_inlet_over_d: f64,
    /// Particle diameter over the outlet aperture.
    pub d_over_outlet_width: f64,
    /// Particle diameter over the inlet width W_fi.
    pub d_over_inlet_width: f64,
    /// Largest Courant number U dt / dx along the fracture: the inlet velocity scaled by
    /// W_fi / w_out at the outlet.
    pub courant_number: f64,
    /// Coupling (CFD) steps per fracture volume of slurry injected.
    pub coupling_steps_per_fracture_volume: f64,
    /// Coupling steps of the run.
    pub coupling_steps: f64,
    /// DEM steps of the run (coupling steps x DEM steps per coupling step).
    pub dem_steps: f64,
    /// DEM steps per coupling step before rounding to an integer (can exceed any integer).
    pub dem_steps_per_coupling_exact: f64,
    /// Fluid cells nx ny nz.
    pub cells: f64,
    /// The most particles the fracture and inlet channel hold at once (random close packing).
    pub max_particles_present: f64,
    /// Memory the run needs at least: cells x BYTES_PER_CELL + max_particles_present x
    /// BYTES_PER_PARTICLE, bytes.
    pub memory_estimate_bytes: f64,
    /// This machine's memory (MemTotal), bytes, where known.
    pub machine_memory_bytes: Option<f64>,
    /// CFDEM's acceleration number: coupling interval over the particle relaxation time
    /// rho_p d^2 / (18 mu).
    pub acceleration_number: f64,
    /// Volume of the smallest (outlet) cell over the particle volume.
    pub cell_per_particle_volume: f64,
    /// Time-series rows the run writes.
    pub timeseries_rows: f64,
    /// VTK snapshots the run writes (the first and last, and one per vtk_interval).
    pub vtk_snapshots: f64,
    pub warnings: Vec<Warning>,
}

/// The interstitial inlet velocity the estimates use: `inlet.velocity` in modes velocity and
/// pressure (where the flow is not known before the run), and the clear-fluid velocity of the
/// pump's rate, (1 - c) rate / W_fi H, in mode rate.
pub fn expected_inlet_velocity(case: &Case) -> f64 {
    match case.inlet.mode {
        crate::case::InletMode::Rate => {
            (1.0 - case.injection.concentration) * case.inlet.rate / case.fracture.inlet_area()
        }
        _ => case.inlet.velocity,
    }
}

impl Derived {
    pub fn of(case: &Case) -> Derived {
        let f = &case.fracture;
        let p = &case.particles;
        let c = case.injection.concentration;
        let v_p = p.volume();
        let v_frac = f.volume();
        let q_f = expected_inlet_velocity(case) * f.inlet_area();
        let slurry = q_f / (1.0 - c);
        // The step limits of the smallest particles (the stiffest and lightest contacts).
        let (d_large, d_median) = (p.largest_diameter(), p.median_diameter());
        let eps_min = case.coupling.min_void_fraction;
        // Each component's limits at its own smallest diameter; the shortest of each kind.
        let (mut t_r, mut t_h, mut tau_drag) = (f64::INFINITY, f64::INFINITY, f64::INFINITY);
        for view in p.component_views() {
            let (mat, d_small) = (view.material(), view.smallest_diameter());
            let r = 0.5 * d_small;
            let m = mat.sphere_mass(r);
            let (r_eff, m_eff) = pair_effective(r, r, m, m);
            t_r = t_r.min(mat.rayleigh_time(r));
            // Head-on pair closing at twice the inlet speed is the hardest common impact; use
            // the inlet speed as the reference relative speed.
            t_h = t_h.min(hertz_contact_time(
                m_eff,
                r_eff,
                mat.effective_youngs(),
                expected_inlet_velocity(case),
            ));
            // m / K with the drag law's coefficient at zero slip (the Stokes limit, chi = 3.7).
            let k_stokes = crate::physics::drag::di_felice_coefficient(
                d_small,
                eps_min,
                case.fluid.density,
                case.fluid.viscosity,
                0.0,
            );
            tau_drag = tau_drag.min(m / k_stokes);
        }
        let t = &case.time;
        let (dt, limit) = match t.dem_step {
            DemStep::Fixed(dt) => (dt, "fixed"),
            DemStep::Auto(_) => {
                let mut best = (t.dem_step_max, "dem_step_max");
                if t.rayleigh_fraction * t_r < best.0 {
                    best = (t.rayleigh_fraction * t_r, "rayleigh_fraction");
                }
                // An explicit drag (LIGGGHTS) is stable below 2 tau; keep one tau.
                if tau_drag < best.0 {
                    best = (tau_drag, "drag");
                }
                best
            }
        };
        // Whole sub-steps per coupling step: round the step down so they tile the CFD step.
        let n_sub_exact = (t.cfd_step / dt * (1.0 - 1e-12)).ceil().max(1.0);
        let n_sub = n_sub_exact as usize;
        let dt = t.cfd_step / n_sub as f64;
        let dx = f.length / case.mesh.nx as f64;
        let dz = f.height / case.mesh.nz as f64;
        let dy_in = f.inlet_width / case.mesh.ny as f64;
        let mut warnings = Vec::new();
        let mut warn = |key: &str, message: String| {
            warnings.push(Warning {
                key: key.into(),
                message,
            })
        };
        if p.sleep {
            warn("particles.sleep", "resting particles sleep in the native DEM only: a run with `--particles liggghts` computes every particle (its summary says sleep: false)".into());
        }
        // Cells against the largest particles (a blend's say "largest").
        let largest = if p.sizes().is_monodisperse() {
            ""
        } else {
            "largest "
        };
        if dx < 3.0 * d_large {
            warn("mesh.nx", format!("cells are {:.2} {largest}particle diameters along x; unresolved CFD-DEM wants at least 3", dx / d_large));
        }
        if dz < 3.0 * d_large {
            warn("mesh.nz", format!("cells are {:.2} {largest}particle diameters along z; unresolved CFD-DEM wants at least 3", dz / d_large));
        }
        if d_large > f.outlet_width {
            warn(
                p.size_key(),
                format!("{}particles ({d_large} m) are wider than the outlet aperture ({} m): they cannot leave the fracture", if largest.is_empty() { "" } else { "the largest " }, f.outlet_width),
            );
        }
        if dt > t.rayleigh_fraction * t_r {
            warn(
                "time.dem_step",
                format!(
                    "the DEM step is {:.0} % of the Rayleigh time, above the accurate {:.0} %; a seal under load stiffens its contacts (on the paper's fracture at 0.15 Pa s, 56 % let the seal's contacts go unstable: studies/README.md)",
                    100.0 * dt / t_r,
                    100.0 * t.rayleigh_fraction
                ),
            );
        }
        if dt > 2.0 * tau_drag {
            warn(
                "time.dem_step",
                format!("the DEM step exceeds twice the drag relaxation time ({tau_drag:.2e} s) at the void-fraction clamp: an explicit drag (LIGGGHTS) is unstable"),
            );
        }
        if case.mesh.ny > 1 && d_large > 0.5 * dy_in {
            warn("mesh.ny", "cells across the aperture are narrower than two particle diameters: the void fraction will be noisy".into());
        }
        let w = Work::of(case, n_sub_exact, v_frac / slurry);
        w.warn(case, &mut warn);
        Derived {
            courant_number: w.courant,
            coupling_steps_per_fracture_volume: w.steps_per_volume,
            coupling_steps: w.coupling_steps,
            dem_steps: w.coupling_steps * n_sub_exact,
            dem_steps_per_coupling_exact: n_sub_exact,
            cells: w.cells,
            max_particles_present: w.max_particles,
            memory_estimate_bytes: w.memory,
            machine_memory_bytes: w.machine_memory,
            acceleration_number: w.acceleration,
            cell_per_particle_volume: w.cell_per_particle,
            timeseries_rows: w.rows,
            vtk_snapshots: w.snapshots,
            fracture_volume_m3: v_frac,
            fluid_inflow_m3_s: q_f,
            slurry_rate_m3_s: slurry,
            particle_rate_per_s: c / (1.0 - c) * q_f / v_p,
            particles_per_fracture_volume: c * v_frac / v_p,
            end_time_s: t.fracture_volumes * v_frac / slurry,
            particle_volume_m3: v_p,
            rayleigh_time_s: t_r,
            hertz_time_s: t_h,
            drag_relaxation_time_s: tau_drag,
            dem_step_s: dt,
            dem_step_limit: limit.into(),
            dem_step_rayleigh_fraction: dt / t_r,
            dem_steps_per_contact: t_h / dt,
            dem_steps_per_coupling: n_sub,
            cell_x_over_d: dx / d_large,
            cell_z_over_d: dz / d_large,
            cell_y_inlet_over_d: dy_in / d_large,
            d_over_outlet_width: d_median / f.outlet_width,
            d_over_inlet_width: d_median / f.inlet_width,
            warnings,
        }
    }
}

impl Derived {
    /// The work and memory estimates as (label, value) rows, for `fracseal check`'s text output
    /// (its `--json` carries them as fields already).
    pub fn estimate_rows(&self) -> Vec<(&'static str, String)> {
        let mem = match self.machine_memory_bytes {
            Some(m) => format!("{:.3e} B (machine {m:.3e} B)", self.memory_estimate_bytes),
            None => format!("{:.3e} B", self.memory_estimate_bytes),
        };
        vec![
            (
                "Courant number (outlet)",
                format!("{:.4}", self.courant_number),
            ),
            (
                "coupling steps per fracture volume",
                format!("{:.0}", self.coupling_steps_per_fracture_volume),
            ),
            ("coupling steps", format!("{:.4e}", self.coupling_steps)),
            ("DEM steps", format!("{:.4e}", self.dem_steps)),
            ("cells", format!("{:.0}", self.cells)),
            (
                "particles held at most (packing 0.64)",
                format!("{:.4e}", self.max_particles_present),
            ),
            ("memory at least", mem),
            (
                "acceleration number (CFDEM)",
                format!("{:.4}", self.acceleration_number),
            ),
            (
                "smallest cell / particle volume",
                format!("{:.2}", self.cell_per_particle_volume),
            ),
            ("time-series rows", format!("{:.0}", self.timeseries_rows)),
            ("VTK snapshots", format!("{:.0}", self.vtk_snapshots)),
        ]
    }
}

/// The work and memory estimates of a run, and the warnings above their stated sizes.
struct Work {
    courant: f64,
    steps_per_volume: f64,
    coupling_steps: f64,
    dem_steps_per_coupling: f64,
    cells: f64,
    max_particles: f64,
    memory: f64,
    machine_memory: Option<f64>,
    acceleration: f64,
    cell_per_particle: f64,
    rows: f64,
    snapshots: f64,
}

impl Work {
    /// `time_per_volume`: seconds to inject one fracture volume of slurry.
    fn of(case: &Case, dem_steps_per_coupling: f64, time_per_volume: f64) -> Work {
        let (f, m, p, t) = (&case.fracture, &case.mesh, &case.particles, &case.time);
        let dx = f.length / m.nx as f64;
        let dz = f.height / m.nz as f64;
        let v_p = p.volume();
        let end = t.fracture_volumes * time_per_volume;
        let cells = m.nx as f64 * m.ny as f64 * m.nz as f64;
        let held = f.volume() + f.inlet_channel_length * f.inlet_area();
        let max_particles = CLOSE_PACKING * held / v_p;
        // The fastest-relaxing particles: the smallest.
        let tau_p = p
            .component_views()
            .iter()
            .map(|v| {
                let d = v.smallest_diameter();
                v.density * d * d / (18.0 * case.fluid.viscosity)
            })
            .fold(f64::INFINITY, f64::min);
        let o = &case.output;
        Work {
            courant: expected_inlet_velocity(case) * (f.inlet_width / f.outlet_width) * t.cfd_step
                / dx,
            steps_per_volume: time_per_volume / t.cfd_step,
            coupling_steps: end / t.cfd_step,
            dem_steps_per_coupling,
            cells,
            max_particles,
            memory: cells * BYTES_PER_CELL + max_particles * BYTES_PER_PARTICLE,
            machine_memory: machine_memory_bytes(),
            acceleration: t.cfd_step / tau_p,
            cell_per_particle: dx * (f.outlet_width / m.ny as f64) * dz / v_p,
            rows: end / o.sample_interval,
            snapshots: if o.vtk_interval > 0.0 {
                end / o.vtk_interval + 2.0
            } else {
                2.0
            },
        }
    }

    fn warn(&self, case: &Case, warn: &mut impl FnMut(&str, String)) {
        let per_volume =
            case.injection.concentration * case.fracture.volume() / case.particles.volume();
        let above = |v: f64, limit: f64| v > limit;
        if above(self.cells, WARN_CELLS) {
            warn(
                "mesh",
                format!(
                    "{:.3e} cells (above {WARN_CELLS:e}): a long run",
                    self.cells
                ),
            );
        }
        if above(per_volume, WARN_PARTICLES_PER_FRACTURE_VOLUME) {
            warn(case.particles.size_key(), format!("{per_volume:.3e} particles per fracture volume (above {WARN_PARTICLES_PER_FRACTURE_VOLUME:e}): a long run"));
        }
        if above(self.dem_steps_per_coupling, WARN_DEM_STEPS_PER_COUPLING) {
            warn("time.dem_step", format!("{:.3e} DEM steps per coupling step (above {WARN_DEM_STEPS_PER_COUPLING:e}): a long run", self.dem_steps_per_coupling));
        }
        if above(self.coupling_steps, WARN_COUPLING_STEPS) {
            warn(
                "time.cfd_step",
                format!(
                    "{:.3e} coupling steps (above {WARN_COUPLING_STEPS:e}): a long run",
                    self.coupling_steps
                ),
            );
        }
        if let Some(total) = self.machine_memory {
            if above(self.memory, 0.5 * total) {
                warn("mesh", format!("the run needs at least {:.3e} bytes, over half of this machine's {total:.3e}", self.memory));
            }
        }
        if above(self.rows, WARN_TIMESERIES_ROWS) {
            warn(
                "output.sample_interval",
                format!(
                    "{:.3e} time-series rows (above {WARN_TIMESERIES_ROWS:e})",
                    self.rows
                ),
            );
        }
        if above(self.snapshots, WARN_VTK_SNAPSHOTS) {
            warn(
                "output.vtk_interval",
                format!(
                    "{:.3e} VTK snapshots (above {WARN_VTK_SNAPSHOTS:e})",
                    self.snapshots
                ),
            );
        }
        if above(self.acceleration, WARN_ACCELERATION_NUMBER) {
            warn("time.cfd_step", format!("acceleration number {:.3} (coupling interval / particle relaxation time) above CFDEM's {WARN_ACCELERATION_NUMBER}: use a smaller coupling interval", self.acceleration));
        }
        if self.cell_per_particle < WARN_CELL_PER_PARTICLE_VOLUME {
            warn("mesh", format!("the smallest cell holds {:.2} particle volumes, below {WARN_CELL_PER_PARTICLE_VOLUME} (CFDEM's minAllowedVcellByVparcel): the void fraction is coarse", self.cell_per_particle));
        }
        let channel_d = case.fracture.inlet_channel_length / case.particles.largest_diameter();
        if channel_d < WARN_CHANNEL_DIAMETERS {
            warn("fracture.inlet_channel_length", format!("the inlet channel is {channel_d:.2} particle diameters long, below {WARN_CHANNEL_DIAMETERS}: the insertion zone is shorter than 2 d"));
        }
    }
}

#[cfg(test)]
mod tests {
    use crate::case::Case;

    #[test]
    fn baseline_derived_quantities() {
        let d = Case::default().derived();
        assert!((d.fracture_volume_m3 - 1.7018e-6).abs() < 1e-10);
        assert!((d.fluid_inflow_m3_s - 2.54e-5).abs() < 1e-12);
        // c V_frac / V_p = 0.1 * 1.7018e-6 / 1.8817e-11
        assert!(
            (d.particles_per_fracture_volume - 9044.0).abs() < 5.0,
            "{}",
            d.particles_per_fracture_volume
        );
        assert!(d.dem_step_s <= 1e-7 && d.dem_step_rayleigh_fraction <= 0.35 + 1e-9);
        assert_eq!(
            d.dem_steps_per_coupling as f64 * d.dem_step_s,
            1e-5 * (d.dem_steps_per_coupling as f64 * d.dem_step_s / 1e-5)
        );
        assert!((d.dem_steps_per_coupling as f64 * d.dem_step_s - 1e-5).abs() < 1e-18);
    }

    #[test]
    fn estimates_have_rows_for_check() {
        let rows = Case::default().derived().estimate_rows();
        assert_eq!(rows.len(), 11);
        assert!(rows.iter().any(|(k, v)| *k == "cells" && v == "650"));
    }

    #[test]
    fn wide_particles_warn_about_the_outlet() {
        let mut c = Case::default();
        c.particles.diameter = 0.5e-3;
        assert!(c
            .derived()
            .warnings
            .iter()
            .any(|w| w.key == "particles.diameter"));
    }
}
