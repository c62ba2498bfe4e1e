//! The cost model of a run on this machine: `fracseal bench run` measures
//! it and saves it ([`CostModel::save`]); `fracseal check` reads it, or where none is saved
//! measures a few seconds on the case's own wedge (`run::bench::quick_cost_model`), and
//! prints the estimated wall time of a case as a range ([`CostModel::estimate`]).
//!
//! The model: a run's wall time is its coupling steps times
//! `cells x seconds_per_cell_step + particles x DEM sub-steps x seconds_per_particle_step`,
//! the DEM part dominating (the profile: about 90 % in the DEM sub-steps). The particle count
//! is what makes it a range:
//! - a run that never seals holds about one fracture volume's worth of particles in transit
//!   once the first volume is in, for the case's nominal coupling steps (the clear inflow);
//! - a run that seals at once holds every particle injected until its seal is full: the
//!   fracture upstream of where the aperture is 2 d (where the dual bridges form, studies/README.md, "The
//!   quick cases against the paper's fracture") and the inlet channel, at the seal's packing
//!   `1 - SEAL_POROSITY`. From then on the seal reaches the inlet, and the inflow eps U A
//!   through it is `SEAL_POROSITY` times the clear one, so each further fracture volume takes
//!   1 / SEAL_POROSITY times the coupling steps (the paper's fracture at 1e-7 s: 12,543
//!   coupling steps a volume against 6,700 before, 29,900 particles held; this bound gives
//!   30,200 and 2.73e9 particle-coupling-steps to 10 volumes against the run's 2.77e9).
//!
//! The mean count over the run is taken for both, and the estimate is the range between them,
//! widened by two factors measured on runs ([`STREAM_OVER_BED`], [`RUN_OVER_BED`]): the cost
//! per particle-step is the benchmark's, on a dense wall-touching bed (a sealed state); a
//! dilute stream costs less, a run with its sealing analysis, insertion and a moving bed more.
//! `scripts/bench-estimate.sh` checks the CI, quick and paper cases against the range.

use crate::case::Case;
use crate::particles::native::PARALLEL_MIN;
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
    /// With resting particles asleep (`bench run --sleep-compare`; absent in models measured
    /// before it): what a coupling step of the state costs asleep against awake.
    #[serde(default)]
    pub sleeping: Option<SleepingCost>,
}

/// A coupling step's cost with sleeping against without, on the state `bench run
/// --sleep-compare` timed (a sealed one: the share asleep is that state's).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SleepingCost {
    pub ratio: f64,
    pub asleep_share: f64,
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

/// The low end's factor: a dilute stream costs less per particle-step than the packed bed
/// the model is measured on (the paper's fracture to 0.9 volumes, 1 thread: 0.69 of the bed's
/// cost against a bed measured on a quiet machine, 0.51 against one measured beside a build;
/// a few seconds of measurement on a shared machine move by that much; BENCHMARKS.md
/// "Estimates").
pub const STREAM_OVER_BED: f64 = 0.4;

/// The high end's factor: a run costs more than the bound's steps times the bed's cost (the
/// quick case to 6 volumes, 1 thread: 233 s against the bound's 97 s, 2.4x; its particle
/// count was the bound's, every particle injected held, but each particle-step cost 1.9x the
/// bed's, the sealing analysis, insertion and a moving bed's neighbour rebuilds with it, and
/// the inflow fell as the inlet packed, 1.32x the nominal coupling steps; BENCHMARKS.md
/// "Estimates").
pub const RUN_OVER_BED: f64 = 2.5;

/// The porosity of a seal, for the sealed bound: fracseal's seals on the paper's fracture and
/// on the quick wedges measure 0.49-0.51 (the paper: 0.461-0.489).
pub const SEAL_POROSITY: f64 = 0.5;

