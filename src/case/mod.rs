//! The case file: TOML read with serde into typed structs.
//!
//! Every section and key has the paper's baseline as its default (Table 3 and section 3.3), so
//! an empty file is the baseline case. Unknown keys and wrong types are errors from the parser
//! (with the line); values out of range are errors from [`Case::validate`], which names the key
//! and finds its line in the file text. SI units everywhere.

mod derived;
pub mod keys;
pub mod locate;
mod overrides;
mod validate;

pub use derived::{Derived, Warning};
pub use overrides::{parse_value, Override};

use serde::{Deserialize, Serialize};
use std::path::Path;

/// An error in a case file, naming the key (as `section.key`) and its line where known.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{file}{}: `{key}`: {message}", line.map(|l| format!(":{l}")).unwrap_or_default())]
pub struct CaseError {
    /// The file the case came from ("<string>" for text).
    pub file: String,
    /// `section.key`, for example `fluid.viscosity`.
    pub key: String,
    /// 1-based line of the key in the file, where it is set there.
    pub line: Option<usize>,
    pub message: String,
}

/// The whole case.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
pub struct Case {
    /// Free text shown in reports.
    pub title: String,
    pub fracture: Fracture,
    pub mesh: MeshSpec,
    pub fluid: Fluid,
    pub inlet: Inlet,
    pub particles: Particles,
    pub injection: Injection,
    pub time: Time,
    pub coupling: Coupling,
    pub sealing: SealingCriteria,
    pub output: Output,
    pub external: External,
}

/// The wedge fracture (paper Fig. 2). x runs along the fracture from the inlet, y across the
/// aperture, z up the height. The wedge is symmetric about the mid-plane y = 0: both faces
/// lean in by half the taper. (Single-phase pressure drops agree to 1e-5 with a one-flat-face
/// wedge; every backend gets this same shape.)
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Fracture {
    /// Length along the flow, m.
    pub length: f64,
    /// Height (vertical), m.
    pub height: f64,
    /// Aperture at the inlet W_fi, m.
    pub inlet_width: f64,
    /// Aperture at the outlet, m.
    pub outlet_width: f64,
    /// Length of the straight inlet channel upstream of the fracture entrance, where the
    /// coupler inserts particles, m. Its aperture is the inlet width.
    pub inlet_channel_length: f64,
}

impl Default for Fracture {
    fn default() -> Self {
        Fracture {
            length: 0.1,
            height: 0.0254,
            inlet_width: 1.0e-3,
            outlet_width: 0.34e-3,
            inlet_channel_length: 2.0e-3,
        }
    }
}

impl Fracture {
    /// Aperture w(x) of the linear wedge, m.
    pub fn aperture(&self, x: f64) -> f64 {
        self.inlet_width + (self.outlet_width - self.inlet_width) * (x / self.length)
    }
    /// V_fracture = L H (w_in + w_out) / 2.
    pub fn volume(&self) -> f64 {
        self.length * self.height * 0.5 * (self.inlet_width + self.outlet_width)
    }
    /// Inlet cross-section area W_fi H.
    pub fn inlet_area(&self) -> f64 {
        self.inlet_width * self.height
    }
}

/// The structured hex mesh of the fracture: nx along, ny across the aperture, nz up.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MeshSpec {
    pub nx: usize,
    pub ny: usize,
    pub nz: usize,
}

impl Default for MeshSpec {
    fn default() -> Self {
        MeshSpec {
            nx: 50,
            ny: 1,
            nz: 13,
        }
    }
}

/// The drilling fluid: Newtonian, laminar, incompressible.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Fluid {
    /// Density, kg/m3 (the paper's table says kg/cm3; it means kg/m3).
    pub density: f64,
    /// Dynamic viscosity, Pa s.
    pub viscosity: f64,
    /// Gravitational acceleration, m/s2, pointing down the fracture height (-z).
    pub gravity: f64,
}

impl Default for Fluid {
    fn default() -> Self {
        Fluid {
            density: 1700.0,
            viscosity: 0.01,
            gravity: 9.81,
        }
    }
}

/// The inlet: a fixed interstitial velocity along the fracture, void fraction zeroGradient.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Inlet {
    /// Interstitial velocity along x, m/s.
    pub velocity: f64,
}

impl Default for Inlet {
    fn default() -> Self {
        Inlet { velocity: 1.0 }
    }
}

