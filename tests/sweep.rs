//! `fracseal sweep`: sweep-file errors name the key and line before anything runs; a tiny
//! sweep (2 points x 2 seeds on a very short variant of cases/wedge-ci.toml) writes its tables
//! with one row per run, point and judged point; a sweep restarted after an interruption runs
//! only what is not complete; a signal to the sweep leaves a clear partial state.

use std::path::Path;
use std::process::Command;
use std::time::{Duration, Instant, SystemTime};

mod support;
use support::results::{fracseal, stderr};
use support::sweep::{
    assert_collect_equals_local, assert_same_runs, col, csv_rows, emit_slurm, run_sweep,
    sweep_file, TINY,
};

#[test]
fn sweep_file_errors_name_the_key_and_line_and_nothing_runs() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let cases = [
        // A typo in the sweep file's own keys.
        ("seeds = 2\nmdoe = \"grid\"\n", "`mdoe`", ":3"),
        // A key the case does not take, in [vary].
        (
            "[vary]\n\"particles.frictio\" = [0.2, 0.4]\n",
            "`particles.frictio`",
            ":3",
        ),
        // One point out of range: named with its point.
        (
            "seeds = [1, 2]\n[vary]\n\"particles.friction\" = [0.2, 7.0]\n",
            "`particles.friction`",
            ":4",
        ),
        // A range whose last value is out of range.
        (
            "[vary]\n\"particles.poisson_ratio\" = { from = 0.3, to = 0.6, step = 0.1 }\n",
            "`particles.poisson_ratio`",
            ":3",
        ),
        // [set] out of range.
        (
            "[vary]\n\"particles.friction\" = [0.2]\n[set]\n\"inlet.velocity\" = -1\n",
            "`inlet.velocity`",
            ":5",
        ),
    ];
    for (body, key, line) in cases {
        let file = sweep_file(dir.path(), body);
        let o = run_sweep(&file, &out);
        let err = stderr(&o);
        assert!(!o.status.success(), "{body}");
        assert!(err.contains(key), "{body}: {err}");
        assert!(
            err.contains(&format!("sweep.toml{line}"))
                || err.contains(&format!("line {}", &line[1..])),
            "{body}: {err}"
        );
        assert!(!err.contains("panicked"), "{err}");
        assert!(!out.exists(), "{body}: the sweep wrote {}", out.display());
    }
    let file = sweep_file(
        dir.path(),
        "[vary]\n\"particles.friction\" = [0.2, 7.0, 9.0]\n",
    );
    let err = stderr(&run_sweep(&file, &out));
    assert!(
        err.contains("point friction-7") && err.contains("point friction-9"),
        "{err}"
    );
    assert!(err.contains("2 of the sweep's points cannot run"), "{err}");
    // --set may not set a varied key.
    let file = sweep_file(dir.path(), TINY);
    let o = fracseal(&[
        "sweep",
        file.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--set",
        "particles.wall_friction=0.3",
    ]);
    assert!(!o.status.success());
    let err = stderr(&o);
    assert!(
        err.contains("--set particles.wall_friction=0.3") && err.contains("varied"),
        "{err}"
    );
    assert!(!out.exists());
    // --jobs x --threads above the CPUs.
    let file = sweep_file(dir.path(), TINY);
    let o = fracseal(&[
        "sweep",
        file.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--jobs",
        "4096",
        "--threads",
        "2",
    ]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("exceeds the"), "{}", stderr(&o));
    // A folder that is not a sweep's is refused.
    let other = dir.path().join("other");
    std::fs::create_dir(&other).unwrap();
    std::fs::write(other.join("notes.txt"), "mine").unwrap();
    let o = run_sweep(&file, &other);
    assert!(stderr(&o).contains("not a sweep folder"), "{}", stderr(&o));
    assert!(other.join("notes.txt").exists());
}

fn mtime(p: &Path) -> SystemTime {
    std::fs::metadata(p).unwrap().modified().unwrap()
}

