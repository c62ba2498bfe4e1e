//! Sleeping on whole coupled runs (issue 29), on the CI case: wedge walls, drag, insertion at
//! the inlet, removal past the outlet. At a sleep speed loose enough (3e-2 m/s) that some
//! particles sleep and wake in a seal that never comes to rest:
//! - on the native DEM's parallel path (`FRACSEAL_PARALLEL_MIN=0`: the CI case holds fewer
//!   particles than the default threshold), the same timeseries.csv and particle snapshots,
//!   byte for byte, on one thread and on two, sleeping off and on (point 5);
//! - a run extended from its final checkpoint with sleeping on writes the timeseries.csv of
//!   the run given the end from the start;
//! - thresholds that never trigger give the run without sleeping, byte for byte.

use std::path::Path;

mod support;
use support::results::{bin, case_path};

fn run(out: &Path, threads: &str, sleep: bool) -> serde_json::Value {
    run_with(
        out,
        threads,
        &[
            &format!("particles.sleep={sleep}"),
            "particles.sleep_speed=3e-2",
        ],
    )
}

fn run_with(out: &Path, threads: &str, set: &[&str]) -> serde_json::Value {
    let mut cmd = bin();
    cmd.env("FRACSEAL_PARALLEL_MIN", "0")
        .args(["run", "--quiet", "--threads", threads, "--out"])
        .arg(out)
        .arg(case_path("wedge-ci.toml"));
    for s in set {
        cmd.args(["--set", s]);
    }
    let o = cmd.output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    serde_json::from_slice(&std::fs::read(out.join("summary.json")).unwrap()).unwrap()
}

fn same_files(a: &Path, b: &Path) {
    let mut names = vec!["timeseries.csv".to_string()];
    for e in std::fs::read_dir(a.join("vtk")).unwrap() {
        let name = e.unwrap().file_name().to_string_lossy().into_owned();
        if name.starts_with("particles_") {
            names.push(format!("vtk/{name}"));
        }
    }
    assert!(names.len() > 3, "{names:?}");
    for n in &names {
        let (x, y) = (
            std::fs::read(a.join(n)).unwrap(),
            std::fs::read(b.join(n)).unwrap(),
        );
        assert!(x == y, "{n} differs between one thread and two");
    }
}

#[test]
fn a_coupled_run_is_bitwise_the_same_on_one_thread_and_two_sleeping_off_and_on() {
    let dir = tempfile::tempdir().unwrap();
    for sleep in [false, true] {
        let one = dir.path().join(format!("one-{sleep}"));
        let two = dir.path().join(format!("two-{sleep}"));
        let s = run(&one, "1", sleep);
        run(&two, "2", sleep);
        assert!(s["particles_removed"].as_u64().unwrap() > 0, "no removal");
        if sleep {
            let share = s["particle_steps_asleep_fraction"].as_f64().unwrap();
            println!("asleep: {:.2} % of the particle-steps", 100.0 * share);
            assert!(share > 1e-3, "nothing slept: {share}");
        }
        same_files(&one, &two);
    }
}

fn timeseries(dir: &Path) -> Vec<u8> {
    std::fs::read(dir.join("timeseries.csv")).unwrap()
}

#[test]
fn an_extended_sleeping_run_is_the_run_given_its_end_from_the_start() {
    let dir = tempfile::tempdir().unwrap();
    let (whole, part) = (dir.path().join("whole"), dir.path().join("part"));
    let s = run(&whole, "1", true);
    assert!(s["particle_steps_asleep_fraction"].as_f64().unwrap() > 1e-3);
    run_with(
        &part,
        "2",
        &[
            "particles.sleep=true",
            "particles.sleep_speed=3e-2",
            "time.fracture_volumes=5.5",
        ],
    );
    let o = bin()
        .args(["run", "--quiet", "--threads", "1", "--resume"])
        .arg(&part)
        .args(["--fracture-volumes", "6"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(
        timeseries(&whole) == timeseries(&part),
        "the extended run differs"
    );
}

#[test]
fn thresholds_that_never_trigger_give_the_run_without_sleeping() {
    let dir = tempfile::tempdir().unwrap();
    let (off, never) = (dir.path().join("off"), dir.path().join("never"));
    run_with(&off, "1", &["particles.sleep=false"]);
    let s = run_with(
        &never,
        "1",
        &["particles.sleep=true", "particles.sleep_speed=0"],
    );
    assert_eq!(s["sleep"], serde_json::json!(true));
    assert_eq!(s["particle_steps_asleep_fraction"], serde_json::json!(0.0));
    // Every column but the last, particles_asleep: empty without sleeping, 0 here.
    let cut = |b: Vec<u8>| -> Vec<String> {
        let text = String::from_utf8(b).unwrap();
        text.lines()
            .map(|l| l.rsplit_once(',').unwrap().0.to_string())
            .collect()
    };
    let never_rows = cut(timeseries(&never));
    assert!(cut(timeseries(&off)) == never_rows);
    assert!(String::from_utf8(timeseries(&never))
        .unwrap()
        .lines()
        .skip(1)
        .all(|l| l.ends_with(",0")));
}

#[test]
fn a_resume_changes_only_the_sleep_keys_and_records_them() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run");
    run_with(&out, "1", &["time.fracture_volumes=0.3"]);
    let case_before = std::fs::read(out.join("case.toml")).unwrap();
    let resume = |set: &str| {
        bin()
            .args(["run", "--quiet", "--resume"])
            .arg(&out)
            .args(["--fracture-volumes", "0.4", "--set", set])
            .output()
            .unwrap()
    };
    let o = resume("particles.friction=0.2");
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success());
    assert!(
        err.contains("particles.friction") && err.contains("particles.sleep"),
        "{err}"
    );
    assert_eq!(std::fs::read(out.join("case.toml")).unwrap(), case_before);
    let o = resume("particles.sleep=true");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let s: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("summary.json")).unwrap()).unwrap();
    let c = &s["changed_on_resume"][0];
    assert_eq!(c["key"], "particles.sleep");
    assert_eq!(
        (c["from"].as_str(), c["to"].as_str()),
        (Some("false"), Some("true"))
    );
    assert_eq!(s["sleep"], serde_json::json!(true));
    let case = String::from_utf8(std::fs::read(out.join("case.toml")).unwrap()).unwrap();
    assert!(case.contains("sleep = true"));
}
