//! A sweep folder's figures (`DIR/figures/`, SVG in the one style of
//! [`crate::analysis::style`]), drawn from the rows of [`super::collect`]:
//!
//! - for each swept parameter (a family of a one-at-a-time sweep; each varied key of a grid,
//!   the other keys' values as separate series): each metric of [`METRICS`] against the
//!   parameter, every complete seed as a ring, the mean over the seeds with a value as a dot,
//!   the min-max range as a bar; and the sealing probability with its 95 % Wilson interval;
//! - the paper-style overlays (its Figs. 7, 10, 13, 16, 17;
//!   [`crate::analysis::plots::overlay`]) of pressure difference, outlet flow and cumulative
//!   loss against injected volume, one curve per point: **the point's first complete seed**
//!   (the lowest seed number), not a seed mean (a mean over seeds would smooth away the
//!   bridging events the curves are read for).
//!
//! Values that are missing (a run without a seal has no seal depth) are left out of the mean;
//! a point where no seed has a value is drawn as a grey cross on the x axis and named in the
//! legend, and a point with some seeds missing says how many. Every point's marks (and every
//! overlay curve) sit in one `<g class="series" data-series="LABEL">` group
//! ([`style::SeriesTags`]), which the report's browser test counts.
//!
//! - `families`: the swept parameters as the figures draw them: their points, series and
//!   x axis;
//! - `metric`: one metric's (or the sealing probability's) figure against a parameter;
//! - `overlay`: the paper-style overlay of one family.

mod families;
mod metric;
mod overlay;

use super::collect::Collected;
use super::stats;
use crate::analysis::style::{self, Mark};
use crate::analysis::timeseries::SealingMetrics;
use anyhow::{Context, Result};
use families::{slug, Axis};
use metric::{metric_figure, PointValues};
use overlay::overlay_figure;
use serde::Serialize;
use serde_json::Value;
use std::path::Path;

/// A metric drawn against the swept parameter: its summary.json key (the figure's file name),
/// title, axis, the factor from its SI unit to the axis's, and the field it reads.
pub struct Metric {
    pub key: &'static str,
    pub title: &'static str,
    pub axis: &'static str,
    pub scale: f64,
    pub value: fn(&SealingMetrics) -> Option<f64>,
    /// Drawn only where some run has a value (a pressure test's metric).
    pub optional: bool,
}

/// The metrics drawn for every swept parameter (the list), in the report's order.
pub const METRICS: &[Metric] = &[
    Metric {
        key: "max_pressure_difference_filtered_pa",
        title: "maximum pressure difference (filtered)",
        axis: "max. pressure difference, filtered (kPa)",
        scale: 1e-3,
        value: |m| Some(m.max_pressure_difference_filtered_pa),
        optional: false,
    },
    Metric {
        key: "final_pressure_difference_pa",
        title: "final pressure difference",
        axis: "final pressure difference (kPa)",
        scale: 1e-3,
        value: |m| Some(m.final_pressure_difference_pa),
        optional: false,
    },
    Metric {
        key: "final_outlet_flow_m3_s",
        title: "final outlet flow",
        axis: "final outlet flow (mL/s)",
        scale: 1e6,
        value: |m| Some(m.final_outlet_flow_m3_s),
        optional: false,
    },
    Metric {
        key: "cumulative_loss_m3",
        title: "cumulative loss",
        axis: "cumulative loss (mL)",
        scale: 1e6,
        value: |m| Some(m.cumulative_loss_m3),
        optional: false,
    },
    Metric {
        key: "seal_depth_m",
        title: "seal depth",
        axis: "seal depth (mm)",
        scale: 1e3,
        value: |m| m.seal_depth_m,
        optional: false,
    },
    Metric {
        key: "seal_length_m",
        title: "seal length",
        axis: "seal length (mm)",
        scale: 1e3,
        value: |m| m.seal_length_m,
        optional: false,
    },
    Metric {
        key: "seal_porosity",
        title: "seal porosity",
        axis: "seal porosity (-)",
        scale: 1.0,
        value: |m| m.seal_porosity,
        optional: false,
    },
    Metric {
        key: "injected_fracture_volumes_at_first_bridge",
        title: "first bridge in fracture volumes",
        axis: "injected at the first bridge / V_fracture",
        scale: 1.0,
        value: |m| m.injected_fracture_volumes_at_first_bridge,
        optional: false,
    },
    Metric {
        key: "first_bridge_depth_m",
        title: "first bridge depth",
        axis: "first bridge depth (mm)",
        scale: 1e3,
        value: |m| m.first_bridge_depth_m,
        optional: false,
    },
    Metric {
        key: "injected_fracture_volumes_at_bridging",
        title: "bridging time in fracture volumes",
        axis: "injected at bridging / V_fracture",
        scale: 1.0,
        value: |m| m.injected_fracture_volumes_at_bridging,
        optional: false,
    },
    Metric {
        key: "breakdown_pressure_pa",
        title: "breakdown pressure (pressure test)",
        axis: "breakdown pressure (MPa)",
        scale: 1e-6,
        value: |m| m.breakdown_pressure_pa,
        optional: true,
    },
];

