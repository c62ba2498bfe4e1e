//! The validation figures (SVG, plotters, in the one style of `analysis::style`), like the
//! paper's Figs. 3 and 4: simulated points on the reference curves, legends beside the data.
//! - Settling: dimensionless terminal velocity u* against dimensionless diameter d* (DESIGN.md
//!   section 3; the definitions are written on the figure), Concha's curve and the Di Felice
//!   (eps = 1) curve, the simulated spheres with and without the undisturbed-velocity
//!   correction; under it an error panel (%, against the drag law and against Concha), since
//!   seven decades of log-log axes hide errors of a few per cent.
//! - Ergun: pressure gradient against superficial velocity, Ergun's line and the Di Felice
//!   implied values, the simulated points.

use super::ergun::ErgunResult;
use super::settling::{SettlingResult, GRAVITY};
use crate::analysis::style::{self, err, font, Mark};
use crate::physics::drag::di_felice_cd;
use crate::physics::reference::{concha_cd, terminal_velocity};
use crate::validation::percent;
use anyhow::Result;
use plotters::prelude::*;
use std::path::Path;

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

/// Fig. 3: u* against d*, log-log, over an error panel (simulated against the drag law and
/// against Concha, %), with d* and u* defined under the panels.
pub fn settling(path: &Path, rows: &[SettlingResult]) -> Result<()> {
    let mut svg = String::new();
    draw_settling(&mut svg, rows)?;
    crate::io::write_atomic(path, svg.as_bytes())
}

