//! Comparison of runs: the sealing metrics side by side, the differences over time of the
//! pressure difference, outlet flow and cumulative loss, and the spread over several runs.
//! Everything is recomputed from the results folders (timeseries.csv), so runs from any
//! backend pair or a cluster compare alike.

use super::timeseries::{read_csv, summarize, Row, SealingMetrics};
use crate::case::Case;
use anyhow::{Context, Result};
use serde::Serialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// One run read back from its folder.
#[derive(Debug, Clone)]
pub struct RunData {
    pub dir: PathBuf,
    pub label: String,
    pub rows: Vec<Row>,
    pub metrics: SealingMetrics,
    /// summary.json as written (backends, status, wall time).
    pub summary: serde_json::Value,
    /// The resolved case (case.toml read by this fracseal, defaults filled in) flattened to
    /// dotted keys (`particles.friction`) with their TOML values, and the backends
    /// (`backends.fluid`, `backends.particles`).
    pub settings: BTreeMap<String, String>,
}

/// A TOML table flattened to dotted keys and TOML-written values.
fn flatten(prefix: &str, v: &toml::Value, out: &mut BTreeMap<String, String>) {
    match v {
        toml::Value::Table(t) => {
            for (k, v) in t {
                let key = if prefix.is_empty() {
                    k.clone()
                } else {
                    format!("{prefix}.{k}")
                };
                flatten(&key, v, out);
            }
        }
        other => {
            out.insert(prefix.to_string(), other.to_string());
        }
    }
}

/// The settings whose values differ between the runs (a key missing in a run differs from
/// any value), the title left out.
pub fn differing_settings(runs: &[RunData]) -> Vec<String> {
    let mut keys: Vec<&String> = runs.iter().flat_map(|r| r.settings.keys()).collect();
    keys.sort();
    keys.dedup();
    keys.into_iter()
        // Neither changes a result (the title is a label, the interval wall-clock seconds).
        .filter(|k| !matches!(k.as_str(), "title" | "output.checkpoint_interval"))
        .filter(|k| {
            let first = runs[0].settings.get(*k);
            runs.iter().any(|r| r.settings.get(*k) != first)
        })
        .cloned()
        .collect()
}

/// Label each run by what differs between the runs' cases (`particles.friction = 0.2`),
/// the folder's name where nothing differs or two runs would read the same. Returns the
/// differing keys.
pub fn label_by_differences(runs: &mut [RunData]) -> Vec<String> {
    let keys = differing_settings(runs);
    let labels: Vec<String> = runs
        .iter()
        .map(|r| {
            keys.iter()
                .map(|k| {
                    let v = r.settings.get(k).map(String::as_str).unwrap_or("(unset)");
                    format!("{k} = {v}")
                })
                .collect::<Vec<_>>()
                .join(", ")
        })
        .collect();
    for (i, r) in runs.iter_mut().enumerate() {
        let name = r
            .dir
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_else(|| r.dir.display().to_string());
        let unique = labels.iter().filter(|l| **l == labels[i]).count() == 1;
        r.label = match (labels[i].is_empty(), unique) {
            (false, true) => labels[i].clone(),
            (false, false) => format!("{} ({name})", labels[i]),
            (true, _) => name,
        };
    }
    keys
}

/// A run's summary.json: `Null` where there is none (a run that has not written one yet:
/// `compare` then shows its status as unknown); an error naming the file where it is not a
/// JSON object, or a field `compare` uses has the wrong type (a silent default would compare
/// a corrupt summary as if it were sound).
pub fn read_summary(path: &Path) -> Result<serde_json::Value> {
    let bytes = match std::fs::read(path) {
        Ok(b) => b,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(serde_json::Value::Null),
        Err(e) => return Err(e).with_context(|| format!("cannot read {}", path.display())),
    };
    let value: serde_json::Value = serde_json::from_slice(&bytes).with_context(|| {
        format!(
            "{} is not valid JSON (a corrupt or truncated summary; fracseal writes it whole)",
            path.display()
        )
    })?;
    anyhow::ensure!(
        value.is_object(),
        "{} is not a run's summary: a JSON object was expected",
        path.display()
    );
    for (key, number) in [
        ("single_phase_pressure_difference_pa", true),
        ("wall_time_s", true),
        ("status", false),
        ("reason", false),
        ("fluid_backend", false),
        ("particle_backend", false),
    ] {
        let v = &value[key];
        let fits = v.is_null() || if number { v.is_number() } else { v.is_string() };
        anyhow::ensure!(
            fits,
            "{}: `{key}` is {v}, expected {}",
            path.display(),
            if number { "a number" } else { "a string" }
        );
    }
    Ok(value)
}