/// The metrics whose figures the report shows first, beside the sealing probability: when
/// and where the seal forms, how tight it is and what it holds back.
pub const HEADLINE: &[&str] = &[
    "injected_fracture_volumes_at_bridging",
    "seal_depth_m",
    "seal_porosity",
    "max_pressure_difference_filtered_pa",
    "final_outlet_flow_m3_s",
    "cumulative_loss_m3",
];

/// One figure of the sweep folder, as the report lists it.
#[derive(Debug, Clone, Serialize)]
pub struct Figure {
    /// Path below the sweep folder (`figures/friction-seal_depth_m.svg`); empty where the
    /// figure could not be drawn (`missing` says why).
    pub file: String,
    /// "metric", "probability" or "overlay".
    pub kind: &'static str,
    /// The swept parameter (a `[vary]` label).
    pub family: String,
    /// Its name as a heading reads it ([`crate::case::keys::vary_label`]).
    pub family_title: String,
    /// One of the figures the report shows first ([`HEADLINE`]); the rest sit one click
    /// away.
    pub headline: bool,
    /// Its place among them: the sealing probability first, then [`HEADLINE`]'s order.
    #[serde(skip)]
    pub order: usize,
    pub title: String,
    /// The label of each point drawn (one series each).
    pub series: Vec<String>,
    /// What a reader must know (points left out of an overlay, and why).
    pub note: String,
    pub missing: Option<String>,
}

