//! The cost model of a run on this machine (issue 12, point 4): `fracseal bench run` measures
//! it and saves it ([`CostModel::save`]); `fracseal check` reads it and prints the estimated
//! wall time of a case as a range ([`CostModel::estimate`]).
//!
//! The model: a run's wall time is its coupling steps times
//! `cells x seconds_per_cell_step + particles x DEM sub-steps x seconds_per_particle_step`,
//! the DEM part dominating (the profile: about 90 % in the DEM sub-steps). The particle count
//! is what makes it a range: a run that never seals holds about one fracture volume's worth of
//! particles in transit once the first volume is in, while a run that seals at once holds
//! every particle injected until the fracture and channel are full. The mean count over the
//! run is taken for both, and the estimate is the range between them. The cost per
//! particle-step is the benchmark's, on a dense wall-touching bed (a sealed state); a dilute
//! stream costs less per particle-step, so the low end is an upper bound of the fast case.

use crate::case::Case;
use anyhow::{Context, Result};
use serde::{Deserialize, Serialize};
use std::path::PathBuf;

/// What `bench run` measured on a machine.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CostModel {
    pub host: String,
    pub measured_utc: String,
    /// What it was measured on (the bench's bed or a checkpoint).
    pub state: String,
    /// (threads, seconds per particle-step) of each thread count measured.
    pub seconds_per_particle_step: Vec<(usize, f64)>,
    /// The fluid and the cell fields per cell and coupling step, s.
    pub seconds_per_cell_step: f64,
}

/// A case's estimated wall time on the calibrated machine.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Estimate {
    pub threads: usize,
    /// Mean particles present over the run: never sealing, and sealing at once.
    pub particles_no_seal: f64,
    pub particles_sealed: f64,
    pub low_s: f64,
    pub high_s: f64,
}

/// Where the model lives: `$FRACSEAL_COST_MODEL`, else `$XDG_CACHE_HOME/fracseal/cost.json`,
/// else `~/.cache/fracseal/cost.json`.
pub fn model_path() -> Option<PathBuf> {
    if let Some(p) = std::env::var_os("FRACSEAL_COST_MODEL") {
        return Some(PathBuf::from(p));
    }
    let cache = std::env::var_os("XDG_CACHE_HOME")
        .map(PathBuf::from)
        .or_else(|| std::env::var_os("HOME").map(|h| PathBuf::from(h).join(".cache")))?;
    Some(cache.join("fracseal").join("cost.json"))
}

/// Mean over v in [0, end] of min(v, 1) x per_volume: particles in transit, the fracture
/// filling during the first volume and then passing them through.
fn mean_in_transit(per_volume: f64, end: f64) -> f64 {
    if end <= 1.0 {
        0.5 * end * per_volume
    } else {
        per_volume * (1.0 - 0.5 / end)
    }
}

/// Mean over v in [0, end] of min(v x per_volume, capacity): every particle held until the
/// fracture and the channel are full.
fn mean_held(per_volume: f64, capacity: f64, end: f64) -> f64 {
    let full_at = capacity / per_volume.max(f64::MIN_POSITIVE);
    if end <= full_at {
        0.5 * end * per_volume
    } else {
        capacity * (1.0 - 0.5 * full_at / end)
    }
}

impl CostModel {
    /// The model saved on this machine, if any (a model from another host is ignored: it
    /// would not describe this one).
    pub fn load() -> Result<Option<CostModel>> {
        let Some(path) = model_path() else {
            return Ok(None);
        };
        if !path.is_file() {
            return Ok(None);
        }
        let text = std::fs::read(&path).with_context(|| format!("reading {}", path.display()))?;
        let m: CostModel = serde_json::from_slice(&text).with_context(|| {
            format!(
                "{} is not a cost model (rerun `fracseal bench run` to replace it)",
                path.display()
            )
        })?;
        Ok((m.host == super::results::host_name()).then_some(m))
    }

