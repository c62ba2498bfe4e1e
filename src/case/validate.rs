//! [`Case::validate`], one function per section of the case file. Each check names its key;
//! the line comes from the parser's spans ([`KeyMap`]).

use super::locate::KeyMap;
use super::overrides::Override;
use super::{Case, CaseError, DemStep, Derived, InletMode, MAX_CONCENTRATION};

type Check = Result<(), CaseError>;

/// Builds the errors of one case file.
pub(super) struct Checker<'a> {
    file: &'a str,
    keys: KeyMap,
    /// Keys set from outside the file (`--set`, a sweep): their errors name the override.
    overrides: &'a [Override],
}

impl<'a> Checker<'a> {
    pub(super) fn new(text: &str, file: &'a str) -> Self {
        Checker {
            file,
            keys: KeyMap::of(text).unwrap_or_else(|_| KeyMap::lines(text)),
            overrides: &[],
        }
    }

    /// The same checker, with `overrides` applied on top of the file.
    pub(super) fn with_overrides(mut self, overrides: &'a [Override]) -> Self {
        self.overrides = overrides;
        self
    }

    /// The override that sets `key` last, if one does.
    fn overridden(&self, key: &str) -> Option<&Override> {
        self.overrides.iter().rev().find(|o| o.key == key)
    }

    /// An error at `key`, on its line where the file sets it.
    pub(super) fn error(&self, key: &str, message: String) -> CaseError {
        if let Some(o) = self.overridden(key) {
            return CaseError {
                file: o.origin.clone(),
                key: key.to_string(),
                line: o.line,
                message,
            };
        }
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
        if let Some(o) = self.overridden(key) {
            return o.reference();
        }
        match self.keys.line_of(key) {
            Some(l) => format!("`{key}` (line {l})"),
            None => format!("`{key}`"),
        }
    }

    /// Whether the file or an override sets `key` (a key at its default value counts).
    pub(super) fn sets(&self, key: &str) -> bool {
        self.overridden(key).is_some() || self.keys.line_of(key).is_some()
    }

    /// [`Checker::at`] of several keys, comma-separated.
    fn refs(&self, keys: &[&str]) -> String {
        keys.iter()
            .map(|k| self.at(k))
            .collect::<Vec<_>>()
            .join(", ")
    }

