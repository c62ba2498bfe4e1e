//! The one home of the integration tests' helpers (`mod support;` in a test file):
//! - here: the baseline particle material and radius, and a process's children;
//! - [`doubles`]: test doubles of the two solver traits;
//! - [`fluid`]: the native fluid tests' set-up;
//! - [`jobs`]: whole runs of the binary, a few at a time, and their summaries;
//! - [`liggghts`]: starting LIGGGHTS, the impact and pour harnesses (against the trait);
//! - [`openfoam`]: the OpenFOAM tests' set-up;
//! - [`results`]: the `fracseal` binary and the cases folder for the CLI tests;
//! - [`resume`]: runs stopped and resumed, compared with runs that never stopped;
//! - [`seed`]: the seed of a test's random choices (`FRACSEAL_TEST_SEED` replays it);
//! - [`sweep`]: the test sweeps, and a sweep folder compared with the local sweep's;
//! - [`wait`]: waits on a line of output, a file or a process state, with a deadline.
#![allow(dead_code, unused_imports)]

pub mod doubles;
pub mod fluid;
pub mod jobs;
pub mod liggghts;
pub mod openfoam;
pub mod results;
pub mod resume;
pub mod seed;
pub mod sweep;
pub mod wait;

use fracseal::physics::contact::Material;

/// The baseline material (the case file's defaults, the paper's Table 3).
pub fn baseline() -> Material {
    fracseal::case::Particles::default().material()
}

/// The baseline material with another restitution coefficient.
pub fn baseline_with_restitution(restitution: f64) -> Material {
    Material {
        restitution,
        ..baseline()
    }
}

/// Baseline particle radius, m (d = 0.33 mm; `Particles::default().radius()`).
pub const R: f64 = 0.165e-3;

/// The packed bed's points: one per velocity, Re < 1, the simulated dp/L within 3 % of the
/// drag law's own value for the measured eps field, the comparisons with Ergun finite.
/// A packed bed's table, its pour and its measured columns, printed.
pub fn print_bed(r: &fracseal::validation::ergun::ErgunResult, t: std::time::Instant) {
    println!("{}", fracseal::validation::ergun::table(r));
    println!(
        "pour: {:.3} s simulated in {} DEM steps of {:.2e} s ({:.1} s wall); whole test {:.1} s",
        r.pour.simulated_s,
        r.pour.dem_steps,
        r.pour.dem_step_s,
        r.pour_seconds,
        t.elapsed().as_secs_f64()
    );
    for c in &r.columns {
        println!(
            "  column at {:5.2} mm: eps {:.4}, simulated {:.4e} Pa/m, implied {:.4e} ({:+.2} %)",
            c.x * 1e3,
            c.eps,
            c.simulated,
            c.implied,
            100.0 * (c.simulated / c.implied - 1.0)
        );
    }
}

pub fn assert_bed_points(r: &fracseal::validation::ergun::ErgunResult, velocities: usize) {
    assert_eq!(r.points.len(), velocities);
    for p in &r.points {
        assert!(p.reynolds < 1.0, "Re {}", p.reynolds);
        assert!(
            p.error_implied.abs() <= 3.0,
            "U {}: {:+.2} % from the drag law's implied value",
            p.superficial_velocity,
            p.error_implied
        );
        assert!(p.error_ergun.is_finite() && p.implied_vs_ergun.is_finite());
    }
}

/// The processes whose parent is `parent` (and whose name is `name`, if given), from /proc.
pub fn children(parent: u32, name: Option<&str>) -> Vec<u32> {
    let mut out = Vec::new();
    for e in std::fs::read_dir("/proc").unwrap().flatten() {
        let Ok(pid) = e.file_name().to_string_lossy().parse::<u32>() else {
            continue;
        };
        let Ok(stat) = std::fs::read_to_string(e.path().join("stat")) else {
            continue;
        };
        // pid (comm) state ppid ...: comm may hold spaces and parentheses.
        let (Some(open), Some(close)) = (stat.find('('), stat.rfind(')')) else {
            continue;
        };
        let ppid = stat[close + 1..].split_whitespace().nth(1);
        let named = name.is_none_or(|n| &stat[open + 1..close] == n);
        if named && ppid == Some(parent.to_string().as_str()) {
            out.push(pid);
        }
    }
    out
}
