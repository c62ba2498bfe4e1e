//! A full disk told truthfully (issue 30, point 3). b78a3a1 on a 3 MB tmpfs: exit 1 with
//! `BackendError(DrawingError(Os { code: 28 ...}))` naming no file, run.log ending "complete
//! after 4893 coupling steps" while summary.json said "running", side-view.svg torn
//! mid-element (written in place), a failed checkpoint retried at every coupling step (23
//! warnings), a 0-byte `.flow.svg.tmp` left. Now every result is written whole through a
//! temporary file, a failure to write ends the run partial with the file named (in
//! summary.json and run.log where the disk allows), a failed checkpoint waits for the next
//! interval, and nothing temporary is left.
//!
//! The disk fills through the io module's fault hook (`FRACSEAL_FAULT_DISK_FULL_AFTER`: a
//! write that does not fit in what is left of N bytes fails with ENOSPC), so no root is
//! needed; once more on a real 2 MB tmpfs where the tests run as root (CI does).

use std::path::{Path, PathBuf};
use std::process::Output;

mod support;
use support::results::{bin, case_path, stderr};

fn run_with(out: &Path, budget: Option<u64>, case: &Path) -> Output {
    let mut cmd = bin();
    cmd.args(["run", "--quiet", "--threads", "1", "--out"])
        .arg(out)
        .arg(case);
    if let Some(b) = budget {
        cmd.env("FRACSEAL_FAULT_DISK_FULL_AFTER", b.to_string());
    }
    cmd.output().unwrap()
}

fn files(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    for e in std::fs::read_dir(dir).into_iter().flatten().flatten() {
        let p = e.path();
        if p.is_dir() {
            out.extend(files(&p));
        }
        out.push(p);
    }
    out
}

fn bytes(dir: &Path) -> u64 {
    files(dir)
        .iter()
        .filter(|p| p.is_file())
        .map(|p| std::fs::metadata(p).unwrap().len())
        .sum()
}

/// What a run stopped by a full disk must leave: a non-zero exit and an error naming a file
/// of the folder and the disk; no "complete" anywhere; the summary (where one could be
/// written) partial with the file named; figures whole or absent; nothing temporary.
fn assert_truthful(out: &Path, o: &Output, label: &str) {
    let err = stderr(o);
    assert_eq!(o.status.code(), Some(1), "{label}: {err}");
    assert!(!err.contains("panicked"), "{label}: {err}");
    assert!(
        err.contains("No space left on device"),
        "{label}: no plain reason: {err}"
    );
    assert!(
        err.contains(&format!("cannot write {}", out.display())),
        "{label}: no file named: {err}"
    );
    assert!(
        !err.contains("Os {") && !err.contains("DrawingError"),
        "{label}: {err}"
    );
    if let Ok(text) = std::fs::read_to_string(out.join("summary.json")) {
        let s: serde_json::Value = serde_json::from_str(&text).unwrap();
        assert_ne!(s["status"], "complete", "{label}");
        if s["status"] == "partial" {
            let r = s["reason"].as_str().unwrap();
            assert!(
                r.contains("No space left on device") && r.contains("cannot write"),
                "{label}: {r}"
            );
        }
    }
    let log = std::fs::read_to_string(out.join("run.log")).unwrap_or_default();
    assert!(!log.contains("complete after"), "{label}: {log}");
    for p in files(out) {
        let name = p.file_name().unwrap().to_string_lossy().into_owned();
        assert!(
            !(name.starts_with('.') && name.ends_with(".tmp")) && name != "checkpoint.tmp",
            "{label}: {} left",
            p.display()
        );
        if name.ends_with(".svg") {
            let svg = std::fs::read_to_string(&p).unwrap();
            assert!(svg.trim_end().ends_with("</svg>"), "{label}: {name} torn");
        }
    }
}

