//! What the native DEM reports of its inside beside the state: the contact counts, the memory
//! of its arrays, and [`DemDiagnostics`], the typed report behind
//! [`crate::particles::ParticleSolver::diagnostics`] that the outputs and the measurements read.
//!
//! The contact counts read the solver's own neighbour list where it is current. Just after an
//! insert or remove it is not (the new particles are not in it, and a removal shifts the
//! indices), and rebuilding it would re-sort the particles, which changes the summation order
//! of the next steps: so the counts search bins of their own there.

use super::state::AWAKE;
use super::{EnergyLedger, NativeDem, SleepCounts};
use crate::Vec3;

/// The native DEM's report on its inside ([`crate::particles::ParticleSolver::diagnostics`]):
/// per-particle forces, phase times, contact and sleep counts, the energy ledger. A view of the
/// solver, each figure computed when asked.
#[derive(Clone, Copy)]
pub struct DemDiagnostics<'a> {
    dem: &'a NativeDem,
}

impl<'a> DemDiagnostics<'a> {
    pub(super) fn of(dem: &'a NativeDem) -> DemDiagnostics<'a> {
        DemDiagnostics { dem }
    }

    /// Per particle, in the order of `state()`: the contact and wall force of the last force
    /// evaluation, N.
    pub fn contact_force(&self) -> &'a [Vec3] {
        &self.dem.p.force
    }

    /// Per particle: the fluid's force at the particle's current velocity, K (u - v) + F, N,
    /// from the coupling forces last set.
    pub fn fluid_force(&self) -> Vec<Vec3> {
        let p = &self.dem.p;
        (0..p.len())
            .map(|i| p.drag_k[i] * (p.fluid_u[i] - p.v[i]) + p.f_ext[i])
            .collect()
    }

    /// Seconds in the DEM's own phases so far, named ([`super::PhaseTimes::named`]).
    pub fn phases(&self) -> Vec<(&'static str, f64)> {
        self.dem.phase_times().named()
    }

    /// Particle-particle and particle-wall contacts now ([`NativeDem::contact_counts`]).
    pub fn contact_counts(&self) -> (usize, usize) {
        self.dem.contact_counts()
    }

    /// Particles asleep now and the sub-step counts so far (None where sleeping is off).
    pub fn sleep_counts(&self) -> Option<(usize, SleepCounts)> {
        self.dem.sleep_counts()
    }

    /// Per particle, in the order of `state()`: whether it is asleep (all false with sleeping
    /// off: the native DEM's snapshots always hold the array).
    pub fn asleep(&self) -> Vec<bool> {
        self.dem.p.sleep.iter().map(|&s| s != AWAKE).collect()
    }

    /// The energy ledger's sums since it was switched on (None where it is off).
    pub fn energy_ledger(&self) -> Option<EnergyLedger> {
        self.dem.energy_ledger()
    }
}

impl NativeDem {
    /// Particle-particle pairs in contact now (overlap > 0), and particle-wall contacts.
    pub fn contact_counts(&self) -> (usize, usize) {
        let p = &self.p;
        let touch = |i: usize, j: usize| (p.x[i] - p.x[j]).norm() < p.radius[i] + p.radius[j];
        let mut pairs = 0;
        if !self.dirty {
            // Through the neighbour list, current except just after an insert or remove.
            for i in 0..p.len() {
                let (s, e) = (self.nl.start[i] as usize, self.nl.start[i + 1] as usize);
                pairs += self.nl.j[s..e]
                    .iter()
                    .filter(|&&j| touch(i, j as usize))
                    .count();
            }
        } else {
            // After an insert or remove (a run's step ends with them): bins as wide as the
            // largest diameter, each pair once.
            let width = 2.0 * p.radius.iter().cloned().fold(0.0, f64::max);
            let bin = |x: &Vec3| (x / width.max(1e-300)).map(|c| c.floor() as i64);
            let mut bins: std::collections::HashMap<_, Vec<usize>> = Default::default();
            for i in 0..p.len() {
                bins.entry(bin(&p.x[i])).or_default().push(i);
            }
            for i in 0..p.len() {
                let b = bin(&p.x[i]);
                for (dx, dy, dz) in neighbour_bin_offsets() {
                    let key = b + nalgebra::Vector3::new(dx, dy, dz);
                    if let Some(list) = bins.get(&key) {
                        pairs += list.iter().filter(|&&j| j > i && touch(i, j)).count();
                    }
                }
            }
        }
        let walls = (0..p.len())
            .map(|i| {
                self.settings
                    .walls
                    .iter()
                    .filter(|w| w.distance(&p.x[i]) < p.radius[i])
                    .count()
            })
            .sum();
        (pairs, walls)
    }

    /// Bytes of the particle arrays and of the neighbour lists with their histories.
    pub fn memory_bytes(&self) -> (usize, usize) {
        (
            self.p.bytes() + self.kick.bytes(),
            self.nl.bytes() + self.buf.bytes(),
        )
    }

    /// Neighbour-list entries, each pair counted twice (as a full list holds them; the list
    /// itself holds each pair once).
    pub fn neighbour_entries(&self) -> usize {
        self.nl.entries()
    }
}

/// The 27 offsets of a bin and its neighbours.
fn neighbour_bin_offsets() -> impl Iterator<Item = (i64, i64, i64)> {
    (-1..=1).flat_map(|x| (-1..=1).flat_map(move |y| (-1..=1).map(move |z| (x, y, z))))
}

#[cfg(test)]
mod tests {
    use super::super::testing::cluster;
    use crate::particles::{NewParticle, ParticleSolver};
    use crate::Vec3;

    /// The counts right after an insert (no current list: counted from bins) equal the
    /// list's count before it.
    #[test]
    fn contact_counts_hold_after_an_insert() {
        let mut dem = cluster(0.02e-3, 200);
        dem.advance(2e-8, 20).unwrap();
        let (pairs, walls) = dem.contact_counts();
        assert!(pairs > 20, "{pairs} pairs in a jostling cluster");
        let far = NewParticle {
            component: 0,
            id: 1,
            position: Vec3::new(1.0, 1.0, 1.0),
            velocity: Vec3::zeros(),
            radius: 0.165e-3,
        };
        dem.insert(&[far]).unwrap();
        assert_eq!(dem.contact_counts(), (pairs, walls));
    }
}
