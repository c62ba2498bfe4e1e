//! A sweep's figures and report.html: a tiny real sweep (2 points x 2 seeds on a very short
//! variant of cases/wedge-ci.toml) opened in Debian's chromium (headless, `--dump-dom`,
//! installed by scripts/setup-chromium.sh) holds every figure as inline SVG with one series
//! per point; `fracseal sweep collect` on a copy of the folder, and on a folder of copied-in
//! run folders alone, writes the same files; runs that are not complete are left out and named.

mod support;
use support::results::{fracseal, stderr};
use support::sweep::{run_sweep, sweep_file, TINY};

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::OnceLock;

/// Points of the tiny sweep, as the figures label them.
const LABELS: [&str; 2] = ["particles.friction = 0.2", "particles.friction = 0.6"];

/// The tiny sweep (with a title the report must escape), run once for the tests of this
/// file: (its temp dir, the sweep folder).
fn swept() -> &'static (tempfile::TempDir, PathBuf) {
    static SWEEP: OnceLock<(tempfile::TempDir, PathBuf)> = OnceLock::new();
    SWEEP.get_or_init(|| {
        let dir = tempfile::tempdir().unwrap();
        let file = sweep_file(
            dir.path(),
            &format!("title = \"tiny <sweep> & co\"\n{TINY}"),
        );
        let out = dir.path().join("out");
        let o = run_sweep(&file, &out);
        assert!(o.status.success(), "{}", stderr(&o));
        (dir, out)
    })
}

