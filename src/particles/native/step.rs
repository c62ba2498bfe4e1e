//! The native DEM's step loop: an advance of `steps` sub-steps of velocity Verlet, each one
//! fused sweep (or separate timed passes) with the neighbour rebuilds between them, and the
//! force pass after an insert or remove. The contact energy ledger watches this same loop
//! where it is on (energy.rs): the loop then runs each step as separate passes, the half
//! kicks one by one, so that the ledger sees the state between them.

use super::contact::{self, PairBuffer, Rows};
use super::energy::Ledger;
use super::integrate::{self, StepCtx, Then};
use super::neighbours::NeighbourList;
use super::sleep;
use super::state::Particles;
use super::NativeDem;
use anyhow::{ensure, Result};
use std::time::Instant;

/// What [`NativeDem::step_parts`] lends a step.
struct StepParts<'a> {
    ctx: StepCtx<'a>,
    p: &'a mut Particles,
    nl: &'a mut NeighbourList,
    buf: &'a mut PairBuffer,
    blocks: &'a mut Vec<(f64, usize)>,
    rows: Rows<'a>,
}

impl NativeDem {
    /// [`crate::particles::ParticleSolver::advance`]: the force pass where particles were
    /// inserted or removed, then the sub-steps, with the ledger watching where it is on, and
    /// at the end the sleep rules.
    pub(super) fn advance_steps(&mut self, dt: f64, steps: usize) -> Result<()> {
        ensure!(
            dt > 0.0 && dt.is_finite(),
            "the DEM step must be positive, got {dt}"
        );
        if self.p.len() == 0 {
            self.steps += steps as u64;
            return Ok(());
        }
        let reevaluated = self.dirty;
        if self.dirty {
            // Forces of the current state without advancing any history.
            self.build(dt)?;
        }
        let parallel = self.parallel();
        if self.dirty {
            // Booked once, as other work (not a step's sweep): one clock read.
            let t0 = Instant::now();
            self.fused_sweep(0.0, dt, Then::Nothing, parallel);
            self.after_pass(false);
            self.times.other_s += t0.elapsed().as_secs_f64();
            self.dirty = false;
            // The ledger's parts are of the particles before the change: evaluate them
            // again at the next steps, even where this advance takes none.
            if let Some(l) = &mut self.ledger {
                l.current = false;
            }
        }
        if steps == 0 {
            return Ok(());
        }
        if self.ledger.is_some() {
            ensure!(
                self.sleep.is_none(),
                "the contact energy ledger does not book sleeping particles (their contacts are not evaluated): turn sleeping off (particles.sleep = false) to keep the ledger"
            );
        }
        let mut ledger = self.ledger.take();
        if let Some(l) = &mut ledger {
            // What the contacts hold now (insertions and removals since the last advance
            // changed it outside the ledger), and the parts of the forces the first kick
            // applies: the last evaluation's, unless the particles changed since.
            if reevaluated || !l.current {
                self.evaluate_ledger(l, 0.0);
            }
            l.begin();
        }
        self.step_loop(dt, steps, parallel, ledger.as_mut())?;
        if let Some(l) = &mut ledger {
            l.end();
        }
        self.ledger = ledger;
        if let Some(sl) = &mut self.sleep {
            let c = sleep::Contacts {
                nl: &self.nl,
                buf: &self.buf,
                laws: &self.laws,
                walls: &self.walls,
            };
            sl.fall_asleep(&mut self.p, &c, self.settings.gravity, dt * steps as f64);
        }
        Ok(())
    }

    /// The one step loop: `steps` sub-steps of `dt`, watched by the ledger where it is on.
    fn step_loop(
        &mut self,
        dt: f64,
        steps: usize,
        parallel: bool,
        mut ledger: Option<&mut Ledger>,
    ) -> Result<()> {
        let skin = self.settings.skin;
        let half_skin2 = 0.25 * skin * skin;
        // Each step: half kick and drift (done by the previous step's last pass, or here for
        // the first), a rebuild where a particle has moved half the skin, the contacts, then
        // the forces and the second half kick (with the next step's first half kick and drift,
        // unless this is the last).
        let t0 = Instant::now();
        self.prepare_kick(dt);
        let sleeping = self.some_asleep();
        if let Some(l) = ledger.as_deref_mut() {
            l.before_kick(&self.p);
        }
        let mut d2 = integrate::kick_drift(&mut self.p, &self.kick, dt, parallel, sleeping);
        if let Some(l) = ledger.as_deref_mut() {
            l.book(&self.p, 0.5 * dt, self.settings.gravity);
        }
        self.times.other_s += t0.elapsed().as_secs_f64();
        for s in 0..steps {
            if d2 > half_skin2 {
                self.build(dt)?;
            }
            let then = if s + 1 == steps {
                Then::Kick
            } else {
                Then::KickDrift
            };
            d2 = match ledger.as_deref_mut() {
                None => self.step_passes(dt, dt, then, parallel),
                Some(l) => self.watched_step(l, dt, then, parallel),
            };
            self.after_pass(true);
            self.steps += 1;
        }
        Ok(())
    }

