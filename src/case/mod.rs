//! The case file: TOML read with serde into typed structs.
//!
//! Every section and key has the paper's baseline as its default (Table 3 and section 3.3), so
//! an empty file is the baseline case. Unknown keys and wrong types are errors from the parser
//! (with the line); values out of range are errors from [`Case::validate`], which names the key
//! and finds its line in the file text. SI units everywhere.

mod derived;
mod locate;

pub use derived::{Derived, Warning};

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

impl Default for Injection {
    fn default() -> Self {
        Injection {
            concentration: 0.1,
            seed: 1,
        }
    }
}

/// The DEM step: automatic (the default) or an explicit value in seconds.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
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
}

impl Default for Coupling {
    fn default() -> Self {
        Coupling {
            void_fraction: VoidFractionModel::Divided,
            min_void_fraction: 0.1,
            drag_law: crate::physics::drag::DragLaw::DiFelice,
            undisturbed_velocity: false,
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
}

impl Default for Output {
    fn default() -> Self {
        Output {
            sample_interval: 5e-5,
            vtk_interval: 0.01,
            side_views: 4,
            field_interval: 0.01,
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
}

impl Default for External {
    fn default() -> Self {
        External { timeout_s: 60.0 }
    }
}

impl Case {
    /// Parse a case from TOML text. `file` names the source in errors.
    pub fn from_toml(text: &str, file: &str) -> Result<Case, CaseError> {
        let case: Case = toml::from_str(text).map_err(|e| parse_error(e, text, file))?;
        case.validate(text, file)?;
        Ok(case)
    }

    /// Read and parse a case file.
    pub fn load(path: &Path) -> Result<Case, CaseError> {
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| CaseError {
            file: file.clone(),
            key: "(file)".into(),
            line: None,
            message: format!("cannot read the case file: {e}"),
        })?;
        Case::from_toml(&text, &file)
    }

    /// The case as TOML, with every default filled in.
    pub fn to_toml(&self) -> String {
        toml::to_string_pretty(self).expect("a case always serialises")
    }

    /// Check ranges and consistency. `text` is the file the case came from (for line numbers).
    pub fn validate(&self, text: &str, file: &str) -> Result<(), CaseError> {
        let err = |key: &str, message: String| CaseError {
            file: file.to_string(),
            key: key.to_string(),
            line: locate::line_of(text, key),
            message,
        };
        let positive = |key: &str, v: f64| -> Result<(), CaseError> {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(err(key, format!("must be a positive number, got {v}")))
            }
        };
        let f = &self.fracture;
        positive("fracture.length", f.length)?;
        positive("fracture.height", f.height)?;
        positive("fracture.inlet_width", f.inlet_width)?;
        positive("fracture.outlet_width", f.outlet_width)?;
        if !(f.inlet_channel_length.is_finite() && f.inlet_channel_length >= 0.0) {
            return Err(err(
                "fracture.inlet_channel_length",
                "must be zero or positive".into(),
            ));
        }
        if f.outlet_width > f.inlet_width {
            return Err(err(
                "fracture.outlet_width",
                format!(
                    "the wedge narrows towards the outlet: outlet_width {} must not exceed inlet_width {}",
                    f.outlet_width, f.inlet_width
                ),
            ));
        }
        for (key, n) in [
            ("mesh.nx", self.mesh.nx),
            ("mesh.ny", self.mesh.ny),
            ("mesh.nz", self.mesh.nz),
        ] {
            if n == 0 || n > 4096 {
                return Err(err(
                    key,
                    format!("must be between 1 and 4096 cells, got {n}"),
                ));
            }
        }
        positive("fluid.density", self.fluid.density)?;
        positive("fluid.viscosity", self.fluid.viscosity)?;
        if !(self.fluid.gravity.is_finite() && self.fluid.gravity >= 0.0) {
            return Err(err(
                "fluid.gravity",
                "must be zero or positive (it points down -z)".into(),
            ));
        }
        positive("inlet.velocity", self.inlet.velocity)?;
        let p = &self.particles;
        positive("particles.density", p.density)?;
        positive("particles.diameter", p.diameter)?;
        positive("particles.youngs_modulus", p.youngs_modulus)?;
        if !(p.poisson_ratio > 0.0 && p.poisson_ratio < 0.5) {
            return Err(err(
                "particles.poisson_ratio",
                format!("must lie in (0, 0.5), got {}", p.poisson_ratio),
            ));
        }
        if !(p.restitution > 0.0 && p.restitution <= 1.0) {
            return Err(err(
                "particles.restitution",
                format!("must lie in (0, 1], got {}", p.restitution),
            ));
        }
        for (key, mu) in [
            ("particles.friction", p.friction),
            ("particles.wall_friction", p.wall_friction),
            ("particles.rolling_friction", p.rolling_friction),
        ] {
            if !(mu.is_finite() && mu >= 0.0) {
                return Err(err(key, format!("must be zero or positive, got {mu}")));
            }
        }
        if p.diameter > f.inlet_width {
            return Err(err(
                "particles.diameter",
                format!(
                    "a particle of {} m does not fit the inlet channel of aperture {} m (fracture.inlet_width)",
                    p.diameter, f.inlet_width
                ),
            ));
        }
        let c = self.injection.concentration;
        if !(c.is_finite() && (0.0..0.6).contains(&c)) {
            return Err(err(
                "injection.concentration",
                format!("must lie in [0, 0.6), got {c}"),
            ));
        }
        let t = &self.time;
        positive("time.cfd_step", t.cfd_step)?;
        positive("time.dem_step_max", t.dem_step_max)?;
        if !(t.rayleigh_fraction > 0.0 && t.rayleigh_fraction <= 1.0) {
            return Err(err(
                "time.rayleigh_fraction",
                format!("must lie in (0, 1], got {}", t.rayleigh_fraction),
            ));
        }
        positive("time.fracture_volumes", t.fracture_volumes)?;
        if let DemStep::Fixed(dt) = t.dem_step {
            positive("time.dem_step", dt)?;
            let t_r = p.material().rayleigh_time(p.radius());
            if dt > t_r {
                return Err(err(
                    "time.dem_step",
                    format!(
                        "{dt} s is {:.0} % of the Rayleigh time {t_r:.3e} s; a step above 100 % is unstable",
                        100.0 * dt / t_r
                    ),
                ));
            }
            if dt > t.cfd_step {
                return Err(err(
                    "time.dem_step",
                    format!("{dt} s exceeds the CFD step {} s", t.cfd_step),
                ));
            }
        }
        let s = &self.sealing;
        for (key, v, hi) in [
            (
                "sealing.immobile_speed_fraction",
                s.immobile_speed_fraction,
                1.0,
            ),
            ("sealing.closed_coverage", s.closed_coverage, 1.0),
        ] {
            if !(v > 0.0 && v <= hi) {
                return Err(err(key, format!("must lie in (0, {hi}], got {v}")));
            }
        }
        if !(s.immobile_hold_time.is_finite() && s.immobile_hold_time >= 0.0) {
            return Err(err(
                "sealing.immobile_hold_time",
                "must be zero or positive".into(),
            ));
        }
        positive("sealing.pressure_rise_factor", s.pressure_rise_factor)?;
        positive("output.sample_interval", self.output.sample_interval)?;
        if !(self.output.vtk_interval.is_finite() && self.output.vtk_interval >= 0.0) {
            return Err(err(
                "output.vtk_interval",
                "must be zero or positive".into(),
            ));
        }
        let cp = &self.coupling;
        if !(cp.min_void_fraction > 0.0 && cp.min_void_fraction < 1.0) {
            return Err(err(
                "coupling.min_void_fraction",
                format!("must lie in (0, 1), got {}", cp.min_void_fraction),
            ));
        }
        positive("output.field_interval", self.output.field_interval)?;
        let t = self.external.timeout_s;
        if !(t.is_finite() && (0.1..=86_400.0).contains(&t)) {
            return Err(err(
                "external.timeout_s",
                format!("must lie between 0.1 s and 86400 s, got {t}"),
            ));
        }
        Ok(())
    }

    /// Derived quantities (volumes, rates, time scales, size ratios) and warnings.
    pub fn derived(&self) -> Derived {
        Derived::of(self)
    }
}

fn parse_error(e: toml::de::Error, text: &str, file: &str) -> CaseError {
    let line = e
        .span()
        .map(|s| text[..s.start.min(text.len())].matches('\n').count() + 1);
    // The parser's message names the key ("unknown field `viscosty`, expected one of ...").
    let message = e.message().to_string();
    let key = message
        .split('`')
        .nth(1)
        .map(str::to_string)
        .or_else(|| {
            line.and_then(|l| text.lines().nth(l - 1))
                .map(|s| s.split('=').next().unwrap_or("").trim().to_string())
        })
        .unwrap_or_default();
    // Prefix the table the key sits in: `particles.diameterr`.
    let section = line.and_then(|l| {
        text.lines()
            .take(l)
            .filter_map(|t| t.trim().strip_prefix('[')?.split(']').next())
            .last()
            .map(str::trim)
    });
    let key = match section {
        Some(s) if !key.is_empty() && !key.contains('.') => format!("{s}.{key}"),
        _ => key,
    };
    CaseError {
        file: file.to_string(),
        key,
        line,
        message,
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
    fn resolved_case_round_trips() {
        let c = Case::default();
        let back = Case::from_toml(&c.to_toml(), "t").unwrap();
        assert_eq!(c, back);
    }
}
