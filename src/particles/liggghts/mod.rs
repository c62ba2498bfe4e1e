//! The LIGGGHTS particle backend: Debian's LIGGGHTS 3.8.0 driven in lockstep with the coupler.
//!
//! # How it runs
//! [`LiggghtsSolver::start`] writes the inputs of a [`Setup`] into a folder
//! ([`generate::write_inputs`]), makes the exchange pipes, starts `liggghts -echo none -log
//! log.liggghts` there and keeps its stdin open. It sends `include in.setup` and `include
//! in.coupling`, then one block per pipe. Each [`ParticleSolver::advance`] then sends, in
//! this order:
//! 1. `timestep DT` where the step changed;
//! 2. deletions: `group del id ...` + `delete_atoms group del compress no`;
//! 3. creations: `create_atoms 1 single x y z units box` + `set atom TAG diameter D density
//!    RHO vx .. vy .. vz ..`, one pair per particle;
//! 4. `neigh_modify binsize B` where a created particle is larger than any before: bins as
//!    wide as the neighbour cut-off B = 2 r_max + skin, twice LIGGGHTS's default (half the
//!    cut-off). Every `pre yes` set-up rebuilds the mesh walls' bin lists
//!    (`FixNeighlistMesh::generate_bin_list`, over every bin a wall triangle's box touches):
//!    with default bins that was most of a set-up; with bins 8 times larger it is small, and
//!    the coarser pair binning costs nothing visible in LIGGGHTS's loop (the measurements, from
//!    tests/external_overhead.rs, are in BENCHMARKS.md). Bins only shape LIGGGHTS's search,
//!    never which contacts it finds;
//! 5. `next K Gx Gy Gz`, while the pipes are written;
//! 6. `run N pre yes|no post no`: `pre yes` on the first run and whenever particles were
//!    created or deleted or the step changed (LIGGGHTS must rebuild its neighbour lists then:
//!    it has no other way to learn of a new atom, and deletion reshuffles atom indices),
//!    `pre no` otherwise;
//! 7. `write_dump all custom exchange/state.bin ...`, into the state pipe.
//!
//! While LIGGGHTS holds no particle, `advance` sends only the deletions and runs nothing
//! (LIGGGHTS refuses to run without atoms). fracseal reads the state dump as it comes (so
//! LIGGGHTS has read the coupling pipes and finished the run before anything is rewritten).
//! Every wait is a `poll` on a pipe that wakes at least every 20 ms to check the process and
//! the log: a LIGGGHTS that exits, is killed, or writes `ERROR` makes the call fail with the
//! log's last lines; a run that exceeds its time limit ([`Options::timeout`]) fails too.
//! Stale exchange files are removed at start.
//!
//! # Ids
//! LIGGGHTS numbers atoms itself: `create_atoms` gives the new atom the largest existing tag
//! plus one (so a deleted top tag is reused). The backend predicts each tag that way, keeps
//! the map from the coupler's id to the tag, and checks it against every dump (count and
//! radius). A particle created outside the LIGGGHTS box is refused up front (LIGGGHTS would
//! silently skip it). Particles that leave the box during a run are dropped by LIGGGHTS
//! (`thermo_modify lost ignore`) and listed by [`LiggghtsSolver::lost`].
//!
//! # The exchange files (folder `exchange/` of the LIGGGHTS folder, all named pipes)
//! - **In: `K.pipe`, `Gx.pipe`, `Gy.pipe`, `Gz.pipe`.** Read by LIGGGHTS atomfile variables,
//!   one block per coupling step, written after the `next` that reads them. A block is the
//!   particle count on one line, then one `TAG VALUE` line per particle (LIGGGHTS tag,
//!   ascending). Values are SI: the drag coefficient K in kg/s and G = K u + F in N, where u
//!   is the fluid velocity at the particle and F the explicit force (pressure gradient and
//!   viscous); written in Rust's shortest round-trip form (`{:e}`), so LIGGGHTS's `%lg`
//!   parses the exact doubles. Particles missing from a block get 0. LIGGGHTS applies
//!   `G - K v = K (u - v) + F` with the particle's current velocity v at every sub-step
//!   (`fix coupling all addforce v_cfx v_cfy v_cfz`, `variable cfx atom v_Gx-v_K*vx`).
//!   Four values per particle instead of seven (K, u, F): LIGGGHTS's `sscanf` of the lines
//!   is the largest part of the exchange, and the per-sub-step variable evaluation reads
//!   three atomfile values instead of six. The pipe buffers are grown to 1 MiB, so a block of
//!   up to about 35,000 particles is written at once, and LIGGGHTS parses one block while
//!   the next is formatted. Pipes leave nothing on disk and pace the writer by the reader, so
//!   no block is ever overwritten before it is read.
//! - **Out: `state.bin`.** A LIGGGHTS binary `custom` dump (the `.bin` ending selects binary;
//!   layout in [`exchange::parse_dump`]): `id x y z vx vy vz omegax omegay omegaz radius` per
//!   particle (m, m/s, rad/s, m) as raw doubles, so the state is exact with no formatting on
//!   either side (the `%.17g` text dump it replaced was slow: BENCHMARKS.md).
//!   fracseal holds this pipe open for reading and writing, reads each dump as LIGGGHTS
//!   writes it, and knows where it ends from its header.
//!
//! # Coupling data
//! [`ParticleSolver::set_coupling`] takes arrays in the order of the last `state()` and keys
//! them by id; they stay in force, following their particles, until set again (empty arrays
//! clear them), as in the native DEM. Particles created since get none until then.
//!
//! # Known differences from the native DEM
//! With `pre no`, LIGGGHTS's velocity-Verlet starts a run with the forces from the end of the
//! previous one, so new coupling data act half a sub-step late; this is how LIGGGHTS behaves
//! under CFDEM too. The explicit drag needs dt below about twice m/K (DESIGN.md section 3).

