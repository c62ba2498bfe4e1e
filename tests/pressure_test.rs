//! The pressure test after the injection (issue 34, src/run/pressure_test.rs) on the CI case:
//! it starts from the injection's last row and leaves the injection's rows and sealing
//! metrics as a run without it has them; a complete run resumed with the test switched on is
//! the run that had it from the start; a run stopped during the test and resumed is the run
//! that never stopped; a case with no seal is reported so; the OpenFOAM fluid refuses it.

use std::path::{Path, PathBuf};

mod support;
use support::results::{bin, case_path};
use support::resume::{resume, signal, start, summary, wait_for_run};

/// The test's settings: a slow ramp, so that the test lasts seconds of wall time.
const TEST: &str = "[pressure_test]\nenabled = true\nramp = 1e8\nmax_pressure = 3e6\n";
const SETS: [&str; 6] = [
    "--set",
    "pressure_test.enabled=true",
    "--set",
    "pressure_test.ramp=1e8",
    "--set",
    "pressure_test.max_pressure=3e6",
];

fn case(dir: &Path, name: &str, extra: &str) -> PathBuf {
    let text = std::fs::read_to_string(case_path("wedge-ci.toml")).unwrap();
    let path = dir.join(name);
    std::fs::write(&path, format!("{text}\n{extra}")).unwrap();
    path
}

