//! Runs stopped and resumed (`fracseal run --resume DIR`), for tests/run_resume.rs and the
//! external pairs' resume tests: the CI case with a checkpoint interval, starting, signalling
//! and resuming the binary, and the comparison of a resumed run with one that never stopped.

use super::results::{bin, case_path};
use std::path::{Path, PathBuf};
use std::process::{Child, Command};
use std::time::{Duration, Instant};

/// The CI case with a checkpoint every `interval` s of wall time.
pub fn ci_case(dir: &Path, interval: f64) -> PathBuf {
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

/// Start `fracseal run CASE --out OUT --threads T` with the backend flags `backends`; its
/// stderr goes to `OUT.stderr` beside the folder ([`wait_for_run`] shows it).
pub fn start(case: &Path, out: &Path, threads: &str, backends: &[&str]) -> Child {
    let err = std::fs::File::create(out.with_extension("stderr")).unwrap();
    bin()
        .args(["run", "--quiet", "--threads", threads])
        .args(backends)
        .arg("--out")
        .arg(out)
        .arg(case)
        .stderr(err)
        .spawn()
        .unwrap()
}

/// Wait until `done`, failing at once (with its stderr) if the run `child` writing `out`
/// ends first.
pub fn wait_for_run(
    child: &mut Child,
    out: &Path,
    what: &str,
    timeout_s: u64,
    done: impl Fn() -> bool,
) {
    let t = Instant::now();
    while !done() {
        if let Ok(Some(status)) = child.try_wait() {
            let err = std::fs::read_to_string(out.with_extension("stderr")).unwrap_or_default();
            panic!("the run ended ({status}) before {what}:\n{err}");
        }
        assert!(
            t.elapsed() < Duration::from_secs(timeout_s),
            "timed out waiting for {what}"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
}

pub fn signal(child: &Child, name: &str) {
    let ok = Command::new("kill")
        .arg(format!("-{name}"))
        .arg(child.id().to_string())
        .status()
        .unwrap();
    assert!(ok.success());
}

pub fn summary(out: &Path) -> serde_json::Value {
    serde_json::from_slice(&std::fs::read(out.join("summary.json")).unwrap()).unwrap()
}

pub fn checkpoint_step(out: &Path) -> u64 {
    let m: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("checkpoint/manifest.json")).unwrap())
            .unwrap();
    m["coupling_steps"].as_u64().unwrap()
}

pub fn resume(out: &Path, threads: &str) -> std::process::Output {
    bin()
        .args(["run", "--quiet", "--threads", threads, "--resume"])
        .arg(out)
        .output()
        .unwrap()
}

/// A complete run's folder holds its final checkpoint (the one a larger end volume goes on
/// from), and only that.
pub fn assert_final_checkpoint(out: &Path) {
    let path = out.join("checkpoint/manifest.json");
    let m: serde_json::Value = serde_json::from_slice(
        &std::fs::read(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display())),
    )
    .unwrap();
    assert_eq!(m["final_step"], true, "{}: {m}", path.display());
    for stale in ["checkpoint.tmp", "checkpoint.old"] {
        assert!(
            !out.join(stale).exists(),
            "{stale} left in {}",
            out.display()
        );
    }
}

/// The resumed run in `out` equals `reference`, the run that never stopped: timeseries.csv
/// and the particle snapshots byte for byte, the figures, and the summary apart from the
/// volatile keys.
pub fn assert_same_as_reference(out: &Path, reference: &Path) {
    assert_same_outputs(
        out,
        reference,
        &["flow.svg", "side-view.svg", "vtk/particles.pvd"],
    );
}

/// [`assert_same_as_reference`] comparing only the figures and files `files` besides the
/// time series, the snapshots and the summary.
pub fn assert_same_outputs(out: &Path, reference: &Path, files: &[&str]) {
    let a = std::fs::read(out.join("timeseries.csv")).unwrap();
    let b = std::fs::read(reference.join("timeseries.csv")).unwrap();
    assert!(
        a == b,
        "timeseries.csv of the resumed run differs ({} vs {} bytes)",
        a.len(),
        b.len()
    );
    for file in files {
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
    assert_final_checkpoint(out);
}
