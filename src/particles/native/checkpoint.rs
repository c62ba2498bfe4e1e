//! The native DEM's checkpoint: its raw state written to one file and read back, nothing
//! rebuilt, so that a resumed run goes on bit for bit (DESIGN.md section 5).

use super::contact::PairBuffer;
use super::neighbours::NeighbourList;
use super::sleep::SleepCounts;
use super::state::{self, Particles};
use super::NativeDem;
use anyhow::{ensure, Result};
use std::borrow::Cow;
use std::collections::HashSet;
use std::path::Path;

/// The file of a native DEM checkpoint.
const CHECKPOINT_FILE: &str = "native-dem.bin";

/// A native DEM checkpoint: the raw state, nothing rebuilt (a rebuild would re-sort the
/// particles and change the summation order). The particle arrays in their order (with the
/// forces, torques and coupling data carried between advances, the reference positions, the
/// wall histories and the sleep states with their values at sleep), the neighbour list with
/// its shear histories (not its scratch), the pair buffer (the frozen pairs' forces live
/// there), the live ids, the dirty flag, the step count and the sleep counts. Left out: the
/// kick factors (each advance prepares them), the block scratch, the wall-clock phase times.
#[derive(serde::Serialize, serde::Deserialize)]
struct Checkpoint<'a> {
    walls: usize,
    particles: Cow<'a, Particles>,
    neighbours: Cow<'a, NeighbourList>,
    pairs: Cow<'a, PairBuffer>,
    live: Cow<'a, HashSet<u64>>,
    dirty: bool,
    steps: u64,
    sleep_counts: Option<SleepCounts>,
}

impl NativeDem {
    /// The raw state, nothing rebuilt ([`Checkpoint`]).
    pub(super) fn write_checkpoint(&self, dir: &Path) -> Result<()> {
        let state = Checkpoint {
            walls: self.settings.walls.len(),
            particles: Cow::Borrowed(&self.p),
            neighbours: Cow::Borrowed(&self.nl),
            pairs: Cow::Borrowed(&self.buf),
            live: Cow::Borrowed(&self.live),
            dirty: self.dirty,
            steps: self.steps,
            sleep_counts: self.sleep.as_ref().map(|s| s.counts),
        };
        crate::io::write_state(&dir.join(CHECKPOINT_FILE), &state)
    }

    /// Restore what [`NativeDem::write_checkpoint`] wrote.
    pub(super) fn read_checkpoint(&mut self, dir: &Path) -> Result<()> {
        let path = dir.join(CHECKPOINT_FILE);
        let c: Checkpoint = crate::io::read_state(&path)?;
        ensure!(
            c.walls == self.settings.walls.len() && c.particles.n_walls == c.walls,
            "{} holds particles with {} walls; this case has {}",
            path.display(),
            c.walls,
            self.settings.walls.len()
        );
        self.p = c.particles.into_owned();
        if self.sleep.is_none() {
            // A state that slept, resumed with sleeping off (a branch): every particle wakes
            // where it rests.
            self.p.sleep.iter_mut().for_each(|s| *s = state::AWAKE);
        }
        self.nl = c.neighbours.into_owned();
        self.buf = c.pairs.into_owned();
        self.live = c.live.into_owned();
        (self.dirty, self.steps) = (c.dirty, c.steps);
        if let Some(sl) = &mut self.sleep {
            sl.counts = c.sleep_counts.unwrap_or_default();
            sl.recount(&self.p);
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::super::testing::{by_id, material};
    use super::super::{NativeDem, NativeDemSettings, SleepSettings};
    use super::CHECKPOINT_FILE;
    use crate::geometry::Plane;
    use crate::particles::{NewParticle, ParticleSolver};
    use crate::Vec3;

    /// The checkpoint's layout is tied to [`crate::run::checkpoint::FORMAT`]: a field added,
    /// removed or retyped in [`Checkpoint`] or the types it holds changes the bytes of a fixed
    /// state, and this test asks for the format to be bumped with it.
    #[test]
    fn the_checkpoint_layout_is_that_of_its_format() {
        let mut s = NativeDemSettings::new(material());
        s.walls = vec![Plane::new(Vec3::zeros(), Vec3::z(), "bottom")];
        s.sleep = Some(SleepSettings {
            speed: 1.0,
            time: 0.0,
            wake_tolerance: 0.05,
            wake_fluid_tolerance: 0.2,
            near_limit_sleeps: false,
        });
        let mut dem = NativeDem::new(s).unwrap();
        let r = 0.165e-3;
        let ps: Vec<NewParticle> = (0..3)
            .map(|k| NewParticle {
                component: 0,
                id: k,
                position: Vec3::new(k as f64 * 1.9 * r, 0.0, 0.99 * r),
                velocity: Vec3::zeros(),
                radius: r,
            })
            .collect();
        dem.insert(&ps).unwrap();
        dem.advance(1e-9, 3).unwrap();
        dem.advance(1e-9, 3).unwrap();
        assert_eq!(dem.sleep_counts().unwrap().0, 3, "the fixed state sleeps");
        let dir = tempfile::tempdir().unwrap();
        dem.save_checkpoint(dir.path()).unwrap();
        let bytes = std::fs::read(dir.path().join(CHECKPOINT_FILE)).unwrap();
        let layout = (crate::run::checkpoint::FORMAT, bytes.len());
        assert_eq!(
            layout,
            (8, 1637),
            "the native DEM's checkpoint layout changed: bump checkpoint::FORMAT and record its new length here"
        );
        let mut back = NativeDem::new(dem.settings.clone()).unwrap();
        back.load_checkpoint(dir.path()).unwrap();
        assert_eq!(by_id(&back), by_id(&dem));
        let kept = |d: &NativeDem| {
            let (n, c) = d.sleep_counts().unwrap();
            (n, c.particle_steps, c.asleep_steps, c.skipped_rows)
        };
        assert_eq!(kept(&back), kept(&dem));
    }
}