    /// `lo <= v <= hi`, finite.
    fn within(&self, key: &str, v: f64, (lo, hi, unit, why): Limit) -> Check {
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
    conditions(case, ck)?;
    fracture(case, ck)?;
    mesh(case, ck)?;
    fluid(case, ck)?;
    inlet(case, ck)?;
    particles(case, ck)?;
    components::components(case, ck)?;
    injection(case, ck)?;
    time(case, ck)?;
    pressure_test(case, ck)?;
    coupling(case, ck)?;
    sealing(case, ck)?;
    output(case, ck)?;
    external(case, ck)?;
    particle_fits(case, ck)?;
    let derived = case.derived();
    work(case, &derived, ck)?;
    steps(&derived, ck)
}

/// A physical range: lowest, highest, unit, what the range is.
pub(super) type Limit = (f64, f64, &'static str, &'static str);

/// The range a real case key is checked against (None: not a real with a range).
pub(super) fn limit(key: &str) -> Option<Limit> {
    Some(match key {
        "fracture.length" => FRACTURE_LENGTH,
        "fracture.height" => FRACTURE_HEIGHT,
        "fracture.inlet_width" => FRACTURE_INLET_WIDTH,
        "fracture.outlet_width" => FRACTURE_OUTLET_WIDTH,
        "fracture.inlet_channel_length" => FRACTURE_INLET_CHANNEL_LENGTH,
        "fluid.density" => FLUID_DENSITY,
        "fluid.viscosity" => FLUID_VISCOSITY,
        "fluid.gravity" => FLUID_GRAVITY,
        "inlet.velocity" => INLET_VELOCITY,
        "inlet.rate" => INLET_RATE,
        "inlet.pressure" => INLET_PRESSURE,
        "inlet.pressure_ramp" => INLET_PRESSURE_RAMP,
        "pressure_test.ramp" => PRESSURE_TEST_RAMP,
        "pressure_test.resistance_fraction" => PRESSURE_TEST_RESISTANCE_FRACTION,
        "pressure_test.window" => PRESSURE_TEST_WINDOW,
        "pressure_test.max_pressure" => PRESSURE_TEST_MAX_PRESSURE,
        "particles.density" => PARTICLES_DENSITY,
        "fracture.wall_youngs_modulus" => FRACTURE_WALL_YOUNGS_MODULUS,
        "fracture.wall_poisson_ratio" => FRACTURE_WALL_POISSON_RATIO,
        "conditions.temperature_c" => CONDITIONS_TEMPERATURE,
        "particles.diameter" => PARTICLES_DIAMETER,
        "particles.d50" | "particles.d_min" | "particles.d_max" => PARTICLES_DIAMETER,
        "particles.geometric_sd" => PARTICLES_GEOMETRIC_SD,
        "particles.youngs_modulus" => PARTICLES_YOUNGS_MODULUS,
        "particles.poisson_ratio" => PARTICLES_POISSON_RATIO,
        "particles.restitution" => PARTICLES_RESTITUTION,
        "particles.friction" => PARTICLES_FRICTION,
        "particles.wall_friction" => PARTICLES_WALL_FRICTION,
        "particles.rolling_friction" => PARTICLES_ROLLING_FRICTION,
        "particles.sleep_speed" => PARTICLES_SLEEP_SPEED,
        "particles.sleep_time" => PARTICLES_SLEEP_TIME,
        "particles.wake_tolerance" => PARTICLES_WAKE_TOLERANCE,
        "particles.wake_fluid_tolerance" => PARTICLES_WAKE_FLUID_TOLERANCE,
        "injection.concentration" => INJECTION_CONCENTRATION,
        "time.cfd_step" => TIME_CFD_STEP,
        "time.dem_step" => TIME_DEM_STEP,
        "time.dem_step_max" => TIME_DEM_STEP_MAX,
        "time.rayleigh_fraction" => TIME_RAYLEIGH_FRACTION,
        "time.fracture_volumes" => TIME_FRACTURE_VOLUMES,
        "coupling.min_void_fraction" => COUPLING_MIN_VOID_FRACTION,
        "sealing.immobile_speed_fraction" => SEALING_IMMOBILE_SPEED_FRACTION,
        "sealing.immobile_hold_time" => SEALING_IMMOBILE_HOLD_TIME,
        "sealing.closed_coverage" => SEALING_CLOSED_COVERAGE,
        "sealing.pressure_rise_factor" => SEALING_PRESSURE_RISE_FACTOR,
        "output.sample_interval" => OUTPUT_SAMPLE_INTERVAL,
        "output.checkpoint_interval" => OUTPUT_CHECKPOINT_INTERVAL,
        "output.vtk_interval" => OUTPUT_VTK_INTERVAL,
        "output.field_interval" => OUTPUT_FIELD_INTERVAL,
        "external.timeout_s" => EXTERNAL_TIMEOUT_S,
        _ => return None,
    })
}

// The physical range of every property: no 1e-300, no 1e308, no NaN or infinity.
const FRACTURE_LENGTH: Limit = (
    1e-4,
    100.0,
    " m",
    "a fracture: lab cores to field fractures",
);
const FRACTURE_HEIGHT: Limit = (
    1e-4,
    100.0,
    " m",
    "a fracture: lab cores to field fractures",
);
const FRACTURE_INLET_WIDTH: Limit = (1e-5, 0.1, " m", "an aperture: 10 um to 10 cm");
const FRACTURE_OUTLET_WIDTH: Limit = (1e-5, 0.1, " m", "an aperture: 10 um to 10 cm");
const FRACTURE_INLET_CHANNEL_LENGTH: Limit = (0.0, 100.0, " m", "a channel");
const FLUID_DENSITY: Limit = (0.1, 3e4, " kg/m3", "gases to the densest liquids");
const FLUID_VISCOSITY: Limit = (1e-6, 1e3, " Pa s", "gases to pastes");
const FLUID_GRAVITY: Limit = (0.0, 100.0, " m/s2", "it points down -z");
const INLET_VELOCITY: Limit = (1e-6, 100.0, " m/s", "an injection velocity");
const INLET_RATE: Limit = (1e-15, 1e3, " m3/s", "a pump's rate");
const INLET_PRESSURE: Limit = (
    -1e9,
    1e9,
    " Pa",
    "a pressure difference, to 1 GPa either way",
);
const INLET_PRESSURE_RAMP: Limit = (0.0, 1e15, " Pa/s", "a pressure that rises or holds");
const PRESSURE_TEST_RAMP: Limit = (1e-3, 1e15, " Pa/s", "a rising pressure");
const PRESSURE_TEST_RESISTANCE_FRACTION: Limit =
    (1e-3, 0.999, "", "a fraction of the resistance at the start");
const PRESSURE_TEST_WINDOW: Limit = (1e-9, 10.0, " s", "an averaging window");
const PRESSURE_TEST_MAX_PRESSURE: Limit = (1.0, 1e10, " Pa", "a pressure to stop at");
const FRACTURE_WALL_YOUNGS_MODULUS: Limit = (1e4, 1.2e12, " Pa", "soft gels to diamond");
const FRACTURE_WALL_POISSON_RATIO: Limit = (0.0, 0.5, "", "Hertz-Mindlin's range");
const PARTICLES_DENSITY: Limit = (10.0, 3e4, " kg/m3", "hollow beads to tungsten");
const PARTICLES_DIAMETER: Limit = (1e-6, 0.1, " m", "a particle");
const CONDITIONS_TEMPERATURE: Limit = (
    -50.0,
    400.0,
    " degrees C",
    "a well, from permafrost to geothermal",
);
// 1 is one size (give `diameter`); 5 spans more than two decades between D10 and D90.
const PARTICLES_GEOMETRIC_SD: Limit = (1.0001, 5.0, "", "a size distribution's spread");
/// A truncated log-normal must keep this share of its volume inside its bounds.
const MIN_LOGNORMAL_MASS_INSIDE: f64 = 0.05;
const PARTICLES_YOUNGS_MODULUS: Limit = (1e4, 1.2e12, " Pa", "soft gels to diamond");
// Hertz-Mindlin (physics::contact) is finite over [0, 0.5]; 0.5 is incompressible.
const PARTICLES_POISSON_RATIO: Limit = (0.0, 0.5, "", "Hertz-Mindlin's range");
const PARTICLES_RESTITUTION: Limit = (1e-3, 1.0, "", "a restitution coefficient");
const PARTICLES_FRICTION: Limit = (0.0, 5.0, "", "a friction coefficient");
const PARTICLES_WALL_FRICTION: Limit = (0.0, 5.0, "", "a friction coefficient");
const PARTICLES_ROLLING_FRICTION: Limit = (0.0, 1.0, "", "a rolling friction coefficient");
const PARTICLES_SLEEP_SPEED: Limit = (0.0, 1.0, " m/s", "a speed at which a particle rests");
const PARTICLES_SLEEP_TIME: Limit = (0.0, 10.0, " s", "a time to hold calm");
const PARTICLES_WAKE_TOLERANCE: Limit = (1e-6, 1.0, "", "a fraction of the contact-force scale");
const PARTICLES_WAKE_FLUID_TOLERANCE: Limit = (1e-6, 10.0, "", "a fraction of the fluid force");
// The most the insertion delivers: random positions in the inlet channel, 30 tries each
// (tests/case_insertion_bound.rs).
const INJECTION_CONCENTRATION: Limit = (0.0, MAX_CONCENTRATION, "", "what the insertion delivers");
const TIME_CFD_STEP: Limit = (1e-9, 1.0, " s", "a CFD step");
const TIME_DEM_STEP_MAX: Limit = (1e-12, 1e-3, " s", "a DEM step");
const TIME_RAYLEIGH_FRACTION: Limit = (1e-3, 1.0, "", "a fraction of the Rayleigh time");
const TIME_FRACTURE_VOLUMES: Limit = (1e-3, 1e4, "", "fracture volumes injected");
const TIME_DEM_STEP: Limit = (1e-12, 1e-3, " s", "a DEM step");
const COUPLING_MIN_VOID_FRACTION: Limit = (1e-3, 0.99, "", "a void-fraction clamp");
const SEALING_IMMOBILE_SPEED_FRACTION: Limit = (1e-6, 1.0, "", "a fraction of the inlet velocity");
const SEALING_CLOSED_COVERAGE: Limit = (1e-3, 1.0, "", "a covered fraction");
const SEALING_IMMOBILE_HOLD_TIME: Limit = (0.0, 1e3, " s", "a hold time");
const SEALING_PRESSURE_RISE_FACTOR: Limit = (
    1e-3,
    1e6,
    "",
    "a multiple of the single-phase pressure difference",
);
const OUTPUT_SAMPLE_INTERVAL: Limit = (1e-9, 1e6, " s", "an interval");
const OUTPUT_CHECKPOINT_INTERVAL: Limit = (
    0.0,
    1e7,
    " s",
    "wall-clock seconds; 0 = only when stopped by a signal",
);
const OUTPUT_VTK_INTERVAL: Limit = (0.0, 1e6, " s", "an interval; 0 = first and last");
const OUTPUT_FIELD_INTERVAL: Limit = (1e-9, 1e6, " s", "an interval");
const EXTERNAL_TIMEOUT_S: Limit = (0.1, 86_400.0, " s", "a wait for an external program");

/// Cells along one axis: the product is bounded by the memory check.
const MAX_CELLS_PER_AXIS: usize = 1 << 20;
/// The shortest inlet channel, in particle diameters: the insertion zone
/// (`coupling::insertion`) is then at least one diameter long and a new particle lies wholly
/// in the channel. Shorter, the particles straddle the inlet and each insertion is a volume
/// source in the first cells (pressure swings).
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
    ck.within("fracture.length", f.length, FRACTURE_LENGTH)?;
    ck.within("fracture.height", f.height, FRACTURE_HEIGHT)?;
    ck.within("fracture.inlet_width", f.inlet_width, FRACTURE_INLET_WIDTH)?;
    ck.within(
        "fracture.outlet_width",
        f.outlet_width,
        FRACTURE_OUTLET_WIDTH,
    )?;
    ck.within(
        "fracture.inlet_channel_length",
        f.inlet_channel_length,
        FRACTURE_INLET_CHANNEL_LENGTH,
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

fn conditions(case: &Case, ck: &Checker) -> Check {
    use super::temperature::PropertyTable;
    if let Some(t) = case.conditions.temperature_c {
        ck.within("conditions.temperature_c", t, CONDITIONS_TEMPERATURE)?;
    }
    // Every row of a table in its key's range, not only the value read at this temperature:
    // a row out of range is a mistake the next temperature would meet.
    for (key, table) in &case.conditions.tables {
        // A component's key has the range of [particles]' key of the same name.
        let own = key
            .strip_prefix("particles.component.")
            .and_then(|r| r.rsplit_once('.'))
            .map(|(_, k)| k);
        let range = match own {
            Some("size_factor") => Some(components::SIZE_FACTOR),
            Some(k) => limit(&format!("particles.{k}")),
            None => limit(key),
        };
        let Some((lo, hi, unit, why)) = range else {
            continue;
        };
        let values: Vec<(f64, f64)> = match table {
            PropertyTable::Values(rows) => rows.iter().map(|r| (r[0], r[1])).collect(),
            PropertyTable::Factors {
                value,
                reference_c,
                factors,
            } => {
                let f0 =
                    super::temperature::interpolate(factors, *reference_c, false).unwrap_or(1.0);
                factors.iter().map(|r| (r[0], value * r[1] / f0)).collect()
            }
        };
        for (t, v) in values {
            if !(v.is_finite() && (lo..=hi).contains(&v)) {
                return Err(ck.error(
                    key,
                    format!("at {t} degrees C the table gives {v:e}, outside {lo:e} to {hi:e}{unit} ({why})"),
                ));
            }
        }
    }
    Ok(())
}

fn fluid(case: &Case, ck: &Checker) -> Check {
    let fl = &case.fluid;
    ck.within("fluid.density", fl.density, FLUID_DENSITY)?;
    ck.within("fluid.viscosity", fl.viscosity, FLUID_VISCOSITY)?;
    ck.within("fluid.gravity", fl.gravity, FLUID_GRAVITY)
}

fn inlet(case: &Case, ck: &Checker) -> Check {
    let i = &case.inlet;
    ck.within("inlet.velocity", i.velocity, INLET_VELOCITY)?;
    let mode = format!("{} is \"{}\"", ck.at("inlet.mode"), i.mode.as_str());
    let unused = |key: &str, set: bool, wants: &str| -> Check {
        if set {
            return Err(ck.error(
                key,
                format!("is set, but {mode}: set `inlet.mode = \"{wants}\"`, or leave it out"),
            ));
        }
        Ok(())
    };
    if i.mode != InletMode::Rate {
        unused("inlet.rate", i.rate != 0.0, "rate")?;
    }
    if i.mode != InletMode::Pressure {
        unused("inlet.pressure", i.pressure != 0.0, "pressure")?;
        unused("inlet.pressure_ramp", i.pressure_ramp != 0.0, "pressure")?;
        unused(
            "inlet.pressure_table",
            !i.pressure_table.is_empty(),
            "pressure",
        )?;
    }
    match i.mode {
        InletMode::Velocity => Ok(()),
        InletMode::Rate if i.rate == 0.0 => Err(ck.error(
            "inlet.rate",
            format!("is needed: {mode}; set the slurry volume rate in m3/s"),
        )),
        InletMode::Rate => ck.within("inlet.rate", i.rate, INLET_RATE),
        InletMode::Pressure if !i.pressure_table.is_empty() => {
            for key in ["inlet.pressure", "inlet.pressure_ramp"] {
                let set = if key == "inlet.pressure" {
                    i.pressure
                } else {
                    i.pressure_ramp
                };
                if set != 0.0 {
                    return Err(ck.error(
                        key,
                        format!(
                            "is set beside {}: give the pressure either as a table or as `pressure` and `pressure_ramp`",
                            ck.at("inlet.pressure_table")
                        ),
                    ));
                }
            }
            let mut last = f64::NEG_INFINITY;
            for (n, [t, p]) in i.pressure_table.iter().enumerate() {
                let row = n + 1;
                #[allow(clippy::neg_cmp_op_on_partial_ord)]
                if !(t.is_finite() && *t >= 0.0 && *t > last) {
                    return Err(ck.error(
                        "inlet.pressure_table",
                        format!(
                            "row {row}: time {t:e} s must be finite, not negative, and after the row before ({last:e} s): the table's times must increase"
                        ),
                    ));
                }
                last = *t;
                // `!(p > 0)` refuses a NaN as well.
                #[allow(clippy::neg_cmp_op_on_partial_ord)]
                if row == i.pressure_table.len() && !(*p > 0.0) {
                    return Err(ck.error(
                        "inlet.pressure_table",
                        format!("row {row}: the last pressure, {p:e} Pa, holds after the table and must be positive: without inflow the run never reaches `time.fracture_volumes`"),
                    ));
                }
                let (lo, hi, unit, why) = INLET_PRESSURE;
                if !(p.is_finite() && (lo..=hi).contains(p)) {
                    return Err(ck.error(
                        "inlet.pressure_table",
                        format!("row {row}: pressure {p:e} Pa must lie between {lo:e} and {hi:e}{unit} ({why})"),
                    ));
                }
            }
            Ok(())
        }
        InletMode::Pressure => {
            ck.within("inlet.pressure", i.pressure, INLET_PRESSURE)?;
            ck.within("inlet.pressure_ramp", i.pressure_ramp, INLET_PRESSURE_RAMP)?;
            if i.pressure <= 0.0 && i.pressure_ramp == 0.0 {
                return Err(ck.error(
                    "inlet.pressure",
                    format!("is {:e} Pa with no ramp and no table ({mode}): the inlet drives no flow in, and the run would never reach `time.fracture_volumes`; set a positive `inlet.pressure`, an `inlet.pressure_ramp` or an `inlet.pressure_table`", i.pressure),
                ));
            }
            Ok(())
        }
    }
}

fn pressure_test(case: &Case, ck: &Checker) -> Check {
    let t = &case.pressure_test;
    ck.within("pressure_test.ramp", t.ramp, PRESSURE_TEST_RAMP)?;
    ck.within(
        "pressure_test.resistance_fraction",
        t.resistance_fraction,
        PRESSURE_TEST_RESISTANCE_FRACTION,
    )?;
    ck.within("pressure_test.window", t.window, PRESSURE_TEST_WINDOW)?;
    ck.within(
        "pressure_test.max_pressure",
        t.max_pressure,
        PRESSURE_TEST_MAX_PRESSURE,
    )?;
    if t.enabled && case.injection.concentration == 0.0 {
        return Err(ck.error(
            "pressure_test.enabled",
            format!(
                "no particles are injected ({} = 0): there is no seal to test",
                ck.at("injection.concentration")
            ),
        ));
    }
    Ok(())
}

fn particles(case: &Case, ck: &Checker) -> Check {
    let p = &case.particles;
    ck.within("particles.density", p.density, PARTICLES_DENSITY)?;
    sizes(p, ck)?;
    ck.within(
        "particles.youngs_modulus",
        p.youngs_modulus,
        PARTICLES_YOUNGS_MODULUS,
    )?;
    ck.within(
        "particles.poisson_ratio",
        p.poisson_ratio,
        PARTICLES_POISSON_RATIO,
    )?;
    ck.within(
        "particles.restitution",
        p.restitution,
        PARTICLES_RESTITUTION,
    )?;
    ck.within("particles.friction", p.friction, PARTICLES_FRICTION)?;
    ck.within(
        "particles.wall_friction",
        p.wall_friction,
        PARTICLES_WALL_FRICTION,
    )?;
    ck.within(
        "particles.rolling_friction",
        p.rolling_friction,
        PARTICLES_ROLLING_FRICTION,
    )?;
    ck.within(
        "particles.sleep_speed",
        p.sleep_speed,
        PARTICLES_SLEEP_SPEED,
    )?;
    ck.within("particles.sleep_time", p.sleep_time, PARTICLES_SLEEP_TIME)?;
    ck.within(
        "particles.wake_tolerance",
        p.wake_tolerance,
        PARTICLES_WAKE_TOLERANCE,
    )?;
    ck.within(
        "particles.wake_fluid_tolerance",
        p.wake_fluid_tolerance,
        PARTICLES_WAKE_FLUID_TOLERANCE,
    )
}

fn injection(case: &Case, ck: &Checker) -> Check {
    ck.within(
        "injection.concentration",
        case.injection.concentration,
        INJECTION_CONCENTRATION,
    )
}

fn time(case: &Case, ck: &Checker) -> Check {
    let t = &case.time;
    ck.within("time.cfd_step", t.cfd_step, TIME_CFD_STEP)?;
    ck.within("time.dem_step_max", t.dem_step_max, TIME_DEM_STEP_MAX)?;
    ck.within(
        "time.rayleigh_fraction",
        t.rayleigh_fraction,
        TIME_RAYLEIGH_FRACTION,
    )?;
    ck.within(
        "time.fracture_volumes",
        t.fracture_volumes,
        TIME_FRACTURE_VOLUMES,
    )?;
    if let DemStep::Fixed(dt) = t.dem_step {
        fixed_dem_step(case, ck, dt)?;
    }
    Ok(())
}

/// The size distribution's keys: those of its kind set and in range, those of the other
/// kinds left out.
fn sizes(p: &super::Particles, ck: &Checker) -> Check {
    use super::SizeKind;
    let kind = format!(
        "{} is \"{}\"",
        ck.at("particles.size_distribution"),
        p.size_distribution.as_str()
    );
    let keys_of = |k: SizeKind| -> &'static [&'static str] {
        match k {
            SizeKind::Monodisperse => &["particles.diameter"],
            SizeKind::Discrete => &["particles.diameters", "particles.volume_fractions"],
            SizeKind::Lognormal => &[
                "particles.d50",
                "particles.geometric_sd",
                "particles.d_min",
                "particles.d_max",
            ],
        }
    };
    for other in [
        SizeKind::Monodisperse,
        SizeKind::Discrete,
        SizeKind::Lognormal,
    ] {
        if other == p.size_distribution {
            continue;
        }
        for key in keys_of(other) {
            if ck.sets(key) {
                return Err(ck.error(
                    key,
                    format!(
                        "is set, but {kind}: set `particles.size_distribution = \"{}\"`, or leave it out",
                        other.as_str()
                    ),
                ));
            }
        }
    }
    match p.size_distribution {
        SizeKind::Monodisperse => ck.within("particles.diameter", p.diameter, PARTICLES_DIAMETER),
        SizeKind::Discrete => {
            let (d, f) = (&p.diameters, &p.volume_fractions);
            if d.is_empty() {
                return Err(ck.error(
                    "particles.diameters",
                    format!("is needed: {kind}; list the diameters in m"),
                ));
            }
            if f.len() != d.len() {
                return Err(ck.error(
                    "particles.volume_fractions",
                    format!(
                        "lists {} fractions for the {} diameters of {}: give one volume fraction per diameter",
                        f.len(),
                        d.len(),
                        ck.at("particles.diameters")
                    ),
                ));
            }
            let (lo, hi, unit, why) = PARTICLES_DIAMETER;
            for (n, x) in d.iter().enumerate() {
                if !(x.is_finite() && (lo..=hi).contains(x)) {
                    return Err(ck.error(
                        "particles.diameters",
                        format!(
                            "entry {}: {x:e} must lie between {lo:e} and {hi:e}{unit} ({why})",
                            n + 1
                        ),
                    ));
                }
                if d[..n].contains(x) {
                    return Err(ck.error(
                        "particles.diameters",
                        format!("entry {}: {x:e} m is listed twice; give each diameter once with its whole fraction", n + 1),
                    ));
                }
            }
            for (n, x) in f.iter().enumerate() {
                // `!(x > 0)` refuses a NaN as well.
                #[allow(clippy::neg_cmp_op_on_partial_ord)]
                if !(x.is_finite() && *x > 0.0) {
                    return Err(ck.error(
                        "particles.volume_fractions",
                        format!("entry {}: {x:e} must be a positive fraction of the solid volume (leave a size out instead of giving it 0)", n + 1),
                    ));
                }
            }
            let total: f64 = f.iter().sum();
            if (total - 1.0).abs() > 1e-6 {
                return Err(ck.error(
                    "particles.volume_fractions",
                    format!("sum to {total}, not 1: they are fractions of the solid volume"),
                ));
            }
            Ok(())
        }
        SizeKind::Lognormal => {
            for key in keys_of(SizeKind::Lognormal) {
                if !ck.sets(key) {
                    return Err(ck.error(
                        key,
                        format!("is needed: {kind}, which takes `d50`, `geometric_sd`, `d_min` and `d_max`"),
                    ));
                }
            }
            ck.within("particles.d50", p.d50, PARTICLES_DIAMETER)?;
            ck.within("particles.d_min", p.d_min, PARTICLES_DIAMETER)?;
            ck.within("particles.d_max", p.d_max, PARTICLES_DIAMETER)?;
            ck.within(
                "particles.geometric_sd",
                p.geometric_sd,
                PARTICLES_GEOMETRIC_SD,
            )?;
            #[allow(clippy::neg_cmp_op_on_partial_ord)]
            if !(p.d_min < p.d50 && p.d50 < p.d_max) {
                return Err(ck.error(
                    "particles.d50",
                    format!(
                        "{:e} m must lie between {} ({:e} m) and {} ({:e} m)",
                        p.d50,
                        ck.at("particles.d_min"),
                        p.d_min,
                        ck.at("particles.d_max"),
                        p.d_max
                    ),
                ));
            }
            let inside = p.sizes().mass_inside_bounds();
            if inside < MIN_LOGNORMAL_MASS_INSIDE {
                return Err(ck.error(
                    "particles.d_min",
                    format!(
                        "the bounds {} and {} keep {:.2} % of the log-normal's volume (under {:.0} %): the distribution drawn would not be the one given; widen them",
                        ck.at("particles.d_min"),
                        ck.at("particles.d_max"),
                        100.0 * inside,
                        100.0 * MIN_LOGNORMAL_MASS_INSIDE
                    ),
                ));
            }
            Ok(())
        }
    }
}

/// An explicit DEM step: below the Rayleigh time and the CFD step.
fn fixed_dem_step(case: &Case, ck: &Checker, dt: f64) -> Check {
    ck.within("time.dem_step", dt, TIME_DEM_STEP)?;
    let p = &case.particles;
    // The smallest particles have the shortest Rayleigh time.
    let t_r = p
        .component_views()
        .iter()
        .map(|v| v.material().rayleigh_time(0.5 * v.smallest_diameter()))
        .fold(f64::INFINITY, f64::min);
    if dt > t_r {
        return Err(ck.error(
            "time.dem_step",
            format!(
                "{dt} s is {:.0} % of the Rayleigh time {t_r:.3e} s ({}); a step above 100 % is unstable",
                100.0 * dt / t_r,
                ck.refs(&[p.smallest_key(), "particles.youngs_modulus", "particles.density", "particles.poisson_ratio"])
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
    ck.within(
        "coupling.min_void_fraction",
        eps,
        COUPLING_MIN_VOID_FRACTION,
    )
}

fn sealing(case: &Case, ck: &Checker) -> Check {
    let s = &case.sealing;
    ck.within(
        "sealing.immobile_speed_fraction",
        s.immobile_speed_fraction,
        SEALING_IMMOBILE_SPEED_FRACTION,
    )?;
    ck.within(
        "sealing.closed_coverage",
        s.closed_coverage,
        SEALING_CLOSED_COVERAGE,
    )?;
    ck.within(
        "sealing.immobile_hold_time",
        s.immobile_hold_time,
        SEALING_IMMOBILE_HOLD_TIME,
    )?;
    ck.within(
        "sealing.pressure_rise_factor",
        s.pressure_rise_factor,
        SEALING_PRESSURE_RISE_FACTOR,
    )
}

fn output(case: &Case, ck: &Checker) -> Check {
    let o = &case.output;
    ck.within(
        "output.sample_interval",
        o.sample_interval,
        OUTPUT_SAMPLE_INTERVAL,
    )?;
    ck.within("output.vtk_interval", o.vtk_interval, OUTPUT_VTK_INTERVAL)?;
    ck.within(
        "output.field_interval",
        o.field_interval,
        OUTPUT_FIELD_INTERVAL,
    )?;
    ck.within(
        "output.checkpoint_interval",
        o.checkpoint_interval,
        OUTPUT_CHECKPOINT_INTERVAL,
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
    ck.within(
        "external.timeout_s",
        case.external.timeout_s,
        EXTERNAL_TIMEOUT_S,
    )?;
    for (key, n) in [
        (
            "external.liggghts_processes",
            case.external.liggghts_processes,
        ),
        (
            "external.openfoam_processes",
            case.external.openfoam_processes,
        ),
    ] {
        if !(1..=4096).contains(&n) {
            return Err(ck.error(key, format!("must be 1 to 4096 MPI ranks, got {n}")));
        }
    }
    Ok(())
}

/// The particle fits the inlet channel: its aperture, the fracture height, the channel length.
fn particle_fits(case: &Case, ck: &Checker) -> Check {
    // The largest particle must fit.
    let (f, d) = (&case.fracture, case.particles.largest_diameter());
    let key = case.particles.largest_key();
    if d > f.inlet_width {
        return Err(ck.error(
            key,
            format!(
                "a particle of {d} m does not fit the inlet channel of aperture {} m ({})",
                f.inlet_width,
                ck.at("fracture.inlet_width")
            ),
        ));
    }
    if d >= f.height {
        return Err(ck.error(
            key,
            format!("a particle of {d} m is not below the fracture height {} m ({}): none can be inserted", f.height, ck.at("fracture.height")),
        ));
    }
    if f.inlet_channel_length < MIN_CHANNEL_DIAMETERS * d {
        return Err(ck.error(
            "fracture.inlet_channel_length",
            format!(
                "{} m is {:.2} particle diameters ({}); the insertion needs at least {MIN_CHANNEL_DIAMETERS}, or each insertion is a volume source in the first cells",
                f.inlet_channel_length, f.inlet_channel_length / d, ck.at(key)
            ),
        ));
    }
    Ok(())
}

/// The CFD step against the mesh's Courant number and the fracture volume; step counts that fit.
// `!(x <= max)` fails a NaN as well, which `x > max` would pass.
#[allow(clippy::neg_cmp_op_on_partial_ord)]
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

pub mod components;
#[cfg(test)]
mod meaningless_cases;
