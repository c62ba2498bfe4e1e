//! side-view.svg: the particles at a few moments from the side (x-z) and from above (x-y),
//! coloured by speed (the paper's Figs. 5, 6, 8), in the one style of [`crate::analysis::style`].

use crate::analysis::style::{self, err, font};
use crate::case::Fracture;
use crate::geometry::mesh::Shape;
use anyhow::Result;
use plotters::prelude::*;
use plotters::style::text_anchor;
use std::path::Path;

/// One particle in a side view: centre (m), radius (m), speed (m/s) and whether it is
/// immobile (the caller's definition; the run uses the sealing monitor's).
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ViewParticle {
    pub x: f64,
    pub y: f64,
    pub z: f64,
    pub radius: f64,
    pub speed: f64,
    pub immobile: bool,
    /// Its blend component (0 for one material).
    #[serde(default)]
    pub component: u8,
}

/// The particles at one moment, drawn from the side (x-z) and from above (x-y).
#[derive(Debug, Clone, Default, serde::Serialize, serde::Deserialize)]
pub struct SideView {
    pub time_s: f64,
    pub injected_volumes: f64,
    pub particles: Vec<ViewParticle>,
}

/// side-view.svg: for each view, the particles from the side (x-z, true aspect, discs of the
/// particle radius) above a view from the top (x-y, between the fracture walls at +-w(x)/2;
/// stretched across y by the factor its axis label states where the aperture would be thinner
/// than 60 px, with a 1 mm scale bar in each direction). Colour: speed in m/s over the
/// views' own range ([`speed_range`]), the inlet velocity `v_ref` marked on the bar;
/// immobile particles grey.
///
/// With `components` (a blend's component names) the particles are coloured by component
/// instead, one colour each from the style's palette, named in the bar's place.
pub fn side_views(
    path: &Path,
    views: &[SideView],
    fracture: &Fracture,
    v_ref: f64,
    components: Option<&[String]>,
) -> Result<()> {
    // Drawn in memory and written whole (a full disk leaves the old figure, not a torn one).
    let mut svg = String::new();
    draw_side_views(&mut svg, views, fracture, v_ref, components)?;
    crate::io::write_atomic(path, svg.as_bytes())
}

