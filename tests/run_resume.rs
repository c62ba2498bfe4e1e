//! Checkpoints and `fracseal run --resume DIR` on the native pair (issue 14, point 1): a run
//! stopped by SIGKILL at a random moment after a checkpoint, or by SIGINT, SIGTERM or SIGHUP,
//! and resumed (on another thread count) gives the timeseries.csv of the run that never
//! stopped, byte for byte, the same VTK particle snapshots and figures, and the same
//! summary.json apart from the volatile keys (`fracseal::run::results::VOLATILE_KEYS`). A run
//! stopped during its start-up has nothing to resume and says so; a resume that cannot be
//! honest (a complete run, a changed case) is refused and changes nothing.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::OnceLock;
use std::time::{Duration, Instant};

mod support;
use support::results::{bin, case_path};

/// The CI case with a checkpoint every `interval` s of wall time.
fn ci_case(dir: &Path, interval: f64) -> PathBuf {
    let text = std::fs::read_to_string(case_path("wedge-ci.toml")).unwrap();
    let text = text.replacen(
        "[output]",
        &format!("[output]\ncheckpoint_interval = {interval}"),
        1,
    );
    let path = dir.join(format!("ci-{interval}.toml"));
    std::fs::write(&path, text).unwrap();
    path
}

/// The uninterrupted run of the CI case (checkpoints every 0.5 s), made once for this file.
fn reference() -> &'static Path {
    static REF: OnceLock<(tempfile::TempDir, PathBuf)> = OnceLock::new();
    &REF.get_or_init(|| {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("reference");
        let case = ci_case(dir.path(), 0.5);
        let o = bin()
            .args(["run", "--quiet", "--threads", "2", "--out"])
            .arg(&out)
            .arg(&case)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        assert!(
            !out.join("checkpoint").exists(),
            "a complete run keeps no checkpoint"
        );
        (dir, out)
    })
    .1
}

fn start(case: &Path, out: &Path, threads: &str) -> Child {
    bin()
        .args(["run", "--quiet", "--threads", threads, "--out"])
        .arg(out)
        .arg(case)
        .stderr(Stdio::null())
        .spawn()
        .unwrap()
}

fn wait_for(what: &str, timeout_s: u64, done: impl Fn() -> bool) {
    let t = Instant::now();
    while !done() {
        assert!(
            t.elapsed() < Duration::from_secs(timeout_s),
            "timed out waiting for {what}"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
}

fn signal(child: &Child, name: &str) {
    let ok = Command::new("kill")
        .arg(format!("-{name}"))
        .arg(child.id().to_string())
        .status()
        .unwrap();
    assert!(ok.success());
}

fn summary(out: &Path) -> serde_json::Value {
    serde_json::from_slice(&std::fs::read(out.join("summary.json")).unwrap()).unwrap()
}

fn checkpoint_step(out: &Path) -> u64 {
    let m: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("checkpoint/manifest.json")).unwrap())
            .unwrap();
    m["coupling_steps"].as_u64().unwrap()
}

fn resume(out: &Path, threads: &str) -> std::process::Output {
    bin()
        .args(["run", "--quiet", "--threads", threads, "--resume"])
        .arg(out)
        .output()
        .unwrap()
}

