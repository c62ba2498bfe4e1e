//! `fracseal compare` on two made-up results folders that differ in the particle friction:
//! runs labelled by the difference, booleans printed as booleans, Markdown tables, the overlay
//! figure written, and no panic when stdout is a closed pipe (`compare A B | head -1`).

mod support;

use fracseal::analysis::timeseries::{CsvWriter, Row};
use fracseal::case::Case;
use std::path::Path;
use std::process::Command;

/// A results folder: case.toml, timeseries.csv (sealing from 3 fracture volumes when `seals`),
/// summary.json with the single-phase pressure difference.
fn folder(dir: &Path, friction: f64, seals: bool) {
    folder_with(dir, friction, seals, "complete");
}

fn folder_with(dir: &Path, friction: f64, seals: bool, status: &str) {
    std::fs::create_dir_all(dir).unwrap();
    let mut case = Case::default();
    case.particles.friction = friction;
    std::fs::write(dir.join("case.toml"), case.to_toml()).unwrap();
    let file = std::fs::File::create(dir.join("timeseries.csv")).unwrap();
    let mut w = CsvWriter::new(file).unwrap();
    for i in 0..400 {
        let t = i as f64 * 5e-5;
        let v = t * 200.0;
        let sealed = seals && v > 3.0;
        w.write(&Row {
            time_s: t,
            injected_fracture_volumes: v,
            pressure_difference_pa: if sealed { 1.4e5 } else { 1.2e4 },
            inlet_flow_m3_s: 5e-6,
            outlet_flow_m3_s: 5e-6,
            cumulative_loss_m3: t * 5e-6,
            particles_in_fracture: i,
            immobile_in_fracture: 0,
            closed_slices: sealed as usize * 3,
            seal_start_m: if sealed { 1e-3 } else { f64::NAN },
            seal_depth_m: if sealed { 6e-3 } else { f64::NAN },
            seal_porosity: if sealed { 0.5 } else { f64::NAN },
            bridge: if sealed { "dual" } else { "none" }.into(),
            particle_bridges: Some(sealed as usize * 4),
            deepest_bridge_m: sealed.then_some(6e-3),
            particles_asleep: None,
        })
        .unwrap();
    }
    w.flush().unwrap();
    std::fs::write(
        dir.join("summary.json"),
        format!(r#"{{"status": "{status}", "reason": "interrupted (SIGTERM)", "single_phase_pressure_difference_pa": 12000.0, "wall_time_s": 1.0}}"#),
    )
    .unwrap();
}

#[test]
fn compare_labels_by_difference_prints_booleans_and_survives_a_closed_pipe() {
    let dir = tempfile::tempdir().unwrap();
    let (a, b) = (dir.path().join("a"), dir.path().join("b"));
    folder(&a, 0.6, true);
    folder(&b, 0.2, false);
    let figure = dir.path().join("overlay.svg");
    let args = [
        "compare".as_ref(),
        a.as_os_str(),
        b.as_os_str(),
        "--figure".as_ref(),
        figure.as_os_str(),
        "--vary".as_ref(),
        "particles.friction".as_ref(),
    ];
    let o = Command::new(env!("CARGO_BIN_EXE_fracseal"))
        .args(args)
        .output()
        .unwrap();
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(out.contains("| particles.friction = 0.2 |"), "{out}");
    let sealed = out
        .lines()
        .find(|l| l.starts_with("| sealed "))
        .unwrap_or_else(|| panic!("no sealed row: {out}"));
    assert!(
        sealed.contains("true") && sealed.contains("false") && !sealed.contains("e0"),
        "{sealed}"
    );
    assert!(figure.is_file());

    // A closed pipe: stdout dropped at once, the command ends quietly.
    support::results::assert_quiet_on_closed_pipe(&args);
}

fn compare(args: &[&std::ffi::OsStr]) -> (bool, String) {
    let o = Command::new(env!("CARGO_BIN_EXE_fracseal"))
        .arg("compare")
        .args(args)
        .output()
        .unwrap();
    (
        o.status.success(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

/// compare is honest: it refuses runs that are not complete, cases that differ beyond the
/// keys named with --vary, and a figure path holding a file it did not write; each refusal
/// says how to ask for it anyway.
#[test]
fn compare_refuses_partial_runs_other_cases_and_foreign_figure_files() {
    let dir = tempfile::tempdir().unwrap();
    let path = |name: &str| dir.path().join(name).to_str().unwrap().to_string();
    folder(Path::new(&path("a")), 0.6, true);
    folder(Path::new(&path("b")), 0.2, false);
    folder_with(Path::new(&path("p")), 0.6, true, "partial");
    let run = |args: &[String]| {
        let os: Vec<&std::ffi::OsStr> = args.iter().map(|a| a.as_ref()).collect();
        compare(&os)
    };
    let args = |list: &[&str]| list.iter().map(|a| a.to_string()).collect::<Vec<_>>();
    let (a, b, p, fig) = (path("a"), path("b"), path("p"), path("f.svg"));
    // Different cases without --vary.
    let (ok, err) = run(&args(&[&a, &b, "--figure", &fig]));
    assert!(
        !ok && err.contains("`particles.friction`") && err.contains("--vary"),
        "{err}"
    );
    // A partial run; then allowed, twice (compare may replace its own figure).
    let (ok, err) = run(&args(&[&a, &p, "--figure", &fig]));
    let said = err.contains("is partial: interrupted (SIGTERM)") && err.contains("--allow-partial");
    assert!(!ok && said, "{err}");
    for _ in 0..2 {
        let (ok, err) = run(&args(&[&a, &p, "--figure", &fig, "--allow-partial"]));
        assert!(ok, "{err}");
    }
    // Not a run's summary.
    let summary = Path::new(&a).join("summary.json");
    let before = std::fs::read(&summary).unwrap();
    let s = summary.to_str().unwrap();
    let (ok, err) = run(&args(&[
        &a,
        &b,
        "--figure",
        s,
        "--vary",
        "particles.friction",
    ]));
    assert!(!ok && err.contains("ending in .svg"), "{err}");
    assert_eq!(
        std::fs::read(&summary).unwrap(),
        before,
        "the summary is untouched"
    );
}

/// Issue 30's compare points, each refused with the reason and nothing written. b78a3a1:
/// `--figure` onto a folder left a `.somedir.tmp`, onto an input run's summary.json (with
/// --overwrite) destroyed it; a run with no rows compared as "max abs diff 0, rms NaN";
/// `compare A A` and `--vary nonsense.key` passed silently.
#[test]
fn compare_refuses_what_would_destroy_an_input_or_read_as_agreement() {
    let dir = tempfile::tempdir().unwrap();
    let path = |name: &str| dir.path().join(name).to_str().unwrap().to_string();
    folder(Path::new(&path("a")), 0.6, true);
    folder(Path::new(&path("b")), 0.6, true);
    std::fs::write(dir.path().join("a/flow.svg"), "<svg></svg>\n").unwrap();
    let run = |list: &[&str]| {
        let os: Vec<&std::ffi::OsStr> = list.iter().map(|a| a.as_ref()).collect();
        compare(&os)
    };
    let (a, b) = (path("a"), path("b"));
    let summary = format!("{a}/summary.json");
    let flow = format!("{a}/flow.svg");
    let before = (
        std::fs::read(&summary).unwrap(),
        std::fs::read(&flow).unwrap(),
    );
    let folder_figure = path("somedir.svg");
    std::fs::create_dir(&folder_figure).unwrap();
    for (list, said) in [
        (
            vec![&a, &b, "--figure", &summary, "--overwrite"],
            "ending in .svg",
        ),
        (
            vec![&a, &b, "--figure", &flow, "--overwrite"],
            "is a file of the run",
        ),
        (vec![&a, &b, "--figure", &folder_figure], "is a folder"),
        (
            vec![&a, &a, "--figure", &path("f.svg")],
            "the same results folder",
        ),
        (
            vec![&a, &b, "--figure", &path("f.svg"), "--vary", "nonsense.key"],
            "no such case key",
        ),
    ] {
        let (ok, err) = run(&list);
        assert!(!ok && err.contains(said), "{list:?}: {err}");
    }
    assert_eq!(
        (
            std::fs::read(&summary).unwrap(),
            std::fs::read(&flow).unwrap()
        ),
        before
    );
    let stray: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".tmp"))
        .collect();
    assert!(stray.is_empty(), "{stray:?}");
    assert!(!dir.path().join("f.svg").exists());
    // A run with no rows: nothing to compare, said so.
    let c = path("c");
    folder(Path::new(&c), 0.6, true);
    let header = std::fs::read_to_string(format!("{c}/timeseries.csv")).unwrap();
    std::fs::write(
        format!("{c}/timeseries.csv"),
        header.lines().next().unwrap().to_string() + "\n",
    )
    .unwrap();
    let (ok, err) = run(&[&a, &c, "--figure", &path("f.svg")]);
    assert!(!ok && err.contains("has no rows"), "{err}");
}

/// A run of an older fracseal, whose case.toml lacks keys added since (here the `[external]`
/// process counts), is the same case as a new run with those keys at their defaults: compare
/// takes both as this version resolves them, and refuses only a real difference.
#[test]
fn compare_fills_keys_an_older_version_did_not_write() {
    let dir = tempfile::tempdir().unwrap();
    let (old, new) = (dir.path().join("old"), dir.path().join("new"));
    folder(&old, 0.6, true);
    folder(&new, 0.6, true);
    let text = std::fs::read_to_string(old.join("case.toml")).unwrap();
    let trimmed: String = text
        .lines()
        .filter(|l| !l.starts_with("liggghts_processes") && !l.starts_with("openfoam_processes"))
        .map(|l| format!("{l}\n"))
        .collect();
    assert!(trimmed.len() < text.len(), "the keys were there to drop");
    std::fs::write(old.join("case.toml"), trimmed).unwrap();
    let fig = dir.path().join("f.svg");
    let (ok, err) = compare(&[
        old.as_os_str(),
        new.as_os_str(),
        "--figure".as_ref(),
        fig.as_os_str(),
    ]);
    assert!(ok, "{err}");
    // A real difference in one of those keys is still refused.
    let text = std::fs::read_to_string(new.join("case.toml")).unwrap();
    let two = text.replace("openfoam_processes = 1", "openfoam_processes = 2");
    assert_ne!(two, text);
    std::fs::write(new.join("case.toml"), two).unwrap();
    let (ok, err) = compare(&[
        old.as_os_str(),
        new.as_os_str(),
        "--figure".as_ref(),
        fig.as_os_str(),
    ]);
    assert!(
        !ok && err.contains("`external.openfoam_processes`"),
        "{err}"
    );
}
