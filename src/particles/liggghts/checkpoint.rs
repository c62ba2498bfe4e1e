//! The LIGGGHTS backend's checkpoint: LIGGGHTS's own restart file beside fracseal's side of
//! the backend (`Saved`), written after a state dump confirms the atoms, and read back by a
//! LIGGGHTS restarted from that file (DESIGN.md section 5).

use super::exchange::{DumpRow, DUMP_COLUMNS, STATE_PIPE};
use super::generate::{num, EXCHANGE_DIR};
use super::{Coupling, LiggghtsSolver};
use crate::particles::NewParticle;
use crate::timing::ExchangeTiming;
use crate::Vec3;
use anyhow::{bail, ensure, Context, Result};
use serde::{Deserialize, Serialize};
use std::collections::{BTreeMap, HashMap, HashSet};
use std::fmt::Write as _;
use std::path::Path;

/// The files of a LIGGGHTS checkpoint, in the checkpoint's `particles/` folder: LIGGGHTS's
/// own restart file and fracseal's side of the backend.
pub const RESTART_FILE: &str = "liggghts.restart";
pub const STATE_FILE: &str = "liggghts.bin";
/// The restart file's name inside the LIGGGHTS folder, where LIGGGHTS writes and reads it: a
/// relative name its parser takes whole (a results folder may have blanks in its path).
const LOCAL_RESTART: &str = "checkpoint.restart";

/// A tag in the dump `rows` that `id_of` does not map, if any. Fewer tags are fine: LIGGGHTS
/// drops an atom already outside its box when it writes a restart file (as at its next
/// neighbour-list build), and the next state dump reports it lost as usual.
fn unknown_tag(rows: &[DumpRow], id_of: &BTreeMap<u64, u64>) -> Option<u64> {
    rows.iter().map(|r| r.tag).find(|t| !id_of.contains_key(t))
}

/// Whether a resume of `saved` restarts LIGGGHTS from the restart file (it holds atoms).
fn fresh_is_restarted(saved: &Saved) -> bool {
    !saved.id_of.is_empty()
}

/// fracseal's side of the backend in a checkpoint (`liggghts.bin`); LIGGGHTS's side is its
/// restart file.
#[derive(Serialize, Deserialize)]
struct Saved {
    /// The set-up it was made for, to refuse a checkpoint of another box or material.
    box_lo: Vec3,
    box_hi: Vec3,
    density: f64,
    liggghts_version: Option<String>,
    dt: f64,
    first_run: bool,
    force_pre: bool,
    tag_of: HashMap<u64, u64>,
    id_of: BTreeMap<u64, u64>,
    used: HashSet<u64>,
    pending_delete: Vec<u64>,
    pending_create: Vec<(u64, NewParticle)>,
    coupling: HashMap<u64, Coupling>,
    lost: Vec<u64>,
    id: Vec<u64>,
    position: Vec<Vec3>,
    velocity: Vec<Vec3>,
    omega: Vec<Vec3>,
    radius: Vec<f64>,
    component: Vec<u8>,
    component_of: HashMap<u64, u8>,
    runs: usize,
    liggghts_step: u64,
    binned_radius: f64,
    timing: ExchangeTiming,
    wait_s: f64,
    loop_time_s: f64,
    loop_runs: u64,
}

impl LiggghtsSolver {
    /// LIGGGHTS's restart file of its state now, moved to `target` (see
    /// [`ParticleSolver::save_checkpoint`]).
    fn write_restart(&mut self, target: &Path) -> Result<()> {
        let local = self.dir.join(LOCAL_RESTART);
        if local.exists() {
            std::fs::remove_file(&local)
                .with_context(|| format!("cannot remove the stale {}", local.display()))?;
        }
        self.proc.send(&format!(
            "write_restart {LOCAL_RESTART}\nwrite_dump all custom {EXCHANGE_DIR}/{STATE_PIPE} {DUMP_COLUMNS}"
        ))?;
        let timeout = self.options.timeout;
        self.state_pipe
            .wait(&mut self.proc, timeout, "write its restart file")?;
        let rows = self.state_pipe.finish(&mut self.proc, timeout)?;
        self.proc.refresh();
        if let Some(tag) = unknown_tag(&rows, &self.id_of) {
            bail!(
                "LIGGGHTS holds atom tag {tag} that fracseal never created, at the checkpoint (tag bookkeeping broke)"
            );
        }
        let size = std::fs::metadata(&local).map(|m| m.len()).unwrap_or(0);
        ensure!(
            size > 0,
            "LIGGGHTS wrote no restart file {} (log: {})",
            local.display(),
            self.dir.join("log.liggghts").display()
        );
        // The LIGGGHTS folder and the checkpoint lie in one results folder, so a rename
        // normally does; a copy where they are on different file systems.
        if std::fs::rename(&local, target).is_err() {
            std::fs::copy(&local, target).with_context(|| {
                format!("cannot copy {} to {}", local.display(), target.display())
            })?;
            let _ = std::fs::remove_file(&local);
        }
        Ok(())
    }

