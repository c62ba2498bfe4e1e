//! What hangs on the run loop: observers see every coupling step and every sampled row. The
//! results folder's writer ([`super::output::Output`]) is one; the progress bar is another; a
//! sweep or a test adds its own.

use crate::analysis::timeseries::Row;
use crate::case::Case;
use crate::coupling::{CouplerState, StepRecord};
use anyhow::Result;
use indicatif::{ProgressBar, ProgressStyle};

/// One coupling step as the loop saw it.
pub struct Step<'a> {
    /// Coupling steps done so far (this one included).
    pub steps: u64,
    pub record: &'a StepRecord,
    pub state: CouplerState<'a>,
    /// The last step of the run.
    pub last: bool,
}

/// A sampled step: its time-series row and the sealing monitor's immobile flags (in the
/// order of `step.state.particles`).
pub struct Sample<'a> {
    pub step: &'a Step<'a>,
    pub row: &'a Row,
    pub immobile: &'a [bool],
}

pub trait Observer: Send {
    /// After every coupling step.
    fn step(&mut self, _step: &Step<'_>) -> Result<()> {
        Ok(())
    }
    /// After every sampled step (a row of timeseries.csv).
    fn sample(&mut self, _sample: &Sample<'_>) -> Result<()> {
        Ok(())
    }
    /// The loop ended, however it ended.
    fn finish(&mut self) {}
}

/// A progress bar on stderr: injected fracture volumes, time, particles, pressure difference.
pub struct Progress {
    bar: ProgressBar,
    fracture_volumes: f64,
    end_time: f64,
}

impl Progress {
    /// A bar for `case`; hidden with `quiet`.
    pub fn new(case: &Case, quiet: bool) -> Progress {
        let bar = if quiet {
            ProgressBar::hidden()
        } else {
            ProgressBar::new(1000)
        };
        bar.set_style(
            ProgressStyle::with_template("{bar:30} {msg} [{elapsed_precise} < {eta_precise}]")
                .expect("a valid template"),
        );
        Progress {
            bar,
            fracture_volumes: case.time.fracture_volumes,
            end_time: case.derived().end_time_s,
        }
    }
}

impl Observer for Progress {
    fn sample(&mut self, s: &Sample<'_>) -> Result<()> {
        let rec = s.step.record;
        let frac = rec.injected_volumes / self.fracture_volumes;
        self.bar.set_position((1000.0 * frac.min(1.0)) as u64);
        self.bar.set_message(format!(
            "{:.2}/{} V_frac, t = {:.4}/{:.4} s, {} particles, dp {:.3e} Pa",
            rec.injected_volumes,
            self.fracture_volumes,
            rec.time,
            self.end_time,
            rec.particles,
            rec.pressure_difference
        ));
        Ok(())
    }

    fn finish(&mut self) {
        self.bar.finish_and_clear();
    }
}