fn draw_side_views(
    svg: &mut String,
    views: &[SideView],
    fracture: &Fracture,
    v_ref: f64,
    components: Option<&[String]>,
) -> Result<()> {
    let shape = Shape::Wedge {
        length: fracture.length,
        height: fracture.height,
        inlet_width: fracture.inlet_width,
        outlet_width: fracture.outlet_width,
    };
    let (x0, x1) = (-fracture.inlet_channel_length, fracture.length);
    let bar_w = 120u32;
    let chart_w = style::WIDTH - bar_w;
    let plot_w = (chart_w - style::Y_LABEL_AREA - style::MARGIN_LEFT - style::MARGIN_RIGHT) as f64;
    let px_per_m = plot_w / (x1 - x0);
    let frame = style::MARGIN_TOP + style::MARGIN_BOTTOM + style::X_LABEL_AREA;
    let xz_plot_h = (fracture.height * px_per_m).round().max(40.0);
    // The x-y view: the aperture at the inlet plus a margin of rock on both sides.
    let y_half = 0.75 * fracture.inlet_width.max(fracture.outlet_width);
    let true_h = 2.0 * y_half * px_per_m;
    let stretch = (60.0 / true_h).ceil().max(1.0);
    let xy_plot_h = (true_h * stretch).round();
    let caption_h = 30u32;
    let view_h = caption_h + 2 * frame + xz_plot_h as u32 + xy_plot_h as u32 + 10;
    let n = views.len().max(1) as u32;
    let root = SVGBackend::with_string(svg, (style::WIDTH, view_h * n)).into_drawing_area();
    root.fill(&WHITE).map_err(err)?;
    let (left, bar) = root.split_horizontally(chart_w);
    let (top, clipped) = speed_range(views, v_ref);
    match components {
        None => style::speed_colour_bar(&bar.margin(20, 0, 0, 0), top, v_ref, clipped)?,
        Some(names) => component_legend(&bar.margin(20, 0, 0, 0), names)?,
    }
    let z_mm = fracture.height * 1e3;
    for (k, v) in views.iter().enumerate() {
        let area = left.margin(k as u32 * view_h, 0, 0, 0);
        let (cap, rest) = area.split_vertically(caption_h);
        let immobile = v.particles.iter().filter(|p| p.immobile).count();
        cap.draw(&Text::new(
            format!(
                "t = {:.4} s, {:.2} V_fracture injected: {} particles, {} immobile",
                v.time_s,
                v.injected_volumes,
                v.particles.len(),
                immobile
            ),
            (style::Y_LABEL_AREA as i32 + style::MARGIN_LEFT as i32, 8),
            font(style::CAPTION_SIZE),
        ))
        .map_err(err)?;
        let (xz, rest) = rest.split_vertically(frame + xz_plot_h as u32);
        let (xy, _) = rest.split_vertically(frame + xy_plot_h as u32);

        // Side (x-z), true aspect.
        let mut chart = style::chart(&xz)
            .build_cartesian_2d(x0 * 1e3..x1 * 1e3, 0.0..z_mm)
            .map_err(err)?;
        style::mesh(
            &mut chart,
            "x (mm), along the fracture from its entrance",
            "z (mm)",
        )?;
        // The inlet channel shaded, the entrance and the outlet dashed.
        chart
            .draw_series([Rectangle::new(
                [(x0 * 1e3, 0.0), (0.0, z_mm)],
                style::WALL.mix(0.12).filled(),
            )])
            .map_err(err)?;
        let scale = chart.plotting_area().get_pixel_range().0;
        let px_mm = (scale.end - scale.start) as f64 / ((x1 - x0) * 1e3);
        let mut sorted: Vec<&ViewParticle> = v.particles.iter().collect();
        // Immobile last, so the seal is seen over the moving particles behind it.
        sorted.sort_by_key(|p| p.immobile);
        chart
            .draw_series(sorted.iter().map(|p| {
                let c = particle_colour(p, top, components.is_some());
                let r_px = (p.radius * 1e3 * px_mm).round().max(1.0) as i32;
                Circle::new((p.x * 1e3, p.z * 1e3), r_px, c.filled())
            }))
            .map_err(err)?;
        for x in [0.0, x1 * 1e3] {
            chart
                .draw_series(DashedLineSeries::new(
                    [(x, 0.0), (x, z_mm)],
                    6,
                    4,
                    style::WALL.stroke_width(2),
                ))
                .map_err(err)?;
        }
        // Top and bottom walls.
        for z in [0.0, z_mm] {
            chart
                .draw_series(LineSeries::new(
                    [(x0 * 1e3, z), (x1 * 1e3, z)],
                    style::WALL.stroke_width(3),
                ))
                .map_err(err)?;
        }

        // Top (x-y) between the walls.
        let ym = y_half * 1e3;
        let y_desc = if stretch > 1.0 {
            format!("y (mm), x{stretch:.0}")
        } else {
            "y (mm)".to_string()
        };
        let mut chart = style::chart(&xy)
            .build_cartesian_2d(x0 * 1e3..x1 * 1e3, -ym..ym)
            .map_err(err)?;
        style::mesh(&mut chart, "x (mm), seen from above", &y_desc)?;
        let xs: Vec<f64> = (0..=200)
            .map(|i| x0 + (x1 - x0) * i as f64 / 200.0)
            .collect();
        for side in [1.0, -1.0] {
            let mut rock: Vec<(f64, f64)> = xs
                .iter()
                .map(|&x| (x * 1e3, side * 0.5 * shape.aperture(x) * 1e3))
                .collect();
            rock.push((x1 * 1e3, side * ym));
            rock.push((x0 * 1e3, side * ym));
            chart
                .draw_series([Polygon::new(rock, style::WALL.mix(0.45).filled())])
                .map_err(err)?;
        }
        chart
            .draw_series(sorted.iter().map(|p| {
                let c = particle_colour(p, top, components.is_some());
                let pts: Vec<(f64, f64)> = (0..10)
                    .map(|i| {
                        let a = std::f64::consts::TAU * i as f64 / 10.0;
                        (
                            (p.x + p.radius * a.cos()) * 1e3,
                            (p.y + p.radius * a.sin()) * 1e3,
                        )
                    })
                    .collect();
                Polygon::new(pts, c.filled())
            }))
            .map_err(err)?;
        if stretch > 1.0 {
            // 1 mm in x and in y (the y bar `stretch` times longer on the page).
            let (bx, by) = (x1 * 1e3 - 1.3, -ym + 0.1 * ym);
            let bar_style = style::INK.stroke_width(2);
            chart
                .draw_series([
                    PathElement::new(vec![(bx, by), (bx + 1.0, by)], bar_style),
                    PathElement::new(vec![(bx, by), (bx, by + 1.0)], bar_style),
                ])
                .map_err(err)?;
            let anchor = chart.backend_coord(&(bx, by));
            xy.draw(&Text::new(
                "1 mm",
                (
                    anchor.0 - xy.get_base_pixel().0 - 4,
                    anchor.1 - xy.get_base_pixel().1 - 2,
                ),
                font(style::TICK_SIZE).pos(text_anchor::Pos::new(
                    text_anchor::HPos::Right,
                    text_anchor::VPos::Bottom,
                )),
            ))
            .map_err(err)?;
        }
    }
    root.present().map_err(err)
}

