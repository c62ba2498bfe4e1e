//! [`Case::validate`], one function per section of the case file. Each check names its key;
//! the line comes from the parser's spans ([`KeyMap`]).

use super::locate::KeyMap;
use super::{Case, CaseError, DemStep, Derived, MAX_CONCENTRATION};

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

    /// `` `key` (line N)`` where the file sets `key`, else `` `key` ``: the other keys an
    /// error across keys depends on.
    pub(super) fn at(&self, key: &str) -> String {
        match self.keys.line_of(key) {
            Some(l) => format!("`{key}` (line {l})"),
            None => format!("`{key}`"),
        }
    }

    /// [`Checker::at`] of several keys, comma-separated.
    fn refs(&self, keys: &[&str]) -> String {
        keys.iter()
            .map(|k| self.at(k))
            .collect::<Vec<_>>()
            .join(", ")
    }

    /// `lo <= v <= hi`, finite; `why` says what the range is.
    fn range(&self, key: &str, v: f64, lo: f64, hi: f64, unit: &str, why: &str) -> Check {
        if v.is_finite() && (lo..=hi).contains(&v) {
            Ok(())
        } else {
            Err(self.error(
                key,
                format!("must lie between {lo:e} and {hi:e}{unit} ({why}), got {v:e}"),
            ))
        }
    }
}

/// Every section's checks, in the file's order, then those across sections: the particle in
/// the fracture, the memory the run needs, and its steps.
pub(super) fn validate(case: &Case, ck: &Checker) -> Check {
    fracture(case, ck)?;
    mesh(case, ck)?;
    fluid(case, ck)?;
    inlet(case, ck)?;
    particles(case, ck)?;
    injection(case, ck)?;
    time(case, ck)?;
    coupling(case, ck)?;
    sealing(case, ck)?;
    output(case, ck)?;
    external(case, ck)?;
    particle_fits(case, ck)?;
    let derived = case.derived();
    work(case, &derived, ck)?;
    steps(&derived, ck)
}

/// Lengths of a fracture (lab cores to field fractures), m.
const LENGTH_RANGE: (f64, f64) = (1e-4, 100.0);
/// Apertures, m: 10 um to 10 cm.
const APERTURE_RANGE: (f64, f64) = (1e-5, 0.1);
/// Cells along one axis: the product is bounded by the memory check.
const MAX_CELLS_PER_AXIS: usize = 1 << 20;
/// The shortest inlet channel, in particle diameters: the insertion zone
/// (`coupling::insertion`) is then at least one diameter long and a new particle lies wholly
/// in the channel. Shorter, the particles straddle the inlet and each insertion is a volume
/// source in the first cells (the pressure swings of issue 14).
pub const MIN_CHANNEL_DIAMETERS: f64 = 2.0;
/// At least this many coupling steps per fracture volume injected: the run's end (a whole
/// step) then overshoots its fracture volumes by at most 1 % of one.
pub const MIN_STEPS_PER_FRACTURE_VOLUME: f64 = 100.0;
/// The largest Courant number U dt / dx (at the outlet, where the wedge is narrowest): PISO and
/// the explicit exchange are only accurate below 1.
pub const MAX_COURANT: f64 = 1.0;
/// The most steps a run may count (2^53): beyond it f64 step arithmetic is no longer exact, and
/// at 1e8 steps a second the run would take years.
pub const MAX_STEPS: f64 = 9_007_199_254_740_992.0;
/// The memory assumed where /proc/meminfo cannot be read (4 TiB, more than one machine has).
const UNKNOWN_MACHINE_MEMORY: f64 = 4.0 * 1024.0 * 1024.0 * 1024.0 * 1024.0;

