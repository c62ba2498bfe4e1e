//! Downhole temperature (`[conditions]`): a material or fluid property given as a table
//! against temperature instead of a number, read at `conditions.temperature_c`.
//!
//! ```toml
//! [conditions]
//! temperature_c = 150.0
//! size_factor = [[20.0, 1.0], [120.0, 0.8]]          # sizes at temperature over as made
//!
//! [fluid]
//! viscosity = [[50.0, 0.640], [220.0, 0.126]]        # rows [degrees C, value]
//!
//! [particles]
//! youngs_modulus = { value = 70e9, reference_c = 20.0, factors = [[20.0, 1.0], [300.0, 0.318]] }
//! ```
//!
//! Decisions:
//! - A table is read before the case is deserialised: the value at the temperature takes the
//!   table's place, so every check and every backend sees a number, and a key's range check
//!   names the key. The tables are kept beside the case ([`Conditions::tables`]) and put back
//!   in place when the resolved case is written, so case.toml, its hash and a resume with
//!   `--set conditions.temperature_c=...` read them again.
//! - Viscosity is interpolated in log (apparent viscosities fall about exponentially with
//!   temperature); every other property linearly. Outside a table's temperatures: an error
//!   naming the key and the range, never an extrapolation.
//! - A factor table (`{ value, reference_c, factors }`): the property is value x factor(T) /
//!   factor(reference_c), for moduli known as a fraction of their value at room temperature.
//! - `conditions.size_factor`: every diameter of the case (one size, the listed ones, a
//!   log-normal's d50, d_min and d_max) times the factor at the temperature: the LCM's size
//!   degradation downhole (the paper: to 20 % of its size as made). The case keeps its sizes
//!   as made and [`crate::case::Particles::sizes`] applies the factor, so a resolved case
//!   read again is the same case.
//! - A case without `[conditions]` reads and writes as before: no key added, the same hash.

use super::CaseError;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// The keys that may be a table against temperature.
pub const TEMPERATURE_KEYS: &[&str] = &[
    "fluid.density",
    "fluid.viscosity",
    "particles.density",
    "particles.youngs_modulus",
    "particles.poisson_ratio",
    "particles.restitution",
    "particles.friction",
    "particles.wall_friction",
    "particles.rolling_friction",
];

/// `[conditions]`: the downhole temperature and what follows it.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Conditions {
    /// Downhole temperature, degrees C (None: no table is read; every property is its number).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub temperature_c: Option<f64>,
    /// The sizes at temperature over the sizes as made, rows [degrees C, factor] (empty: 1).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub size_factor: Vec<[f64; 2]>,
    /// The property tables the case was read with (dotted key -> table), put back in place by
    /// `Case::to_toml`.
    #[serde(skip)]
    pub tables: BTreeMap<String, PropertyTable>,
}

impl Conditions {
    pub fn is_unset(&self) -> bool {
        self.temperature_c.is_none() && self.size_factor.is_empty() && self.tables.is_empty()
    }
}

/// A property against temperature.
#[derive(Debug, Clone, PartialEq)]
pub enum PropertyTable {
    /// Rows [degrees C, value].
    Values(Vec<[f64; 2]>),
    /// value x factor(T) / factor(reference_c).
    Factors {
        value: f64,
        reference_c: f64,
        factors: Vec<[f64; 2]>,
    },
}

impl PropertyTable {
    /// The table as the case file writes it.
    pub fn to_toml(&self) -> toml_edit::Item {
        let rows = |rows: &[[f64; 2]]| {
            let mut a = toml_edit::Array::new();
            for [t, v] in rows {
                let mut row = toml_edit::Array::new();
                row.push(*t);
                row.push(*v);
                a.push(row);
            }
            a
        };
        match self {
            PropertyTable::Values(r) => toml_edit::value(rows(r)),
            PropertyTable::Factors {
                value,
                reference_c,
                factors,
            } => {
                let mut t = toml_edit::InlineTable::new();
                t.insert("value", (*value).into());
                t.insert("reference_c", (*reference_c).into());
                t.insert("factors", rows(factors).into());
                toml_edit::value(t)
            }
        }
    }
}