/// The particles a seal holds when it is full: the fracture upstream of where the aperture is
/// `k` d and the inlet channel, at the seal's packing. With k = 2 (where the dual bridges
/// form, [`seal_capacity`]) the paper's fracture held this once full (29,900); on a steep
/// wedge the particles pack on past that, to where the aperture is one diameter (the quick
/// wedge: immobile to its 0.34 mm outlet), so the estimate's high end takes k = 1
/// ([`packed_capacity`]).
fn capacity_to(case: &Case, k: f64) -> f64 {
    let f = &case.fracture;
    let kd = k * case.particles.median_diameter();
    let x = crate::geometry::x_where_aperture_is(f, kd);
    let upstream = x * f.height * 0.5 * (f.inlet_width + f.aperture(x));
    let channel = f.inlet_channel_length * f.inlet_area();
    (1.0 - SEAL_POROSITY) * (upstream + channel) / case.particles.volume()
}

/// The particles a full seal holds up to where the aperture is 2 d (module docs).
pub fn seal_capacity(case: &Case) -> f64 {
    capacity_to(case, 2.0)
}

/// The most particles a seal can hold: packed up to where the aperture is one diameter.
pub fn packed_capacity(case: &Case) -> f64 {
    capacity_to(case, 1.0)
}

/// A run that seals at once, over `end` fracture volumes: (mean particles present, coupling
/// steps). Every particle injected is held until the seal holds `capacity` (at `full_at`
/// volumes); after that the count stays and each volume takes `1 / SEAL_POROSITY` times the
/// clear `steps_per_volume`.
fn held(per_volume: f64, capacity: f64, end: f64, steps_per_volume: f64) -> (f64, f64) {
    let (filling, full) = held_phases(per_volume, capacity, end, steps_per_volume);
    let mean = (0.5 * capacity.min(end * per_volume) * filling + capacity * full)
        / (filling + full).max(f64::MIN_POSITIVE);
    (mean, filling + full)
}

/// [`held`]'s coupling steps while the seal fills and once it is full.
fn held_phases(per_volume: f64, capacity: f64, end: f64, steps_per_volume: f64) -> (f64, f64) {
    let full_at = capacity / per_volume.max(f64::MIN_POSITIVE);
    if end <= full_at {
        return (end * steps_per_volume, 0.0);
    }
    (
        full_at * steps_per_volume,
        (end - full_at) * steps_per_volume / SEAL_POROSITY,
    )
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
        // The native DEM runs serially below PARALLEL_MIN particles, whatever the pool.
        let (_, s_serial) = self.per_particle_step(1)?;
        let end = case.time.fracture_volumes;
        let per_volume = d.particles_per_fracture_volume;
        let no_seal = mean_in_transit(per_volume, end).min(d.max_particles_present);
        let capacity = packed_capacity(case).min(d.max_particles_present);
        let (sealed, sealed_steps) = held(
            per_volume,
            capacity,
            end,
            d.coupling_steps_per_fracture_volume,
        );
        let per_step = |n: f64| {
            let s = if n < PARALLEL_MIN as f64 {
                s_serial
            } else {
                s_ps
            };
            d.cells * self.seconds_per_cell_step + n * d.dem_steps_per_coupling as f64 * s
        };
        let a = d.coupling_steps * per_step(no_seal);
        let b = match self.sleeping.as_ref().filter(|_| case.particles.sleep) {
            None => sealed_steps * per_step(sealed),
            // Sleeping: the full seal's steps at the measured ratio (a seal at rest; the
            // filling one moves).
            Some(sc) => {
                let (filling, full) = held_phases(
                    per_volume,
                    capacity,
                    end,
                    d.coupling_steps_per_fracture_volume,
                );
                let fill_mean = 0.5 * capacity.min(end * per_volume);
                filling * per_step(fill_mean) + full * per_step(capacity) * sc.ratio
            }
        };
        Some(Estimate {
            threads: t,
            particles_no_seal: no_seal,
            particles_sealed: sealed,
            low_s: STREAM_OVER_BED * a.min(b),
            high_s: RUN_OVER_BED * a.max(b),
        })
    }
}

/// How much longer than the native pair a job of an external pair (OpenFOAM or LIGGGHTS)
/// is given: LIGGGHTS's loop is about half the native DEM's speed per thread, and the
/// exchange adds to it (BENCHMARKS.md).
pub const EXTERNAL_OVER_NATIVE: f64 = 3.0;

