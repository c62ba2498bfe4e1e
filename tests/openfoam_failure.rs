//! The solver process is watched: killing it makes the next step fail by its death (not the
//! step timeout) with its last log lines; a solver that stops answering fails at the step
//! timeout; the solver itself ends with an error on a missing coupling file or a closed
//! stdin, never a hang.

mod support;

use fracseal::case::Case;
use fracseal::fluid::openfoam::{
    case::write_case, foam_command, run_utility, solver_path, OpenFoamFluid, Timeouts,
};
use fracseal::fluid::{CouplingFields, FluidSolver};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};
use support::openfoam::{openfoam_on_baseline, require_openfoam};
use support::wait::Watchdog;

fn signal(pid: u32, sig: &str) {
    let ok = Command::new("kill")
        .args([sig, &pid.to_string()])
        .status()
        .unwrap()
        .success();
    assert!(ok, "kill {sig} {pid}");
}

/// The error of the next step, printed with how long it took to come.
fn failing_step(fluid: &mut OpenFoamFluid, fields: &CouplingFields) -> String {
    let t0 = Instant::now();
    let err = fluid.step(1e-5, fields).unwrap_err();
    let msg = format!("{err:#}");
    println!("after {:.3} s: {msg}", t0.elapsed().as_secs_f64());
    msg
}

/// The words of the step timeout's error.
const TIMED_OUT: &str = "the solver hangs or is too slow";

#[test]
fn openfoam_killed_solver_is_an_error_at_once_with_its_log() {
    let (mut fluid, _dir) = openfoam_on_baseline("failure test");
    let fields = CouplingFields::clear(fluid.mesh().n_cells());
    for _ in 0..3 {
        fluid
            .step(1e-5, &fields)
            .unwrap_or_else(|e| panic!("{e:#}"));
    }
    signal(fluid.solver_pid(), "-KILL");
    let msg = failing_step(&mut fluid, &fields);
    assert!(msg.contains("fracsealFoam"), "{msg}");
    assert!(
        !msg.contains(TIMED_OUT),
        "noticed only at the timeout: {msg}"
    );
    assert!(
        msg.contains("SIGKILL") || msg.contains("signal: 9"),
        "{msg}"
    );
    // The log tail: the solver's own lines of the last step.
    assert!(msg.contains("Solving for p_rgh"), "{msg}");
    // Later calls fail at once too.
    assert!(fluid.step(1e-5, &fields).is_err());
}

#[test]
fn openfoam_hung_solver_is_an_error_at_the_timeout() {
    require_openfoam();
    let case = Case::default();
    let dir = tempfile::tempdir().unwrap();
    let timeouts = Timeouts {
        start: Duration::from_secs(60),
        // 3 s: the first step must pass even on a loaded CI machine (1 s was flaky).
        step: Duration::from_secs(3),
    };
    let mut fluid = OpenFoamFluid::with_timeouts(&case, "hang test", dir.path(), timeouts)
        .unwrap_or_else(|e| panic!("{e:#}"));
    let fields = CouplingFields::clear(fluid.mesh().n_cells());
    fluid
        .step(1e-5, &fields)
        .unwrap_or_else(|e| panic!("{e:#}"));
    let pid = fluid.solver_pid();
    signal(pid, "-STOP");
    let msg = failing_step(&mut fluid, &fields);
    assert!(msg.contains("within 3.0 s"), "{msg}");
    // The backend killed the stopped process.
    assert!(
        !std::path::Path::new(&format!("/proc/{pid}/status")).exists()
            || std::fs::read_to_string(format!("/proc/{pid}/status"))
                .map(|s| s.contains("zombie") || s.contains("Z ("))
                .unwrap_or(true)
    );
}

/// The solver on its own, driven by hand: a missing coupling file, then a closed stdin, each
/// end it with an error message and a non-zero exit (never a hang).
#[test]
fn openfoam_solver_exits_on_missing_file_and_on_closed_stdin() {
    use std::io::{BufRead, BufReader, Write};
    require_openfoam();
    let case = Case::default();
    for scenario in ["missing file", "closed stdin"] {
        let dir = tempfile::tempdir().unwrap();
        let of = dir.path().join("openfoam");
        write_case(&case, "solver test", &of).unwrap();
        run_utility("blockMesh", &[], &of).unwrap_or_else(|e| panic!("{e:#}"));
        let mut child = foam_command(solver_path().unwrap(), &of)
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        let mut stdin = child.stdin.take().unwrap();
        let mut out = BufReader::new(child.stdout.take().unwrap());
        let mut wait_for = |verb: &str| loop {
            let mut line = String::new();
            assert!(out.read_line(&mut line).unwrap() > 0, "no `{verb}`");
            if line.starts_with(&format!("FRACSEAL {verb}")) {
                return line;
            }
        };
        wait_for("ready");
        if scenario == "missing file" {
            writeln!(stdin, "step 1e-5").unwrap();
            let want = wait_for("want");
            assert!(want.contains("1e-05"), "{want}");
            writeln!(stdin, "go").unwrap();
        } else {
            drop(stdin);
        }
        // A solver that does not end is killed, and fails the test, instead of hanging it.
        let dog = Watchdog::new(child.id(), Duration::from_secs(60));
        // OpenFOAM prints its fatal errors on stdout or stderr: read both to the end.
        let mut rest = String::new();
        std::io::Read::read_to_string(&mut out, &mut rest).unwrap();
        let result = child.wait_with_output().unwrap();
        assert!(
            !dog.fired(),
            "{scenario}: the solver did not end within 60 s"
        );
        assert!(!result.status.success(), "{scenario}: {result:?}");
        let err = rest + &String::from_utf8_lossy(&result.stderr);
        println!("{scenario}: {err}");
        if scenario == "missing file" {
            assert!(err.contains("voidfraction"), "{err}");
        } else {
            assert!(err.contains("standard input closed"), "{err}");
        }
    }
}
