//! A LIGGGHTS that fails must make the backend return an error at once, carrying LIGGGHTS's
//! last log lines: its own error or its death, never the answer timeout (a hang).

mod support;
use support::liggghts::*;

use fracseal::particles::liggghts::{LiggghtsSolver, Options, Setup};
use fracseal::particles::ParticleSolver;
use fracseal::Vec3;
use std::time::Instant;

/// The error is the failure itself, not the backend giving up on an answer after its
/// timeout ([`Options::timeout`]): those messages say "LIGGGHTS did not ... within".
fn assert_not_a_timeout(msg: &str) {
    assert!(
        !msg.contains("LIGGGHTS did not"),
        "the failure was only noticed at the timeout: {msg}"
    );
}

fn falling_box() -> Setup {
    small_box(1e-8, Vec3::new(0.0, 0.0, -9.81))
}

/// LIGGGHTS on [`falling_box`] with one particle, after a good run of 10 steps.
fn after_a_good_run() -> (LiggghtsSolver, tempfile::TempDir) {
    let (mut s, dir) = liggghts_on(&falling_box());
    s.insert(&[particle(1, Vec3::zeros(), Vec3::zeros(), R)])
        .unwrap();
    s.advance(1e-8, 10).expect("a good run");
    (s, dir)
}

#[test]
fn input_error_is_reported_with_the_log_tail() {
    let (mut s, _dir) = after_a_good_run();
    s.command("fix broken all no_such_fix_style 1 2 3").unwrap();
    let t0 = Instant::now();
    let err = s.advance(1e-8, 10).expect_err("LIGGGHTS failed");
    let took = t0.elapsed();
    let msg = format!("{err:#}");
    println!("took {took:?}:\n{msg}");
    assert_not_a_timeout(&msg);
    assert!(msg.contains("ERROR"), "the log's error line is shown");
    assert!(
        msg.contains("no_such_fix_style"),
        "the offending style is named"
    );
    assert!(msg.contains("last lines of"));
    // Later calls keep failing, quickly.
    assert!(s.advance(1e-8, 10).is_err());
}

#[test]
fn bad_generated_input_fails_at_start() {
    // A Poisson ratio LIGGGHTS rejects (it requires 0 <= nu <= 0.5).
    require_liggghts();
    let mut setup = falling_box();
    setup.material.poisson_ratio = 0.7;
    let dir = tempfile::tempdir().unwrap();
    let t0 = Instant::now();
    let res = LiggghtsSolver::start(&setup, dir.path(), Options::default()).and_then(|mut s| {
        s.insert(&[particle(1, Vec3::zeros(), Vec3::zeros(), R)])?;
        s.advance(1e-8, 10)
    });
    let err = res.expect_err("LIGGGHTS rejects the material");
    let msg = format!("{err:#}");
    println!("took {:?}:\n{msg}", t0.elapsed());
    assert_not_a_timeout(&msg);
    assert!(msg.contains("ERROR"));
}

#[test]
fn killed_liggghts_is_reported_at_once() {
    let (mut s, _dir) = after_a_good_run();
    let pid = s.pid();
    let st = std::process::Command::new("kill")
        .args(["-9", &pid.to_string()])
        .status()
        .unwrap();
    assert!(st.success());
    let t0 = Instant::now();
    let err = s.advance(1e-8, 100_000).expect_err("LIGGGHTS is dead");
    let msg = format!("{err:#}");
    println!("took {:?}:\n{msg}", t0.elapsed());
    assert_not_a_timeout(&msg);
    assert!(msg.contains("LIGGGHTS"));
    assert!(msg.contains("Loop time"), "the log's last lines are shown");
}

#[test]
fn particle_outside_the_box_is_refused() {
    let (mut s, _dir) = liggghts_on(&falling_box());
    let err = s
        .insert(&[particle(1, Vec3::new(1.0, 0.0, 0.0), Vec3::zeros(), R)])
        .expect_err("outside");
    assert!(format!("{err}").contains("outside the LIGGGHTS box"));
}

#[test]
fn fracseal_exits_with_the_log_tail_when_liggghts_is_killed() {
    // The `fracseal` binary drives a real LIGGGHTS that is killed (SIGKILL) after its first
    // run, in the middle of a long benchmark: fracseal must exit non-zero by the death (not
    // at the answer timeout), showing LIGGGHTS's last log lines.
    require_liggghts();
    let tmp = tempfile::tempdir().unwrap();
    let stamp = tmp.path().join("killed_at");
    let wrapper = tmp.path().join("liggghts-killed");
    std::fs::write(
        &wrapper,
        format!(
            // Once its set-up run has ended (its `Loop time of` line, which LIGGGHTS writes
            // out at the end of a run; the start of the next run stays buffered), with the
            // timed run next.
            "#!/bin/sh\n( until grep -q 'Loop time of' log.liggghts 2>/dev/null; do sleep 0.05; done; date +%s.%N > '{}'; kill -9 $$ ) &\nexec '{}' \"$@\"\n",
            stamp.display(),
            fracseal::particles::liggghts::process::program()
        ),
    )
    .unwrap();
    std::process::Command::new("chmod")
        .args(["+x", &wrapper.to_string_lossy()])
        .status()
        .unwrap();
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_fracseal"))
        .args(["bench", "dem", "--particles", "liggghts", "--count", "500"])
        .args(["--steps", "20000", "--settle-steps", "10"])
        .env("FRACSEAL_LIGGGHTS", &wrapper)
        .output()
        .unwrap();
    let done = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .unwrap()
        .as_secs_f64();
    let stderr = String::from_utf8_lossy(&out.stderr);
    println!("{stderr}");
    assert!(!out.status.success(), "fracseal must fail");
    let killed: f64 = std::fs::read_to_string(&stamp)
        .expect("the wrapper killed LIGGGHTS")
        .trim()
        .parse()
        .unwrap();
    println!("fracseal exited {:.3} s after the kill", done - killed);
    assert!(stderr.contains("LIGGGHTS exited unexpectedly"), "{stderr}");
    assert_not_a_timeout(&stderr);
    assert!(stderr.contains("last lines of"), "{stderr}");
    assert!(
        stderr.contains("Loop time of"),
        "the log tail is shown: {stderr}"
    );
}
