//! Checkpoints and `fracseal run --resume DIR` on the native pair (issue 14, point 1): a run
//! stopped by SIGKILL at a random moment after a checkpoint, or by SIGINT, SIGTERM or SIGHUP,
//! and resumed (on another thread count) gives the timeseries.csv of the run that never
//! stopped, byte for byte, the same VTK particle snapshots and figures, and the same
//! summary.json apart from the volatile keys (`fracseal::run::results::VOLATILE_KEYS`). A run
//! stopped during its start-up has nothing to resume and says so; a resume that cannot be
//! honest (a complete run, a changed case) is refused and changes nothing. A complete run
//! keeps its final checkpoint, and `--resume DIR --fracture-volumes V` runs it on to the run
//! given V from the start.

use std::path::{Path, PathBuf};
use std::sync::OnceLock;
use std::time::Duration;

mod support;
use support::results::{bin, case_path};
use support::resume::*;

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
        assert_final_checkpoint(&out);
        (dir, out)
    })
    .1
}

#[test]
fn sigkill_after_a_checkpoint_then_resume_is_byte_identical() {
    let _ = reference();
    let dir = tempfile::tempdir().unwrap();
    let case = ci_case(dir.path(), 0.5);
    let out = dir.path().join("killed");
    let mut child = start(&case, &out, "1", &[]);
    wait_for_run(&mut child, &out, "the first checkpoint", 120, || {
        out.join("checkpoint/manifest.json").is_file()
    });
    // A random moment after it, so the kill lands anywhere in a step, a row or a
    // checkpoint (the seed, printed, replays the delay; the moment it lands in the run
    // still depends on the machine's speed).
    let seed = support::seed::test_seed("the kill's delay");
    std::thread::sleep(Duration::from_millis(200 + seed % 1500));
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
    assert_same_as_reference(&out, reference());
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
    let mut child = start(&case, &out, "2", &[]);
    if late {
        wait_for_run(&mut child, &out, "a periodic checkpoint", 120, || {
            out.join("checkpoint/manifest.json").is_file()
        });
        std::thread::sleep(Duration::from_millis(700));
    } else {
        wait_for_run(&mut child, &out, "rows", 120, || {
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
    if name == "TERM" {
        bench_from_the_checkpoint(&out, step);
    }
    let o = resume(&out, "1");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_same_as_reference(&out, reference());
}

/// `bench run --from DIR` times the run's own state (its particles, from its checkpoint), on
/// the native DEM and on LIGGGHTS (`--particles liggghts`: the same particles in LIGGGHTS with
/// the checkpoint's fluid), and leaves the folder as it was: the resume afterwards is still
/// byte-identical.
fn bench_from_the_checkpoint(out: &Path, step: u64) {
    // With --from, --set may change only the keys a resume may (the sleep keys).
    let o = bin()
        .args([
            "bench",
            "run",
            "--steps",
            "1",
            "--set",
            "fluid.viscosity=0.02",
            "--from",
        ])
        .arg(out)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        !o.status.success()
            && err.contains("fluid.viscosity")
            && err.contains("particles.sleep_near_limit"),
        "{err}"
    );
    let cost = out.with_extension("cost.json");
    let o = bin()
        .args([
            "bench",
            "run",
            "--steps",
            "1",
            "--json",
            "--particles",
            "liggghts",
            "--from",
        ])
        .arg(out)
        .env("FRACSEAL_COST_MODEL", &cost)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert!(err.contains(&format!("coupling step {step}")), "{err}");
    let figures: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let particles = figures["runs"][0]["particles"].as_u64().unwrap();
    // LIGGGHTS ran the same particles (none left the wedge in one coupling step) with the
    // checkpoint's fluid, and its loop was timed.
    let lig = &figures["liggghts"];
    let lig_particles = lig["particles"].as_u64().unwrap();
    assert!(
        lig_particles.abs_diff(particles) <= 5.max(particles / 50),
        "LIGGGHTS {lig_particles} particles, native {particles}"
    );
    assert!(lig["loop_seconds"].as_f64().unwrap() > 0.0, "{lig}");
    let ratio = lig["native_over_liggghts_loop"].as_f64().unwrap();
    assert!(ratio.is_finite() && ratio > 0.0, "{lig}");
    let rows = fracseal::analysis::timeseries::read_csv(std::io::BufReader::new(
        std::fs::File::open(out.join("timeseries.csv")).unwrap(),
    ))
    .unwrap();
    // The state of the run: its particles in the fracture at the last row, and some upstream.
    let last = rows.last().unwrap().particles_in_fracture as u64;
    assert!(particles >= last && last > 0, "{particles} vs {last}");
    assert!(cost.is_file(), "the cost model is saved");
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
    let mut child = start(&case, &out, "1", &[]);
    // The run's first line in run.log is written just before its start-up begins.
    let started =
        || std::fs::read_to_string(out.join("run.log")).is_ok_and(|l| l.contains(" run of "));
    wait_for_run(&mut child, &out, "the run's start in run.log", 120, started);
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
/// The CI case (no periodic checkpoints) in `dir/name`, stopped by SIGTERM once it has
/// written some rows: a partial run with its signal's checkpoint. (case file, results folder)
fn stopped_by_sigterm(dir: &Path, name: &str) -> (PathBuf, PathBuf) {
    let case = ci_case(dir, 600.0);
    let out = dir.join(name);
    let mut child = start(&case, &out, "2", &[]);
    wait_for_run(&mut child, &out, "rows", 120, || {
        std::fs::metadata(out.join("timeseries.csv")).is_ok_and(|m| m.len() > 5_000)
    });
    signal(&child, "TERM");
    child.wait().unwrap();
    (case, out)
}

#[test]
fn resume_refuses_what_it_cannot_continue() {
    let dir = tempfile::tempdir().unwrap();
    // Complete.
    let o = resume(reference(), "1");
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("is complete (at 6 fracture volumes)"), "{err}");
    assert!(err.contains("--fracture-volumes V"), "{err}");
    // Not a run.
    let o = resume(dir.path(), "1");
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("not the results folder of a run"), "{err}");
    // The case changed after the checkpoint.
    let (case, out) = stopped_by_sigterm(dir.path(), "changed");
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
    // A time series with other columns (another version's): refused before anything is cut.
    std::fs::write(out.join("case.toml"), &toml).unwrap();
    let text = String::from_utf8(csv.clone()).unwrap();
    let other = text.replacen("deepest_bridge_m", "deepest_bridge_x", 1);
    assert_ne!(text, other);
    std::fs::write(out.join("timeseries.csv"), &other).unwrap();
    let o = resume(&out, "1");
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("written by another fracseal version"), "{err}");
    assert_eq!(
        std::fs::read_to_string(out.join("timeseries.csv")).unwrap(),
        other
    );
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

/// A checkpoint damaged after it was written (8 bytes of the fluid's state overwritten, the
/// size unchanged: the hostile test of issue 30 resumed such a folder into other results) is
/// refused as corrupt, the file named, and the folder is left as it was.
#[test]
fn a_corrupt_checkpoint_is_refused_and_changes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let (_, out) = stopped_by_sigterm(dir.path(), "corrupt");
    // Every file of the checkpoint, the manifest included (issue 30: b78a3a1 resumed 8 bytes
    // overwritten in fluid/native-fluid.bin into other results without a warning).
    let mut files: Vec<PathBuf> = Vec::new();
    let mut stack = vec![out.join("checkpoint")];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap().flatten() {
            let p = e.path();
            if p.is_dir() {
                stack.push(p);
            } else {
                files.push(p);
            }
        }
    }
    files.sort();
    assert!(files.len() >= 4, "{files:?}");
    let (csv, sum, log) = (
        std::fs::read(out.join("timeseries.csv")).unwrap(),
        std::fs::read(out.join("summary.json")).unwrap(),
        std::fs::read(out.join("run.log")).unwrap(),
    );
    for file in &files {
        let rel = file
            .strip_prefix(out.join("checkpoint"))
            .unwrap()
            .to_string_lossy()
            .into_owned();
        let good = std::fs::read(file).unwrap();
        let mut bytes = good.clone();
        let at = bytes.len() / 2;
        for b in &mut bytes[at..at + 8] {
            *b = !*b;
        }
        std::fs::write(file, &bytes).unwrap();
        let o = resume(&out, "1");
        assert!(!o.status.success(), "{rel}");
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(
            err.contains("is corrupt") && err.contains(&rel),
            "{rel}: {err}"
        );
        assert!(!err.contains("panicked"), "{err}");
        assert_eq!(std::fs::read(out.join("timeseries.csv")).unwrap(), csv);
        assert_eq!(std::fs::read(out.join("summary.json")).unwrap(), sum);
        assert_eq!(std::fs::read(out.join("run.log")).unwrap(), log);
        std::fs::write(file, &good).unwrap();
    }
    // Restored, it resumes.
    let o = resume(&out, "1");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(summary(&out)["status"], "complete");
}