/// Write every figure of the sweep folder `dir` into `dir/figures/` (module docs); figures
/// of an earlier call that this one does not draw are left alone.
pub fn write_figures(dir: &Path, c: &Collected) -> Result<Vec<Figure>> {
    let out = dir.join("figures");
    std::fs::create_dir_all(&out).with_context(|| format!("creating {}", out.display()))?;
    let mut figures = Vec::new();
    let one_at_a_time = c.manifest.mode != "grid";
    for fam in c.families() {
        let values: Vec<&Value> = fam
            .groups
            .iter()
            .flat_map(|g| &g.1)
            .filter_map(|&i| c.manifest.points[i].values.get(fam.entry))
            .collect();
        let axis = Axis::of(&values);
        let x_of = |i: usize| axis.x(c.manifest.points[i].values.get(fam.entry));
        let name = slug(&fam.label);
        let series: Vec<String> = fam
            .groups
            .iter()
            .flat_map(|g| &g.1)
            .map(|&i| c.point_label(i))
            .collect();
        // The sealing probability.
        let prob: Vec<Vec<PointValues>> = fam
            .groups
            .iter()
            .map(|g| {
                g.1.iter()
                    .map(|&i| {
                        let (k, n, (lo, hi)) = c.sealing(i);
                        PointValues {
                            point: i,
                            x: x_of(i),
                            seeds: vec![],
                            missing: 0,
                            centre: (n > 0).then(|| (k as f64 / n as f64, lo, hi)),
                            tag: Some(format!("{k}/{n}")),
                        }
                    })
                    .collect()
            })
            .collect();
        let file = format!("figures/{name}-sealing-probability.svg");
        let title = format!("sealing probability against {}", fam.title);
        metric_figure(
            &dir.join(&file),
            c,
            &fam,
            &axis,
            &title,
            "sealing probability",
            &prob,
            Some((0.0, 1.0)),
            &[
                (
                    Mark::Dot(style::INK),
                    "sealed share of the complete runs (k/n)".into(),
                ),
                (Mark::Event(style::INK), "95 % Wilson interval".into()),
            ],
            "no complete run",
        )?;
        figures.push(Figure {
            file,
            kind: "probability",
            family: fam.label.clone(),
            family_title: fam.title.clone(),
            headline: true,
            order: 0,
            title,
            series: series.clone(),
            note: String::new(),
            missing: None,
        });
        for m in METRICS {
            if m.optional && !c.runs.iter().any(|r| r.metric(m.value).is_some()) {
                continue;
            }
            let groups: Vec<Vec<PointValues>> = fam
                .groups
                .iter()
                .map(|g| {
                    g.1.iter()
                        .map(|&i| {
                            let runs = c.complete_runs(i);
                            let seeds: Vec<f64> = runs
                                .iter()
                                .filter_map(|r| r.metric(m.value))
                                .map(|v| v * m.scale)
                                .filter(|v| v.is_finite())
                                .collect();
                            let (mean, _, _) = stats::mean_std(&seeds);
                            let lo = seeds.iter().copied().fold(f64::INFINITY, f64::min);
                            let hi = seeds.iter().copied().fold(f64::NEG_INFINITY, f64::max);
                            PointValues {
                                point: i,
                                x: x_of(i),
                                missing: runs.len() - seeds.len(),
                                centre: mean.map(|m| (m, lo, hi)),
                                seeds,
                                tag: None,
                            }
                        })
                        .collect()
                })
                .collect();
            let file = format!("figures/{name}-{}.svg", m.key);
            let title = format!("{} against {}", m.title, fam.title);
            metric_figure(
                &dir.join(&file),
                c,
                &fam,
                &axis,
                &title,
                m.axis,
                &groups,
                None,
                &[
                    (Mark::Ring(style::INK), "each complete seed".into()),
                    (
                        Mark::Dot(style::INK),
                        "mean over the seeds with a value".into(),
                    ),
                    (Mark::Event(style::INK), "min-max over the seeds".into()),
                ],
                "no seed has a value (e.g. no seal)",
            )?;
            figures.push(Figure {
                file,
                kind: "metric",
                family: fam.label.clone(),
                family_title: fam.title.clone(),
                headline: HEADLINE.contains(&m.key),
                order: 1 + HEADLINE
                    .iter()
                    .position(|k| *k == m.key)
                    .unwrap_or(HEADLINE.len()),
                title,
                series: series.clone(),
                note: String::new(),
                missing: None,
            });
        }
        // A grid's overlay is drawn once, over all its points (below).
        if one_at_a_time {
            let points: Vec<usize> = fam.groups.iter().flat_map(|g| g.1.clone()).collect();
            figures.push(overlay_figure(
                dir,
                c,
                (&fam.label, &fam.title),
                &name,
                &points,
            )?);
        }
    }
    if !one_at_a_time {
        let mut points: Vec<usize> = (0..c.manifest.points.len()).collect();
        points.sort_by_key(|&i| c.point_label(i));
        figures.push(overlay_figure(
            dir,
            c,
            ("the grid", "the grid"),
            "grid",
            &points,
        )?);
    }
    Ok(figures)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Each metric's field is the one its key (the figure's file name, the summary's key)
    /// names: a summary with a distinct value in every field reads back each under its key.
    #[test]
    fn every_metric_reads_the_field_its_key_names() {
        let mut summary = serde_json::Map::new();
        let m: SealingMetrics = {
            let base = serde_json::json!({
                "sealed": true, "bridge_type": "dual", "bridging_time_s": 0.5,
                "injected_fracture_volumes_at_bridging": 1.5, "seal_depth_m": 2.5,
                "seal_length_m": 3.5, "seal_porosity": 4.5,
                "max_pressure_difference_raw_pa": 5.5,
                "max_pressure_difference_filtered_pa": 6.5, "filter_window_s": 7.5,
                "final_pressure_difference_pa": 8.5,
                "single_phase_pressure_difference_pa": 9.5, "final_outlet_flow_m3_s": 10.5,
                "cumulative_loss_m3": 11.5, "loss_before_seal_m3": 12.5,
                "injected_fracture_volumes_at_first_bridge": 13.5,
                "first_bridge_depth_m": 14.5, "first_bridge_time_s": 15.5,
                "breakdown_pressure_pa": 16.5,
            });
            summary.extend(base.as_object().unwrap().clone());
            serde_json::from_value(base).unwrap()
        };
        for metric in METRICS {
            assert_eq!(
                (metric.value)(&m),
                summary[metric.key].as_f64(),
                "{}",
                metric.key
            );
        }
    }
}
