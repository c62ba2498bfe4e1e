//! `fracseal check`: bad input exits non-zero naming the key; the baseline prints its derived
//! quantities, among them the DEM step's fraction of the Rayleigh time.

use std::process::Command;

fn check(text: &str) -> (bool, String, String) {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("case.toml");
    std::fs::write(&path, text).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_fracseal"))
        .arg("check")
        .arg(&path)
        .output()
        .unwrap();
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stdout).into(),
        String::from_utf8_lossy(&out.stderr).into(),
    )
}

#[test]
fn negative_viscosity_is_rejected_with_its_key_and_line() {
    let (ok, _, err) = check("[fluid]\ndensity = 1700.0\nviscosity = -0.01\n");
    assert!(!ok);
    assert!(err.contains("fluid.viscosity"), "{err}");
    assert!(err.contains(":3"), "line number missing: {err}");
    assert!(!err.contains("panicked"), "{err}");
}

#[test]
fn unknown_key_is_rejected_with_its_name() {
    let (ok, _, err) = check("[particles]\ndiameterr = 3e-4\n");
    assert!(!ok);
    assert!(err.contains("diameterr"), "{err}");
    assert!(err.contains("line 2") || err.contains(":2"), "{err}");
}

#[test]
fn missing_file_is_a_clear_error() {
    let out = Command::new(env!("CARGO_BIN_EXE_fracseal"))
        .args(["check", "/nonexistent/case.toml"])
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("/nonexistent/case.toml") && err.contains("cannot read"),
        "{err}"
    );
}

#[test]
fn baseline_prints_the_rayleigh_fraction() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/cases/wedge-baseline.toml");
    let out = Command::new(env!("CARGO_BIN_EXE_fracseal"))
        .arg("check")
        .arg(path)
        .output()
        .unwrap();
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    let line = text
        .lines()
        .find(|l| l.starts_with("DEM step / Rayleigh time"))
        .expect(&text);
    let pct: f64 = line
        .split_whitespace()
        .rev()
        .nth(1)
        .unwrap()
        .parse()
        .unwrap();
    assert!(pct > 10.0 && pct <= 100.0, "{line}");
    let json = Command::new(env!("CARGO_BIN_EXE_fracseal"))
        .args(["check", "--json", path])
        .output()
        .unwrap();
    let v: serde_json::Value = serde_json::from_slice(&json.stdout).unwrap();
    assert!(v["derived"]["dem_step_rayleigh_fraction"].as_f64().unwrap() * 100.0 - pct < 0.1);
    assert_eq!(v["case"]["mesh"]["nx"], 50);
}

/// With a cost model of this machine (as `bench run` saves it), `check` prints the estimated
/// wall time as a range, the case's coupling steps times the modelled cost per step, widened
/// by the model's two measured factors; without one (or with another machine's) it measures
/// a few seconds itself and estimates all the same; `--no-estimate` measures nothing.
#[test]
fn check_estimates_the_wall_time_from_the_cost_model() {
    let dir = tempfile::tempdir().unwrap();
    let model = dir.path().join("cost.json");
    let case = dir.path().join("case.toml");
    std::fs::write(&case, "[time]\nfracture_volumes = 2.0\n").unwrap();
    let run = |model: &std::path::Path| {
        let o = Command::new(env!("CARGO_BIN_EXE_fracseal"))
            .args(["check", "--json"])
            .arg(&case)
            .env("FRACSEAL_COST_MODEL", model)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        serde_json::from_slice::<serde_json::Value>(&o.stdout).unwrap()
    };
    let measured = run(&model);
    assert!(
        measured["estimate"]["high_s"].as_f64().unwrap() > 0.0,
        "no model: an estimate from a measurement made now"
    );
    assert!(
        measured["cost_model"]["state"]
            .as_str()
            .unwrap()
            .contains("measured by `fracseal check` just now"),
        "{measured}"
    );
    assert!(!model.exists(), "check saves no model");
    let write = |host: &str| {
        let m = fracseal::run::cost::CostModel {
            host: host.into(),
            measured_utc: "2026-12-16T00:00:00Z".into(),
            state: "a test".into(),
            seconds_per_particle_step: vec![(1, 1e-7)],
            seconds_per_cell_step: 0.0,
            sleeping: None,
        };
        std::fs::write(&model, serde_json::to_string(&m).unwrap()).unwrap();
    };
    write("another-machine");
    assert!(
        run(&model)["cost_model"]["state"] != "a test",
        "another machine's model is ignored"
    );
    write(&fracseal::run::results::host_name());
    let out = run(&model);
    let (e, d) = (&out["estimate"], &out["derived"]);
    let steps = d["coupling_steps"].as_f64().unwrap();
    let sub = d["dem_steps_per_coupling"].as_f64().unwrap();
    let expect = |n: f64| steps * n * sub * 1e-7;
    let (lo, hi) = (e["low_s"].as_f64().unwrap(), e["high_s"].as_f64().unwrap());
    let (a, b) = (
        expect(e["particles_no_seal"].as_f64().unwrap()),
        expect(e["particles_sealed"].as_f64().unwrap()),
    );
    use fracseal::run::cost::{RUN_OVER_BED, STREAM_OVER_BED};
    assert!(
        (lo - STREAM_OVER_BED * a.min(b)).abs() < 1e-6 * hi
            && (hi - RUN_OVER_BED * a.max(b)).abs() < 1e-6 * hi
    );
    assert!(hi > lo && lo > 0.0);
    let text = Command::new(env!("CARGO_BIN_EXE_fracseal"))
        .arg("check")
        .arg(&case)
        .env("FRACSEAL_COST_MODEL", &model)
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&text.stdout);
    assert!(text.contains("estimated wall time here"), "{text}");
    let quiet = Command::new(env!("CARGO_BIN_EXE_fracseal"))
        .args(["check", "--no-estimate"])
        .arg(&case)
        .env("FRACSEAL_COST_MODEL", dir.path().join("none.json"))
        .output()
        .unwrap();
    assert!(quiet.status.success());
    assert!(!String::from_utf8_lossy(&quiet.stdout).contains("estimated wall time"));
    assert!(!String::from_utf8_lossy(&quiet.stderr).contains("measuring"));
}

/// `check --fluid openfoam` / `--particles liggghts` (what job.slurm runs before it starts an
/// external pair) names the missing program and exits non-zero.
#[test]
fn check_names_a_missing_external_program() {
    let dir = tempfile::tempdir().unwrap();
    let case = dir.path().join("case.toml");
    std::fs::write(&case, "").unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_fracseal"))
        .args(["check", "--no-estimate", "--fluid", "openfoam"])
        .arg(&case)
        .env("FRACSEAL_OPENFOAM_SOLVER", dir.path().join("no-solver"))
        .output()
        .unwrap();
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("no-solver is not a file"));
    let o = Command::new(env!("CARGO_BIN_EXE_fracseal"))
        .args(["check", "--no-estimate", "--particles", "liggghts"])
        .arg(&case)
        .env("FRACSEAL_LIGGGHTS", dir.path().join("no-liggghts"))
        .output()
        .unwrap();
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("is not on PATH") && err.contains("FRACSEAL_LIGGGHTS"),
        "{err}"
    );
}