/// The figure files a folder holds, sorted.
fn figure_files(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir.join("figures"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

/// report.html without its wall time of the sweep call (the one field collect cannot know).
fn report_without_wall_time(dir: &Path) -> String {
    let text = std::fs::read_to_string(dir.join("report.html")).unwrap();
    let start = text
        .find("<span id=\"wall-time\">")
        .expect("a wall-time field");
    let end = start + text[start..].find("</span>").unwrap();
    format!("{}{}", &text[..start], &text[end..])
}

fn copy_dir(from: &Path, to: &Path) {
    let o = Command::new("cp")
        .arg("-a")
        .arg(from)
        .arg(to)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
}

fn collect(dir: &Path) -> Output {
    fracseal(&["sweep", "collect", dir.to_str().unwrap()])
}

#[test]
fn collect_writes_the_files_the_sweep_wrote() {
    let (_, out) = swept();
    let tmp = tempfile::tempdir().unwrap();
    let outputs = ["sweep.csv", "points.csv", "regime.csv"];
    let figures = figure_files(out);
    // The sealing probability, one per metric and the overlay, for the one family (the
    // pressure test's metric only where a run has a test: none here).
    let metrics = fracseal::sweep::figures::METRICS
        .iter()
        .filter(|m| !m.optional)
        .count();
    assert_eq!(figures.len(), 1 + metrics + 1, "{figures:?}");
    assert!(
        !figures
            .iter()
            .any(|f| f.contains("max_pressure_difference_raw_pa")),
        "the noise-driven raw maximum has no figure"
    );

    // (a) The same folder, its outputs removed; (b) only sweep.json and the run folders, as
    // a SLURM array's runs copied into a folder.
    let same = tmp.path().join("same");
    copy_dir(out, &same);
    for f in outputs.iter().chain(&["report.html"]) {
        std::fs::remove_file(same.join(f)).unwrap();
    }
    std::fs::remove_dir_all(same.join("figures")).unwrap();
    let slurm = tmp.path().join("slurm");
    std::fs::create_dir(&slurm).unwrap();
    std::fs::copy(out.join("sweep.json"), slurm.join("sweep.json")).unwrap();
    copy_dir(&out.join("runs"), &slurm.join("runs"));
    for dir in [&same, &slurm] {
        let o = collect(dir);
        assert!(o.status.success(), "{}", stderr(&o));
        assert!(
            stderr(&o).contains("collected 4 of 4 runs"),
            "{}",
            stderr(&o)
        );
        for f in outputs {
            assert_eq!(
                std::fs::read_to_string(dir.join(f)).unwrap(),
                std::fs::read_to_string(out.join(f)).unwrap(),
                "{f} of {}",
                dir.display()
            );
        }
        assert_eq!(figure_files(dir), figures);
        for f in &figures {
            assert!(
                std::fs::read(dir.join("figures").join(f)).unwrap()
                    == std::fs::read(out.join("figures").join(f)).unwrap(),
                "figures/{f} of {} differs",
                dir.display()
            );
        }
        assert_eq!(report_without_wall_time(dir), report_without_wall_time(out));
        let report = std::fs::read_to_string(dir.join("report.html")).unwrap();
        assert!(report.contains("written by fracseal sweep collect"));
    }
    let report = std::fs::read_to_string(out.join("report.html")).unwrap();
    assert!(report.contains("this call of fracseal sweep"));

    // A run that did not finish: listed, and left out of the statistics.
    let run = "friction-0.6-seed-2";
    let summary = slurm.join("runs").join(run).join("summary.json");
    let text = std::fs::read_to_string(&summary).unwrap();
    std::fs::write(
        &summary,
        text.replace("\"status\": \"complete\"", "\"status\": \"partial\""),
    )
    .unwrap();
    std::fs::remove_dir_all(slurm.join("runs/friction-0.2-seed-1")).unwrap();
    let o = collect(&slurm);
    assert!(o.status.success(), "{}", stderr(&o));
    let err = stderr(&o);
    assert!(
        err.contains("collected 2 of 4 runs (2 not complete"),
        "{err}"
    );
    assert!(err.contains(&format!("left out: {run} (partial")), "{err}");
    let points = std::fs::read_to_string(slurm.join("points.csv")).unwrap();
    let mut r = csv::Reader::from_reader(points.as_bytes());
    let head = r.headers().unwrap().clone();
    let at = head.iter().position(|h| h == "complete").unwrap();
    for row in r.records() {
        assert_eq!(&row.unwrap()[at], "1", "{points}");
    }
    let report = std::fs::read_to_string(slurm.join("report.html")).unwrap();
    let left = &report[report.find("Runs left out").expect("the left-out runs")..];
    assert!(left.contains(run) && left.contains("friction-0.2-seed-1"));
    assert!(left.contains("not run") && left.contains("partial"));

    // Not a sweep folder: a clear error.
    let o = collect(tmp.path());
    assert!(!o.status.success());
    assert!(stderr(&o).contains("a sweep folder?"), "{}", stderr(&o));
    assert!(!stderr(&o).contains("panicked"));
}

/// The DOM chromium renders from `file`.
fn chromium_dom(file: &Path) -> String {
    let found = Command::new("chromium").arg("--version").output();
    assert!(
        found.as_ref().is_ok_and(|o| o.status.success()),
        "chromium is not installed: run scripts/setup-chromium.sh (scripts/test.sh does)"
    );
    let o = Command::new("timeout")
        .args([
            "120",
            "chromium",
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
        ])
        .arg("--dump-dom")
        .arg(format!("file://{}", file.display()))
        .output()
        .unwrap();
    assert!(o.status.success(), "chromium: {}", stderr(&o));
    String::from_utf8(o.stdout).unwrap()
}

/// The values of `attr` in `html`.
fn attrs<'a>(html: &'a str, attr: &str) -> Vec<&'a str> {
    let key = format!("{attr}=\"");
    html.match_indices(&key)
        .map(|(i, _)| {
            let s = &html[i + key.len()..];
            &s[..s.find('"').unwrap()]
        })
        .collect()
}

