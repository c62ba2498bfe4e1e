//! The sweep file's tables of keys: the `[vary]` entries (lists, ranges `{ from, to, step }`,
//! lists of tuples) and the `[set]` overrides, nested tables walked to their leaves; and the
//! names of the points the entries make.

use crate::case::locate::KeyMap;
use crate::case::{CaseError, Override};

/// The most runs one sweep may plan (a typo in a range should not plan a million runs).
pub const MAX_RUNS: usize = 10_000;

/// One `[vary]` entry: one or more keys set to each of the values in turn.
#[derive(Debug, Clone)]
pub struct Vary {
    /// The entry's key as written: `particles.friction+particles.wall_friction`.
    pub label: String,
    /// The case keys it sets.
    pub keys: Vec<String>,
    /// The values of the first key (of every key, where `linked` is empty).
    pub values: Vec<toml::Value>,
    /// For a list of tuples (`"a+b" = [[1, 2], [3, 4]]`): the other keys' values of each
    /// point, `linked[i][k - 1]` for key k at `values[i]`; empty otherwise.
    pub linked: Vec<Vec<toml::Value>>,
    /// Its line in the sweep file.
    pub line: Option<usize>,
    /// Its name in folder names: the last part of the first key (`friction`).
    pub short: String,
}

impl Vary {
    /// The value this entry gives case key number `k` (of `keys`) at the point where its first
    /// key takes `value`.
    pub fn value_of_key(&self, k: usize, value: &toml::Value) -> toml::Value {
        if k == 0 || self.linked.is_empty() {
            return value.clone();
        }
        let i = self
            .values
            .iter()
            .position(|v| v == value)
            .expect("a value of this entry");
        self.linked[i][k - 1].clone()
    }
}

/// `[vary]` entries: lists, or ranges `{ from, to, step }`; nested tables (bare dotted keys)
/// are walked to their leaves.
pub(super) fn flatten_vary(
    t: &toml::Table,
    prefix: &str,
    keys: &KeyMap,
    file: &str,
    out: &mut Vec<Vary>,
) -> Result<(), CaseError> {
    for (name, value) in t {
        let label = join(prefix, name);
        let at = format!("vary.{label}");
        let err = |message: String| CaseError {
            file: file.to_string(),
            key: at.clone(),
            line: keys.line_of(&at),
            message,
        };
        let n_keys = label.split('+').count();
        let mut linked = Vec::new();
        let values = match value {
            toml::Value::Array(a) if a.is_empty() => {
                return Err(err("is an empty list; give the values to run".into()))
            }
            toml::Value::Array(a) if a.iter().all(|v| v.is_array()) => {
                // A list of tuples: one value for each key joined by `+`, point by point.
                if n_keys < 2 {
                    return Err(err(
                        "holds lists, which give one value to each of several keys joined by `+` (\"fracture.length+mesh.nx\" = [[0.01, 5], [0.02, 10]]); one key takes a list of values".into(),
                    ));
                }
                let mut firsts = Vec::new();
                for t in a {
                    let t = t.as_array().expect("checked");
                    if t.len() != n_keys {
                        return Err(err(format!(
                            "holds {}, with {} values for the {n_keys} keys joined by `+`",
                            toml::Value::Array(t.clone()),
                            t.len()
                        )));
                    }
                    if let Some(v) = t.iter().find(|v| v.is_table() || v.is_array()) {
                        return Err(err(format!("holds {v}; each value must be a number, a string or true/false")));
                    }
                    if firsts.contains(&t[0]) {
                        return Err(err(format!(
                            "holds {} twice as the first key's value; each point's first value must differ",
                            t[0]
                        )));
                    }
                    firsts.push(t[0].clone());
                    linked.push(t[1..].to_vec());
                }
                firsts
            }
            toml::Value::Array(a) => {
                if let Some(v) = a.iter().find(|v| v.is_table() || v.is_array()) {
                    return Err(err(format!("holds {v}; each value must be a number, a string or true/false")));
                }
                a.clone()
            }
            toml::Value::Table(r) if ["from", "to", "step"].iter().any(|k| r.contains_key(*k)) => {
                range(r).map_err(err)?
            }
            toml::Value::Table(inner) => {
                flatten_vary(inner, &label, keys, file, out)?;
                continue;
            }
            v => {
                return Err(err(format!(
                    "must be a list of values ([0.2, 0.4]) or a range ({{ from = 0.1, to = 1.0, step = 0.1 }}), got {v}"
                )))
            }
        };
        let case_keys: Vec<String> = label
            .split('+')
            .map(|k| k.split('.').map(str::trim).collect::<Vec<_>>().join("."))
            .collect();
        if case_keys
            .iter()
            .any(|k| k.is_empty() || k.split('.').any(str::is_empty))
        {
            return Err(err(
                "each key joined by `+` must be a dotted case key, e.g. \"particles.friction+particles.wall_friction\"".into(),
            ));
        }
        let short = case_keys[0]
            .rsplit('.')
            .next()
            .unwrap_or(&case_keys[0])
            .to_string();
        out.push(Vary {
            label: label.clone(),
            keys: case_keys,
            values,
            linked,
            line: keys.line_of(&at),
            short,
        });
    }
    Ok(())
}