    /// LIGGGHTS writes a restart file (`write_restart`: atoms in their order with tags, x,
    /// v, omega, radius and density, the timestep, and the per-atom data of its fixes: the
    /// pair's contact histories, each mesh's contact tracker, the primitive walls'
    /// histories); fracseal adds its own side (the tag maps, used ids, pending creations and
    /// deletions, the coupling data, the run flags, the neighbour-bin radius and the state
    /// arrays). A state dump sent after `write_restart` marks its end: LIGGGHTS runs its
    /// commands in order, so once the dump arrives the restart file is complete and closed,
    /// and the dump's tags must be the ones fracseal holds.
    pub(super) fn write_checkpoint(&mut self, dir: &Path) -> Result<()> {
        // An empty LIGGGHTS has no per-atom data, and refuses to write a restart file once
        // its atoms are gone ("Atom types must start from 1"): fracseal's side is all.
        if !self.id_of.is_empty() {
            self.write_restart(&dir.join(RESTART_FILE))?;
        }
        let saved = Saved {
            box_lo: self.setup.box_lo,
            box_hi: self.setup.box_hi,
            density: self.density,
            liggghts_version: self.proc.version.clone(),
            dt: self.dt,
            first_run: self.first_run,
            force_pre: self.force_pre,
            tag_of: self.tag_of.clone(),
            id_of: self.id_of.clone(),
            used: self.used.clone(),
            pending_delete: self.pending_delete.clone(),
            pending_create: self.pending_create.clone(),
            coupling: self.coupling.clone(),
            lost: self.lost.clone(),
            id: self.id.clone(),
            position: self.position.clone(),
            velocity: self.velocity.clone(),
            omega: self.omega.clone(),
            radius: self.radius.clone(),
            component: self.component.clone(),
            component_of: self.component_of.clone(),
            runs: self.runs,
            liggghts_step: self.liggghts_step,
            binned_radius: self.binned_radius,
            timing: self.timing,
            wait_s: self.wait_s,
            loop_time_s: self.proc.loop_time_s,
            loop_runs: self.proc.loop_runs,
        };
        crate::io::write_state(&dir.join(STATE_FILE), &saved)
    }