#[test]
fn report_opens_in_chromium_with_every_figure_and_one_series_per_point() {
    let (_, out) = swept();
    let dom = chromium_dom(&out.join("report.html"));
    let figures = figure_files(out);
    // Every figure inline, once, under a heading.
    let blocks: Vec<&str> = dom
        .split("<figure class=\"sweep-figure\"")
        .skip(1)
        .map(|b| &b[..b.find("</figure>").expect("a closed figure")])
        .collect();
    assert_eq!(blocks.len(), figures.len());
    assert_eq!(dom.matches("<svg").count(), figures.len());
    let mut files: Vec<String> = attrs(&dom, "data-file")
        .iter()
        .map(|f| f.trim_start_matches("figures/").to_string())
        .collect();
    files.sort();
    assert_eq!(files, figures);
    assert!(dom.matches("<h3>").count() >= figures.len());
    for b in &blocks {
        assert_eq!(b.matches("<svg").count(), 1);
        let file = attrs(b, "data-file")[0];
        // One series per point: its group, holding something drawn.
        let mut series = attrs(b, "data-series");
        series.sort();
        series.dedup();
        assert_eq!(series, LABELS, "{file}");
        for g in b.split("<g class=\"series\"").skip(1) {
            let g = &g[..g.find("</g>").unwrap()];
            assert!(
                ["<circle", "<polyline", "<path", "<line"]
                    .iter()
                    .any(|e| g.contains(e)),
                "{file}: an empty series group"
            );
        }
    }
    // Every text of every figure inside its view box (the figures' shared check).
    for f in &figures {
        let svg = std::fs::read_to_string(out.join("figures").join(f)).unwrap();
        let bad = fracseal::analysis::style::text_outside_view_box(&svg);
        assert!(bad.is_empty(), "{f}: {bad:?}");
    }
    // Nothing seals in 0.2 fracture volumes: the seal depth has no value, shown as such.
    let depth = blocks
        .iter()
        .find(|b| b.contains("seal_depth_m.svg"))
        .unwrap();
    assert!(depth.contains("no seed has a value"), "{depth}");
    // Text is escaped: the title is text, not an element.
    assert!(
        dom.contains("tiny &lt;sweep&gt; &amp; co"),
        "{}",
        &dom[..500]
    );
    assert!(!dom.contains("<sweep>"));
    // Self-contained: nothing to fetch, no script.
    for bad in ["<script", "src=\"", "<link", "href=\"http"] {
        assert!(!dom.contains(bad), "{bad}");
    }
    assert!(dom.contains("not the paper's fracture"));
    // Runs of 0.2 fracture volumes end before a bridge can be expected: the report warns
    // above the points, on each point, and judges none of them against the paper.
    assert!(dom.contains("id=\"early-end\""), "no early-end warning");
    assert_eq!(
        dom.matches("before one can be expected").count(),
        // Each point's row in the points table and its regime note.
        4,
        "a warning per point and regime row"
    );
    // Headings and axes in words, not dotted keys.
    assert!(dom.contains("sealing probability against particle and wall friction"));
    assert!(!dom.contains("against particles.friction"));
    // The chosen figures first, the rest one click away.
    let more = dom
        .find("<details class=\"more-figures\"")
        .expect("no more-figures");
    assert!(dom[..more].contains("seal_porosity.svg") && dom[more..].contains("seal_length_m.svg"));
    // In the order a reader asks: does it seal, when, where, how tight, what it holds back.
    let at = |f: &str| {
        dom.find(&format!("{f}.svg\""))
            .unwrap_or_else(|| panic!("no {f}"))
    };
    let order = [
        "sealing-probability",
        "injected_fracture_volumes_at_bridging",
        "seal_depth_m",
        "seal_porosity",
        "max_pressure_difference_filtered_pa",
        "final_outlet_flow_m3_s",
        "cumulative_loss_m3",
    ];
    for w in order.windows(2) {
        assert!(at(w[0]) < at(w[1]), "{} after {}", w[0], w[1]);
    }
    // Markers and bars, no line joining the points of a metric figure: a series' range bars
    // are vertical and their caps 12 px wide, the legend's marks 28 px; a polyline of a
    // series' colour (not the axes' ink) longer than that joins points.
    for b in blocks.iter().filter(|b| b.contains("data-kind=\"metric\"")) {
        for pl in b.split("<polyline").skip(1) {
            let pl = &pl[..pl.find('>').unwrap()];
            if pl.contains("stroke=\"#141414\"") {
                continue;
            }
            let pts = pl.split("points=\"").nth(1).unwrap();
            let xs: Vec<f64> = pts[..pts.find('"').unwrap()]
                .split_whitespace()
                .filter_map(|p| p.split(',').next()?.parse().ok())
                .collect();
            let span = xs.iter().copied().fold(f64::NEG_INFINITY, f64::max)
                - xs.iter().copied().fold(f64::INFINITY, f64::min);
            assert!(
                span <= 30.0,
                "a line through a metric figure's points: {pl}"
            );
        }
    }
}
