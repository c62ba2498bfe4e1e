//! One advance of the LIGGGHTS backend: the step, deletions and creations as LIGGGHTS
//! commands, the `run` with its coupling blocks written into the pipes, and the state dump it
//! writes back read into the local state (the order is in the module docs of liggghts/).

use super::exchange::{self, DumpRow, DUMP_COLUMNS, PIPES, STATE_PIPE};
use super::generate::{num, EXCHANGE_DIR};
use super::{Coupling, LiggghtsSolver};
use anyhow::{bail, Result};
use std::fmt::Write as _;
use std::time::{Duration, Instant};

impl LiggghtsSolver {
    /// [`crate::particles::ParticleSolver::advance`]: the commands of one advance in the order of the module
    /// docs (liggghts/mod.rs), the coupling blocks written into the pipes, and the state dump
    /// read back.
    pub(super) fn run(&mut self, dt: f64, steps: usize) -> Result<()> {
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
                "create_atoms {} single {} {} {} units box\nset atom {tag} diameter {} density {} vx {} vy {} vz {}",
                super::generate::component_type(p.component),
                num(x.x),
                num(x.y),
                num(x.z),
                num(2.0 * p.radius),
                num(self.densities[p.component as usize]),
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
            self.component.clear();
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
        self.component = by_id
            .iter()
            .map(|(id, _)| self.component_of.get(id).copied().unwrap_or(0))
            .collect();
        Ok(())
    }
}