#[test]
fn a_tiny_sweep_writes_its_tables_and_a_restart_runs_only_what_is_missing() {
    let dir = tempfile::tempdir().unwrap();
    let file = sweep_file(dir.path(), TINY);
    let out = dir.path().join("out");
    let o = run_sweep(&file, &out);
    assert!(o.status.success(), "{}", stderr(&o));

    let (head, rows) = csv_rows(&out.join("sweep.csv"));
    assert_eq!(rows.len(), 4, "one row per run");
    for volatile in fracseal::run::results::VOLATILE_KEYS {
        assert!(
            !head.iter().any(|h| h == volatile),
            "{volatile} in {head:?}"
        );
    }
    let (status, seed, friction) = (
        col(&head, "status"),
        col(&head, "seed"),
        col(&head, "particles.friction+particles.wall_friction"),
    );
    col(&head, "max_pressure_difference_filtered_pa");
    col(&head, "sealed");
    assert!(rows.iter().all(|r| r[status] == "complete"), "{rows:?}");
    let mut got: Vec<(String, String)> = rows
        .iter()
        .map(|r| (r[friction].clone(), r[seed].clone()))
        .collect();
    got.sort();
    assert_eq!(
        got,
        [("0.2", "1"), ("0.2", "2"), ("0.6", "1"), ("0.6", "2")]
            .map(|(a, b)| (a.to_string(), b.to_string()))
    );
    let (head, rows) = csv_rows(&out.join("points.csv"));
    assert_eq!(rows.len(), 2, "one row per point");
    // No statistics of settings (issue 31: b78a3a1 had cfd_step_s_mean/std/n).
    for setting in ["cfd_step_s", "dem_step_s", "filter_window_s"] {
        assert!(
            !head.iter().any(|h| h.starts_with(setting)),
            "{setting} in points.csv: {head:?}"
        );
    }
    assert!(
        head.iter()
            .any(|h| h == "final_pressure_difference_pa_mean"),
        "{head:?}"
    );
    assert!(!head.iter().any(|h| h == "sleep_mean"), "{head:?}");
    let (n, p, lo, hi) = (
        col(&head, "complete"),
        col(&head, "sealing_probability"),
        col(&head, "sealing_wilson_low"),
        col(&head, "sealing_wilson_high"),
    );
    for r in &rows {
        assert_eq!(r[n], "2");
        let (p, lo, hi): (f64, f64, f64) = (
            r[p].parse().unwrap(),
            r[lo].parse().unwrap(),
            r[hi].parse().unwrap(),
        );
        assert!(lo <= p && p <= hi && hi - lo > 0.3, "{r:?}");
    }
    assert_eq!(
        rows[0][col(&head, "max_pressure_difference_filtered_pa_n")],
        "2",
        "{head:?}"
    );
    let (head, rows) = csv_rows(&out.join("regime.csv"));
    assert_eq!(rows.len(), 2, "one row per point");
    let paper = col(&head, "paper");
    assert!(rows[0][paper].contains("f = 0.2"), "{rows:?}");
    assert!(rows[1][paper].contains("f >= 0.4"), "{rows:?}");
    // Two seeds never call a regime: the interval of 2/2 is [0.34, 1].
    assert!(
        rows.iter()
            .all(|r| r[col(&head, "regime_called")] == "indicative"),
        "{rows:?}"
    );
    // Runs of 0.2 fracture volumes end before a bridge can be expected: not judged against
    // the paper, and the note says why.
    assert!(
        rows.iter().all(|r| r[col(&head, "agrees")] == "n.a."
            && r[col(&head, "note")].contains("before one can be expected")),
        "{rows:?}"
    );
    assert!(rows[0][col(&head, "wedge")].contains("L 10 mm"));

    // Interrupt by hand: one run folder gone, one partial (no checkpoint: it starts again).
    let runs = out.join("runs");
    let summary = |name: &str| runs.join(name).join("summary.json");
    let kept = ["friction-0.2-seed-1", "friction-0.6-seed-2"];
    let before: Vec<(SystemTime, String)> = kept
        .iter()
        .map(|k| {
            (
                mtime(&summary(k)),
                std::fs::read_to_string(summary(k)).unwrap(),
            )
        })
        .collect();
    std::fs::remove_dir_all(runs.join("friction-0.2-seed-2")).unwrap();
    let partial = summary("friction-0.6-seed-1");
    let text = std::fs::read_to_string(&partial).unwrap();
    std::fs::write(
        &partial,
        text.replace("\"status\": \"complete\"", "\"status\": \"partial\""),
    )
    .unwrap();
    let partial_before = mtime(&partial);
    let o = run_sweep(&file, &out);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("2 of 4 runs are complete already: skipped"),
        "{}",
        stderr(&o)
    );
    for (k, (t, text)) in kept.iter().zip(&before) {
        assert_eq!(mtime(&summary(k)), *t, "{k} was run again");
        assert_eq!(&std::fs::read_to_string(summary(k)).unwrap(), text);
    }
    assert!(
        mtime(&partial) > partial_before,
        "the partial run was not rerun"
    );
    let (head, rows) = csv_rows(&out.join("sweep.csv"));
    assert_eq!(rows.len(), 4);
    assert!(
        rows.iter().all(|r| r[col(&head, "status")] == "complete"),
        "{rows:?}"
    );
    // A third call has nothing to do.
    let o = run_sweep(&file, &out);
    assert!(
        stderr(&o).contains("4 of 4 runs are complete already"),
        "{}",
        stderr(&o)
    );
    // A complete run on other backends is not this sweep's: refused, nothing touched.
    let other = summary("friction-0.2-seed-1");
    let text = std::fs::read_to_string(&other).unwrap();
    std::fs::write(
        &other,
        text.replace(
            "\"fluid_backend\": \"native\"",
            "\"fluid_backend\": \"openfoam\"",
        ),
    )
    .unwrap();
    let t = mtime(&summary("friction-0.6-seed-2"));
    let o = run_sweep(&file, &out);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("other backends"), "{}", stderr(&o));
    assert_eq!(mtime(&summary("friction-0.6-seed-2")), t);
}

