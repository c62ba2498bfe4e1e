//! [`Case::validate`], one function per section of the case file. Each check names its key;
//! the line comes from the parser's spans ([`KeyMap`]).

use super::locate::KeyMap;
use super::{Case, CaseError, DemStep};

type Check = Result<(), CaseError>;

/// Builds the errors of one case file.
pub(super) struct Checker<'a> {
    file: &'a str,
    keys: KeyMap,
}

impl<'a> Checker<'a> {
    pub(super) fn new(text: &str, file: &'a str) -> Self {
        Checker {
            file,
            keys: KeyMap::of(text).unwrap_or_else(|_| KeyMap::lines(text)),
        }
    }

    /// An error at `key`, on its line where the file sets it.
    pub(super) fn error(&self, key: &str, message: String) -> CaseError {
        CaseError {
            file: self.file.to_string(),
            key: key.to_string(),
            line: self.keys.line_of(key),
            message,
        }
    }

    fn positive(&self, key: &str, v: f64) -> Check {
        if v.is_finite() && v > 0.0 {
            Ok(())
        } else {
            Err(self.error(key, format!("must be a positive number, got {v}")))
        }
    }

    fn non_negative(&self, key: &str, v: f64, message: &str) -> Check {
        if v.is_finite() && v >= 0.0 {
            Ok(())
        } else {
            Err(self.error(key, message.to_string()))
        }
    }
}

/// Every section's checks, in the file's order, then those across sections.
pub(super) fn validate(case: &Case, ck: &Checker) -> Check {
    fracture(case, ck)?;
    mesh(case, ck)?;
    fluid(case, ck)?;
    inlet(case, ck)?;
    particles(case, ck)?;
    injection(case, ck)?;
    time(case, ck)?;
    sealing(case, ck)?;
    output(case, ck)?;
    coupling(case, ck)?;
    external(case, ck)
}

fn fracture(case: &Case, ck: &Checker) -> Check {
    let f = &case.fracture;
    ck.positive("fracture.length", f.length)?;
    ck.positive("fracture.height", f.height)?;
    ck.positive("fracture.inlet_width", f.inlet_width)?;
    ck.positive("fracture.outlet_width", f.outlet_width)?;
    ck.non_negative(
        "fracture.inlet_channel_length",
        f.inlet_channel_length,
        "must be zero or positive",
    )?;
    if f.outlet_width > f.inlet_width {
        return Err(ck.error(
            "fracture.outlet_width",
            format!(
                "the wedge narrows towards the outlet: outlet_width {} must not exceed inlet_width {}",
                f.outlet_width, f.inlet_width
            ),
        ));
    }
    Ok(())
}

fn mesh(case: &Case, ck: &Checker) -> Check {
    let m = &case.mesh;
    for (key, n) in [("mesh.nx", m.nx), ("mesh.ny", m.ny), ("mesh.nz", m.nz)] {
        if n == 0 || n > 4096 {
            return Err(ck.error(key, format!("must be between 1 and 4096 cells, got {n}")));
        }
    }
    Ok(())
}

fn fluid(case: &Case, ck: &Checker) -> Check {
    let fl = &case.fluid;
    ck.positive("fluid.density", fl.density)?;
    ck.positive("fluid.viscosity", fl.viscosity)?;
    ck.non_negative(
        "fluid.gravity",
        fl.gravity,
        "must be zero or positive (it points down -z)",
    )
}

fn inlet(case: &Case, ck: &Checker) -> Check {
    ck.positive("inlet.velocity", case.inlet.velocity)
}

