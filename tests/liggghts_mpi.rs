//! LIGGGHTS on two MPI ranks (`external.liggghts_processes = 2`, issue 16 point 3) with the
//! native fluid on cases/wedge-ci.toml: the same exchange (commands on rank 0's stdin, the
//! atomfile pipes, the state dump gathered by id) runs the coupled case to the end, and the
//! result lies inside the cross-check band of tests/external_pairs.rs around the native run of
//! the same seed (sealed or not the same; seal depth within 2 cells, the filtered maximum
//! pressure difference within 20 %). It prints the exchange's share of the LIGGGHTS step at
//! N = 2. Needs scripts/setup-liggghts.sh (Debian's LIGGGHTS is MPI-enabled); OpenMPI's
//! run-as-root settings are set here, only where the test runs as root.

use serde_json::Value;

mod support;
use support::results::{bin, case_path, Band};

fn summary(out: &std::path::Path) -> Value {
    serde_json::from_slice(&std::fs::read(out.join("summary.json")).unwrap()).unwrap()
}

#[test]
fn liggghts_on_two_ranks_runs_the_ci_case_inside_the_band() {
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(case_path("wedge-ci.toml")).unwrap();
    let case = dir.path().join("ci-mpi.toml");
    std::fs::write(
        &case,
        format!("{text}\n[external]\nliggghts_processes = 2\n"),
    )
    .unwrap();
    let (native, mpi) = (dir.path().join("native"), dir.path().join("mpi"));
    let run = |out: &std::path::Path, particles: &str| {
        let mut c = bin();
        c.args([
            "run",
            "--quiet",
            "--threads",
            "1",
            "--particles",
            particles,
            "--out",
        ])
        .arg(out)
        .arg(&case);
        // SAFETY: geteuid has no preconditions.
        if unsafe { libc::geteuid() } == 0 {
            c.env("OMPI_ALLOW_RUN_AS_ROOT", "1")
                .env("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1");
        }
        c.spawn().unwrap()
    };
    let mut jobs = [run(&native, "native"), run(&mpi, "liggghts")];
    for j in &mut jobs {
        assert!(j.wait().unwrap().success());
    }
    let log = std::fs::read_to_string(mpi.join("liggghts/log.liggghts")).unwrap();
    assert!(
        log.contains("2 by 1 by 1 MPI processor grid") || log.contains("on 2 procs"),
        "LIGGGHTS did not run on 2 ranks"
    );
    let (n, m) = (summary(&native), summary(&mpi));
    assert_eq!(m["status"], "complete");
    assert_eq!(m["sealed"], n["sealed"], "sealed or not");
    let f = |s: &Value, k: &str| s[k].as_f64().unwrap_or(f64::NAN);
    let band = Band::of(&n, &m, &case);
    let (dn, dm, pn, pm) = (band.native_depth, band.depth, band.native_dp, band.dp);
    let x = &m["particle_exchange"];
    println!(
        "LIGGGHTS x 2: depth {:.2} mm (native {:.2}), max dp filtered {pm:.0} Pa (native {pn:.0}, {:+.1} %); exchange {:.2} ms per step against {:.2} ms in LIGGGHTS's runs ({:.0} %)",
        1e3 * dm,
        1e3 * dn,
        100.0 * (pm / pn - 1.0),
        1e3 * f(x, "exchange_per_step_s"),
        1e3 * f(x, "solver_per_step_s"),
        100.0 * f(x, "exchange_over_solver")
    );
    band.assert_inside();
}

/// b78a3a1: `external.liggghts_processes = 2` as root failed with OpenMPI's own refusal,
/// which names one of the two variables it needs. Now fracseal's error names the key and
/// both, before anything starts. (As root only: elsewhere mpirun does not refuse.)
#[test]
fn two_ranks_as_root_without_openmpis_permission_name_both_variables() {
    // SAFETY: geteuid has no preconditions.
    if unsafe { libc::geteuid() } != 0 {
        eprintln!("not root: OpenMPI's run-as-root refusal does not apply here");
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("root");
    let o = bin()
        .args(["run", "--quiet", "--particles", "liggghts", "--out"])
        .arg(&out)
        .arg(case_path("wedge-ci.toml"))
        .args(["--set", "external.liggghts_processes=2"])
        .env_remove("OMPI_ALLOW_RUN_AS_ROOT")
        .env_remove("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM")
        .env_remove("FRACSEAL_MPIRUN")
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success(), "{err}");
    assert!(
        err.contains("`external.liggghts_processes` = 2")
            && err.contains("OMPI_ALLOW_RUN_AS_ROOT=1")
            && err.contains("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1"),
        "{err}"
    );
}