/// Linear (or, `log`, log-linear) interpolation in a table of rows [t, v] with t increasing;
/// None outside its range.
pub fn interpolate(rows: &[[f64; 2]], t: f64, log: bool) -> Option<f64> {
    let (first, last) = (rows.first()?, rows.last()?);
    if !(first[0]..=last[0]).contains(&t) {
        return None;
    }
    if rows.len() == 1 {
        return Some(first[1]);
    }
    let i = rows.windows(2).position(|w| t <= w[1][0])?;
    let ([t0, v0], [t1, v1]) = (rows[i], rows[i + 1]);
    let s = (t - t0) / (t1 - t0);
    Some(if log {
        (v0.ln() + s * (v1.ln() - v0.ln())).exp()
    } else {
        v0 + s * (v1 - v0)
    })
}

fn error(key: &str, message: String) -> CaseError {
    CaseError {
        file: String::new(),
        key: key.to_string(),
        line: None,
        message,
    }
}

/// Rows [t, v] from a TOML array, t strictly increasing, both finite.
fn rows_of(key: &str, item: &toml_edit::Item) -> Result<Vec<[f64; 2]>, CaseError> {
    let bad = || {
        error(
            key,
            "a table against temperature is a list of rows [degrees C, value], e.g. [[50.0, 0.64], [220.0, 0.126]]".into(),
        )
    };
    let a = item.as_array().ok_or_else(bad)?;
    let num = |v: &toml_edit::Value| v.as_float().or_else(|| v.as_integer().map(|i| i as f64));
    let mut rows = Vec::new();
    for row in a.iter() {
        let r = row.as_array().ok_or_else(bad)?;
        if r.len() != 2 {
            return Err(bad());
        }
        let (t, v) = (
            num(r.get(0).unwrap()).ok_or_else(bad)?,
            num(r.get(1).unwrap()).ok_or_else(bad)?,
        );
        rows.push([t, v]);
    }
    if rows.is_empty() {
        return Err(bad());
    }
    for (n, w) in rows.windows(2).enumerate() {
        #[allow(clippy::neg_cmp_op_on_partial_ord)]
        if !(w[1][0] > w[0][0]) {
            return Err(error(
                key,
                format!(
                    "row {}: {} degrees C must come after the row before ({}): the temperatures must increase",
                    n + 2,
                    w[1][0],
                    w[0][0]
                ),
            ));
        }
    }
    if let Some(r) = rows
        .iter()
        .find(|r| !(r[0].is_finite() && r[1].is_finite()))
    {
        return Err(error(
            key,
            format!("row [{}, {}] is not finite", r[0], r[1]),
        ));
    }
    Ok(rows)
}

fn read_table(key: &str, item: &toml_edit::Item) -> Result<PropertyTable, CaseError> {
    let inline = item
        .as_inline_table()
        .map(|t| t.clone().into_table())
        .or_else(|| item.as_table().cloned());
    if let Some(t) = inline {
        for k in t.iter().map(|(k, _)| k) {
            if !["value", "reference_c", "factors"].contains(&k) {
                return Err(error(
                    key,
                    format!("a factor table takes `value`, `reference_c` and `factors`, not `{k}`"),
                ));
            }
        }
        let num = |k: &str| {
            t.get(k)
                .and_then(|i| i.as_float().or_else(|| i.as_integer().map(|x| x as f64)))
                .ok_or_else(|| error(key, format!("a factor table needs `{k}` (a number)")))
        };
        let factors = t.get("factors").ok_or_else(|| {
            error(
                key,
                "a factor table needs `factors` (rows [degrees C, factor])".into(),
            )
        })?;
        return Ok(PropertyTable::Factors {
            value: num("value")?,
            reference_c: num("reference_c")?,
            factors: rows_of(key, factors)?,
        });
    }
    Ok(PropertyTable::Values(rows_of(key, item)?))
}

