//! `fracseal compare RUN_A RUN_B [RUN...]`: sealing metrics side by side, differences over time
//! against the first run, the spread over all runs, and an overlay figure. Runs are labelled by
//! what differs between their resolved cases (`particles.friction = 0.2`).

use anyhow::{bail, ensure, Result};
use comfy_table::{presets, CellAlignment, Table};
use fracseal::analysis::compare::{
    difference, label_by_differences, load_run, metric_table, spread, RunData, SERIES,
};
use fracseal::analysis::plots;
use serde_json::json;
use std::path::{Path, PathBuf};

fn table(header: Vec<String>) -> Table {
    let mut t = Table::new();
    t.load_style(presets::ASCII_MARKDOWN).set_header(header);
    t
}

/// Right-align the columns from `first` on (names left, numbers right).
fn align_numbers(t: &mut Table, first: usize) {
    let n = t.column_count();
    for c in first..n {
        if let Some(col) = t.column_mut(c) {
            col.set_cell_alignment(CellAlignment::Right);
        }
    }
}

/// What a comparison may include.
pub struct Honesty {
    /// Compare runs that are not complete (running, partial).
    pub allow_partial: bool,
    /// Case keys the runs may differ in (the study's parameter, `injection.seed`...).
    pub vary: Vec<String>,
    /// Compare runs of any cases.
    pub any_case: bool,
    /// Replace a figure file fracseal did not write.
    pub overwrite: bool,
}

/// The first line of every figure `compare` writes: it may replace its own figures only.
const FIGURE_MARK: &str = "<!-- written by fracseal compare -->";

/// Refuse what would make the comparison lie: runs that are not complete, runs of different
/// cases beyond the keys the user named, a figure path that holds someone else's file.
fn check_honest(runs: &[RunData], differing: &[String], figure: &Path, h: &Honesty) -> Result<()> {
    let unfinished: Vec<String> = runs
        .iter()
        .filter(|r| r.summary["status"] != "complete")
        .map(|r| {
            let status = match r.summary["status"].as_str() {
                Some(s) => format!("is {s}"),
                None if r.summary.is_null() => "has no summary.json (its status is unknown)".into(),
                None => "has no status in its summary.json".into(),
            };
            let reason = r.summary["reason"]
                .as_str()
                .map(|s| format!(": {s}"))
                .unwrap_or_default();
            format!("{} {status}{reason}", r.dir.display())
        })
        .collect();
    if !unfinished.is_empty() && !h.allow_partial {
        bail!(
            "{}; compare only complete runs, or pass --allow-partial to compare them as they are",
            unfinished.join("; ")
        );
    }
    let unexpected: Vec<&String> = differing
        .iter()
        .filter(|k| !k.starts_with("backends.") && !h.vary.iter().any(|v| v == *k))
        .collect();
    if !unexpected.is_empty() && !h.any_case {
        bail!(
            "the runs are of different cases: they differ in {}; name each key that differs on purpose with --vary KEY (or pass --any-case)",
            unexpected.iter().map(|k| format!("`{k}`")).collect::<Vec<_>>().join(", ")
        );
    }
    ensure!(
        figure.extension().is_some_and(|e| e == "svg"),
        "--figure {}: the overlay figure is SVG; give a path ending in .svg",
        figure.display()
    );
    ensure!(
        !figure.is_dir(),
        "--figure {} is a folder; give a file path such as {}",
        figure.display(),
        figure.join("compare.svg").display()
    );
    // Never one of an input run's own files (its flow.svg), whatever --overwrite says.
    if let Some(parent) = figure.parent().and_then(|p| {
        let p = if p.as_os_str().is_empty() {
            Path::new(".")
        } else {
            p
        };
        p.canonicalize().ok()
    }) {
        for r in runs {
            let name = figure.file_name().map(|n| n.to_string_lossy().into_owned());
            if r.dir.canonicalize().is_ok_and(|d| d == parent)
                && name.is_some_and(|n| fracseal::run::results::written_by_a_run(&n))
            {
                bail!(
                    "--figure {} is a file of the run {} it compares; choose another --figure",
                    figure.display(),
                    r.dir.display()
                );
            }
        }
    }
    // Not into a folder a live run or sweep is writing (its lock: docs/outputs.md, "One writer per
    // folder").
    let parent = figure
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    if let Some(holder) = fracseal::io::lock::live_holder(parent) {
        bail!(
            "--figure {}: its folder is being written by {}; choose another --figure",
            figure.display(),
            holder.describe()
        );
    }
    if figure.exists() && !h.overwrite {
        // Ours: the mark first and a whole SVG after it (not a file that merely begins so).
        let ours = std::fs::read_to_string(figure)
            .is_ok_and(|t| t.starts_with(FIGURE_MARK) && t.trim_end().ends_with("</svg>"));
        if !ours {
            bail!(
                "{} exists and is not a figure of fracseal compare; choose another --figure or pass --overwrite",
                figure.display()
            );
        }
    }
    Ok(())
}

