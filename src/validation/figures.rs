//! The validation figures (SVG, plotters), like the paper's Figs. 3 and 4: simulated points on
//! the reference curves.
//! - Settling: dimensionless terminal velocity u* against dimensionless diameter d* (DESIGN.md
//!   section 3 for the definitions), Concha's curve and the Di Felice (eps = 1) curve, the
//!   simulated spheres with and without the undisturbed-velocity correction.
//! - Ergun: pressure gradient against superficial velocity, Ergun's line and the Di Felice
//!   implied values, the simulated points.

use super::ergun::ErgunResult;
use super::settling::{SettlingResult, GRAVITY};
use crate::physics::drag::di_felice_cd;
use crate::physics::reference::{concha_cd, terminal_velocity};
use anyhow::{anyhow, Result};
use plotters::prelude::*;
use std::path::Path;

fn err<E: std::fmt::Debug>(e: E) -> anyhow::Error {
    anyhow!("drawing a figure: {e:?}")
}

/// d* and the factor u* / u of a case.
fn scales(r: &SettlingResult) -> (f64, f64) {
    let c = &r.case;
    let drho = c.particle_density - c.fluid_density;
    let d_star = c.diameter
        * (4.0 / 3.0 * drho * c.fluid_density * GRAVITY / (c.viscosity * c.viscosity)).cbrt();
    let u_factor = (3.0 * c.fluid_density.powi(2) / (4.0 * c.viscosity * drho * GRAVITY)).cbrt();
    (d_star, u_factor)
}

/// u* of a drag curve at d* (a fluid with rho_f = 1, mu = 1, drho g chosen so that d = d*).
fn curve_u_star(d_star: f64, cd: fn(f64) -> f64) -> f64 {
    // With rho_f = mu = 1 and (4/3) drho g = 1: d* = d and u* = u (3 / (4 drho g))^(1/3) = u.
    let drho_g = 0.75;
    terminal_velocity(d_star, 1.0 + drho_g, 1.0, 1.0, 1.0, cd)
}

/// Fig. 3: u* against d*, log-log.
pub fn settling(path: &Path, rows: &[SettlingResult]) -> Result<()> {
    let root = SVGBackend::new(path, (800, 600)).into_drawing_area();
    root.fill(&WHITE).map_err(err)?;
    let (x0, x1) = (1e-2f64, 3e2f64);
    let (y0, y1) = (1e-6f64, 1e2f64);
    let mut chart = ChartBuilder::on(&root)
        .caption(
            "Single-sphere settling (box walls' effect left out, as in the paper)",
            ("sans-serif", 18),
        )
        .margin(12)
        .x_label_area_size(45)
        .y_label_area_size(65)
        .build_cartesian_2d((x0..x1).log_scale(), (y0..y1).log_scale())
        .map_err(err)?;
    chart
        .configure_mesh()
        .x_desc("dimensionless diameter d*")
        .y_desc("dimensionless terminal velocity u*")
        .draw()
        .map_err(err)?;
    let xs: Vec<f64> = (0..=200)
        .map(|i| x0 * (x1 / x0).powf(i as f64 / 200.0))
        .collect();
    for (name, cd, colour) in [
        ("Concha", concha_cd as fn(f64) -> f64, BLACK),
        ("Di Felice, eps = 1", di_felice_cd as fn(f64) -> f64, BLUE),
    ] {
        chart
            .draw_series(LineSeries::new(
                xs.iter().map(|&x| (x, curve_u_star(x, cd))),
                colour.stroke_width(2),
            ))
            .map_err(err)?
            .label(name)
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], colour));
    }
    let pts = |on: bool| -> Vec<(f64, f64)> {
        rows.iter()
            .map(|r| {
                let (ds, f) = scales(r);
                let v = if on {
                    r.corrected.velocity
                } else {
                    r.uncorrected.velocity
                };
                (ds, v * f)
            })
            .collect()
    };
    chart
        .draw_series(
            pts(true)
                .into_iter()
                .map(|p| Circle::new(p, 6, RED.filled())),
        )
        .map_err(err)?
        .label("simulated, undisturbed-velocity correction")
        .legend(|(x, y)| Circle::new((x + 10, y), 5, RED.filled()));
    chart
        .draw_series(
            pts(false)
                .into_iter()
                .map(|p| TriangleMarker::new(p, 6, GREEN.stroke_width(2))),
        )
        .map_err(err)?
        .label("simulated, no correction")
        .legend(|(x, y)| TriangleMarker::new((x + 10, y), 5, GREEN.stroke_width(2)));
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperLeft)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()
        .map_err(err)?;
    root.present().map_err(err)
}