pub mod bench;
pub mod exchange;
pub mod generate;
pub mod process;
pub mod setup;

pub use generate::generate;
pub use setup::{Friction, Setup, Standalone, Wall};

use crate::particles::{
    CouplingForces, ExternalReport, NewParticle, ParticleSolver, ParticleState,
};
use crate::timing::ExchangeTiming;
use crate::Vec3;
use anyhow::{bail, ensure, Context, Result};
use exchange::{DumpRow, Pipes, StatePipe, DUMP_COLUMNS, PIPES, STATE_PIPE};
use generate::{num, EXCHANGE_DIR, RESUME_INPUT};
use process::Process;
use serde::{Deserialize, Serialize};
use std::collections::{BTreeMap, HashMap, HashSet};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// Driver options.
#[derive(Debug, Clone)]
pub struct Options {
    /// Longest wait for LIGGGHTS to start, or to read the coupling pipes.
    pub timeout: Duration,
    /// A run may take this long plus [`Options::seconds_per_particle_step`] per particle-step.
    pub seconds_per_particle_step: f64,
    /// Start every run with `pre yes`, so that new coupling forces act from the first sub-step.
    pub always_pre: bool,
    /// MPI ranks of LIGGGHTS (1: no MPI; `external.liggghts_processes`).
    pub processes: usize,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            timeout: Duration::from_secs(30),
            // About 20 times slower than LIGGGHTS measured here (2.2 million particle-steps/s).
            seconds_per_particle_step: 1e-5,
            always_pre: false,
            processes: 1,
        }
    }
}

/// Per-particle coupling data for the next run: K and G = K u + F, so that LIGGGHTS applies
/// G - K v = K (u - v) + F.
#[derive(Debug, Clone, Copy, Serialize, Deserialize)]
struct Coupling {
    k: f64,
    g: Vec3,
}

/// The LIGGGHTS backend (see the module docs).
pub struct LiggghtsSolver {
    proc: Process,
    pipes: Pipes,
    state_pipe: StatePipe,
    dir: PathBuf,
    options: Options,
    density: f64,
    setup: Setup,
    dt: f64,
    first_run: bool,
    /// The next run must be `pre yes` (set while LIGGGHTS held no particle).
    force_pre: bool,
    /// Coupler id <-> LIGGGHTS tag of the particles alive in LIGGGHTS (as of the last dump,
    /// plus pending creations and deletions).
    tag_of: HashMap<u64, u64>,
    id_of: BTreeMap<u64, u64>,
    /// Ids ever used (ids are never reused within a run).
    used: HashSet<u64>,
    pending_delete: Vec<u64>,
    pending_create: Vec<(u64, NewParticle)>,
    coupling: HashMap<u64, Coupling>,
    lost: Vec<u64>,
    // The state, sorted by coupler id.
    id: Vec<u64>,
    position: Vec<Vec3>,
    velocity: Vec<Vec3>,
    omega: Vec<Vec3>,
    radius: Vec<f64>,
    runs: usize,
    /// LIGGGHTS's step counter: the DEM steps of every run sent.
    liggghts_step: u64,
    /// Largest particle radius LIGGGHTS's neighbour bins were sized for (0: default bins).
    binned_radius: f64,
    /// Exchange timing: write (commands, formatting and writing the pipe blocks: until they
    /// are all in the pipes, or read where a pipe's buffer is too small), wait (until the
    /// state dump starts: LIGGGHTS parsing the blocks, its set-up and run), read (the dump,
    /// as LIGGGHTS writes it, and the bookkeeping).
    timing: ExchangeTiming,
    wait_s: f64,
}

