//! The results folder's writer as an observer of the loop: a time-series row per sample, VTK
//! snapshots every `output.vtk_interval` (and at the first and last step), and the side views
//! of the figure at `output.side_views` evenly spaced moments of injection.

use super::observer::{Observer, Sample, Step};
use super::results::{FolderState, ResultsFolder};
use crate::analysis::plots::{SideView, ViewParticle};
use crate::case::Case;
use anyhow::Result;
use std::collections::HashSet;

pub struct Output {
    pub folder: ResultsFolder,
    /// Ids the sealing monitor called immobile at its last sample (the snapshots' flag).
    immobile: HashSet<u64>,
    vtk_every: u64,
    n_views: usize,
    next_view: usize,
    fracture_volumes: f64,
}

/// Where the writer stands at a checkpoint.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct OutputState {
    pub folder: FolderState,
    /// The immobile ids, sorted.
    pub immobile: Vec<u64>,
    pub next_view: usize,
}

impl Output {
    pub fn new(folder: ResultsFolder, case: &Case) -> Output {
        let vtk_every = if case.output.vtk_interval > 0.0 {
            (case.output.vtk_interval / case.time.cfd_step)
                .round()
                .max(1.0) as u64
        } else {
            u64::MAX
        };
        Output {
            folder,
            immobile: HashSet::new(),
            vtk_every,
            n_views: case.output.side_views.max(1),
            next_view: 1,
            fracture_volumes: case.time.fracture_volumes,
        }
    }

    /// The writer of a resumed run: the folder reopened from its checkpoint's state, with the
    /// checkpoint's immobile ids and next side view.
    pub fn resume(
        folder: ResultsFolder,
        case: &Case,
        immobile: Vec<u64>,
        next_view: usize,
    ) -> Output {
        let mut o = Output::new(folder, case);
        o.immobile = immobile.into_iter().collect();
        o.next_view = next_view;
        o
    }

    /// After the end volume changed (a resume with `--fracture-volumes`): the next side view
    /// is the first of the new spacing past `injected_volumes`, the views already drawn stay.
    pub fn respace_side_views(&mut self, injected_volumes: f64) {
        let frac = injected_volumes / self.fracture_volumes;
        self.next_view = (frac * self.n_views as f64).floor() as usize + 1;
    }

    /// Where the writer stands now, for a checkpoint.
    pub fn state(&mut self) -> Result<OutputState> {
        let mut immobile: Vec<u64> = self.immobile.iter().copied().collect();
        immobile.sort_unstable();
        Ok(OutputState {
            folder: self.folder.state()?,
            immobile,
            next_view: self.next_view,
        })
    }

    /// The snapshot at t = 0, before the first step.
    pub fn initial_snapshot(&mut self, state: &crate::coupling::CouplerState<'_>) -> Result<()> {
        self.folder.snapshot(0.0, state, &self.immobile)
    }
}

impl Observer for Output {
    fn step(&mut self, s: &Step<'_>) -> Result<()> {
        if s.steps.is_multiple_of(self.vtk_every) || s.last {
            self.folder
                .snapshot(s.record.time, &s.state, &self.immobile)?;
        }
        self.folder.heartbeat()
    }

    fn sample(&mut self, s: &Sample<'_>) -> Result<()> {
        self.folder.record(s.row.clone())?;
        let ids = s.step.state.particles.id;
        self.immobile.clear();
        self.immobile.extend(
            ids.iter()
                .zip(s.immobile)
                .filter(|(_, &i)| i)
                .map(|(&id, _)| id),
        );
        let rec = s.step.record;
        let frac = rec.injected_volumes / self.fracture_volumes;
        if frac >= self.next_view as f64 / self.n_views as f64 || s.step.last {
            let p = &s.step.state.particles;
            self.folder.add_side_view(SideView {
                time_s: rec.time,
                injected_volumes: rec.injected_volumes,
                particles: (0..p.len())
                    .map(|n| {
                        let (x, v) = (p.position[n], p.velocity[n]);
                        ViewParticle {
                            x: x.x,
                            y: x.y,
                            z: x.z,
                            radius: p.radius[n],
                            speed: v.norm(),
                            immobile: s.immobile[n],
                            component: p.component_of(n),
                        }
                    })
                    .collect(),
            });
            self.next_view += 1;
        }
        Ok(())
    }
}