/// A complete run to 3 fracture volumes, run on with `--resume DIR --fracture-volumes 6` (on
/// another thread count), equals the run to 6 from the start: the time series and snapshots
/// byte for byte, the summary apart from the volatile keys, the case.toml. Its side views are
/// spaced over each part's end. A plain resume of the complete run, and an end at or below
/// its volume, are refused and change nothing.
#[test]
fn a_complete_run_runs_on_to_a_larger_end_volume() {
    let reference = reference();
    let dir = tempfile::tempdir().unwrap();
    let case = ci_case(dir.path(), 0.5);
    let out = dir.path().join("short");
    let o = bin()
        .args(["run", "--quiet", "--threads", "1"])
        .args(["--set", "time.fracture_volumes=3", "--out"])
        .arg(&out)
        .arg(&case)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(summary(&out)["status"], "complete");
    assert_final_checkpoint(&out);
    let csv = std::fs::read(out.join("timeseries.csv")).unwrap();
    let toml = std::fs::read_to_string(out.join("case.toml")).unwrap();
    let on_to = |v: &str, threads: &str| {
        bin()
            .args(["run", "--quiet", "--threads", threads, "--resume"])
            .arg(&out)
            .args(["--fracture-volumes", v])
            .output()
            .unwrap()
    };
    for (v, why) in [
        ("2", "already at 3."),
        ("3", "is complete (at 3 fracture volumes)"),
    ] {
        let o = on_to(v, "1");
        assert!(!o.status.success());
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains(why), "--fracture-volumes {v}: {err}");
        assert_eq!(std::fs::read(out.join("timeseries.csv")).unwrap(), csv);
        assert_eq!(
            std::fs::read_to_string(out.join("case.toml")).unwrap(),
            toml
        );
        assert_eq!(summary(&out)["status"], "complete");
    }
    let o = on_to("6", "2");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_same_outputs(&out, reference, &["flow.svg", "vtk/particles.pvd"]);
    assert_eq!(
        std::fs::read_to_string(out.join("case.toml")).unwrap(),
        std::fs::read_to_string(reference.join("case.toml")).unwrap()
    );
    let s = summary(&out);
    assert_eq!(s["previous_end_fracture_volumes"], serde_json::json!([3.0]));
    let log = std::fs::read_to_string(out.join("run.log")).unwrap();
    assert!(
        log.contains("the end volume is now 6 fracture volumes (was 3"),
        "{log}"
    );
}
