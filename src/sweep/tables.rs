//! The tables of a sweep folder, made from its rows ([`super::collect`]):
//!
//! - `sweep.csv`: one row per run: the varied values, seed, status, and every scalar metric of
//!   summary.json except the volatile keys ([`crate::run::results::VOLATILE_KEYS`]);
//! - `points.csv`: one row per point: the sealing probability (`sealed` over the complete
//!   runs) with its 95 % Wilson interval, and the mean, sample standard deviation and count
//!   over the complete runs of every numeric metric (booleans as 0/1);
//! - `regime.csv`: the regime of each point against the paper's finding ([`super::paper`]).

use super::collect::{read_runs, Collected, Regime, RegimeRow};
use super::stats::{self, Call};
use crate::io::write_atomic;
use crate::run::results::VOLATILE_KEYS;
use anyhow::Result;
use serde_json::Value;
use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

fn cell(v: Option<&Value>) -> String {
    match v {
        None | Some(Value::Null) => String::new(),
        Some(Value::String(s)) => s.clone(),
        Some(v) => v.to_string(),
    }
}

/// A number as summary.json writes it (shortest round trip, exponent for small values).
fn num(v: Option<f64>) -> String {
    v.and_then(serde_json::Number::from_f64)
        .map(|n| n.to_string())
        .unwrap_or_default()
}

impl Collected {
    /// The scalar metrics of the summaries, sorted, without the volatile keys.
    pub fn metrics(&self) -> Vec<String> {
        let mut keys = BTreeSet::new();
        for r in &self.runs {
            for (k, v) in &r.summary {
                let scalar = !(v.is_array() || v.is_object());
                if scalar && !VOLATILE_KEYS.contains(&k.as_str()) && k != "status" && k != "reason"
                {
                    keys.insert(k.clone());
                }
            }
        }
        keys.into_iter().collect()
    }

    /// The metrics with a number (or a boolean) in some complete run.
    pub fn numeric_metrics(&self) -> Vec<String> {
        self.metrics()
            .into_iter()
            .filter(|k| {
                self.runs
                    .iter()
                    .any(|r| r.complete() && r.number(k).is_some())
            })
            .collect()
    }

    fn header_values(&self, i: usize) -> Vec<String> {
        self.manifest.points[i]
            .values
            .iter()
            .map(|v| cell(Some(v)))
            .collect()
    }

    /// sweep.csv.
    pub fn sweep_csv(&self) -> Result<Vec<u8>> {
        let metrics = self.metrics();
        let mut w = csv::Writer::from_writer(Vec::new());
        let mut head = vec!["run".to_string(), "point".to_string()];
        head.extend(self.manifest.vary.iter().map(|v| v.label.clone()));
        head.extend(["seed", "status", "reason"].map(String::from));
        head.extend(metrics.iter().cloned());
        w.write_record(&head)?;
        for r in &self.runs {
            let mut row = vec![r.name.clone(), self.manifest.points[r.point].name.clone()];
            row.extend(self.header_values(r.point));
            row.extend([
                r.seed.to_string(),
                r.status.clone(),
                r.reason.clone().unwrap_or_default(),
            ]);
            row.extend(metrics.iter().map(|k| cell(r.summary.get(k))));
            w.write_record(&row)?;
        }
        Ok(w.into_inner()?)
    }

    /// points.csv: statistics of the results, not of the settings the summary restates
    /// ([`crate::run::results::SETTING_KEYS`]).
    pub fn points_csv(&self) -> Result<Vec<u8>> {
        let metrics: Vec<String> = self
            .numeric_metrics()
            .into_iter()
            .filter(|m| !crate::run::results::SETTING_KEYS.contains(&m.as_str()))
            .collect();
        let mut w = csv::Writer::from_writer(Vec::new());
        let mut head = vec!["point".to_string()];
        head.extend(self.manifest.vary.iter().map(|v| v.label.clone()));
        head.extend(
            [
                "runs",
                "complete",
                "sealed",
                "sealing_probability",
                "sealing_wilson_low",
                "sealing_wilson_high",
            ]
            .map(String::from),
        );
        for m in &metrics {
            head.extend([format!("{m}_mean"), format!("{m}_std"), format!("{m}_n")]);
        }
        w.write_record(&head)?;
        for (i, p) in self.manifest.points.iter().enumerate() {
            let (k, n, (lo, hi)) = self.sealing(i);
            let mut row = vec![p.name.clone()];
            row.extend(self.header_values(i));
            row.extend([
                p.runs.len().to_string(),
                n.to_string(),
                k.to_string(),
                num((n > 0).then(|| k as f64 / n as f64)),
                num((n > 0).then_some(lo)),
                num((n > 0).then_some(hi)),
            ]);
            for m in &metrics {
                let v: Vec<f64> = self
                    .complete_runs(i)
                    .iter()
                    .filter_map(|r| r.number(m))
                    .collect();
                let (mean, std, count) = stats::mean_std(&v);
                row.extend([num(mean), num(std), count.to_string()]);
            }
            w.write_record(&row)?;
        }
        Ok(w.into_inner()?)
    }

