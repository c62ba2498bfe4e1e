//! `fracseal compare RUN_A RUN_B [RUN...]`: sealing metrics side by side, differences over time
//! against the first run, the spread over all runs, and an overlay figure.

use anyhow::{bail, Result};
use fracseal::analysis::compare::{difference, load_run, metric_values, spread, RunData, SERIES};
use fracseal::analysis::plots;
use serde_json::json;
use std::path::{Path, PathBuf};

pub fn run(dirs: &[PathBuf], figure: &Path, json_out: bool) -> Result<()> {
    if dirs.len() < 2 {
        bail!("compare needs at least two results folders");
    }
    let runs: Vec<RunData> = dirs.iter().map(|d| load_run(d)).collect::<Result<_>>()?;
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
    plots::overlay(figure, &runs, "compare", "runs")?;
    if json_out {
        let out = json!({
            "runs": runs.iter().map(|r| json!({"dir": r.dir, "label": r.label, "status": r.summary["status"], "wall_time_s": r.summary["wall_time_s"], "metrics": r.metrics})).collect::<Vec<_>>(),
            "differences_against_first": diffs.iter().map(|(r, per)| json!({"run": r.dir, "series": per.iter().map(|(n, d)| json!({"series": n, "max_abs": d.max_abs, "rms": d.rms, "max_relative": d.max_relative})).collect::<Vec<_>>()})).collect::<Vec<_>>(),
            "spread": spreads,
            "figure": figure,
        });
        println!("{}", serde_json::to_string_pretty(&out)?);
        return Ok(());
    }
    println!(
        "{:<38} {}",
        "metric",
        runs.iter()
            .enumerate()
            .map(|(i, _)| format!("{:>14}", format!("run {}", i + 1)))
            .collect::<String>()
    );
    let tables: Vec<_> = runs.iter().map(|r| metric_values(&r.metrics)).collect();
    for k in 0..tables[0].len() {
        print!("{:<38}", tables[0][k].0);
        for t in &tables {
            print!(" {:>13.5e}", t[k].1);
        }
        println!();
    }
    print!("{:<38}", "bridge_type");
    runs.iter()
        .for_each(|r| print!(" {:>13}", r.metrics.bridge_type));
    println!();
    print!("{:<38}", "wall_time_s");
    runs.iter().for_each(|r| {
        print!(
            " {:>13}",
            r.summary["wall_time_s"]
                .as_f64()
                .map(|v| format!("{v:.1}"))
                .unwrap_or("-".into())
        )
    });
    println!();
    for (i, r) in runs.iter().enumerate() {
        println!("run {}: {}", i + 1, r.label);
    }
    println!("\ndifferences over time against run 1 (B interpolated on A's times)");
    println!(
        "{:<10} {:<26} {:>13} {:>13} {:>10}",
        "run", "series", "max |diff|", "rms", "max rel"
    );
    for (i, (_, per)) in diffs.iter().enumerate() {
        for (name, d) in per {
            println!(
                "{:<10} {:<26} {:>13.5e} {:>13.5e} {:>9.2}%",
                format!("run {}", i + 2),
                name,
                d.max_abs,
                d.rms,
                100.0 * d.max_relative
            );
        }
    }
    if runs.len() > 2 {
        println!(
            "\nspread over {} runs (mean, sample standard deviation)",
            runs.len()
        );
        for s in &spreads {
            println!(
                "{:<38} {:>13.5e} {:>13.5e} (n = {})",
                s.metric, s.mean, s.std, s.n
            );
        }
    }
    println!("\nfigure: {}", figure.display());
    Ok(())
}
