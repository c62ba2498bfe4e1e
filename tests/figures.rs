//! Every kind of figure fracseal draws (flow.svg, side-view.svg, the compare overlay, the
//! settling and Ergun validation figures), drawn from made-up data: every text element's
//! estimated box lies inside the figure's view box (the estimate is documented on
//! `analysis::style::text_outside_view_box`: 0.6 em per character, 1 em tall), and each
//! figure carries what a reader of the paper looks for.

use fracseal::analysis::compare::{label_by_differences, RunData};
use fracseal::analysis::plots::{self, SideView, ViewParticle};
use fracseal::analysis::style::{overlapping_texts, text_outside_view_box};
use fracseal::analysis::timeseries::{summarize, Row, SealingMetrics};
use fracseal::case::{Case, Fracture};
use fracseal::physics::drag::DragLaw;
use fracseal::validation::ergun::{ColumnRecord, ErgunPoint, ErgunResult, PourRecord};
use fracseal::validation::figures;
use fracseal::validation::settling::{SettlingCase, SettlingResult, SettlingRun};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// A run that bridges at 3 fracture volumes and then seals: dp rises tenfold with noise (raw
/// values below zero too), the inlet and outlet flow fall together.
fn rows() -> Vec<Row> {
    (0..600)
        .map(|i| {
            let t = i as f64 * 5e-5;
            let v = t * 200.0;
            let sealed = v > 3.0;
            let noise = 8e3 * ((i * 7919 % 101) as f64 / 50.0 - 1.0);
            let q = if sealed { 2.5e-6 } else { 5e-6 };
            Row {
                time_s: t,
                injected_fracture_volumes: v,
                pressure_difference_pa: if sealed { 1.4e5 } else { 1.2e4 } + noise,
                inlet_flow_m3_s: q,
                outlet_flow_m3_s: q * 1.01,
                cumulative_loss_m3: t * 4e-6,
                particles_in_fracture: i,
                immobile_in_fracture: if sealed { i / 2 } else { 0 },
                closed_slices: sealed as usize * 5,
                seal_start_m: if sealed { 1e-3 } else { f64::NAN },
                seal_depth_m: if sealed { 6e-3 } else { f64::NAN },
                seal_porosity: if sealed { 0.5 } else { f64::NAN },
                bridge: if sealed { "dual" } else { "none" }.into(),
                particle_bridges: Some(sealed as usize * 4),
                deepest_bridge_m: sealed.then_some(6e-3),
                particles_asleep: None,
            }
        })
        .collect()
}

fn metrics(rows: &[Row]) -> SealingMetrics {
    summarize(rows, &Case::default().sealing, 0.5e-3, Some(1.2e4))
}

fn check(path: &Path, must_contain: &[&str]) -> String {
    let svg = std::fs::read_to_string(path).unwrap();
    let bad = text_outside_view_box(&svg);
    assert!(
        bad.is_empty(),
        "{}: text outside the view box:\n{}",
        path.display(),
        bad.join("\n")
    );
    let overlaps = overlapping_texts(&svg);
    assert!(
        overlaps.is_empty(),
        "{}: texts overlap:\n{}",
        path.display(),
        overlaps.join("\n")
    );
    assert!(
        svg.matches("<text").count() > 5,
        "{}: no text",
        path.display()
    );
    for s in must_contain {
        assert!(svg.contains(s), "{}: no {s:?}", path.display());
    }
    svg
}

#[test]
fn flow_figure_text_inside_and_marks_present() {
    let dir = tempfile::tempdir().unwrap();
    let rows = rows();
    let m = metrics(&rows);
    let path = dir.path().join("flow.svg");
    plots::flow_parameters(
        &path,
        &rows,
        "a made-up run with a long title, 0.33 W_fi",
        &m,
        &[0.025],
    )
    .unwrap();
    check(
        &path,
        &[
            "inlet",
            "outlet",
            "single phase",
            "filtered",
            "bridging",
            "seal lost",
        ],
    );
    // No bridge: the legend says so.
    let calm: Vec<Row> = rows
        .iter()
        .cloned()
        .map(|mut r| {
            r.closed_slices = 0;
            r
        })
        .collect();
    let mut m = metrics(&calm);
    m.single_phase_pressure_difference_pa = f64::NAN;
    plots::flow_parameters(&path, &calm, "no bridge", &m, &[]).unwrap();
    check(&path, &["no bridge formed", "not known"]);
}

fn run_data(dir: &Path, name: &str, friction: &str, rows: Vec<Row>) -> RunData {
    let m = metrics(&rows);
    let mut settings = BTreeMap::new();
    settings.insert("title".to_string(), "\"CI\"".to_string());
    settings.insert("particles.friction".to_string(), friction.to_string());
    settings.insert("particles.diameter".to_string(), "0.00033".to_string());
    RunData {
        dir: dir.join(name),
        label: name.into(),
        rows,
        metrics: m,
        summary: serde_json::Value::Null,
        settings,
    }
}