/// Read a results folder and recompute its metrics with the case's own criteria.
pub fn load_run(dir: &Path) -> Result<RunData> {
    let csv = dir.join("timeseries.csv");
    let file = std::fs::File::open(&csv).with_context(|| {
        format!(
            "{}: not a results folder (no timeseries.csv)",
            dir.display()
        )
    })?;
    let rows = read_csv(std::io::BufReader::new(file))
        .with_context(|| format!("reading {}", csv.display()))?;
    let case = Case::load(&dir.join("case.toml"))
        .with_context(|| format!("{}: reading the resolved case", dir.display()))?;
    let summary = read_summary(&dir.join("summary.json"))?;
    let metrics = summarize(
        &rows,
        &case.sealing,
        super::timeseries::FILTER_WINDOW_S,
        summary["single_phase_pressure_difference_pa"].as_f64(),
    );
    let label = match (
        summary["fluid_backend"].as_str(),
        summary["particle_backend"].as_str(),
    ) {
        (Some(f), Some(p)) => format!("{} ({f}+{p})", dir.display()),
        _ => dir.display().to_string(),
    };
    // The case as this fracseal resolves it, every default filled in: a run of an older
    // version, whose case.toml lacks the keys added since, then differs from a new run only
    // where a value does.
    let mut settings = BTreeMap::new();
    let value = toml::Value::try_from(&case).expect("a case serialises to TOML");
    flatten("", &value, &mut settings);
    for (key, field) in [
        ("backends.fluid", "fluid_backend"),
        ("backends.particles", "particle_backend"),
    ] {
        if let Some(b) = summary[field].as_str() {
            settings.insert(key.to_string(), b.to_string());
        }
    }
    Ok(RunData {
        dir: dir.to_path_buf(),
        label,
        rows,
        metrics,
        summary,
        settings,
    })
}

/// Maximum and RMS of the difference B - A over A's times (B interpolated linearly), over the
/// time both runs cover.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Difference {
    pub max_abs: f64,
    pub rms: f64,
    /// max |B - A| over max |A|.
    pub max_relative: f64,
}

fn interpolate(rows: &[Row], t: f64, f: fn(&Row) -> f64) -> Option<f64> {
    let i = rows.partition_point(|r| r.time_s < t);
    if i == 0 {
        return (rows.first()?.time_s == t).then(|| f(&rows[0]));
    }
    let (a, b) = (rows.get(i - 1)?, rows.get(i)?);
    let w = (t - a.time_s) / (b.time_s - a.time_s);
    Some(f(a) + w * (f(b) - f(a)))
}

pub fn difference(a: &[Row], b: &[Row], f: fn(&Row) -> f64) -> Difference {
    let (mut max_abs, mut sum2, mut n, mut scale) = (0.0_f64, 0.0, 0usize, 0.0_f64);
    for r in a {
        if let Some(vb) = interpolate(b, r.time_s, f) {
            let d = vb - f(r);
            max_abs = max_abs.max(d.abs());
            sum2 += d * d;
            n += 1;
            scale = scale.max(f(r).abs());
        }
    }
    let rms = if n > 0 {
        (sum2 / n as f64).sqrt()
    } else {
        f64::NAN
    };
    Difference {
        max_abs,
        rms,
        max_relative: if scale > 0.0 {
            max_abs / scale
        } else {
            f64::NAN
        },
    }
}

