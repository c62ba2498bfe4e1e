//! Issue 29, point 5: a coupled run (the CI case: wedge walls, drag, insertion at the inlet,
//! removal past the outlet) on the native DEM's parallel path (`FRACSEAL_PARALLEL_MIN=0`: the
//! CI case holds fewer particles than the default threshold) gives the same timeseries.csv
//! and particle snapshots, byte for byte, on one thread and on two, with sleeping off and on
//! (at a sleep speed loose enough that a good share of the particles sleeps and wakes in a
//! seal that never comes to rest).

use std::path::Path;

mod support;
use support::results::{bin, case_path};

fn run(out: &Path, threads: &str, sleep: bool) -> serde_json::Value {
    let o = bin()
        .env("FRACSEAL_PARALLEL_MIN", "0")
        .args(["run", "--quiet", "--threads", threads, "--out"])
        .arg(out)
        .arg(case_path("wedge-ci.toml"))
        .args([
            "--set",
            &format!("particles.sleep={sleep}"),
            "--set",
            "particles.sleep_speed=3e-2",
        ])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    serde_json::from_slice(&std::fs::read(out.join("summary.json")).unwrap()).unwrap()
}

fn same_files(a: &Path, b: &Path) {
    let mut names = vec!["timeseries.csv".to_string()];
    for e in std::fs::read_dir(a.join("vtk")).unwrap() {
        let name = e.unwrap().file_name().to_string_lossy().into_owned();
        if name.starts_with("particles_") {
            names.push(format!("vtk/{name}"));
        }
    }
    assert!(names.len() > 3, "{names:?}");
    for n in &names {
        let (x, y) = (
            std::fs::read(a.join(n)).unwrap(),
            std::fs::read(b.join(n)).unwrap(),
        );
        assert!(x == y, "{n} differs between one thread and two");
    }
}

#[test]
fn a_coupled_run_is_bitwise_the_same_on_one_thread_and_two_sleeping_off_and_on() {
    let dir = tempfile::tempdir().unwrap();
    for sleep in [false, true] {
        let one = dir.path().join(format!("one-{sleep}"));
        let two = dir.path().join(format!("two-{sleep}"));
        let s = run(&one, "1", sleep);
        run(&two, "2", sleep);
        assert!(s["particles_removed"].as_u64().unwrap() > 0, "no removal");
        if sleep {
            let share = s["particle_steps_asleep_fraction"].as_f64().unwrap();
            println!("asleep: {:.2} % of the particle-steps", 100.0 * share);
            assert!(share > 1e-3, "nothing slept: {share}");
        }
        same_files(&one, &two);
    }
}