fn run(case: &Path, out: &Path, extra: &[&str]) {
    let o = bin()
        .args(["run", "--quiet", "--threads", "1"])
        .arg(case)
        .arg("--out")
        .arg(out)
        .args(extra)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

fn read(path: PathBuf) -> String {
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// The summary without the keys that differ between identical runs and between a run and
/// its resumed twin (the resumes' record).
fn stable(out: &Path) -> serde_json::Value {
    let mut s = summary(out);
    let o = s.as_object_mut().unwrap();
    for k in fracseal::run::summary::VOLATILE_KEYS {
        o.remove(*k);
    }
    for k in ["changed_on_resume", "heartbeat_utc", "case_hash"] {
        o.remove(k);
    }
    s
}

#[test]
fn a_pressure_test_follows_the_injection_and_resumes_into_the_same_run() {
    let dir = tempfile::tempdir().unwrap();
    let plain_case = case(dir.path(), "plain.toml", "");
    let tested_case = case(dir.path(), "tested.toml", TEST);
    let (plain, tested) = (dir.path().join("plain"), dir.path().join("tested"));
    std::thread::scope(|s| {
        s.spawn(|| run(&plain_case, &plain, &[]));
        s.spawn(|| run(&tested_case, &tested, &[]));
    });
    let t = summary(&tested);
    let f = |k: &str| t[k].as_f64().unwrap_or(f64::NAN);
    let outcome = t["pressure_test_outcome"].as_str().unwrap().to_string();
    println!(
        "CI case, ramp 1e8 Pa/s: {outcome} at {:.4e} Pa ({:.4e} s), from {:.4e} Pa at {:.4e} s; \
         resistance at the end {:.3} x the start's; leaked {:.3e} m3; largest contact pressure \
         {:.3e} Pa",
        f("breakdown_pressure_pa"),
        f("breakdown_time_s"),
        f("pressure_test_start_pressure_pa"),
        f("pressure_test_start_time_s"),
        f("pressure_test_end_resistance_ratio"),
        f("pressure_test_leaked_volume_m3"),
        f("max_contact_stress_pa"),
    );
    assert_eq!(t["sealed"], true, "the CI case seals: {t}");
    assert!(
        ["resistance", "extrusion", "cross-section", "held"].contains(&outcome.as_str()),
        "{outcome}"
    );
    let (p0, t0) = (
        f("pressure_test_start_pressure_pa"),
        f("pressure_test_start_time_s"),
    );
    if outcome == "held" {
        assert!(t["breakdown_pressure_pa"].is_null());
    } else {
        // The ramp's pressure at the failure, within one step.
        let (p, tb) = (f("breakdown_pressure_pa"), f("breakdown_time_s"));
        let expected = p0 + 1e8 * (tb - t0);
        assert!(
            tb > t0 && (p - expected).abs() <= 1e8 * 1e-5 + 1e-6 * p,
            "{p} Pa at {tb} s, the ramp from {p0} Pa at {t0} s"
        );
    }
    assert!(f("max_contact_stress_pa") > 0.0 && t["pressure_test_note"].is_string());
    // The windows: the inlet pressure rises at the ramp.
    let windows = read(tested.join("pressure-test.csv"));
    let p: Vec<f64> = windows
        .lines()
        .skip(1)
        .map(|l| l.split(',').nth(1).unwrap().parse().unwrap())
        .collect();
    assert!(p.len() >= 2, "{windows}");
    assert!(p.windows(2).all(|w| w[1] > w[0]), "{windows}");
    assert!(tested.join("pressure-test.svg").is_file());

    // The injection is the plain run's: its rows a prefix, its sealing metrics the same.
    let (a, b) = (
        read(plain.join("timeseries.csv")),
        read(tested.join("timeseries.csv")),
    );
    assert!(
        b.starts_with(&a) && b.len() > a.len(),
        "the tested run's rows start with the plain run's"
    );
    let s = summary(&plain);
    assert!(s.get("pressure_test_outcome").is_none());
    for k in [
        "sealed",
        "bridging_time_s",
        "seal_depth_m",
        "seal_porosity",
        "max_pressure_difference_filtered_pa",
        "final_pressure_difference_pa",
        "cumulative_loss_m3",
    ] {
        assert_eq!(s[k], t[k], "{k}");
    }
    assert_eq!(
        f("pressure_test_start_time_s"),
        s["simulated_time_s"].as_f64().unwrap()
    );

    // The complete plain run, resumed with the test switched on, is the tested run.
    let o = bin()
        .args(["run", "--quiet", "--threads", "1", "--resume"])
        .arg(&plain)
        .args(SETS)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for file in ["timeseries.csv", "pressure-test.csv"] {
        assert!(
            read(plain.join(file)) == read(tested.join(file)),
            "{file}: the resumed run differs from the one tested from the start"
        );
    }
    assert_eq!(stable(&plain), stable(&tested));

    // Stopped during the test and resumed: the run that never stopped.
    let text = std::fs::read_to_string(case_path("wedge-ci.toml")).unwrap();
    let stopped_case = dir.path().join("stopped.toml");
    std::fs::write(
        &stopped_case,
        format!(
            "{}\n{TEST}",
            text.replacen("[output]", "[output]\ncheckpoint_interval = 1000.0", 1)
        ),
    )
    .unwrap();
    let stopped = dir.path().join("stopped");
    let mut child = start(&stopped_case, &stopped, "1", &[]);
    wait_for_run(
        &mut child,
        &stopped,
        "the pressure test's start",
        300,
        || {
            std::fs::read_to_string(stopped.join("run.log"))
                .is_ok_and(|l| l.contains("pressure test: clean fluid"))
        },
    );
    signal(&child, "TERM");
    let status = child.wait().unwrap();
    assert!(!status.success(), "stopped by SIGTERM");
    let partial = summary(&stopped);
    assert_eq!(partial["status"], "partial", "{partial}");
    assert_eq!(partial["pressure_test_outcome"], "running", "{partial}");
    let o = resume(&stopped, "1");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for file in ["timeseries.csv", "pressure-test.csv"] {
        assert!(
            read(stopped.join(file)) == read(tested.join(file)),
            "{file}: the run stopped during the test differs from the one that never stopped"
        );
    }
}

#[test]
fn no_seal_is_no_test_and_the_openfoam_fluid_refuses_one() {
    let dir = tempfile::tempdir().unwrap();
    // Friction 0 never seals on the CI wedge (cases/sweeps/ci-friction.toml).
    let text = std::fs::read_to_string(case_path("wedge-ci.toml")).unwrap();
    let loose = dir.path().join("loose.toml");
    std::fs::write(
        &loose,
        format!(
            "{}\n{TEST}",
            text.replacen(
                "[particles]",
                "[particles]\nfriction = 0.0\nwall_friction = 0.0",
                1
            )
        ),
    )
    .unwrap();
    let out = dir.path().join("loose");
    run(&loose, &out, &[]);
    let s = summary(&out);
    assert_eq!(s["status"], "complete", "{s}");
    assert_eq!(s["pressure_test_outcome"], "no-seal", "{s}");
    assert!(s["breakdown_pressure_pa"].is_null(), "{s}");
    assert!(read(out.join("run.log")).contains("no seal to test"));

    let refused = dir.path().join("refused");
    let o = bin()
        .args(["run", "--quiet", "--fluid", "openfoam"])
        .arg(case(dir.path(), "of.toml", TEST))
        .arg("--out")
        .arg(&refused)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success());
    assert!(err.contains("`pressure_test.enabled`"), "{err}");
    assert!(!refused.exists(), "nothing written: {}", refused.display());
    // `check --fluid openfoam` says so too.
    let o = bin()
        .args(["check", "--no-estimate", "--fluid", "openfoam"])
        .arg(dir.path().join("of.toml"))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        !o.status.success() && err.contains("`pressure_test.enabled`"),
        "{err}"
    );
}