impl LiggghtsSolver {
    /// Write the inputs into `dir`, start LIGGGHTS there and set up the exchange.
    pub fn start(setup: &Setup, dir: &Path, options: Options) -> Result<LiggghtsSolver> {
        Self::launch(setup, dir, options, None)
    }

    /// [`LiggghtsSolver::start`]; with `restart` (a file name relative to `dir`), the set-up
    /// reads the box and the atoms from that restart file instead of creating an empty box.
    fn launch(
        setup: &Setup,
        dir: &Path,
        options: Options,
        restart: Option<&str>,
    ) -> Result<LiggghtsSolver> {
        match restart {
            Some(file) => generate::write_resume_inputs(setup, dir, file)?,
            None => generate::write_inputs(setup, dir)?,
        }
        let exchange = dir.join(EXCHANGE_DIR);
        // Stale exchange files from an earlier run would be read as this run's.
        if exchange.exists() {
            std::fs::remove_dir_all(&exchange)
                .with_context(|| format!("cannot clear {}", exchange.display()))?;
        }
        std::fs::create_dir_all(&exchange)
            .with_context(|| format!("cannot create {}", exchange.display()))?;
        let pipes = Pipes::create(&exchange)?;
        let state_pipe = StatePipe::create(&exchange.join(STATE_PIPE))?;
        crate::external::check_mpi_as_root("external.liggghts_processes", options.processes)?;
        let proc = Process::spawn(dir, options.processes)?;
        let mut s = LiggghtsSolver {
            proc,
            pipes,
            state_pipe,
            dir: dir.to_path_buf(),
            options,
            density: setup.material.density,
            setup: setup.clone(),
            dt: setup.dt,
            first_run: true,
            force_pre: false,
            tag_of: HashMap::new(),
            id_of: BTreeMap::new(),
            used: HashSet::new(),
            pending_delete: Vec::new(),
            pending_create: Vec::new(),
            coupling: HashMap::new(),
            lost: Vec::new(),
            id: Vec::new(),
            position: Vec::new(),
            velocity: Vec::new(),
            omega: Vec::new(),
            radius: Vec::new(),
            runs: 0,
            liggghts_step: 0,
            binned_radius: 0.0,
            timing: ExchangeTiming::default(),
            wait_s: 0.0,
        };
        let setup_input = if restart.is_some() {
            RESUME_INPUT
        } else {
            "in.setup"
        };
        s.proc
            .send(&format!("include {setup_input}\ninclude in.coupling"))?;
        // The variable definitions read one (empty) block each.
        let timeout = s.options.timeout;
        s.pipes
            .write_blocks(|_| b"0\n".to_vec(), &mut s.proc, timeout)?;
        s.proc.send("print \"FRACSEAL READY\"")?;
        Ok(s)
    }

    /// The LIGGGHTS folder (inputs, log, exchange).
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// Coupler ids of particles LIGGGHTS dropped because they left its box.
    pub fn lost(&self) -> &[u64] {
        &self.lost
    }

    /// The process id of `liggghts` (for tests that kill it).
    pub fn pid(&self) -> u32 {
        self.proc.pid()
    }

    /// LIGGGHTS's last `Loop time` (seconds, steps), from its log.
    pub fn last_loop_time(&self) -> Option<(f64, usize)> {
        let log = std::fs::read_to_string(self.dir.join("log.liggghts")).ok()?;
        bench::parse_loop_time(&log)
    }

    /// Send a raw command line (for tests and diagnostics).
    pub fn command(&mut self, line: &str) -> Result<()> {
        self.proc.send(line)
    }

    /// The tag LIGGGHTS will give the next created atom.
    fn next_tag(&self) -> u64 {
        self.id_of.keys().next_back().map_or(1, |t| t + 1)
    }