/// A quantity of a row, by name.
pub type Series = (&'static str, fn(&Row) -> f64);

/// The quantities compared over time.
pub const SERIES: [Series; 3] = [
    ("pressure_difference_pa", |r| r.pressure_difference_pa),
    ("outlet_flow_m3_s", |r| r.outlet_flow_m3_s),
    ("cumulative_loss_m3", |r| r.cumulative_loss_m3),
];

/// Scalar metrics compared side by side (name, value).
pub fn metric_values(m: &SealingMetrics) -> Vec<(&'static str, f64)> {
    let o = |v: Option<f64>| v.unwrap_or(f64::NAN);
    vec![
        ("sealed", if m.sealed { 1.0 } else { 0.0 }),
        ("first_bridge_time_s", o(m.first_bridge_time_s)),
        (
            "injected_fracture_volumes_at_first_bridge",
            o(m.injected_fracture_volumes_at_first_bridge),
        ),
        ("first_bridge_depth_m", o(m.first_bridge_depth_m)),
        ("bridging_time_s", o(m.bridging_time_s)),
        (
            "injected_fracture_volumes_at_bridging",
            o(m.injected_fracture_volumes_at_bridging),
        ),
        ("seal_depth_m", o(m.seal_depth_m)),
        ("seal_length_m", o(m.seal_length_m)),
        ("seal_porosity", o(m.seal_porosity)),
        (
            "max_pressure_difference_raw_pa",
            m.max_pressure_difference_raw_pa,
        ),
        (
            "max_pressure_difference_filtered_pa",
            m.max_pressure_difference_filtered_pa,
        ),
        (
            "final_pressure_difference_pa",
            m.final_pressure_difference_pa,
        ),
        ("final_outlet_flow_m3_s", m.final_outlet_flow_m3_s),
        ("cumulative_loss_m3", m.cumulative_loss_m3),
        ("loss_before_seal_m3", m.loss_before_seal_m3),
    ]
}

/// A metric as the table prints it: a boolean as a boolean, a missing value as missing.
#[derive(Debug, Clone, PartialEq)]
pub enum MetricValue {
    Bool(bool),
    Number(Option<f64>),
    Text(String),
}

impl std::fmt::Display for MetricValue {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            MetricValue::Bool(b) => write!(f, "{b}"),
            MetricValue::Number(Some(v)) if v.is_finite() => write!(f, "{v:.5e}"),
            MetricValue::Number(_) => write!(f, "-"),
            MetricValue::Text(t) => write!(f, "{t}"),
        }
    }
}