    /// Whether the passes run on the pool (enough rows to compute, and more than one thread).
    fn parallel(&mut self) -> bool {
        let rows = match &mut self.sleep {
            Some(sl) if sl.asleep > 0 => sl
                .prepare(&self.p, &self.nl)
                .map_or(self.p.len(), |a| a.len()),
            _ => self.p.len(),
        };
        rows >= self.parallel_min && rayon::current_num_threads() > 1
    }

    /// Whether some particles sleep now.
    fn some_asleep(&self) -> bool {
        self.sleep.as_ref().is_some_and(|s| s.asleep > 0)
    }

    /// After a pass: freeze the drowsy particles and wake those that signalled (sleep.rs).
    /// `counted`: the pass was a sub-step.
    fn after_pass(&mut self, counted: bool) {
        if let Some(sl) = &mut self.sleep {
            let c = sleep::Contacts {
                nl: &self.nl,
                buf: &self.buf,
                laws: &self.laws,
                walls: &self.walls,
            };
            sl.after_pass(&mut self.p, &c, counted);
        }
    }

    /// Rebuild the neighbour list (re-sorting the particles), size the pair buffer, and
    /// re-gather the kick factors for step `dt`.
    fn build(&mut self, dt: f64) -> Result<()> {
        let t0 = Instant::now();
        self.nl
            .build(&mut self.p, self.settings.skin, &self.settings.walls)?;
        if let Some(sl) = &mut self.sleep {
            sl.wake_on_build(&mut self.p, &self.nl);
        }
        self.buf.resize(self.nl.pairs(), self.laws.pair_rolling);
        self.prepare_kick(dt);
        self.times.neighbours_s += t0.elapsed().as_secs_f64();
        Ok(())
    }

    pub(super) fn prepare_kick(&mut self, dt: f64) {
        let s = &self.settings;
        self.kick
            .prepare(&self.p, 0.5 * dt, s.gravity, s.lock_rotation);
    }

    /// One step's contacts, forces and kicks (`then`), fused or split as set; returns the
    /// largest squared displacement since the last build after a drift.
    fn step_passes(&mut self, dt_shear: f64, dt: f64, then: Then, parallel: bool) -> f64 {
        if self.split_phases {
            self.split_step(dt_shear, dt, then, parallel)
        } else {
            self.fused_step(dt_shear, dt, then, parallel)
        }
    }

    /// A step's read-only context beside the arrays its passes write (disjoint fields, so
    /// both forms of a step hold them at once).
    fn step_parts(&mut self, dt_shear: f64, dt: f64) -> StepParts<'_> {
        let (rows, sleep) = match &mut self.sleep {
            Some(sl) if sl.asleep > 0 => {
                let settings = sl.settings;
                let listed = sl.prepare(&self.p, &self.nl).is_some();
                let signal = contact::SyncPtr(sl.signal.as_mut_ptr());
                let rows = if listed {
                    Rows::Listed(&sl.active)
                } else {
                    Rows::All
                };
                (rows, Some((settings, signal)))
            }
            _ => (Rows::All, None),
        };
        StepParts {
            ctx: StepCtx {
                laws: &self.laws,
                walls: &self.walls,
                dt_shear,
                kick: &self.kick,
                dt,
                sleep,
            },
            p: &mut self.p,
            nl: &mut self.nl,
            buf: &mut self.buf,
            blocks: &mut self.blocks,
            rows,
        }
    }

    /// [`NativeDem::step_passes`] as one fused sweep (timed as `fused_s`).
    fn fused_step(&mut self, dt_shear: f64, dt: f64, then: Then, parallel: bool) -> f64 {
        let t0 = Instant::now();
        let d2 = self.fused_sweep(dt_shear, dt, then, parallel);
        self.times.fused_s += t0.elapsed().as_secs_f64();
        d2
    }

    /// The fused sweep itself, untimed (the caller books it).
    fn fused_sweep(&mut self, dt_shear: f64, dt: f64, then: Then, parallel: bool) -> f64 {
        let nb = if parallel {
            rayon::current_num_threads()
        } else {
            1
        };
        let s = self.step_parts(dt_shear, dt);
        if s.blocks.len() != nb {
            // Only when the thread count changes.
            s.blocks.resize(nb, (0.0, 0));
        }
        integrate::sweep(s.p, s.nl, s.buf, &s.ctx, then, s.blocks, s.rows)
    }

    /// [`NativeDem::step_passes`] as separate passes, each timed.
    pub(super) fn split_step(&mut self, dt_shear: f64, dt: f64, then: Then, parallel: bool) -> f64 {
        let s = self.step_parts(dt_shear, dt);
        let sleeping = s.ctx.sleep.is_some();
        let t0 = Instant::now();
        contact::pair_pass(s.p, s.nl, s.buf, s.ctx.laws, dt_shear, parallel, s.rows);
        let t1 = Instant::now();
        integrate::particle_pass(s.p, s.nl, s.buf, &s.ctx, Then::Nothing, parallel, s.rows);
        let t2 = Instant::now();
        let d2 = integrate::kick_pass(s.p, s.ctx.kick, dt, then, parallel, sleeping);
        let t3 = Instant::now();
        self.times.contacts_s += (t1 - t0).as_secs_f64();
        self.times.walls_s += (t2 - t1).as_secs_f64();
        self.times.integration_s += (t3 - t2).as_secs_f64();
        d2
    }
}