/// The resumed run in `out` equals the reference: timeseries.csv and the particle snapshots
/// byte for byte, the figures, and the summary apart from the volatile keys.
fn assert_same_as_reference(out: &Path) {
    let reference = reference();
    let a = std::fs::read(out.join("timeseries.csv")).unwrap();
    let b = std::fs::read(reference.join("timeseries.csv")).unwrap();
    assert!(
        a == b,
        "timeseries.csv of the resumed run differs ({} vs {} bytes)",
        a.len(),
        b.len()
    );
    for file in ["flow.svg", "side-view.svg", "vtk/particles.pvd"] {
        assert!(
            std::fs::read(out.join(file)).unwrap() == std::fs::read(reference.join(file)).unwrap(),
            "{file} differs"
        );
    }
    let snapshots: Vec<_> = std::fs::read_dir(reference.join("vtk"))
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .filter(|n| n.to_string_lossy().starts_with("particles_"))
        .collect();
    assert!(snapshots.len() >= 3);
    for name in &snapshots {
        assert!(
            std::fs::read(out.join("vtk").join(name)).unwrap()
                == std::fs::read(reference.join("vtk").join(name)).unwrap(),
            "vtk/{} differs",
            name.to_string_lossy()
        );
    }
    let (s, r) = (summary(out), summary(reference));
    let volatile = fracseal::run::results::VOLATILE_KEYS;
    let (s, r) = (s.as_object().unwrap(), r.as_object().unwrap());
    for key in s.keys().chain(r.keys()) {
        if !volatile.contains(&key.as_str()) {
            assert_eq!(s.get(key), r.get(key), "summary.json key {key}");
        }
    }
    assert_eq!(s["status"], "complete");
    assert!(s.contains_key("resumed_at_steps"));
    for k in s.keys() {
        assert!(
            !fracseal::run::outputs::lookup(k).is_empty(),
            "summary.json key `{k}` is undocumented"
        );
    }
    assert!(!out.join("checkpoint").exists());
}

#[test]
fn sigkill_after_a_checkpoint_then_resume_is_byte_identical() {
    let _ = reference();
    let dir = tempfile::tempdir().unwrap();
    let case = ci_case(dir.path(), 0.5);
    let out = dir.path().join("killed");
    let mut child = start(&case, &out, "1");
    wait_for("the first checkpoint", 120, || {
        out.join("checkpoint/manifest.json").is_file()
    });
    // A random moment after it (the clock's nanoseconds), so the kill lands anywhere in a
    // step, a row or a checkpoint.
    let nanos = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .unwrap()
        .subsec_nanos();
    std::thread::sleep(Duration::from_millis(200 + u64::from(nanos % 1500)));
    child.kill().unwrap();
    child.wait().unwrap();
    assert_eq!(
        summary(&out)["status"],
        "running",
        "SIGKILL leaves the summary as it was"
    );
    let step = checkpoint_step(&out);
    assert!(step > 0);
    // Resumed on another thread count.
    let o = resume(&out, "2");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let log = std::fs::read_to_string(out.join("run.log")).unwrap();
    assert!(
        log.contains(&format!("checkpoint at coupling step {step}")),
        "{log}"
    );
    assert_same_as_reference(&out);
}

/// SIGINT, SIGTERM or SIGHUP: the run ends partial with a checkpoint of the step it stopped
/// at and says how to resume; the resume equals the run that never stopped. `late`: after
/// periodic checkpoints; otherwise before the first one is due (the signal's own checkpoint
/// is then the only one).
fn signal_then_resume(name: &str, number: i32, late: bool) {
    let _ = reference();
    let dir = tempfile::tempdir().unwrap();
    let case = ci_case(dir.path(), if late { 0.3 } else { 600.0 });
    let out = dir.path().join(name);
    let mut child = start(&case, &out, "2");
    if late {
        wait_for("a periodic checkpoint", 120, || {
            out.join("checkpoint/manifest.json").is_file()
        });
        std::thread::sleep(Duration::from_millis(700));
    } else {
        wait_for("rows", 120, || {
            std::fs::metadata(out.join("timeseries.csv")).is_ok_and(|m| m.len() > 20_000)
        });
        assert!(!out.join("checkpoint").exists());
    }
    signal(&child, name);
    let status = child.wait().unwrap();
    assert_eq!(status.code(), Some(128 + number), "exit 128 + SIG{name}");
    let s = summary(&out);
    assert_eq!(s["status"], "partial");
    assert_eq!(s["reason"], format!("interrupted (SIG{name})"));
    let note = s["resume"]
        .as_str()
        .expect("the summary says how to resume");
    assert!(note.contains("--resume"), "{note}");
    let step = checkpoint_step(&out);
    assert_eq!(
        s["coupling_steps"].as_u64(),
        Some(step),
        "the checkpoint is of the step the run stopped at"
    );
    let o = resume(&out, "1");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_same_as_reference(&out);
}

