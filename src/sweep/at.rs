//! The sweep file's `[[at]]` tables: some points of a `[vary]` entry take their own seeds or
//! keys (issue 33: three seeds where the paper's regime changes, f = 0.2 run to 14 volumes).
//!
//! ```toml
//! [[at]]
//! vary = "particles.friction+particles.wall_friction"   # a [vary] entry, as written
//! values = [0.2, 0.4]                                    # its points at these values
//! seeds = [2, 3, 4]                                      # instead of the sweep's seeds
//! set = { "time.fracture_volumes" = 14.0 }               # over [set] and --set
//! ```
//!
//! Decisions: a point takes every `[[at]]` whose entry it sets to one of the values (in a
//! grid, whatever the other entries hold); they apply in the file's order, so a later table's
//! seeds and keys win. `set` comes after `--set`: a point's own key is the one it names. Values
//! match as the case reads them (0.2 matches a range's 0.2 and an integer 2 matches 2.0); a
//! list of tuples is matched by its first key's value, the one that names the point.

use super::entries::{flatten_set, value_name, Vary};
use crate::case::locate::KeyMap;
use crate::case::{CaseError, Override};

/// One `[[at]]` table.
#[derive(Debug, Clone)]
pub struct At {
    /// The `[vary]` entry (its index).
    pub entry: usize,
    pub values: Vec<toml::Value>,
    /// These points' seeds instead of the sweep's.
    pub seeds: Option<Vec<u64>>,
    /// These points' own keys.
    pub set: Vec<Override>,
}

const AT_KEYS: &[&str] = &["vary", "values", "seeds", "set"];

/// Two values equal as the case reads them (numbers by value, to 1e-12 relative).
pub(super) fn same_value(a: &toml::Value, b: &toml::Value) -> bool {
    let num = |v: &toml::Value| match v {
        toml::Value::Float(f) => Some(*f),
        toml::Value::Integer(i) => Some(*i as f64),
        _ => None,
    };
    match (num(a), num(b)) {
        (Some(x), Some(y)) => x == y || (x - y).abs() <= 1e-12 * x.abs().max(y.abs()),
        _ => a == b,
    }
}

/// `seeds = 3` (seeds 1, 2, 3) or `seeds = [1, 5, 9]`.
pub(super) fn parse_seeds(v: &toml::Value, max: usize) -> Result<Vec<u64>, String> {
    match v {
        toml::Value::Integer(n) if (1..=max as i64).contains(n) => Ok((1..=*n as u64).collect()),
        toml::Value::Array(a) if !a.is_empty() => {
            let mut s = Vec::new();
            for v in a {
                match v.as_integer() {
                    Some(i) if i >= 0 && !s.contains(&(i as u64)) => s.push(i as u64),
                    _ => return Err(format!("must hold distinct non-negative integers, got {v}")),
                }
            }
            Ok(s)
        }
        v => Err(format!(
            "must be a count (seeds = 3: seeds 1, 2, 3) or a list of seeds (seeds = [1, 5, 9]), got {v}"
        )),
    }
}

/// The `[[at]]` tables of a sweep file, checked against its `[vary]` entries.
pub(super) fn parse_at(
    value: Option<&toml::Value>,
    vary: &[Vary],
    keys: &KeyMap,
    file: &str,
    max_seeds: usize,
) -> Result<Vec<At>, CaseError> {
    let line = keys.line_of("at");
    let err = |n: usize, message: String| CaseError {
        file: file.to_string(),
        key: format!("at[{n}]"),
        line,
        message,
    };
    let tables = match value {
        None => return Ok(vec![]),
        Some(toml::Value::Array(a)) => a,
        Some(_) => {
            return Err(err(
                1,
                "must be tables, each written [[at]] with vary, values and seeds or set".into(),
            ))
        }
    };
    let mut out = Vec::new();
    for (i, t) in tables.iter().enumerate() {
        let n = i + 1;
        let Some(t) = t.as_table() else {
            return Err(err(n, "must be a table: [[at]]".into()));
        };
        if let Some(k) = t.keys().find(|k| !AT_KEYS.contains(&k.as_str())) {
            return Err(err(
                n,
                format!(
                    "`{k}` is not a key of [[at]]; it takes: {}",
                    AT_KEYS.join(", ")
                ),
            ));
        }
        let label =
            match t.get("vary") {
                Some(toml::Value::String(s)) => s.clone(),
                _ => return Err(err(
                    n,
                    "needs `vary`, the [vary] entry as written, e.g. vary = \"particles.friction\""
                        .into(),
                )),
            };
        let labels: Vec<&str> = vary.iter().map(|v| v.label.as_str()).collect();
        let Some(entry) = vary.iter().position(|v| v.label == label) else {
            return Err(err(
                n,
                format!(
                    "vary = \"{label}\" is not a [vary] entry; the entries: {}",
                    if labels.is_empty() {
                        "none".to_string()
                    } else {
                        labels.join(", ")
                    }
                ),
            ));
        };
        let values = match t.get("values") {
            Some(toml::Value::Array(a)) if !a.is_empty() => a.clone(),
            _ => {
                return Err(err(
                    n,
                    "needs `values`, a list of the entry's values".into(),
                ))
            }
        };
        let entry_values = &vary[entry].values;
        for v in &values {
            if !entry_values.iter().any(|e| same_value(e, v)) {
                return Err(err(
                    n,
                    format!(
                        "{v} is not one of {label}'s values: {}",
                        entry_values
                            .iter()
                            .map(value_name)
                            .collect::<Vec<_>>()
                            .join(", ")
                    ),
                ));
            }
        }
        let seeds = match t.get("seeds") {
            None => None,
            Some(v) => Some(parse_seeds(v, max_seeds).map_err(|m| err(n, format!("seeds {m}")))?),
        };
        let mut set = Vec::new();
        match t.get("set") {
            None => {}
            Some(toml::Value::Table(s)) => flatten_set(s, "", keys, file, &mut set),
            Some(_) => {
                return Err(err(
                    n,
                    "`set` must be a table: set = { \"time.fracture_volumes\" = 14.0 }".into(),
                ))
            }
        }
        for o in &mut set {
            o.line = line;
            let varied = vary.iter().any(|v| v.keys.contains(&o.key));
            if o.key == "injection.seed" || varied {
                return Err(err(
                    n,
                    format!(
                        "sets `{}`, which {}; remove it",
                        o.key,
                        if varied {
                            "[vary] varies"
                        } else {
                            "belongs to `seeds`"
                        }
                    ),
                ));
            }
        }
        if seeds.is_none() && set.is_empty() {
            return Err(err(
                n,
                "gives neither seeds nor set: nothing to change".into(),
            ));
        }
        out.push(At {
            entry,
            values,
            seeds,
            set,
        });
    }
    Ok(out)
}

/// The `[[at]]` tables a point with these assignments takes, in the file's order.
pub(super) fn matching<'a>(
    at: &'a [At],
    assignments: &'a [(usize, toml::Value)],
) -> impl Iterator<Item = &'a At> {
    at.iter().filter(move |a| {
        assignments
            .iter()
            .any(|(e, v)| *e == a.entry && a.values.iter().any(|x| same_value(x, v)))
    })
}