pub fn run(dirs: &[PathBuf], figure: &Path, json_out: bool, honesty: &Honesty) -> Result<()> {
    if dirs.len() < 2 {
        bail!("compare needs at least two results folders");
    }
    for (i, d) in dirs.iter().enumerate() {
        let same = |e: &PathBuf| match (e.canonicalize(), d.canonicalize()) {
            (Ok(a), Ok(b)) => a == b,
            _ => e == d,
        };
        if let Some(e) = dirs[..i].iter().find(|e| same(e)) {
            bail!(
                "{} and {} are the same results folder: a run compared with itself agrees by construction; give different runs",
                e.display(),
                d.display()
            );
        }
    }
    for key in &honesty.vary {
        ensure!(
            fracseal::case::keys::case_key(key).is_some(),
            "--vary {key}: no such case key (`fracseal explain` lists them)"
        );
    }
    let mut runs: Vec<RunData> = dirs.iter().map(|d| load_run(d)).collect::<Result<_>>()?;
    // A run without rows would compare as "max abs diff 0, rms NaN": agreement by absence.
    if let Some(r) = runs.iter().find(|r| r.rows.is_empty()) {
        bail!(
            "{} has no rows in its timeseries.csv: there is nothing to compare (did it start?)",
            r.dir.display()
        );
    }
    let differing = label_by_differences(&mut runs);
    for key in &honesty.vary {
        if !differing.contains(key) {
            eprintln!("note: --vary {key}: the runs do not differ in it");
        }
    }
    check_honest(&runs, &differing, figure, honesty)?;
    let base = &runs[0];
    let diffs: Vec<_> = runs[1..]
        .iter()
        .map(|r| {
            let per: Vec<_> = SERIES
                .iter()
                .map(|(name, f)| (*name, difference(&base.rows, &r.rows, *f)))
                .collect();
            (r, per)
        })
        .collect();
    let spreads = spread(&runs);
    let legend_title = if differing.is_empty() {
        "the same case in every run".to_string()
    } else {
        format!("runs differ in: {}", differing.join(", "))
    };
    let title = match base.settings.get("title") {
        Some(t) if runs.iter().all(|r| r.settings.get("title") == Some(t)) => {
            format!("compare: {}", t.trim_matches('"'))
        }
        _ => format!("compare: {} runs", runs.len()),
    };
    let svg = plots::overlay(&runs, &title, &legend_title)?;
    fracseal::io::write_atomic(figure, format!("{FIGURE_MARK}\n{svg}").as_bytes())?;
    if json_out {
        let out = json!({
            "runs": runs.iter().map(|r| json!({"dir": r.dir, "label": r.label, "status": r.summary["status"], "wall_time_s": r.summary["wall_time_s"], "metrics": r.metrics})).collect::<Vec<_>>(),
            "differing_settings": differing,
            "differences_against_first": diffs.iter().map(|(r, per)| json!({"run": r.dir, "series": per.iter().map(|(n, d)| json!({"series": n, "max_abs": d.max_abs, "rms": d.rms, "max_relative": d.max_relative})).collect::<Vec<_>>()})).collect::<Vec<_>>(),
            "spread": spreads,
            "figure": figure,
        });
        return super::print_json(&out);
    }

    let mut runs_table = table(vec![
        "run".into(),
        "label".into(),
        "status".into(),
        "folder".into(),
    ]);
    for (i, r) in runs.iter().enumerate() {
        runs_table.add_row(vec![
            format!("run {}", i + 1),
            r.label.clone(),
            r.summary["status"]
                .as_str()
                .unwrap_or("unknown")
                .to_string(),
            r.dir.display().to_string(),
        ]);
    }
    outln!("{runs_table}\n");

    let mut header = vec!["metric".to_string()];
    header.extend((1..=runs.len()).map(|i| format!("run {i}")));
    let mut metrics = table(header);
    let tables: Vec<_> = runs.iter().map(|r| metric_table(&r.metrics)).collect();
    for k in 0..tables[0].len() {
        let mut row = vec![tables[0][k].0.to_string()];
        row.extend(tables.iter().map(|t| t[k].1.to_string()));
        metrics.add_row(row);
    }
    let mut wall = vec!["wall_time_s".to_string()];
    wall.extend(runs.iter().map(|r| {
        r.summary["wall_time_s"]
            .as_f64()
            .map(|v| format!("{v:.1}"))
            .unwrap_or("-".into())
    }));
    metrics.add_row(wall);
    align_numbers(&mut metrics, 1);
    outln!("{metrics}\n");

    outln!("differences over time against run 1 (B interpolated on A's times)\n");
    let mut d_table = table(
        ["run", "series", "max abs diff", "rms", "max rel"]
            .map(String::from)
            .to_vec(),
    );
    for (i, (_, per)) in diffs.iter().enumerate() {
        for (name, d) in per {
            d_table.add_row(vec![
                format!("run {}", i + 2),
                name.to_string(),
                format!("{:.5e}", d.max_abs),
                format!("{:.5e}", d.rms),
                format!("{:.2} %", 100.0 * d.max_relative),
            ]);
        }
    }
    align_numbers(&mut d_table, 2);
    outln!("{d_table}");

    if runs.len() > 2 {
        outln!(
            "\nspread over {} runs (mean, sample standard deviation; sealed: the fraction sealed)\n",
            runs.len()
        );
        let mut s_table = table(["metric", "mean", "std", "n"].map(String::from).to_vec());
        for s in &spreads {
            s_table.add_row(vec![
                s.metric.to_string(),
                format!("{:.5e}", s.mean),
                format!("{:.5e}", s.std),
                s.n.to_string(),
            ]);
        }
        align_numbers(&mut s_table, 1);
        outln!("{s_table}");
    }
    outln!("\nfigure: {}", figure.display());
    Ok(())
}