/// The LCM particles: monodisperse spheres of one material.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Particles {
    /// Density, kg/m3.
    pub density: f64,
    /// Diameter, m (baseline 0.33 W_fi).
    pub diameter: f64,
    /// Young's modulus E, Pa.
    pub youngs_modulus: f64,
    /// Poisson's ratio.
    pub poisson_ratio: f64,
    /// Coefficient of restitution.
    pub restitution: f64,
    /// Particle-particle friction coefficient.
    pub friction: f64,
    /// Particle-wall friction coefficient.
    pub wall_friction: f64,
    /// Rolling friction coefficient (the paper's T_r); 0 = off.
    pub rolling_friction: f64,
    /// Resting particles sleep (native DEM only; DESIGN.md section 7): their contacts with
    /// other sleeping particles are held at their value at rest instead of recomputed.
    pub sleep: bool,
    /// A particle is calm while its speed, and its spin times its radius, stay under this,
    /// m/s.
    pub sleep_speed: f64,
    /// How long a particle stays calm before it sleeps, s.
    pub sleep_time: f64,
    /// A sleeping particle wakes when its contact force moves from its value at sleep by more
    /// than this times its contact-force scale (the sum of its contact forces' magnitudes at
    /// sleep); a calm particle's net force must also be under it to fall asleep.
    pub wake_tolerance: f64,
    /// A sleeping particle wakes when the fluid's force on it moves from its value at sleep by
    /// more than this fraction of it (with a floor of this fraction of the mean fluid force on
    /// a particle, for stagnant ones).
    pub wake_fluid_tolerance: f64,
}

impl Default for Particles {
    fn default() -> Self {
        Particles {
            density: 2700.0,
            diameter: 0.33e-3,
            youngs_modulus: 70e9,
            poisson_ratio: 0.3,
            restitution: 0.5,
            friction: 0.6,
            wall_friction: 0.6,
            rolling_friction: 0.0,
            sleep: false,
            sleep_speed: 1e-4,
            sleep_time: 1e-3,
            wake_tolerance: 0.05,
            wake_fluid_tolerance: 0.2,
        }
    }
}

impl Particles {
    pub fn radius(&self) -> f64 {
        0.5 * self.diameter
    }
    /// Particle volume pi d^3 / 6.
    pub fn volume(&self) -> f64 {
        crate::physics::sphere_volume(self.radius())
    }
    pub fn material(&self) -> crate::physics::contact::Material {
        crate::physics::contact::Material {
            youngs_modulus: self.youngs_modulus,
            poisson_ratio: self.poisson_ratio,
            restitution: self.restitution,
            density: self.density,
        }
    }
}

/// The slurry: particle volume concentration c = V_p / (V_p + V_f).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Injection {
    /// Particle volume concentration c, 0 <= c < 1. 0 is a single-phase run.
    pub concentration: f64,
    /// Seed of the random insertion positions.
    pub seed: u64,
}

/// The largest `injection.concentration` the coupler's insertion delivers (see
/// tests/case_insertion_bound.rs).
pub const MAX_CONCENTRATION: f64 = 0.2;

impl Default for Injection {
    fn default() -> Self {
        Injection {
            concentration: 0.1,
            seed: 1,
        }
    }
}

/// The DEM step: automatic (the default) or an explicit value in seconds.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(untagged)]
pub enum DemStep {
    /// `"auto"`.
    Auto(AutoTag),
    /// An explicit step, s.
    Fixed(f64),
}

/// The literal string `auto`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum AutoTag {
    Auto,
}

impl Default for DemStep {
    fn default() -> Self {
        DemStep::Auto(AutoTag::Auto)
    }
}

// By hand rather than untagged: serde's untagged error ("data did not match any variant of
// untagged enum DemStep") says nothing a user can act on.
impl<'de> Deserialize<'de> for DemStep {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct Visitor;
        impl serde::de::Visitor<'_> for Visitor {
            type Value = DemStep;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("\"auto\" or a step in seconds (a number such as 1e-7)")
            }
            fn visit_str<E: serde::de::Error>(self, v: &str) -> Result<DemStep, E> {
                if v == "auto" {
                    Ok(DemStep::default())
                } else {
                    Err(E::custom(format!(
                        "\"{v}\" is not a DEM step: give \"auto\" or a step in seconds (a number such as 1e-7)"
                    )))
                }
            }
            fn visit_f64<E: serde::de::Error>(self, v: f64) -> Result<DemStep, E> {
                Ok(DemStep::Fixed(v))
            }
            fn visit_i64<E: serde::de::Error>(self, v: i64) -> Result<DemStep, E> {
                Ok(DemStep::Fixed(v as f64))
            }
            fn visit_u64<E: serde::de::Error>(self, v: u64) -> Result<DemStep, E> {
                Ok(DemStep::Fixed(v as f64))
            }
        }
        d.deserialize_any(Visitor)
    }
}