#[test]
fn a_disk_that_fills_at_any_point_ends_the_run_partial_with_the_file_named() {
    let dir = tempfile::tempdir().unwrap();
    let ci = case_path("wedge-ci.toml");
    let reference = dir.path().join("reference");
    assert!(run_with(&reference, None, &ci).status.success());
    let total = bytes(&reference);
    let side = std::fs::metadata(reference.join("side-view.svg"))
        .unwrap()
        .len();
    // While the folder is made, during the run (rows and snapshots), at the final
    // checkpoint, and at the figures only (the summary still fits).
    for budget in [3_000, total / 8, total / 2, total - side / 2] {
        let out = dir.path().join(format!("full-{budget}"));
        let o = run_with(&out, Some(budget), &ci);
        assert_truthful(&out, &o, &format!("{budget} of {total} bytes"));
    }
    // At the figures only: the summary fits, and says partial with the figure named.
    let out = dir.path().join(format!("full-{}", total - side / 2));
    let s: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(s["status"], "partial");
    assert!(s["reason"].as_str().unwrap().contains(".svg"), "{s}");
    let log = std::fs::read_to_string(out.join("run.log")).unwrap();
    assert!(log.lines().last().unwrap().contains("partial: "), "{log}");
}

/// With a checkpoint every 0.2 s and room for rows but not for checkpoints, a failed
/// checkpoint is tried again at the next interval: at most one warning per interval of the
/// run's wall time (b78a3a1 warned at every coupling step).
#[test]
fn a_failed_checkpoint_waits_for_the_next_interval() {
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(case_path("wedge-ci.toml")).unwrap();
    let case = dir.path().join("ci.toml");
    std::fs::write(
        &case,
        text.replace("vtk_interval = 0.005", "vtk_interval = 1.0")
            .replacen("[output]", "[output]\ncheckpoint_interval = 0.2", 1),
    )
    .unwrap();
    let out = dir.path().join("full");
    // Room for the folder and its rows (no snapshots but the first); not for a second
    // 0.8 MB checkpoint.
    let o = run_with(&out, Some(1_200_000), &case);
    let err = stderr(&o);
    let warnings = err.matches("warning: writing the checkpoint").count();
    assert!(warnings >= 1, "no checkpoint failed: {err}");
    let wall: f64 = std::fs::read_to_string(out.join("summary.json"))
        .ok()
        .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok())
        .and_then(|s| s["wall_time_s"].as_f64())
        .unwrap_or(60.0);
    assert!(
        warnings as f64 <= wall / 0.2 + 2.0,
        "{warnings} checkpoint warnings in {wall} s"
    );
    assert!(!out.join("checkpoint.tmp").exists());
}

/// Unmounts the tmpfs when the test ends, however it ends.
struct Mounted(PathBuf);
impl Drop for Mounted {
    fn drop(&mut self) {
        let _ = std::process::Command::new("umount").arg(&self.0).status();
    }
}

/// The same on a real 2 MB tmpfs (needs root and the right to mount; CI runs as root). Where
/// it cannot mount, the fault-hook test above covers it, and this one says so on stderr.
#[test]
fn a_run_on_a_full_tmpfs_ends_partial_with_the_file_named() {
    // SAFETY: geteuid has no preconditions.
    if unsafe { libc::geteuid() } != 0 {
        eprintln!("not root: the 2 MB tmpfs cannot be mounted; the fault-hook test covers it");
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let mnt = dir.path().join("tmpfs");
    std::fs::create_dir(&mnt).unwrap();
    let mounted = std::process::Command::new("mount")
        .args(["-t", "tmpfs", "-o", "size=2m", "tmpfs"])
        .arg(&mnt)
        .output()
        .unwrap();
    if !mounted.status.success() {
        // Root without the right to mount (a container without CAP_SYS_ADMIN): said, and the
        // fault-hook test above makes the same checks.
        eprintln!(
            "root, but the 2 MB tmpfs cannot be mounted here ({}); the fault-hook test covers it",
            String::from_utf8_lossy(&mounted.stderr).trim()
        );
        return;
    }
    let _mounted = Mounted(mnt.clone());
    let text = std::fs::read_to_string(case_path("wedge-ci.toml")).unwrap();
    let case = dir.path().join("ci.toml");
    std::fs::write(
        &case,
        text.replacen("[output]", "[output]\ncheckpoint_interval = 1", 1),
    )
    .unwrap();
    let out = mnt.join("run");
    let o = run_with(&out, None, &case);
    assert_truthful(&out, &o, "2 MB tmpfs");
    let err = stderr(&o);
    assert!(
        err.matches("warning: writing the checkpoint").count() <= 12,
        "{err}"
    );
}
