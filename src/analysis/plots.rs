//! Figures a user reads without ParaView (SVG, plotters, in the one style of
//! [`super::style`]): the flow parameters against the injected volume (the paper's Fig. 7
//! (a)-(c)), side views of the particles (Figs. 5, 6, 8) and the overlay of several runs that
//! `compare` draws. The side views are in `side_view`.

use super::compare::RunData;
use super::style::{self, err, Mark};
use super::timeseries::{sliding_mean, Row, SealingMetrics};
use anyhow::Result;
use plotters::prelude::*;
use std::path::Path;

mod side_view;

pub use side_view::{side_views, SideView, ViewParticle};

/// Injected volumes at time `t` (linear between rows; None outside the series).
fn volumes_at(rows: &[Row], t: f64) -> Option<f64> {
    let i = rows.partition_point(|r| r.time_s < t);
    let b = rows.get(i)?;
    if i == 0 {
        return Some(b.injected_fracture_volumes);
    }
    let a = &rows[i - 1];
    let w = (t - a.time_s) / (b.time_s - a.time_s);
    Some(
        a.injected_fracture_volumes
            + w * (b.injected_fracture_volumes - a.injected_fracture_volumes),
    )
}

/// flow.svg: against injected fracture volumes, (1) the pressure difference raw and filtered
/// (the sealing metrics' sliding mean over `metrics.filter_window_s`) with the single-phase
/// value, (2) the inlet and outlet flow, (3) the cumulative loss; the bridging time and each
/// time in `seal_losses_s` (a seal lost) marked on every panel. Legends beside the panels.
pub fn flow_parameters(
    path: &Path,
    rows: &[Row],
    title: &str,
    metrics: &SealingMetrics,
    seal_losses_s: &[f64],
) -> Result<()> {
    let run = FlowRun {
        label: String::new(),
        rows,
        metrics,
        seal_losses_s,
    };
    draw_flow_panels(path, &[run], title, None)
}

/// Several runs overlaid (`compare`): the three panels of [`flow_parameters`], one colour
/// per run, labelled with `RunData::label`; `legend_title` heads the legend of runs (what
/// the runs share, for example).
/// The overlay figure's SVG text (`compare` writes it with its own first line).
pub fn overlay(runs: &[RunData], title: &str, legend_title: &str) -> Result<String> {
    let runs: Vec<FlowRun> = runs
        .iter()
        .map(|r| FlowRun {
            label: r.label.clone(),
            rows: &r.rows,
            metrics: &r.metrics,
            seal_losses_s: &[],
        })
        .collect();
    flow_panels_svg(&runs, title, Some(legend_title))
}

struct FlowRun<'a> {
    label: String,
    rows: &'a [Row],
    metrics: &'a SealingMetrics,
    seal_losses_s: &'a [f64],
}

/// The largest magnitude an axis spans: plotters' ticks never end on an infinite span, so a
/// value beyond it (a corrupt timeseries.csv) is drawn at the edge.
const AXIS_LIMIT: f64 = 1e300;

/// `v` within the axis `(lo, hi)` widened by its span on each side. A dashed line steps in
/// f32 pixels and never reaches a point millions of pixels away: nothing drawn lies far off
/// the panel.
fn inside((lo, hi): (f64, f64), v: f64) -> f64 {
    let span = hi - lo;
    v.clamp(lo - span, hi + span)
}

/// Rows to (x, f) points on the axes `x` and `y`, non-finite values left out.
fn points(rows: &[Row], f: impl Fn(&Row) -> f64, x: (f64, f64), y: (f64, f64)) -> Vec<(f64, f64)> {
    rows.iter()
        .map(|r| (r.injected_fracture_volumes, f(r)))
        .filter(|p| p.0.is_finite() && p.1.is_finite())
        .map(|(a, b)| (inside(x, a), inside(y, b)))
        .collect()
}

