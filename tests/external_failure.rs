//! Kill and hang tests through the `fracseal` binary (issue 7): the external process (LIGGGHTS
//! or the OpenFOAM solver fracsealFoam) is killed, or stopped (SIGSTOP: it hangs), in the
//! middle of a coupled run of cases/wedge-ci.toml. fracseal must exit non-zero (a killed
//! program: at once, by its death, not by the answer timeout; a hung one: at the case's
//! `external.timeout_s`, not before), with an error that names the process and shows its
//! last log lines, and leave a readable results folder whose summary says "partial".
//!
//! Each program is started through a wrapper script (FRACSEAL_LIGGGHTS,
//! FRACSEAL_OPENFOAM_SOLVER) that records its pid and then `exec`s the real program, so the
//! signal reaches the program itself.

mod support;

use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

#[derive(Clone, Copy, PartialEq)]
enum Target {
    Liggghts,
    OpenFoam,
}

fn wrapper(dir: &Path, target: Target) -> (PathBuf, PathBuf) {
    let real = match target {
        Target::Liggghts => fracseal::particles::liggghts::process::program(),
        Target::OpenFoam => fracseal::fluid::openfoam::solver_path()
            .expect("scripts/setup-openfoam.sh builds the solver")
            .display()
            .to_string(),
    };
    let pid_file = dir.join("pid");
    let script = dir.join("wrapper.sh");
    std::fs::write(
        &script,
        format!(
            "#!/bin/sh\necho $$ > '{}'\nexec '{real}' \"$@\"\n",
            pid_file.display()
        ),
    )
    .unwrap();
    Command::new("chmod")
        .arg("+x")
        .arg(&script)
        .status()
        .unwrap();
    (script, pid_file)
}

fn data_rows(out: &Path) -> usize {
    std::fs::read_to_string(out.join("timeseries.csv"))
        .map(|t| t.lines().count().saturating_sub(1))
        .unwrap_or(0)
}

/// Run the CI case on the pair that uses `target`, send `signal` to the program once the run
/// has written `rows` time-series rows, and check the failure. Returns the seconds from the
/// signal to fracseal's exit.
fn signal_mid_run(target: Target, signal: &str, timeout_s: Option<f64>) -> (f64, String) {
    let tmp = tempfile::tempdir().unwrap();
    let (script, pid_file) = wrapper(tmp.path(), target);
    let mut case_text =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("cases/wedge-ci.toml"))
            .unwrap();
    if let Some(t) = timeout_s {
        case_text.push_str(&format!("\n[external]\ntimeout_s = {t}\n"));
    }
    let case = tmp.path().join("ci.toml");
    std::fs::write(&case, case_text).unwrap();
    let out = tmp.path().join("run");
    let (fluid, particles, env) = match target {
        Target::Liggghts => ("native", "liggghts", "FRACSEAL_LIGGGHTS"),
        Target::OpenFoam => ("openfoam", "native", "FRACSEAL_OPENFOAM_SOLVER"),
    };
    let mut child = Command::new(env!("CARGO_BIN_EXE_fracseal"))
        .arg("run")
        .arg(&case)
        .args([
            "--fluid",
            fluid,
            "--particles",
            particles,
            "--quiet",
            "--out",
        ])
        .arg(&out)
        .env(env, &script)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // Mid-run: after 20 rows (1 ms of the coupled run).
    let start = Instant::now();
    while data_rows(&out) < 20 {
        assert!(
            child.try_wait().unwrap().is_none(),
            "fracseal ended before the signal"
        );
        assert!(
            start.elapsed() < Duration::from_secs(120),
            "the run never got going"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    let pid = std::fs::read_to_string(&pid_file)
        .unwrap()
        .trim()
        .to_string();
    let signalled = Instant::now();
    assert!(Command::new("kill")
        .args([signal, &pid])
        .status()
        .unwrap()
        .success());
    let o = child.wait_with_output().unwrap();
    let after = signalled.elapsed().as_secs_f64();
    let stderr = String::from_utf8_lossy(&o.stderr).into_owned();
    println!("{signal} -> exit in {after:.2} s\n{stderr}");
    assert!(!o.status.success(), "fracseal must fail");
    assert!(stderr.contains("last lines of"), "the log tail is shown");
    assert!(
        stderr.contains("partial"),
        "the error says the results are partial"
    );
    // The folder stays readable and says partial.
    let s: Value =
        serde_json::from_slice(&std::fs::read(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(s["status"], "partial");
    let reason = s["reason"].as_str().unwrap_or("");
    match target {
        Target::Liggghts => assert!(reason.contains("LIGGGHTS"), "{reason}"),
        Target::OpenFoam => assert!(reason.contains("fracsealFoam"), "{reason}"),
    }
    assert!(data_rows(&out) >= 20, "the rows written so far stay");
    assert!(s["coupling_steps"].as_u64().unwrap() > 0);
    assert!(out.join("vtk/particles.pvd").is_file());
    assert!(out.join("flow.svg").is_file());
    // What the comparison reads back.
    let back = fracseal::analysis::compare::load_run(&out).expect("a partial folder loads");
    assert!(!back.rows.is_empty());
    // The program is gone.
    support::wait::wait_until(
        &format!("the program (pid {pid}) to be gone"),
        Duration::from_secs(30),
        || !Path::new(&format!("/proc/{pid}")).exists(),
    );
    (after, stderr)
}

/// A kill is noticed by the program's death, not by the answer timeout (the case's 60 s):
/// the error says how it ended, not that an answer did not come.
#[test]
fn killed_liggghts_ends_the_run_within_seconds() {
    let (_, err) = signal_mid_run(Target::Liggghts, "-KILL", None);
    assert!(err.contains("LIGGGHTS exited unexpectedly"), "{err}");
    assert!(
        !err.contains("LIGGGHTS did not"),
        "it waited for the timeout: {err}"
    );
}

#[test]
fn killed_openfoam_solver_ends_the_run_within_seconds() {
    let (_, err) = signal_mid_run(Target::OpenFoam, "-KILL", None);
    assert!(err.contains("fracsealFoam"), "{err}");
    assert!(
        !err.contains("the solver hangs or is too slow"),
        "it waited for the timeout: {err}"
    );
}

/// A hang ends at the case's timeout (2 s), not before it; the bound above it only keeps a
/// wait that never ends from passing.
#[test]
fn hung_liggghts_ends_the_run_at_the_case_timeout() {
    let (after, err) = signal_mid_run(Target::Liggghts, "-STOP", Some(2.0));
    assert!((1.5..60.0).contains(&after), "{after} s");
    assert!(err.contains("did not"), "{err}");
}

#[test]
fn hung_openfoam_solver_ends_the_run_at_the_case_timeout() {
    let (after, err) = signal_mid_run(Target::OpenFoam, "-STOP", Some(2.0));
    assert!((1.5..60.0).contains(&after), "{after} s");
    assert!(err.contains("within 2.0 s"), "{err}");
}
