//! A sweep folder's figures (`DIR/figures/`, SVG in the one style of
//! [`crate::analysis::style`]), drawn from the rows of [`super::collect`]:
//!
//! - for each swept parameter (a family of a one-at-a-time sweep; each varied key of a grid,
//!   the other keys' values as separate series): each metric of [`METRICS`] against the
//!   parameter, every complete seed as a ring, the mean over the seeds with a value as a dot,
//!   the min-max range as a bar; and the sealing probability with its 95 % Wilson interval;
//! - the paper-style overlays (its Figs. 7, 10, 13, 16, 17; [`plots::overlay`]) of pressure
//!   difference, outlet flow and cumulative loss against injected volume, one curve per
//!   point: **the point's first complete seed** (the lowest seed number), not a seed mean (a
//!   mean over seeds would smooth away the bridging events the curves are read for).
//!
//! Values that are missing (a run without a seal has no seal depth) are left out of the mean;
//! a point where no seed has a value is drawn as a grey cross on the x axis and named in the
//! legend, and a point with some seeds missing says how many. Every point's marks (and every
//! overlay curve) sit in one `<g class="series" data-series="LABEL">` group
//! ([`style::SeriesTags`]), which the report's browser test counts.

use super::collect::Collected;
use super::stats;
use crate::analysis::compare::load_run;
use crate::analysis::plots;
use crate::analysis::style::{self, err, font, Mark};
use crate::analysis::timeseries::SealingMetrics;
use crate::io::write_atomic;
use anyhow::{Context, Result};
use plotters::prelude::*;
use plotters::style::text_anchor;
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
}

