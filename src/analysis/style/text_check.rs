//! The check that every text element of a figure lies inside its view box and none overlaps
//! another (by the estimated box of each text), which the figure tests run on every kind of
//! figure.

/// Text elements of an SVG (as plotters writes them) whose estimated box is not inside the
/// view box, described one per entry (empty: all inside).
///
/// The box of a text is estimated from its font size `s` (the SVG `font-size`) and its
/// character count `n` (an entity such as `&amp;` counts once): `0.6 n s` wide and `s` tall,
/// from `0.8 s` above the baseline to `0.2 s` below. A sans-serif font's characters average
/// about 0.5-0.55 em (digits 0.56, capitals up to 0.72 em), so 0.6 em over-estimates a label
/// of mixed characters a little; plotters' own layout estimate is 0.565 em. The baseline
/// follows the anchor plotters writes in `dy` (`0.76em` top, `0.5ex` centre, `-0.5ex` bottom,
/// taking 1 ex = 0.5 em), `text-anchor` places the box horizontally, and a `rotate(a, x, y)`
/// transform turns the box's corners about (x, y).
pub fn text_outside_view_box(svg: &str) -> Vec<String> {
    let (view_box, boxes, mut out) = text_boxes(svg);
    let Some((vx0, vy0, vx1, vy1)) = view_box else {
        return out;
    };
    let eps = 0.5;
    for t in boxes {
        let inside =
            t.x0 >= vx0 - eps && t.x1 <= vx1 + eps && t.y0 >= vy0 - eps && t.y1 <= vy1 + eps;
        if !inside {
            out.push(format!(
                "{:?}: box x {:.0}..{:.0}, y {:.0}..{:.0} outside the view box {vx0}..{vx1} x {vy0}..{vy1}",
                t.text, t.x0, t.x1, t.y0, t.y1
            ));
        }
    }
    out
}

/// Pairs of text elements whose estimated boxes (as [`text_outside_view_box`] estimates them)
/// overlap by more than a pixel each way, one per entry (empty: none overlap). Also the
/// problems reading the SVG.
pub fn overlapping_texts(svg: &str) -> Vec<String> {
    let (_, boxes, mut out) = text_boxes(svg);
    let overlap = |a: &TextBox, b: &TextBox| {
        a.x0.max(b.x0) + 1.0 < a.x1.min(b.x1) && a.y0.max(b.y0) + 1.0 < a.y1.min(b.y1)
    };
    for (i, a) in boxes.iter().enumerate() {
        for b in &boxes[i + 1..] {
            if overlap(a, b) {
                out.push(format!(
                    "{:?} at x {:.0}..{:.0}, y {:.0}..{:.0} overlaps {:?} at x {:.0}..{:.0}, y {:.0}..{:.0}",
                    a.text, a.x0, a.x1, a.y0, a.y1, b.text, b.x0, b.x1, b.y0, b.y1
                ));
            }
        }
    }
    out
}

/// An SVG's view box: x0, y0, x1, y1.
type ViewBox = (f64, f64, f64, f64);

/// The estimated box of one text element of an SVG, px.
#[derive(Debug, Clone)]
pub struct TextBox {
    pub text: String,
    pub x0: f64,
    pub y0: f64,
    pub x1: f64,
    pub y1: f64,
}