/// An axis holding the finite `values` (and 0), padded; its span is finite.
fn range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .map(|v| v.clamp(-AXIS_LIMIT, AXIS_LIMIT))
        .fold((0.0_f64, 0.0_f64), |(a, b), v| (a.min(v), b.max(v)));
    let pad = 0.05 * (hi - lo).max(1e-30);
    (if lo < 0.0 { lo - pad } else { lo }, hi + pad)
}

fn draw_flow_panels(
    path: &Path,
    runs: &[FlowRun],
    title: &str,
    legend_title: Option<&str>,
) -> Result<()> {
    crate::io::write_atomic(path, flow_panels_svg(runs, title, legend_title)?.as_bytes())
}

fn flow_panels_svg(runs: &[FlowRun], title: &str, legend_title: Option<&str>) -> Result<String> {
    let mut svg = String::new();
    let mut tags = style::SeriesTags::default();
    draw_flow_svg(&mut svg, &mut tags, runs, title, legend_title)?;
    Ok(tags.apply(&svg))
}

/// [`draw_flow_panels`] into `svg`; an overlay's runs each in a group of `tags` per panel.
fn draw_flow_svg(
    svg: &mut String,
    tags: &mut style::SeriesTags,
    runs: &[FlowRun],
    title: &str,
    legend_title: Option<&str>,
) -> Result<()> {
    let single = runs.len() == 1;
    let legend_entries = [
        pressure_legend(runs, single),
        flow_legend(single),
        vec![(
            Mark::Line(if single { style::colour(0) } else { style::INK }, 2),
            "fluid out of the outlet".to_string(),
        )],
    ];
    // Each panel is as tall as its legend needs (an overlay of many runs lists them all
    // beside the pressure panel), and at least 300 px.
    let panel_h = legend_entries
        .iter()
        .enumerate()
        .map(|(k, e)| {
            let title = if k == 0 { legend_title } else { None };
            style::legend_height(style::LEGEND_WIDTH, title, e)
        })
        .max()
        .unwrap_or(0)
        .max(300);
    let height = style::title_height(title) + 3 * panel_h;
    let root = SVGBackend::with_string(svg, (style::WIDTH, height)).into_drawing_area();
    let body = style::titled(&root, title)?;
    let (charts, legends) = body.split_horizontally(style::WIDTH - style::LEGEND_WIDTH);
    let panels = charts.split_evenly((3, 1));
    let legend_areas = legends.split_evenly((3, 1));
    let x_max = runs
        .iter()
        .flat_map(|r| r.rows.iter())
        .map(|r| r.injected_fracture_volumes)
        .filter(|v| v.is_finite())
        .fold(1e-12, f64::max)
        .min(AXIS_LIMIT);
    let xr = (0.0, x_max);
    // Events per run: (injected volumes, what).
    let events: Vec<Vec<(f64, Event)>> = runs
        .iter()
        .map(|r| {
            let m = &r.metrics;
            m.injected_fracture_volumes_at_first_bridge
                .map(|v| (v, Event::FirstBridge))
                .into_iter()
                .chain(
                    m.injected_fracture_volumes_at_bridging
                        .map(|v| (v, Event::Bridging)),
                )
                .chain(
                    r.seal_losses_s
                        .iter()
                        .filter_map(|&t| volumes_at(r.rows, t))
                        .map(|v| (v, Event::SealLost)),
                )
                .collect()
        })
        .collect();
    let x_desc = "injected volume / V_fracture";

    // (1) Pressure difference, kPa.
    {
        let filtered: Vec<Vec<f64>> = runs
            .iter()
            .map(|r| {
                sliding_mean(r.rows, r.metrics.filter_window_s, |r| {
                    r.pressure_difference_pa
                })
            })
            .collect();
        // The axis follows the filtered values: the raw samples carry the step-to-step noise
        // of the void-fraction source (tens of kPa before any bridge on the paper's fracture)
        // and are clipped to it.
        let (lo, hi) = range(
            filtered
                .iter()
                .flatten()
                .copied()
                .chain(
                    runs.iter()
                        .map(|r| r.metrics.single_phase_pressure_difference_pa),
                )
                .map(|v| v * 1e-3),
        );
        let mut chart = style::chart(&panels[0])
            .build_cartesian_2d(0.0..x_max, lo..hi)
            .map_err(err)?;
        style::mesh(&mut chart, x_desc, "pressure difference (kPa)")?;
        for (k, (r, filt)) in runs.iter().zip(&filtered).enumerate() {
            if !single {
                tags.begin(&root, &r.label)?;
            }
            let c = if single {
                style::colour(0)
            } else {
                style::colour(k)
            };
            chart
                .draw_series(LineSeries::new(
                    points(r.rows, |r| r.pressure_difference_pa * 1e-3, xr, (lo, hi)),
                    c.mix(0.3).stroke_width(1),
                ))
                .map_err(err)?;
            chart
                .draw_series(LineSeries::new(
                    r.rows
                        .iter()
                        .zip(filt)
                        .map(|(r, f)| (r.injected_fracture_volumes, f * 1e-3))
                        .filter(|p| p.0.is_finite() && p.1.is_finite())
                        .map(|(x, y)| (inside(xr, x), inside((lo, hi), y))),
                    c.stroke_width(2),
                ))
                .map_err(err)?;
            let sp = r.metrics.single_phase_pressure_difference_pa * 1e-3;
            if sp.is_finite() {
                let sp = inside((lo, hi), sp);
                let ref_colour = if single { style::REFERENCE } else { c };
                chart
                    .draw_series(DashedLineSeries::new(
                        [(0.0, sp), (x_max, sp)],
                        8,
                        5,
                        ref_colour.stroke_width(2),
                    ))
                    .map_err(err)?;
            }
            if !single {
                tags.end(&root)?;
            }
        }
        draw_events(&mut chart, &events, single, xr, (lo, hi))?;
        style::legend(&legend_areas[0], legend_title, &legend_entries[0])?;
    }

    // (2) Inlet and outlet flow, mL/s (1 mL/s = 1e-6 m3/s).
    {
        let (lo, hi) = range(
            runs.iter()
                .flat_map(|r| r.rows.iter())
                .flat_map(|r| [r.inlet_flow_m3_s, r.outlet_flow_m3_s])
                .map(|v| v * 1e6),
        );
        let mut chart = style::chart(&panels[1])
            .build_cartesian_2d(0.0..x_max, lo..hi)
            .map_err(err)?;
        style::mesh(&mut chart, x_desc, "flow rate (mL/s)")?;
        for (k, r) in runs.iter().enumerate() {
            if !single {
                tags.begin(&root, &r.label)?;
            }
            let (ci, co) = if single {
                (style::colour(1), style::colour(0))
            } else {
                (style::colour(k), style::colour(k))
            };
            chart
                .draw_series(DashedLineSeries::new(
                    points(r.rows, |r| r.inlet_flow_m3_s * 1e6, xr, (lo, hi)),
                    6,
                    4,
                    ci.stroke_width(2),
                ))
                .map_err(err)?;
            chart
                .draw_series(LineSeries::new(
                    points(r.rows, |r| r.outlet_flow_m3_s * 1e6, xr, (lo, hi)),
                    co.stroke_width(1),
                ))
                .map_err(err)?;
            if !single {
                tags.end(&root)?;
            }
        }
        draw_events(&mut chart, &events, single, xr, (lo, hi))?;
        style::legend(&legend_areas[1], None, &legend_entries[1])?;
    }

    // (3) Cumulative loss, mL.
    {
        let (lo, hi) = range(
            runs.iter()
                .flat_map(|r| r.rows.iter())
                .map(|r| r.cumulative_loss_m3 * 1e6),
        );
        let mut chart = style::chart(&panels[2])
            .build_cartesian_2d(0.0..x_max, lo..hi)
            .map_err(err)?;
        style::mesh(&mut chart, x_desc, "cumulative loss (mL)")?;
        for (k, r) in runs.iter().enumerate() {
            if !single {
                tags.begin(&root, &r.label)?;
            }
            chart
                .draw_series(LineSeries::new(
                    points(r.rows, |r| r.cumulative_loss_m3 * 1e6, xr, (lo, hi)),
                    style::colour(k).stroke_width(2),
                ))
                .map_err(err)?;
            if !single {
                tags.end(&root)?;
            }
        }
        draw_events(&mut chart, &events, single, xr, (lo, hi))?;
        style::legend(&legend_areas[2], None, &legend_entries[2])?;
    }
    root.present().map_err(err)
}