fn draw_settling(svg: &mut String, rows: &[SettlingResult]) -> Result<()> {
    let root = SVGBackend::with_string(svg, (style::WIDTH, 900)).into_drawing_area();
    let body = style::titled(
        &root,
        "Single-sphere settling (the box walls' effect left out, as in the paper)",
    )?;
    let (body, foot) = body.split_vertically(900 - 40 - 72);
    let (charts, legends) = body.split_horizontally(style::WIDTH - style::LEGEND_WIDTH);
    let (top, bottom) = charts.split_vertically(480);
    let (top_legend, bottom_legend) = legends.split_vertically(480);
    let (x0, x1) = (1e-2f64, 3e2f64);
    let (y0, y1) = (1e-6f64, 1e2f64);
    let mut chart = style::chart(&top)
        .build_cartesian_2d((x0..x1).log_scale(), (y0..y1).log_scale())
        .map_err(err)?;
    style::mesh(
        &mut chart,
        "dimensionless diameter d*",
        "dimensionless terminal velocity u*",
    )?;
    let xs: Vec<f64> = (0..=200)
        .map(|i| x0 * (x1 / x0).powf(i as f64 / 200.0))
        .collect();
    let curves = [
        ("Concha", concha_cd as fn(f64) -> f64, style::REFERENCE),
        (
            "Di Felice, eps = 1 (the drag law)",
            di_felice_cd as fn(f64) -> f64,
            style::colour(0),
        ),
    ];
    for (_, cd, colour) in curves {
        chart
            .draw_series(LineSeries::new(
                xs.iter().map(|&x| (x, curve_u_star(x, cd))),
                colour.stroke_width(2),
            ))
            .map_err(err)?;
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
    let (on_c, off_c) = (style::colour(1), style::colour(2));
    chart
        .draw_series(
            pts(true)
                .into_iter()
                .map(|p| Circle::new(p, 6, on_c.filled())),
        )
        .map_err(err)?;
    chart
        .draw_series(
            pts(false)
                .into_iter()
                .map(|p| TriangleMarker::new(p, 7, off_c.stroke_width(2))),
        )
        .map_err(err)?;
    style::legend(
        &top_legend,
        None,
        &[
            (Mark::Line(curves[0].2, 2), curves[0].0.to_string()),
            (Mark::Line(curves[1].2, 2), curves[1].0.to_string()),
            (
                Mark::Dot(on_c),
                "simulated, undisturbed-velocity correction".to_string(),
            ),
            (
                Mark::Triangle(off_c),
                "simulated, no correction".to_string(),
            ),
        ],
    )?;

    // Errors, %.
    let errors: Vec<(f64, f64, f64, f64)> = rows
        .iter()
        .map(|r| {
            (
                scales(r).0,
                r.error_drag_law,
                r.error_drag_law_uncorrected,
                r.error_concha,
            )
        })
        .collect();
    let law_vs_concha: Vec<(f64, f64)> = xs
        .iter()
        .map(|&x| {
            (
                x,
                percent(curve_u_star(x, di_felice_cd), curve_u_star(x, concha_cd)),
            )
        })
        .collect();
    let e_max = errors
        .iter()
        .flat_map(|e| [e.1, e.2, e.3])
        .chain(law_vs_concha.iter().map(|p| p.1))
        .filter(|v| v.is_finite())
        .fold(2.0_f64, |a, v| a.max(v.abs()))
        * 1.15;
    let mut chart = style::chart(&bottom)
        .build_cartesian_2d((x0..x1).log_scale(), -e_max..e_max)
        .map_err(err)?;
    style::mesh(&mut chart, "dimensionless diameter d*", "error (%)")?;
    chart
        .draw_series(LineSeries::new(
            [(x0, 0.0), (x1, 0.0)],
            style::INK.stroke_width(1),
        ))
        .map_err(err)?;
    chart
        .draw_series(DashedLineSeries::new(
            law_vs_concha,
            6,
            4,
            style::REFERENCE.stroke_width(2),
        ))
        .map_err(err)?;
    chart
        .draw_series(
            errors
                .iter()
                .map(|e| Circle::new((e.0, e.1), 6, on_c.filled())),
        )
        .map_err(err)?;
    chart
        .draw_series(
            errors
                .iter()
                .map(|e| TriangleMarker::new((e.0, e.2), 7, off_c.stroke_width(2))),
        )
        .map_err(err)?;
    chart
        .draw_series(
            errors
                .iter()
                .map(|e| Cross::new((e.0, e.3), 6, style::REFERENCE.stroke_width(2))),
        )
        .map_err(err)?;
    style::legend(
        &bottom_legend,
        None,
        &[
            (
                Mark::Dot(on_c),
                "simulated (corrected) vs the drag law".to_string(),
            ),
            (
                Mark::Triangle(off_c),
                "simulated (no correction) vs the drag law".to_string(),
            ),
            (
                Mark::Cross(style::REFERENCE),
                "simulated (corrected) vs Concha".to_string(),
            ),
            (
                Mark::Dashed(style::REFERENCE),
                "the drag law's own curve vs Concha".to_string(),
            ),
        ],
    )?;

    for (i, line) in [
        "dimensionless diameter d* = d [(4/3) (ρp − ρf) ρf g / μ²]^(1/3)",
        "dimensionless terminal velocity u* = u [3 ρf² / (4 μ (ρp − ρf) g)]^(1/3)",
        "error = 100 (u simulated / u reference − 1), %; spheres of diameter d and density ρp in a fluid of density ρf and viscosity μ",
    ]
    .iter()
    .enumerate()
    {
        foot.draw(&Text::new(
            line.to_string(),
            (style::Y_LABEL_AREA as i32, 4 + 21 * i as i32),
            font(style::NOTE_SIZE),
        ))
        .map_err(err)?;
    }
    root.present().map_err(err)
}

/// Fig. 4: dp/L against the superficial velocity.
pub fn ergun(path: &Path, r: &ErgunResult) -> Result<()> {
    let mut svg = String::new();
    draw_ergun(&mut svg, r)?;
    crate::io::write_atomic(path, svg.as_bytes())
}

fn draw_ergun(svg: &mut String, r: &ErgunResult) -> Result<()> {
    let root = SVGBackend::with_string(svg, (style::WIDTH, 640)).into_drawing_area();
    let body = style::titled(
        &root,
        &format!(
            "Packed bed, {:?} drag: {} spheres of {:.1} mm, mean eps {:.3}",
            r.drag_law,
            r.particles,
            r.diameter * 1e3,
            r.mean_eps
        ),
    )?;
    let (area, legend) = body.split_horizontally(style::WIDTH - style::LEGEND_WIDTH);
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
    let mut chart = style::chart(&area)
        .build_cartesian_2d(0.0..u_max * 1e3, 0.0..y_max * 1e-3)
        .map_err(err)?;
    style::mesh(
        &mut chart,
        "superficial velocity U (mm/s)",
        "pressure gradient dp/L (kPa/m)",
    )?;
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
            style::REFERENCE.stroke_width(2),
        ))
        .map_err(err)?;
    for f in [0.9, 1.1] {
        chart
            .draw_series(DashedLineSeries::new(
                line(&|u| f * r.ergun_at(u)),
                6,
                4,
                style::REFERENCE.mix(0.6).stroke_width(1),
            ))
            .map_err(err)?;
    }
    let implied = style::colour(0);
    chart
        .draw_series(LineSeries::new(
            std::iter::once((0.0, 0.0)).chain(
                r.points
                    .iter()
                    .map(|p| (p.superficial_velocity * 1e3, p.law_implied * 1e-3)),
            ),
            implied.stroke_width(1),
        ))
        .map_err(err)?;
    chart
        .draw_series(r.points.iter().map(|p| {
            Cross::new(
                (p.superficial_velocity * 1e3, p.law_implied * 1e-3),
                7,
                implied.stroke_width(2),
            )
        }))
        .map_err(err)?;
    let sim = style::colour(1);
    chart
        .draw_series(r.points.iter().map(|p| {
            Circle::new(
                (p.superficial_velocity * 1e3, p.simulated * 1e-3),
                5,
                sim.filled(),
            )
        }))
        .map_err(err)?;
    style::legend(
        &legend,
        None,
        &[
            (
                Mark::Line(style::REFERENCE, 2),
                "Ergun (mean eps)".to_string(),
            ),
            (
                Mark::Dashed(style::REFERENCE),
                "Ergun +/- 10 % (the paper's band)".to_string(),
            ),
            (
                Mark::Cross(implied),
                format!(
                    "{:?} implied (measured eps field, cell by cell)",
                    r.drag_law
                ),
            ),
            (Mark::Dot(sim), "simulated".to_string()),
        ],
    )?;
    root.present().map_err(err)
}
