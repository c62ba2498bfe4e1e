//! One figure of a metric (or of the sealing probability) against a swept parameter: each
//! point's seeds as rings, its centre as a dot, its range as a capped bar; points without a
//! value as grey crosses on the x axis, named in the legend.

use super::families::{Axis, Family};
use super::Collected;
use crate::analysis::style::{self, err, font, Mark};
use crate::io::write_atomic;
use anyhow::Result;
use plotters::prelude::*;
use plotters::style::text_anchor;
use std::path::Path;

/// What is drawn at one point of a metric figure.
pub(super) struct PointValues {
    pub(super) point: usize,
    pub(super) x: f64,
    /// The seeds' values (finite ones).
    pub(super) seeds: Vec<f64>,
    /// Complete seeds without a value.
    pub(super) missing: usize,
    /// The point's value: (centre, low, high) of the bar; None: no value at all.
    pub(super) centre: Option<(f64, f64, f64)>,
    /// A note beside the centre ("3/8").
    pub(super) tag: Option<String>,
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
pub(super) fn metric_figure(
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

    #[test]
    fn y_range_survives_no_values_and_one_value() {
        assert_eq!(y_range([f64::NAN].into_iter()), (0.0, 1.0));
        let (lo, hi) = y_range([2.0].into_iter());
        assert!(lo == 0.0 && hi > 2.0);
        let (lo, hi) = y_range([0.0, 0.0].into_iter());
        assert!(lo == 0.0 && hi > 0.05);
    }
}
