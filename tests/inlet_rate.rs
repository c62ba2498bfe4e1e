//! `inlet.mode = "rate"` on the quick case (issue 34): a pump's slurry rate holds while the
//! seal forms, and the inlet pressure rises above the fixed-velocity run's.
//!
//! Both runs to 3 fracture volumes (the quick case bridges at about 2), side by side on one
//! thread each. The rate is the velocity run's clear-fluid slurry rate, U W_fi H / (1 - c):
//! the runs start alike, and part once the first cells pack (the velocity inlet's flux eps U A
//! falls there; the rate inlet raises U to hold it).

use std::path::{Path, PathBuf};

mod support;
use support::results::{bin, case_path};

fn variant(dir: &Path, name: &str, inlet: &str) -> PathBuf {
    let text = std::fs::read_to_string(case_path("wedge-quick.toml")).unwrap();
    let text = text.replace("fracture_volumes = 6.0", "fracture_volumes = 3.0");
    let path = dir.join(name);
    std::fs::write(&path, format!("{text}\n[inlet]\n{inlet}\n")).unwrap();
    path
}

/// The time series as columns by header.
fn columns(out: &Path) -> std::collections::HashMap<String, Vec<f64>> {
    let text = std::fs::read_to_string(out.join("timeseries.csv")).unwrap();
    let mut lines = text.lines();
    let header: Vec<String> = lines.next().unwrap().split(',').map(String::from).collect();
    let mut cols: std::collections::HashMap<String, Vec<f64>> =
        header.iter().map(|h| (h.clone(), Vec::new())).collect();
    for line in lines {
        for (h, v) in header.iter().zip(line.split(',')) {
            cols.get_mut(h).unwrap().push(v.parse().unwrap_or(f64::NAN));
        }
    }
    cols
}

fn summary(out: &Path) -> serde_json::Value {
    serde_json::from_slice(&std::fs::read(out.join("summary.json")).unwrap()).unwrap()
}

#[test]
fn a_rate_inlet_holds_the_slurry_rate_while_the_seal_forms() {
    let dir = tempfile::tempdir().unwrap();
    // The quick case's inlet: W_fi = 1 mm, H = 10 mm, U = 1 m/s, c = 0.1.
    let (u, area, c) = (1.0, 1e-3 * 1e-2, 0.1);
    let rate = u * area / (1.0 - c);
    let runs = [
        (
            "velocity",
            variant(dir.path(), "velocity.toml", "mode = \"velocity\""),
        ),
        (
            "rate",
            variant(
                dir.path(),
                "rate.toml",
                &format!("mode = \"rate\"\nrate = {rate:?}"),
            ),
        ),
    ];
    let handles: Vec<_> = runs
        .iter()
        .map(|(name, case)| {
            let out = dir.path().join(name);
            let case = case.clone();
            std::thread::spawn(move || {
                let o = bin()
                    .arg("run")
                    .arg(&case)
                    .arg("--out")
                    .arg(&out)
                    .args(["--quiet", "--threads", "1"])
                    .output()
                    .unwrap();
                assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
                out
            })
        })
        .collect();
    let outs: Vec<PathBuf> = handles.into_iter().map(|h| h.join().unwrap()).collect();
    let (velocity, pumped) = (&outs[0], &outs[1]);

    let v = columns(velocity);
    let r = columns(pumped);
    // The slurry rate of every row (window means of the fluid inflow over 1 - c).
    let worst = r["inlet_flow_m3_s"]
        .iter()
        .map(|q| (q / (1.0 - c) / rate - 1.0).abs())
        .fold(0.0f64, f64::max);
    let s_v = summary(velocity);
    let s_r = summary(pumped);
    let f = |s: &serde_json::Value, k: &str| s[k].as_f64().unwrap_or(f64::NAN);
    let min_v = v["inlet_flow_m3_s"]
        .iter()
        .cloned()
        .fold(f64::INFINITY, f64::min);
    println!(
        "rate inlet: slurry rate within {:.2e} of {rate:.4e} m3/s over {} rows; the velocity \
         inlet's fell to {:.1} % of it. Sealed: velocity {}, rate {}; filtered maximum pressure \
         difference {:.0} Pa (velocity) against {:.0} Pa (rate); final {:.0} against {:.0} Pa",
        worst,
        r["inlet_flow_m3_s"].len(),
        100.0 * min_v / (1.0 - c) / rate,
        s_v["sealed"],
        s_r["sealed"],
        f(&s_v, "max_pressure_difference_filtered_pa"),
        f(&s_r, "max_pressure_difference_filtered_pa"),
        f(&s_v, "final_pressure_difference_pa"),
        f(&s_r, "final_pressure_difference_pa"),
    );
    assert!(worst < 1e-3, "the slurry rate moved by {worst:e}");
    assert_eq!(s_r["sealed"], true, "the pumped run seals");
    // The seal forms: the velocity inlet's flux fell, which the rate inlet did not allow.
    assert!(
        min_v / (1.0 - c) / rate < 0.95,
        "the velocity inlet's flow held at {min_v:e}"
    );
    assert!(
        f(&s_r, "max_pressure_difference_filtered_pa")
            > f(&s_v, "max_pressure_difference_filtered_pa"),
        "the pump's pressure rises above the fixed velocity's"
    );
    assert!(
        f(&s_r, "final_pressure_difference_pa") > f(&s_v, "final_pressure_difference_pa"),
        "and ends above it"
    );
}

/// A rate-inlet run (its inlet velocity set every step from the void fraction) and a pressure
/// inlet on a table, each stopped and resumed: the run that never stopped.
#[test]
fn rate_and_pressure_inlets_resume_into_the_same_run() {
    use support::resume::{resume, signal, start, wait_for_run};
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(case_path("wedge-ci.toml")).unwrap();
    let text = text.replacen("[output]", "[output]\ncheckpoint_interval = 1000.0", 1);
    for (name, inlet) in [
        ("rate", "mode = \"rate\"\nrate = 5.6e-6"),
        (
            "pressure",
            "mode = \"pressure\"\npressure_table = [[0.0, 2.5e3], [0.02, 6e4], [0.04, 1e5]]",
        ),
    ] {
        let case = dir.path().join(format!("{name}.toml"));
        std::fs::write(&case, format!("{text}\n[inlet]\n{inlet}\n")).unwrap();
        let (whole, stopped) = (
            dir.path().join(format!("{name}-whole")),
            dir.path().join(format!("{name}-stopped")),
        );
        let o = bin()
            .args(["run", "--quiet", "--threads", "1"])
            .arg(&case)
            .arg("--out")
            .arg(&whole)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let mut child = start(&case, &stopped, "1", &[]);
        wait_for_run(&mut child, &stopped, "200 rows", 300, || {
            std::fs::read_to_string(stopped.join("timeseries.csv"))
                .is_ok_and(|t| t.lines().count() > 200)
        });
        signal(&child, "TERM");
        assert!(!child.wait().unwrap().success());
        let o = resume(&stopped, "1");
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let (a, b) = (
            std::fs::read(whole.join("timeseries.csv")).unwrap(),
            std::fs::read(stopped.join("timeseries.csv")).unwrap(),
        );
        assert!(a == b, "{name}: the resumed run differs from the whole one");
        println!(
            "{name} inlet: resumed run identical ({} rows)",
            a.split(|c| *c == b'\n').count()
        );
    }
}