/// The value of `table` for `key` at `t` degrees C, or an error naming the key and the range.
fn value_at(key: &str, table: &PropertyTable, t: f64) -> Result<f64, CaseError> {
    let log = key == "fluid.viscosity";
    let outside = |rows: &[[f64; 2]], what: &str| {
        error(
            key,
            format!(
                "the table covers {} to {} degrees C; {what} {t} is outside it (no extrapolation: extend the table)",
                rows[0][0],
                rows[rows.len() - 1][0]
            ),
        )
    };
    match table {
        PropertyTable::Values(rows) => {
            if log && rows.iter().any(|r| r[1] <= 0.0) {
                return Err(error(
                    key,
                    "a viscosity table's values must be positive (it is interpolated in log)"
                        .into(),
                ));
            }
            interpolate(rows, t, log).ok_or_else(|| outside(rows, "conditions.temperature_c ="))
        }
        PropertyTable::Factors {
            value,
            reference_c,
            factors,
        } => {
            let f = interpolate(factors, t, false)
                .ok_or_else(|| outside(factors, "conditions.temperature_c ="))?;
            let f0 = interpolate(factors, *reference_c, false)
                .ok_or_else(|| outside(factors, "reference_c ="))?;
            if f0 == 0.0 {
                return Err(error(key, "the factor at reference_c is 0".into()));
            }
            Ok(value * f / f0)
        }
    }
}

/// A case's text with its tables read, and the tables.
pub type Resolved = (String, BTreeMap<String, PropertyTable>);

/// Read the temperature tables of a case's text: each table of [`TEMPERATURE_KEYS`] replaced
/// by its value at `conditions.temperature_c`; `conditions.size_factor` checked. Returns the text to deserialise and the tables (None: the text
/// has no `[conditions]` and no table, and is returned as it was).
pub fn resolve(text: &str) -> Result<Option<Resolved>, CaseError> {
    let Ok(mut doc) = text.parse::<toml_edit::DocumentMut>() else {
        // The parser's own error, with its line, comes from the deserialiser.
        return Ok(None);
    };
    let is_table = |doc: &toml_edit::DocumentMut, key: &str| {
        let (s, k) = key.split_once('.').unwrap();
        doc.get(s)
            .and_then(|i| i.get(k))
            .is_some_and(|i| i.is_array() || i.is_inline_table() || i.is_table())
    };
    let has_conditions = doc.get("conditions").is_some();
    if !has_conditions
        && !TEMPERATURE_KEYS.iter().any(|k| is_table(&doc, k))
        && component_tables(&doc).is_empty()
    {
        return Ok(None);
    }
    let num = |i: &toml_edit::Item| i.as_float().or_else(|| i.as_integer().map(|x| x as f64));
    let temperature = doc
        .get("conditions")
        .and_then(|c| c.get("temperature_c"))
        .and_then(num);
    let mut tables = BTreeMap::new();
    for key in TEMPERATURE_KEYS {
        if !is_table(&doc, key) {
            continue;
        }
        let (s, k) = key.split_once('.').unwrap();
        let table = read_table(key, &doc[s][k])?;
        let Some(t) = temperature else {
            return Err(error(
                key,
                "is a table against temperature: set `conditions.temperature_c` (degrees C) to read it".into(),
            ));
        };
        let v = value_at(key, &table, t)?;
        let decor = doc[s][k].as_value().map(|v| v.decor().clone());
        let mut value = toml_edit::Value::from(v);
        if let Some(d) = decor {
            *value.decor_mut() = d;
        }
        doc[s][k] = toml_edit::Item::Value(value);
        tables.insert(key.to_string(), table);
    }
    // A component's keys given as tables.
    for (k, name, key) in component_tables(&doc) {
        let full = format!("particles.component.{name}.{key}");
        let item = &mut doc["particles"]["component"]
            .as_array_of_tables_mut()
            .expect("listed as tables")
            .get_mut(k)
            .expect("listed")[key.as_str()];
        let table = read_table(&full, item)?;
        let Some(t) = temperature else {
            return Err(error(
                &full,
                "is a table against temperature: set `conditions.temperature_c` (degrees C) to read it".into(),
            ));
        };
        let v = value_at(&full, &table, t)?;
        *item = toml_edit::value(v);
        tables.insert(full, table);
    }
    // The size degradation.
    if let Some(sf) = doc.get("conditions").and_then(|c| c.get("size_factor")) {
        let rows = rows_of("conditions.size_factor", sf)?;
        let Some(t) = temperature else {
            return Err(error(
                "conditions.size_factor",
                "is a table against temperature: set `conditions.temperature_c` (degrees C) to read it".into(),
            ));
        };
        let f = interpolate(&rows, t, false).ok_or_else(|| {
            error(
                "conditions.size_factor",
                format!(
                    "the table covers {} to {} degrees C; conditions.temperature_c = {t} is outside it (no extrapolation: extend the table)",
                    rows[0][0],
                    rows[rows.len() - 1][0]
                ),
            )
        })?;
        #[allow(clippy::neg_cmp_op_on_partial_ord)]
        if !(f > 0.0 && f <= 1.0) {
            return Err(error(
                "conditions.size_factor",
                format!("is {f} at {t} degrees C: a size factor lies in (0, 1] (a particle degrades, it does not grow)"),
            ));
        }
        // The sizes are scaled where they are used (`Particles::sizes`), not here: the
        // resolved case writes them as made, beside the factor.
    }
    Ok(Some((doc.to_string(), tables)))
}

