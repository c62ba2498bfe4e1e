//! Every key of a case file, defined once: its unit and meaning. Its default comes from
//! [`Case::default`] and its range from the check that validates it, so `fracseal explain KEY`
//! never drifts from what a case does; a test checks that every key a case writes is here.

use super::Case;

/// One case key: dotted name, unit ("-" for none), meaning.
#[derive(Debug, Clone, Copy)]
pub struct CaseKey {
    pub name: &'static str,
    pub unit: &'static str,
    pub meaning: &'static str,
}

const fn k(name: &'static str, unit: &'static str, meaning: &'static str) -> CaseKey {
    CaseKey {
        name,
        unit,
        meaning,
    }
}

/// Every key of a case file, in the order a resolved case lists them.
#[rustfmt::skip]
pub const CASE_KEYS: &[CaseKey] = &[
    k("title", "-", "a name for the case, carried into the results"),
    k("conditions.temperature_c", "degC", "downhole temperature: a property given as a table [[degC, value], ...] (fluid density and viscosity, particle density, moduli, restitution, frictions) is read here (docs/case-files.md); unset: every property is its number"),
    k("conditions.size_factor", "[degC, -]", "the particle sizes downhole over the sizes as made, against temperature (size degradation); empty: 1"),
    k("fracture.length", "m", "length of the wedge along the flow"),
    k("fracture.height", "m", "height of the wedge (vertical, z)"),
    k("fracture.inlet_width", "m", "aperture at the inlet, W_fi"),
    k("fracture.outlet_width", "m", "aperture at the outlet"),
    k("fracture.inlet_channel_length", "m", "straight inlet channel upstream of the fracture, where particles are inserted; its aperture is the inlet width"),
    k("fracture.wall_youngs_modulus", "Pa", "the walls' Young's modulus (unset: particles.youngs_modulus, the particles' own material)"),
    k("fracture.wall_poisson_ratio", "-", "the walls' Poisson's ratio (unset: particles.poisson_ratio)"),
    k("mesh.nx", "-", "cells along the fracture length"),
    k("mesh.ny", "-", "cells across the aperture"),
    k("mesh.nz", "-", "cells along the height"),
    k("fluid.density", "kg/m3", "fluid density (the paper's table says kg/cm3; it means kg/m3)"),
    k("fluid.viscosity", "Pa s", "dynamic viscosity (the paper's temperature lever)"),
    k("fluid.gravity", "m/s2", "gravitational acceleration, down -z"),
    k("inlet.mode", "-", "what the inlet fixes: \"velocity\" (CFDEM's and the paper's), \"rate\" (a pump's slurry rate) or \"pressure\" (docs/case-files.md)"),
    k("inlet.velocity", "m/s", "interstitial fluid velocity at the inlet, along x (mode velocity; in mode pressure only the estimates' expected velocity)"),
    k("inlet.rate", "m3/s", "slurry volume rate, fluid and particles (mode rate): the inlet velocity is set each step to (1 - c) rate / (eps A)"),
    k("inlet.pressure", "Pa", "inlet dynamic pressure over the outlet's (mode pressure): the constant, or the ramp's start"),
    k("inlet.pressure_ramp", "Pa/s", "rise of the inlet pressure (mode pressure); 0 = constant"),
    k("inlet.pressure_table", "[s, Pa]", "inlet pressure against time, rows [t, p] with t increasing, linear between rows, the last held (mode pressure; instead of pressure and pressure_ramp)"),
    k("particles.density", "kg/m3", "particle density"),
    k("particles.size_distribution", "-", "how the sizes are given: \"monodisperse\" (diameter), \"discrete\" (diameters, volume_fractions) or \"lognormal\" (d50, geometric_sd, d_min, d_max); by volume, drawn by count (docs/case-files.md)"),
    k("particles.diameter", "m", "particle diameter (size_distribution monodisperse)"),
    k("particles.diameters", "m", "the diameters of a discrete distribution"),
    k("particles.volume_fractions", "-", "each diameter's fraction of the solid volume, summing to 1 (discrete)"),
    k("particles.d50", "m", "median diameter by volume of a log-normal distribution"),
    k("particles.geometric_sd", "-", "geometric standard deviation of the log-normal, D84/D50 (> 1)"),
    k("particles.d_min", "m", "smallest diameter: the log-normal is truncated here"),
    k("particles.d_max", "m", "largest diameter: the log-normal is truncated here"),
    k("particles.youngs_modulus", "Pa", "Young's modulus E (Hertz-Mindlin)"),
    k("particles.poisson_ratio", "-", "Poisson's ratio"),
    k("particles.restitution", "-", "coefficient of restitution"),
    k("particles.friction", "-", "particle-particle friction coefficient"),
    k("particles.wall_friction", "-", "particle-wall friction coefficient"),
    k("particles.rolling_friction", "-", "rolling friction coefficient (constant torque); 0 = off"),
    k("particles.component", "-", "a blend's components, [[particles.component]] tables: name, volume_fraction (of the solids, summing to 1), and any material or size key of [particles] plus size_factor; a key left out is [particles]' (docs/case-files.md); set one as particles.component.NAME.KEY"),
    k("particles.pair", "-", "[[particles.pair]] tables: components = [A, B] (or [A, \"wall\"]) and the pair's friction, restitution, rolling_friction; pairs not listed take the mean of the two components' own values"),
    k("particles.sleep", "-", "resting particles sleep (native DEM only; docs/case-files.md)"),
    k("particles.sleep_speed", "m/s", "a particle is still while its speed, and its spin times its radius, are under this"),
    k("particles.sleep_time", "s", "how long a particle stays calm before it sleeps"),
    k("particles.wake_tolerance", "-", "a sleeper wakes when its contact force moves by more than this times its contact-force scale; a calm particle's net force must be under it too"),
    k("particles.wake_fluid_tolerance", "-", "a sleeper wakes when the fluid's force on it moves by more than this fraction of its value at sleep"),
    k("particles.sleep_near_limit", "-", "a calm particle with a contact above 0.9 of its Coulomb limit: \"awake\" keeps it awake, \"margin\" lets it sleep and wake when its load moves by the margin left to the limit (at least 1 %)"),
    k("injection.concentration", "-", "particle volume concentration of the slurry, V_p / (V_p + V_f); 0 = single phase"),
    k("injection.seed", "-", "seed of the random insertion positions"),
    k("time.cfd_step", "s", "CFD step; the phases couple every CFD step"),
    k("time.dem_step", "s", "DEM step: \"auto\" (Rayleigh and Hertz limits, under dem_step_max) or seconds"),
    k("time.dem_step_max", "s", "upper bound of the automatic DEM step (the paper's 1e-7 s)"),
    k("time.rayleigh_fraction", "-", "largest automatic DEM step as a fraction of the Rayleigh time"),
    k("time.fracture_volumes", "V_frac", "end of the run: fracture volumes of slurry injected"),
    k("pressure_test.enabled", "-", "after the injection, test the seal: clean fluid at a rising inlet pressure until it fails (docs/case-files.md)"),
    k("pressure_test.ramp", "Pa/s", "rise of the inlet pressure during the test"),
    k("pressure_test.resistance_fraction", "-", "the seal has failed once its hydraulic resistance falls under this fraction of its value at the start"),
    k("pressure_test.window", "s", "averaging window of the resistance during the test"),
    k("pressure_test.max_pressure", "Pa", "the test ends with the seal holding at this inlet pressure"),
    k("coupling.void_fraction", "-", "void-fraction model: \"divided\" or \"centre\""),
    k("coupling.min_void_fraction", "-", "lower clamp of the void fraction"),
    k("coupling.drag_law", "-", "drag law: \"difelice\" (the paper's) or \"gidaspow\""),
    k("coupling.undisturbed_velocity", "-", "correct the fluid velocity at a particle for its own disturbance (dilute flows)"),
    k("coupling.fluid_at_particle", "-", "\"cell\" or \"interpolated\": what a particle samples of the fluid, and where its drag goes"),
    k("sealing.immobile_speed_fraction", "-", "a particle is slow under this fraction of the inlet velocity"),
    k("sealing.immobile_hold_time", "s", "and immobile after staying slow this long"),
    k("sealing.closed_coverage", "-", "share of every z-band of a slice that immobile particles must cover to close it"),
    k("sealing.pressure_rise_factor", "-", "sealed needs the final pressure difference above this multiple of the single-phase one"),
    k("output.sample_interval", "s", "simulated time between time-series rows"),
    k("output.vtk_interval", "s", "simulated time between VTK snapshots; 0 = the first and last"),
    k("output.side_views", "-", "side views in side-view.svg"),
    k("output.field_interval", "s", "simulated time between an external fluid solver's full field outputs"),
    k("output.checkpoint_interval", "s", "wall-clock seconds between checkpoints; 0 = only on a signal"),
    k("output.side_view_colour", "-", "what colours side-view.svg's particles: \"speed\" (the paper's figures) or \"component\" (a blend's components, one colour each)"),
    k("external.timeout_s", "s", "longest wait for an answer from OpenFOAM or LIGGGHTS"),
    k("external.liggghts_processes", "-", "MPI ranks of LIGGGHTS; 1 = without MPI"),
    k("external.openfoam_processes", "-", "MPI ranks of the OpenFOAM solver; more than 1 decomposes the case"),
];

