//! A sweep folder's runs read back as rows, whoever ran them, and their regimes.
//!
//! A sweep folder holds `sweep.json` (the [`Manifest`]: the points, their varied values, the
//! runs and the case hash each run must have), `cases/<run>.toml` (each run's resolved case),
//! `runs/<run>/` (each run's results folder) and `logs/<run>.log` (what the run printed).
//! [`read_runs`] reads the manifest and every run's summary.json, whoever ran them (the local
//! sweep, a SLURM array); the tables are made from these rows ([`super::tables`]).
//!
//! Regimes, per run: **stable seal**: `sealed` and not `seal_lost`; **seal that collapsed**:
//! not a stable seal, and at least one seal loss (`collapses` >= 1); **no seal**: the rest.
//! A point's regime is the most common over its complete runs; it is *called* where the 95 %
//! Wilson interval of that share lies above one half, and "indicative" otherwise.

use super::stats;
use crate::analysis::timeseries::SealingMetrics;
use anyhow::Result;
use serde_json::{Map, Value};
use std::path::Path;

pub use super::manifest::{wedge, Manifest, ManifestPoint, ManifestRun, ManifestVary, MANIFEST};

/// A run's regime (module docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Regime {
    Stable,
    Collapsed,
    NoSeal,
}

impl Regime {
    pub fn name(self) -> &'static str {
        match self {
            Regime::Stable => "stable seal",
            Regime::Collapsed => "seal that collapsed",
            Regime::NoSeal => "no seal",
        }
    }
    pub const ALL: [Regime; 3] = [Regime::Stable, Regime::Collapsed, Regime::NoSeal];

    /// The most common regime of `runs` and how many runs have it; a tie goes to the first of
    /// [`Regime::ALL`] (stable before collapsed before none). No runs: (Stable, 0).
    pub fn mode<'a>(runs: impl IntoIterator<Item = &'a RunRow>) -> (Regime, usize) {
        let mut counts = [0usize; 3];
        for r in runs {
            counts[Regime::ALL
                .iter()
                .position(|&g| g == r.regime())
                .unwrap_or(2)] += 1;
        }
        let (best, &k) = counts
            .iter()
            .enumerate()
            .max_by_key(|(j, c)| (**c, usize::MAX - j))
            .expect("three regimes");
        (Regime::ALL[best], k)
    }
}

/// One run of a sweep folder, as its results folder says.
#[derive(Debug, Clone)]
pub struct RunRow {
    /// Index of its point in the manifest.
    pub point: usize,
    pub name: String,
    pub seed: u64,
    /// complete, partial, running, "not run", "other case" (a results folder of another
    /// case hash), or "unreadable".
    pub status: String,
    pub reason: Option<String>,
    /// summary.json (empty where there is none).
    pub summary: Map<String, Value>,
    /// Its sealing metrics, typed (None without a summary; a complete run's summary that does
    /// not hold them makes the run "unreadable").
    pub metrics: Option<SealingMetrics>,
    /// Fracture volumes injected by the end.
    pub injected_fracture_volumes: Option<f64>,
}

impl RunRow {
    pub fn complete(&self) -> bool {
        self.status == "complete"
    }
    /// A numeric summary key by name, for the tables that list every metric (points.csv);
    /// named metrics are read through [`RunRow::metrics`].
    pub fn number(&self, key: &str) -> Option<f64> {
        match self.summary.get(key)? {
            Value::Bool(b) => Some(f64::from(u8::from(*b))),
            v => v.as_f64(),
        }
    }
    pub fn sealed(&self) -> bool {
        self.metrics.as_ref().is_some_and(|m| m.sealed)
    }
    pub fn regime(&self) -> Regime {
        match &self.metrics {
            Some(m) if m.sealed && !m.seal_lost => Regime::Stable,
            Some(m) if m.collapses >= 1 => Regime::Collapsed,
            _ => Regime::NoSeal,
        }
    }
    pub fn bridge(&self) -> Option<&str> {
        self.metrics.as_ref().map(|m| m.bridge_type.as_str())
    }
    /// A metric of the run, None where it has none (not a number, or no metrics).
    pub fn metric(&self, f: impl Fn(&SealingMetrics) -> Option<f64>) -> Option<f64> {
        self.metrics.as_ref().and_then(f).filter(|v| v.is_finite())
    }
    pub fn seal_depth_m(&self) -> Option<f64> {
        self.metric(|m| m.seal_depth_m)
    }

    /// The row of a summary: its status against the planned case hash, its metrics.
    pub(super) fn from_summary(point: usize, run: &ManifestRun, m: Map<String, Value>) -> RunRow {
        let status = m.get("status").and_then(Value::as_str).unwrap_or("unknown");
        let hash = m.get("case_hash").and_then(Value::as_str);
        let mut row = RunRow {
            point,
            name: run.name.clone(),
            seed: run.seed,
            status: if hash.is_some_and(|h| h != run.case_hash) {
                "other case".into()
            } else {
                status.into()
            },
            reason: m.get("reason").and_then(Value::as_str).map(str::to_string),
            metrics: None,
            injected_fracture_volumes: m.get("injected_fracture_volumes").and_then(Value::as_f64),
            summary: m,
        };
        match serde_json::from_value::<SealingMetrics>(Value::Object(row.summary.clone())) {
            Ok(metrics) => row.metrics = Some(metrics),
            Err(e) if row.complete() => {
                row.status = "unreadable".into();
                row.reason = Some(format!("summary.json holds no sealing metrics: {e}"));
            }
            Err(_) => {}
        }
        row
    }
}

