//! The `fracseal` binary, the ready cases, and what a results folder holds.

use std::path::{Path, PathBuf};
use std::process::Command;

/// The `fracseal` binary of this build.
pub fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_fracseal"))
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
