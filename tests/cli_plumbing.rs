//! Unix plumbing: no command panics when its stdout is a closed pipe (`fracseal check CASE |
//! head -1`): check, generate, run, sweep, bench, explain, completions, man, --help here, compare in
//! compare_cli.rs (validate prints through the same path; it takes minutes, so it is not run
//! here); shell completions and the man page are generated.

mod support;
use support::results::{bin, case_path, stderr};

fn closed_pipe(args: &[&str]) {
    support::results::assert_quiet_on_closed_pipe(args);
}

#[test]
fn no_command_panics_on_a_closed_pipe() {
    let case_file = case_path("wedge-ci.toml");
    let case = case_file.to_str().unwrap();
    let dir = tempfile::tempdir().unwrap();
    let gen = dir.path().join("gen");
    closed_pipe(&["check", case]);
    closed_pipe(&["check", "--json", case]);
    closed_pipe(&["generate", case, "--out", gen.to_str().unwrap()]);
    closed_pipe(&["completions", "bash"]);
    closed_pipe(&["man"]);
    closed_pipe(&["--help"]);
    closed_pipe(&["explain"]);
    closed_pipe(&[
        "bench",
        "dem",
        "--count",
        "300",
        "--steps",
        "5",
        "--settle-steps",
        "5",
    ]);
    // run prints its summary at the end: a short run (0.05 fracture volumes).
    let short = dir.path().join("short.toml");
    let text = std::fs::read_to_string(&case_file)
        .unwrap()
        .replace("fracture_volumes = 6.0", "fracture_volumes = 0.05");
    std::fs::write(&short, text).unwrap();
    let out = dir.path().join("run");
    closed_pipe(&[
        "run",
        short.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(out.join("summary.json").is_file());
    // sweep prints its points and verdicts at the end: one point of the same short run.
    let sweep = dir.path().join("sweep.toml");
    std::fs::write(
        &sweep,
        format!(
            "base = \"{}\"\n[vary]\n\"particles.poisson_ratio\" = [0.3]\n",
            short.display()
        ),
    )
    .unwrap();
    let sweep_out = dir.path().join("sweep");
    closed_pipe(&[
        "sweep",
        sweep.to_str().unwrap(),
        "--out",
        sweep_out.to_str().unwrap(),
    ]);
    assert!(sweep_out.join("regime.csv").is_file());
}

#[test]
fn completions_and_man_page_name_every_command() {
    for shell in ["bash", "zsh", "fish"] {
        let o = bin().args(["completions", shell]).output().unwrap();
        assert!(o.status.success());
        let text = String::from_utf8(o.stdout).unwrap();
        for cmd in [
            "check", "run", "compare", "generate", "validate", "bench", "sweep",
        ] {
            assert!(text.contains(cmd), "{shell} completions lack {cmd}");
        }
    }
    let o = bin().arg("man").output().unwrap();
    assert!(o.status.success());
    let man = String::from_utf8(o.stdout).unwrap();
    assert!(
        man.starts_with(".ie") || man.contains(".TH"),
        "roff: {}",
        &man[..80.min(man.len())]
    );
    assert!(man.contains("fracseal"));
    // One page per command (issue 31: b78a3a1's single page referred to fracseal-check(1)
    // and others that did not exist): every page a SUBCOMMANDS section names is written,
    // and each command's page prints alone.
    let dir = tempfile::tempdir().unwrap();
    let o = bin()
        .arg("man")
        .arg("--dir")
        .arg(dir.path())
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let pages: Vec<String> = std::fs::read_dir(dir.path())
        .unwrap()
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .collect();
    for cmd in [
        "check",
        "run",
        "compare",
        "generate",
        "validate",
        "bench",
        "bench-run",
        "sweep",
        "sweep-collect",
        "explain",
        "man",
    ] {
        assert!(
            pages.contains(&format!("fracseal-{cmd}.1")),
            "{cmd}: {pages:?}"
        );
    }
    for page in &pages {
        let text = std::fs::read_to_string(dir.path().join(page)).unwrap();
        for (at, _) in text.match_indices("(1)") {
            let start = text[..at]
                .rfind(|c: char| c.is_whitespace())
                .map_or(0, |i| i + 1);
            let named = text[start..at].replace("\\-", "-");
            if named.starts_with("fracseal") {
                assert!(
                    pages.contains(&format!("{named}.1")),
                    "{page} names {named}(1), which has no page"
                );
            }
        }
    }
    let o = bin().args(["man", "bench", "run"]).output().unwrap();
    let page = String::from_utf8(o.stdout).unwrap();
    assert!(
        page.contains(".TH fracseal-bench-run") && page.contains("sleep"),
        "{page}"
    );
}

/// `bench dem --count` beyond what fits is a clear error before anything is allocated.
#[test]
fn bench_dem_refuses_a_count_that_cannot_fit() {
    for count in ["4611686018427387904", "1000000000000"] {
        let o = bin()
            .args([
                "bench",
                "dem",
                "--count",
                count,
                "--steps",
                "1",
                "--settle-steps",
                "1",
            ])
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(1), "{err}");
        assert!(
            err.contains("spheres of radius") && !err.contains("panicked"),
            "{err}"
        );
    }
}

/// `bench run` prints its figures as JSON: one entry per thread count, phases that add up to
/// the timed wall time (within the untimed bookkeeping between phases).
#[test]
fn bench_run_reports_phases_that_add_up() {
    // The cost model it saves goes to a scratch file, not the user's ~/.cache.
    let dir = tempfile::tempdir().unwrap();
    let o = bin()
        .args(["bench", "run", "--count", "400", "--steps", "2", "--json"])
        .env("FRACSEAL_COST_MODEL", dir.path().join("cost.json"))
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let runs = v["runs"].as_array().unwrap();
    assert!(!runs.is_empty());
    assert!(
        v["liggghts"].is_null(),
        "no LIGGGHTS figures without --particles liggghts"
    );
    assert!(
        dir.path().join("cost.json").is_file(),
        "the cost model is saved"
    );
    for r in runs {
        assert!(r["particle_steps_per_second"].as_f64().unwrap() > 0.0);
        // The bed stays in the wedge (its flow is found with the particles held first).
        assert!(r["particles"].as_u64().unwrap() >= 390, "{r}");
        let top: f64 = r["phases"]
            .as_array()
            .unwrap()
            .iter()
            .filter(|p| !p[0].as_str().unwrap().starts_with("  of which"))
            .map(|p| p[1].as_f64().unwrap())
            .sum();
        assert!(
            top > 0.5 && top <= 1.0 + 1e-9,
            "phase shares add up to {top}"
        );
    }
}

/// Only `run` and `sweep` catch SIGINT, SIGTERM and SIGHUP (to stop at the next step with a
/// true results folder); every other command keeps the default, so a signal ends a long
/// benchmark at once instead of being swallowed.
#[test]
fn a_signal_ends_a_benchmark_at_once() {
    use std::os::unix::process::ExitStatusExt;
    use std::time::{Duration, Instant};
    let mut child = bin()
        .args(["bench", "dem", "--count", "3000", "--steps", "100000000"])
        .args(["--settle-steps", "1"])
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // Signalled once the benchmark is under way: its packing is built and it says so.
    let mut err = support::wait::Lines::of(child.stderr.take().unwrap());
    err.wait_for("settling", Duration::from_secs(120));
    unsafe { libc::kill(child.id() as i32, libc::SIGTERM) };
    let t = Instant::now();
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        if t.elapsed() > Duration::from_secs(30) {
            let _ = child.kill();
            panic!("bench dem still running 30 s after SIGTERM");
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    assert_eq!(status.signal(), Some(libc::SIGTERM), "{status:?}");
}

/// Issue 30's smaller points: b78a3a1 read `check /dev/zero` without limit and hung on a
/// FIFO, ignored `run CASE --fracture-volumes 2`, and leaked serde's words
/// (`data did not match any variant of untagged enum DemStep`, `invalid type: string
/// "99999999999999999999", expected u64`). Each is now a plain refusal naming the file or
/// key, at once.
#[test]
fn bad_input_is_refused_in_plain_words_without_hanging() {
    use std::time::Duration;
    use support::wait::output_within;
    let dir = tempfile::tempdir().unwrap();
    let fifo = dir.path().join("case.fifo");
    let c = std::ffi::CString::new(fifo.to_str().unwrap()).unwrap();
    // SAFETY: mkfifo reads the C string it is given.
    assert_eq!(unsafe { libc::mkfifo(c.as_ptr(), 0o600) }, 0);
    let ci = support::results::case_path("wedge-ci.toml");
    let ci = ci.to_str().unwrap();
    let bad_step = dir.path().join("step.toml");
    std::fs::write(&bad_step, "[time]\ndem_step = \"fast\"\n").unwrap();
    let out = dir.path().join("never");
    for (args, said) in [
        (vec!["check", "/dev/zero"], "is not a regular file"),
        (
            vec!["check", fifo.to_str().unwrap()],
            "is not a regular file",
        ),
        (
            vec![
                "run",
                ci,
                "--fracture-volumes",
                "2",
                "--out",
                out.to_str().unwrap(),
            ],
            "--set time.fracture_volumes=2",
        ),
        (
            vec!["check", bad_step.to_str().unwrap()],
            "\"fast\" is not a DEM step: give \"auto\" or a step in seconds",
        ),
        (
            vec!["check", ci, "--set", "injection.seed=99999999999999999999"],
            "99999999999999999999 is too large for this key",
        ),
        (
            vec!["check", ci, "--set", "injection.seed=abc"],
            "got the text \"abc\"; expected a whole number",
        ),
    ] {
        let o = output_within(
            bin().args(&args),
            Duration::from_secs(60),
            &format!("{args:?}"),
        );
        let err = stderr(&o);
        assert!(!o.status.success(), "{args:?}");
        assert!(err.contains(said), "{args:?}: {err}");
        for leak in ["untagged enum", "invalid type", "expected u64", "Os {"] {
            assert!(!err.contains(leak), "{args:?}: {err}");
        }
    }
    assert!(!out.exists(), "the ignored --fracture-volumes run started");
}