/// Short names of the keys a study varies, as an axis or a heading reads them ("particle
/// friction"); [`label`] falls back to the dotted key for the rest.
#[rustfmt::skip]
const LABELS: &[(&str, &str)] = &[
    ("fracture.length", "fracture length"),
    ("fracture.height", "fracture height"),
    ("fracture.inlet_width", "inlet aperture W_fi"),
    ("fracture.outlet_width", "outlet aperture"),
    ("mesh.nx", "cells along x"),
    ("mesh.nz", "cells along z"),
    ("fluid.density", "fluid density"),
    ("fluid.viscosity", "fluid viscosity"),
    ("inlet.velocity", "inlet velocity"),
    ("particles.density", "particle density"),
    ("particles.diameter", "particle diameter"),
    ("particles.d50", "D50 by volume"),
    ("particles.d_min", "smallest diameter"),
    ("particles.d_max", "largest diameter"),
    ("particles.geometric_sd", "geometric standard deviation"),
    ("conditions.temperature_c", "downhole temperature"),
    ("particles.youngs_modulus", "Young's modulus"),
    ("particles.poisson_ratio", "Poisson's ratio"),
    ("particles.restitution", "restitution"),
    ("particles.friction", "particle friction"),
    ("particles.wall_friction", "wall friction"),
    ("particles.rolling_friction", "rolling friction"),
    ("injection.concentration", "particle concentration"),
    ("injection.seed", "seed"),
    ("time.cfd_step", "CFD step"),
    ("time.dem_step", "DEM step"),
    ("time.fracture_volumes", "injected fracture volumes"),
    ("coupling.min_void_fraction", "minimum void fraction"),
    ("coupling.drag_law", "drag law"),
];

