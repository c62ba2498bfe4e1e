//! The one style of every figure fracseal draws (plotters, SVG backend): fonts, colours,
//! margins, the axis mesh, legends drawn beside the data (never on it), the speed colour map
//! and its bar. `analysis::plots` (flow, side views, compare) and `validation::figures`
//! (settling, Ergun) draw through these alone.
//!
//! Also, in their own files: the series groups of a figure's SVG ([`SeriesTags`], `series`)
//! and the check that every text element of a figure lies inside its view box
//! ([`text_outside_view_box`], `text_check`), which the figure tests run on every kind of
//! figure.

mod series;
mod text_check;

pub use series::{xml_escape, SeriesTags};
pub use text_check::{overlapping_texts, text_outside_view_box, TextBox};

use anyhow::{anyhow, Result};
use plotters::coord::ranged1d::ValueFormatter;
use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor;

/// Font family of every text.
pub const FONT: &str = "sans-serif";
/// Font sizes in plotters' units (the SVG `font-size` is these over 1.24).
pub const TITLE_SIZE: f64 = 22.0;
pub const CAPTION_SIZE: f64 = 17.0;
pub const LABEL_SIZE: f64 = 16.0;
pub const TICK_SIZE: f64 = 14.0;
pub const NOTE_SIZE: f64 = 14.0;

/// Figure width, px.
pub const WIDTH: u32 = 1000;
/// Space around a chart, px: the right margin holds half of the last x tick label.
pub const MARGIN_TOP: u32 = 10;
pub const MARGIN_RIGHT: u32 = 28;
pub const MARGIN_LEFT: u32 = 8;
pub const MARGIN_BOTTOM: u32 = 6;
/// Label areas: tick labels plus the axis description, px.
pub const X_LABEL_AREA: u32 = 48;
pub const Y_LABEL_AREA: u32 = 82;
/// Width of the legend strip right of the charts, px.
pub const LEGEND_WIDTH: u32 = 230;

/// Text and axes.
pub const INK: RGBColor = RGBColor(20, 20, 20);
/// Okabe-Ito colours (readable with the common colour-vision deficiencies), one per series or
/// run in this order.
pub const PALETTE: [RGBColor; 7] = [
    RGBColor(0, 114, 178),   // blue
    RGBColor(213, 94, 0),    // vermillion
    RGBColor(0, 158, 115),   // bluish green
    RGBColor(204, 121, 167), // reddish purple
    RGBColor(230, 159, 0),   // orange
    RGBColor(86, 180, 233),  // sky blue
    RGBColor(120, 120, 120), // grey
];
/// Reference lines (single-phase values, the drag law's curve).
pub const REFERENCE: RGBColor = RGBColor(60, 60, 60);
/// Marks of events (bridging, seal losses).
pub const EVENT: RGBColor = RGBColor(200, 30, 30);
/// Fracture walls (the rock).
pub const WALL: RGBColor = RGBColor(150, 150, 150);
/// Immobile particles: a neutral grey, apart from every colour of the speed map (viridis'
/// slow end is a dark purple that black would pass for).
pub const IMMOBILE: RGBColor = RGBColor(110, 110, 110);

pub fn colour(k: usize) -> RGBColor {
    PALETTE[k % PALETTE.len()]
}

/// A tick label: a round number as a reader writes it ("600", "0.25", "2e-4"), never "600.0"
/// nor float noise ("0.30000000000000004").
pub fn tick_number(x: f64) -> String {
    if !x.is_finite() {
        return format!("{x}");
    }
    if x.abs() < 1e-12 {
        return "0".into();
    }
    if (1e-3..1e6).contains(&x.abs()) {
        let s = format!("{x:.6}");
        let s = s.trim_end_matches('0').trim_end_matches('.');
        return s.to_string();
    }
    // Mantissa in at most 3 digits: "2e-4", "1.5e6".
    let s = format!("{x:.2e}");
    let (m, e) = s.split_once('e').unwrap_or((&s, "0"));
    let m = if m.contains('.') {
        m.trim_end_matches('0').trim_end_matches('.')
    } else {
        m
    };
    format!("{m}e{e}")
}