#[test]
fn overlay_labels_by_differences_and_keeps_text_inside() {
    let dir = tempfile::tempdir().unwrap();
    let base = rows();
    let other: Vec<Row> = base
        .iter()
        .cloned()
        .map(|mut r| {
            r.pressure_difference_pa *= 0.3;
            r.closed_slices = 0;
            r
        })
        .collect();
    let mut runs = vec![
        run_data(dir.path(), "a", "0.5", base),
        run_data(dir.path(), "b", "0.2", other),
    ];
    let keys = label_by_differences(&mut runs);
    assert_eq!(keys, vec!["particles.friction".to_string()]);
    assert_eq!(runs[1].label, "particles.friction = 0.2");
    let path: PathBuf = dir.path().join("overlay.svg");
    let svg = plots::overlay(&runs, "compare: CI", "runs differ in: particles.friction").unwrap();
    std::fs::write(&path, svg).unwrap();
    check(&path, &["particles.friction = 0.2", "runs differ in"]);
}

/// An overlay of eight runs with long labels (a compare of seeds and parameters): every run is
/// named in the legend, no two texts overlap (the legend beside the pressure panel once ran
/// into the flow panel's), no tick label reads "600.0", and the events are in the axis's unit.
#[test]
fn overlay_of_many_runs_keeps_its_legends_apart() {
    let dir = tempfile::tempdir().unwrap();
    let mut runs: Vec<RunData> = (0..8)
        .map(|k| {
            let rows: Vec<Row> = rows()
                .into_iter()
                .map(|mut r| {
                    r.pressure_difference_pa *= 1.0 + 0.1 * k as f64;
                    r
                })
                .collect();
            let mut run = run_data(dir.path(), &format!("r{k}"), &format!("0.{k}"), rows);
            run.label = format!(
                "particles.friction = 0.{k}, particles.wall_friction = 0.{k}, seed {}",
                k + 1
            );
            run
        })
        .collect();
    runs[0].label = "the reference run of this comparison, with the longest label".into();
    let svg = plots::overlay(
        &runs,
        "compare: eight runs",
        "runs differ in: particles.friction, particles.wall_friction, injection.seed",
    )
    .unwrap();
    let path = dir.path().join("overlay.svg");
    std::fs::write(&path, &svg).unwrap();
    let svg = check(&path, &["seed 8", "longest label", "bridging"]);
    assert!(!svg.contains(".0\n</text>"), "a tick label ends in .0");
    assert!(!svg.contains("more not shown"), "a legend left runs out");
    // A single run's legend gives its events in fracture volumes.
    let rows = rows();
    let m = metrics(&rows);
    let flow = dir.path().join("flow.svg");
    plots::flow_parameters(&flow, &rows, "one run", &m, &[]).unwrap();
    let svg = check(&flow, &["V_fracture (t = "]);
    assert!(!svg.contains(".0\n</text>"), "a tick label ends in .0");
}

