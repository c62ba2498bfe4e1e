//! Sweeps (DESIGN.md sections 1 and 8): the paper's sensitivity study as one command.
//!
//! - [`file`]: the sweep file, expanded into points and runs, every run's case validated
//!   before anything runs; [`entries`]: its `[vary]` and `[set]` entries, and the points'
//!   names;
//! - [`local`]: the runs on this machine, one `fracseal run` process and one results folder
//!   each, N at a time, resumable;
//! - [`manifest`]: the sweep manifest (`DIR/sweep.json`): the points and runs a sweep folder
//!   is meant to hold;
//! - [`collect`]: a sweep folder's runs read back as rows ([`collect::read_runs`]), whoever
//!   ran them, and their regimes;
//! - [`tables`]: the tables made from the rows (sweep.csv, points.csv, regime.csv);
//! - [`figures`]: each metric against each swept parameter with the seed spread, the sealing
//!   probability with its Wilson interval, and the paper-style overlays (`DIR/figures/`);
//! - [`report`]: `DIR/report.html`, one self-contained page of the tables and figures, and
//!   [`write_outputs`], which writes all of them (the sweep at its end, `sweep collect`);
//! - [`paper`]: the paper's findings (section 4) as one table, and how a run is judged;
//! - [`stats`]: mean and spread over seeds, the Wilson score interval.
//!
//! The sweep sits on run/: it starts `fracseal run` children (`std::env::current_exe()`), so
//! a run of a sweep is the same run the user would start by hand, with the same results
//! folder, signals and resume.

pub mod at;
pub mod collect;
pub mod emit;
pub mod entries;
pub mod figures;
pub mod file;
pub mod local;
pub mod manifest;
pub mod paper;
pub mod report;
pub mod stats;
pub mod tables;

pub use collect::{read_runs, Collected};
pub use emit::{emit_slurm, SlurmOptions};
pub use file::{Mode, Point, Sweep};
pub use local::{run_local, LocalOptions, SweepOutcome};
pub use manifest::Manifest;
pub use report::write_outputs;
pub use tables::write_tables;