/// The metrics side by side as `compare` prints them (name, value), the same rows as
/// [`metric_values`] (which holds `sealed` as 1 or 0 for the spread) plus the bridge type.
pub fn metric_table(m: &SealingMetrics) -> Vec<(&'static str, MetricValue)> {
    let mut rows: Vec<(&'static str, MetricValue)> = metric_values(m)
        .into_iter()
        .map(|(name, v)| {
            let value = if name == "sealed" {
                MetricValue::Bool(m.sealed)
            } else {
                MetricValue::Number(v.is_finite().then_some(v))
            };
            (name, value)
        })
        .collect();
    rows.push(("bridge_type", MetricValue::Text(m.bridge_type.clone())));
    rows
}

/// Mean and sample standard deviation of each metric over several runs.
#[derive(Debug, Clone, Serialize)]
pub struct Spread {
    pub metric: &'static str,
    pub mean: f64,
    pub std: f64,
    pub n: usize,
}

pub fn spread(runs: &[RunData]) -> Vec<Spread> {
    let table: Vec<Vec<(&'static str, f64)>> =
        runs.iter().map(|r| metric_values(&r.metrics)).collect();
    (0..table[0].len())
        .map(|k| {
            let vals: Vec<f64> = table
                .iter()
                .map(|t| t[k].1)
                .filter(|v| v.is_finite())
                .collect();
            let n = vals.len();
            let mean = vals.iter().sum::<f64>() / n.max(1) as f64;
            let var = if n > 1 {
                vals.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1) as f64
            } else {
                f64::NAN
            };
            Spread {
                metric: table[0][k].0,
                mean: if n > 0 { mean } else { f64::NAN },
                std: var.sqrt(),
                n,
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rows(f: impl Fn(f64) -> f64) -> Vec<Row> {
        (0..=100)
            .map(|i| {
                let t = i as f64 * 1e-3;
                Row {
                    time_s: t,
                    injected_fracture_volumes: t,
                    pressure_difference_pa: f(t),
                    inlet_flow_m3_s: 0.0,
                    outlet_flow_m3_s: 0.0,
                    cumulative_loss_m3: 0.0,
                    particles_in_fracture: 0,
                    immobile_in_fracture: 0,
                    closed_slices: 0,
                    seal_start_m: f64::NAN,
                    seal_depth_m: f64::NAN,
                    seal_porosity: f64::NAN,
                    bridge: "none".into(),
                    particle_bridges: Some(0),
                    deepest_bridge_m: None,
                    particles_asleep: None,
                }
            })
            .collect()
    }

    #[test]
    fn the_table_prints_booleans_as_booleans_and_missing_values_as_missing() {
        let m = crate::analysis::timeseries::summarize(
            &rows(|_| 100.0),
            &Default::default(),
            1e-3,
            None,
        );
        let t = metric_table(&m);
        let get = |name: &str| t.iter().find(|r| r.0 == name).unwrap().1.to_string();
        assert_eq!(get("sealed"), "false");
        assert_eq!(get("bridging_time_s"), "-");
        assert_eq!(get("max_pressure_difference_raw_pa"), "1.00000e2");
        assert_eq!(get("bridge_type"), "none");
        assert_eq!(MetricValue::Bool(true).to_string(), "true");
    }

    #[test]
    fn runs_are_labelled_by_what_differs() {
        let run = |dir: &str, settings: &[(&str, &str)]| RunData {
            dir: PathBuf::from("/results").join(dir),
            label: String::new(),
            rows: rows(|_| 0.0),
            metrics: crate::analysis::timeseries::summarize(
                &rows(|_| 0.0),
                &Default::default(),
                1e-3,
                None,
            ),
            summary: serde_json::Value::Null,
            settings: settings
                .iter()
                .map(|(k, v)| (k.to_string(), v.to_string()))
                .collect(),
        };
        let mut runs = vec![
            run(
                "a",
                &[
                    ("title", "\"x\""),
                    ("particles.friction", "0.6"),
                    ("fluid.viscosity", "0.01"),
                ],
            ),
            run(
                "b",
                &[
                    ("title", "\"y\""),
                    ("particles.friction", "0.2"),
                    ("fluid.viscosity", "0.01"),
                ],
            ),
            run(
                "c",
                &[
                    ("title", "\"z\""),
                    ("particles.friction", "0.2"),
                    ("fluid.viscosity", "0.01"),
                ],
            ),
        ];
        assert_eq!(label_by_differences(&mut runs), vec!["particles.friction"]);
        assert_eq!(runs[0].label, "particles.friction = 0.6");
        // Two runs alike in their cases (seeds of one case, say) keep their folder names.
        assert_eq!(runs[1].label, "particles.friction = 0.2 (b)");
        let mut same = vec![run("a", &[("k", "1")]), run("b", &[("k", "1")])];
        assert!(label_by_differences(&mut same).is_empty());
        assert_eq!((same[0].label.as_str(), same[1].label.as_str()), ("a", "b"));
    }

    /// A corrupt summary.json is an error naming the file, not a run without a summary
    /// (status "unknown", the single-phase pressure from the first row).
    #[test]
    fn a_corrupt_summary_is_an_error_naming_the_file() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("summary.json");
        assert_eq!(
            read_summary(&p).unwrap(),
            serde_json::Value::Null,
            "none yet"
        );
        for (text, what) in [
            (r#"{"status": "compl"#, "is not valid JSON"),
            ("[1, 2]", "a JSON object was expected"),
            (r#"{"status": 3}"#, "`status` is 3, expected a string"),
            (
                r#"{"single_phase_pressure_difference_pa": "12000"}"#,
                "expected a number",
            ),
        ] {
            std::fs::write(&p, text).unwrap();
            let e = format!("{:#}", read_summary(&p).unwrap_err());
            assert!(
                e.contains(what) && e.contains(&p.display().to_string()),
                "{e}"
            );
        }
        std::fs::write(&p, r#"{"status": "complete", "reason": null}"#).unwrap();
        assert_eq!(read_summary(&p).unwrap()["status"], "complete");
    }

    #[test]
    fn difference_of_offset_series() {
        let a = rows(|t| 100.0 * t);
        let b = rows(|t| 100.0 * t + 2.0);
        let d = difference(&a, &b, SERIES[0].1);
        assert!((d.max_abs - 2.0).abs() < 1e-12 && (d.rms - 2.0).abs() < 1e-12);
        assert!((d.max_relative - 0.2).abs() < 1e-12);
        // Interpolation between samples of B at half-shifted times.
        let c: Vec<Row> = rows(|t| 100.0 * t)
            .into_iter()
            .map(|mut r| {
                r.time_s += 0.5e-3;
                r.pressure_difference_pa = 100.0 * r.time_s;
                r
            })
            .collect();
        assert!(difference(&a, &c, SERIES[0].1).max_abs < 1e-12);
    }
}
