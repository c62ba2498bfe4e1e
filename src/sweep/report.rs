//! `DIR/report.html`: one self-contained page of a sweep folder (inline SVG, inline CSS, no
//! scripts and no other file), rendered from templates/report/report.html.j2 with minijinja
//! (HTML auto-escaping: every text is escaped, the figures' SVG alone is inserted as is).
//!
//! [`write_outputs`] writes everything a sweep folder's runs make: the tables of
//! [`super::collect`], the figures of [`super::figures`] and the report. `fracseal sweep`
//! calls it at the end, `fracseal sweep collect` on a folder whose runs were made elsewhere;
//! the two give the same files but for the report's wall time of the sweep call.

use super::collect::{Collected, RegimeRow};
use super::figures::{write_figures, Figure};
use super::stats::{self, Call};
use super::tables::write_tables;
use crate::io::write_atomic;
use anyhow::{Context, Result};
use minijinja::{context, Environment};
use serde::Serialize;
use std::path::Path;

const TEMPLATE: &str = include_str!("../../templates/report/report.html.j2");

/// The report's file name in a sweep folder.
pub const REPORT: &str = "report.html";

/// Write sweep.csv, points.csv, regime.csv, figures/ and report.html into the sweep folder
/// `dir`. `sweep_call_s`: the wall time of the `fracseal sweep` call that ran the runs (None
/// for `sweep collect`, which does not know it).
pub fn write_outputs(dir: &Path, sweep_call_s: Option<f64>) -> Result<(Collected, Vec<Figure>)> {
    let c = write_tables(dir)?;
    let figures = write_figures(dir, &c)?;
    let html = render(dir, &c, &figures, sweep_call_s)?;
    write_atomic(&dir.join(REPORT), html.as_bytes())?;
    Ok((c, figures))
}

#[derive(Serialize)]
struct PointCtx {
    name: String,
    label: String,
    runs: usize,
    complete: usize,
    sealed: usize,
    probability: String,
    interval: String,
    verdict: &'static str,
    verdict_class: &'static str,
    /// Runs too short to have bridged ([`Collected::early_end_warning`]).
    warning: String,
}

#[derive(Serialize)]
struct RegimeCtx {
    point: String,
    family: String,
    value: String,
    regime: String,
    called: String,
    counts: String,
    bridge: String,
    depth_mm: String,
    paper: String,
    section: String,
    as_paper: String,
    agrees: String,
    note: String,
    wedge: String,
}

#[derive(Serialize)]
struct FigureCtx {
    title: String,
    headline: bool,
    kind: &'static str,
    file: String,
    series: Vec<String>,
    note: String,
    missing: Option<String>,
    svg: String,
}

#[derive(Serialize)]
struct FamilyCtx {
    /// The `[vary]` label.
    #[serde(skip)]
    key: String,
    name: String,
    figures: Vec<FigureCtx>,
    more: Vec<FigureCtx>,
}

#[derive(Serialize)]
struct IncompleteCtx {
    name: String,
    point: String,
    status: String,
    reason: String,
}

fn regime_ctx(r: RegimeRow) -> RegimeCtx {
    RegimeCtx {
        called: if r.complete == 0 {
            String::new()
        } else if r.regime_called {
            "called".into()
        } else {
            "indicative".into()
        },
        counts: format!("{} / {} / {}", r.counts[0], r.counts[1], r.counts[2]),
        depth_mm: r
            .seal_depth_m
            .map(|d| format!("{:.3}", d * 1e3))
            .unwrap_or_default(),
        as_paper: r
            .as_paper
            .map(|(k, n, (lo, hi))| format!("{k}/{n} [{lo:.2}, {hi:.2}]"))
            .unwrap_or_default(),
        point: r.point,
        family: r.family,
        value: r.value,
        regime: r.regime,
        bridge: r.bridge_type,
        paper: r.paper,
        section: r.paper_section,
        agrees: r.agrees,
        note: r.note,
        wedge: r.wedge,
    }
}

/// The figure's SVG for inlining: from its `<svg` on (an XML declaration has no place in HTML).
fn inline_svg(dir: &Path, file: &str) -> Result<String> {
    let path = dir.join(file);
    let text =
        std::fs::read_to_string(&path).with_context(|| format!("reading {}", path.display()))?;
    let start = text
        .find("<svg")
        .with_context(|| format!("{} holds no <svg> element", path.display()))?;
    Ok(text[start..].to_string())
}

fn seconds(s: f64) -> String {
    if s < 120.0 {
        format!("{s:.0} s")
    } else if s < 7200.0 {
        format!("{:.1} min", s / 60.0)
    } else {
        format!("{:.2} h", s / 3600.0)
    }
}