    /// Save the model for `check` (through a temporary file).
    pub fn save(&self) -> Result<PathBuf> {
        let path = model_path().context("no HOME or XDG_CACHE_HOME for the cost model")?;
        if let Some(dir) = path.parent() {
            std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
        }
        crate::io::write_atomic(&path, serde_json::to_string_pretty(self)?.as_bytes())?;
        Ok(path)
    }

    /// The seconds per particle-step on `threads` threads: that of the largest measured
    /// thread count not above it (the smallest measured where all are above); more threads
    /// than measured are not assumed to help.
    fn per_particle_step(&self, threads: usize) -> Option<(usize, f64)> {
        let mut m = self.seconds_per_particle_step.clone();
        m.sort_by_key(|&(t, _)| t);
        m.iter()
            .rev()
            .find(|&&(t, _)| t <= threads)
            .or(m.first())
            .copied()
    }

    /// The case's wall time on `threads` threads.
    pub fn estimate(&self, case: &Case, threads: usize) -> Option<Estimate> {
        let d = case.derived();
        let (t, s_ps) = self.per_particle_step(threads)?;
        let end = case.time.fracture_volumes;
        let per_volume = d.particles_per_fracture_volume;
        let no_seal = mean_in_transit(per_volume, end).min(d.max_particles_present);
        let sealed = mean_held(per_volume, d.max_particles_present, end);
        let per_step = |n: f64| {
            d.cells * self.seconds_per_cell_step + n * d.dem_steps_per_coupling as f64 * s_ps
        };
        let (a, b) = (
            d.coupling_steps * per_step(no_seal),
            d.coupling_steps * per_step(sealed),
        );
        Some(Estimate {
            threads: t,
            particles_no_seal: no_seal,
            particles_sealed: sealed,
            low_s: a.min(b),
            high_s: a.max(b),
        })
    }
}

/// A duration for people: seconds, minutes or hours.
pub fn human(seconds: f64) -> String {
    if seconds < 120.0 {
        format!("{seconds:.0} s")
    } else if seconds < 7200.0 {
        format!("{:.0} min", seconds / 60.0)
    } else {
        format!("{:.1} h", seconds / 3600.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn particle_means_by_hand() {
        // 1000 per volume over 4 volumes in transit: (1/4) (500 + 3 x 1000) = 875.
        assert!((mean_in_transit(1000.0, 4.0) - 875.0).abs() < 1e-9);
        assert!((mean_in_transit(1000.0, 0.5) - 250.0).abs() < 1e-9);
        // Held, capacity 2000 (full at 2 volumes) over 4 volumes: (1/4) (2000 + 2 x 2000) = 1500.
        assert!((mean_held(1000.0, 2000.0, 4.0) - 1500.0).abs() < 1e-9);
        assert!((mean_held(1000.0, 2000.0, 1.0) - 500.0).abs() < 1e-9);
    }

    #[test]
    fn estimate_is_steps_times_cost() {
        let model = CostModel {
            host: "h".into(),
            measured_utc: "now".into(),
            state: "test".into(),
            seconds_per_particle_step: vec![(1, 2e-7), (2, 1e-7)],
            seconds_per_cell_step: 1e-6,
        };
        let case = Case::from_toml("", "test").unwrap();
        let d = case.derived();
        let e = model.estimate(&case, 2).unwrap();
        assert_eq!(e.threads, 2);
        let expect = |n: f64| {
            d.coupling_steps * (d.cells * 1e-6 + n * d.dem_steps_per_coupling as f64 * 1e-7)
        };
        let (a, b) = (expect(e.particles_no_seal), expect(e.particles_sealed));
        assert!((e.low_s - a.min(b)).abs() <= 1e-9 * a.max(b));
        assert!((e.high_s - a.max(b)).abs() <= 1e-9 * a.max(b));
        assert!(e.particles_sealed > e.particles_no_seal);
        // One thread asked: the one-thread figure; more than measured: the most measured.
        assert_eq!(model.estimate(&case, 1).unwrap().threads, 1);
        assert_eq!(model.estimate(&case, 64).unwrap().threads, 2);
        assert!((model.estimate(&case, 1).unwrap().high_s / e.high_s - 2.0).abs() < 0.01);
    }
}
