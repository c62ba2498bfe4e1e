//! All four backend pairs on cases/wedge-ci.toml, through the `fracseal` binary (issue 7):
//!
//! - every pair completes (each run's wall time is printed, not asserted: it measures the
//!   machine's load as much as fracseal);
//! - the summary names the backends, the external programs' versions and the case hash;
//! - openfoam+liggghts against native+native: sealed or not the same, and the seal depth and
//!   the time-filtered maximum pressure difference within the native mean +- 5 standard
//!   deviations over 5 seeds (`injection.seed` 1..=5, the 99 % prediction interval), or
//!   +- 2 cells (depth) and +- 20 % (pressure) where that band is narrower.
//!
//! The eight runs (five native seeds, three external pairs) go two at a time, each on one
//! thread, so the file takes about the sum of the runs over two.

use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

mod support;
use support::jobs::{f, mean_std, run_all, summary, Job};

fn case_path() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("cases/wedge-ci.toml")
}

#[test]
fn four_pairs_complete_and_the_external_pair_agrees_with_the_native_spread() {
    let tmp = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(case_path()).unwrap();
    let case = fracseal::case::Case::from_toml(&text, "wedge-ci.toml").unwrap();
    let mut jobs = Vec::new();
    // The external pairs first: they set the file's length.
    for (fl, pa) in [
        ("openfoam", "liggghts"),
        ("native", "liggghts"),
        ("openfoam", "native"),
    ] {
        jobs.push(Job {
            name: format!("{fl}+{pa}"),
            case: case_path(),
            fluid: fl,
            particles: pa,
            out: tmp.path().join(format!("{fl}-{pa}")),
        });
    }
    // Native seeds; seed 1 is the case's own (the default).
    assert_eq!(
        case.injection.seed, 1,
        "the CI case uses the default seed 1"
    );
    for seed in 1..=5u64 {
        let c = tmp.path().join(format!("ci-seed{seed}.toml"));
        std::fs::write(&c, format!("{text}\n[injection]\nseed = {seed}\n")).unwrap();
        jobs.push(Job {
            name: format!("native+native seed {seed}"),
            case: c,
            fluid: "native",
            particles: "native",
            out: tmp.path().join(format!("native-native-{seed}")),
        });
    }
    let t = Instant::now();
    run_all(&jobs, 2);
    println!("all eight runs: {:.0} s", t.elapsed().as_secs_f64());

    let native: Vec<Value> = (1..=5)
        .map(|s| summary(&tmp.path().join(format!("native-native-{s}"))))
        .collect();
    let hash = native[0]["case_hash"].as_str().unwrap().to_string();
    for j in &jobs[..3] {
        let s = summary(&j.out);
        println!(
            "{}: status {}, wall {:.1} s, sealed {}, depth {:.2} mm, max dp (filtered) {:.0} Pa, versions {} / {}\n  fluid exchange {}\n  particle exchange {}",
            j.name,
            s["status"],
            f(&s, "wall_time_s"),
            s["sealed"],
            1e3 * f(&s, "seal_depth_m"),
            f(&s, "max_pressure_difference_filtered_pa"),
            s["fluid_version"],
            s["particle_version"],
            s["fluid_exchange"],
            s["particle_exchange"],
        );
        assert_eq!(s["status"], "complete", "{}", j.name);
        assert_eq!(s["fluid_backend"], j.fluid);
        assert_eq!(s["particle_backend"], j.particles);
        assert_eq!(s["case_hash"], hash.as_str(), "one case, one hash");
        if j.fluid == "openfoam" {
            let v = s["fluid_version"].as_str().unwrap_or("");
            assert!(v.contains("v1912"), "OpenFOAM version `{v}`");
            assert!(s["fluid_exchange"]["steps"].as_u64().unwrap() > 0);
        } else {
            assert!(s["fluid_version"].is_null());
        }
        if j.particles == "liggghts" {
            let v = s["particle_version"].as_str().unwrap_or("");
            assert!(v.contains("3.8.0"), "LIGGGHTS version `{v}`");
            assert!(
                s["particle_exchange"]["solver_per_step_s"]
                    .as_f64()
                    .unwrap()
                    > 0.0
            );
        } else {
            assert!(s["particle_version"].is_null());
        }
    }
    for (i, s) in native.iter().enumerate() {
        assert_eq!(s["status"], "complete");
        assert_eq!(s["sealed"], true, "native seed {} seals", i + 1);
    }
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
    println!(
        "native over 5 seeds: depth {:.2} +- {:.2} mm (band +- {:.2} mm), max dp filtered {pm:.0} +- {ps:.0} Pa (band +- {dp_half:.0} Pa)",
        1e3 * dm,
        1e3 * ds,
        1e3 * depth_half
    );
    let ext = summary(&jobs[0].out);
    assert_eq!(ext["sealed"], native[0]["sealed"], "sealed or not");
    let (d, p) = (
        f(&ext, "seal_depth_m"),
        f(&ext, "max_pressure_difference_filtered_pa"),
    );
    println!(
        "openfoam+liggghts: depth {:.2} mm ({:+.2} mm from the native mean), max dp filtered {p:.0} Pa ({:+.1} %)",
        1e3 * d,
        1e3 * (d - dm),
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

    // The comparison table of the two (for the record).
    let o = Command::new(env!("CARGO_BIN_EXE_fracseal"))
        .arg("compare")
        .arg(tmp.path().join("native-native-1"))
        .arg(&jobs[0].out)
        .arg("--figure")
        .arg(tmp.path().join("overlay.svg"))
        .args(["--vary", "injection.seed"])
        .output()
        .unwrap();
    println!("{}", String::from_utf8_lossy(&o.stdout));
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

/// The short version that CI runs: every pair completes the first fracture volume of the CI
/// case (particles stream in, no seal yet) with the same results layout, and the pairs agree on
/// the single-phase start and the flow they carry.
#[test]
fn four_pairs_complete_the_first_fracture_volume() {
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(case_path()).unwrap();
    let case = dir.path().join("short.toml");
    let short = text
        .lines()
        .map(|l| {
            if l.starts_with("fracture_volumes") {
                "fracture_volumes = 1.0"
            } else {
                l
            }
        })
        .collect::<Vec<_>>()
        .join("\n");
    std::fs::write(&case, short).unwrap();
    let pairs = [
        ("native", "native"),
        ("native", "liggghts"),
        ("openfoam", "native"),
        ("openfoam", "liggghts"),
    ];
    let jobs: Vec<Job> = pairs
        .iter()
        .map(|(fl, pa)| Job {
            name: format!("{fl}+{pa}"),
            case: case.clone(),
            fluid: fl,
            particles: pa,
            out: dir.path().join(format!("{fl}-{pa}")),
        })
        .collect();
    run_all(&jobs, 2);
    let base = summary(&jobs[0].out);
    for j in &jobs {
        let s = summary(&j.out);
        assert_eq!(s["status"], "complete", "{}", j.name);
        assert_eq!(s["fluid_backend"], j.fluid);
        assert_eq!(s["particle_backend"], j.particles);
        assert_eq!(s["case_hash"], base["case_hash"]);
        support::results::assert_results_files(&j.out, &j.name);
        let single = f(&s, "single_phase_pressure_difference_pa")
            / f(&base, "single_phase_pressure_difference_pa")
            - 1.0;
        let loss = f(&s, "cumulative_loss_m3") / f(&base, "cumulative_loss_m3") - 1.0;
        println!(
            "{}: single-phase dp {:+.4} %, cumulative loss {:+.3} %, particles created {}, wall {:.1} s",
            j.name,
            100.0 * single,
            100.0 * loss,
            s["particles_created"],
            f(&s, "wall_time_s")
        );
        assert!(
            single.abs() < 1e-3,
            "{}: single-phase dp differs by {single}",
            j.name
        );
        assert!(
            loss.abs() < 0.02,
            "{}: cumulative loss differs by {loss}",
            j.name
        );
    }
}