/// The short name of the key `name` with its unit ("fluid viscosity (Pa s)"); the dotted key
/// where it has none.
pub fn label(name: &str) -> String {
    let base = LABELS
        .iter()
        .find(|(k, _)| *k == name)
        .map_or(name, |(_, l)| l);
    match case_key(name).map(|k| k.unit) {
        Some(u) if u != "-" => format!("{base} ({u})"),
        _ => base.to_string(),
    }
}

/// The name of a sweep's `[vary]` label (keys joined by `+`, varied together): one key's
/// [`label`]; keys sharing their last word and unit joined before it ("particles.friction+
/// particles.wall_friction": "particle and wall friction"); otherwise the labels joined by
/// " and ".
pub fn vary_label(vary: &str) -> String {
    let keys: Vec<&str> = vary.split('+').map(str::trim).collect();
    if keys.len() == 1 {
        return label(keys[0]);
    }
    let names: Vec<&str> = keys
        .iter()
        .map(|k| LABELS.iter().find(|(n, _)| n == k).map_or(*k, |(_, l)| l))
        .collect();
    let units: Vec<&str> = keys
        .iter()
        .map(|k| case_key(k).map_or("-", |c| c.unit))
        .collect();
    let last = |n: &str| {
        n.rsplit_once(' ')
            .map(|(a, b)| (a.to_string(), b.to_string()))
    };
    let split: Vec<Option<(String, String)>> = names.iter().map(|n| last(n)).collect();
    let same_unit = units.iter().all(|u| *u == units[0]);
    let unit = if same_unit && units[0] != "-" {
        format!(" ({})", units[0])
    } else {
        String::new()
    };
    if same_unit && split.iter().all(|s| s.is_some()) {
        let parts: Vec<(String, String)> = split.into_iter().flatten().collect();
        if parts.iter().all(|p| p.1 == parts[0].1) {
            let heads: Vec<&str> = parts.iter().map(|p| p.0.as_str()).collect();
            return format!("{} {}{unit}", and_list(&heads), parts[0].1);
        }
    }
    let labels: Vec<String> = keys.iter().map(|k| label(k)).collect();
    let refs: Vec<&str> = labels.iter().map(String::as_str).collect();
    and_list(&refs)
}

/// "a", "a and b", "a, b and c".
fn and_list(items: &[&str]) -> String {
    match items {
        [] => String::new(),
        [a] => a.to_string(),
        [init @ .., last] => format!("{} and {last}", init.join(", ")),
    }
}

/// The key called `name`.
pub fn case_key(name: &str) -> Option<&'static CaseKey> {
    CASE_KEYS.iter().find(|k| k.name == name)
}