    fn index_of(&self, id: u64) -> Option<usize> {
        self.id.binary_search(&id).ok()
    }

    /// The coupling data of the particles in LIGGGHTS, by ascending tag.
    fn coupling_rows(&self) -> Vec<(u64, Coupling)> {
        self.id_of
            .iter()
            .filter_map(|(&tag, id)| self.coupling.get(id).map(|c| (tag, *c)))
            .collect()
    }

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

    /// Replace the local state by the dump's rows.
    fn read_state(&mut self, rows: Vec<DumpRow>) -> Result<()> {
        let mut by_id: Vec<(u64, DumpRow)> = Vec::with_capacity(rows.len());
        for row in rows {
            let Some(&id) = self.id_of.get(&row.tag) else {
                bail!(
                    "LIGGGHTS holds atom tag {} that fracseal never created (tag bookkeeping broke)",
                    row.tag
                );
            };
            by_id.push((id, row));
        }
        // Tags missing from the dump left the box (a dump lists each tag once, so equal
        // counts mean none is missing).
        let mut gone: Vec<u64> = Vec::new();
        if by_id.len() != self.id_of.len() {
            let mut seen: Vec<u64> = by_id.iter().map(|(_, r)| r.tag).collect();
            seen.sort_unstable();
            gone = self
                .id_of
                .keys()
                .filter(|t| seen.binary_search(t).is_err())
                .copied()
                .collect();
        }
        for tag in gone {
            let id = self.id_of.remove(&tag).expect("listed");
            self.tag_of.remove(&id);
            self.coupling.remove(&id);
            self.lost.push(id);
        }
        // Divergence: LIGGGHTS writes nan/inf for a particle that blew up.
        if let Some((id, row)) = by_id.iter().find(|(_, r)| {
            !(r.position
                .iter()
                .chain(r.velocity.iter())
                .chain(r.omega.iter()))
            .all(|x| x.is_finite())
        }) {
            return Err(self.proc.failure(&format!(
                "LIGGGHTS diverged: particle {id} (tag {}) has a non-finite state (x {:?}, v {:?})",
                row.tag, row.position, row.velocity
            )));
        }
        by_id.sort_by_key(|(id, _)| *id);
        // Check the id map: each particle must keep the radius it was created with.
        for (id, row) in &by_id {
            if let Some(i) = self.index_of(*id) {
                let r = self.radius[i];
                if (row.radius - r).abs() > 1e-9 * r {
                    bail!(
                        "LIGGGHTS atom {} (fracseal id {id}) has radius {} where {r} was set: tag bookkeeping broke",
                        row.tag,
                        row.radius
                    );
                }
            }
        }
        self.id = by_id.iter().map(|(id, _)| *id).collect();
        self.position = by_id.iter().map(|(_, r)| r.position).collect();
        self.velocity = by_id.iter().map(|(_, r)| r.velocity).collect();
        self.omega = by_id.iter().map(|(_, r)| r.omega).collect();
        self.radius = by_id.iter().map(|(_, r)| r.radius).collect();
        Ok(())
    }
}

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
    runs: usize,
    liggghts_step: u64,
    binned_radius: f64,
    timing: ExchangeTiming,
    wait_s: f64,
    loop_time_s: f64,
    loop_runs: u64,
}