/// Time stepping and the end of the run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Time {
    /// CFD step, s. Coupling happens every CFD step.
    pub cfd_step: f64,
    /// DEM step: "auto" or seconds.
    pub dem_step: DemStep,
    /// Upper bound of the automatic DEM step, s (the paper's 1e-7 s).
    pub dem_step_max: f64,
    /// Largest automatic DEM step as a fraction of the Rayleigh time.
    pub rayleigh_fraction: f64,
    /// End of the run: fracture volumes of slurry injected.
    pub fracture_volumes: f64,
}

/// Default fraction of the Rayleigh time for the automatic DEM step. Chosen from the collision
/// tests (tests/dem_collisions.rs, `step_size_study`, worst case over the contact's start
/// within a step): at 0.2 the head-on restitution (e = 0.5) stays within 1.7 % and the
/// contact time within 1.2 % of Hertz at 1 m/s, pair and wall; at 0.25 the restitution error
/// reaches 2.4 %, at 0.35 2.7 %, and at the paper's 1e-7 s (0.56) 5.9 %. Elastic impacts
/// (e = 1) stay within 0.8 % at any of these steps: the error is the damping's.
pub const DEFAULT_RAYLEIGH_FRACTION: f64 = 0.2;

impl Default for Time {
    fn default() -> Self {
        Time {
            cfd_step: 1e-5,
            dem_step: DemStep::default(),
            dem_step_max: 1e-7,
            rayleigh_fraction: DEFAULT_RAYLEIGH_FRACTION,
            fracture_volumes: 10.0,
        }
    }
}

/// Void-fraction model.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum VoidFractionModel {
    /// Each particle's whole volume goes to the cell holding its centre.
    Centre,
    /// The volume is divided among satellite points over the sphere.
    Divided,
}

/// Where a particle takes the fluid's values from, and where its drag reaction goes
/// (`coupling::exchange`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum FluidAtParticle {
    /// The cells its volume lies in, weighted by the void-fraction model's shares.
    #[default]
    Cell,
    /// Interpolated to its centre, bilinear in x and z between the cell centres; the drag
    /// reaction spread with the same weights.
    Interpolated,
}

/// Settings of the coupler.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Coupling {
    pub void_fraction: VoidFractionModel,
    /// Lower clamp of the void fraction.
    pub min_void_fraction: f64,
    /// Drag law: "difelice" (the paper's) or "gidaspow" (Ergun / Wen & Yu).
    pub drag_law: crate::physics::drag::DragLaw,
    /// Correct the fluid velocity at a particle for the particle's own disturbance of its cell
    /// (the undisturbed-velocity estimate of `coupling::exchange`). Meant for dilute flows such
    /// as single-particle settling; off by default.
    pub undisturbed_velocity: bool,
    /// "cell" (default) or "interpolated": the fluid velocity, void fraction, pressure
    /// gradient and viscous force a particle sees, and the cells its drag reaction goes to.
    pub fluid_at_particle: FluidAtParticle,
}

impl Default for Coupling {
    fn default() -> Self {
        Coupling {
            void_fraction: VoidFractionModel::Divided,
            min_void_fraction: 0.1,
            drag_law: crate::physics::drag::DragLaw::DiFelice,
            undisturbed_velocity: false,
            fluid_at_particle: FluidAtParticle::Cell,
        }
    }
}

/// `[sealing]`: the thresholds of the sealing definitions (see `analysis::sealing`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SealingCriteria {
    /// A particle is slow below this fraction of the inlet velocity.
    pub immobile_speed_fraction: f64,
    /// ... and immobile after staying slow this long, s.
    pub immobile_hold_time: f64,
    /// Fraction of every z-band of a slice that immobile particles must cover to close it.
    pub closed_coverage: f64,
    /// Sealed needs the final pressure difference above this multiple of the single-phase one.
    pub pressure_rise_factor: f64,
}

impl Default for SealingCriteria {
    fn default() -> Self {
        SealingCriteria {
            immobile_speed_fraction: 0.02,
            immobile_hold_time: 2e-4,
            closed_coverage: 0.7,
            pressure_rise_factor: 2.0,
        }
    }
}

/// `[output]`: what a run writes, and how often.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Output {
    /// Interval between time-series rows (and sealing samples), s of simulated time.
    pub sample_interval: f64,
    /// Interval between VTK snapshots, s; 0 = only the first and last.
    pub vtk_interval: f64,
    /// Number of side views in the figure (evenly spaced in time, the last at the end).
    pub side_views: usize,
    /// Interval between full field outputs of an external fluid solver (the OpenFOAM case's
    /// writeInterval), s. The exchanged fields are written every step regardless.
    pub field_interval: f64,
    /// Wall-clock seconds between checkpoints of a run (`run --resume` continues from the
    /// last); 0 = only when stopped by a signal. It changes no result.
    pub checkpoint_interval: f64,
}

