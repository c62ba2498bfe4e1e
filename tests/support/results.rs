//! The `fracseal` binary, the ready cases, and what a results folder holds.

use std::ffi::OsStr;
use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

/// The `fracseal` binary of this build.
pub fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_fracseal"))
}

/// `fracseal ARGS`, run to its end.
pub fn fracseal(args: &[&str]) -> std::process::Output {
    bin().args(args).output().unwrap()
}

/// A finished command's stderr, as text.
pub fn stderr(o: &std::process::Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// A case file in cases/.
pub fn case_path(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("cases")
        .join(name)
}

/// The files every completed run writes into its results folder (besides summary.json).
pub const RESULTS_FILES: [&str; 6] = [
    "case.toml",
    "timeseries.csv",
    "flow.svg",
    "side-view.svg",
    "vtk/particles.pvd",
    "vtk/fluid.pvd",
];

/// Panics naming the first of [`RESULTS_FILES`] missing from `out` (`label`: which run).
pub fn assert_results_files(out: &Path, label: &str) {
    for file in RESULTS_FILES {
        assert!(out.join(file).is_file(), "{label}: missing {file}");
    }
}

/// Run `fracseal ARGS` with stdout a pipe whose reading end is closed before the command
/// writes: every write to stdout fails with EPIPE. The command must end without a panic and
/// exit 0 (the reader has what it wanted, as `head` would).
pub fn assert_quiet_on_closed_pipe<S: AsRef<OsStr> + std::fmt::Debug>(args: &[S]) {
    let mut child = bin()
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let mut err = String::new();
    child
        .stderr
        .take()
        .unwrap()
        .read_to_string(&mut err)
        .unwrap();
    let status = child.wait().unwrap();
    assert!(!err.contains("panicked"), "{args:?}: {err}");
    assert!(status.success(), "{args:?}: exit {status}, {err}");
}

/// A run of a case against native+native's by the band of tests/external_pairs.rs for one
/// seed: seal depth within 2 cells, filtered maximum pressure difference within 20 %.
pub struct Band {
    pub cell: f64,
    pub native_depth: f64,
    pub depth: f64,
    pub native_dp: f64,
    pub dp: f64,
}

impl Band {
    /// The figures of the two summaries (`native`, `other`) of `case`.
    pub fn of(native: &serde_json::Value, other: &serde_json::Value, case: &Path) -> Band {
        let f = |s: &serde_json::Value, k: &str| s[k].as_f64().unwrap_or(f64::NAN);
        let c = fracseal::case::Case::load(case).unwrap();
        let key = "max_pressure_difference_filtered_pa";
        Band {
            cell: c.fracture.length / c.mesh.nx as f64,
            native_depth: f(native, "seal_depth_m"),
            depth: f(other, "seal_depth_m"),
            native_dp: f(native, key),
            dp: f(other, key),
        }
    }

    pub fn assert_inside(&self) {
        let (dn, dm, pn, pm) = (self.native_depth, self.depth, self.native_dp, self.dp);
        assert!(
            (dm - dn).abs() <= 2.0 * self.cell + 1e-12,
            "depth {dm} vs {dn}"
        );
        assert!((pm / pn - 1.0).abs() <= 0.2, "max dp {pm} vs {pn}");
    }
}