    /// The rows of regime.csv.
    pub fn regimes(&self) -> Vec<RegimeRow> {
        let mut rows = Vec::new();
        for (i, p) in self.manifest.points.iter().enumerate() {
            let runs = self.complete_runs(i);
            let n = runs.len();
            let counts = Regime::ALL.map(|g| runs.iter().filter(|r| r.regime() == g).count());
            let (mode, k) = Regime::mode(runs.iter().copied());
            let regime = (n > 0).then_some(mode);
            let (lo, hi) = stats::wilson(k, n);
            let mut bridges: BTreeMap<&str, usize> = BTreeMap::new();
            for r in &runs {
                *bridges.entry(r.bridge().unwrap_or("none")).or_default() += 1;
            }
            let bridge = bridges
                .iter()
                .max_by_key(|(_, c)| **c)
                .map(|(b, _)| b.to_string())
                .unwrap_or_default();
            let depths: Vec<f64> = runs.iter().filter_map(|r| r.seal_depth_m()).collect();
            let base = RegimeRow {
                point: p.name.clone(),
                family: String::new(),
                value: String::new(),
                wedge: p.wedge.clone(),
                paper_wedge: p.paper_wedge,
                complete: n,
                counts,
                regime: regime.map(Regime::name).unwrap_or("").into(),
                regime_share: (lo, hi),
                regime_called: stats::call(k, n) == Call::Yes,
                bridge_type: bridge,
                seal_depth_m: stats::mean_std(&depths).0,
                paper: String::new(),
                paper_section: String::new(),
                as_paper: None,
                agrees: "n.a.".into(),
                note: String::new(),
            };
            let families = self.judged_families(i);
            if self.manifest.mode == "grid" && self.differs(i).len() > 1 {
                rows.push(RegimeRow {
                    family: families
                        .iter()
                        .map(|&f| self.manifest.vary[f].label.clone())
                        .collect::<Vec<_>>()
                        .join(" & "),
                    note: "several keys differ from the base; the paper varied one at a time"
                        .into(),
                    ..base
                });
                continue;
            }
            if families.is_empty() {
                rows.push(RegimeRow {
                    note: "no key varied".into(),
                    ..base
                });
                continue;
            }
            let early = self.early_end_warning(i);
            for f in families {
                let mut row = base.clone();
                row.family = self.manifest.vary[f].label.clone();
                row.value = cell(p.values.get(f));
                self.judge(i, f, &mut row);
                if !early.is_empty() {
                    // Not judged: a run too short to bridge would count as "no seal".
                    row.as_paper = None;
                    row.agrees = "n.a.".into();
                    row.note = if row.note.is_empty() {
                        early.clone()
                    } else {
                        format!("{early}; {}", row.note)
                    };
                }
                rows.push(row);
            }
        }
        rows
    }

    /// regime.csv.
    pub fn regime_csv(&self) -> Result<Vec<u8>> {
        let mut w = csv::Writer::from_writer(Vec::new());
        w.write_record([
            "point",
            "varied",
            "value",
            "wedge",
            "paper_wedge",
            "complete",
            "stable_seal",
            "seal_collapsed",
            "no_seal",
            "regime",
            "regime_wilson_low",
            "regime_wilson_high",
            "regime_called",
            "bridge_type",
            "seal_depth_m",
            "paper",
            "paper_section",
            "runs_as_paper",
            "as_paper_wilson_low",
            "as_paper_wilson_high",
            "agrees",
            "note",
        ])?;
        for r in self.regimes() {
            let (k, n, (lo, hi)) = r.as_paper.unwrap_or((0, 0, (0.0, 1.0)));
            let has = r.as_paper.is_some();
            w.write_record([
                r.point,
                r.family,
                r.value,
                r.wedge,
                r.paper_wedge.to_string(),
                r.complete.to_string(),
                r.counts[0].to_string(),
                r.counts[1].to_string(),
                r.counts[2].to_string(),
                r.regime,
                num((r.complete > 0).then_some(r.regime_share.0)),
                num((r.complete > 0).then_some(r.regime_share.1)),
                if r.complete == 0 {
                    String::new()
                } else if r.regime_called {
                    "called".into()
                } else {
                    "indicative".into()
                },
                r.bridge_type,
                num(r.seal_depth_m),
                r.paper,
                r.paper_section,
                if has {
                    format!("{k}/{n}")
                } else {
                    String::new()
                },
                num(has.then_some(lo)),
                num(has.then_some(hi)),
                r.agrees,
                r.note,
            ])?;
        }
        Ok(w.into_inner()?)
    }
}