impl Default for Output {
    fn default() -> Self {
        Output {
            sample_interval: 5e-5,
            vtk_interval: 0.01,
            side_views: 4,
            field_interval: 0.01,
            checkpoint_interval: 600.0,
        }
    }
}

/// `[external]`: how fracseal watches the external programs (OpenFOAM, LIGGGHTS).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct External {
    /// Longest wait, in seconds, for an answer from an external process: OpenFOAM's start-up
    /// and each of its answers, LIGGGHTS's start-up and each read of its coupling pipes. A
    /// LIGGGHTS run may take this plus a per-particle-step allowance. A process that does not
    /// answer in time is stopped and the run ends with an error (results marked partial).
    pub timeout_s: f64,
    /// MPI ranks of LIGGGHTS (`$FRACSEAL_MPIRUN -n N liggghts`, mpirun by default; rank 0 on
    /// this machine: the exchange goes through named pipes here); 1 runs it without MPI.
    pub liggghts_processes: usize,
    /// MPI ranks of the OpenFOAM solver: more than 1 decomposes the case (`decomposePar`,
    /// method `simple`) and runs `$FRACSEAL_MPIRUN -n N fracsealFoam -parallel`, with the coupling
    /// fields written and read per processor (src/fluid/openfoam/mod.rs); 1 runs it serial.
    pub openfoam_processes: usize,
}

impl Default for External {
    fn default() -> Self {
        External {
            timeout_s: 60.0,
            liggghts_processes: 1,
            openfoam_processes: 1,
        }
    }
}

impl Case {
    /// Parse a case from TOML text. `file` names the source in errors.
    pub fn from_toml(text: &str, file: &str) -> Result<Case, CaseError> {
        let case: Case = toml::from_str(text).map_err(|e| parse_error(e, text, file))?;
        case.validate(text, file)?;
        Ok(case)
    }

    /// Parse a case from TOML text with `overrides` set on top (see `case/overrides.rs`):
    /// each is applied to the document before it is deserialised and validated, so it is
    /// checked like the file's own keys, and its errors name the override.
    pub fn from_toml_with(
        text: &str,
        file: &str,
        overrides: &[Override],
    ) -> Result<Case, CaseError> {
        if overrides.is_empty() {
            return Case::from_toml(text, file);
        }
        // The file itself must be TOML: a syntax error names the file's line.
        toml::from_str::<toml::Table>(text).map_err(|e| parse_error(e, text, file))?;
        let mut doc: toml_edit::DocumentMut =
            text.parse().map_err(|e: toml_edit::TomlError| CaseError {
                file: file.to_string(),
                key: "(case)".into(),
                line: None,
                message: e.message().trim().to_string(),
            })?;
        let schema = match toml::Value::try_from(Case::default()) {
            Ok(toml::Value::Table(t)) => t,
            _ => unreachable!("the default case serialises to a table"),
        };
        for o in overrides {
            overrides::check_key(&schema, o)?;
            overrides::apply(&mut doc, o)?;
        }
        let set = doc.to_string();
        let case: Case = toml::from_str(&set).map_err(|e| {
            let mut err = parse_error(e, &set, file);
            let by =
                |o: &&Override| err.key == o.key || err.key.starts_with(&format!("{}.", o.key));
            match overrides.iter().rev().find(by) {
                Some(o) => {
                    (err.file, err.line) = (o.origin.clone(), o.line);
                }
                // The file's own key: its line in the file as written.
                None => {
                    let line = locate::KeyMap::of(text)
                        .ok()
                        .and_then(|m| m.line_of(&err.key));
                    err.line = line.or(err.line);
                }
            }
            err
        })?;
        validate::validate(
            &case,
            &validate::Checker::new(text, file).with_overrides(overrides),
        )?;
        Ok(case)
    }

    /// Read and parse a case file.
    pub fn load(path: &Path) -> Result<Case, CaseError> {
        Case::load_with(path, &[])
    }

    /// Read a case file and set `overrides` on top ([`Case::from_toml_with`]).
    pub fn load_with(path: &Path, overrides: &[Override]) -> Result<Case, CaseError> {
        let file = path.display().to_string();
        Case::from_toml_with(&read_case_file(path)?, &file, overrides)
    }

    /// The case as TOML, with every default filled in.
    pub fn to_toml(&self) -> String {
        toml::to_string_pretty(self).expect("a case always serialises")
    }