fn fracture(case: &Case, ck: &Checker) -> Check {
    let f = &case.fracture;
    let (lo, hi) = LENGTH_RANGE;
    ck.range("fracture.length", f.length, lo, hi, " m", "a fracture")?;
    ck.range("fracture.height", f.height, lo, hi, " m", "a fracture")?;
    let (lo, hi) = APERTURE_RANGE;
    ck.range(
        "fracture.inlet_width",
        f.inlet_width,
        lo,
        hi,
        " m",
        "an aperture",
    )?;
    ck.range(
        "fracture.outlet_width",
        f.outlet_width,
        lo,
        hi,
        " m",
        "an aperture",
    )?;
    ck.range(
        "fracture.inlet_channel_length",
        f.inlet_channel_length,
        0.0,
        LENGTH_RANGE.1,
        " m",
        "a channel",
    )?;
    if f.outlet_width > f.inlet_width {
        return Err(ck.error(
            "fracture.outlet_width",
            format!(
                "the wedge narrows towards the outlet: outlet_width {} must not exceed inlet_width {} ({})",
                f.outlet_width, f.inlet_width, ck.at("fracture.inlet_width")
            ),
        ));
    }
    Ok(())
}

fn mesh(case: &Case, ck: &Checker) -> Check {
    let m = &case.mesh;
    for (key, n) in [("mesh.nx", m.nx), ("mesh.ny", m.ny), ("mesh.nz", m.nz)] {
        if n == 0 || n > MAX_CELLS_PER_AXIS {
            return Err(ck.error(
                key,
                format!("must be between 1 and {MAX_CELLS_PER_AXIS} cells, got {n}"),
            ));
        }
    }
    Ok(())
}

fn fluid(case: &Case, ck: &Checker) -> Check {
    let fl = &case.fluid;
    ck.range(
        "fluid.density",
        fl.density,
        0.1,
        3e4,
        " kg/m3",
        "gases to the densest liquids",
    )?;
    ck.range(
        "fluid.viscosity",
        fl.viscosity,
        1e-6,
        1e3,
        " Pa s",
        "gases to pastes",
    )?;
    ck.range(
        "fluid.gravity",
        fl.gravity,
        0.0,
        100.0,
        " m/s2",
        "it points down -z",
    )
}

fn inlet(case: &Case, ck: &Checker) -> Check {
    ck.range(
        "inlet.velocity",
        case.inlet.velocity,
        1e-6,
        100.0,
        " m/s",
        "an injection velocity",
    )
}

fn particles(case: &Case, ck: &Checker) -> Check {
    let p = &case.particles;
    ck.range(
        "particles.density",
        p.density,
        10.0,
        3e4,
        " kg/m3",
        "hollow beads to tungsten",
    )?;
    ck.range(
        "particles.diameter",
        p.diameter,
        1e-6,
        APERTURE_RANGE.1,
        " m",
        "a particle",
    )?;
    ck.range(
        "particles.youngs_modulus",
        p.youngs_modulus,
        1e4,
        1.2e12,
        " Pa",
        "soft gels to diamond",
    )?;
    // Hertz-Mindlin (physics::contact) is finite over [0, 0.5]: 0.5 is incompressible.
    ck.range(
        "particles.poisson_ratio",
        p.poisson_ratio,
        0.0,
        0.5,
        "",
        "Hertz-Mindlin's range",
    )?;
    ck.range(
        "particles.restitution",
        p.restitution,
        1e-3,
        1.0,
        "",
        "a restitution coefficient",
    )?;
    ck.range(
        "particles.friction",
        p.friction,
        0.0,
        5.0,
        "",
        "a friction coefficient",
    )?;
    ck.range(
        "particles.wall_friction",
        p.wall_friction,
        0.0,
        5.0,
        "",
        "a friction coefficient",
    )?;
    ck.range(
        "particles.rolling_friction",
        p.rolling_friction,
        0.0,
        1.0,
        "",
        "a rolling friction coefficient",
    )
}

fn injection(case: &Case, ck: &Checker) -> Check {
    ck.range(
        "injection.concentration",
        case.injection.concentration,
        0.0,
        MAX_CONCENTRATION,
        "",
        "the most the insertion delivers: random positions in the inlet channel, 30 tries each",
    )
}