/// A number in at most 3 significant digits, without trailing zeros.
pub fn short_number(x: f64) -> String {
    if x == 0.0 || !x.is_finite() {
        return format!("{x}");
    }
    let a = x.abs();
    if !(1e-3..1e5).contains(&a) {
        return format!("{x:.2e}");
    }
    let digits = (2 - a.log10().floor() as i32).max(0) as usize;
    let s = format!("{x:.digits$}");
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

pub fn err<E: std::fmt::Debug>(e: E) -> anyhow::Error {
    anyhow!("drawing a figure: {e:?}")
}

/// The height of the band [`titled`] gives `title`, px.
pub fn title_height(title: &str) -> u32 {
    let extra = title.lines().count().saturating_sub(1) as u32;
    40 + (CAPTION_SIZE as u32 + 6) * extra
}

/// A figure's page: white, with `title` centred in a 40 px band at the top. Returns the
/// area below the band.
pub fn titled<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
) -> Result<DrawingArea<DB, Shift>> {
    root.fill(&WHITE).map_err(err)?;
    // The first line is the title; each further line (a run's parameters) goes below it in
    // the caption size.
    let mut lines = title.lines();
    let first = lines.next().unwrap_or("");
    let rest: Vec<&str> = lines.collect();
    let line = CAPTION_SIZE as u32 + 6;
    let (head, body) = root.split_vertically(title_height(title));
    let centred = |size: f64| {
        font(size).pos(text_anchor::Pos::new(
            text_anchor::HPos::Center,
            text_anchor::VPos::Top,
        ))
    };
    head.draw(&Text::new(
        first.to_string(),
        (WIDTH as i32 / 2, 10),
        centred(TITLE_SIZE),
    ))
    .map_err(err)?;
    for (k, text) in rest.iter().enumerate() {
        let y = 10 + TITLE_SIZE as i32 + 8 + (k as u32 * line) as i32;
        head.draw(&Text::new(
            text.to_string(),
            (WIDTH as i32 / 2, y),
            centred(CAPTION_SIZE),
        ))
        .map_err(err)?;
    }
    Ok(body)
}

pub fn font(size: f64) -> TextStyle<'static> {
    (FONT, size).into_font().color(&INK)
}

/// A chart builder with the shared margins and label areas.
pub fn chart<'a, 'b, DB: DrawingBackend>(
    area: &'a DrawingArea<DB, Shift>,
) -> ChartBuilder<'a, 'b, DB> {
    let mut b = ChartBuilder::on(area);
    b.margin_top(MARGIN_TOP)
        .margin_right(MARGIN_RIGHT)
        .margin_left(MARGIN_LEFT)
        .margin_bottom(MARGIN_BOTTOM)
        .x_label_area_size(X_LABEL_AREA)
        .y_label_area_size(Y_LABEL_AREA);
    b
}

/// The axis mesh in the shared style: light grid, tick labels ([`tick_number`]) and axis
/// descriptions.
pub fn mesh<DB, X, Y>(
    chart: &mut ChartContext<'_, DB, Cartesian2d<X, Y>>,
    x_desc: &str,
    y_desc: &str,
) -> Result<()>
where
    DB: DrawingBackend,
    X: Ranged<ValueType = f64> + ValueFormatter<f64>,
    Y: Ranged<ValueType = f64> + ValueFormatter<f64>,
{
    mesh_with(chart, x_desc, y_desc, None)
}

/// A tick label writer.
pub type TickLabel<'a, T> = &'a dyn Fn(&T) -> String;

/// [`mesh`] with the x tick labels written by `x_label` (a log axis's values, categories).
pub fn mesh_with<DB, X, Y>(
    chart: &mut ChartContext<'_, DB, Cartesian2d<X, Y>>,
    x_desc: &str,
    y_desc: &str,
    x_label: Option<TickLabel<X::ValueType>>,
) -> Result<()>
where
    DB: DrawingBackend,
    X: Ranged<ValueType = f64> + ValueFormatter<f64>,
    Y: Ranged<ValueType = f64> + ValueFormatter<f64>,
{
    let mut m = chart.configure_mesh();
    let ticks = |v: &f64| tick_number(*v);
    m.x_label_formatter(x_label.unwrap_or(&ticks));
    m.y_label_formatter(&ticks);
    m.x_desc(x_desc)
        .y_desc(y_desc)
        .label_style(font(TICK_SIZE))
        .axis_desc_style(font(LABEL_SIZE))
        .axis_style(INK)
        .bold_line_style(INK.mix(0.12))
        .light_line_style(INK.mix(0.04))
        .x_labels(8)
        .y_labels(6)
        .draw()
        .map_err(err)
}