#[test]
fn sigint_early_then_resume_is_byte_identical() {
    signal_then_resume("INT", 2, false);
}

#[test]
fn sigint_late_then_resume_is_byte_identical() {
    signal_then_resume("INT", 2, true);
}

#[test]
fn sigterm_then_resume_is_byte_identical() {
    signal_then_resume("TERM", 15, true);
}

#[test]
fn sighup_then_resume_is_byte_identical() {
    signal_then_resume("HUP", 1, false);
}

/// SIGINT during the single-phase start-up (a fine mesh makes it last): partial, no
/// checkpoint, and `--resume` says there is nothing to resume from.
#[test]
fn sigint_during_the_start_up_leaves_nothing_to_resume() {
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(case_path("wedge-baseline.toml")).unwrap();
    let text = text
        .replacen("nx = 50", "nx = 400", 1)
        .replacen("nz = 13", "nz = 104", 1);
    let case = dir.path().join("fine.toml");
    std::fs::write(&case, text).unwrap();
    let out = dir.path().join("fine");
    let mut child = start(&case, &out, "1");
    wait_for("the results folder", 60, || {
        out.join("summary.json").is_file()
    });
    std::thread::sleep(Duration::from_millis(300));
    let log = std::fs::read_to_string(out.join("run.log")).unwrap();
    assert!(
        !log.contains("coupling starts"),
        "the start-up was too short"
    );
    signal(&child, "INT");
    assert_eq!(child.wait().unwrap().code(), Some(130));
    let s = summary(&out);
    assert_eq!(s["reason"], "interrupted (SIGINT) during the start-up");
    assert!(!out.join("checkpoint").exists());
    let o = resume(&out, "1");
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("no checkpoint"), "{err}");
}

/// A resume that cannot be honest is refused with a clear error and changes nothing: a
/// complete run, a folder whose case.toml changed since the checkpoint, a folder that is no
/// run, and a case file given beside --resume.
#[test]
fn resume_refuses_what_it_cannot_continue() {
    let dir = tempfile::tempdir().unwrap();
    // Complete.
    let o = resume(reference(), "1");
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("is complete: nothing to resume"), "{err}");
    // Not a run.
    let o = resume(dir.path(), "1");
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("not the results folder of a run"), "{err}");
    // The case changed after the checkpoint.
    let case = ci_case(dir.path(), 600.0);
    let out = dir.path().join("changed");
    let mut child = start(&case, &out, "2");
    wait_for("rows", 120, || {
        std::fs::metadata(out.join("timeseries.csv")).is_ok_and(|m| m.len() > 5_000)
    });
    signal(&child, "TERM");
    child.wait().unwrap();
    assert!(out.join("checkpoint/manifest.json").is_file());
    let toml = std::fs::read_to_string(out.join("case.toml")).unwrap();
    let changed: String = toml
        .lines()
        .map(|l| match l.starts_with("friction =") {
            true => "friction = 0.3\n".to_string(),
            false => format!("{l}\n"),
        })
        .collect();
    assert_ne!(toml, changed);
    std::fs::write(out.join("case.toml"), changed).unwrap();
    let csv = std::fs::read(out.join("timeseries.csv")).unwrap();
    let o = resume(&out, "1");
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("the case was changed since"), "{err}");
    assert_eq!(std::fs::read(out.join("timeseries.csv")).unwrap(), csv);
    assert_eq!(summary(&out)["status"], "partial");
    // A case file beside --resume.
    let o = bin()
        .args(["run", "--resume"])
        .arg(&out)
        .arg(&case)
        .output()
        .unwrap();
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("cannot be used with"), "{err}");
}