    /// Check ranges and consistency, section by section (see `case/validate.rs`). `text` is
    /// the file the case came from (for line numbers; "" for a case built in code).
    pub fn validate(&self, text: &str, file: &str) -> Result<(), CaseError> {
        validate::validate(self, &validate::Checker::new(text, file))
    }

    /// Derived quantities (volumes, rates, time scales, size ratios) and warnings.
    pub fn derived(&self) -> Derived {
        Derived::of(self)
    }
}

/// The largest case file read, bytes: a case is a page of keys; anything larger is not one
/// (`check /dev/zero` read without end before this).
pub const CASE_FILE_MAX_BYTES: u64 = 1 << 20;

/// The text of a case file, or an error naming it: a regular file (a FIFO or a device would
/// block or never end) of at most [`CASE_FILE_MAX_BYTES`], UTF-8.
pub fn read_case_file(path: &Path) -> Result<String, CaseError> {
    let error = |message: String| CaseError {
        file: path.display().to_string(),
        key: "(file)".into(),
        line: None,
        message,
    };
    let meta = std::fs::metadata(path)
        .map_err(|e| error(format!("cannot read the case file: {}", plain_io(&e))))?;
    if !meta.is_file() {
        return Err(error(
            "is not a regular file (a folder, FIFO or device): give a case file (TOML)".into(),
        ));
    }
    if meta.len() > CASE_FILE_MAX_BYTES {
        return Err(error(format!(
            "holds {} bytes; a case file is at most {CASE_FILE_MAX_BYTES}: is it a case file?",
            meta.len()
        )));
    }
    use std::io::Read as _;
    let mut text = String::new();
    std::fs::File::open(path)
        .and_then(|f| f.take(CASE_FILE_MAX_BYTES + 1).read_to_string(&mut text))
        .map_err(|e| error(format!("cannot read the case file: {}", plain_io(&e))))?;
    Ok(text)
}

/// An io error in words, without Rust's debug form ("No such file or directory (os error 2)").
pub fn plain_io(e: &std::io::Error) -> String {
    match e.kind() {
        std::io::ErrorKind::InvalidData => "it is not UTF-8 text".into(),
        _ => e.to_string(),
    }
}

/// The TOML parser's message in a user's words: the Rust type names and serde's phrasing of
/// a wrong value (`invalid type: string "x", expected u64`) say what a key takes instead.
pub fn plain_message(message: &str) -> String {
    let mut m = message.trim().to_string();
    for (rust, words) in [
        ("expected u64", "expected a whole number (0 or more)"),
        ("expected u32", "expected a whole number (0 or more)"),
        ("expected usize", "expected a whole number (0 or more)"),
        ("expected i64", "expected a whole number"),
        ("expected f64", "expected a number"),
        ("expected a boolean", "expected true or false"),
        (
            "number too large to fit in target type",
            "the number is too large for this key",
        ),
        (
            "invalid value: integer `-",
            "a negative number is not allowed here: `-",
        ),
    ] {
        m = m.replace(rust, words);
    }
    if let Some(rest) = m.strip_prefix("invalid type: string ") {
        // A number too large for TOML reads back as text: say what it is.
        if let Some((value, expected)) = rest.split_once(", ") {
            let digits = value.trim_matches('"');
            if !digits.is_empty() && digits.chars().all(|c| c.is_ascii_digit()) {
                return format!("{digits} is too large for this key ({expected})");
            }
            return format!("got the text {value}; {expected}");
        }
    }
    if let Some(rest) = m.strip_prefix("invalid type: ") {
        if let Some((got, expected)) = rest.split_once(", ") {
            return format!("got {got}; {expected}");
        }
    }
    m
}

