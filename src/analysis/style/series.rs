//! Series groups in a figure's SVG: the elements drawn for one series (a run, a sweep point)
//! wrapped in one `<g class="series">`, which plotters cannot write itself.

use super::{err, font, NOTE_SIZE};
use anyhow::Result;
use plotters::coord::Shift;
use plotters::prelude::*;

/// Groups of a figure's elements, one per series (a run, a sweep point): each group is an SVG
/// `<g class="series" data-series="LABEL">` around what was drawn between [`SeriesTags::begin`]
/// and [`SeriesTags::end`] (plotters writes a flat list of elements and has no groups). A
/// series may have several groups (one per panel). The report's browser test counts them.
///
/// The begin and end marks are drawn as text elements holding a token, which
/// [`SeriesTags::apply`] replaces; nothing of them is left in the figure.
#[derive(Debug, Clone, Default)]
pub struct SeriesTags {
    labels: Vec<String>,
}

const SERIES_BEGIN: &str = "fracseal-series-begin-";
const SERIES_END: &str = "fracseal-series-end";

impl SeriesTags {
    /// Start a group of the series `label` (in drawing order).
    pub fn begin<DB: DrawingBackend>(
        &mut self,
        area: &DrawingArea<DB, Shift>,
        label: &str,
    ) -> Result<()> {
        let token = format!("{SERIES_BEGIN}{}", self.labels.len());
        self.labels.push(label.to_string());
        area.draw(&Text::new(token, (0, 0), font(NOTE_SIZE)))
            .map_err(err)
    }

    /// End the group begun last.
    pub fn end<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> Result<()> {
        area.draw(&Text::new(SERIES_END, (0, 0), font(NOTE_SIZE)))
            .map_err(err)
    }

    /// The SVG with each mark's text element replaced by the group's start or end tag.
    pub fn apply(&self, svg: &str) -> String {
        let mut out = String::with_capacity(svg.len() + 64 * self.labels.len());
        let mut rest = svg;
        while let Some(i) = rest.find("<text") {
            let Some(len) = rest[i..].find("</text>") else {
                break;
            };
            let end = i + len + "</text>".len();
            let content = rest[i..end]
                .split_once('>')
                .map_or("", |(_, c)| c.trim_end_matches("</text>").trim());
            let replacement = if content == SERIES_END {
                Some("</g>".to_string())
            } else {
                content
                    .strip_prefix(SERIES_BEGIN)
                    .and_then(|k| k.parse::<usize>().ok())
                    .and_then(|k| self.labels.get(k))
                    .map(|l| format!("<g class=\"series\" data-series=\"{}\">", xml_escape(l)))
            };
            match replacement {
                Some(tag) => {
                    out.push_str(&rest[..i]);
                    out.push_str(&tag);
                }
                None => out.push_str(&rest[..end]),
            }
            rest = &rest[end..];
        }
        out.push_str(rest);
        out
    }
}

/// Text for XML content or a quoted attribute.
pub fn xml_escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&#39;"),
            c => out.push(c),
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::style::INK;

    #[test]
    fn series_tags_become_groups_and_leave_no_text() {
        let mut svg = String::new();
        let mut tags = SeriesTags::default();
        {
            let root = SVGBackend::with_string(&mut svg, (100, 50)).into_drawing_area();
            tags.begin(&root, "f = 0.4 <a & b>").unwrap();
            root.draw(&Circle::new((10, 10), 3, INK.filled())).unwrap();
            tags.end(&root).unwrap();
            root.draw(&Text::new("kept", (5, 5), font(10.0))).unwrap();
            root.present().unwrap();
        }
        let svg = tags.apply(&svg);
        assert!(
            svg.contains("<g class=\"series\" data-series=\"f = 0.4 &lt;a &amp; b&gt;\">"),
            "{svg}"
        );
        assert_eq!(svg.matches("</g>").count(), 1);
        assert!(!svg.contains("fracseal-series"), "{svg}");
        assert!(svg.contains("kept"));
        let g = svg.find("<g class").unwrap();
        assert!(svg[g..].find("<circle").unwrap() < svg[g..].find("</g>").unwrap());
    }
}
