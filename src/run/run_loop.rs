//! One run in progress ([`Run`]): its coupler, sealing monitor, results writer, step count
//! and checkpointer, and the phases after its start ([`super::start`]): the steps to the end,
//! the checkpoints, and the finish that writes its summary.

use super::checkpoint::Checkpointer;
use super::observer::{Observer, Sample, Step};
use super::output::Output;
use super::pressure_test::PressureTestRun;
use super::results::{self, Status};
use super::summary::RunEnd;
use super::{RunOutcome, RunSpec, StopToken, FAULT_PANIC_AT_STEP};
use crate::analysis::sealing::SealingMonitor;
use crate::analysis::timeseries::Row;
use crate::coupling::Coupler;
use anyhow::{Context, Result};

/// A started run.
pub(super) struct Run<'s> {
    pub(super) spec: &'s RunSpec,
    pub(super) coupler: Coupler,
    pub(super) monitor: SealingMonitor,
    pub(super) output: Output,
    /// Coupling steps done.
    pub(super) steps: u64,
    pub(super) checkpointer: Checkpointer,
    /// The last step is coupled but not yet sampled or written (a final checkpoint's).
    pub(super) pending: bool,
    /// The pressure test after the injection (`[pressure_test]`), where the case has one.
    pub(super) test: Option<PressureTestRun>,
}

