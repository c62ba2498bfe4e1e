//! The swept parameters as the figures draw them: each `[vary]` entry's points, in series
//! (a grid's other entries' values), sorted along its x axis (numbers, linear or log, or
//! categories), and each point's label.

use super::Collected;
use crate::analysis::style;
use serde_json::Value;

/// A swept parameter's points and how they are drawn.
pub(super) struct Family {
    /// The `[vary]` entry.
    pub(super) entry: usize,
    pub(super) label: String,
    /// The parameter's name and unit ("particle and wall friction").
    pub(super) title: String,
    /// Series: (label, points sorted by the parameter); one-at-a-time one unlabelled series.
    pub(super) groups: Vec<(String, Vec<usize>)>,
}

fn value_text(v: Option<&Value>) -> String {
    match v {
        None | Some(Value::Null) => "(unset)".into(),
        Some(Value::String(s)) => s.clone(),
        Some(v) => v.to_string(),
    }
}

/// The x axis of a family: numbers (linear or log) or categories.
pub(super) enum Axis {
    Linear,
    /// log10 of the values on the axis (positive values spanning two decades or more).
    Log,
    /// Categories: the index into these names.
    Categories(Vec<String>),
}

impl Axis {
    pub(super) fn of(values: &[&Value]) -> Axis {
        let nums: Option<Vec<f64>> = values.iter().map(|v| v.as_f64()).collect();
        match nums {
            Some(v) if !v.is_empty() => {
                let lo = v.iter().copied().fold(f64::INFINITY, f64::min);
                let hi = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
                if lo > 0.0 && hi / lo >= 100.0 {
                    Axis::Log
                } else {
                    Axis::Linear
                }
            }
            _ => {
                let mut names: Vec<String> = values.iter().map(|v| value_text(Some(v))).collect();
                names.sort();
                names.dedup();
                Axis::Categories(names)
            }
        }
    }

    pub(super) fn x(&self, v: Option<&Value>) -> f64 {
        match self {
            Axis::Linear => v.and_then(Value::as_f64).unwrap_or(f64::NAN),
            Axis::Log => v.and_then(Value::as_f64).map_or(f64::NAN, f64::log10),
            Axis::Categories(names) => {
                let t = value_text(v);
                names
                    .iter()
                    .position(|n| *n == t)
                    .map_or(f64::NAN, |i| i as f64)
            }
        }
    }

    pub(super) fn tick(&self, x: f64) -> String {
        match self {
            Axis::Linear => style::short_number(x),
            Axis::Log => style::short_number(10f64.powf(x)),
            Axis::Categories(names) => {
                let i = x.round();
                if (x - i).abs() < 1e-6 && i >= 0.0 {
                    names.get(i as usize).cloned().unwrap_or_default()
                } else {
                    String::new()
                }
            }
        }
    }
}

/// A file name part from a `[vary]` label.
pub(super) fn slug(label: &str) -> String {
    let s: String = label
        .chars()
        .map(|c| if c.is_ascii_alphanumeric() { c } else { '-' })
        .collect();
    s.split('-')
        .filter(|p| !p.is_empty())
        .collect::<Vec<_>>()
        .join("-")
}

impl Collected {
    /// The label of point `i` in figures and tables: `particles.friction = 0.4` (the entries
    /// that made it, a grid's point by every entry; an entry of several keys by its first,
    /// which keeps legends short: the figure's axis names the whole entry).
    pub fn point_label(&self, i: usize) -> String {
        let m = &self.manifest;
        let entries: Vec<usize> = if m.mode == "grid" {
            (0..m.vary.len()).collect()
        } else {
            m.points[i].families.clone()
        };
        let label = entries
            .iter()
            .map(|&e| {
                format!(
                    "{} = {}",
                    m.vary[e].keys.first().unwrap_or(&m.vary[e].label),
                    value_text(m.points[i].values.get(e))
                )
            })
            .collect::<Vec<_>>()
            .join(", ");
        if label.is_empty() {
            m.points[i].name.clone()
        } else {
            label
        }
    }

    pub(super) fn families(&self) -> Vec<Family> {
        let m = &self.manifest;
        (0..m.vary.len())
            .map(|e| {
                let axis_of = |i: usize| m.points[i].values.get(e);
                let mut groups: Vec<(String, Vec<usize>)> = Vec::new();
                if m.mode == "grid" {
                    // One series per combination of the other entries' values.
                    for i in 0..m.points.len() {
                        let others = (0..m.vary.len())
                            .filter(|&o| o != e)
                            .map(|o| {
                                format!(
                                    "{} = {}",
                                    m.vary[o].label,
                                    value_text(m.points[i].values.get(o))
                                )
                            })
                            .collect::<Vec<_>>()
                            .join(", ");
                        match groups.iter_mut().find(|g| g.0 == others) {
                            Some(g) => g.1.push(i),
                            None => groups.push((others, vec![i])),
                        }
                    }
                } else {
                    groups.push((
                        String::new(),
                        (0..m.points.len())
                            .filter(|&i| m.points[i].families.contains(&e))
                            .collect(),
                    ));
                }
                let values: Vec<&Value> = groups
                    .iter()
                    .flat_map(|g| &g.1)
                    .filter_map(|&i| axis_of(i))
                    .collect();
                let axis = Axis::of(&values);
                for g in groups.iter_mut() {
                    g.1.sort_by(|&a, &b| axis.x(axis_of(a)).total_cmp(&axis.x(axis_of(b))));
                }
                Family {
                    entry: e,
                    label: m.vary[e].label.clone(),
                    title: crate::case::keys::vary_label(&m.vary[e].label),
                    groups,
                }
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn short_numbers_and_slugs() {
        assert_eq!(style::short_number(0.4), "0.4");
        assert_eq!(style::short_number(0.25), "0.25");
        assert_eq!(style::short_number(150.0), "150");
        assert_eq!(style::short_number(1e-4), "1.00e-4");
        assert_eq!(style::short_number(70e9), "7.00e10");
        assert_eq!(
            slug("particles.friction+particles.wall_friction"),
            "particles-friction-particles-wall-friction"
        );
    }

    #[test]
    fn log_axis_for_decades_and_categories_for_text() {
        let v = [serde_json::json!(1e-4), serde_json::json!(0.15)];
        let refs: Vec<&Value> = v.iter().collect();
        let a = Axis::of(&refs);
        assert!(matches!(a, Axis::Log));
        assert!((a.x(Some(&v[0])) + 4.0).abs() < 1e-12);
        assert_eq!(a.tick(-4.0), "1.00e-4");
        let v = [serde_json::json!("b"), serde_json::json!("a")];
        let refs: Vec<&Value> = v.iter().collect();
        let a = Axis::of(&refs);
        assert_eq!(a.x(Some(&v[0])), 1.0);
        assert_eq!(a.tick(0.0), "a");
        assert_eq!(a.tick(0.5), "");
    }
}