/// A parser error as a [`CaseError`]: the key and line from the parser's spans (see `locate`).
fn parse_error(e: toml::de::Error, text: &str, file: &str) -> CaseError {
    let offset = e.span().map(|s| s.start.min(text.len()));
    let (key, line) = match locate::KeyMap::of(text) {
        // The text is TOML: a key or value the case does not take.
        Ok(map) => (
            offset.and_then(|o| map.key_at(o)).map(str::to_string),
            offset.map(|o| map.line_at(o)),
        ),
        // A syntax error: no document, so the line's own key.
        Err(_) => (
            offset.and_then(|o| locate::syntax_error_key(text, o)),
            offset.map(|o| locate::KeyMap::lines(text).line_at(o)),
        ),
    };
    CaseError {
        file: file.to_string(),
        key: key.unwrap_or_else(|| "(case)".into()),
        line,
        message: plain_message(e.message()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn empty_file_is_the_baseline() {
        let c = Case::from_toml("", "t").unwrap();
        assert_eq!(c, Case::default());
        assert_eq!(c.mesh.nx, 50);
        assert_eq!(c.particles.diameter, 0.33e-3);
    }

    #[test]
    fn unknown_key_names_key_and_line() {
        let e = Case::from_toml("[fluid]\ndensity = 1700\nviscosty = 0.1\n", "t").unwrap_err();
        assert_eq!(e.key, "fluid.viscosty");
        assert_eq!(e.line, Some(3));
    }

    #[test]
    fn wrong_type_names_line() {
        let e = Case::from_toml("[mesh]\nnx = \"fifty\"\n", "t").unwrap_err();
        assert_eq!(e.line, Some(2), "{e}");
        assert!(
            e.to_string().contains("nx") || e.message.contains("integer"),
            "{e}"
        );
    }

    #[test]
    fn negative_viscosity_names_key_and_line() {
        let e = Case::from_toml("title = \"x\"\n[fluid]\nviscosity = -0.01\n", "t").unwrap_err();
        assert_eq!(e.key, "fluid.viscosity");
        assert_eq!(e.line, Some(3));
    }

    #[test]
    fn dem_step_above_rayleigh_time_is_an_error() {
        let e = Case::from_toml("[time]\ndem_step = 5e-7\n", "t").unwrap_err();
        assert_eq!(e.key, "time.dem_step");
        assert!(e.message.contains("Rayleigh"));
        let ok = Case::from_toml("[time]\ndem_step = 1e-7\n", "t").unwrap();
        assert_eq!(ok.time.dem_step, DemStep::Fixed(1e-7));
        let auto = Case::from_toml("[time]\ndem_step = \"auto\"\n", "t").unwrap();
        assert_eq!(auto.time.dem_step, DemStep::default());
    }

    #[test]
    fn particle_wider_than_inlet_is_an_error() {
        let e = Case::from_toml("[particles]\ndiameter = 1.2e-3\n", "t").unwrap_err();
        assert_eq!(e.key, "particles.diameter");
    }

    #[test]
    fn external_timeout_is_validated() {
        let e = Case::from_toml("[external]\ntimeout_s = 0\n", "t").unwrap_err();
        assert_eq!(e.key, "external.timeout_s");
        assert_eq!(e.line, Some(2));
        let ok = Case::from_toml("[external]\ntimeout_s = 5\n", "t").unwrap();
        assert_eq!(ok.external.timeout_s, 5.0);
    }

    #[test]
    fn process_counts_are_validated() {
        for key in ["liggghts_processes", "openfoam_processes"] {
            for bad in [0, 4097] {
                let e = Case::from_toml(&format!("[external]\n{key} = {bad}\n"), "t").unwrap_err();
                assert_eq!(e.key, format!("external.{key}"), "{e}");
                assert_eq!(e.line, Some(2));
                assert!(e.to_string().contains("1 to 4096"), "{e}");
            }
            let ok = Case::from_toml(&format!("[external]\n{key} = 4\n"), "t").unwrap();
            let n = [
                ok.external.liggghts_processes,
                ok.external.openfoam_processes,
            ];
            assert_eq!(n.iter().sum::<usize>(), 5, "{key}");
        }
        let e = Case::from_toml("[external]\nopenfoam_processes = -1\n", "t").unwrap_err();
        assert_eq!(e.key, "external.openfoam_processes", "{e}");
        assert_eq!(Case::default().external.openfoam_processes, 1);
    }

    #[test]
    fn negative_seed_names_injection_seed() {
        let e = Case::from_toml("[injection]\nconcentration = 0.1\nseed = -1\n", "t").unwrap_err();
        assert_eq!(e.key, "injection.seed", "{e}");
        assert_eq!(e.line, Some(3));
    }

    #[test]
    fn dotted_and_inline_keys_are_located() {
        let e = Case::from_toml("title = \"x\"\nfluid.viscosity = -1\n", "t").unwrap_err();
        assert_eq!(
            (e.key.as_str(), e.line),
            ("fluid.viscosity", Some(2)),
            "{e}"
        );
        let e = Case::from_toml("\n\nmesh = { nx = 5, nq = 3 }\n", "t").unwrap_err();
        assert_eq!((e.key.as_str(), e.line), ("mesh.nq", Some(3)), "{e}");
    }

    #[test]
    fn syntax_error_names_the_line_key() {
        let e =
            Case::from_toml("[fluid]\ndensity = 1700\nviscosity = 0.01 0.02\n", "t").unwrap_err();
        assert_eq!(
            (e.key.as_str(), e.line),
            ("fluid.viscosity", Some(3)),
            "{e}"
        );
    }

    #[test]
    fn resolved_case_round_trips() {
        let c = Case::default();
        let back = Case::from_toml(&c.to_toml(), "t").unwrap();
        assert_eq!(c, back);
    }
}

/// Cases that once ran to "complete" with meaningless results: each is an error
/// naming its key and line; the paper's Table 3 extremes still pass.
#[cfg(test)]
mod meaningless_cases {
    use super::*;

    fn refused(text: &str, key: &str, line: usize) -> CaseError {
        let e = Case::from_toml(text, "t").expect_err(text);
        assert_eq!((e.key.as_str(), e.line), (key, Some(line)), "{e}");
        e
    }

    #[test]
    fn cfd_step_of_one_second_is_refused_by_the_courant_number() {
        let e = refused("[time]\ncfd_step = 1.0\n", "time.cfd_step", 2);
        assert!(e.message.contains("Courant"), "{e}");
    }

    #[test]
    fn too_few_coupling_steps_per_fracture_volume_are_refused() {
        // One cell along: the Courant number is 0.03, but 60 steps per fracture volume.
        let e = refused(
            "[mesh]\nnx = 1\n[time]\ncfd_step = 1e-3\n",
            "time.cfd_step",
            4,
        );
        assert!(e.message.contains("per fracture volume"), "{e}");
        assert!(e.message.contains("`inlet.velocity`"), "{e}");
    }

    #[test]
    fn inlet_channel_of_zero_length_is_refused() {
        let e = refused(
            "[fracture]\ninlet_channel_length = 0\n",
            "fracture.inlet_channel_length",
            2,
        );
        assert!(e.message.contains("diameters"), "{e}");
        // Two diameters pass (the paper's d = W_fi = 1 mm with the default 2 mm channel).
        Case::from_toml("[particles]\ndiameter = 1e-3\n", "t").unwrap();
    }

    #[test]
    fn concentration_the_insertion_cannot_deliver_is_refused() {
        refused(
            "[injection]\nconcentration = 0.59\n",
            "injection.concentration",
            2,
        );
        Case::from_toml(
            &format!("[injection]\nconcentration = {MAX_CONCENTRATION}\n"),
            "t",
        )
        .unwrap();
    }

    #[test]
    fn particle_taller_than_the_fracture_is_refused() {
        let e = refused(
            "[fracture]\nheight = 0.3e-3\n[particles]\ndiameter = 0.33e-3\n",
            "particles.diameter",
            4,
        );
        assert!(e.message.contains("`fracture.height` (line 2)"), "{e}");
        // Wider than the channel: the default diameter has no line; the message names the key
        // that is set.
        let e = Case::from_toml(
            "[fracture]\ninlet_width = 0.3e-3\noutlet_width = 0.2e-3\n",
            "t",
        )
        .unwrap_err();
        assert_eq!(
            (e.key.as_str(), e.line),
            ("particles.diameter", None),
            "{e}"
        );
        assert!(e.message.contains("`fracture.inlet_width` (line 2)"), "{e}");
    }

    #[test]
    fn absurd_magnitudes_are_refused() {
        refused("[inlet]\nvelocity = 1e-300\n", "inlet.velocity", 2);
        refused(
            "[particles]\nyoungs_modulus = 1e308\n",
            "particles.youngs_modulus",
            2,
        );
        refused("[fluid]\nviscosity = 1e300\n", "fluid.viscosity", 2);
        refused(
            "[particles]\nrestitution = 1e-300\n",
            "particles.restitution",
            2,
        );
        refused("[fracture]\nlength = inf\n", "fracture.length", 2);
        refused("[fluid]\ndensity = nan\n", "fluid.density", 2);
    }

    #[test]
    fn mesh_of_4096_cubed_is_refused_by_memory() {
        let e = refused("[mesh]\nnx = 4096\nny = 4096\nnz = 4096\n", "mesh.nx", 2);
        assert!(e.message.contains("bytes"), "{e}");
        assert!(e.message.contains("`mesh.nz` (line 4)"), "{e}");
    }

    #[test]
    fn poisson_ratio_of_one_half_is_accepted_and_hertz_mindlin_stays_finite() {
        let c = Case::from_toml("[particles]\npoisson_ratio = 0.5\n", "t").unwrap();
        refused(
            "[particles]\npoisson_ratio = 0.51\n",
            "particles.poisson_ratio",
            2,
        );
        for nu in [0.0, 0.5] {
            let mut p = c.particles.clone();
            p.poisson_ratio = nu;
            let m = p.material();
            let (r, mass) = (p.radius(), m.sphere_mass(p.radius()));
            let (r_eff, m_eff) = crate::physics::contact::pair_effective(r, r, mass, mass);
            let hm = crate::physics::contact::HertzMindlin::at_overlap(
                1e-7 * r,
                r_eff,
                m_eff,
                m.effective_youngs(),
                m.effective_shear(),
                m.damping_beta(),
            );
            let t_h = crate::physics::contact::hertz_contact_time(
                m_eff,
                r_eff,
                m.effective_youngs(),
                1.0,
            );
            for v in [
                m.shear_modulus(),
                m.effective_youngs(),
                m.effective_shear(),
                m.rayleigh_time(r),
                hm.kn,
                hm.kt,
                hm.gamma_n,
                hm.gamma_t,
                t_h,
            ] {
                assert!(v.is_finite() && v != 0.0, "nu = {nu}: {v}");
            }
            let d = Case {
                particles: p,
                ..Case::default()
            }
            .derived();
            assert!(d.dem_step_s.is_finite() && d.dem_steps_per_coupling >= 1);
        }
    }

    #[test]
    fn table_3_extremes_pass_with_their_estimates() {
        // d = 0.1 mm: about 330,000 particles per fracture volume, no refusal, no size warning.
        let c = Case::from_toml("[particles]\ndiameter = 0.1e-3\n", "t").unwrap();
        let d = c.derived();
        assert!(
            (d.particles_per_fracture_volume - 3.3e5).abs() < 0.1e5,
            "{}",
            d.particles_per_fracture_volume
        );
        assert!(!d
            .warnings
            .iter()
            .any(|w| w.message.contains("particles per fracture volume")));
        // d = 0.1 mm at 100 GPa: about 1,100 DEM steps per coupling step.
        let c = Case::from_toml(
            "[particles]\ndiameter = 0.1e-3\nyoungs_modulus = 100e9\n",
            "t",
        )
        .unwrap();
        let d = c.derived();
        assert!(
            (1000..1200).contains(&d.dem_steps_per_coupling),
            "{}",
            d.dem_steps_per_coupling
        );
        assert!(!d
            .warnings
            .iter()
            .any(|w| w.message.contains("DEM steps per coupling")));
        for text in [
            "[particles]\ndiameter = 1.0e-3\n",
            "[particles]\nyoungs_modulus = 0.1e9\n",
            "[particles]\npoisson_ratio = 0.1\n",
            "[particles]\nfriction = 0.0\nwall_friction = 1.0\n",
            "[fluid]\nviscosity = 0.0001\n",
            "[fluid]\nviscosity = 0.15\n",
        ] {
            Case::from_toml(text, "t").unwrap_or_else(|e| panic!("{text}: {e}"));
        }
        for f in ["wedge-baseline.toml", "wedge-quick.toml", "wedge-ci.toml"] {
            Case::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("cases").join(f)).unwrap();
        }
    }

    #[test]
    fn estimates_are_reported_and_cfdem_checks_warn() {
        let d = Case::default().derived();
        assert_eq!(d.cells, 650.0);
        assert!(
            (d.courant_number - 1e-5 / 2e-3 / 0.34).abs() < 1e-6,
            "{}",
            d.courant_number
        );
        assert!(
            (d.coupling_steps_per_fracture_volume - 6030.0).abs() < 10.0,
            "{}",
            d.coupling_steps_per_fracture_volume
        );
        assert!(d.memory_estimate_bytes > 650.0 * 200.0 && d.memory_estimate_bytes < 1e9);
        assert!(d.acceleration_number < 0.1 && d.cell_per_particle_volume > 10.0);
        assert!(d.warnings.is_empty(), "{:?}", d.warnings);
        // CFDEM's acceleration number: d = 0.1 mm in 150 mPa s relaxes in about one step.
        let c = Case::from_toml(
            "[particles]\ndiameter = 0.1e-3\n[fluid]\nviscosity = 0.15\n",
            "t",
        )
        .unwrap();
        let d = c.derived();
        assert!(d.acceleration_number > 0.1);
        assert!(
            d.warnings
                .iter()
                .any(|w| w.message.contains("acceleration number")),
            "{:?}",
            d.warnings
        );
        // Cell-to-particle volume: d = W_fi leaves 2.5 particle volumes in an outlet cell.
        let d = Case::from_toml("[particles]\ndiameter = 1.0e-3\n", "t")
            .unwrap()
            .derived();
        assert!(
            d.warnings
                .iter()
                .any(|w| w.message.contains("minAllowedVcellByVparcel")),
            "{:?}",
            d.warnings
        );
    }
}
