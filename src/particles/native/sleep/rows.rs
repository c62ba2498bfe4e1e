//! The frozen-row bookkeeping of sleeping: which rows a sub-step computes while some
//! particles sleep, and, between sub-steps, the drowsy particles frozen with their values at
//! sleep and the frozen ones that signalled woken.

use super::{contacts_of, Contacts, Sleep, WAKE};
use crate::particles::native::neighbours::NeighbourList;
use crate::particles::native::state::{Particles, DROWSY, FROZEN};

impl Sleep {
    /// Before a pass while some sleep: the rows it runs over. Over the active rows once more
    /// than half the particles sleep; below that, over every row (a frozen particle's row
    /// still skips its pairs with frozen partners, and its pass finds its force unchanged:
    /// the same results), which spares rebuilding the list at every sleep and wake while
    /// few are asleep and many change (measured on the paper's seal at 3.65 volumes: 4 %
    /// asleep, 80 sleeps and wakes a coupling step).
    pub fn prepare(&mut self, p: &Particles, nl: &NeighbourList) -> Option<&[u32]> {
        self.listed = 2 * self.asleep > p.len();
        if self.listed {
            self.refresh_active(p, nl);
            return Some(&self.active);
        }
        if self.signal.len() != p.len() {
            self.signal.clear();
            self.signal.resize(p.len(), 0);
        }
        None
    }

    /// The rows a sub-step computes: every particle not frozen, and every frozen one with a
    /// list partner that is not (its pairs with that partner change, and its force must be
    /// checked). Recomputed only when the sleep states or the list changed.
    pub fn refresh_active(&mut self, p: &Particles, nl: &NeighbourList) {
        if self.active_current {
            return;
        }
        let n = p.len();
        self.calm.clear();
        self.calm.resize(n, 0);
        let mark = &mut self.calm;
        for i in 0..n {
            let live_i = p.sleep[i] != FROZEN;
            mark[i] |= live_i as u8;
            for &j in &nl.j[nl.start[i] as usize..nl.start[i + 1] as usize] {
                let j = j as usize;
                if live_i || p.sleep[j] != FROZEN {
                    mark[i] = 1;
                    mark[j] = 1;
                }
            }
        }
        self.active.clear();
        self.active
            .extend((0..n as u32).filter(|&i| mark[i as usize] != 0));
        self.signal.clear();
        self.signal.resize(n, 0);
        self.active_current = true;
    }

    /// Between sub-steps: drowsy particles (just evaluated at rest) record their values at
    /// sleep and freeze; frozen ones that signalled wake. Counts the sub-step.
    pub fn after_pass(&mut self, p: &mut Particles, c: &Contacts, counted: bool) {
        let n = p.len() as u64;
        if counted {
            self.counts.particle_steps += n;
            self.counts.asleep_steps += self.asleep as u64;
        }
        if self.asleep == 0 {
            return;
        }
        if counted && self.listed {
            self.counts.skipped_rows += n - self.active.len() as u64;
        }
        let mut changed = false;
        let rows = if self.listed {
            self.active.len()
        } else {
            p.len()
        };
        for a in 0..rows {
            let i = if self.listed {
                self.active[a] as usize
            } else {
                a
            };
            match p.sleep[i] {
                DROWSY => {
                    let (mut scale, mut touching) = (0.0, 0u32);
                    contacts_of(i, p, c, |f, _, _, _| {
                        scale += f.norm();
                        touching += 1;
                    });
                    p.sleep_force[i] = p.force[i];
                    p.sleep_scale[i] = scale;
                    p.sleep_contacts[i] = touching;
                    p.sleep[i] = FROZEN;
                    changed = true;
                }
                FROZEN if self.signal[i] == WAKE => {
                    self.signal[i] = 0;
                    self.wake(p, i);
                    if let Some(t) = &mut self.trace {
                        t.force_wakes += 1;
                    }
                }
                _ => {}
            }
        }
        if changed {
            self.active_current = false;
        }
    }
}
