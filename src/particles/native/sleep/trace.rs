//! The sleep trace: why particles in contact stayed awake, counted over the checks and printed
//! to stderr every 100 coupling steps where `FRACSEAL_SLEEP_TRACE` is set. A tuning aid, not
//! an output.

use super::SleepCounts;
use crate::particles::native::neighbours::NeighbourList;
use crate::particles::native::state::{Particles, FROZEN};

/// Counts of the rules that kept particles in contact awake, over the checks since the last
/// print: a tuning aid (`FRACSEAL_SLEEP_TRACE=1` prints them to stderr every 100 coupling
/// steps), not an output.
#[derive(Debug, Clone, Default)]
pub(super) struct Trace {
    pub(super) checks: u64,
    pub(super) in_contact: u64,
    pub(super) too_fast: u64,
    pub(super) unbalanced: u64,
    pub(super) near_coulomb: u64,
    pub(super) calm: u64,
    pub(super) held: u64,
    pub(super) partners_restless: u64,
    pub(super) speeds: Vec<f64>,
    /// The Coulomb margins (sleep/mod.rs, `coulomb_margin`) of particles with 3+ contacts.
    pub(super) margins: Vec<f64>,
    /// Asleep particles' fluid force against its value at sleep, |F - F_sleep| / |F_sleep|.
    pub(super) fluid_changes: Vec<f64>,
    pub(super) fluid_wakes: u64,
    /// Wakes by a contact force moved (or a contact gained), and by a changed pair set.
    pub(super) force_wakes: u64,
    pub(super) build_wakes: u64,
}

impl Trace {
    /// After a check of the rules ([`super::Sleep::fall_asleep`]): every 100th, print the
    /// counts (with `asleep` particles not awake now and the run's `counts`), then start
    /// again.
    pub(super) fn report(
        &mut self,
        asleep: usize,
        counts: &SleepCounts,
        listed: bool,
        p: &Particles,
        nl: &NeighbourList,
    ) {
        TRACE_CALLS.with(|calls| {
            let k = calls.get() + 1;
            calls.set(k);
            if k % 100 == 0 {
                self.speeds.sort_by(f64::total_cmp);
                self.fluid_changes.sort_by(f64::total_cmp);
                let q = |f: f64| self.speeds.get((f * self.speeds.len() as f64) as usize).copied();
                let fq = |f: f64| {
                    let v = &self.fluid_changes;
                    v.get((f * v.len() as f64) as usize).copied().unwrap_or(f64::NAN)
                };
                eprintln!(
                    "sleep trace: fluid force of the asleep against its value at sleep, relative: median {:.3e}, 90 % {:.3e}, 99 % {:.3e}, 99.9 % {:.3e} over {} checks; wakes: {} by the fluid, {} by a contact force, {} by a pair set; {} sleeps and {} wakes in all",
                    fq(0.5), fq(0.9), fq(0.99), fq(0.999), self.fluid_changes.len(), self.fluid_wakes, self.force_wakes, self.build_wakes, counts.sleeps, counts.wakes
                );
                eprintln!(
                    "sleep trace: {} asleep; of {} checks of particles with 3+ contacts: too fast {}, unbalanced {}, near Coulomb {}, calm {}; held {}, partners restless {}; speed quartiles {:?} {:?} {:?}",
                    asleep, self.in_contact, self.too_fast, self.unbalanced, self.near_coulomb, self.calm, self.held, self.partners_restless, q(0.25), q(0.5), q(0.75)
                );
                // What the sweep would run over now: the active rows (a frozen particle
                // with an awake list partner stays a row), and the frozen ones whose
                // every touching contact is with a frozen partner or a wall.
                let n = p.len();
                let mut active = vec![false; n];
                for i in 0..n {
                    let live_i = p.sleep[i] != FROZEN;
                    active[i] |= live_i;
                    for &j in &nl.j[nl.start[i] as usize..nl.start[i + 1] as usize] {
                        if live_i || p.sleep[j as usize] != FROZEN {
                            active[i] = true;
                            active[j as usize] = true;
                        }
                    }
                }
                let rows = active.iter().filter(|&&a| a).count();
                // The pairs the sweep computes: those with a partner not frozen.
                let (mut pairs, mut live) = (0usize, 0usize);
                for i in 0..n {
                    for &j in &nl.j[nl.start[i] as usize..nl.start[i + 1] as usize] {
                        pairs += 1;
                        live += (p.sleep[i] != FROZEN || p.sleep[j as usize] != FROZEN) as usize;
                    }
                }
                eprintln!(
                    "sleep trace: active rows {rows} of {n} ({:.1} %), {} frozen of them; pairs computed {live} of {pairs} ({:.1} %); listed {}",
                    100.0 * rows as f64 / n.max(1) as f64,
                    (0..n).filter(|&i| active[i] && p.sleep[i] == FROZEN).count(),
                    100.0 * live as f64 / pairs.max(1) as f64,
                    listed
                );
                self.margins.sort_by(f64::total_cmp);
                let m = |f: f64| {
                    let v = &self.margins;
                    v.get((f * v.len() as f64) as usize).copied().unwrap_or(f64::NAN)
                };
                let under = |x: f64| self.margins.partition_point(|&v| v < x);
                eprintln!(
                    "sleep trace: Coulomb margins (1 - (|F_t| + |F_net|) / mu |F_n|) of particles with 3+ contacts: 5 % {:.3}, 25 % {:.3}, median {:.3}; under 0.01: {}, under 0.1: {} of {}",
                    m(0.05), m(0.25), m(0.5), under(0.01), under(0.1), self.margins.len()
                );
                *self = Trace::default();
            }
        });
    }
}

thread_local! {
    static TRACE_CALLS: std::cell::Cell<u64> = const { std::cell::Cell::new(0) };
}
