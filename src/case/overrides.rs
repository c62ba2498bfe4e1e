//! Overrides of single case keys: `--set particles.friction=0.4` on the command line, and a
//! sweep file's `[set]` and `[vary]` entries.
//!
//! An override is applied to the case file's TOML document (with `toml_edit`, so the file's
//! own keys keep their text) *before* the case is deserialised and validated, so it is checked
//! exactly like a key written in the file. Errors about an overridden key name the override
//! as their location (`--set particles.friction=7`, or the sweep file and its line) instead
//! of a line of the case file; errors about the file's own keys keep the file's lines. The
//! resolved case (`case.toml` of a results folder) holds the overridden values.
//!
//! A key must be a leaf of the case (`particles.friction`, not `particles`) that the case
//! takes: anything else is an error naming it, with the keys its section takes.

use super::CaseError;
use std::str::FromStr;

/// One case key set from outside the case file.
#[derive(Debug, Clone, PartialEq)]
pub struct Override {
    /// Dotted key, for example `particles.friction`.
    pub key: String,
    /// The value, as TOML.
    pub value: toml::Value,
    /// Where the override comes from, for errors: `--set KEY=VALUE`, or a sweep file.
    pub origin: String,
    /// The origin's line, where it has one (a sweep file's).
    pub line: Option<usize>,
}

impl Override {
    /// An override from a file (a sweep file's `[set]` or `[vary]`) at `line`.
    pub fn from_file(key: &str, value: toml::Value, file: &str, line: Option<usize>) -> Self {
        Override {
            key: normalise(key),
            value,
            origin: file.to_string(),
            line,
        }
    }

    /// `` `key` (origin line N)``: how an error about another key names this one.
    pub fn reference(&self) -> String {
        match self.line {
            Some(l) => format!("`{}` ({} line {l})", self.key, self.origin),
            None => format!("`{}` ({})", self.key, self.origin),
        }
    }
}

/// `particles . friction` as `particles.friction`.
fn normalise(key: &str) -> String {
    key.split('.').map(str::trim).collect::<Vec<_>>().join(".")
}

/// Parse a value as TOML (`0.4`, `1e-4`, `true`, `"text"`, `[1, 2]`); a bare word such as
/// `centre` is taken as a string, so `--set coupling.void_fraction=centre` needs no quotes.
pub fn parse_value(text: &str) -> Result<toml::Value, String> {
    let text = text.trim();
    if let Ok(mut t) = toml::from_str::<toml::Table>(&format!("v = {text}")) {
        if let Some(v) = t.remove("v") {
            return Ok(v);
        }
    }
    let bare = !text.is_empty()
        && text
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || "_-.+".contains(c));
    if bare {
        Ok(toml::Value::String(text.to_string()))
    } else {
        Err(format!(
            "`{text}` is not a TOML value (a number, true/false, a \"quoted string\" or a [list])"
        ))
    }
}

/// `KEY=VALUE`, as `--set` takes it.
impl FromStr for Override {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, String> {
        let (key, value) = s.split_once('=').ok_or_else(|| {
            format!("`{s}`: expected KEY=VALUE, for example particles.friction=0.4")
        })?;
        if key.trim().is_empty() || key.split('.').any(|p| p.trim().is_empty()) {
            return Err(format!(
                "`{s}`: the key must be a dotted case key, for example particles.friction"
            ));
        }
        let key = normalise(key);
        let value = parse_value(value).map_err(|e| format!("--set {key}: {e}"))?;
        Ok(Override {
            key,
            value,
            origin: format!("--set {}", s.trim()),
            line: None,
        })
    }
}

/// Is `key` a leaf key of the case? An error naming it (with the keys its section takes)
/// otherwise. `schema` is the default case as a TOML table: every key the case takes.
pub(super) fn check_key(schema: &toml::Table, o: &Override) -> Result<(), CaseError> {
    let err = |message: String| CaseError {
        file: o.origin.clone(),
        key: o.key.clone(),
        line: o.line,
        message,
    };
    let parts: Vec<&str> = o.key.split('.').map(str::trim).collect();
    let mut table = schema;
    let mut section = String::new();
    for (i, part) in parts.iter().enumerate() {
        let known = || {
            let keys: Vec<String> = table
                .keys()
                .map(|k| {
                    if section.is_empty() {
                        k.clone()
                    } else {
                        format!("{section}.{k}")
                    }
                })
                .collect();
            keys.join(", ")
        };
        match table.get(*part) {
            None => {
                let place = if section.is_empty() {
                    "the case".to_string()
                } else {
                    format!("[{section}]")
                };
                return Err(err(format!(
                    "is not a case key; {place} takes: {} (`fracseal explain` describes them)",
                    known()
                )));
            }
            Some(toml::Value::Table(t)) => {
                if i + 1 == parts.len() {
                    let keys: Vec<String> = t.keys().map(|k| format!("{}.{k}", o.key)).collect();
                    return Err(err(format!(
                        "is a section; set one of its keys: {}",
                        keys.join(", ")
                    )));
                }
                table = t;
                section = parts[..=i].join(".");
            }
            Some(_) if i + 1 < parts.len() => {
                return Err(err(format!(
                    "`{}` is a key, not a section",
                    parts[..=i].join(".")
                )));
            }
            Some(_) => {}
        }
    }
    Ok(())
}