impl Run<'_> {
    /// Whether the run is over: the case's fracture volumes injected, and a pressure test, if
    /// any, ended.
    fn finished(&self) -> bool {
        self.coupler.finished() && self.test.as_ref().is_none_or(|t| t.ended())
    }

    /// Step the coupler to the end of the case (or until `stop` or an error), sampling the
    /// seal every `output.sample_interval` and writing a checkpoint when one is due. A
    /// pending step (a final checkpoint's) is sampled and written first.
    ///
    /// The last step is checkpointed after its coupling and before its sample and outputs
    /// (the final checkpoint): whatever happens only because it is last (a sample off the
    /// interval, the closing window means, a snapshot, a side view) then stays out of a run
    /// that is later given a larger end volume, which therefore equals one given it from the
    /// start.
    pub(super) fn step_to_end(
        &mut self,
        stop: &StopToken,
        observers: &mut [&mut dyn Observer],
    ) -> Result<()> {
        // The tests' fault hook for a bug: a panic at this coupling step.
        let panic_at: Option<u64> = std::env::var(FAULT_PANIC_AT_STEP)
            .ok()
            .and_then(|v| v.parse().ok());
        let case = &self.spec.case;
        let sample_every = (case.output.sample_interval / case.time.cfd_step)
            .round()
            .max(1.0) as u64;
        while self.pending || (!self.finished() && !stop.is_stopped()) {
            self.step(observers, sample_every, panic_at)?;
        }
        Ok(())
    }

    /// One coupling step (or the pending one): the final checkpoint where it is the last, its
    /// row where it is sampled, the observers, and a periodic checkpoint where one is due.
    fn step(
        &mut self,
        observers: &mut [&mut dyn Observer],
        sample_every: u64,
        panic_at: Option<u64>,
    ) -> Result<()> {
        let record = if std::mem::take(&mut self.pending) {
            *self.coupler.last_record()
        } else {
            let record = self.coupler.step()?;
            self.steps += 1;
            if let Some(test) = &mut self.test {
                test.after_step(&self.coupler, &record);
            }
            record
        };
        let steps = self.steps;
        assert!(
            panic_at != Some(steps),
            "the fault hook {FAULT_PANIC_AT_STEP} at coupling step {steps}"
        );
        let last = self.finished();
        if last && self.checkpointer.enabled {
            if let Err(e) = self.checkpoint(true) {
                // The run completes; it only cannot be given a larger end volume.
                let w = format!("warning: writing the final checkpoint: {e:#}");
                eprintln!("{w}");
                self.output.folder.log(&w)?;
            }
        }
        // Means over the steps since the last row: the instantaneous pressure carries the
        // fluid's inertial answer to each step's change of void fraction.
        // The step that ends the injection is sampled: a pressure test starts from its row.
        let injection_done = self.coupler.finished();
        let sampled =
            steps.is_multiple_of(sample_every) || last || self.coupler.finished_at_last_step();
        let means = sampled.then(|| self.coupler.take_window_means());
        let step = Step {
            steps,
            record: &record,
            state: self.coupler.state(),
            last,
        };
        if let Some(means) = means {
            let seal = self.monitor.sample(record.time, &step.state.particles);
            let mut row = Row {
                time_s: record.time,
                injected_fracture_volumes: record.injected_volumes,
                pressure_difference_pa: means.pressure_difference,
                inlet_flow_m3_s: means.inlet_flow,
                outlet_flow_m3_s: means.outlet_flow,
                cumulative_loss_m3: record.cumulative_loss,
                particles_in_fracture: record.particles_in_fracture,
                particles_asleep: step
                    .state
                    .solver
                    .diagnostics()
                    .and_then(|d| d.sleep_counts())
                    .map(|c| c.0),
                // The seal columns: all of them from the monitor's sample.
                ..Row::default()
            };
            row.set_seal(&seal);
            if injection_done {
                // The seal's sizes are the injection's.
                self.monitor.freeze_sizes();
            }
            if let Some(test) = &mut self.test {
                // During the test the blockage counts, moving or not (pressure_test.rs).
                let (closed, zone) = if test.testing() {
                    self.monitor.covered(&step.state.particles)
                } else {
                    (seal.closed_slices, seal.zone)
                };
                test.after_sample(
                    injection_done,
                    &record,
                    closed,
                    zone,
                    means.pressure_difference,
                );
            }
            let sample = Sample {
                step: &step,
                row: &row,
                immobile: self.monitor.immobile(),
            };
            self.output.sample(&sample)?;
            for o in observers.iter_mut() {
                o.sample(&sample)?;
            }
        }
        self.output.step(&step)?;
        for o in observers.iter_mut() {
            o.step(&step)?;
        }
        if let Some(test) = &mut self.test {
            test.begin(&mut self.coupler);
            if let Some(line) = test.take_log() {
                self.output.folder.log(&line)?;
            }
        }
        if !last && self.checkpointer.due() {
            if let Err(e) = self.checkpoint(false) {
                // The run goes on; only its resume point is older.
                let w = format!("warning: writing the checkpoint at step {steps}: {e:#}");
                eprintln!("{w}");
                self.output.folder.log(&w)?;
            }
        }
        Ok(())
    }

    /// Write a checkpoint of the run as it stands (`final_step`: after the last step's
    /// coupling, before its sample and outputs).
    fn checkpoint(&mut self, final_step: bool) -> Result<()> {
        self.checkpointer.write(
            &mut self.coupler,
            self.steps,
            &self.monitor,
            &mut self.output,
            final_step,
            self.test.as_ref(),
        )
    }

    /// End the run after its steps (`failure`: the error that ended them): a stopped run
    /// leaves a checkpoint, the results folder is closed with the summary, and run.log says
    /// how the run ended. Returns the outcome, or the failure.
    pub(super) fn finish(
        mut self,
        stop: &StopToken,
        failure: Option<anyhow::Error>,
    ) -> Result<RunOutcome> {
        let (spec, steps) = (self.spec, self.steps);
        let case = &spec.case;
        let wall = self.checkpointer.wall_time_s();
        let rec = *self.coupler.last_record();
        // A signal during the last step stops nothing: the run is complete.
        let stopped = stop.is_stopped() && !self.finished();
        let status = match (&failure, stopped) {
            (Some(e), _) => Status::Partial(format!("failed: {e:#}")),
            (None, true) => Status::Partial(stop.reason()),
            (None, false) => Status::Complete,
        };
        // A stopped run leaves a checkpoint to resume from; a failed one keeps its last; a
        // complete one its final checkpoint (written in the loop).
        let mut checkpoint_note = None;
        if failure.is_none() && stopped && self.checkpointer.enabled {
            match self.checkpoint(false) {
                Ok(()) => {
                    checkpoint_note = Some(format!(
                    "checkpoint at coupling step {steps}; continue with `fracseal run --resume {}`",
                    results::shell_quote(&spec.out)
                ))
                }
                Err(e) => self
                    .output
                    .folder
                    .log(&format!("warning: no checkpoint on stopping: {e:#}"))?,
            }
        }
        let coupler = &self.coupler;
        let sleep = coupler
            .particle_solver()
            .diagnostics()
            .and_then(|d| d.sleep_counts());
        let share = |k: u64, of: u64| k as f64 / of.max(1) as f64;
        let end = RunEnd {
            fluid_version: coupler.fluid().version(),
            particle_version: coupler.particle_solver().external().and_then(|e| e.version),
            fluid_exchange: coupler.fluid().exchange_timing().map(|t| t.to_json()),
            particle_exchange: coupler
                .particle_solver()
                .external()
                .map(|e| e.exchange)
                .map(|t| t.to_json()),
            wall_time_s: wall,
            coupling_steps: steps,
            simulated_time_s: rec.time,
            injected_fracture_volumes: rec.injected_volumes,
            particles_created: rec.created,
            particles_queued: rec.queued,
            particles_removed: rec.removed,
            particles_at_end: rec.particles,
            wall_time_per_step_s: wall / steps.max(1) as f64,
            sleep: sleep.is_some(),
            particle_steps_asleep_fraction: sleep
                .map(|(_, c)| share(c.asleep_steps, c.particle_steps)),
            particle_rows_skipped_fraction: sleep
                .map(|(_, c)| share(c.skipped_rows, c.particle_steps)),
            resume: checkpoint_note.clone(),
            pressure_test: self.test.as_ref().map(|t| t.report(coupler)),
            sizes: super::summary::SizeReport::new(
                coupler.insertion.injected_percentiles(),
                self.monitor.sizes(),
                &coupler
                    .case()
                    .particles
                    .components
                    .iter()
                    .map(|c| c.name.clone())
                    .collect::<Vec<_>>(),
            ),
        };
        if let Some(test) = &self.test {
            test.write_outputs(self.output.folder.dir())?;
        }
        if rec.queued > 0 {
            let w = format!(
                "warning: {} particles were still queued for room in the inlet channel at the end (particles_queued): the injected concentration fell short",
                rec.queued
            );
            eprintln!("{w}");
            self.output.folder.log(&w)?;
        }
        let dir = self.output.folder.dir().to_path_buf();
        // The end is logged once the summary says it: a folder whose summary could not be
        // written (a full disk) ends partial, and run.log says that instead.
        let finished = self.output.folder.finish(
            status.clone(),
            &case.sealing,
            Some(self.checkpointer.single_phase_dp),
            Some(&end),
            case,
        );
        if let Some(e) = failure {
            return Err(e).context(format!(
                "the run stopped; the results in {} are partial",
                spec.out.display()
            ));
        }
        let summary = finished.with_context(|| {
            format!(
                "the run ended, but its results could not be written; {} is marked partial where the disk allowed",
                spec.out.display()
            )
        })?;
        let mut end = vec![match &status {
            Status::Complete => format!("complete after {steps} coupling steps, {wall:.1} s"),
            Status::Partial(r) => format!("partial after {steps} coupling steps, {wall:.1} s: {r}"),
        }];
        end.extend(checkpoint_note);
        for line in end {
            if let Err(e) = results::log_line(&dir, &line) {
                eprintln!("warning: {e:#}");
            }
        }
        Ok(RunOutcome { status, summary })
    }
}