/// The pressure panel's legend: for an overlay the runs first (what its reader looks up),
/// then the raw and filtered curves, the single-phase value and the events.
fn pressure_legend(runs: &[FlowRun], single: bool) -> Vec<(Mark, String)> {
    let window_ms = runs[0].metrics.filter_window_s * 1e3;
    let mut entries = vec![
        (
            Mark::Faint(style::colour(0)),
            "raw (mean over each sample interval), clipped".to_string(),
        ),
        (
            Mark::Line(style::colour(0), 2),
            format!("filtered: sliding mean over {window_ms:.2} ms"),
        ),
        (
            Mark::Dashed(if single {
                style::REFERENCE
            } else {
                style::colour(0)
            }),
            match runs[0].metrics.single_phase_pressure_difference_pa {
                v if single && v.is_finite() => {
                    format!("single phase (no particles): {:.3} kPa", v * 1e-3)
                }
                _ if single => "single phase (no particles): not known".to_string(),
                _ => "single phase (no particles)".to_string(),
            },
        ),
    ];
    if !single {
        for e in entries.iter_mut() {
            e.0 = match e.0 {
                Mark::Faint(_) => Mark::Faint(style::INK),
                Mark::Line(_, w) => Mark::Line(style::INK, w),
                Mark::Dashed(_) => Mark::Dashed(style::INK),
                m => m,
            };
        }
    }
    entries.extend(event_entries(runs, single));
    if !single {
        // The runs first: what a reader of an overlay looks up.
        let mut all: Vec<(Mark, String)> = runs
            .iter()
            .enumerate()
            .map(|(k, r)| (Mark::Line(style::colour(k), 3), r.label.clone()))
            .collect();
        all.extend(entries);
        entries = all;
    }
    entries
}