    /// LIGGGHTS cannot read a restart file into a running box: the LIGGGHTS started for
    /// the case is stopped and a new one started on the same folder with `in.resume`
    /// (`read_restart`, then every fix of `in.setup` and `in.coupling` with its id and
    /// style, so LIGGGHTS restores their per-atom data) and a `run 0`, then fracseal's side
    /// is put back. The next run is a `pre yes` set-up: docs/checkpoints.md says what that changes.
    /// A checkpoint of an empty LIGGGHTS keeps the one just started, at the saved step.
    pub(super) fn read_checkpoint(&mut self, dir: &Path) -> Result<()> {
        let state_path = dir.join(STATE_FILE);
        let saved: Saved = crate::io::read_state(&state_path)?;
        ensure!(
            saved.box_lo == self.setup.box_lo
                && saved.box_hi == self.setup.box_hi
                && saved.density == self.density,
            "{} is a checkpoint of a LIGGGHTS box {:?} .. {:?} (density {}); this case has {:?} .. {:?} (density {})",
            state_path.display(),
            saved.box_lo,
            saved.box_hi,
            saved.density,
            self.setup.box_lo,
            self.setup.box_hi,
            self.density
        );
        let restart = dir.join(RESTART_FILE);
        let local = self.dir.join(LOCAL_RESTART);
        let mut fresh = None;
        let mut cmd = String::new();
        if saved.id_of.is_empty() {
            // No atom, so no per-atom data: the LIGGGHTS just started for the case is the
            // one, given the step counter (which times LIGGGHTS's atom sorting).
            let _ = writeln!(cmd, "reset_timestep {}", saved.liggghts_step);
        } else {
            ensure!(
                restart.is_file(),
                "the checkpoint has no LIGGGHTS restart file {}",
                restart.display()
            );
            // A copy: the checkpoint stays whole if this resume fails.
            std::fs::copy(&restart, &local).with_context(|| {
                format!("cannot copy {} to {}", restart.display(), local.display())
            })?;
            self.proc.close();
            fresh = Some(
                Self::launch(
                    &self.setup,
                    &self.dir,
                    self.options.clone(),
                    Some(LOCAL_RESTART),
                )
                .with_context(|| {
                    format!(
                        "restarting LIGGGHTS from {} (log: {})",
                        restart.display(),
                        self.dir.join("log.liggghts").display()
                    )
                })?,
            );
        }
        let s = match fresh.as_mut() {
            Some(f) => f,
            None => &mut *self,
        };
        // The neighbour bins and the step are not in a restart file.
        if saved.binned_radius > 0.0 {
            let _ = writeln!(
                cmd,
                "neigh_modify binsize {}",
                num(2.0 * saved.binned_radius + s.setup.skin)
            );
        }
        if saved.dt != s.setup.dt {
            let _ = writeln!(cmd, "timestep {}", num(saved.dt));
        }
        if fresh_is_restarted(&saved) {
            // The pair's contact-history fix is made, and given its restart data, by the
            // first run's init, and LIGGGHTS refuses `create_atoms` until a run has used the
            // restart data up. A `run 0` does both and moves nothing; the next run is a
            // set-up as it would be anyway. (An init alone, as `write_restart` does, loses
            // the pair's histories: checked by hand, docs/checkpoints.md.)
            cmd.push_str("run 0 post no\n");
        }
        // Check that LIGGGHTS holds the atoms fracseal expects (a dump, as after a run).
        let _ = writeln!(
            cmd,
            "write_dump all custom {EXCHANGE_DIR}/{STATE_PIPE} {DUMP_COLUMNS}"
        );
        s.proc.send(&cmd)?;
        let timeout = s.options.timeout;
        s.state_pipe
            .wait(&mut s.proc, timeout, "read its restart file")?;
        let rows = s.state_pipe.finish(&mut s.proc, timeout)?;
        s.proc.refresh();
        if let (Some(was), Some(now)) = (&saved.liggghts_version, &s.proc.version) {
            ensure!(
                was == now,
                "{} was written by LIGGGHTS {was}; this is LIGGGHTS {now}",
                restart.display()
            );
        }
        if let Some(tag) = unknown_tag(&rows, &saved.id_of) {
            bail!(
                "{} holds atom tag {tag}, which {} does not know (not the restart file of this checkpoint?)",
                restart.display(),
                state_path.display()
            );
        }
        let _ = std::fs::remove_file(&local);
        s.dt = saved.dt;
        // After read_restart LIGGGHTS sets up the next run whatever it is told; say so.
        s.first_run = saved.first_run || fresh_is_restarted(&saved);
        s.force_pre = saved.force_pre;
        (s.tag_of, s.id_of, s.used) = (saved.tag_of, saved.id_of, saved.used);
        (s.pending_delete, s.pending_create) = (saved.pending_delete, saved.pending_create);
        (s.coupling, s.lost) = (saved.coupling, saved.lost);
        (s.id, s.position, s.velocity) = (saved.id, saved.position, saved.velocity);
        (s.omega, s.radius) = (saved.omega, saved.radius);
        (s.component, s.component_of) = (saved.component, saved.component_of);
        (s.runs, s.liggghts_step) = (saved.runs, saved.liggghts_step);
        s.binned_radius = saved.binned_radius;
        (s.timing, s.wait_s) = (saved.timing, saved.wait_s);
        s.proc.loop_time_s += saved.loop_time_s;
        s.proc.loop_runs += saved.loop_runs;
        if let Some(f) = fresh {
            *self = f;
        }
        Ok(())
    }
}
