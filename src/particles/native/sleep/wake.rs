//! The rules for waking: a particle woken by the fluid's force moving, by a neighbour build
//! that changed its pair set, or by a change of gravity (sleep/mod.rs); the wake by a
//! contact force is signalled by the particle's own pass and applied in rows.rs.

use super::Sleep;
use crate::particles::native::neighbours::NeighbourList;
use crate::particles::native::state::{Particles, AWAKE};

impl Sleep {
    /// Wake particle i where it is not awake.
    pub(super) fn wake(&mut self, p: &mut Particles, i: usize) {
        if p.sleep[i] != AWAKE {
            p.sleep[i] = AWAKE;
            p.calm_s[i] = 0.0;
            self.asleep -= 1;
            self.counts.wakes += 1;
            self.active_current = false;
        }
    }

    /// Wake every particle (gravity changed).
    pub fn wake_all(&mut self, p: &mut Particles) {
        for i in 0..p.len() {
            self.wake(p, i);
        }
    }

    /// After the coupling forces were set: wake the asleep particles whose fluid force at rest
    /// moved from its value at sleep (sleep/mod.rs).
    pub fn wake_on_fluid(&mut self, p: &mut Particles) {
        if self.asleep == 0 {
            return;
        }
        let n = p.len();
        let fluid_at = |p: &Particles, i: usize| p.drag_k[i] * (p.fluid_u[i] - p.v[i]) + p.f_ext[i];
        let mean = (0..n).map(|i| fluid_at(p, i).norm()).sum::<f64>() / n.max(1) as f64;
        for i in 0..n {
            if p.sleep[i] == AWAKE {
                continue;
            }
            let (_, tol) = self.settings.tolerances(p.sleep_margin[i]);
            let now = fluid_at(p, i);
            let then = p.sleep_fluid[i];
            let wake = (now - then).norm() > tol * then.norm().max(mean);
            if let Some(t) = &mut self.trace {
                if t.fluid_changes.len() < 1_000_000 {
                    t.fluid_changes
                        .push((now - then).norm() / then.norm().max(1e-300));
                }
                t.fluid_wakes += wake as u64;
            }
            if wake {
                self.wake(p, i);
            }
        }
    }

    /// After a neighbour build: wake the asleep particles whose pair set changed, and mark
    /// the rows stale (the build re-sorted the particles).
    pub fn wake_on_build(&mut self, p: &mut Particles, nl: &NeighbourList) {
        if self.asleep > 0 {
            for i in 0..p.len() {
                if nl.changed[i] != 0 && p.sleep[i] != AWAKE {
                    self.wake(p, i);
                    if let Some(t) = &mut self.trace {
                        t.build_wakes += 1;
                    }
                }
            }
        }
        self.active_current = false;
    }
}