/// A sweep folder read back.
#[derive(Debug, Clone)]
pub struct Collected {
    pub manifest: Manifest,
    pub runs: Vec<RunRow>,
}

/// The state of one run folder, from its summary.json.
pub fn read_run(dir: &Path, run: &ManifestRun, point: usize) -> RunRow {
    let path = dir.join("runs").join(&run.name).join("summary.json");
    let without = |status: &str| RunRow {
        point,
        name: run.name.clone(),
        seed: run.seed,
        status: status.into(),
        reason: None,
        summary: Map::new(),
        metrics: None,
        injected_fracture_volumes: None,
    };
    let Ok(bytes) = std::fs::read(&path) else {
        return without("not run");
    };
    match serde_json::from_slice::<Value>(&bytes) {
        Ok(Value::Object(m)) => RunRow::from_summary(point, run, m),
        _ => without("unreadable"),
    }
}

/// Read a sweep folder: its manifest and every planned run's state and summary.
pub fn read_runs(dir: &Path) -> Result<Collected> {
    let manifest = Manifest::read(dir)?;
    let runs = manifest
        .points
        .iter()
        .enumerate()
        .flat_map(|(i, p)| p.runs.iter().map(move |r| read_run(dir, r, i)))
        .collect();
    Ok(Collected { manifest, runs })
}

impl Collected {
    /// The complete runs of point `i`.
    pub fn complete_runs(&self, i: usize) -> Vec<&RunRow> {
        self.runs
            .iter()
            .filter(|r| r.point == i && r.complete())
            .collect()
    }

    /// The mean of a metric over point `i`'s complete runs that have it.
    pub(super) fn mean(&self, i: usize, f: impl Fn(&SealingMetrics) -> Option<f64>) -> Option<f64> {
        let v: Vec<f64> = self
            .complete_runs(i)
            .iter()
            .filter_map(|r| r.metric(&f))
            .collect();
        stats::mean_std(&v).0
    }
    /// The sealing probability of point `i`: (sealed, complete runs, Wilson interval).
    pub fn sealing(&self, i: usize) -> (usize, usize, (f64, f64)) {
        let runs = self.complete_runs(i);
        let k = runs.iter().filter(|r| r.sealed()).count();
        (k, runs.len(), stats::wilson(k, runs.len()))
    }

    /// The entries where point `i` differs from the base case's value.
    pub(crate) fn differs(&self, i: usize) -> Vec<usize> {
        let m = &self.manifest;
        (0..m.vary.len())
            .filter(|&e| m.points[i].values.get(e) != Some(&m.vary[e].base_value))
            .collect()
    }

    /// The entries point `i` is judged in: one-at-a-time, the entries whose lists made it;
    /// grid, the entries where it differs from the base (all of them at the base itself).
    pub fn judged_families(&self, i: usize) -> Vec<usize> {
        let m = &self.manifest;
        if m.mode != "grid" {
            return m.points[i].families.clone();
        }
        let differ = self.differs(i);
        if differ.is_empty() {
            (0..m.vary.len()).collect()
        } else {
            differ
        }
    }

    /// The points of one family: one-at-a-time, those its list made; grid, those that differ
    /// from the base in this entry alone, and the base.
    pub(crate) fn members(&self, family: usize) -> Vec<usize> {
        (0..self.manifest.points.len())
            .filter(|&i| {
                if self.manifest.mode == "grid" {
                    let d = self.differs(i);
                    d.is_empty() || d == [family]
                } else {
                    self.manifest.points[i].families.contains(&family)
                }
            })
            .collect()
    }
}

/// One row of regime.csv: a point judged in one of its families.
#[derive(Debug, Clone)]
pub struct RegimeRow {
    pub point: String,
    /// The `[vary]` entry judged.
    pub family: String,
    /// The point's value of it.
    pub value: String,
    pub wedge: String,
    pub paper_wedge: bool,
    /// Complete runs.
    pub complete: usize,
    /// Runs per regime: stable, collapsed, no seal.
    pub counts: [usize; 3],
    /// The most common regime ("" without complete runs).
    pub regime: String,
    /// Wilson interval of the most common regime's share.
    pub regime_share: (f64, f64),
    /// Its interval lies above one half.
    pub regime_called: bool,
    /// The most common bridge type.
    pub bridge_type: String,
    /// Mean seal depth over the runs with a sealing zone.
    pub seal_depth_m: Option<f64>,
    /// The paper's finding there, in its words ("" where it has none).
    pub paper: String,
    pub paper_section: String,
    /// Runs that behave as the paper says, of the complete runs, with the Wilson interval.
    pub as_paper: Option<(usize, usize, (f64, f64))>,
    /// yes, no, indicative or n.a.
    pub agrees: String,
    pub note: String,
}