/// The keys of a component that may be a table against temperature: its material and its
/// size factor (a component's own degradation: Table 2 of the paper degrades its sizes
/// differently).
pub const COMPONENT_TEMPERATURE_KEYS: &[&str] = &[
    "density",
    "youngs_modulus",
    "poisson_ratio",
    "restitution",
    "friction",
    "wall_friction",
    "rolling_friction",
    "size_factor",
];

/// The (index, name, key) of every component key given as a table.
fn component_tables(doc: &toml_edit::DocumentMut) -> Vec<(usize, String, String)> {
    let Some(tables) = doc
        .get("particles")
        .and_then(|p| p.get("component"))
        .and_then(|c| c.as_array_of_tables())
    else {
        return Vec::new();
    };
    let mut out = Vec::new();
    for (k, t) in tables.iter().enumerate() {
        let name = t
            .get("name")
            .and_then(|n| n.as_str())
            .unwrap_or("")
            .to_string();
        for key in COMPONENT_TEMPERATURE_KEYS {
            if t.get(key)
                .is_some_and(|i| i.is_array() || i.is_inline_table() || i.is_table())
            {
                out.push((k, name.clone(), key.to_string()));
            }
        }
    }
    out
}

/// Put a component's table back (`particles.component.NAME.KEY`) into a resolved case.
pub(super) fn put_component_table(
    doc: &mut toml_edit::DocumentMut,
    key: &str,
    table: &PropertyTable,
) -> bool {
    let Some(rest) = key.strip_prefix("particles.component.") else {
        return false;
    };
    let Some((name, k)) = rest.rsplit_once('.') else {
        return false;
    };
    if let Some(tables) = doc
        .get_mut("particles")
        .and_then(|p| p.get_mut("component"))
        .and_then(|c| c.as_array_of_tables_mut())
    {
        if let Some(t) = tables
            .iter_mut()
            .find(|t| t.get("name").and_then(|n| n.as_str()) == Some(name))
        {
            t.insert(k, table.to_toml());
        }
    }
    true
}