#[test]
fn a_signal_to_the_sweep_stops_its_runs_partial_and_a_restart_finishes_them() {
    let dir = tempfile::tempdir().unwrap();
    // Runs long enough to be caught running (a few seconds each), one at a time.
    let file = sweep_file(
        dir.path(),
        "[vary]\n\"particles.poisson_ratio\" = [0.2, 0.3]\n[set]\n\"time.fracture_volumes\" = 3.0\n",
    );
    let out = dir.path().join("out");
    let child = Command::new(env!("CARGO_BIN_EXE_fracseal"))
        .args([
            "sweep",
            file.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--jobs",
            "1",
        ])
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let first = out.join("runs/poisson_ratio-0.2-seed-1/timeseries.csv");
    let t0 = Instant::now();
    while std::fs::metadata(&first).map_or(true, |m| m.len() < 400) {
        assert!(
            t0.elapsed() < Duration::from_secs(60),
            "the first run never wrote rows"
        );
        std::thread::sleep(Duration::from_millis(50));
    }
    unsafe { libc::kill(child.id() as i32, libc::SIGTERM) };
    let o = child.wait_with_output().unwrap();
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(143), "{err}");
    assert!(
        err.contains("1 not started") && err.contains("resume"),
        "{err}"
    );
    let s: serde_json::Value = serde_json::from_slice(
        &std::fs::read(out.join("runs/poisson_ratio-0.2-seed-1/summary.json")).unwrap(),
    )
    .unwrap();
    assert_eq!(s["status"], "partial", "{s}");
    assert!(s["reason"].as_str().unwrap().contains("SIGTERM"), "{s}");
    assert!(!out
        .join("runs/poisson_ratio-0.3-seed-1/summary.json")
        .exists());
    let (head, rows) = csv_rows(&out.join("sweep.csv"));
    let status: Vec<&str> = rows
        .iter()
        .map(|r| r[col(&head, "status")].as_str())
        .collect();
    assert_eq!(status, ["partial", "not run"]);
    // Again: both run to the end.
    let o = run_sweep(&file, &out);
    assert!(o.status.success(), "{}", stderr(&o));
    let (head, rows) = csv_rows(&out.join("sweep.csv"));
    assert!(
        rows.iter().all(|r| r[col(&head, "status")] == "complete"),
        "{rows:?}"
    );
}