/// Set `o` in the document, creating its section where the file has none.
pub(super) fn apply(doc: &mut toml_edit::DocumentMut, o: &Override) -> Result<(), CaseError> {
    let err = |message: String| CaseError {
        file: o.origin.clone(),
        key: o.key.clone(),
        line: o.line,
        message,
    };
    let value: toml_edit::Value = o
        .value
        .to_string()
        .parse()
        .map_err(|e| err(format!("cannot be written as TOML: {e}")))?;
    let parts: Vec<&str> = o.key.split('.').map(str::trim).collect();
    let (last, sections) = parts.split_last().expect("a key has at least one part");
    let mut table: &mut dyn toml_edit::TableLike = doc.as_table_mut();
    for (i, part) in sections.iter().enumerate() {
        let item = table
            .entry(part)
            .or_insert_with(|| toml_edit::Item::Table(toml_edit::Table::new()));
        table = item.as_table_like_mut().ok_or_else(|| {
            err(format!(
                "the case file sets `{}` to a value, not a section",
                parts[..=i].join(".")
            ))
        })?;
    }
    table.insert(last, toml_edit::Item::Value(value));
    Ok(())
}

/// The keys a component takes (`[[particles.component]]`).
pub const COMPONENT_KEYS: &[&str] = &[
    "volume_fraction",
    "density",
    "youngs_modulus",
    "poisson_ratio",
    "restitution",
    "friction",
    "wall_friction",
    "rolling_friction",
    "size_distribution",
    "diameter",
    "diameters",
    "volume_fractions",
    "d50",
    "geometric_sd",
    "d_min",
    "d_max",
    "size_factor",
];

/// Set a key of one component, `particles.component.NAME.KEY` (a sweep varying a
/// component's D50 or its share): the component of that name in the file's
/// `[[particles.component]]` tables.
pub(super) fn apply_component(
    doc: &mut toml_edit::DocumentMut,
    o: &Override,
) -> Result<(), CaseError> {
    let err = |message: String| CaseError {
        file: o.origin.clone(),
        key: o.key.clone(),
        line: o.line,
        message,
    };
    let rest = &o.key["particles.component.".len()..];
    let Some((name, key)) = rest.rsplit_once('.') else {
        return Err(err(
            "name a component and one of its keys: particles.component.NAME.KEY".into(),
        ));
    };
    if !COMPONENT_KEYS.contains(&key) {
        return Err(err(format!(
            "`{key}` is not a key of a component; a component takes: {}",
            COMPONENT_KEYS.join(", ")
        )));
    }
    let value: toml_edit::Value = o
        .value
        .to_string()
        .parse()
        .map_err(|e| err(format!("cannot be written as TOML: {e}")))?;
    let tables = doc
        .get_mut("particles")
        .and_then(|p| p.get_mut("component"))
        .and_then(|c| c.as_array_of_tables_mut());
    let Some(tables) = tables else {
        return Err(err(
            "the case has no [[particles.component]] tables to set a key of".into(),
        ));
    };
    let names: Vec<String> = tables
        .iter()
        .filter_map(|t| t.get("name").and_then(|n| n.as_str()).map(String::from))
        .collect();
    let Some(t) = tables
        .iter_mut()
        .find(|t| t.get("name").and_then(|n| n.as_str()) == Some(name))
    else {
        return Err(err(format!(
            "the case has no component named `{name}`; its components: {}",
            names.join(", ")
        )));
    };
    t.insert(key, toml_edit::Item::Value(value));
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn values_parse_as_toml_or_bare_words() {
        assert_eq!(parse_value("0.4").unwrap(), toml::Value::Float(0.4));
        assert_eq!(parse_value("20").unwrap(), toml::Value::Integer(20));
        assert_eq!(parse_value("1e-4").unwrap(), toml::Value::Float(1e-4));
        assert_eq!(parse_value("true").unwrap(), toml::Value::Boolean(true));
        assert_eq!(
            parse_value("centre").unwrap(),
            toml::Value::String("centre".into())
        );
        assert_eq!(
            parse_value("\"a b\"").unwrap(),
            toml::Value::String("a b".into())
        );
        assert!(parse_value("a b").is_err());
        assert!(parse_value("").is_err());
    }

    #[test]
    fn set_needs_key_and_value() {
        let o: Override = "particles.friction = 0.4".parse().unwrap();
        assert_eq!(o.key, "particles.friction");
        assert_eq!(o.value, toml::Value::Float(0.4));
        assert!("particles.friction".parse::<Override>().is_err());
        assert!("=0.4".parse::<Override>().is_err());
        assert!("particles..friction=1".parse::<Override>().is_err());
    }
}