/// The flow panel's legend.
fn flow_legend(single: bool) -> Vec<(Mark, String)> {
    let (ci, co) = if single {
        (style::colour(1), style::colour(0))
    } else {
        (style::INK, style::INK)
    };
    vec![
        (
            Mark::Dashed(ci),
            "inlet (eps U A: falls as the inlet region packs)".to_string(),
        ),
        (Mark::Line(co, 1), "outlet (the fluid lost)".to_string()),
    ]
}

/// The events the flow figure marks.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Event {
    /// The first particle bridge (bridging initiation): a thin line.
    FirstBridge,
    /// The first closed cross-section: a solid line.
    Bridging,
    /// A seal loss: dashed.
    SealLost,
}

/// Vertical marks: the first particle bridge thin, bridging solid, seal losses dashed (the
/// event colour for one run, each run's colour for several).
fn draw_events<DB: DrawingBackend>(
    chart: &mut style::Chart2d<'_, DB>,
    events: &[Vec<(f64, Event)>],
    single: bool,
    xr: (f64, f64),
    (lo, hi): (f64, f64),
) -> Result<()> {
    for (k, ev) in events.iter().enumerate() {
        let c = if single {
            style::EVENT
        } else {
            style::colour(k)
        };
        for &(x, event) in ev.iter().filter(|e| e.0.is_finite()) {
            let x = inside(xr, x);
            if event != Event::SealLost {
                let width = if event == Event::FirstBridge { 1 } else { 2 };
                chart
                    .draw_series(LineSeries::new([(x, lo), (x, hi)], c.stroke_width(width)))
                    .map_err(err)?;
            } else {
                chart
                    .draw_series(DashedLineSeries::new(
                        [(x, lo), (x, hi)],
                        4,
                        4,
                        c.stroke_width(2),
                    ))
                    .map_err(err)?;
            }
        }
    }
    Ok(())
}