#[test]
fn every_sweep_in_cases_loads_with_every_point_valid() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("cases/sweeps");
    let mut n = 0;
    for e in std::fs::read_dir(&dir).unwrap() {
        let path = e.unwrap().path();
        let s = fracseal::sweep::Sweep::load(&path, &[])
            .unwrap_or_else(|e| panic!("{}: {e:#}", path.display()));
        let name = path.file_name().unwrap().to_str().unwrap();
        assert!(!s.points.is_empty(), "{name}");
        // The paper's sweeps run two seeds a point on the paper's wedge, three where the
        // paper's regime changes (issue 33); the studies of the paper's wedge (issue 17)
        // several; the quick ones at least three.
        if name.starts_with("paper-") || name.starts_with("study-") {
            let seeds = if name.starts_with("paper-") {
                2..=3
            } else {
                3..=10
            };
            for p in &s.points {
                assert!(
                    seeds.contains(&p.runs.len()),
                    "{name}, {}: {} seeds",
                    p.name,
                    p.runs.len()
                );
            }
            assert_eq!(
                s.base_case.fracture,
                fracseal::case::Fracture::default(),
                "{name}"
            );
        } else {
            assert!(s.seeds.len() >= 3, "{name}");
        }
        n += 1;
    }
    assert_eq!(n, 17);
    let f = fracseal::sweep::Sweep::load(&dir.join("ci-friction.toml"), &[]).unwrap();
    let names: Vec<&str> = f.points.iter().map(|p| p.name.as_str()).collect();
    assert_eq!(
        names,
        [
            "friction-0",
            "friction-0.2",
            "friction-0.4",
            "friction-0.6",
            "friction-0.8",
            "friction-1"
        ]
    );
    assert_eq!(f.runs().count(), 48);
}

/// `--emit slurm` writes the sweep as a job array: one task per run in runs.txt and a
/// sweep.slurm that runs task i's case. Run here as SLURM would (bash with
/// SLURM_ARRAY_TASK_ID = 0..N-1, no scheduler), the tasks give the local sweep's runs:
/// timeseries.csv byte for byte, summary.json apart from the volatile keys; and the tables
/// `sweep collect` writes from the emitted folder equal the local sweep's.
#[test]
fn the_emitted_slurm_array_run_task_by_task_equals_the_local_sweep() {
    let dir = tempfile::tempdir().unwrap();
    let file = sweep_file(dir.path(), TINY);
    let (local, array) = (dir.path().join("local"), dir.path().join("array"));
    let o = run_sweep(&file, &local);
    assert!(o.status.success(), "{}", stderr(&o));
    let (names, script) = emit_slurm(&file, &array, &["--time", "0:30:00"]);
    assert_eq!(names.len(), 4, "2 points x 2 seeds");
    assert!(script.contains("#SBATCH --array=0-3"), "{script}");
    assert!(script.contains("#SBATCH --time=0:30:00"), "{script}");
    for task in 0..names.len() {
        let o = Command::new("bash")
            .arg("sweep.slurm")
            .current_dir(&array)
            .env("SLURM_ARRAY_TASK_ID", task.to_string())
            .env("FRACSEAL", env!("CARGO_BIN_EXE_fracseal"))
            .env_remove("SLURM_JOB_ID")
            .output()
            .unwrap();
        assert!(o.status.success(), "task {task}: {}", stderr(&o));
    }
    // A task of a complete run does nothing.
    let o = Command::new("bash")
        .arg("sweep.slurm")
        .current_dir(&array)
        .env("SLURM_ARRAY_TASK_ID", "0")
        .env("FRACSEAL", "/nonexistent/fracseal")
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    assert_same_runs(&local, &array, &names);
    assert_collect_equals_local(&local, &array);
}