#[cfg(test)]
mod tests {
    use super::super::testing::{by_id, cluster, material, run_on};
    use super::super::{NativeDem, PARALLEL_MIN};
    use crate::particles::ParticleSolver;
    use crate::Vec3;

    #[test]
    fn momentum_is_conserved_exactly_by_the_pair_buffer() {
        let mut dem = cluster(0.02e-3, 200);
        let momentum = |d: &NativeDem| -> Vec3 {
            let st = d.state();
            (0..st.len())
                .map(|i| st.velocity[i] * material().sphere_mass(st.radius[i]))
                .sum()
        };
        let p0 = momentum(&dem);
        dem.advance(2e-8, 3000).unwrap();
        let p1 = momentum(&dem);
        assert!(
            dem.neighbour_builds() > 2,
            "{} builds",
            dem.neighbour_builds()
        );
        let scale = 200.0 * material().sphere_mass(0.165e-3) * 0.5;
        assert!((p1 - p0).norm() < 1e-12 * scale, "{p0} -> {p1}");
    }

    #[test]
    fn bitwise_identical_for_any_thread_count() {
        // Parallel from any size, so the small cluster runs on 1, 2 and 3 blocks, fused and
        // split, with neighbour rebuilds.
        let run = |threads: usize, split: bool| {
            let mut dem = cluster(0.02e-3, 300);
            dem.set_parallel_min(0);
            dem.set_split_phases(split);
            run_on(&mut dem, threads, 1000);
            assert!(dem.neighbour_builds() > 1, "no rebuild while stepping");
            by_id(&dem)
        };
        let one = run(1, false);
        assert_eq!(one, run(3, false));
        assert_eq!(one, run(2, false));
        assert_eq!(one, run(2, true));
        assert_eq!(one, run(1, true));
    }

    #[test]
    fn bitwise_identical_for_any_thread_count_above_the_serial_size() {
        let run = |threads: usize| {
            let mut dem = cluster(0.02e-3, PARALLEL_MIN + 500);
            run_on(&mut dem, threads, 150);
            by_id(&dem)
        };
        assert_eq!(run(1), run(2));
    }

    #[test]
    fn history_survives_neighbour_rebuilds() {
        // A tiny skin rebuilds (and re-sorts) every few steps, a large one almost never: if the
        // tangential history were lost at a rebuild, the runs would part by far more than
        // round-off.
        let mut a = cluster(0.002e-3, 200);
        let mut b = cluster(0.2e-3, 200);
        a.advance(2e-8, 2000).unwrap();
        b.advance(2e-8, 2000).unwrap();
        println!(
            "builds: {} vs {}",
            a.neighbour_builds(),
            b.neighbour_builds()
        );
        assert!(a.neighbour_builds() > 5 * b.neighbour_builds().max(1));
        let (ra, rb) = (by_id(&a), by_id(&b));
        let mut worst: f64 = 0.0;
        for (x, y) in ra.iter().zip(&rb) {
            worst = worst
                .max((x.2 - y.2).norm())
                .max(((x.3 - y.3) * 0.165e-3).norm());
        }
        println!("largest velocity difference {worst:.3e} m/s");
        assert!(worst < 1e-9, "velocities differ by {worst} m/s");
    }
}