fn event_entries(runs: &[FlowRun], single: bool) -> Vec<(Mark, String)> {
    let c = if single { style::EVENT } else { style::INK };
    // In the axis's unit (fracture volumes), the time after it.
    let at = |v: Option<f64>, t: Option<f64>| match (v, t) {
        (Some(v), Some(t)) => format!("at {v:.2} V_fracture (t = {t:.4} s)"),
        (Some(v), None) => format!("at {v:.2} V_fracture"),
        (None, Some(t)) => format!("at t = {t:.4} s"),
        (None, None) => String::new(),
    };
    let m = runs[0].metrics;
    let mut e = vec![];
    if single {
        if m.first_bridge_time_s.is_some() {
            e.push((
                Mark::Line(c, 1),
                format!(
                    "first particle bridge {}",
                    at(
                        m.injected_fracture_volumes_at_first_bridge,
                        m.first_bridge_time_s
                    )
                ),
            ));
        }
        match m.bridging_time_s {
            Some(t) => e.push((
                Mark::Event(c),
                format!(
                    "bridging (first closed cross-section) {}",
                    at(m.injected_fracture_volumes_at_bridging, Some(t))
                ),
            )),
            None => e.push((Mark::Event(style::WALL), "no bridge formed".into())),
        }
    } else {
        if runs.iter().any(|r| r.metrics.first_bridge_time_s.is_some()) {
            e.push((Mark::Line(c, 1), "first particle bridge (thin)".into()));
        }
        e.push((Mark::Event(c), "bridging (each run's colour)".into()));
    }
    if runs.iter().any(|r| !r.seal_losses_s.is_empty()) {
        e.push((Mark::Dashed(c), "seal lost".into()));
    }
    e
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::sealing::SealingCriteria;
    use crate::analysis::timeseries::summarize;

    /// Values a corrupt timeseries.csv can hold: an outlet flow of -1.7e302 (the axis padding
    /// went to -inf and plotters' ticks never ended), injected volumes beyond the axis (a
    /// dashed line to a point 10^9 pixels away never ended). The figure is drawn in a
    /// moment.
    #[test]
    fn extreme_values_draw_in_a_moment() {
        let rows: Vec<Row> = (0..6)
            .map(|i| Row {
                time_s: i as f64 * 1e-4,
                injected_fracture_volumes: [0.0, -1e300, 0.5, f64::INFINITY, 1.0, 2.0][i],
                pressure_difference_pa: [1e3, -1.7e308, 2e3, 1e308, f64::NAN, 3e3][i],
                inlet_flow_m3_s: [1e-5, 4e114, 1e-5, -1.5e262, 1e-5, 1e-5][i],
                outlet_flow_m3_s: [1e-5, -1.7257e302, 1e-5, 1e-5, -4e271, 1e-5][i],
                cumulative_loss_m3: [0.0, -7e289, 1e-6, 2e-6, 3e-6, 1e300][i],
                closed_slices: (i > 2) as usize,
                bridge: "dual".into(),
                ..Row::default()
            })
            .collect();
        let metrics = summarize(
            &rows,
            &SealingCriteria::default(),
            crate::analysis::timeseries::FILTER_WINDOW_S,
            None,
        );
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("flow.svg");
        let (tx, rx) = std::sync::mpsc::channel();
        let p = path.clone();
        std::thread::spawn(move || {
            let losses = [1e-4, 3e-4];
            tx.send(
                flow_parameters(&p, &rows, "extreme", &metrics, &losses).map_err(|e| e.to_string()),
            )
        });
        let done = rx
            .recv_timeout(std::time::Duration::from_secs(60))
            .expect("the figure did not finish within 60 s");
        done.unwrap();
        assert!(std::fs::metadata(&path).unwrap().len() < 2_000_000);
    }
}

/// One averaging window of a pressure test, as [`pressure_test`] draws it.
#[derive(Debug, Clone, Copy)]
pub struct TestWindow {
    /// End of the window, s.
    pub time_s: f64,
    /// Mean inlet pressure, Pa.
    pub pressure_pa: f64,
    /// Hydraulic resistance, Pa s/m3.
    pub resistance_pa_s_m3: f64,
}