/// The same sweep called again with a larger `time.fracture_volumes` (`--set`) runs each
/// complete run on from its final checkpoint (`run --resume DIR --fracture-volumes V`): every
/// run folder then holds the time series and case of the sweep run to the larger end from the
/// start, byte for byte.
#[test]
fn a_sweep_given_a_larger_end_volume_runs_its_complete_runs_on() {
    let dir = tempfile::tempdir().unwrap();
    let file = sweep_file(dir.path(), TINY);
    let (out, fresh) = (dir.path().join("out"), dir.path().join("fresh"));
    let o = run_sweep(&file, &out);
    assert!(o.status.success(), "{}", stderr(&o));
    let longer = |to: &Path| {
        fracseal(&[
            "sweep",
            file.to_str().unwrap(),
            "--out",
            to.to_str().unwrap(),
            "--jobs",
            "2",
            "--set",
            "time.fracture_volumes=0.4",
        ])
    };
    let o = longer(&out);
    assert!(o.status.success(), "{}", stderr(&o));
    let o = longer(&fresh);
    assert!(o.status.success(), "{}", stderr(&o));
    let names: Vec<_> = std::fs::read_dir(fresh.join("runs"))
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(names.len(), 4);
    for name in &names {
        let (a, b) = (out.join("runs").join(name), fresh.join("runs").join(name));
        let log = std::fs::read_to_string(a.join("run.log")).unwrap();
        assert!(
            log.contains("the end volume is now 0.4 fracture volumes (was 0.2"),
            "{name:?} was not run on: {log}"
        );
        for file in ["timeseries.csv", "case.toml"] {
            assert!(
                std::fs::read(a.join(file)).unwrap() == std::fs::read(b.join(file)).unwrap(),
                "{name:?}: {file} differs from the sweep run to 0.4 from the start"
            );
        }
    }
}

/// b78a3a1: a sweep run whose checkpoint was corrupt was resumed again at every rerun, each
/// refused the same way, the console showing the run's old reason. Now a checkpoint that
/// does not read is no resume point: the rerun starts that run again, and it completes.
#[test]
fn a_run_with_a_corrupt_checkpoint_is_started_again_not_retried_for_ever() {
    let dir = tempfile::tempdir().unwrap();
    let file = sweep_file(
        dir.path(),
        "[vary]\n\"particles.poisson_ratio\" = [0.2]\n[set]\n\"time.fracture_volumes\" = 3.0\n",
    );
    let out = dir.path().join("out");
    let child = Command::new(env!("CARGO_BIN_EXE_fracseal"))
        .args(["sweep", file.to_str().unwrap(), "--out"])
        .arg(&out)
        .args(["--jobs", "1"])
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let run = out.join("runs/poisson_ratio-0.2-seed-1");
    let t0 = Instant::now();
    while std::fs::metadata(run.join("timeseries.csv")).map_or(true, |m| m.len() < 400) {
        assert!(t0.elapsed() < Duration::from_secs(60), "no rows");
        std::thread::sleep(Duration::from_millis(50));
    }
    unsafe { libc::kill(child.id() as i32, libc::SIGTERM) };
    let o = child.wait_with_output().unwrap();
    assert_eq!(o.status.code(), Some(143), "{}", stderr(&o));
    let bin = run.join("checkpoint/run.bin");
    let mut bytes = std::fs::read(&bin).unwrap();
    let at = bytes.len() / 2;
    for b in &mut bytes[at..at + 8] {
        *b = !*b;
    }
    std::fs::write(&bin, &bytes).unwrap();
    let o = run_sweep(&file, &out);
    assert!(o.status.success(), "{}", stderr(&o));
    let s: serde_json::Value =
        serde_json::from_slice(&std::fs::read(run.join("summary.json")).unwrap()).unwrap();
    assert_eq!(s["status"], "complete", "{s}");
    assert!(s.get("resumed_at_steps").is_none(), "it was resumed: {s}");
}
