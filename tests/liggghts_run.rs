//! `fracseal run --particles liggghts`: a short coupled run of the baseline wedge (native
//! fluid, the coupler's particle stream) completes on LIGGGHTS and agrees with the native DEM.

mod support;
use support::liggghts::*;

use std::process::Command;

fn run(dir: &std::path::Path, case: &std::path::Path, particles: &str) -> serde_json::Value {
    let out = dir.join(particles);
    let st = Command::new(env!("CARGO_BIN_EXE_fracseal"))
        .args(["run", "-q", "--particles", particles, "--out"])
        .arg(&out)
        .arg(case)
        .output()
        .unwrap();
    assert!(
        st.status.success(),
        "fracseal run --particles {particles} failed:\n{}",
        String::from_utf8_lossy(&st.stderr)
    );
    let text = std::fs::read_to_string(out.join("summary.json")).unwrap();
    serde_json::from_str(&text).unwrap()
}

#[test]
fn coupled_run_on_liggghts_matches_native() {
    require_liggghts();
    let tmp = tempfile::tempdir().unwrap();
    let case = tmp.path().join("quick.toml");
    std::fs::write(
        &case,
        "title = \"quick\"\n[time]\nfracture_volumes = 0.01\n",
    )
    .unwrap();
    let (l, n) = (
        run(tmp.path(), &case, "liggghts"),
        run(tmp.path(), &case, "native"),
    );
    for s in [&l, &n] {
        assert_eq!(s["status"], "complete", "{s}");
    }
    assert_eq!(l["particle_backend"], "liggghts");
    assert_eq!(l["particles_created"], n["particles_created"]);
    assert_eq!(l["particles_at_end"], n["particles_at_end"]);
    let dp = |s: &serde_json::Value| s["final_pressure_difference_pa"].as_f64().unwrap();
    let q = |s: &serde_json::Value| s["final_outlet_flow_m3_s"].as_f64().unwrap();
    println!(
        "final pressure difference: LIGGGHTS {:.3} Pa, native {:.3} Pa; outflow {:.6e} vs {:.6e} m3/s",
        dp(&l),
        dp(&n),
        q(&l),
        q(&n)
    );
    assert!((dp(&l) / dp(&n) - 1.0).abs() < 0.01);
    assert!((q(&l) / q(&n) - 1.0).abs() < 0.01);
}