/// The report's HTML.
pub fn render(
    dir: &Path,
    c: &Collected,
    figures: &[Figure],
    sweep_call_s: Option<f64>,
) -> Result<String> {
    let m = &c.manifest;
    let points: Vec<PointCtx> = (0..m.points.len())
        .map(|i| {
            let (k, n, (lo, hi)) = c.sealing(i);
            let (verdict, class) = match stats::call(k, n) {
                Call::Yes => ("seals", "yes"),
                Call::No => ("does not seal", "no"),
                Call::Indicative => ("indicative", "indicative"),
                Call::Unknown => ("no complete run", ""),
            };
            PointCtx {
                name: m.points[i].name.clone(),
                label: c.point_label(i),
                runs: m.points[i].runs.len(),
                complete: n,
                sealed: k,
                probability: if n > 0 {
                    format!("{:.2}", k as f64 / n as f64)
                } else {
                    String::new()
                },
                interval: if n > 0 {
                    format!("[{lo:.3}, {hi:.3}]")
                } else {
                    String::new()
                },
                verdict,
                verdict_class: class,
                warning: c.early_end_warning(i),
            }
        })
        .collect();
    let incomplete: Vec<IncompleteCtx> = c
        .runs
        .iter()
        .filter(|r| !r.complete())
        .map(|r| IncompleteCtx {
            name: r.name.clone(),
            point: m.points[r.point].name.clone(),
            status: r.status.clone(),
            reason: r.reason.clone().unwrap_or_default(),
        })
        .collect();
    let mut wedges: Vec<(String, bool)> = m
        .points
        .iter()
        .map(|p| (p.wedge.clone(), p.paper_wedge))
        .collect();
    wedges.sort();
    wedges.dedup();
    let wedge_statement = match &wedges[..] {
        [] => "The sweep has no points.".to_string(),
        [(w, true)] => format!(
            "The verdicts are for the paper's fracture (its Table 3): {w}."
        ),
        [(w, false)] => format!(
            "The verdicts are for the wedge {w}, not the paper's fracture: a quick wedge is steeper than the paper's, so where it agrees or disagrees with the paper that holds for this wedge only; the paper-scale verdicts need the paper's fracture."
        ),
        _ => "The points are on different fractures: each row's verdict is for the wedge in its last column (the paper's fracture only where it says so).".to_string(),
    };
    let wedge_lines: Vec<String> = wedges
        .iter()
        .map(|(w, paper)| {
            if *paper {
                format!("{w} (the paper's)")
            } else {
                format!("{w} (not the paper's)")
            }
        })
        .collect();
    let complete: Vec<f64> = c
        .runs
        .iter()
        .filter(|r| r.complete())
        .filter_map(|r| r.summary.get("wall_time_s").and_then(|v| v.as_f64()))
        .collect();
    // The runs' own wall times are the sweep's cost; the call's time counts only what this
    // call ran (0 s where every run was complete before it).
    let runs_time = if complete.is_empty() {
        "no complete run records its wall time".to_string()
    } else {
        format!(
            "{} in all over {} complete runs, the longest {}",
            seconds(complete.iter().sum()),
            complete.len(),
            seconds(complete.iter().copied().fold(0.0, f64::max)),
        )
    };
    let wall_time = match sweep_call_s {
        Some(s) => format!(
            "this call of fracseal sweep: {} (runs complete before it are not counted)",
            seconds(s)
        ),
        None => "written by fracseal sweep collect, from runs made elsewhere".into(),
    };
    let mut families: Vec<FamilyCtx> = Vec::new();
    let mut figures: Vec<&Figure> = figures.iter().collect();
    // Stable: the metrics' own order among equals (the rest after the headline).
    figures.sort_by_key(|f| f.order);
    for f in figures {
        let ctx = FigureCtx {
            title: f.title.clone(),
            headline: f.headline,
            kind: f.kind,
            file: f.file.clone(),
            series: f.series.clone(),
            note: f.note.clone(),
            missing: f.missing.clone(),
            svg: if f.missing.is_none() {
                inline_svg(dir, &f.file)?
            } else {
                String::new()
            },
        };
        let at = match families.iter().position(|x| x.key == f.family) {
            Some(at) => at,
            None => {
                families.push(FamilyCtx {
                    key: f.family.clone(),
                    name: f.family_title.clone(),
                    figures: vec![],
                    more: vec![],
                });
                families.len() - 1
            }
        };
        if ctx.headline {
            families[at].figures.push(ctx);
        } else {
            families[at].more.push(ctx);
        }
    }
    let regimes: Vec<RegimeCtx> = c.regimes().into_iter().map(regime_ctx).collect();
    let mut env = Environment::new();
    env.set_undefined_behavior(minijinja::UndefinedBehavior::Strict);
    env.add_template("report.html.j2", TEMPLATE)
        .context("the report template")?;
    let title = if m.title.is_empty() {
        m.sweep_file.clone()
    } else {
        m.title.clone()
    };
    env.get_template("report.html.j2")
        .and_then(|t| {
            t.render(context! {
                title,
                sweep_file => m.sweep_file,
                base => m.base,
                mode => m.mode,
                version => m.fracseal_version,
                runs_total => c.runs.len(),
                runs_complete => c.runs.iter().filter(|r| r.complete()).count(),
                wall_time,
                runs_time,
                wedges => wedge_lines,
                wedge_statement,
                several_wedges => wedges.len() > 1,
                incomplete,
                points,
                regimes,
                families,
            })
        })
        .context("rendering the report")
}