/// A SLURM time limit (H:MM:00) for a job whose native estimate's high end is `high_s`
/// ([`EXTERNAL_OVER_NATIVE`] times it for an `external` pair): twice it plus 10 minutes,
/// rounded up to 10 minutes, at least `min_s` (the margin covers a busy node and the model's
/// spread; BENCHMARKS.md "Estimates").
pub fn job_time_limit(high_s: f64, external: bool, min_s: u64) -> String {
    let high_s = if external {
        EXTERNAL_OVER_NATIVE * high_s
    } else {
        high_s
    };
    let s = 2.0 * high_s.max(0.0) + 600.0;
    let s = ((s / 600.0).ceil() * 600.0).max(min_s as f64) as u64;
    format!("{}:{:02}:00", s / 3600, (s % 3600) / 60)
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
    fn job_time_limits_round_up_with_margin() {
        assert_eq!(job_time_limit(0.0, false, 300), "0:10:00");
        assert_eq!(job_time_limit(240.0, false, 300), "0:20:00");
        assert_eq!(job_time_limit(3.0 * 3600.0, false, 300), "6:10:00");
        assert_eq!(job_time_limit(3600.0, true, 300), "6:10:00");
        assert_eq!(job_time_limit(10.0, false, 1800), "0:30:00");
    }

    #[test]
    fn particle_means_by_hand() {
        // 1000 per volume over 4 volumes in transit: (1/4) (500 + 3 x 1000) = 875.
        assert!((mean_in_transit(1000.0, 4.0) - 875.0).abs() < 1e-9);
        assert!((mean_in_transit(1000.0, 0.5) - 250.0).abs() < 1e-9);
        // Held, capacity 2000 (full at 2 volumes) over 4 volumes of 100 steps: 200 steps
        // filling (mean 1000), then 2 volumes at twice the steps (porosity 0.5): 400 steps
        // at 2000. Mean (200 x 1000 + 400 x 2000) / 600.
        let (mean, steps) = held(1000.0, 2000.0, 4.0, 100.0);
        assert!((steps - 600.0).abs() < 1e-9);
        assert!((mean - 1.0e6 / 600.0).abs() < 1e-9);
        // Not full by the end: the mean of a linear rise, at the clear steps.
        let (mean, steps) = held(1000.0, 2000.0, 1.0, 100.0);
        assert!((mean - 500.0).abs() < 1e-9 && (steps - 100.0).abs() < 1e-9);
    }

    #[test]
    fn seal_capacity_of_the_paper_fracture_by_hand() {
        // The baseline: 2 d = 0.66 mm at x = 100 mm x (1.0 - 0.66) / (1.0 - 0.34) = 51.5 mm;
        // upstream 51.5 mm x 25.4 mm x (1.0 + 0.66) / 2 mm, plus the channel; half of it
        // particles of 0.33 mm. The taper-100 runs held 29,900 once full.
        let case = Case::from_toml("", "test").unwrap();
        let f = &case.fracture;
        let d = case.particles.diameter;
        let x2d = crate::geometry::x_where_aperture_is(f, 2.0 * d);
        let v = x2d * f.height * 0.5 * (f.inlet_width + 2.0 * d)
            + f.inlet_channel_length * f.inlet_width * f.height;
        let by_hand = 0.5 * v / (std::f64::consts::PI / 6.0 * d * d * d);
        assert!((seal_capacity(&case) - by_hand).abs() < 1e-6 * by_hand);
        assert!((29_000.0..31_500.0).contains(&seal_capacity(&case)));
        // An inlet narrower than 2 d: only the channel; a wedge wider than 2 d throughout:
        // all of it.
        let narrow = Case::from_toml("[fracture]\ninlet_width = 0.6e-3\n", "test").unwrap();
        let channel = narrow.fracture.inlet_channel_length * narrow.fracture.inlet_area();
        let by_hand = 0.5 * channel / narrow.particles.volume();
        assert!((seal_capacity(&narrow) - by_hand).abs() < 1e-6 * by_hand);
        let wide = Case::from_toml("[fracture]\noutlet_width = 0.7e-3\n", "test").unwrap();
        let all = wide.fracture.volume()
            + wide.fracture.inlet_channel_length * wide.fracture.inlet_area();
        let by_hand = 0.5 * all / wide.particles.volume();
        assert!((seal_capacity(&wide) - by_hand).abs() < 1e-6 * by_hand);
    }

    #[test]
    fn estimate_is_steps_times_cost() {
        let model = CostModel {
            host: "h".into(),
            measured_utc: "now".into(),
            state: "test".into(),
            seconds_per_particle_step: vec![(1, 2e-7), (2, 1e-7)],
            seconds_per_cell_step: 1e-6,
            sleeping: None,
        };
        let case = Case::from_toml("", "test").unwrap();
        let d = case.derived();
        let e = model.estimate(&case, 2).unwrap();
        assert_eq!(e.threads, 2);
        let expect = |n: f64| {
            d.coupling_steps * (d.cells * 1e-6 + n * d.dem_steps_per_coupling as f64 * 1e-7)
        };
        let (_, sealed_steps) = held(
            d.particles_per_fracture_volume,
            packed_capacity(&case),
            case.time.fracture_volumes,
            d.coupling_steps_per_fracture_volume,
        );
        assert!(sealed_steps > d.coupling_steps);
        let a = expect(e.particles_no_seal);
        let b = sealed_steps / d.coupling_steps * expect(e.particles_sealed);
        assert!((e.low_s - STREAM_OVER_BED * a.min(b)).abs() <= 1e-9 * a.max(b));
        assert!((e.high_s - RUN_OVER_BED * a.max(b)).abs() <= 1e-9 * a.max(b));
        assert!(e.particles_sealed > e.particles_no_seal);
        // Sleeping: the full seal's steps at the measured ratio, the rest as without; a case
        // without sleeping ignores it.
        let asleep = CostModel {
            sleeping: Some(SleepingCost {
                ratio: 0.1,
                asleep_share: 0.95,
            }),
            ..model.clone()
        };
        assert_eq!(asleep.estimate(&case, 2), Some(e));
        let sleeping = Case::from_toml("[particles]\nsleep = true\n", "test").unwrap();
        let s = asleep.estimate(&sleeping, 2).unwrap();
        let (filling, full) = held_phases(
            d.particles_per_fracture_volume,
            packed_capacity(&case),
            case.time.fracture_volumes,
            d.coupling_steps_per_fracture_volume,
        );
        assert!(full > 0.0 && filling > 0.0);
        let per_step = |n: f64| d.cells * 1e-6 + n * d.dem_steps_per_coupling as f64 * 1e-7;
        let cap = packed_capacity(&case);
        let by_hand = filling * per_step(0.5 * cap) + full * per_step(cap) * 0.1;
        let near = |x: f64| {
            (x - STREAM_OVER_BED * by_hand).abs() <= 1e-9 * by_hand
                || (x - RUN_OVER_BED * by_hand).abs() <= 1e-9 * by_hand
        };
        assert!(near(s.low_s) || near(s.high_s), "{s:?} vs {by_hand}");
        assert!(by_hand < 0.5 * b);
        // One thread asked: the one-thread figure; more than measured: the most measured.
        assert_eq!(model.estimate(&case, 1).unwrap().threads, 1);
        assert_eq!(model.estimate(&case, 64).unwrap().threads, 2);
        assert!((model.estimate(&case, 1).unwrap().high_s / e.high_s - 2.0).abs() < 0.01);
        // A wedge that never holds PARALLEL_MIN particles runs serially: two threads cost
        // what one does.
        let small = "[fracture]\nlength = 0.01\nheight = 0.01\ninlet_channel_length = 2e-3\n";
        let small = Case::from_toml(small, "test").unwrap();
        let (one, two) = (
            model.estimate(&small, 1).unwrap(),
            model.estimate(&small, 2).unwrap(),
        );
        assert!(two.particles_sealed < PARALLEL_MIN as f64);
        assert_eq!((one.low_s, one.high_s), (two.low_s, two.high_s));
    }
}