impl ParticleSolver for LiggghtsSolver {
    fn name(&self) -> &'static str {
        "liggghts"
    }

    fn insert(&mut self, particles: &[NewParticle]) -> Result<()> {
        for p in particles {
            if self.used.contains(&p.id) {
                bail!("cannot insert particle {}: the id was used before", p.id);
            }
            if !(p.radius.is_finite() && p.radius > 0.0) {
                bail!(
                    "cannot insert particle {}: radius {} is not positive",
                    p.id,
                    p.radius
                );
            }
            if !p
                .position
                .iter()
                .chain(p.velocity.iter())
                .all(|x| x.is_finite())
            {
                bail!(
                    "cannot insert particle {}: position or velocity not finite",
                    p.id
                );
            }
            if !self.setup.in_box(&p.position) {
                bail!(
                    "cannot insert particle {} at {:?}: outside the LIGGGHTS box {:?} .. {:?}",
                    p.id,
                    p.position,
                    self.setup.box_lo,
                    self.setup.box_hi
                );
            }
            self.used.insert(p.id);
            self.pending_create.push((p.id, *p));
            // The local state shows it at once, as the native DEM does; ids ascend in time,
            // so pushing keeps the order sorted unless the coupler inserts out of order.
            let at = self.id.partition_point(|&x| x < p.id);
            self.id.insert(at, p.id);
            self.position.insert(at, p.position);
            self.velocity.insert(at, p.velocity);
            self.omega.insert(at, Vec3::zeros());
            self.radius.insert(at, p.radius);
        }
        Ok(())
    }

    fn remove(&mut self, ids: &[u64]) -> Result<()> {
        for &id in ids {
            let Some(i) = self.index_of(id) else {
                if self.lost.contains(&id) {
                    continue;
                }
                bail!("cannot remove particle {id}: no such particle");
            };
            self.id.remove(i);
            self.position.remove(i);
            self.velocity.remove(i);
            self.omega.remove(i);
            self.radius.remove(i);
            self.coupling.remove(&id);
            if let Some(k) = self.pending_create.iter().position(|(pid, _)| *pid == id) {
                self.pending_create.remove(k);
            } else {
                self.pending_delete.push(id);
            }
        }
        Ok(())
    }

    fn set_coupling(&mut self, forces: &CouplingForces) -> Result<()> {
        let n = self.id.len();
        // Empty arrays mean no coupling force (as in the native DEM).
        if forces.drag_coefficient.is_empty()
            && forces.fluid_velocity.is_empty()
            && forces.explicit_force.is_empty()
        {
            self.coupling.clear();
            return Ok(());
        }
        if forces.drag_coefficient.len() != n
            || forces.fluid_velocity.len() != n
            || forces.explicit_force.len() != n
        {
            bail!(
                "coupling forces for {} / {} / {} particles, the state holds {n}",
                forces.drag_coefficient.len(),
                forces.fluid_velocity.len(),
                forces.explicit_force.len()
            );
        }
        self.coupling.clear();
        for i in 0..n {
            let (k, u, f) = (
                forces.drag_coefficient[i],
                forces.fluid_velocity[i],
                forces.explicit_force[i],
            );
            if !(k.is_finite() && u.iter().chain(f.iter()).all(|x| x.is_finite())) {
                bail!("coupling forces of particle {} are not finite", self.id[i]);
            }
            let c = Coupling { k, g: k * u + f };
            if !c.g.iter().all(|x| x.is_finite()) {
                bail!(
                    "coupling force K u + F of particle {} overflows",
                    self.id[i]
                );
            }
            self.coupling.insert(self.id[i], c);
        }
        Ok(())
    }

    fn advance(&mut self, dt: f64, steps: usize) -> Result<()> {
        if !(dt.is_finite() && dt > 0.0) {
            bail!("DEM step must be positive, got {dt}");
        }
        let t0 = Instant::now();
        let mut cmd = String::new();
        let mut pre = self.first_run || self.options.always_pre;
        if (dt - self.dt).abs() > 1e-12 * self.dt {
            let _ = writeln!(cmd, "timestep {}", num(dt));
            self.dt = dt;
            pre = true;
        }
        if !self.pending_delete.is_empty() {
            cmd.push_str("group del id");
            for id in std::mem::take(&mut self.pending_delete) {
                let tag = self.tag_of.remove(&id).expect("alive ids have tags");
                self.id_of.remove(&tag);
                let _ = write!(cmd, " {tag}");
            }
            cmd.push_str("\ndelete_atoms group del compress no\n");
            pre = true;
        }
        let mut resize_bins = false;
        for (id, p) in std::mem::take(&mut self.pending_create) {
            let tag = self.next_tag();
            self.tag_of.insert(id, tag);
            self.id_of.insert(tag, id);
            let (x, v) = (p.position, p.velocity);
            let _ = writeln!(
                cmd,
                "create_atoms 1 single {} {} {} units box\nset atom {tag} diameter {} density {} vx {} vy {} vz {}",
                num(x.x),
                num(x.y),
                num(x.z),
                num(2.0 * p.radius),
                num(self.density),
                num(v.x),
                num(v.y),
                num(v.z)
            );
            pre = true;
            if p.radius > self.binned_radius {
                self.binned_radius = p.radius;
                resize_bins = true;
            }
        }
        if resize_bins {
            // Bins as wide as the neighbour cut-off, twice LIGGGHTS's default (module docs).
            let _ = writeln!(
                cmd,
                "neigh_modify binsize {}",
                num(2.0 * self.binned_radius + self.setup.skin)
            );
        }
        if self.tag_of.is_empty() {
            // LIGGGHTS cannot run without atoms ("Atom sorting has bin size = 0.0"), and
            // there is nothing to move: send the deletions, keep the step for the next run.
            if !cmd.is_empty() {
                self.proc.send(&cmd)?;
            }
            self.force_pre = true;
            self.id.clear();
            self.position.clear();
            self.velocity.clear();
            self.omega.clear();
            self.radius.clear();
            return Ok(());
        }
        if std::mem::take(&mut self.force_pre) {
            pre = true;
        }
        let _ = writeln!(cmd, "next {}", PIPES.join(" "));
        let _ = writeln!(
            cmd,
            "run {steps} pre {} post no",
            if pre { "yes" } else { "no" }
        );
        // Binary (the name ends in .bin): raw doubles, exact, and no formatting on either
        // side. Unsorted: read_state orders by id itself. Into the state pipe, which
        // fracseal reads as LIGGGHTS writes.
        let _ = writeln!(
            cmd,
            "write_dump all custom {EXCHANGE_DIR}/{STATE_PIPE} {DUMP_COLUMNS}"
        );
        self.proc.send(&cmd)?;
        let rows = self.coupling_rows();
        let comp: [fn(&Coupling) -> f64; PIPES.len()] = [|c| c.k, |c| c.g.x, |c| c.g.y, |c| c.g.z];
        let block = |i: usize| {
            let get = comp[i];
            exchange::atomfile_block(rows.iter().map(|(t, c)| (*t, get(c))))
        };
        let timeout = self.options.timeout;
        self.pipes.write_blocks(block, &mut self.proc, timeout)?;
        let t1 = Instant::now();
        let work = steps as f64 * (self.tag_of.len().max(1)) as f64;
        let limit =
            timeout + Duration::from_secs_f64(work * self.options.seconds_per_particle_step);
        self.state_pipe
            .wait(&mut self.proc, limit, "finish the run")?;
        let t2 = Instant::now();
        self.first_run = false;
        self.runs += 1;
        self.liggghts_step += steps as u64;
        let rows = self.state_pipe.finish(&mut self.proc, timeout)?;
        self.read_state(rows)?;
        self.proc.refresh();
        self.timing.steps += 1;
        self.timing.write_s += (t1 - t0).as_secs_f64();
        self.wait_s += (t2 - t1).as_secs_f64();
        self.timing.read_s += t2.elapsed().as_secs_f64();
        Ok(())
    }

    fn checkpoints(&self) -> bool {
        true
    }

    /// LIGGGHTS writes a restart file (`write_restart`: atoms in their order with tags, x,
    /// v, omega, radius and density, the timestep, and the per-atom data of its fixes: the
    /// pair's contact histories, each mesh's contact tracker, the primitive walls'
    /// histories); fracseal adds its own side (the tag maps, used ids, pending creations and
    /// deletions, the coupling data, the run flags, the neighbour-bin radius and the state
    /// arrays). A state dump sent after `write_restart` marks its end: LIGGGHTS runs its
    /// commands in order, so once the dump arrives the restart file is complete and closed,
    /// and the dump's tags must be the ones fracseal holds.
    fn save_checkpoint(&mut self, dir: &Path) -> Result<()> {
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
    /// is put back. The next run is a `pre yes` set-up: the README says what that changes.
    /// A checkpoint of an empty LIGGGHTS keeps the one just started, at the saved step.
    fn load_checkpoint(&mut self, dir: &Path) -> Result<()> {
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
            // the pair's histories: checked by hand, README.)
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

    /// LIGGGHTS's version as it reports it; in the exchange's time, LIGGGHTS's solve is its
    /// own `Loop time` summed from its log, and the handshake is the rest of the wait for its
    /// state dump (reading the pipes, `create_atoms`, `pre yes` set-up, the dump itself).
    fn external(&self) -> Option<ExternalReport> {
        let mut t = self.timing;
        t.solver_s = self.proc.loop_time_s;
        t.handshake_s = (self.wait_s - t.solver_s).max(0.0);
        Some(ExternalReport {
            version: self.proc.version.clone(),
            exchange: t,
        })
    }

    fn state(&self) -> ParticleState<'_> {
        ParticleState {
            id: &self.id,
            position: &self.position,
            velocity: &self.velocity,
            omega: &self.omega,
            radius: &self.radius,
        }
    }
}
