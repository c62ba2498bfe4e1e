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
