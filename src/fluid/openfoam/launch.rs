//! Starting the solver: its command line (alone, or under an MPI launcher on several
//! processes), and how long the watched process may take to start and to answer.

use super::case;
use super::install::{foam_command, SOLVER_NAME, WM_PROJECT_DIR};
use super::process::SolverProcess;
use anyhow::{Context, Result};
use std::path::Path;
use std::process::Command;
use std::time::Duration;

/// Timeouts of the watched solver process.
#[derive(Debug, Clone, Copy)]
pub struct Timeouts {
    /// Start-up: libraries, mesh and fields read.
    pub start: Duration,
    /// One answer during a step.
    pub step: Duration,
}

impl Timeouts {
    /// The same limit for the start and each answer (the case's `external.timeout_s`).
    pub fn uniform(seconds: f64) -> Self {
        let d = Duration::from_secs_f64(seconds);
        Timeouts { start: d, step: d }
    }
}

impl Default for Timeouts {
    fn default() -> Self {
        Timeouts {
            start: Duration::from_secs(60),
            step: Duration::from_secs(60),
        }
    }
}

/// The solver's command: the program alone on one process; on more, under
/// `mpirun -n N ... -parallel` ([`crate::external::mpi_command`]).
fn solver_command(solver: &Path, dir: &Path, processes: usize) -> Command {
    if processes <= 1 {
        return foam_command(solver, dir);
    }
    let mut c = crate::external::mpi_command(processes, &solver.to_string_lossy());
    // An absolute case path: ranks on other nodes need not start in fracseal's folder.
    let dir = std::path::absolute(dir).unwrap_or_else(|_| dir.to_path_buf());
    c.arg("-parallel").arg("-case").arg(dir);
    if std::env::var_os("WM_PROJECT_DIR").is_none() {
        c.env("WM_PROJECT_DIR", WM_PROJECT_DIR);
    }
    c
}

/// Start the solver on `processes` processes; an MPI launcher that cannot start is named with
/// the case key.
pub(super) fn start_solver(
    solver: &Path,
    dir: &Path,
    processes: usize,
    log: &Path,
) -> Result<SolverProcess> {
    crate::external::check_mpi_as_root(case::PROCESSES_KEY, processes)?;
    let started = SolverProcess::start(solver_command(solver, dir, processes), SOLVER_NAME, log);
    if processes > 1 {
        started.with_context(|| {
            format!(
                "`{}` = {processes}: cannot start `{} -n {processes} {SOLVER_NAME} -parallel` (OpenMPI's mpirun, or the launcher ${} names)",
                case::PROCESSES_KEY,
                crate::external::mpi_launcher().join(" "),
                crate::external::MPI_LAUNCHER_ENV
            )
        })
    } else {
        started
    }
}