/// Every key a resolved case writes, dotted, in its order.
fn written_keys(case: &Case) -> Vec<(String, toml::Value)> {
    // Every key, those a resolved case leaves out too (`Case::to_toml`): the other kinds of
    // size distribution, an unset `[conditions]`.
    let text = toml::to_string_pretty(case).expect("a case always serialises");
    let mut t: toml::Table = toml::from_str(&text).expect("a case reads back");
    if !t.contains_key("conditions") {
        if let Some(c) = Case::schema().get("conditions") {
            t.insert("conditions".into(), c.clone());
        }
    }
    let mut out = Vec::new();
    for (section, v) in t {
        match v {
            toml::Value::Table(inner) => {
                for (key, v) in inner {
                    out.push((format!("{section}.{key}"), v));
                }
            }
            v => out.push((section, v)),
        }
    }
    out
}

/// The default of `name` (the paper's baseline), as TOML text.
/// None for a key with no default of its own: those of the other kinds of size distribution
/// (a log-normal needs its d50, ...) and `[conditions]` (unset by default).
pub fn default_of(name: &str) -> Option<String> {
    let no_default = name.starts_with("conditions.")
        || name.strip_prefix("particles.").is_some_and(|k| {
            k != "size_distribution" && Case::default().particles.unused_size_keys().contains(&k)
        });
    if no_default {
        return None;
    }
    written_keys(&Case::default())
        .into_iter()
        .find(|(k, _)| k == name)
        .map(|(_, v)| v.to_string())
}

/// The range `name` is checked against, as text ("lo to hi unit: what the range is").
pub fn range_of(name: &str) -> Option<String> {
    let (lo, hi, unit, why) = super::validate::limit(name)?;
    Some(format!("{lo:e} to {hi:e}{unit} ({why})"))
}

/// The table of case keys in docs/case-keys.md (Markdown): key, unit, default, checked range, meaning.
pub fn markdown() -> String {
    let mut out =
        String::from("| key | unit | default | range | meaning |\n|---|---|---|---|---|\n");
    for key in CASE_KEYS {
        let cell = |s: Option<String>| s.map_or_else(|| "-".to_string(), |s| s.replace('|', "\\|"));
        out.push_str(&format!(
            "| `{}` | {} | {} | {} | {} |\n",
            key.name,
            key.unit,
            cell(default_of(key.name).map(|d| format!("`{d}`"))),
            cell(range_of(key.name)),
            key.meaning.replace('|', "\\|"),
        ));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn labels_read_as_names_with_units() {
        assert_eq!(label("fluid.viscosity"), "fluid viscosity (Pa s)");
        assert_eq!(label("particles.friction"), "particle friction");
        assert_eq!(label("output.side_views"), "output.side_views");
        assert_eq!(
            vary_label("particles.friction+particles.wall_friction"),
            "particle and wall friction"
        );
        assert_eq!(
            vary_label("fracture.length+mesh.nx"),
            "fracture length (m) and cells along x"
        );
        assert_eq!(
            vary_label("fracture.inlet_width+fracture.outlet_width"),
            "inlet aperture W_fi (m) and outlet aperture (m)"
        );
        // Every label names a key that exists.
        for (k, _) in LABELS {
            assert!(case_key(k).is_some(), "{k}");
        }
    }

    #[test]
    fn the_documented_case_key_table_is_the_generated_one() {
        let doc = include_str!("../../docs/case-keys.md");
        assert!(
            doc.contains(&markdown()),
            "docs/case-keys.md's table of case keys is stale: regenerate it with `fracseal explain --cases --markdown`"
        );
        assert_eq!(markdown().lines().count(), CASE_KEYS.len() + 2);
    }

    #[test]
    fn every_key_a_case_writes_is_defined_once() {
        // The default case, and a case with the keys a default case leaves out (a blend's
        // components and pairs, the walls' material, a side view by component, near-limit
        // sleepers).
        let full = Case::from_toml(
            "[fracture]\nwall_youngs_modulus = 3e10\nwall_poisson_ratio = 0.25\n[output]\nside_view_colour = \"component\"\n[particles]\nsleep_near_limit = \"margin\"\n[[particles.component]]\nname = \"a\"\nvolume_fraction = 1.0\n[[particles.pair]]\ncomponents = [\"a\", \"wall\"]\nfriction = 0.3\n",
            "t",
        )
        .unwrap();
        let mut written: Vec<String> = written_keys(&Case::default())
            .into_iter()
            .chain(written_keys(&full))
            .map(|(k, _)| k)
            .collect();
        written.sort();
        written.dedup();
        let defined: Vec<&str> = CASE_KEYS.iter().map(|k| k.name).collect();
        let mut a = written.clone();
        a.sort();
        let mut b: Vec<String> = defined.iter().map(|s| s.to_string()).collect();
        b.sort();
        assert_eq!(a, b, "case keys written and defined differ");
        assert!(default_of("particles.sleep_speed").is_some());
        assert!(range_of("fluid.viscosity").unwrap().contains("Pa s"));
    }
}
