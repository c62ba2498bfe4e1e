//! A coupled run on the external pair that is stopped (SIGSTOP: a batch system's suspend, a
//! suspended machine) for longer than its timeout, and then goes on (SIGCONT), finishes: the
//! waits on OpenFOAM and LIGGGHTS do not count the time fracseal was stopped
//! (`external::Deadline`). Before, the step it was in failed at once on SIGCONT with "did not
//! finish the run within N s".

mod support;

use std::path::Path;
use std::process::Command;
use std::time::{Duration, Instant};
use support::wait::{process_state, wait_until};

fn signal(pid: u32, sig: &str) {
    let ok = Command::new("kill")
        .args([sig, &pid.to_string()])
        .status()
        .unwrap();
    assert!(ok.success(), "kill {sig} {pid}");
}

#[test]
fn a_run_stopped_longer_than_its_timeout_goes_on() {
    support::liggghts::require_liggghts();
    support::openfoam::require_openfoam();
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run");
    let case = Path::new(env!("CARGO_MANIFEST_DIR")).join("cases/wedge-ci.toml");
    let timeout_s = 3.0;
    let mut run = Command::new(env!("CARGO_BIN_EXE_fracseal"))
        .arg("run")
        .arg(&case)
        .arg("--out")
        .arg(&out)
        .args(["--fluid", "openfoam", "--particles", "liggghts", "--quiet"])
        .args(["--set", &format!("external.timeout_s={timeout_s}")])
        // 10,000 DEM steps per coupling step: LIGGGHTS works for most of each step, so the
        // stop finds fracseal waiting for it.
        .args(["--set", "time.dem_step=1e-9"])
        .args(["--set", "time.fracture_volumes=0.05"])
        .spawn()
        .unwrap();
    // Wait for the coupling to run (a few rows of the time series).
    let csv = out.join("timeseries.csv");
    let started = Instant::now();
    while std::fs::read_to_string(&csv).map_or(0, |t| t.lines().count()) < 4 {
        assert!(
            run.try_wait().unwrap().is_none(),
            "the run ended before it was stopped"
        );
        assert!(started.elapsed() < Duration::from_secs(120), "no coupling");
        std::thread::sleep(Duration::from_millis(50));
    }
    // Stop fracseal and the programs it drives, longer than the timeout; fracseal goes on
    // first, the worst order (it checks its waits before the programs can answer).
    let pid = run.id();
    let kids = support::children(pid, None);
    assert!(kids.len() >= 2, "LIGGGHTS and fracsealFoam: {kids:?}");
    signal(pid, "-STOP");
    for &k in &kids {
        signal(k, "-STOP");
    }
    // The stop is timed from when all of them show as stopped.
    for &p in std::iter::once(&pid).chain(&kids) {
        wait_until(
            &format!("process {p} to show as stopped"),
            Duration::from_secs(30),
            || process_state(p) == Some('T'),
        );
    }
    // How long they stay stopped is what the test is about: longer than the timeout.
    std::thread::sleep(Duration::from_secs_f64(2.5 * timeout_s));
    signal(pid, "-CONT");
    wait_until(
        "fracseal to show as running again",
        Duration::from_secs(30),
        || process_state(pid) != Some('T'),
    );
    // A moment for fracseal alone, the programs still stopped: it checks its waits first.
    std::thread::sleep(Duration::from_millis(300));
    for &k in &kids {
        signal(k, "-CONT");
    }
    let status = run.wait().unwrap();
    let log = std::fs::read_to_string(out.join("run.log")).unwrap_or_default();
    assert!(status.success(), "the run failed after SIGCONT:\n{log}");
    let summary: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["status"], "complete", "{summary}");
}