/// The metrics drawn for every swept parameter (the list), in the report's order.
pub const METRICS: &[Metric] = &[
    Metric {
        key: "max_pressure_difference_filtered_pa",
        title: "maximum pressure difference (filtered)",
        axis: "max. pressure difference, filtered (kPa)",
        scale: 1e-3,
        value: |m| Some(m.max_pressure_difference_filtered_pa),
    },
    Metric {
        key: "final_pressure_difference_pa",
        title: "final pressure difference",
        axis: "final pressure difference (kPa)",
        scale: 1e-3,
        value: |m| Some(m.final_pressure_difference_pa),
    },
    Metric {
        key: "final_outlet_flow_m3_s",
        title: "final outlet flow",
        axis: "final outlet flow (mL/s)",
        scale: 1e6,
        value: |m| Some(m.final_outlet_flow_m3_s),
    },
    Metric {
        key: "cumulative_loss_m3",
        title: "cumulative loss",
        axis: "cumulative loss (mL)",
        scale: 1e6,
        value: |m| Some(m.cumulative_loss_m3),
    },
    Metric {
        key: "seal_depth_m",
        title: "seal depth",
        axis: "seal depth (mm)",
        scale: 1e3,
        value: |m| m.seal_depth_m,
    },
    Metric {
        key: "seal_length_m",
        title: "seal length",
        axis: "seal length (mm)",
        scale: 1e3,
        value: |m| m.seal_length_m,
    },
    Metric {
        key: "seal_porosity",
        title: "seal porosity",
        axis: "seal porosity (-)",
        scale: 1.0,
        value: |m| m.seal_porosity,
    },
    Metric {
        key: "injected_fracture_volumes_at_first_bridge",
        title: "first bridge in fracture volumes",
        axis: "injected at the first bridge / V_fracture",
        scale: 1.0,
        value: |m| m.injected_fracture_volumes_at_first_bridge,
    },
    Metric {
        key: "first_bridge_depth_m",
        title: "first bridge depth",
        axis: "first bridge depth (mm)",
        scale: 1e3,
        value: |m| m.first_bridge_depth_m,
    },
    Metric {
        key: "injected_fracture_volumes_at_bridging",
        title: "bridging time in fracture volumes",
        axis: "injected at bridging / V_fracture",
        scale: 1.0,
        value: |m| m.injected_fracture_volumes_at_bridging,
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

/// A swept parameter's points and how they are drawn.
struct Family {
    /// The `[vary]` entry.
    entry: usize,
    label: String,
    /// The parameter's name and unit ("particle and wall friction").
    title: String,
    /// Series: (label, points sorted by the parameter); one-at-a-time one unlabelled series.
    groups: Vec<(String, Vec<usize>)>,
}

fn value_text(v: Option<&Value>) -> String {
    match v {
        None | Some(Value::Null) => "(unset)".into(),
        Some(Value::String(s)) => s.clone(),
        Some(v) => v.to_string(),
    }
}

/// The x axis of a family: numbers (linear or log) or categories.
enum Axis {
    Linear,
    /// log10 of the values on the axis (positive values spanning two decades or more).
    Log,
    /// Categories: the index into these names.
    Categories(Vec<String>),
}

impl Axis {
    fn of(values: &[&Value]) -> Axis {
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

    fn x(&self, v: Option<&Value>) -> f64 {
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

    fn tick(&self, x: f64) -> String {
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
fn slug(label: &str) -> String {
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

    fn families(&self) -> Vec<Family> {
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

/// What is drawn at one point of a metric figure.
struct PointValues {
    point: usize,
    x: f64,
    /// The seeds' values (finite ones).
    seeds: Vec<f64>,
    /// Complete seeds without a value.
    missing: usize,
    /// The point's value: (centre, low, high) of the bar; None: no value at all.
    centre: Option<(f64, f64, f64)>,
    /// A note beside the centre ("3/8").
    tag: Option<String>,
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

/// The overlay of one family (its `[vary]` label and its name): the first complete seed of
/// each point.
fn overlay_figure(
    dir: &Path,
    c: &Collected,
    (family, family_title): (&str, &str),
    name: &str,
    points: &[usize],
) -> Result<Figure> {
    let first_seed = c.runs.iter().map(|r| r.seed).min();
    let mut runs = Vec::new();
    let mut left_out = Vec::new();
    for &i in points {
        let mut complete = c.complete_runs(i);
        complete.sort_by_key(|r| r.seed);
        let label = c.point_label(i);
        match complete.first() {
            None => left_out.push(format!("{label} (no complete run)")),
            Some(r) => match load_run(&dir.join("runs").join(&r.name)) {
                Ok(mut data) => {
                    // The seed is named where it is not the sweep's first.
                    data.label = if Some(r.seed) == first_seed {
                        label
                    } else {
                        format!("{label} (seed {})", r.seed)
                    };
                    runs.push(data);
                }
                Err(e) => left_out.push(format!("{label} ({}: {e:#})", r.name)),
            },
        }
    }
    let title = format!("{family_title}: flow against injected volume, one curve per point");
    let note = if left_out.is_empty() {
        String::new()
    } else {
        format!("not drawn: {}", left_out.join("; "))
    };
    let series: Vec<String> = runs.iter().map(|r| r.label.clone()).collect();
    let file = format!("figures/{name}-overlay.svg");
    if runs.is_empty() {
        return Ok(Figure {
            file: String::new(),
            kind: "overlay",
            family: family.into(),
            family_title: family_title.into(),
            headline: false,
            order: usize::MAX,
            title,
            series,
            note,
            missing: Some("no point has a complete run to draw".into()),
        });
    }
    let mut legend_title = match first_seed {
        Some(s) => format!("each point's first complete seed (seed {s} unless named)"),
        None => "each point's first complete seed".to_string(),
    };
    if !note.is_empty() {
        legend_title.push_str("; ");
        legend_title.push_str(&note);
    }
    let svg = plots::overlay(&runs, &title, &legend_title)?;
    crate::io::write_atomic(&dir.join(&file), svg.as_bytes())?;
    Ok(Figure {
        file,
        kind: "overlay",
        family: family.into(),
        family_title: family_title.into(),
        headline: false,
        order: usize::MAX,
        title,
        series,
        note,
        missing: None,
    })
}

/// An axis holding the values, padded; (0, 1) without any.
fn y_range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
    if lo > hi {
        return (0.0, 1.0);
    }
    // From zero where the values are all of one sign: the metrics are magnitudes.
    let (lo, hi) = (lo.min(0.0), hi.max(0.0));
    let span = match hi - lo {
        s if s > 0.0 => s,
        _ if hi != 0.0 => hi.abs(),
        _ => 1.0,
    };
    let pad = 0.06 * span;
    (if lo < 0.0 { lo - pad } else { lo }, hi + pad)
}

#[allow(clippy::too_many_arguments)]
fn metric_figure(
    path: &Path,
    c: &Collected,
    fam: &Family,
    axis: &Axis,
    title: &str,
    y_desc: &str,
    groups: &[Vec<PointValues>],
    fixed_y: Option<(f64, f64)>,
    marks: &[(Mark, String)],
    no_value: &str,
) -> Result<()> {
    let mut svg = String::new();
    let mut tags = style::SeriesTags::default();
    {
        let root = SVGBackend::with_string(&mut svg, (style::WIDTH, 480)).into_drawing_area();
        let body = style::titled(&root, title)?;
        let (chart_area, legend_area) = body.split_horizontally(style::WIDTH - style::LEGEND_WIDTH);
        let xs: Vec<f64> = groups
            .iter()
            .flatten()
            .map(|p| p.x)
            .filter(|x| x.is_finite())
            .collect();
        let (x_lo, x_hi) = match axis {
            Axis::Categories(names) => (-0.5, names.len() as f64 - 0.5),
            _ => {
                let lo = xs.iter().copied().fold(f64::INFINITY, f64::min);
                let hi = xs.iter().copied().fold(f64::NEG_INFINITY, f64::max);
                if lo > hi {
                    (0.0, 1.0)
                } else {
                    let pad = if hi > lo {
                        0.06 * (hi - lo)
                    } else {
                        0.5_f64.max(0.1 * hi.abs())
                    };
                    (lo - pad, hi + pad)
                }
            }
        };
        let (y_lo, y_hi) = match fixed_y {
            Some((a, b)) => (a - 0.04 * (b - a), b + 0.04 * (b - a)),
            None => y_range(
                groups
                    .iter()
                    .flatten()
                    .flat_map(|p| p.seeds.iter().copied()),
            ),
        };
        let mut chart = style::chart(&chart_area)
            .build_cartesian_2d(x_lo..x_hi, y_lo..y_hi)
            .map_err(err)?;
        let x_desc = match axis {
            Axis::Log => format!("{} (log scale)", fam.title),
            _ => fam.title.clone(),
        };
        let tick = |x: &f64| axis.tick(*x);
        style::mesh_with(&mut chart, &x_desc, y_desc, Some(&tick))?;
        let several = groups.len() > 1;
        let mut legend: Vec<(Mark, String)> = Vec::new();
        let mut none: Vec<String> = Vec::new();
        let mut partly: Vec<String> = Vec::new();
        for (g, points) in groups.iter().enumerate() {
            let colour = if several {
                style::colour(g)
            } else {
                style::colour(0)
            };
            if several {
                legend.push((Mark::Line(colour, 2), fam.groups[g].0.clone()));
            }
            // Markers and bars only: a line joining the means would read as an interpolation
            // between points that were not run.
            for p in points {
                let label = c.point_label(p.point);
                tags.begin(&root, &label)?;
                if !p.x.is_finite() {
                    // Not on the axis (a value of another type): named in the legend.
                    none.push(format!("{label} (no x value)"));
                } else if let Some((mid, lo, hi)) = p.centre {
                    chart
                        .draw_series([PathElement::new(
                            vec![(p.x, lo), (p.x, hi)],
                            colour.stroke_width(2),
                        )])
                        .map_err(err)?;
                    // Caps on the bar, 12 px wide.
                    for y in [lo, hi] {
                        chart
                            .draw_series([EmptyElement::at((p.x, y))
                                + PathElement::new(vec![(-6, 0), (6, 0)], colour.stroke_width(2))])
                            .map_err(err)?;
                    }
                    chart
                        .draw_series(
                            p.seeds.iter().map(|&v| {
                                Circle::new((p.x, v), 4, colour.mix(0.8).stroke_width(1))
                            }),
                        )
                        .map_err(err)?;
                    chart
                        .draw_series([Circle::new((p.x, mid), 5, colour.filled())])
                        .map_err(err)?;
                    if let Some(t) = &p.tag {
                        chart
                            .draw_series([EmptyElement::at((p.x, mid))
                                + Text::new(
                                    t.clone(),
                                    (9, 0),
                                    font(style::TICK_SIZE).pos(text_anchor::Pos::new(
                                        text_anchor::HPos::Left,
                                        text_anchor::VPos::Center,
                                    )),
                                )])
                            .map_err(err)?;
                    }
                    if p.missing > 0 {
                        partly.push(format!(
                            "{label}: {} of {} seeds without a value",
                            p.missing,
                            p.missing + p.seeds.len()
                        ));
                    }
                } else {
                    chart
                        .draw_series([Cross::new((p.x, y_lo), 7, style::WALL.stroke_width(3))])
                        .map_err(err)?;
                    none.push(label);
                }
                tags.end(&root)?;
            }
        }
        legend.extend(marks.iter().cloned());
        if !none.is_empty() {
            legend.push((
                Mark::Cross(style::WALL),
                format!("{no_value}: {}", none.join("; ")),
            ));
        }
        for p in partly {
            legend.push((Mark::Ring(style::WALL), p));
        }
        style::legend(&legend_area, None, &legend)?;
        root.present().map_err(err)?;
    }
    write_atomic(path, tags.apply(&svg).as_bytes())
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

    #[test]
    fn y_range_survives_no_values_and_one_value() {
        assert_eq!(y_range([f64::NAN].into_iter()), (0.0, 1.0));
        let (lo, hi) = y_range([2.0].into_iter());
        assert!(lo == 0.0 && hi > 2.0);
        let (lo, hi) = y_range([0.0, 0.0].into_iter());
        assert!(lo == 0.0 && hi > 0.05);
    }
}
