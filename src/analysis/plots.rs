//! Figures a user reads without ParaView (SVG, plotters): the flow parameters against the
//! injected volume (the paper's Fig. 7 (a)-(c)) and side views of the particles (Figs. 5, 6, 8).

use super::timeseries::Row;
use anyhow::{anyhow, Result};
use plotters::prelude::*;
use std::path::Path;

/// Particles seen from the side (x-z) at one moment.
#[derive(Debug, Clone, Default)]
pub struct SideView {
    pub time_s: f64,
    pub injected_volumes: f64,
    /// (x, z, speed, immobile)
    pub particles: Vec<(f64, f64, f64, bool)>,
}

fn err<E: std::fmt::Debug>(e: E) -> anyhow::Error {
    anyhow!("drawing a figure: {e:?}")
}

/// Pressure difference, outlet flow rate and cumulative loss against injected fracture volumes.
pub fn flow_parameters(path: &Path, rows: &[Row], title: &str) -> Result<()> {
    draw_flow_panels(path, &[(title, rows)], Some(title))
}

/// Side views (x-z) of the particles at several moments, coloured by speed (blue slow, red
/// fast, relative to `v_ref`), immobile particles in black.
pub fn side_views(
    path: &Path,
    views: &[SideView],
    x_range: (f64, f64),
    height: f64,
    v_ref: f64,
) -> Result<()> {
    let n = views.len().max(1);
    let root = SVGBackend::new(path, (1000, 230 * n as u32)).into_drawing_area();
    root.fill(&WHITE).map_err(err)?;
    for (panel, v) in root.split_evenly((n, 1)).iter().zip(views) {
        let caption = format!(
            "t = {:.4} s, {:.2} V_fracture injected (black: immobile)",
            v.time_s, v.injected_volumes
        );
        let mut chart = ChartBuilder::on(panel)
            .caption(caption, ("sans-serif", 14))
            .margin(8)
            .x_label_area_size(30)
            .y_label_area_size(45)
            .build_cartesian_2d(x_range.0 * 1e3..x_range.1 * 1e3, 0.0..height * 1e3)
            .map_err(err)?;
        chart
            .configure_mesh()
            .x_desc("x (mm)")
            .y_desc("z (mm)")
            .draw()
            .map_err(err)?;
        chart
            .draw_series(v.particles.iter().map(|&(x, z, s, immobile)| {
                let c = if immobile {
                    BLACK
                } else {
                    let f = (s / v_ref).clamp(0.0, 1.0);
                    RGBColor((255.0 * f) as u8, 40, (255.0 * (1.0 - f)) as u8)
                };
                Circle::new((x * 1e3, z * 1e3), 1, c.filled())
            }))
            .map_err(err)?;
    }
    root.present().map_err(err)
}

/// Several runs overlaid: pressure difference, outlet flow and cumulative loss against the
/// injected volume, one colour per run.
pub fn overlay(path: &Path, runs: &[(&str, &[Row])]) -> Result<()> {
    draw_flow_panels(path, runs, None)
}

/// The three flow panels, one line per run; a legend when there are several runs.
fn draw_flow_panels(path: &Path, runs: &[(&str, &[Row])], title: Option<&str>) -> Result<()> {
    let root = SVGBackend::new(path, (900, 900)).into_drawing_area();
    root.fill(&WHITE).map_err(err)?;
    let root = match title {
        Some(t) => root.titled(t, ("sans-serif", 20)).map_err(err)?,
        None => root,
    };
    let panels = root.split_evenly((3, 1));
    let x_max = runs
        .iter()
        .flat_map(|r| r.1.iter())
        .map(|r| r.injected_fracture_volumes)
        .fold(1e-12, f64::max);
    let series: [(&str, fn(&Row) -> f64); 3] = [
        ("pressure difference (MPa)", |r| {
            r.pressure_difference_pa * 1e-6
        }),
        ("outlet flow rate (1e-5 m3/s)", |r| r.outlet_flow_m3_s * 1e5),
        ("cumulative loss (1e-6 m3)", |r| r.cumulative_loss_m3 * 1e6),
    ];
    for (n, (panel, (label, f))) in panels.iter().zip(series).enumerate() {
        let (lo, hi) = runs
            .iter()
            .flat_map(|r| r.1.iter())
            .map(f)
            .filter(|v| v.is_finite())
            .fold((0.0_f64, 1e-12_f64), |(a, b), v| (a.min(v), b.max(v)));
        let mut chart = ChartBuilder::on(panel)
            .margin(10)
            .x_label_area_size(35)
            .y_label_area_size(60)
            .build_cartesian_2d(0.0..x_max, lo..hi * 1.05)
            .map_err(err)?;
        chart
            .configure_mesh()
            .x_desc("injected volume / V_fracture")
            .y_desc(label)
            .draw()
            .map_err(err)?;
        for (k, (name, rows)) in runs.iter().enumerate() {
            let colour = Palette99::pick(k).to_rgba();
            let s = chart
                .draw_series(LineSeries::new(
                    rows.iter()
                        .map(|r| (r.injected_fracture_volumes, f(r)))
                        .filter(|p| p.1.is_finite()),
                    colour,
                ))
                .map_err(err)?;
            if n == 0 && runs.len() > 1 {
                s.label(*name)
                    .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 15, y)], colour));
            }
        }
        if n == 0 && runs.len() > 1 {
            chart
                .configure_series_labels()
                .background_style(WHITE.mix(0.8))
                .border_style(BLACK)
                .draw()
                .map_err(err)?;
        }
    }
    root.present().map_err(err)
}
