//! Quantities that follow from a case: volumes, rates, time scales, size ratios, the DEM step,
//! and warnings where a choice lies outside what the models are valid for.

use super::{Case, DemStep};
use crate::physics::contact::{hertz_contact_time, pair_effective};
use serde::Serialize;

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
    pub warnings: Vec<Warning>,
}

impl Derived {
    pub fn of(case: &Case) -> Derived {
        let f = &case.fracture;
        let p = &case.particles;
        let c = case.injection.concentration;
        let mat = p.material();
        let v_p = p.volume();
        let v_frac = f.volume();
        let q_f = case.inlet.velocity * f.inlet_area();
        let slurry = q_f / (1.0 - c);
        let r = p.radius();
        let m = mat.sphere_mass(r);
        let (r_eff, m_eff) = pair_effective(r, r, m, m);
        let t_r = mat.rayleigh_time(r);
        // Head-on pair closing at twice the inlet speed is the hardest common impact; use the
        // inlet speed as the reference relative speed.
        let t_h = hertz_contact_time(m_eff, r_eff, mat.effective_youngs(), case.inlet.velocity);
        let eps_min = case.coupling.min_void_fraction;
        // m / K with the drag law's coefficient at zero slip (the Stokes limit, chi = 3.7).
        let k_stokes = crate::physics::drag::di_felice_coefficient(
            p.diameter,
            eps_min,
            case.fluid.density,
            case.fluid.viscosity,
            0.0,
        );
        let tau_drag = m / k_stokes;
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
        let n_sub = (t.cfd_step / dt * (1.0 - 1e-12)).ceil().max(1.0) as usize;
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
        if dx < 3.0 * p.diameter {
            warn("mesh.nx", format!("cells are {:.2} particle diameters along x; unresolved CFD-DEM wants at least 3", dx / p.diameter));
        }
        if dz < 3.0 * p.diameter {
            warn("mesh.nz", format!("cells are {:.2} particle diameters along z; unresolved CFD-DEM wants at least 3", dz / p.diameter));
        }
        if p.diameter > f.outlet_width {
            warn(
                "particles.diameter",
                format!("particles ({} m) are wider than the outlet aperture ({} m): they cannot leave the fracture", p.diameter, f.outlet_width),
            );
        }
        if dt > t.rayleigh_fraction * t_r {
            warn(
                "time.dem_step",
                format!(
                    "the DEM step is {:.0} % of the Rayleigh time, above the accurate {:.0} %",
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
        if case.mesh.ny > 1 && p.diameter > 0.5 * dy_in {
            warn("mesh.ny", "cells across the aperture are narrower than two particle diameters: the void fraction will be noisy".into());
        }
        Derived {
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
            cell_x_over_d: dx / p.diameter,
            cell_z_over_d: dz / p.diameter,
            cell_y_inlet_over_d: dy_in / p.diameter,
            d_over_outlet_width: p.diameter / f.outlet_width,
            d_over_inlet_width: p.diameter / f.inlet_width,
            warnings,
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