/// What a legend entry shows beside its label.
#[derive(Debug, Clone, Copy)]
pub enum Mark {
    Line(RGBColor, u32),
    Dashed(RGBColor),
    /// A faint line (the raw signal under its filtered mean).
    Faint(RGBColor),
    Dot(RGBColor),
    /// A hollow circle (one seed of a sweep point).
    Ring(RGBColor),
    Triangle(RGBColor),
    Cross(RGBColor),
    /// A vertical mark (an event).
    Event(RGBColor),
}

/// Line height and the characters per line of a legend `width` px wide (the text-box
/// estimate of [`text_outside_view_box`], 0.6 em a character).
fn legend_metrics(width: u32) -> (i32, usize) {
    let line_h = (NOTE_SIZE * 1.1) as i32;
    let max_chars = (((width as f64 - 44.0) / (0.6 * NOTE_SIZE / 1.24)) as usize).max(8);
    (line_h, max_chars)
}

/// The height in px a [`legend`] of `width` px needs for all of its entries.
pub fn legend_height(width: u32, title: Option<&str>, entries: &[(Mark, String)]) -> u32 {
    let (line_h, max_chars) = legend_metrics(width);
    let mut y = MARGIN_TOP as i32 + 6;
    if let Some(t) = title {
        y += wrap(t, max_chars + 4).len() as i32 * line_h + line_h / 3;
    }
    for (_, label) in entries {
        y += wrap(label, max_chars).len() as i32 * line_h + 6;
    }
    y as u32 + MARGIN_BOTTOM
}

/// A legend in its own area (beside the charts, never on the data): one entry per line, long
/// labels broken at spaces to the area's width. Entries that would run past the area's foot
/// are left out and counted in a last line ("+ 3 more not shown"): a legend never runs into
/// the next one. Callers that can grow the figure size it by [`legend_height`].
pub fn legend<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    title: Option<&str>,
    entries: &[(Mark, String)],
) -> Result<()> {
    let (w, h) = area.dim_in_pixel();
    let (line_h, max_chars) = legend_metrics(w);
    let foot = h as i32 - MARGIN_BOTTOM as i32;
    let mut y = MARGIN_TOP as i32 + 6;
    if let Some(t) = title {
        for l in wrap(t, max_chars + 4) {
            area.draw(&Text::new(l, (6, y), font(NOTE_SIZE)))
                .map_err(err)?;
            y += line_h;
        }
        y += line_h / 3;
    }
    for (k, (mark, label)) in entries.iter().enumerate() {
        let lines = wrap(label, max_chars);
        let needed = lines.len() as i32 * line_h + 6;
        // Room for this entry, and for the "more" line after it unless it is the last.
        let reserve = if k + 1 < entries.len() { line_h } else { 0 };
        if y + needed + reserve > foot {
            let more = entries.len() - k;
            area.draw(&Text::new(
                format!("+ {more} more not shown"),
                (6, y + 2),
                font(NOTE_SIZE),
            ))
            .map_err(err)?;
            break;
        }
        let cy = y + line_h / 2 - 1;
        let (x0, x1) = (6, 34);
        match *mark {
            Mark::Line(c, width) => area
                .draw(&PathElement::new(
                    vec![(x0, cy), (x1, cy)],
                    c.stroke_width(width),
                ))
                .map_err(err)?,
            Mark::Faint(c) => area
                .draw(&PathElement::new(vec![(x0, cy), (x1, cy)], c.mix(0.35)))
                .map_err(err)?,
            Mark::Dashed(c) => {
                for k in 0..3 {
                    let a = x0 + 11 * k;
                    area.draw(&PathElement::new(
                        vec![(a, cy), (a + 6, cy)],
                        c.stroke_width(2),
                    ))
                    .map_err(err)?;
                }
            }
            Mark::Dot(c) => area
                .draw(&Circle::new((20, cy), 5, c.filled()))
                .map_err(err)?,
            Mark::Ring(c) => area
                .draw(&Circle::new((20, cy), 4, c.stroke_width(1)))
                .map_err(err)?,
            Mark::Triangle(c) => area
                .draw(&TriangleMarker::new((20, cy), 6, c.stroke_width(2)))
                .map_err(err)?,
            Mark::Cross(c) => area
                .draw(&Cross::new((20, cy), 5, c.stroke_width(2)))
                .map_err(err)?,
            Mark::Event(c) => area
                .draw(&PathElement::new(
                    vec![(20, cy - 7), (20, cy + 7)],
                    c.stroke_width(2),
                ))
                .map_err(err)?,
        }
        for (i, l) in lines.iter().enumerate() {
            area.draw(&Text::new(
                l.clone(),
                (42, y + i as i32 * line_h + 2),
                font(NOTE_SIZE),
            ))
            .map_err(err)?;
        }
        y += needed;
    }
    Ok(())
}

