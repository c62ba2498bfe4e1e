//! The paper-style overlay of a family (its Figs. 7, 10, 13, 16, 17): pressure difference,
//! outlet flow and cumulative loss against injected volume, one curve per point, each
//! point's first complete seed.

use super::{Collected, Figure};
use crate::analysis::compare::load_run;
use crate::analysis::plots;
use anyhow::Result;
use std::path::Path;

/// The overlay of one family (its `[vary]` label and its name): the first complete seed of
/// each point.
pub(super) fn overlay_figure(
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