fn time(case: &Case, ck: &Checker) -> Check {
    let t = &case.time;
    ck.range("time.cfd_step", t.cfd_step, 1e-9, 1.0, " s", "a CFD step")?;
    ck.range(
        "time.dem_step_max",
        t.dem_step_max,
        1e-12,
        1e-3,
        " s",
        "a DEM step",
    )?;
    if !(t.rayleigh_fraction > 0.0 && t.rayleigh_fraction <= 1.0) {
        return Err(ck.error(
            "time.rayleigh_fraction",
            format!("must lie in (0, 1], got {}", t.rayleigh_fraction),
        ));
    }
    ck.range(
        "time.fracture_volumes",
        t.fracture_volumes,
        1e-3,
        1e4,
        "",
        "fracture volumes injected",
    )?;
    if let DemStep::Fixed(dt) = t.dem_step {
        fixed_dem_step(case, ck, dt)?;
    }
    Ok(())
}

/// An explicit DEM step: below the Rayleigh time and the CFD step.
fn fixed_dem_step(case: &Case, ck: &Checker, dt: f64) -> Check {
    ck.range("time.dem_step", dt, 1e-12, 1e-3, " s", "a DEM step")?;
    let p = &case.particles;
    let t_r = p.material().rayleigh_time(p.radius());
    if dt > t_r {
        return Err(ck.error(
            "time.dem_step",
            format!(
                "{dt} s is {:.0} % of the Rayleigh time {t_r:.3e} s ({}); a step above 100 % is unstable",
                100.0 * dt / t_r,
                ck.refs(&["particles.diameter", "particles.youngs_modulus", "particles.density", "particles.poisson_ratio"])
            ),
        ));
    }
    if dt > case.time.cfd_step {
        return Err(ck.error(
            "time.dem_step",
            format!(
                "{dt} s exceeds the CFD step {} s ({})",
                case.time.cfd_step,
                ck.at("time.cfd_step")
            ),
        ));
    }
    Ok(())
}

fn coupling(case: &Case, ck: &Checker) -> Check {
    let eps = case.coupling.min_void_fraction;
    ck.range(
        "coupling.min_void_fraction",
        eps,
        1e-3,
        0.99,
        "",
        "a void-fraction clamp",
    )
}

fn sealing(case: &Case, ck: &Checker) -> Check {
    let s = &case.sealing;
    ck.range(
        "sealing.immobile_speed_fraction",
        s.immobile_speed_fraction,
        1e-6,
        1.0,
        "",
        "a fraction of the inlet velocity",
    )?;
    ck.range(
        "sealing.closed_coverage",
        s.closed_coverage,
        1e-3,
        1.0,
        "",
        "a covered fraction",
    )?;
    ck.range(
        "sealing.immobile_hold_time",
        s.immobile_hold_time,
        0.0,
        1e3,
        " s",
        "a hold time",
    )?;
    ck.range(
        "sealing.pressure_rise_factor",
        s.pressure_rise_factor,
        1e-3,
        1e6,
        "",
        "a multiple of the single-phase pressure difference",
    )
}

fn output(case: &Case, ck: &Checker) -> Check {
    let o = &case.output;
    ck.range(
        "output.sample_interval",
        o.sample_interval,
        1e-9,
        1e6,
        " s",
        "an interval",
    )?;
    ck.range(
        "output.vtk_interval",
        o.vtk_interval,
        0.0,
        1e6,
        " s",
        "an interval; 0 = first and last",
    )?;
    ck.range(
        "output.field_interval",
        o.field_interval,
        1e-9,
        1e6,
        " s",
        "an interval",
    )?;
    if o.side_views > 1000 {
        return Err(ck.error(
            "output.side_views",
            format!("must be at most 1000, got {}", o.side_views),
        ));
    }
    Ok(())
}

fn external(case: &Case, ck: &Checker) -> Check {
    ck.range(
        "external.timeout_s",
        case.external.timeout_s,
        0.1,
        86_400.0,
        " s",
        "a wait for an external program",
    )
}

/// The particle fits the inlet channel: its aperture, the fracture height, the channel length.
fn particle_fits(case: &Case, ck: &Checker) -> Check {
    let (f, d) = (&case.fracture, case.particles.diameter);
    if d > f.inlet_width {
        return Err(ck.error(
            "particles.diameter",
            format!(
                "a particle of {d} m does not fit the inlet channel of aperture {} m ({})",
                f.inlet_width,
                ck.at("fracture.inlet_width")
            ),
        ));
    }
    if d >= f.height {
        return Err(ck.error(
            "particles.diameter",
            format!("a particle of {d} m is not below the fracture height {} m ({}): none can be inserted", f.height, ck.at("fracture.height")),
        ));
    }
    if f.inlet_channel_length < MIN_CHANNEL_DIAMETERS * d {
        return Err(ck.error(
            "fracture.inlet_channel_length",
            format!(
                "{} m is {:.2} particle diameters ({}); the insertion needs at least {MIN_CHANNEL_DIAMETERS}, or each insertion is a volume source in the first cells",
                f.inlet_channel_length, f.inlet_channel_length / d, ck.at("particles.diameter")
            ),
        ));
    }
    Ok(())
}