/// Write sweep.csv, points.csv and regime.csv into the sweep folder `dir`; returns the rows.
pub fn write_tables(dir: &Path) -> Result<Collected> {
    let c = read_runs(dir)?;
    write_atomic(&dir.join("sweep.csv"), &c.sweep_csv()?)?;
    write_atomic(&dir.join("points.csv"), &c.points_csv()?)?;
    write_atomic(&dir.join("regime.csv"), &c.regime_csv()?)?;
    Ok(c)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sweep::collect::RunRow;
    use crate::sweep::manifest::{Manifest, ManifestPoint, ManifestRun, ManifestVary};
    use serde_json::json;

    /// A one-at-a-time manifest of one family over `values` of `keys`, with the paper's
    /// parameters of each point; the parameter `key` takes the value.
    fn manifest(keys: &[&str], key: &str, values: &[f64]) -> Manifest {
        let base = BTreeMap::from([
            ("fluid.viscosity".to_string(), 0.01),
            ("particles.diameter".to_string(), 0.33e-3),
            ("particles.diameter_over_inlet_width".to_string(), 0.33),
            ("particles.youngs_modulus".to_string(), 70e9),
            ("particles.poisson_ratio".to_string(), 0.3),
            ("particles.friction".to_string(), 0.6),
            ("particles.wall_friction".to_string(), 0.6),
        ]);
        Manifest {
            fracseal_version: "t".into(),
            title: String::new(),
            sweep_file: "s.toml".into(),
            base: "b.toml".into(),
            mode: "one-at-a-time".into(),
            vary: vec![ManifestVary {
                label: keys.join("+"),
                keys: keys.iter().map(|k| k.to_string()).collect(),
                base_value: json!(base[key]),
            }],
            points: values
                .iter()
                .enumerate()
                .map(|(i, v)| {
                    let mut parameters = base.clone();
                    parameters.insert(key.to_string(), *v);
                    ManifestPoint {
                        name: format!("p{i}"),
                        values: vec![json!(v)],
                        families: vec![0],
                        parameters,
                        wedge: "w".into(),
                        paper_wedge: true,
                        runs: vec![],
                    }
                })
                .collect(),
        }
    }

    /// A complete run whose summary is `summary` over a run that did not seal (the metrics a
    /// summary always holds).
    fn run(point: usize, seed: u64, summary: Value) -> RunRow {
        let mut s = json!({
            "status": "complete", "sealed": false, "bridge_type": "none",
            "max_pressure_difference_raw_pa": 0.0, "max_pressure_difference_filtered_pa": 0.0,
            "filter_window_s": 5e-4, "final_pressure_difference_pa": 0.0,
            "single_phase_pressure_difference_pa": 0.0, "final_outlet_flow_m3_s": 0.0,
            "cumulative_loss_m3": 0.0, "loss_before_seal_m3": 0.0,
        })
        .as_object()
        .unwrap()
        .clone();
        s.extend(summary.as_object().unwrap().clone());
        let planned = ManifestRun {
            name: format!("p{point}-seed-{seed}"),
            seed,
            case_hash: String::new(),
        };
        let row = RunRow::from_summary(point, &planned, s);
        assert!(row.complete(), "{:?}", row.reason);
        row
    }

    fn stable(depth: f64, bridge: &str) -> Value {
        json!({"sealed": true, "seal_lost": false, "collapses": 2, "seal_depth_m": depth,
               "bridge_type": bridge, "injected_fracture_volumes_at_bridging": 3.0,
               "max_pressure_difference_filtered_pa": 1e5})
    }

    fn agrees(c: &Collected) -> Vec<String> {
        c.regimes().into_iter().map(|r| r.agrees).collect()
    }

    #[test]
    fn friction_verdicts_follow_the_wilson_rule() {
        let keys = ["particles.friction", "particles.wall_friction"];
        let m = manifest(&keys, "particles.friction", &[0.0, 0.2, 0.6]);
        let lost = json!({"sealed": false, "seal_lost": true, "collapses": 1});
        let none = json!({"sealed": false, "seal_lost": false, "collapses": 0});
        let mut runs = Vec::new();
        for s in 0..8 {
            runs.push(run(0, s, none.clone())); // f = 0: never seals, as the paper
            runs.push(run(1, s, if s < 6 { lost.clone() } else { none.clone() }));
            runs.push(run(2, s, none.clone())); // f = 0.6: no seal, against the paper
        }
        let c = Collected { manifest: m, runs };
        assert_eq!(agrees(&c), ["yes", "indicative", "no"]);
        let r = c.regimes();
        assert_eq!(r[1].regime, "seal that collapsed");
        assert_eq!(r[1].counts, [0, 6, 2]);
        assert!(!r[1].regime_called, "6/8 gives [0.41, 0.93]");
        assert_eq!(r[0].as_paper.unwrap().0, 8);
        // With three seeds nothing is called, even 3 of 3.
        let m = manifest(&keys, "particles.friction", &[0.0]);
        let runs = (0..3).map(|s| run(0, s, none.clone())).collect();
        assert_eq!(agrees(&Collected { manifest: m, runs }), ["indicative"]);
        // Friction alone is not the paper's sweep.
        let m = manifest(&keys[..1], "particles.friction", &[0.0]);
        let runs = (0..8).map(|s| run(0, s, none.clone())).collect();
        let c = Collected { manifest: m, runs };
        assert_eq!(agrees(&c), ["n.a."]);
        assert!(c.regimes()[0].note.contains("together"));
    }

    #[test]
    fn comparing_findings_use_the_family() {
        // Viscosity: each point against the next higher one.
        let m = manifest(&["fluid.viscosity"], "fluid.viscosity", &[1e-4, 0.01, 0.15]);
        let mut runs = Vec::new();
        for s in 0..8 {
            let mut low = stable(1e-3, "dual");
            low["injected_fracture_volumes_at_bridging"] = json!(1.0);
            low["max_pressure_difference_filtered_pa"] = json!(1e4);
            runs.push(run(0, s, low));
            runs.push(run(1, s, stable(3e-3, "dual")));
            // The highest seals shallower than 0.01 Pa s: 0.01 is then not "sooner, shallower".
            runs.push(run(2, s, stable(2e-3, "dual")));
        }
        let c = Collected { manifest: m, runs };
        assert_eq!(agrees(&c), ["yes", "no", "n.a."]);
        assert!(c.regimes()[2].note.contains("highest viscosity"));
        // E = 1 GPa against the stiff points' mean depth.
        let m = manifest(
            &["particles.youngs_modulus"],
            "particles.youngs_modulus",
            &[1e9, 10e9, 70e9],
        );
        let mut runs = Vec::new();
        for s in 0..8 {
            runs.push(run(0, s, stable(4e-3, "dual")));
            runs.push(run(1, s, stable(3e-3, "dual")));
            runs.push(run(2, s, stable(3e-3, "dual")));
        }
        let c = Collected { manifest: m, runs };
        assert_eq!(agrees(&c), ["yes", "yes", "yes"]);
        // Diameter: 0.7 W_fi wants a single-particle bridge beyond one diameter.
        let m = manifest(
            &["particles.diameter"],
            "particles.diameter_over_inlet_width",
            &[0.7],
        );
        let mut m2 = m.clone();
        m2.points[0]
            .parameters
            .insert("particles.diameter".into(), 0.7e-3);
        let runs: Vec<RunRow> = (0..8).map(|s| run(0, s, stable(3e-3, "dual"))).collect();
        let c = Collected { manifest: m2, runs };
        assert_eq!(agrees(&c), ["no"]);
    }

    #[test]
    fn tables_have_one_row_per_run_and_point_and_no_volatile_key() {
        let m = manifest(
            &["particles.poisson_ratio"],
            "particles.poisson_ratio",
            &[0.2, 0.4],
        );
        let mut runs = Vec::new();
        for s in 0..3 {
            for p in 0..2 {
                let mut v = stable(1e-3, "dual");
                v["wall_time_s"] = json!(12.0);
                v["seal_loss_times_s"] = json!([0.1]);
                runs.push(run(p, s, v));
            }
        }
        let c = Collected { manifest: m, runs };
        let text = String::from_utf8(c.sweep_csv().unwrap()).unwrap();
        assert_eq!(text.lines().count(), 7);
        assert!(!text.contains("wall_time_s") && !text.contains("seal_loss_times_s"));
        assert!(text.lines().next().unwrap().contains("seal_depth_m"));
        let text = String::from_utf8(c.points_csv().unwrap()).unwrap();
        assert_eq!(text.lines().count(), 3);
        let head: Vec<&str> = text.lines().next().unwrap().split(',').collect();
        let row: Vec<&str> = text.lines().nth(1).unwrap().split(',').collect();
        let at = |k: &str| row[head.iter().position(|h| *h == k).unwrap()];
        assert_eq!(at("sealing_probability"), "1.0");
        assert_eq!(at("seal_depth_m_n"), "3");
        assert_eq!(at("seal_depth_m_std"), "0.0");
        assert!((at("sealing_wilson_low").parse::<f64>().unwrap() - 0.4385).abs() < 1e-3);
        assert_eq!(
            c.regime_csv()
                .unwrap()
                .iter()
                .filter(|&&b| b == b'\n')
                .count(),
            3
        );
    }
}