fn particles(case: &Case, ck: &Checker) -> Check {
    let p = &case.particles;
    ck.positive("particles.density", p.density)?;
    ck.positive("particles.diameter", p.diameter)?;
    ck.positive("particles.youngs_modulus", p.youngs_modulus)?;
    if !(p.poisson_ratio > 0.0 && p.poisson_ratio < 0.5) {
        return Err(ck.error(
            "particles.poisson_ratio",
            format!("must lie in (0, 0.5), got {}", p.poisson_ratio),
        ));
    }
    if !(p.restitution > 0.0 && p.restitution <= 1.0) {
        return Err(ck.error(
            "particles.restitution",
            format!("must lie in (0, 1], got {}", p.restitution),
        ));
    }
    for (key, mu) in [
        ("particles.friction", p.friction),
        ("particles.wall_friction", p.wall_friction),
        ("particles.rolling_friction", p.rolling_friction),
    ] {
        ck.non_negative(key, mu, &format!("must be zero or positive, got {mu}"))?;
    }
    if p.diameter > case.fracture.inlet_width {
        return Err(ck.error(
            "particles.diameter",
            format!(
                "a particle of {} m does not fit the inlet channel of aperture {} m (fracture.inlet_width)",
                p.diameter, case.fracture.inlet_width
            ),
        ));
    }
    Ok(())
}

fn injection(case: &Case, ck: &Checker) -> Check {
    let c = case.injection.concentration;
    if !(c.is_finite() && (0.0..0.6).contains(&c)) {
        return Err(ck.error(
            "injection.concentration",
            format!("must lie in [0, 0.6), got {c}"),
        ));
    }
    Ok(())
}

fn time(case: &Case, ck: &Checker) -> Check {
    let t = &case.time;
    ck.positive("time.cfd_step", t.cfd_step)?;
    ck.positive("time.dem_step_max", t.dem_step_max)?;
    if !(t.rayleigh_fraction > 0.0 && t.rayleigh_fraction <= 1.0) {
        return Err(ck.error(
            "time.rayleigh_fraction",
            format!("must lie in (0, 1], got {}", t.rayleigh_fraction),
        ));
    }
    ck.positive("time.fracture_volumes", t.fracture_volumes)?;
    if let DemStep::Fixed(dt) = t.dem_step {
        fixed_dem_step(case, ck, dt)?;
    }
    Ok(())
}

/// An explicit DEM step: below the Rayleigh time and the CFD step.
fn fixed_dem_step(case: &Case, ck: &Checker, dt: f64) -> Check {
    ck.positive("time.dem_step", dt)?;
    let p = &case.particles;
    let t_r = p.material().rayleigh_time(p.radius());
    if dt > t_r {
        return Err(ck.error(
            "time.dem_step",
            format!(
                "{dt} s is {:.0} % of the Rayleigh time {t_r:.3e} s; a step above 100 % is unstable",
                100.0 * dt / t_r
            ),
        ));
    }
    if dt > case.time.cfd_step {
        return Err(ck.error(
            "time.dem_step",
            format!("{dt} s exceeds the CFD step {} s", case.time.cfd_step),
        ));
    }
    Ok(())
}

fn sealing(case: &Case, ck: &Checker) -> Check {
    let s = &case.sealing;
    for (key, v) in [
        ("sealing.immobile_speed_fraction", s.immobile_speed_fraction),
        ("sealing.closed_coverage", s.closed_coverage),
    ] {
        if !(v > 0.0 && v <= 1.0) {
            return Err(ck.error(key, format!("must lie in (0, 1], got {v}")));
        }
    }
    ck.non_negative(
        "sealing.immobile_hold_time",
        s.immobile_hold_time,
        "must be zero or positive",
    )?;
    ck.positive("sealing.pressure_rise_factor", s.pressure_rise_factor)
}

fn output(case: &Case, ck: &Checker) -> Check {
    let o = &case.output;
    ck.positive("output.sample_interval", o.sample_interval)?;
    ck.non_negative("output.vtk_interval", o.vtk_interval, "must be zero or positive")?;
    ck.positive("output.field_interval", o.field_interval)
}

fn coupling(case: &Case, ck: &Checker) -> Check {
    let eps = case.coupling.min_void_fraction;
    if !(eps > 0.0 && eps < 1.0) {
        return Err(ck.error(
            "coupling.min_void_fraction",
            format!("must lie in (0, 1), got {eps}"),
        ));
    }
    Ok(())
}

fn external(case: &Case, ck: &Checker) -> Check {
    let t = case.external.timeout_s;
    if !(t.is_finite() && (0.1..=86_400.0).contains(&t)) {
        return Err(ck.error(
            "external.timeout_s",
            format!("must lie between 0.1 s and 86400 s, got {t}"),
        ));
    }
    Ok(())
}
