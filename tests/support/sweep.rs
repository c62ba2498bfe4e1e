//! The sweep tests' sweep files, and the comparison of a sweep folder with the local sweep's.

use super::results::{fracseal, stderr};
use std::path::{Path, PathBuf};
use std::process::Output;

/// The CI case every test sweep varies.
pub const CI: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/cases/wedge-ci.toml");

/// A sweep file in `dir` over the CI case; `body` follows the base line.
pub fn sweep_file(dir: &Path, body: &str) -> PathBuf {
    let path = dir.join("sweep.toml");
    std::fs::write(&path, format!("base = \"{CI}\"\n{body}")).unwrap();
    path
}

/// The tiny sweep: friction (particle and wall) 0.2 and 0.6, two seeds, 0.2 fracture volumes.
pub const TINY: &str = "seeds = 2\n\
    [vary]\n\
    \"particles.friction+particles.wall_friction\" = [0.2, 0.6]\n\
    [set]\n\
    \"time.fracture_volumes\" = 0.2\n";

/// The local sweep of `file` into `out`, 2 runs at a time.
pub fn run_sweep(file: &Path, out: &Path) -> Output {
    fracseal(&[
        "sweep",
        file.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--jobs",
        "2",
    ])
}

/// `fracseal sweep FILE --out OUT --emit slurm ARGS`, which must succeed; returns the run
/// names of runs.txt (the array's order) and sweep.slurm's text, after checking that nothing
/// ran and that the script asks for one task per run.
pub fn emit_slurm(file: &Path, out: &Path, args: &[&str]) -> (Vec<String>, String) {
    let mut all = vec![
        "sweep",
        file.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--emit",
        "slurm",
    ];
    all.extend_from_slice(args);
    let o = fracseal(&all);
    assert!(o.status.success(), "{}", stderr(&o));
    let script = std::fs::read_to_string(out.join("sweep.slurm")).unwrap();
    let names: Vec<String> = std::fs::read_to_string(out.join("runs.txt"))
        .unwrap()
        .lines()
        .map(String::from)
        .collect();
    assert!(
        script.contains(&format!("#SBATCH --array=0-{}", names.len() - 1)),
        "{script}"
    );
    assert!(script.contains("--signal=B:USR1@"), "{script}");
    assert!(!script.contains("OMPI_ALLOW_RUN_AS_ROOT"));
    assert!(
        !out.join("runs").read_dir().unwrap().any(|_| true),
        "nothing ran"
    );
    (names, script)
}

/// A CSV file's header and rows.
pub fn csv_rows(path: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let mut r = csv::Reader::from_path(path).unwrap();
    let head = r.headers().unwrap().iter().map(String::from).collect();
    let rows = r
        .records()
        .map(|x| x.unwrap().iter().map(String::from).collect())
        .collect();
    (head, rows)
}

/// The index of column `name`.
pub fn col(head: &[String], name: &str) -> usize {
    head.iter()
        .position(|h| h == name)
        .unwrap_or_else(|| panic!("no column {name} in {head:?}"))
}

/// Each named run of the `array` folder equals the `local` sweep's run of the same name:
/// timeseries.csv byte for byte, summary.json apart from the volatile keys.
pub fn assert_same_runs(local: &Path, array: &Path, names: &[String]) {
    let volatile = fracseal::run::results::VOLATILE_KEYS;
    for name in names {
        let (a, b) = (local.join("runs").join(name), array.join("runs").join(name));
        assert!(
            std::fs::read(a.join("timeseries.csv")).unwrap()
                == std::fs::read(b.join("timeseries.csv")).unwrap(),
            "{name}: timeseries.csv differs"
        );
        let read = |p: &Path| -> serde_json::Value {
            serde_json::from_slice(&std::fs::read(p.join("summary.json")).unwrap()).unwrap()
        };
        let (sa, sb) = (read(&a), read(&b));
        for (k, v) in sa.as_object().unwrap() {
            if !volatile.contains(&k.as_str()) {
                assert_eq!(Some(v), sb.get(k), "{name}: summary.json key {k}");
            }
        }
    }
}

/// `fracseal sweep collect ARRAY` succeeds and writes the `local` sweep's tables: sweep.csv
/// (every run's metrics; it holds no volatile column), points.csv and regime.csv, equal as
/// text. Returns sweep.csv's header and its number of rows.
pub fn assert_collect_equals_local(local: &Path, array: &Path) -> (Vec<String>, usize) {
    let o = fracseal(&["sweep", "collect", array.to_str().unwrap(), "--quiet"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let (head, rows) = csv_rows(&array.join("sweep.csv"));
    for volatile in fracseal::run::results::VOLATILE_KEYS {
        assert!(
            !head.iter().any(|h| h == volatile),
            "{volatile} in {head:?}"
        );
    }
    assert!(
        rows.iter().all(|r| r[col(&head, "status")] == "complete"),
        "{rows:?}"
    );
    for table in ["sweep.csv", "points.csv", "regime.csv"] {
        assert_eq!(
            std::fs::read_to_string(local.join(table)).unwrap(),
            std::fs::read_to_string(array.join(table)).unwrap(),
            "{table}"
        );
    }
    (head, rows.len())
}
