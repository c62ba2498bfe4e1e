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