/// The colour of blend component `k`.
fn component_colour(k: u8) -> RGBColor {
    style::PALETTE[k as usize % style::PALETTE.len()]
}

/// The components' names beside their colours, in the speed bar's place.
fn component_legend<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    names: &[String],
) -> Result<()> {
    for (k, name) in names.iter().enumerate() {
        let y = 10 + 22 * k as i32;
        area.draw(&Circle::new((12, y), 6, component_colour(k as u8).filled()))
            .map_err(err)?;
        area.draw(&Text::new(
            name.clone(),
            (24, y - 7),
            font(style::TICK_SIZE),
        ))
        .map_err(err)?;
    }
    Ok(())
}

fn particle_colour(p: &ViewParticle, top: f64, by_component: bool) -> RGBColor {
    if by_component {
        component_colour(p.component)
    } else if p.immobile {
        style::IMMOBILE
    } else {
        style::speed_colour(p.speed / top)
    }
}

/// The top of the speed colour bar (m/s) and whether faster particles are clipped to it: the
/// 99.5th percentile of the moving particles' speeds over every view (a few particles flung
/// off a collision do not wash out the rest) rounded up to a round number, and at least the
/// inlet velocity `v_ref`, which the bar marks.
fn speed_range(views: &[SideView], v_ref: f64) -> (f64, bool) {
    let mut speeds: Vec<f64> = views
        .iter()
        .flat_map(|v| v.particles.iter())
        .filter(|p| !p.immobile && p.speed.is_finite())
        .map(|p| p.speed)
        .collect();
    speeds.sort_by(f64::total_cmp);
    let high = speeds
        .get(((speeds.len() as f64 * 0.995) as usize).min(speeds.len().saturating_sub(1)))
        .copied()
        .unwrap_or(0.0);
    let v_ref = if v_ref.is_finite() && v_ref > 0.0 {
        v_ref
    } else {
        0.0
    };
    let top = style::nice_ceil(high.max(v_ref));
    let clipped = speeds.last().is_some_and(|&v| v > top);
    (top, clipped)
}