/// The CFD step against the mesh's Courant number and the fracture volume; step counts that fit.
fn steps(d: &Derived, ck: &Checker) -> Check {
    let flow = [
        "inlet.velocity",
        "fracture.length",
        "fracture.height",
        "fracture.inlet_width",
        "fracture.outlet_width",
        "injection.concentration",
    ];
    if !(d.courant_number <= MAX_COURANT) {
        return Err(ck.error(
            "time.cfd_step",
            format!(
                "the Courant number at the outlet is {:.3e}, above {MAX_COURANT} ({}, {}, {})",
                d.courant_number,
                ck.at("mesh.nx"),
                ck.refs(&flow[..2]),
                ck.refs(&flow[3..5])
            ),
        ));
    }
    if !(d.coupling_steps_per_fracture_volume >= MIN_STEPS_PER_FRACTURE_VOLUME) {
        return Err(ck.error(
            "time.cfd_step",
            format!(
                "{:.3e} coupling steps per fracture volume, below {MIN_STEPS_PER_FRACTURE_VOLUME} ({})",
                d.coupling_steps_per_fracture_volume, ck.refs(&flow)
            ),
        ));
    }
    if !(d.coupling_steps <= MAX_STEPS) {
        return Err(ck.error(
            "time.fracture_volumes",
            format!(
                "{:.3e} coupling steps overflow the step count ({MAX_STEPS:e}) ({}, {})",
                d.coupling_steps,
                ck.at("time.cfd_step"),
                ck.refs(&flow)
            ),
        ));
    }
    if !(d.dem_steps <= MAX_STEPS) {
        return Err(ck.error(
            "time.dem_step",
            format!(
                "{:.3e} DEM steps ({:.3e} per coupling step) overflow the step count ({MAX_STEPS:e}) ({})",
                d.dem_steps, d.dem_steps_per_coupling_exact,
                ck.refs(&["time.dem_step_max", "time.rayleigh_fraction", "time.fracture_volumes", "time.cfd_step", "particles.diameter", "particles.youngs_modulus", "particles.density", "fluid.viscosity", "coupling.min_void_fraction"])
            ),
        ));
    }
    Ok(())
}

/// The memory the run needs at least against this machine's (/proc/meminfo).
fn work(case: &Case, d: &Derived, ck: &Checker) -> Check {
    let total = d.machine_memory_bytes.unwrap_or(UNKNOWN_MACHINE_MEMORY);
    if d.memory_estimate_bytes <= total {
        return Ok(());
    }
    let cells = d.cells * super::derived::BYTES_PER_CELL;
    let m = &case.mesh;
    let key = if cells * 2.0 >= d.memory_estimate_bytes {
        // The largest axis is the one to shrink.
        let axes = [("mesh.nx", m.nx), ("mesh.ny", m.ny), ("mesh.nz", m.nz)];
        axes.into_iter()
            .fold(axes[0], |a, b| if b.1 > a.1 { b } else { a })
            .0
    } else {
        "particles.diameter"
    };
    Err(ck.error(
        key,
        format!(
            "{} x {} x {} = {:.3e} cells and up to {:.3e} particles need at least {:.3e} bytes; this machine has {total:.3e} ({}, {})",
            m.nx, m.ny, m.nz, d.cells, d.max_particles_present, d.memory_estimate_bytes,
            ck.refs(&["mesh.nx", "mesh.ny", "mesh.nz", "particles.diameter"]),
            ck.refs(&["fracture.length", "fracture.height", "fracture.inlet_width", "fracture.outlet_width", "fracture.inlet_channel_length"])
        ),
    ))
}
