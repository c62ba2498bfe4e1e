//! `fracseal run` end to end on the native backends (issue 3): the CI case seals, friction 0
//! does not, runs are deterministic, bad cases leave no results, SIGINT, SIGTERM and SIGHUP
//! leave a partial folder and exit 128 + the signal; stdout is the summary JSON alone.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

mod support;
use support::results::{bin, case_path};

/// The CI case with extra TOML lines appended to its sections.
fn ci_variant(dir: &Path, name: &str, edit: impl Fn(String) -> String) -> PathBuf {
    let text = std::fs::read_to_string(case_path("wedge-ci.toml")).unwrap();
    let path = dir.join(name);
    std::fs::write(&path, edit(text)).unwrap();
    path
}

fn run(case: &Path, out: &Path, extra: &[&str]) -> (bool, String) {
    let o = bin()
        .arg("run")
        .arg(case)
        .arg("--out")
        .arg(out)
        .arg("--quiet")
        .args(extra)
        .output()
        .unwrap();
    (
        o.status.success(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

fn summary(out: &Path) -> serde_json::Value {
    serde_json::from_slice(&std::fs::read(out.join("summary.json")).unwrap()).unwrap()
}

#[test]
fn ci_case_seals_and_friction_zero_does_not() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("ci");
    let t = Instant::now();
    // Without --quiet: stdout is the summary JSON alone, the same as summary.json.
    let o = bin()
        .arg("run")
        .arg(case_path("wedge-ci.toml"))
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    let printed: serde_json::Value =
        serde_json::from_slice(&o.stdout).expect("stdout of `run` is one JSON document");
    let s = summary(&out);
    assert_eq!(printed, s, "stdout is summary.json");
    assert!(
        err.contains("results: "),
        "the results folder is named on stderr: {err}"
    );
    let f = |k: &str| s[k].as_f64().unwrap_or(f64::NAN);
    let single = f("single_phase_pressure_difference_pa");
    let final_dp = f("final_pressure_difference_pa");
    let estimate = f("seal_bed_estimate_pa");
    let porosity = f("seal_porosity");
    println!(
        "CI case ({:.0} s): sealed {}, bridging at {:.4} s ({:.2} V_frac), depth {:.2} mm, length {:.2} mm, \
         porosity {porosity:.3} (paper 0.461-0.489), bridge {}; dp single-phase {single:.0} Pa, final {final_dp:.0} Pa \
         ({:.1} x), Di Felice bed estimate {estimate:.0} Pa (ratio {:.2}), final outlet flow {:.3e} m3/s",
        t.elapsed().as_secs_f64(),
        s["sealed"],
        f("bridging_time_s"),
        f("injected_fracture_volumes_at_bridging"),
        1e3 * f("seal_depth_m"),
        1e3 * f("seal_length_m"),
        s["bridge_type"],
        final_dp / single,
        final_dp / estimate,
        f("final_outlet_flow_m3_s"),
    );
    assert_eq!(s["status"], "complete");
    assert_eq!(s["sealed"], true);
    assert!(
        final_dp >= 5.0 * single,
        "final dp {final_dp} is not 5 x single-phase {single}"
    );
    assert!(
        final_dp / estimate > 0.5 && final_dp / estimate < 2.0,
        "dp {final_dp} vs bed estimate {estimate}"
    );
    assert!(
        (0.36..=0.60).contains(&porosity),
        "seal porosity {porosity}"
    );
    support::results::assert_results_files(&out, "the CI run");

    let frictionless = ci_variant(dir.path(), "f0.toml", |t| {
        t.replace(
            "[particles]\n",
            "[particles]\nfriction = 0.0\nwall_friction = 0.0\n",
        )
    });
    let out0 = dir.path().join("f0");
    let (ok, err) = run(&frictionless, &out0, &[]);
    assert!(ok, "{err}");
    let s0 = summary(&out0);
    println!(
        "friction 0: sealed {}, final dp {} Pa, removed {}",
        s0["sealed"], s0["final_pressure_difference_pa"], s0["particles_removed"]
    );
    assert_eq!(s0["sealed"], false);
}

#[test]
fn same_seed_gives_identical_time_series() {
    let dir = tempfile::tempdir().unwrap();
    let case = ci_variant(dir.path(), "short.toml", |t| {
        t.replace("fracture_volumes = 7.0", "fracture_volumes = 1.0")
    });
    let (a, b) = (dir.path().join("a"), dir.path().join("b"));
    for out in [&a, &b] {
        let (ok, err) = run(&case, out, &["--threads", "2"]);
        assert!(ok, "{err}");
    }
    let (ta, tb) = (
        std::fs::read(a.join("timeseries.csv")).unwrap(),
        std::fs::read(b.join("timeseries.csv")).unwrap(),
    );
    assert!(ta.len() > 1000);
    assert!(ta == tb, "time series differ between two runs of one seed");
}

#[test]
fn bad_cases_fail_and_leave_no_results() {
    let dir = tempfile::tempdir().unwrap();
    for (name, edit, key) in [
        (
            "neg.toml",
            "[injection]\nconcentration = -0.1\n",
            "injection.concentration",
        ),
        (
            "wide.toml",
            "[particles]\ndiameter = 1.2e-3\n",
            "particles.diameter",
        ),
    ] {
        let case = dir.path().join(name);
        std::fs::write(&case, edit).unwrap();
        let out = dir.path().join(name.replace(".toml", ""));
        let (ok, err) = run(&case, &out, &[]);
        assert!(!ok);
        assert!(err.contains(key), "{err}");
        assert!(!out.exists(), "a results folder was left for a bad case");
    }
    // Wider than the outlet but narrower than the inlet: a warning, and the run goes on.
    let case = ci_variant(dir.path(), "outlet.toml", |t| {
        t.replace("[particles]\n", "[particles]\ndiameter = 0.4e-3\n")
            .replace("fracture_volumes = 7.0", "fracture_volumes = 0.05")
    });
    let (ok, err) = run(&case, &dir.path().join("outlet"), &[]);
    assert!(ok, "{err}");
    assert!(
        err.contains("warning") && err.contains("particles.diameter") && err.contains("outlet"),
        "{err}"
    );
}

#[test]
fn concentration_zero_is_a_single_phase_run() {
    let dir = tempfile::tempdir().unwrap();
    let case = ci_variant(dir.path(), "c0.toml", |t| {
        t.replace("fracture_volumes = 7.0", "fracture_volumes = 0.5")
            + "\n[injection]\nconcentration = 0.0\n"
    });
    let out = dir.path().join("c0");
    let (ok, err) = run(&case, &out, &[]);
    assert!(ok, "{err}");
    let s = summary(&out);
    assert_eq!(s["particles_created"], 0);
    let single = s["single_phase_pressure_difference_pa"].as_f64().unwrap();
    let final_dp = s["final_pressure_difference_pa"].as_f64().unwrap();
    assert!(
        (final_dp / single - 1.0).abs() < 1e-3,
        "{final_dp} vs {single}"
    );
}

/// Start the CI case, wait until rows are on disk, send `signal`, and check the folder and
/// the exit code (128 + the signal's number).
fn signal_leaves_a_partial_readable_folder(signal: &str, number: i32) {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("int");
    let mut child = bin()
        .arg("run")
        .arg(case_path("wedge-ci.toml"))
        .arg("--out")
        .arg(&out)
        .arg("--quiet")
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // Wait until the run is under way (rows written), then interrupt it.
    let start = Instant::now();
    while std::fs::metadata(out.join("timeseries.csv"))
        .map(|m| m.len() < 20_000)
        .unwrap_or(true)
    {
        assert!(
            start.elapsed() < Duration::from_secs(120),
            "the run did not start"
        );
        std::thread::sleep(Duration::from_millis(100));
    }
    let t = Instant::now();
    let ok = Command::new("kill")
        .arg(format!("-{signal}"))
        .arg(child.id().to_string())
        .status()
        .unwrap();
    assert!(ok.success());
    let status = child.wait().unwrap();
    println!(
        "stopped {:.2} s after SIG{signal}, exit {status}",
        t.elapsed().as_secs_f64()
    );
    assert_eq!(status.code(), Some(128 + number), "exit 128 + SIG{signal}");
    let s = summary(&out);
    assert_eq!(s["status"], "partial");
    assert_eq!(s["reason"], format!("interrupted (SIG{signal})"));
    let rows = fracseal::analysis::timeseries::read_csv(std::io::BufReader::new(
        std::fs::File::open(out.join("timeseries.csv")).unwrap(),
    ))
    .unwrap();
    assert!(!rows.is_empty());
}

#[test]
fn sigint_leaves_a_partial_readable_folder_and_exits_130() {
    signal_leaves_a_partial_readable_folder("INT", 2);
}

#[test]
fn sigterm_leaves_a_partial_readable_folder_and_exits_143() {
    signal_leaves_a_partial_readable_folder("TERM", 15);
}

#[test]
fn sighup_leaves_a_partial_readable_folder_and_exits_129() {
    signal_leaves_a_partial_readable_folder("HUP", 1);
}

/// `--overwrite` removes only a folder fracseal made, never the case file's, the current or
/// the home folder; each refusal names the folder and leaves every file in place.
#[test]
fn overwrite_never_removes_a_folder_fracseal_did_not_make() {
    let dir = tempfile::tempdir().unwrap();
    let case = ci_variant(dir.path(), "case.toml", |t| t);
    let note = dir.path().join("notes.txt");
    std::fs::write(&note, "mine").unwrap();
    // The case file's folder (also the current folder here).
    for out in [dir.path().to_path_buf(), PathBuf::from(".")] {
        let o = bin()
            .current_dir(dir.path())
            .arg("run")
            .arg(&case)
            .arg("--out")
            .arg(&out)
            .args(["--overwrite", "--quiet"])
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success());
        assert!(err.contains("--overwrite refuses to remove"), "{err}");
        assert!(note.exists() && case.exists(), "nothing removed");
    }
    // A folder of someone else's files.
    let other = dir.path().join("other");
    std::fs::create_dir(&other).unwrap();
    std::fs::write(other.join("data.csv"), "1,2").unwrap();
    let (ok, err) = run(&case, &other, &["--overwrite"]);
    assert!(!ok);
    assert!(err.contains("fracseal did not make it"), "{err}");
    assert!(other.join("data.csv").exists());
    // The same for generate.
    let o = bin()
        .args(["generate"])
        .arg(&case)
        .arg("--out")
        .arg(&other)
        .arg("--overwrite")
        .output()
        .unwrap();
    assert!(!o.status.success());
    assert!(other.join("data.csv").exists());
    // A folder fracseal made is replaced.
    let gen = dir.path().join("gen");
    for _ in 0..2 {
        let o = bin()
            .args(["generate"])
            .arg(&case)
            .arg("--out")
            .arg(&gen)
            .arg("--overwrite")
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
    assert!(gen.join(".fracseal").is_file());
}

/// summary.json tells a dead run from a live one and says where the numbers came from.
#[test]
fn summary_carries_provenance_and_the_run_log_exists() {
    let dir = tempfile::tempdir().unwrap();
    let case = ci_variant(dir.path(), "short.toml", |t| {
        t.replace("fracture_volumes = 6.0", "fracture_volumes = 0.05")
    });
    let out = dir.path().join("short");
    let (ok, err) = run(&case, &out, &[]);
    assert!(ok, "{err}");
    let s = summary(&out);
    assert!(s["pid"].as_u64().is_some());
    assert!(s["host"].as_str().is_some_and(|h| !h.is_empty()));
    for k in ["started_utc", "heartbeat_utc"] {
        let t = s[k].as_str().unwrap_or_default();
        assert!(t.len() == 20 && t.ends_with('Z'), "{k}: {t}");
    }
    assert_eq!(s["fracseal_version"], env!("CARGO_PKG_VERSION"));
    // Every key, column and VTK array the run wrote is in the table of outputs.
    use fracseal::run::outputs::{lookup, File};
    let documented = |file: File, name: &str| lookup(name).iter().any(|o| o.file == file);
    for k in s.as_object().unwrap().keys() {
        assert!(
            documented(File::Summary, k),
            "summary.json key `{k}` is undocumented"
        );
    }
    let csv = std::fs::read_to_string(out.join("timeseries.csv")).unwrap();
    for c in csv.lines().next().unwrap().split(',') {
        assert!(
            documented(File::Timeseries, c),
            "column `{c}` is undocumented"
        );
    }
    for (file, first) in [
        (File::ParticlesVtk, "vtk/particles_00001.vtp"),
        (File::FluidVtk, "vtk/fluid_00001.vtu"),
    ] {
        let xml = std::fs::read_to_string(out.join(first)).unwrap();
        // The data arrays: those inside PointData (particles) or CellData (fluid).
        let tag = if file == File::ParticlesVtk {
            "PointData"
        } else {
            "CellData"
        };
        let start = xml.find(&format!("<{tag}")).expect("a data section");
        let end = xml.find(&format!("</{tag}>")).expect("a data section");
        let mut names = 0;
        for part in xml[start..end].split("Name=\"").skip(1) {
            let name = &part[..part.find('"').unwrap()];
            assert!(
                documented(file, name),
                "{first}: array `{name}` is undocumented"
            );
            names += 1;
        }
        assert!(names >= 5, "{first}: {names} arrays");
    }
    let log = std::fs::read_to_string(out.join("run.log")).unwrap();
    assert!(log.contains("single-phase pressure difference"), "{log}");
    assert!(
        log.lines().last().unwrap().contains("complete after"),
        "{log}"
    );
    assert!(out.join(".fracseal").is_file());
}