/// The values of `{ from, to, step }`: from, from + step, ... up to `to` included (within
/// 1e-9 of a step), rounded to 12 significant digits so that 0.1 steps read 0.3, not
/// 0.30000000000000004. All three integers: integer values.
fn range(r: &toml::Table) -> Result<Vec<toml::Value>, String> {
    if let Some(k) = r
        .keys()
        .find(|k| !["from", "to", "step"].contains(&k.as_str()))
    {
        return Err(format!(
            "a range takes from, to and step, not `{k}`: {{ from = 0.1, to = 1.0, step = 0.1 }}"
        ));
    }
    let get = |k: &str| -> Result<f64, String> {
        match r.get(k) {
            Some(toml::Value::Float(f)) => Ok(*f),
            Some(toml::Value::Integer(i)) => Ok(*i as f64),
            Some(v) => Err(format!("the range's `{k}` must be a number, got {v}")),
            None => Err(format!(
                "the range needs `{k}`: {{ from = 0.1, to = 1.0, step = 0.1 }}"
            )),
        }
    };
    let (from, to, step) = (get("from")?, get("to")?, get("step")?);
    if !(from.is_finite() && to.is_finite() && step.is_finite() && step > 0.0 && to >= from) {
        return Err(format!(
            "the range needs finite numbers with step > 0 and to >= from, got from = {from}, to = {to}, step = {step}"
        ));
    }
    let n = ((to - from) / step + 1e-9).floor() + 1.0;
    if n > MAX_RUNS as f64 {
        return Err(format!("the range holds {n} values, more than {MAX_RUNS}"));
    }
    let ints = ["from", "to", "step"]
        .iter()
        .all(|k| matches!(r.get(*k), Some(toml::Value::Integer(_))));
    Ok((0..n as usize)
        .map(|i| {
            let x = from + i as f64 * step;
            if ints {
                toml::Value::Integer(x.round() as i64)
            } else {
                toml::Value::Float(format!("{x:.11e}").parse().unwrap_or(x))
            }
        })
        .collect())
}

/// `[set]` entries, nested tables walked to their leaves.
pub(super) fn flatten_set(
    t: &toml::Table,
    prefix: &str,
    keys: &KeyMap,
    file: &str,
    out: &mut Vec<Override>,
) {
    for (name, value) in t {
        let key = join(prefix, name);
        match value {
            toml::Value::Table(inner) => flatten_set(inner, &key, keys, file, out),
            v => out.push(Override::from_file(
                &key,
                v.clone(),
                file,
                keys.line_of(&format!("set.{key}")),
            )),
        }
    }
}

fn join(prefix: &str, name: &str) -> String {
    if prefix.is_empty() {
        name.to_string()
    } else {
        format!("{prefix}.{name}")
    }
}

/// `friction-0.4`, `friction-0.4-viscosity-0.01`, or `base` for a point that varies nothing.
pub(super) fn point_name(vary: &[Vary], assignments: &[(usize, toml::Value)]) -> String {
    if assignments.is_empty() {
        return "base".into();
    }
    assignments
        .iter()
        .map(|(e, v)| format!("{}-{}", vary[*e].short, value_name(v)))
        .collect::<Vec<_>>()
        .join("-")
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || "._+-".contains(c) {
                c
            } else {
                '_'
            }
        })
        .collect()
}

/// A value as a folder name reads it: `0.4`, `0.01`, `1e-4`, `7e10`, `20`, `centre`.
pub fn value_name(v: &toml::Value) -> String {
    match v {
        toml::Value::Float(f) if *f == 0.0 => "0".into(),
        toml::Value::Float(f) if f.abs() >= 1e5 || f.abs() < 1e-3 => format!("{f:e}"),
        toml::Value::Float(f) => format!("{f}"),
        toml::Value::String(s) => s.clone(),
        v => v.to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranges_include_their_end_and_read_cleanly() {
        let t: toml::Table = toml::from_str("from = 0.1\nto = 1.0\nstep = 0.1").unwrap();
        let v = range(&t).unwrap();
        assert_eq!(v.len(), 10);
        assert_eq!(v[2], toml::Value::Float(0.3));
        assert_eq!(v[9], toml::Value::Float(1.0));
        let t: toml::Table = toml::from_str("from = 10\nto = 30\nstep = 10").unwrap();
        assert_eq!(range(&t).unwrap()[2], toml::Value::Integer(30));
        let t: toml::Table = toml::from_str("from = 1\nto = 0\nstep = 1").unwrap();
        assert!(range(&t).is_err());
    }
}