/// The size factor at the case's temperature (1 without one).
pub fn size_factor(c: &Conditions) -> f64 {
    match (c.temperature_c, c.size_factor.is_empty()) {
        (Some(t), false) => interpolate(&c.size_factor, t, false).unwrap_or(1.0),
        _ => 1.0,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn interpolation_linear_log_and_bounded() {
        let rows = [[50.0, 0.64], [220.0, 0.126]];
        assert_eq!(interpolate(&rows, 50.0, true), Some(0.64));
        assert!((interpolate(&rows, 220.0, true).unwrap() - 0.126).abs() < 1e-15);
        // Log: the geometric mean halfway.
        let mid = interpolate(&rows, 135.0, true).unwrap();
        assert!((mid - (0.64f64 * 0.126).sqrt()).abs() < 1e-12, "{mid}");
        assert!((interpolate(&rows, 135.0, false).unwrap() - 0.383).abs() < 1e-12);
        assert_eq!(interpolate(&rows, 49.0, false), None);
        assert_eq!(interpolate(&rows, 221.0, false), None);
    }
}

/// The tables through the case reader: values at the temperature, errors by key, the
/// resolved case read back whole, a case without them unchanged.
#[cfg(test)]
mod case_tests {
    use crate::case::{Case, Override};

    const HOT: &str = "[conditions]\ntemperature_c = 135.0\nsize_factor = [[50.0, 1.0], [220.0, 0.5]]\n[fluid]\nviscosity = [[50.0, 0.64], [220.0, 0.126]]\n[particles]\ndiameter = 0.5e-3\nyoungs_modulus = { value = 70e9, reference_c = 20.0, factors = [[20.0, 1.0], [300.0, 0.3]] }\nfriction = [[20.0, 0.6], [300.0, 0.2]]\n";

    #[test]
    fn properties_are_read_at_the_temperature() {
        let c = Case::from_toml(HOT, "t").unwrap();
        // Viscosity in log: the geometric mean halfway between 50 and 220 C.
        assert!((c.fluid.viscosity - (0.64f64 * 0.126).sqrt()).abs() < 1e-12);
        // E: 70 GPa x (1 - 0.7 x 115 / 280).
        let e = 70e9 * (1.0 - 0.7 * 115.0 / 280.0);
        assert!((c.particles.youngs_modulus / e - 1.0).abs() < 1e-12);
        assert!((c.particles.friction - (0.6 - 0.4 * 115.0 / 280.0)).abs() < 1e-12);
        // Sizes: as made in the keys, times 0.75 where used.
        assert_eq!(c.particles.diameter, 0.5e-3);
        assert!((c.particles.median_diameter() - 0.375e-3).abs() < 1e-15);
        // The resolved case writes the tables and reads back the same case.
        let written = c.to_toml();
        assert!(
            written.contains("viscosity = [[50.0, 0.64], [220.0, 0.126]]"),
            "{written}"
        );
        assert_eq!(Case::from_toml(&written, "case.toml").unwrap(), c);
        // Another temperature by override: read again.
        let o: Override = "conditions.temperature_c=220".parse().unwrap();
        let hot = Case::from_toml_with(HOT, "t", &[o]).unwrap();
        assert!((hot.fluid.viscosity - 0.126).abs() < 1e-15);
        assert!((hot.particles.median_diameter() - 0.25e-3).abs() < 1e-15);
        // A number set over a table replaces it.
        let o: Override = "fluid.viscosity=0.01".parse().unwrap();
        let plain = Case::from_toml_with(HOT, "t", &[o]).unwrap();
        assert_eq!(plain.fluid.viscosity, 0.01);
        assert!(!plain.conditions.tables.contains_key("fluid.viscosity"));
    }

    #[test]
    fn table_mistakes_name_their_key_and_line() {
        let e = Case::from_toml(&HOT.replace("135.0", "230.0"), "t").unwrap_err();
        assert_eq!(
            (e.key.as_str(), e.line),
            ("fluid.viscosity", Some(5)),
            "{e}"
        );
        assert!(
            e.message.contains("50 to 220") && e.message.contains("extrapolation"),
            "{e}"
        );
        let e = Case::from_toml("[fluid]\nviscosity = [[50.0, 0.64], [220.0, 0.126]]\n", "t")
            .unwrap_err();
        assert_eq!(
            (e.key.as_str(), e.line),
            ("fluid.viscosity", Some(2)),
            "{e}"
        );
        assert!(e.message.contains("conditions.temperature_c"), "{e}");
        let e = Case::from_toml(
            "[conditions]\ntemperature_c = 100.0\n[fluid]\nviscosity = [[220.0, 0.126], [50.0, 0.64]]\n",
            "t",
        )
        .unwrap_err();
        assert_eq!(e.key, "fluid.viscosity");
        assert!(e.message.contains("increase"), "{e}");
        // A value read from a table is range-checked like a number, by its key.
        let e = Case::from_toml(
            "[conditions]\ntemperature_c = 100.0\n[particles]\nfriction = [[20.0, 0.6], [300.0, -0.2]]\n",
            "t",
        )
        .unwrap_err();
        assert_eq!(
            (e.key.as_str(), e.line),
            ("particles.friction", Some(4)),
            "{e}"
        );
        // A size that grows, a temperature out of range.
        let e = Case::from_toml(
            "[conditions]\ntemperature_c = 100.0\nsize_factor = [[20.0, 1.0], [300.0, 1.5]]\n",
            "t",
        )
        .unwrap_err();
        assert_eq!(e.key, "conditions.size_factor", "{e}");
        let e = Case::from_toml("[conditions]\ntemperature_c = 900.0\n", "t").unwrap_err();
        assert_eq!(e.key, "conditions.temperature_c", "{e}");
    }

    #[test]
    fn a_case_without_conditions_writes_what_it_wrote() {
        let text = Case::default().to_toml();
        assert!(!text.contains("conditions"), "{text}");
        assert_eq!(Case::from_toml("", "t").unwrap(), Case::default());
    }
}
