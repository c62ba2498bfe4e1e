//! Checkpoints of the serial solver and the restart from one: the solver's fields copied from
//! its time folder, fracseal's side saved beside them, and a new process started at that time.

use super::launch::start_solver;
use super::{case, OpenFoamFluid, SOLVER_NAME};
use crate::timing::ExchangeTiming;
use crate::Vec3;
use anyhow::{bail, Context, Result};
use std::path::Path;

/// The fields a checkpoint copies from the solver's time folder: the solver's own (U, p_rgh
/// and the face flux phi, written by `write`) and the coupler's of that step (the void
/// fraction becomes the old time level of the first step after a restart).
const CHECKPOINT_FIELDS: [&str; 6] = ["U", "p_rgh", "phi", "voidfraction", "Ksl", "Us"];
/// The backend's own state in a checkpoint.
const CHECKPOINT_STATE: &str = "openfoam.bin";

/// fracseal's side of an OpenFOAM checkpoint (the fields themselves are OpenFOAM's files):
/// the time folder, the fields last read back, and the exchange's time so far.
#[derive(serde::Serialize, serde::Deserialize)]
struct SavedState<'a> {
    time_name: std::borrow::Cow<'a, str>,
    velocity: std::borrow::Cow<'a, [Vec3]>,
    pressure: std::borrow::Cow<'a, [f64]>,
    pressure_gradient: std::borrow::Cow<'a, [Vec3]>,
    div_tau: std::borrow::Cow<'a, [Vec3]>,
    timing: ExchangeTiming,
}

impl OpenFoamFluid {
    /// Restart the solver from the time folder `time` (its fields in place): system/controlDict
    /// rendered again to start there ([`case::Controls::restarted_at`]), a new process, and its
    /// `ready` must name that time.
    fn restart_at(&mut self, time: &str) -> Result<()> {
        let t = self.timeouts.step;
        self.process
            .finish("end", t)
            .context("stopping the solver before the restart")?;
        case::write_controls(&self.dir, &self.controls.restarted_at(time))?;
        let log = self.dir.join(format!("log.{SOLVER_NAME}"));
        self.process = start_solver(&self.solver, &self.dir, self.processes(), &log)?;
        let ready = self.process.expect("ready", self.timeouts.start)?;
        // The new process holds the checkpoint's inlet value; send the next one again.
        self.inlet_sent = None;
        if ready.trim() != time {
            return Err(self.process.failure(&format!(
                "restarted at time `{}`, not the checkpoint's `{time}`",
                ready.trim()
            )));
        }
        Ok(())
    }

    fn refuse_decomposed_checkpoint(&self) -> Result<()> {
        if self.decomposition.is_some() {
            bail!(
                "the OpenFOAM fluid on {} processes (`{}`) writes no checkpoints; run it on 1 to checkpoint",
                self.processes(),
                case::PROCESSES_KEY
            );
        }
        Ok(())
    }

    /// Write a checkpoint into `dir` ([`crate::fluid::FluidSolver::save_checkpoint`]).
    pub(super) fn write_checkpoint(&mut self, dir: &Path) -> Result<()> {
        self.refuse_decomposed_checkpoint()?;
        self.process.send("write")?;
        let wrote = self.process.expect("wrote", self.timeouts.step)?;
        if wrote.trim() != self.time_name {
            return Err(self.process.failure(&format!(
                "wrote time `{}`, expected `{}`",
                wrote.trim(),
                self.time_name
            )));
        }
        let folder = self.dir.join(&self.time_name);
        for name in CHECKPOINT_FIELDS {
            let from = folder.join(name);
            std::fs::copy(&from, dir.join(name))
                .with_context(|| format!("copying {} into the checkpoint", from.display()))?;
        }
        use std::borrow::Cow::Borrowed;
        let state = SavedState {
            time_name: Borrowed(&self.time_name),
            velocity: Borrowed(&self.velocity),
            pressure: Borrowed(&self.pressure),
            pressure_gradient: Borrowed(&self.pressure_gradient),
            div_tau: Borrowed(&self.div_tau),
            timing: self.timing,
        };
        crate::io::write_state(&dir.join(CHECKPOINT_STATE), &state)
    }

    /// Go on from the checkpoint in `dir` ([`crate::fluid::FluidSolver::load_checkpoint`]).
    pub(super) fn read_checkpoint(&mut self, dir: &Path) -> Result<()> {
        self.refuse_decomposed_checkpoint()?;
        let saved: SavedState = crate::io::read_state(&dir.join(CHECKPOINT_STATE))?;
        let time = saved.time_name.into_owned();
        let (velocity, pressure) = (saved.velocity.into_owned(), saved.pressure.into_owned());
        let pressure_gradient = saved.pressure_gradient.into_owned();
        let div_tau = saved.div_tau.into_owned();
        let timing = saved.timing;
        let n = self.mesh.n_cells();
        if time.is_empty() || time.contains('/') || velocity.len() != n || pressure.len() != n {
            bail!(
                "{} is not a checkpoint of this case's OpenFOAM fluid ({n} cells)",
                dir.display()
            );
        }
        let folder = self.dir.join(&time);
        std::fs::create_dir_all(&folder)
            .with_context(|| format!("creating {}", folder.display()))?;
        for name in CHECKPOINT_FIELDS {
            let from = dir.join(name);
            std::fs::copy(&from, folder.join(name))
                .with_context(|| format!("restoring {}", from.display()))?;
        }
        self.restart_at(&time)?;
        self.time_name = time;
        (self.velocity, self.pressure) = (velocity, pressure);
        (self.pressure_gradient, self.div_tau) = (pressure_gradient, div_tau);
        self.timing = timing;
        Ok(())
    }
}