/// Fig. 4: dp/L against the superficial velocity.
pub fn ergun(path: &Path, r: &ErgunResult) -> Result<()> {
    let root = SVGBackend::new(path, (800, 600)).into_drawing_area();
    root.fill(&WHITE).map_err(err)?;
    let u_max = r
        .points
        .iter()
        .map(|p| p.superficial_velocity)
        .fold(1e-12, f64::max)
        * 1.1;
    let y_max = r
        .points
        .iter()
        .flat_map(|p| [p.simulated, p.ergun, p.law_implied])
        .fold(1e-12, f64::max)
        * 1.1;
    let mut chart = ChartBuilder::on(&root)
        .caption(
            format!(
                "Packed bed, {:?} drag: {} spheres of {:.1} mm, mean eps {:.3}",
                r.drag_law,
                r.particles,
                r.diameter * 1e3,
                r.mean_eps
            ),
            ("sans-serif", 18),
        )
        .margin(12)
        .x_label_area_size(45)
        .y_label_area_size(75)
        .build_cartesian_2d(0.0..u_max * 1e3, 0.0..y_max * 1e-3)
        .map_err(err)?;
    chart
        .configure_mesh()
        .x_desc("superficial velocity U (mm/s)")
        .y_desc("pressure gradient dp/L (kPa/m)")
        .draw()
        .map_err(err)?;
    let line = |f: &dyn Fn(f64) -> f64| -> Vec<(f64, f64)> {
        (0..=50)
            .map(|i| {
                let u = u_max * i as f64 / 50.0;
                (u * 1e3, f(u) * 1e-3)
            })
            .collect()
    };
    chart
        .draw_series(LineSeries::new(
            line(&|u| r.ergun_at(u)),
            BLACK.stroke_width(2),
        ))
        .map_err(err)?
        .label("Ergun (mean eps)")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK));
    for f in [0.9, 1.1] {
        chart
            .draw_series(LineSeries::new(
                line(&|u| f * r.ergun_at(u)),
                BLACK.mix(0.4).stroke_width(1),
            ))
            .map_err(err)?;
    }
    chart
        .draw_series(std::iter::empty::<Circle<(f64, f64), i32>>())
        .map_err(err)?
        .label("Ergun +/- 10 % (the paper's band)")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK.mix(0.4)));
    chart
        .draw_series(LineSeries::new(
            std::iter::once((0.0, 0.0)).chain(
                r.points
                    .iter()
                    .map(|p| (p.superficial_velocity * 1e3, p.law_implied * 1e-3)),
            ),
            BLUE.stroke_width(1),
        ))
        .map_err(err)?;
    chart
        .draw_series(r.points.iter().map(|p| {
            Cross::new(
                (p.superficial_velocity * 1e3, p.law_implied * 1e-3),
                7,
                BLUE.stroke_width(2),
            )
        }))
        .map_err(err)?
        .label(format!(
            "{:?} implied (measured eps field, cell by cell)",
            r.drag_law
        ))
        .legend(|(x, y)| Cross::new((x + 10, y), 5, BLUE.stroke_width(2)));
    chart
        .draw_series(r.points.iter().map(|p| {
            Circle::new(
                (p.superficial_velocity * 1e3, p.simulated * 1e-3),
                5,
                RED.filled(),
            )
        }))
        .map_err(err)?
        .label("simulated")
        .legend(|(x, y)| Circle::new((x + 10, y), 5, RED.filled()));
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperLeft)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()
        .map_err(err)?;
    root.present().map_err(err)
}
