//! Blends (issue 35): a two-size case on the CI wedge (cases/wedge-ci-bidisperse.toml) run by
//! the native DEM over five seeds and by LIGGGHTS (native fluid) on the first, through the
//! binary. LIGGGHTS against the native spread with the band of tests/external_pairs.rs: the
//! same sealed verdict, the seal depth within the native mean +- 5 standard deviations or +- 2
//! cells, the filtered maximum pressure difference within +- 5 standard deviations or 20 %,
//! whichever band is wider. Both inject the blend as given (D10 the fines, D90 the coarse).

use std::path::Path;
use std::time::Instant;

mod support;
use support::jobs::{f, mean_std, run_all, summary, Job};

#[test]
fn a_two_size_blend_seals_alike_in_the_native_dem_and_liggghts() {
    support::liggghts::require_liggghts();
    let case_path = Path::new(env!("CARGO_MANIFEST_DIR")).join("cases/wedge-ci-bidisperse.toml");
    let text = std::fs::read_to_string(&case_path).unwrap();
    let case = fracseal::case::Case::from_toml(&text, "wedge-ci-bidisperse.toml").unwrap();
    let tmp = tempfile::tempdir().unwrap();
    let mut jobs = vec![Job {
        name: "native+liggghts".into(),
        case: case_path.clone(),
        fluid: "native",
        particles: "liggghts",
        out: tmp.path().join("liggghts"),
    }];
    for seed in 1..=5u64 {
        let c = tmp.path().join(format!("seed{seed}.toml"));
        std::fs::write(&c, format!("{text}\n[injection]\nseed = {seed}\n")).unwrap();
        jobs.push(Job {
            name: format!("native seed {seed}"),
            case: c,
            fluid: "native",
            particles: "native",
            out: tmp.path().join(format!("native-{seed}")),
        });
    }
    let t = Instant::now();
    run_all(&jobs, 2);
    println!("six runs: {:.0} s", t.elapsed().as_secs_f64());
    let ext = summary(&jobs[0].out);
    let native: Vec<_> = jobs[1..].iter().map(|j| summary(&j.out)).collect();
    for (j, s) in jobs.iter().zip(std::iter::once(&ext).chain(&native)) {
        println!(
            "{}: sealed {}, depth {:.2} mm, max dp filtered {:.0} Pa, porosity {:.4}, created {}, removed {}, seal D10/D50/D90 {:?} {:?} {:?} m, first bridges {:?} m",
            j.name,
            s["sealed"],
            1e3 * f(s, "seal_depth_m"),
            f(s, "max_pressure_difference_filtered_pa"),
            f(s, "seal_porosity"),
            s["particles_created"],
            s["particles_removed"],
            s["seal_d10_m"],
            s["seal_d50_m"],
            s["seal_d90_m"],
            s["first_bridge_diameter_m"],
        );
        assert_eq!(s["status"], "complete", "{}", j.name);
        // The blend as given: by volume, D10 among the fines and D90 among the coarse.
        assert_eq!(f(s, "injected_d10_m"), 0.25e-3, "{}", j.name);
        assert_eq!(f(s, "injected_d90_m"), 0.4e-3, "{}", j.name);
        // Fines leave through the 0.34 mm outlet; the coarse cannot.
        assert!(s["particles_removed"].as_u64().unwrap() > 0, "{}", j.name);
    }
    let sealed: Vec<bool> = native.iter().map(|s| s["sealed"] == true).collect();
    assert!(
        sealed.iter().all(|s| *s),
        "every native seed seals: {sealed:?}"
    );
    assert_eq!(ext["sealed"], true, "LIGGGHTS seals as the native DEM does");
    let depths: Vec<f64> = native.iter().map(|s| f(s, "seal_depth_m")).collect();
    let dps: Vec<f64> = native
        .iter()
        .map(|s| f(s, "max_pressure_difference_filtered_pa"))
        .collect();
    let (dm, ds) = mean_std(&depths);
    let (pm, ps) = mean_std(&dps);
    let cell = case.fracture.length / case.mesh.nx as f64;
    let depth_half = (5.0 * ds).max(2.0 * cell);
    let dp_half = (5.0 * ps).max(0.2 * pm);
    let (d, p) = (
        f(&ext, "seal_depth_m"),
        f(&ext, "max_pressure_difference_filtered_pa"),
    );
    println!(
        "native over 5 seeds: depth {:.2} +- {:.2} mm, max dp filtered {pm:.0} +- {ps:.0} Pa; LIGGGHTS: depth {:.2} mm ({:+.2} mm, band +- {:.2}), dp {p:.0} Pa ({:+.1} %, band +- {dp_half:.0} Pa)",
        1e3 * dm,
        1e3 * ds,
        1e3 * d,
        1e3 * (d - dm),
        1e3 * depth_half,
        100.0 * (p - pm) / pm
    );
    assert!(
        (d - dm).abs() <= depth_half,
        "seal depth {d} outside {dm} +- {depth_half}"
    );
    assert!(
        (p - pm).abs() <= dp_half,
        "max dp {p} outside {pm} +- {dp_half}"
    );
}

/// A blend's insertion state (the size drawn for the particle at the head of the queue, the
/// created diameters, the distribution) goes through a checkpoint: the two-size case run to 3
/// fracture volumes and resumed on to 6 (on two threads) equals the run to 6 from the start,
/// its time series byte for byte and its summary's size keys.
#[test]
fn a_blend_resumed_on_to_a_larger_end_volume_equals_the_run_that_never_stopped() {
    let case = Path::new(env!("CARGO_MANIFEST_DIR")).join("cases/wedge-ci-bidisperse.toml");
    let dir = tempfile::tempdir().unwrap();
    let run = |args: &[&str], out: &Path| {
        let o = std::process::Command::new(env!("CARGO_BIN_EXE_fracseal"))
            .args(["run", "--quiet"])
            .args(args)
            .arg("--out")
            .arg(out)
            .arg(&case)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    };
    let (whole, part) = (dir.path().join("whole"), dir.path().join("part"));
    run(&["--threads", "1"], &whole);
    run(
        &["--threads", "1", "--set", "time.fracture_volumes=3"],
        &part,
    );
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_fracseal"))
        .args(["run", "--quiet", "--threads", "2", "--resume"])
        .arg(&part)
        .args(["--fracture-volumes", "6"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let ts = |d: &Path| std::fs::read(d.join("timeseries.csv")).unwrap();
    assert!(
        ts(&whole) == ts(&part),
        "the resumed blend's time series differs"
    );
    let (a, b) = (summary(&whole), summary(&part));
    for k in [
        "particles_created",
        "injected_d10_m",
        "injected_d50_m",
        "injected_d90_m",
        "seal_d50_m",
        "first_bridge_diameter_m",
        "seal_depth_m",
    ] {
        assert_eq!(a[k], b[k], "{k}");
    }
}