/// pressure-test.svg: (1) the inlet pressure and (2) the seal's hydraulic resistance over
/// its value in the first window, against time since the test started, with the failure
/// threshold `fraction` and the failure (`breakdown`: time, pressure, what) marked.
pub fn pressure_test(
    path: &Path,
    windows: &[TestWindow],
    start_time_s: f64,
    fraction: f64,
    breakdown: Option<(f64, f64, &str)>,
    title: &str,
) -> Result<()> {
    let mut svg = String::new();
    {
        let panel_h = 320;
        let height = style::title_height(title) + 2 * panel_h;
        let root = SVGBackend::with_string(&mut svg, (style::WIDTH, height)).into_drawing_area();
        let body = style::titled(&root, title)?;
        let (charts, legends) = body.split_horizontally(style::WIDTH - style::LEGEND_WIDTH);
        let panels = charts.split_evenly((2, 1));
        let legend_areas = legends.split_evenly((2, 1));
        let ms = |t: f64| 1e3 * (t - start_time_s);
        let x_max = windows
            .iter()
            .map(|w| ms(w.time_s))
            .chain(breakdown.map(|b| ms(b.0)))
            .filter(|x| x.is_finite())
            .fold(1e-9, f64::max);
        let xr = (0.0, x_max);
        let x_desc = "time since the test started (ms)";
        let r0 = windows.first().map_or(f64::NAN, |w| w.resistance_pa_s_m3);
        let panels_data: [(&str, Vec<(f64, f64)>); 2] = [
            (
                "inlet pressure (MPa)",
                windows
                    .iter()
                    .map(|w| (ms(w.time_s), 1e-6 * w.pressure_pa))
                    .collect(),
            ),
            (
                "resistance / first window's",
                windows
                    .iter()
                    .map(|w| (ms(w.time_s), w.resistance_pa_s_m3 / r0))
                    .collect(),
            ),
        ];
        for (k, (y_desc, pts)) in panels_data.iter().enumerate() {
            let threshold = (k == 1).then_some(fraction);
            let (lo, hi) = range(pts.iter().map(|p| p.1).chain(threshold));
            let mut chart = style::chart(&panels[k])
                .build_cartesian_2d(0.0..x_max, lo..hi)
                .map_err(err)?;
            style::mesh(&mut chart, x_desc, y_desc)?;
            let clip = |(x, y): (f64, f64)| (inside(xr, x), inside((lo, hi), y));
            chart
                .draw_series(LineSeries::new(
                    pts.iter()
                        .copied()
                        .filter(|p| p.0.is_finite() && p.1.is_finite())
                        .map(clip),
                    style::colour(0).stroke_width(2),
                ))
                .map_err(err)?;
            let mut entries = vec![(
                Mark::Line(style::colour(0), 2),
                if k == 0 {
                    "mean over each window".to_string()
                } else {
                    "pressure over inflow".to_string()
                },
            )];
            if let Some(f) = threshold {
                chart
                    .draw_series(DashedLineSeries::new(
                        [(0.0, f), (x_max, f)],
                        8,
                        5,
                        style::REFERENCE.stroke_width(2),
                    ))
                    .map_err(err)?;
                entries.push((Mark::Dashed(style::REFERENCE), format!("failure below {f}")));
            }
            if let Some((t, p, what)) = breakdown {
                let x = inside(xr, ms(t));
                chart
                    .draw_series(LineSeries::new(
                        [(x, lo), (x, hi)],
                        style::EVENT.stroke_width(2),
                    ))
                    .map_err(err)?;
                entries.push((
                    Mark::Event(style::EVENT),
                    format!("failure ({what}) at {:.3} MPa", 1e-6 * p),
                ));
            }
            style::legend(&legend_areas[k], None, &entries)?;
        }
        root.present().map_err(err)?;
    }
    crate::io::write_atomic(path, svg.as_bytes())
}
