//! One writer per folder (issue 30, points 1, 2 and the pid-reuse and double-signal points of
//! 5): every command that writes a run or sweep folder holds its lock, a second writer is
//! refused with the holder named, a sweep's runs die with it, and signals that come twice at
//! once are one request. Each test names the reproduction that failed on b78a3a1. Waits are
//! on output (rows, lock files, summaries), never on a sleep alone.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

mod support;
use support::results::{case_path, fracseal, stderr};
use support::resume::{ci_case, signal, start, summary, wait_for_run};
use support::sweep::{col, csv_rows, sweep_file};

const LOCK: &str = ".fracseal.lock";

fn until(what: &str, timeout_s: u64, done: impl Fn() -> bool) {
    let t = Instant::now();
    while !done() {
        assert!(
            t.elapsed() < Duration::from_secs(timeout_s),
            "timed out waiting for {what}"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
}

fn rows_written(out: &Path, bytes: u64) -> bool {
    std::fs::metadata(out.join("timeseries.csv")).is_ok_and(|m| m.len() > bytes)
}

/// A run of the CI case in `dir/name`, alive and past its first rows.
fn live_run(dir: &Path, name: &str) -> (PathBuf, PathBuf, Child) {
    let case = ci_case(dir, 600.0);
    let out = dir.join(name);
    let mut child = start(&case, &out, "1", &[]);
    wait_for_run(&mut child, &out, "rows", 120, || {
        rows_written(&out, 2_000) && out.join(LOCK).is_file()
    });
    (case, out, child)
}

fn times(out: &Path) -> Vec<f64> {
    let (head, rows) = csv_rows(&out.join("timeseries.csv"));
    let t = col(&head, "time_s");
    rows.iter().map(|r| r[t].parse().unwrap()).collect()
}

/// b78a3a1: `run CASE --out D --overwrite` beside a live run in D deleted its folder and both
/// ended "complete" in a mixed folder; `generate --out D --overwrite` killed it with an XML
/// I/O error. Now both are refused naming the live run's pid, and the live run ends as it
/// would have alone.
#[test]
fn an_overwrite_of_a_live_run_is_refused_and_the_run_goes_on() {
    let dir = tempfile::tempdir().unwrap();
    let (case, out, child) = live_run(dir.path(), "live");
    let pid = child.id().to_string();
    let (c, o) = (case.to_str().unwrap(), out.to_str().unwrap());
    for args in [
        vec!["run", c, "--out", o, "--overwrite", "--quiet"],
        vec!["generate", c, "--out", o, "--overwrite"],
    ] {
        let r = fracseal(&args);
        let err = stderr(&r);
        assert!(!r.status.success(), "{args:?}: {err}");
        assert!(
            err.contains("in use by") && err.contains(&pid),
            "{args:?}: {err}"
        );
        assert!(!err.contains("panicked"), "{err}");
    }
    // The first run was not touched: it is still running, then ends complete.
    let s = summary(&out);
    assert_eq!(s["status"], "running");
    let o = child.wait_with_output().unwrap();
    assert!(o.status.success());
    let s = summary(&out);
    assert_eq!(s["status"], "complete", "{s}");
    let log = std::fs::read_to_string(out.join("run.log")).unwrap();
    assert_eq!(log.matches("complete after").count(), 1, "{log}");
    let t = times(&out);
    assert!(t.windows(2).all(|w| w[1] > w[0]), "time rows out of order");
    assert!(!out.join(LOCK).exists(), "the lock outlived its run");
}

/// b78a3a1: two `run --resume D` at once both ended "complete" with the rows after the
/// checkpoint written twice. Now the second is refused with the first named, and the folder
/// holds one run's rows.
#[test]
fn two_resumes_at_once_one_runs_and_the_other_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let (_, out, child) = live_run(dir.path(), "twice");
    signal(&child, "TERM");
    let o = child.wait_with_output().unwrap();
    assert_eq!(o.status.code(), Some(143));
    assert_eq!(summary(&out)["status"], "partial");
    let resume = || {
        Command::new(env!("CARGO_BIN_EXE_fracseal"))
            .args(["run", "--quiet", "--threads", "1", "--resume"])
            .arg(&out)
            .stderr(Stdio::piped())
            .spawn()
            .unwrap()
    };
    let (a, b) = (resume(), resume());
    let (a, b) = (a.wait_with_output().unwrap(), b.wait_with_output().unwrap());
    let ok = [&a, &b].iter().filter(|o| o.status.success()).count();
    assert_eq!(ok, 1, "{}\n---\n{}", stderr(&a), stderr(&b));
    let refused = if a.status.success() { &b } else { &a };
    let err = stderr(refused);
    assert!(
        err.contains("still running") || err.contains("in use by"),
        "{err}"
    );
    assert!(!err.contains("panicked"), "{err}");
    assert_eq!(summary(&out)["status"], "complete");
    let t = times(&out);
    assert!(
        t.windows(2).all(|w| w[1] > w[0]),
        "rows written twice or out of order"
    );
    let log = std::fs::read_to_string(out.join("run.log")).unwrap();
    assert_eq!(log.matches("complete after").count(), 1, "{log}");
}

/// b78a3a1: a live pid that is not fracseal (pid reuse) blocked a resume and told the user
/// to SIGTERM it. Now the lock names a process by its start time as well: pid 1 with
/// another start time is no holder, and the resume goes on.
#[test]
fn a_reused_pid_does_not_block_a_resume() {
    let dir = tempfile::tempdir().unwrap();
    let (_, out, child) = live_run(dir.path(), "reused");
    signal(&child, "TERM");
    child.wait_with_output().unwrap();
    // As a crash leaves it: "running" with a pid, and a lock naming it, but pid 1 runs
    // since another start time.
    let mut s = summary(&out);
    s["status"] = "running".into();
    s["pid"] = 1.into();
    std::fs::write(out.join("summary.json"), s.to_string()).unwrap();
    let host = std::fs::read_to_string("/proc/sys/kernel/hostname").unwrap();
    let boot = std::fs::read_to_string("/proc/sys/kernel/random/boot_id").unwrap();
    let lock = serde_json::json!({
        "host": host.trim(), "pid": 1, "boot_id": boot.trim(), "start_time": u64::MAX,
        "command": "init", "since_utc": "2026-01-01T00:00:00Z",
    });
    std::fs::write(out.join(LOCK), lock.to_string()).unwrap();
    let o = fracseal(&["run", "--quiet", "--resume", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(summary(&out)["status"], "complete");
}

/// b78a3a1: two SIGTERMs 1 ms apart ended the run at once: "running" with a dead pid, a
/// checkpoint.tmp, nothing in run.log, no checkpoint to resume. Now quick repeats are one
/// request: the run ends partial with its checkpoint, and resumes.
#[test]
fn two_quick_sigterms_to_a_run_end_it_partial_and_resumable() {
    let dir = tempfile::tempdir().unwrap();
    let (_, out, child) = live_run(dir.path(), "double");
    let pid = child.id() as i32;
    // SAFETY: signalling our own child.
    unsafe {
        libc::kill(pid, libc::SIGTERM);
        std::thread::sleep(Duration::from_millis(1));
        libc::kill(pid, libc::SIGTERM);
    }
    let o = child.wait_with_output().unwrap();
    assert_eq!(o.status.code(), Some(143));
    let s = summary(&out);
    assert_eq!(s["status"], "partial", "{s}");
    assert!(s["reason"].as_str().unwrap().contains("SIGTERM"), "{s}");
    assert!(out.join("checkpoint/manifest.json").is_file());
    assert!(!out.join("checkpoint.tmp").exists());
    let o = fracseal(&["run", "--quiet", "--resume", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
}

/// A sweep of two runs of a few seconds each, one at a time, started in `dir/out`; returns
/// the sweep, its folder and the first run's folder once that run has written rows.
fn live_sweep(dir: &Path) -> (PathBuf, PathBuf, PathBuf, Child) {
    let file = sweep_file(
        dir,
        "[vary]\n\"particles.poisson_ratio\" = [0.2, 0.3]\n[set]\n\"time.fracture_volumes\" = 3.0\n",
    );
    let out = dir.join("out");
    let child = Command::new(env!("CARGO_BIN_EXE_fracseal"))
        .args(["sweep", file.to_str().unwrap(), "--out"])
        .arg(&out)
        .args(["--jobs", "1", "--threads", "1"])
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let first = out.join("runs/poisson_ratio-0.2-seed-1");
    until("the sweep's first rows", 120, || {
        rows_written(&first, 400) && first.join(LOCK).is_file()
    });
    (file, out, first, child)
}

/// The pid in the lock file of `folder`.
fn lock_pid(folder: &Path) -> i32 {
    let l: serde_json::Value =
        serde_json::from_slice(&std::fs::read(folder.join(LOCK)).unwrap()).unwrap();
    l["pid"].as_i64().unwrap() as i32
}

fn alive(pid: i32) -> bool {
    // SAFETY: signal 0 only checks that the process exists.
    Path::new(&format!("/proc/{pid}")).exists() && unsafe { libc::kill(pid, 0) } == 0
}

/// b78a3a1: `run --overwrite` on a folder whose sweep was live broke the sweep. Now the
/// sweep folder and each live run in it are refused.
#[test]
fn an_overwrite_of_a_live_sweep_or_of_its_running_run_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let (_, out, first, child) = live_sweep(dir.path());
    let ci = case_path("wedge-ci.toml");
    for target in [&out, &first] {
        let r = fracseal(&[
            "run",
            ci.to_str().unwrap(),
            "--out",
            target.to_str().unwrap(),
            "--overwrite",
            "--quiet",
        ]);
        let err = stderr(&r);
        assert!(!r.status.success(), "{}: {err}", target.display());
        assert!(err.contains("in use by"), "{}: {err}", target.display());
    }
    let o = fracseal(&["sweep", "collect", out.to_str().unwrap()]);
    assert!(stderr(&o).contains("a sweep is running"), "{}", stderr(&o));
    let o = child.wait_with_output().unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let (head, rows) = csv_rows(&out.join("sweep.csv"));
    assert!(rows.iter().all(|r| r[col(&head, "status")] == "complete"));
}

/// b78a3a1: SIGKILL of `fracseal sweep` left its running child alive (its own process group,
/// ppid 1), and the rerun started a second copy of the same run. Now the run gets SIGTERM
/// when the sweep dies (a checkpoint, then partial), and the rerun resumes it to the end.
#[test]
fn a_sigkilled_sweep_takes_its_running_run_with_it_and_a_rerun_finishes() {
    let dir = tempfile::tempdir().unwrap();
    let (file, out, first, mut child) = live_sweep(dir.path());
    let run_pid = lock_pid(&first);
    child.kill().unwrap();
    child.wait().unwrap();
    until("the run to end after its sweep died", 60, || {
        !alive(run_pid)
    });
    let s = summary(&first);
    assert_eq!(s["status"], "partial", "{s}");
    assert!(s["reason"].as_str().unwrap().contains("SIGTERM"), "{s}");
    assert!(!first.join(LOCK).exists());
    let o = support::sweep::run_sweep(&file, &out);
    assert!(o.status.success(), "{}", stderr(&o));
    let (head, rows) = csv_rows(&out.join("sweep.csv"));
    assert!(
        rows.iter().all(|r| r[col(&head, "status")] == "complete"),
        "{rows:?}"
    );
    let s = summary(&first);
    assert!(
        s["resumed_at_steps"]
            .as_array()
            .is_some_and(|a| a.len() == 1),
        "the rerun did not resume the killed run: {s}"
    );
}

/// b78a3a1: two SIGTERMs 3 ms apart ended the sweep at once with no tables, and never
/// reached the child, which ran on to "complete". Now every signal goes on to the run, the
/// sweep waits for it and writes its tables.
#[test]
fn two_quick_sigterms_to_a_sweep_stop_its_run_and_write_the_tables() {
    let dir = tempfile::tempdir().unwrap();
    let (_, out, first, child) = live_sweep(dir.path());
    let run_pid = lock_pid(&first);
    // SAFETY: signalling our own child.
    unsafe {
        libc::kill(child.id() as i32, libc::SIGTERM);
        std::thread::sleep(Duration::from_millis(3));
        libc::kill(child.id() as i32, libc::SIGTERM);
    }
    let o = child.wait_with_output().unwrap();
    assert_eq!(o.status.code(), Some(143), "{}", stderr(&o));
    assert!(!alive(run_pid), "the run outlived its sweep");
    let s = summary(&first);
    assert_eq!(s["status"], "partial", "{s}");
    let (head, rows) = csv_rows(&out.join("sweep.csv"));
    let status: Vec<&str> = rows
        .iter()
        .map(|r| r[col(&head, "status")].as_str())
        .collect();
    assert_eq!(status, ["partial", "not run"]);
    assert!(!out.join(LOCK).exists());
}

/// A bug (a panic in the run loop, through the fault hook `FRACSEAL_FAULT_PANIC_AT_STEP`)
/// leaves the folder partial with the panic named, not "running", and its lock released
/// (issue 30's note: seen once with the first sleeping bug).
#[test]
fn a_panic_ends_the_run_partial_with_its_message() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("panicked");
    let o = support::results::bin()
        .args(["run", "--quiet", "--threads", "1", "--out"])
        .arg(&out)
        .arg(case_path("wedge-ci.toml"))
        .env("FRACSEAL_FAULT_PANIC_AT_STEP", "40")
        .output()
        .unwrap();
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("internal error"), "{err}");
    let s = summary(&out);
    assert_eq!(s["status"], "partial", "{s}");
    let reason = s["reason"].as_str().unwrap();
    assert!(
        reason.contains("internal error") && reason.contains("coupling step 40"),
        "{reason}"
    );
    let log = std::fs::read_to_string(out.join("run.log")).unwrap();
    assert!(
        log.lines().last().unwrap().contains("internal error"),
        "{log}"
    );
    assert!(!out.join(LOCK).exists(), "the lock outlived the panic");
}
