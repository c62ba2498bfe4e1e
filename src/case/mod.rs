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
mod read;
mod sections;
pub mod temperature;
mod validate;

pub use derived::{expected_inlet_velocity, Derived, Warning};
pub use overrides::{parse_value, Override};
pub use read::{plain_io, plain_message, read_case_file, CASE_FILE_MAX_BYTES};
pub use sections::{
    AutoTag, Coupling, DemStep, External, Fluid, FluidAtParticle, Fracture, Injection, Inlet,
    InletMode, MeshSpec, NearLimit, Output, Particles, PressureTest, SealingCriteria, SizeKind,
    Time, ViewColour, VoidFractionModel, DEFAULT_RAYLEIGH_FRACTION, MAX_CONCENTRATION,
};

use serde::{Deserialize, Serialize};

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
    /// The downhole temperature and the property tables read at it (absent: none).
    #[serde(skip_serializing_if = "temperature::Conditions::is_unset")]
    pub conditions: temperature::Conditions,
    pub fracture: Fracture,
    pub mesh: MeshSpec,
    pub fluid: Fluid,
    pub inlet: Inlet,
    pub particles: Particles,
    pub injection: Injection,
    pub time: Time,
    pub pressure_test: PressureTest,
    pub coupling: Coupling,
    pub sealing: SealingCriteria,
    pub output: Output,
    pub external: External,
}

impl Case {
    /// The materials of the particles and the walls, with every pair's properties
    /// (physics::materials).
    pub fn materials(&self) -> crate::physics::materials::MaterialTable {
        self.particles.materials((
            self.fracture.wall_youngs_modulus,
            self.fracture.wall_poisson_ratio,
        ))
    }

    /// Whether the case has more than the one material of `[particles]` (components, or
    /// walls of their own).
    pub fn has_own_materials(&self) -> bool {
        !self.particles.components.is_empty()
            || self.fracture.wall_youngs_modulus.is_some()
            || self.fracture.wall_poisson_ratio.is_some()
    }

    /// The resolved case as TOML, with every default filled in: every key, except the size
    /// keys of the other kinds of size distribution (a monodisperse case writes no
    /// `size_distribution`, `diameters`, `d50`, ...) and `[conditions]` where it is unset, so
    /// a case of one size at no set temperature writes the file, and has the hash, it had
    /// before blends and temperatures existed. A property read from a table against
    /// temperature is written as its table.
    pub fn to_toml(&self) -> String {
        let text = toml::to_string_pretty(self).expect("a case always serialises");
        let unused = self.particles.unused_size_keys();
        let mut doc: toml_edit::DocumentMut = text.parse().expect("the case's own TOML parses");
        if let Some(t) = doc.get_mut("particles").and_then(|i| i.as_table_mut()) {
            for k in unused {
                t.remove(k);
            }
        }
        for (key, table) in &self.conditions.tables {
            if temperature::put_component_table(&mut doc, key, table) {
                continue;
            }
            let (s, k) = key.split_once('.').expect("a dotted key");
            doc[s][k] = table.to_toml();
        }
        if !self.conditions.size_factor.is_empty() {
            // One row a pair, as the file has it.
            doc["conditions"]["size_factor"] =
                temperature::PropertyTable::Values(self.conditions.size_factor.clone()).to_toml();
        }
        doc.to_string()
    }

    /// Every key a case takes, with its default, as a TOML table: the overrides' schema and
    /// the key reference (a resolved case leaves some out: [`Case::to_toml`]).
    pub fn schema() -> toml::Table {
        let text = toml::to_string_pretty(&Case::default()).expect("a case always serialises");
        let mut t: toml::Table = toml::from_str(&text).expect("a case reads back");
        let mut c = toml::Table::new();
        c.insert("temperature_c".into(), toml::Value::Float(20.0));
        c.insert("size_factor".into(), toml::Value::Array(Vec::new()));
        t.insert("conditions".into(), toml::Value::Table(c));
        // Keys the default case does not write (unset, or at a default left out).
        let mut put = |section: &str, key: &str, v: toml::Value| {
            if let Some(toml::Value::Table(s)) = t.get_mut(section) {
                s.insert(key.into(), v);
            }
        };
        put("fracture", "wall_youngs_modulus", toml::Value::Float(0.0));
        put("fracture", "wall_poisson_ratio", toml::Value::Float(0.0));
        put(
            "output",
            "side_view_colour",
            toml::Value::String("speed".into()),
        );
        put(
            "particles",
            "sleep_near_limit",
            toml::Value::String("awake".into()),
        );
        t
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
