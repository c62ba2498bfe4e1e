//! The wall-clock time of the native DEM's phases: one `Instant` pair per pass, always on, and
//! the phases named as the measurements list them.

use super::NativeDem;

/// Wall-clock time spent in each phase of the native DEM since it was created (see
/// [`NativeDem::phase_times`]): one `Instant` pair per pass.
///
/// A step normally runs as one fused sweep (contacts, walls and integration particle by
/// particle: `fused_s`); with [`NativeDem::set_split_phases`] it runs as separate passes,
/// timed as `contacts_s`, `walls_s` and `integration_s`, with bitwise the same results.
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PhaseTimes {
    /// Fused steps: contacts, walls and integration in one sweep, s.
    pub fused_s: f64,
    /// Split steps: the particle-particle contacts (each pair once), s.
    pub contacts_s: f64,
    /// Split steps: gathering each particle's contact forces, and its wall contacts, s.
    pub walls_s: f64,
    /// Split steps: the half kicks and the drift, s.
    pub integration_s: f64,
    /// Neighbour-list builds (with the re-sort by cell), s.
    pub neighbours_s: f64,
    /// The rest of `advance`: the first half kick of each advance, and the force pass after an
    /// insert or remove, s.
    pub other_s: f64,
    /// DEM steps and neighbour builds these times cover.
    pub steps: u64,
    pub neighbour_builds: u64,
}

impl PhaseTimes {
    /// The sum of the phases, s.
    pub fn total_s(&self) -> f64 {
        self.fused_s
            + self.contacts_s
            + self.walls_s
            + self.integration_s
            + self.neighbours_s
            + self.other_s
    }
}

impl std::ops::Sub for PhaseTimes {
    type Output = PhaseTimes;
    /// The times between two readings (`later - earlier`).
    fn sub(self, o: PhaseTimes) -> PhaseTimes {
        PhaseTimes {
            fused_s: self.fused_s - o.fused_s,
            contacts_s: self.contacts_s - o.contacts_s,
            walls_s: self.walls_s - o.walls_s,
            integration_s: self.integration_s - o.integration_s,
            neighbours_s: self.neighbours_s - o.neighbours_s,
            other_s: self.other_s - o.other_s,
            steps: self.steps - o.steps,
            neighbour_builds: self.neighbour_builds - o.neighbour_builds,
        }
    }
}

impl PhaseTimes {
    /// The phases by name, in the order the measurements list them.
    pub fn named(&self) -> Vec<(&'static str, f64)> {
        vec![
            (
                "DEM fused sweep (contacts, walls, integration)",
                self.fused_s,
            ),
            ("DEM contacts (split)", self.contacts_s),
            ("DEM contact gather and walls (split)", self.walls_s),
            ("DEM integration (split)", self.integration_s),
            ("DEM neighbour builds", self.neighbours_s),
            (
                "DEM other (first kick, force pass after insert/remove)",
                self.other_s,
            ),
        ]
    }
}

impl NativeDem {
    /// Wall-clock time in each phase since the solver was created (subtract two readings for
    /// an interval). Cheap enough to be always on: a few `Instant`s per step.
    pub fn phase_times(&self) -> PhaseTimes {
        PhaseTimes {
            steps: self.steps,
            neighbour_builds: self.nl.builds,
            ..self.times
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::testing::{cluster, run_on};
    use crate::particles::{NewParticle, ParticleSolver};
    use crate::Vec3;

    #[test]
    fn phase_times_cover_the_steps() {
        let mut dem = cluster(0.02e-3, 200);
        run_on(&mut dem, 1, 100);
        let a = dem.phase_times();
        assert_eq!(a.steps, 100);
        assert!(a.fused_s > 0.0 && a.contacts_s == 0.0);
        dem.set_split_phases(true);
        // An insertion re-evaluates the forces before the next step: booked as other work,
        // once, so that split mode books nothing as fused (it once went negative here).
        let far = dem.state().position.iter().map(|p| p.x).fold(0.0, f64::max) + 1e-3;
        dem.insert(&[NewParticle {
            component: 0,
            id: 1_000_000,
            position: Vec3::new(far, 0.0, 0.0),
            velocity: Vec3::zeros(),
            radius: dem.state().radius[0],
        }])
        .unwrap();
        run_on(&mut dem, 1, 100);
        let b = dem.phase_times() - a;
        assert_eq!(b.steps, 100);
        assert!(b.contacts_s > 0.0 && b.walls_s > 0.0 && b.integration_s > 0.0);
        assert!(b.other_s > 0.0);
        assert_eq!(b.fused_s, 0.0);
    }
}