/// The view box (x0, y0, x1, y1) of an SVG as plotters writes it, the estimated box of each
/// of its text elements (the estimate of [`text_outside_view_box`]), and what could not be
/// read.
fn text_boxes(svg: &str) -> (Option<ViewBox>, Vec<TextBox>, Vec<String>) {
    let attr = |tag: &str, name: &str| -> Option<String> {
        let key = format!(" {name}=\"");
        let i = tag.find(&key)? + key.len();
        let j = tag[i..].find('"')? + i;
        Some(tag[i..j].to_string())
    };
    let mut out = Vec::new();
    let mut boxes = Vec::new();
    let Some(start) = svg.find("<svg") else {
        return (None, boxes, vec!["no <svg> element".into()]);
    };
    let head = &svg[start..start + svg[start..].find('>').unwrap_or(0)];
    let vb: Vec<f64> = attr(head, "viewBox")
        .unwrap_or_default()
        .split_whitespace()
        .filter_map(|v| v.parse().ok())
        .collect();
    if vb.len() != 4 {
        return (None, boxes, vec![format!("no viewBox in {head}")]);
    }
    let view_box = (vb[0], vb[1], vb[0] + vb[2], vb[1] + vb[3]);
    let mut rest = &svg[start..];
    while let Some(i) = rest.find("<text") {
        rest = &rest[i..];
        let Some(close) = rest.find('>') else { break };
        let tag = &rest[..close];
        let Some(end) = rest.find("</text>") else {
            out.push("a <text> without its end".into());
            break;
        };
        let content = rest[close + 1..end].trim();
        rest = &rest[end..];
        let n = count_chars(content) as f64;
        let num = |name: &str| attr(tag, name).and_then(|v| v.parse::<f64>().ok());
        let (Some(x), Some(y), Some(s)) = (num("x"), num("y"), num("font-size")) else {
            out.push(format!("text without x, y or font-size: {tag}"));
            continue;
        };
        let baseline = y + match attr(tag, "dy").as_deref() {
            Some("0.76em") => 0.76 * s,
            Some("0.5ex") => 0.25 * s,
            Some("-0.5ex") => -0.25 * s,
            Some(other) => other
                .strip_suffix("em")
                .and_then(|v| v.parse::<f64>().ok())
                .map(|v| v * s)
                .unwrap_or(0.0),
            None => 0.0,
        };
        let w = 0.6 * n * s;
        let left = match attr(tag, "text-anchor").as_deref() {
            Some("middle") => x - w / 2.0,
            Some("end") => x - w,
            _ => x,
        };
        let mut corners = [
            (left, baseline - 0.8 * s),
            (left + w, baseline - 0.8 * s),
            (left, baseline + 0.2 * s),
            (left + w, baseline + 0.2 * s),
        ];
        if let Some(t) = attr(tag, "transform") {
            let args: Vec<f64> = t
                .trim_start_matches("rotate(")
                .trim_end_matches(')')
                .split(',')
                .filter_map(|v| v.trim().parse().ok())
                .collect();
            if let [a, cx, cy] = args[..] {
                let (sin, cos) = a.to_radians().sin_cos();
                for c in corners.iter_mut() {
                    let (dx, dy) = (c.0 - cx, c.1 - cy);
                    *c = (cx + dx * cos - dy * sin, cy + dx * sin + dy * cos);
                }
            } else {
                out.push(format!("unknown transform {t}"));
            }
        }
        let (xs, ys): (Vec<f64>, Vec<f64>) = corners.iter().copied().unzip();
        let lo = |v: &[f64]| v.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = |v: &[f64]| v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        boxes.push(TextBox {
            text: content.to_string(),
            x0: lo(&xs),
            y0: lo(&ys),
            x1: hi(&xs),
            y1: hi(&ys),
        });
    }
    (Some(view_box), boxes, out)
}

/// Characters of SVG text content, an entity (`&amp;`, `&#955;`) counting once.
fn count_chars(s: &str) -> usize {
    let mut n = 0;
    let mut chars = s.chars();
    while let Some(c) = chars.next() {
        if c == '&' {
            for d in chars.by_ref() {
                if d == ';' {
                    break;
                }
            }
        }
        n += 1;
    }
    n
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn text_box_estimate_catches_a_clipped_label() {
        let svg = r##"<svg width="200" height="100" viewBox="0 0 200 100" xmlns="http://www.w3.org/2000/svg">
<text x="100" y="50" dy="0.5ex" text-anchor="middle" font-family="sans-serif" font-size="10" opacity="1" fill="#000000">
ten chars!
</text>
<text x="195" y="50" dy="0.5ex" text-anchor="middle" font-family="sans-serif" font-size="10" opacity="1" fill="#000000">
10.0
</text>
<text x="5" y="50" dy="0.76em" text-anchor="middle" font-family="sans-serif" font-size="10" opacity="1" fill="#000000" transform="rotate(270, 5, 50)">
a &amp; b
</text>
</svg>"##;
        let bad = text_outside_view_box(svg);
        // "10.0" centred at x = 195: 4 chars of 6 px, 183..207 > 200. The rotated label's box
        // (5 chars, 30 px along y, 7.6 px to the right of x = 5 after rotation) fits.
        assert_eq!(bad.len(), 1, "{bad:?}");
        assert!(bad[0].contains("10.0"), "{bad:?}");
        assert_eq!(count_chars("a &amp; b"), 5);
    }
}