/// Break a text at spaces into lines of at most `width` characters (longer words alone).
pub fn wrap(text: &str, width: usize) -> Vec<String> {
    let mut lines = Vec::new();
    let mut line = String::new();
    for word in text.split(' ') {
        if !line.is_empty() && line.chars().count() + 1 + word.chars().count() > width {
            lines.push(std::mem::take(&mut line));
        }
        if !line.is_empty() {
            line.push(' ');
        }
        line.push_str(word);
    }
    if !line.is_empty() || lines.is_empty() {
        lines.push(line);
    }
    lines
}

/// The speed colour map: viridis (perceptually uniform, readable in grey and with the common
/// colour-vision deficiencies), dark slow to yellow fast. `f` is the speed over the top of
/// the bar, clamped to [0, 1].
pub fn speed_colour(f: f64) -> RGBColor {
    // Viridis at nine evenly spaced stops (matplotlib's table).
    const STOPS: [(u8, u8, u8); 9] = [
        (68, 1, 84),
        (71, 44, 122),
        (59, 81, 139),
        (44, 113, 142),
        (33, 145, 140),
        (39, 173, 129),
        (92, 200, 99),
        (170, 220, 50),
        (253, 231, 37),
    ];
    let f = if f.is_finite() {
        f.clamp(0.0, 1.0)
    } else {
        1.0
    };
    let s = f * (STOPS.len() - 1) as f64;
    let i = (s.floor() as usize).min(STOPS.len() - 2);
    let w = s - i as f64;
    let (a, b) = (STOPS[i], STOPS[i + 1]);
    let mix = |p: u8, q: u8| (p as f64 + w * (q as f64 - p as f64)).round() as u8;
    RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

/// The smallest of 1, 2, 2.5, 5 times a power of ten at or above `x` (> 0): the top of a
/// colour bar.
pub fn nice_ceil(x: f64) -> f64 {
    if !(x.is_finite() && x > 0.0) {
        return 1.0;
    }
    let p = 10f64.powf(x.log10().floor());
    [1.0, 2.0, 2.5, 5.0, 10.0]
        .into_iter()
        .map(|m| m * p)
        .find(|&v| v >= x * (1.0 - 1e-12))
        .unwrap_or(10.0 * p)
}

/// A vertical colour bar of [`speed_colour`] in `area` from 0 to `top` m/s (labelled "≥ top"
/// where faster particles were clipped to it), the inlet velocity marked across it, and a
/// swatch for immobile particles under it.
pub fn speed_colour_bar<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    top: f64,
    inlet: f64,
    clipped: bool,
) -> Result<()> {
    let (_, h) = area.dim_in_pixel();
    let (x0, x1) = (12, 32);
    let top_px = MARGIN_TOP as i32 + 44;
    let bottom = (h as i32 - 60).clamp(top_px + 120, top_px + 400);
    for (i, l) in wrap("particle speed (m/s)", 14).into_iter().enumerate() {
        area.draw(&Text::new(
            l,
            (6, MARGIN_TOP as i32 + i as i32 * 17),
            font(NOTE_SIZE),
        ))
        .map_err(err)?;
    }
    let n = (bottom - top_px).max(1);
    for k in 0..n {
        let f = 1.0 - k as f64 / n as f64;
        area.draw(&Rectangle::new(
            [(x0, top_px + k), (x1, top_px + k + 1)],
            speed_colour(f).filled(),
        ))
        .map_err(err)?;
    }
    area.draw(&Rectangle::new(
        [(x0, top_px), (x1, bottom)],
        INK.stroke_width(1),
    ))
    .map_err(err)?;
    let y_of = |v: f64| bottom - ((v / top).clamp(0.0, 1.0) * n as f64).round() as i32;
    let left_centre = |size: f64| {
        font(size).pos(text_anchor::Pos::new(
            text_anchor::HPos::Left,
            text_anchor::VPos::Center,
        ))
    };
    let inlet_y = (inlet.is_finite() && inlet > 0.0).then(|| y_of(inlet));
    let top_label = if clipped {
        format!(">= {}", tick_number(top))
    } else {
        tick_number(top)
    };
    for (v, text) in [
        (top, top_label),
        (0.5 * top, tick_number(0.5 * top)),
        (0.0, "0".to_string()),
    ] {
        let y = y_of(v);
        area.draw(&PathElement::new(vec![(x1, y), (x1 + 5, y)], INK))
            .map_err(err)?;
        // A tick label gives way to the inlet's.
        if inlet_y.is_some_and(|iy| (iy - y).abs() < 16) {
            continue;
        }
        area.draw(&Text::new(text, (x1 + 8, y), left_centre(TICK_SIZE)))
            .map_err(err)?;
    }
    if let Some(y) = inlet_y {
        // A white-and-ink line across the bar: seen on its dark and light ends alike.
        area.draw(&PathElement::new(
            vec![(x0 - 4, y), (x1 + 5, y)],
            WHITE.stroke_width(3),
        ))
        .map_err(err)?;
        area.draw(&PathElement::new(
            vec![(x0 - 4, y), (x1 + 5, y)],
            INK.stroke_width(1),
        ))
        .map_err(err)?;
        area.draw(&Text::new(
            format!("{} inlet", tick_number(inlet)),
            (x1 + 8, y),
            left_centre(TICK_SIZE),
        ))
        .map_err(err)?;
    }
    let sy = bottom + 22;
    area.draw(&Circle::new((x0 + 10, sy), 6, IMMOBILE.filled()))
        .map_err(err)?;
    area.draw(&Text::new("immobile", (x1 + 8, sy), left_centre(TICK_SIZE)))
        .map_err(err)?;
    Ok(())
}