#[test]
fn side_views_text_inside_walls_and_colour_bar() {
    let dir = tempfile::tempdir().unwrap();
    for (name, fracture) in [
        (
            "short",
            Fracture {
                length: 0.01,
                height: 0.005,
                ..Default::default()
            },
        ),
        // The paper's 100 mm fracture: the top view is stretched across y, with a scale bar.
        ("baseline", Fracture::default()),
    ] {
        let views: Vec<SideView> = (0..3)
            .map(|k| SideView {
                time_s: k as f64 * 0.01,
                injected_volumes: k as f64 * 2.0,
                particles: (0..200)
                    .map(|i| {
                        let s = i as f64 / 200.0;
                        ViewParticle {
                            x: -fracture.inlet_channel_length
                                + s * (fracture.length + fracture.inlet_channel_length),
                            y: 0.2e-3 * (s * 40.0).sin(),
                            z: fracture.height * (s * 17.0).fract(),
                            radius: 0.165e-3,
                            speed: s * 1.2,
                            immobile: i % 3 == k,
                            component: (i % 2) as u8,
                        }
                    })
                    .collect(),
            })
            .collect();
        let path = dir.path().join(format!("{name}.svg"));
        plots::side_views(&path, &views, &fracture, 1.0, None).unwrap();
        // Speeds up to 1.2 m/s on a 1 m/s inlet: the bar runs to 2 m/s (the next round
        // number above the 99.5th percentile), in m/s, with the inlet marked.
        let svg = check(
            &path,
            &[
                "particle speed",
                "(m/s)",
                ">\n2\n</text>",
                "1 inlet",
                "immobile",
                "seen from above",
            ],
        );
        // True aspect in the side (x-z) view: mm per pixel along x (ticks 0 and 10 mm) and
        // along z (ticks 0 and 5 mm) of the first view agree within a pixel's rounding.
        if name == "short" {
            // The first tick label of that text and anchor (the first view's x-z axes).
            let tick = |label: &str, anchor: &str, coord: &str| -> f64 {
                let tag = svg
                    .match_indices(&format!(">\n{label}\n</text>"))
                    .map(|(i, _)| &svg[svg[..i].rfind("<text").unwrap()..i])
                    .find(|tag| tag.contains(&format!("text-anchor=\"{anchor}\"")))
                    .unwrap_or_else(|| panic!("no tick {label}"));
                let key = format!(" {coord}=\"");
                let i = tag.find(&key).unwrap() + key.len();
                tag[i..i + tag[i..].find('"').unwrap()].parse().unwrap()
            };
            let px_per_mm_x = (tick("10", "middle", "x") - tick("0", "middle", "x")) / 10.0;
            let px_per_mm_z = (tick("0", "end", "y") - tick("5", "end", "y")) / 5.0;
            assert!(
                (px_per_mm_x - px_per_mm_z).abs() * 5.0 <= 1.0,
                "x {px_per_mm_x} px/mm, z {px_per_mm_z} px/mm"
            );
        }
        if name == "baseline" {
            assert!(
                svg.contains("1 mm") && svg.contains("y (mm), x"),
                "no stretch note"
            );
        } else {
            assert!(!svg.contains("1 mm"), "the short fracture needs no stretch");
        }
    }
}

fn settling_result(d: f64, mu: f64) -> SettlingResult {
    let run = SettlingRun {
        velocity: 0.01,
        eps: 0.99,
        drift: 0.0,
        steps: 10,
        cfd_step: 1e-4,
        duration: 1.0,
        seconds: 1.0,
        self_response_classes: 0,
        self_response_steps: 0,
    };
    SettlingResult {
        case: SettlingCase {
            diameter: d,
            particle_density: 2700.0,
            fluid_density: 1000.0,
            viscosity: mu,
        },
        reynolds: 1.0,
        drag_law_velocity: 0.01,
        concha_velocity: 0.0101,
        corrected: run,
        uncorrected: SettlingRun {
            velocity: 0.0098,
            ..run
        },
        error_drag_law: 0.5,
        error_drag_law_uncorrected: -2.0,
        error_concha: -1.0,
        drag_law_vs_concha: -1.5,
    }
}

#[test]
fn validation_figures_text_inside_with_error_panel_and_definitions() {
    let dir = tempfile::tempdir().unwrap();
    let rows: Vec<SettlingResult> = [(0.2e-3, 1.0), (1e-3, 0.01), (1e-3, 0.001)]
        .iter()
        .map(|&(d, mu)| settling_result(d, mu))
        .collect();
    let path = dir.path().join("settling.svg");
    figures::settling(&path, &rows).unwrap();
    check(&path, &["error (%)", "d* = d", "u* = u", "Concha"]);

    let point = ErgunPoint {
        superficial_velocity: 1e-3,
        reynolds: 0.1,
        simulated: 1e4,
        law_implied: 1.05e4,
        ergun: 1e4,
        error_implied: 1.0,
        error_ergun: 1.0,
        implied_vs_ergun: 1.0,
        steps: 10,
    };
    let r = ErgunResult {
        drag_law: DragLaw::default(),
        particles: 1000,
        diameter: 1e-3,
        fluid_density: 1000.0,
        viscosity: 1e-3,
        sauter_diameter: 1e-3,
        fines_fraction: 0.0,
        mean_eps: 0.4,
        measured_length: 0.01,
        pour_seconds: 1.0,
        pour: PourRecord {
            simulated_s: 1.0,
            dem_step_s: 1e-6,
            dem_steps: 1,
            final_max_speed: 0.0,
            rest_speed: 1e-3,
            start_height: 0.02,
            bed_top: 0.01,
        },
        columns: vec![ColumnRecord {
            x: 0.0,
            eps: 0.4,
            simulated: 1e4,
            implied: 1e4,
            cell_superficial: 1.0,
        }],
        points: vec![
            point,
            ErgunPoint {
                superficial_velocity: 2e-3,
                simulated: 2e4,
                law_implied: 2.1e4,
                ergun: 2e4,
                ..point
            },
        ],
    };
    let path = dir.path().join("ergun.svg");
    figures::ergun(&path, &r).unwrap();
    check(&path, &["Ergun", "simulated"]);
}
