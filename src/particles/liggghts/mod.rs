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
mod checkpoint;
pub mod exchange;
pub mod generate;
pub mod process;
mod run;
pub mod setup;

pub use checkpoint::{RESTART_FILE, STATE_FILE};
pub use generate::generate;
pub use setup::{Friction, Setup, Standalone, Wall};

use crate::particles::{
    CouplingForces, ExternalReport, NewParticle, ParticleSolver, ParticleState,
};
use crate::timing::ExchangeTiming;
use crate::Vec3;
use anyhow::{bail, Context, Result};
use exchange::{Pipes, StatePipe, STATE_PIPE};
use generate::{EXCHANGE_DIR, RESUME_INPUT};
use process::Process;
use serde::{Deserialize, Serialize};
use std::collections::{BTreeMap, HashMap, HashSet};
use std::path::{Path, PathBuf};
use std::time::Duration;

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
            // A generous bound on LIGGGHTS's cost per particle-step: a hang, not a slow machine, should trip it.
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
    /// Each particle's blend component (atom type - 1), in the order of `id`.
    component: Vec<u8>,
    /// The component each live particle was created of.
    component_of: HashMap<u64, u8>,
    /// Each component's density, kg/m3.
    densities: Vec<f64>,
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
            component: Vec::new(),
            component_of: HashMap::new(),
            densities: setup
                .materials()
                .materials
                .iter()
                .map(|m| m.density)
                .collect(),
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
            if p.component as usize >= self.densities.len() {
                bail!(
                    "cannot insert particle {}: component {} of {}",
                    p.id,
                    p.component,
                    self.densities.len()
                );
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
            self.component.insert(at, p.component);
            self.component_of.insert(p.id, p.component);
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
            self.component.remove(i);
            self.component_of.remove(&id);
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
        self.run(dt, steps)
    }

    fn checkpoints(&self) -> bool {
        true
    }

    /// LIGGGHTS's restart file and fracseal's side (checkpoint.rs).
    fn save_checkpoint(&mut self, dir: &Path) -> Result<()> {
        self.write_checkpoint(dir)
    }

    /// A LIGGGHTS restarted from the checkpoint's restart file (checkpoint.rs).
    fn load_checkpoint(&mut self, dir: &Path) -> Result<()> {
        self.read_checkpoint(dir)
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
            component: &self.component,
            id: &self.id,
            position: &self.position,
            velocity: &self.velocity,
            omega: &self.omega,
            radius: &self.radius,
        }
    }
}