/// A chart on f64 x f64 axes (the type most figures use).
pub type Chart2d<'a, DB> = ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wrap_breaks_at_spaces() {
        assert_eq!(
            wrap("particles.friction = 0.2", 12),
            vec!["particles.friction", "= 0.2"]
        );
        assert_eq!(wrap("", 5), vec![""]);
    }

    #[test]
    fn speed_colours_are_viridis_and_clamped() {
        assert_eq!(speed_colour(0.0), RGBColor(68, 1, 84));
        assert_eq!(speed_colour(0.5), RGBColor(33, 145, 140));
        assert_eq!(speed_colour(1.0), RGBColor(253, 231, 37));
        assert_eq!(speed_colour(7.0), speed_colour(1.0));
        assert_eq!(speed_colour(f64::NAN), speed_colour(1.0));
    }

    #[test]
    fn tick_numbers_and_bar_tops_read_as_written() {
        for (x, want) in [
            (600.0, "600"),
            (0.25, "0.25"),
            (0.1 + 0.2, "0.3"),
            (-40.0, "-40"),
            (1e-17, "0"),
            (2e-4, "2e-4"),
            (1.5e6, "1.5e6"),
            (12000.0, "12000"),
        ] {
            assert_eq!(tick_number(x), want, "{x}");
        }
        for (x, want) in [
            (2.4, 2.5),
            (0.7, 1.0),
            (1.0, 1.0),
            (3.1, 5.0),
            (0.013, 0.02),
        ] {
            assert!((nice_ceil(x) - want).abs() < 1e-12, "{x}: {}", nice_ceil(x));
        }
    }
}
