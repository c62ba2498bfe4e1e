//! The sealing metrics of a run summarised from its time series alone (DESIGN.md section 5),
//! so that `compare` can recompute them from any results folder: the seal, the bridging
//! time, the filtered pressure and its noise before bridging, the losses.

use super::Row;
use crate::analysis::sealing::{self, SealingCriteria};
use serde::{Deserialize, Serialize};

/// The sealing metrics of a run (DESIGN.md section 5). NaN where a metric does not apply
/// (serialised as null).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SealingMetrics {
    pub sealed: bool,
    /// A pressure test's breakdown pressure, Pa (src/run/pressure_test.rs: the run's end
    /// writes it; never a time series'), read back from summary.json for the sweeps.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub breakdown_pressure_pa: Option<f64>,
    pub bridging_time_s: Option<f64>,
    #[serde(alias = "injected_volumes_at_bridging")]
    pub injected_fracture_volumes_at_bridging: Option<f64>,
    pub seal_depth_m: Option<f64>,
    pub seal_length_m: Option<f64>,
    pub seal_porosity: Option<f64>,
    /// The largest single sample: raw, the step-to-step noise of the void-fraction source
    /// included (the filtered maximum is the headline).
    #[serde(alias = "max_pressure_difference_pa")]
    #[serde(deserialize_with = "nan_if_null")]
    pub max_pressure_difference_raw_pa: f64,
    /// Maximum of the pressure difference averaged over a sliding window of `filter_window_s`.
    #[serde(deserialize_with = "nan_if_null")]
    pub max_pressure_difference_filtered_pa: f64,
    /// The pressure noise before bridging ([`pressure_noise`]): the raw samples' standard
    /// deviation about their sliding mean, and the sliding mean's own standard deviation.
    #[serde(default)]
    pub pressure_noise_before_bridging_pa: Option<f64>,
    #[serde(default)]
    pub pressure_noise_filtered_before_bridging_pa: Option<f64>,
    /// (final - single-phase pressure difference) over the filtered noise before bridging:
    /// how far the pressure half of "sealed" stands above the noise.
    #[serde(default)]
    pub seal_margin_over_noise: Option<f64>,
    #[serde(deserialize_with = "nan_if_null")]
    pub filter_window_s: f64,
    /// Mean over the last `filter_window_s` of the run.
    #[serde(deserialize_with = "nan_if_null")]
    pub final_pressure_difference_pa: f64,
    /// The steady single-phase pressure difference the run started from.
    #[serde(deserialize_with = "nan_if_null")]
    pub single_phase_pressure_difference_pa: f64,
    /// Mean over the last `filter_window_s` of the run.
    #[serde(deserialize_with = "nan_if_null")]
    pub final_outlet_flow_m3_s: f64,
    #[serde(deserialize_with = "nan_if_null")]
    pub cumulative_loss_m3: f64,
    /// Fluid out of the outlet until the bridging time (the whole loss if no bridge forms).
    #[serde(deserialize_with = "nan_if_null")]
    pub loss_before_seal_m3: f64,
    pub bridge_type: String,
    /// Seal losses after the seal formed (`sealing::seal_losses`): how many, and whether the
    /// seal was still lost at the end.
    #[serde(default)]
    pub collapses: usize,
    #[serde(default)]
    pub seal_lost: bool,
    /// When each loss happened, s.
    #[serde(default)]
    pub seal_loss_times_s: Vec<f64>,
    /// Bridging initiation: the first sample with a particle bridge in the fracture (None:
    /// none, or a time series written before the particle-bridge columns), the injected
    /// volume then, and where the deepest bridge of that sample sat.
    #[serde(default)]
    pub first_bridge_time_s: Option<f64>,
    #[serde(default)]
    pub injected_fracture_volumes_at_first_bridge: Option<f64>,
    #[serde(default)]
    pub first_bridge_depth_m: Option<f64>,
}

/// A number that JSON wrote as null where it was not finite (serde_json writes NaN so): read
/// back as NaN, as it was.
fn nan_if_null<'de, D: serde::Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NAN))
}

/// Sealed needs the final pressure difference at least this many filtered-noise standard
/// deviations above the single-phase value, beside `pressure_rise_factor` times it: at
/// 0.1 mPa s the filtered noise before bridging (about 25 kPa on the paper's fracture) is
/// several times the single-phase 6.8 kPa, so the factor alone is met by noise.
pub const SEAL_NOISE_MARGIN: f64 = 3.0;

/// The stretch the noise is measured over starts at this many injected fracture volumes:
/// past the first particles' arrival, before any bridge.
pub const NOISE_FROM_FRACTURE_VOLUMES: f64 = 0.1;

/// The pressure noise before bridging: over the rows from [`NOISE_FROM_FRACTURE_VOLUMES`] up
/// to (not including) row `end` (the first particle bridge or closed cross-section), the
/// standard deviation of the raw pressure difference about its sliding mean (the step-to-step
/// part: the fluid's inertial answer to each step's change of void fraction) and that of the
/// sliding mean itself (what the filter leaves: the noise of a filtered value, slow trends
/// included). `filtered` is the sliding mean of the pressure difference over all rows. None
/// with fewer than 10 rows there.
pub fn pressure_noise(rows: &[Row], filtered: &[f64], end: usize) -> Option<(f64, f64)> {
    let stretch: Vec<usize> = (0..end.min(rows.len()))
        .filter(|&i| rows[i].injected_fracture_volumes >= NOISE_FROM_FRACTURE_VOLUMES)
        .collect();
    if stretch.len() < 10 {
        return None;
    }
    let std = |xs: &mut dyn Iterator<Item = f64>| {
        let v: Vec<f64> = xs.collect();
        let m = v.iter().sum::<f64>() / v.len() as f64;
        (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (v.len() - 1) as f64).sqrt()
    };
    let raw = std(&mut stretch
        .iter()
        .map(|&i| rows[i].pressure_difference_pa - filtered[i]));
    let slow = std(&mut stretch.iter().map(|&i| filtered[i]));
    Some((raw, slow))
}

fn finite(v: f64) -> Option<f64> {
    v.is_finite().then_some(v)
}

/// The filter of the sealing metrics (and of the figures): at each row, the mean of `f` over
/// the rows of the trailing window `window_s` (rows with `t_row - t <= window_s`), O(n) with a
/// running sum.
pub fn sliding_mean(rows: &[Row], window_s: f64, f: impl Fn(&Row) -> f64) -> Vec<f64> {
    let (mut sum, mut start) = (0.0, 0);
    rows.iter()
        .enumerate()
        .map(|(n, r)| {
            sum += f(r);
            while r.time_s - rows[start].time_s > window_s {
                sum -= f(&rows[start]);
                start += 1;
            }
            sum / (n + 1 - start) as f64
        })
        .collect()
}

/// The sliding-mean window of the filtered pressure maximum, of the final values and of the
/// seal-loss detector, s: 50 CFD steps of 1e-5 s, long against the step-to-step noise of the
/// void-fraction source, short against a seal's build-up (milliseconds). Every reader of a
/// run (the run itself, `compare`, `sweep collect`) summarises with this one value.
pub const FILTER_WINDOW_S: f64 = 0.5e-3;

/// Summarise a time series. `filter_window_s` sets the sliding mean for the filtered maximum;
/// `single_phase_dp` is the steady single-phase pressure difference the run started from
/// (the first row's where not known).
pub fn summarize(
    rows: &[Row],
    criteria: &SealingCriteria,
    filter_window_s: f64,
    single_phase_dp: Option<f64>,
) -> SealingMetrics {
    let last = rows.last();
    let first = rows.first();
    let bridging = rows.iter().position(|r| r.closed_slices > 0);
    let first_bridge = rows
        .iter()
        .position(|r| r.particle_bridges.is_some_and(|n| n > 0));
    let single = single_phase_dp
        .or(first.map(|r| r.pressure_difference_pa))
        .unwrap_or(f64::NAN);
    // Final values are means over the last filter window: single rows carry the fluid's
    // inertial answer to each step's change of void fraction.
    let tail_mean = |f: fn(&Row) -> f64| -> f64 {
        let Some(end) = last else { return f64::NAN };
        let tail: Vec<f64> = rows
            .iter()
            .rev()
            .take_while(|r| end.time_s - r.time_s <= filter_window_s)
            .map(f)
            .collect();
        tail.iter().sum::<f64>() / tail.len() as f64
    };
    let final_dp = tail_mean(|r| r.pressure_difference_pa);
    let noise_end = [first_bridge, bridging]
        .into_iter()
        .flatten()
        .min()
        .unwrap_or(rows.len());
    let filtered = sliding_mean(rows, filter_window_s, |r| r.pressure_difference_pa);
    let noise = pressure_noise(rows, &filtered, noise_end);
    let margin = noise.map(|(_, slow)| (final_dp - single) / slow);
    let sealed = last.is_some_and(|r| r.closed_slices > 0)
        && single.is_finite()
        && final_dp >= criteria.pressure_rise_factor * single.abs()
        && margin.is_none_or(|m| m >= SEAL_NOISE_MARGIN);
    let max_filtered = filtered.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    // Seal losses on the hydraulic resistance, dp over the inflow (sealing::hydraulic_resistance).
    let single_inflow = first.map_or(f64::NAN, |r| r.inlet_flow_m3_s);
    let resistance = |r: &Row| {
        sealing::hydraulic_resistance(r.pressure_difference_pa, r.inlet_flow_m3_s, single_inflow)
    };
    let (loss_times, seal_lost) = sealing::seal_losses(
        &rows.iter().map(|r| r.time_s).collect::<Vec<_>>(),
        &rows.iter().map(|r| r.closed_slices).collect::<Vec<_>>(),
        &sliding_mean(rows, filter_window_s, resistance),
        filter_window_s,
        criteria.pressure_rise_factor
            * sealing::hydraulic_resistance(single.abs(), single_inflow, single_inflow),
    );
    let at_end = |f: fn(&Row) -> f64| last.and_then(|r| finite(f(r)));
    SealingMetrics {
        sealed,
        breakdown_pressure_pa: None,
        bridging_time_s: bridging.map(|i| rows[i].time_s),
        injected_fracture_volumes_at_bridging: bridging.map(|i| rows[i].injected_fracture_volumes),
        seal_depth_m: at_end(|r| r.seal_depth_m),
        seal_length_m: last.and_then(|r| finite(r.seal_depth_m - r.seal_start_m)),
        seal_porosity: at_end(|r| r.seal_porosity),
        max_pressure_difference_raw_pa: rows
            .iter()
            .map(|r| r.pressure_difference_pa)
            .fold(f64::NEG_INFINITY, f64::max),
        max_pressure_difference_filtered_pa: max_filtered,
        pressure_noise_before_bridging_pa: noise.map(|n| n.0),
        pressure_noise_filtered_before_bridging_pa: noise.map(|n| n.1),
        seal_margin_over_noise: margin.and_then(finite),
        filter_window_s,
        final_pressure_difference_pa: final_dp,
        single_phase_pressure_difference_pa: single,
        final_outlet_flow_m3_s: tail_mean(|r| r.outlet_flow_m3_s),
        cumulative_loss_m3: last.map(|r| r.cumulative_loss_m3).unwrap_or(0.0),
        loss_before_seal_m3: bridging
            .or(rows.len().checked_sub(1))
            .map(|i| rows[i].cumulative_loss_m3)
            .unwrap_or(0.0),
        bridge_type: bridging
            .map(|i| rows[i].bridge.clone())
            .unwrap_or_else(|| "none".into()),
        collapses: loss_times.len(),
        seal_lost,
        seal_loss_times_s: loss_times,
        first_bridge_time_s: first_bridge.map(|i| rows[i].time_s),
        injected_fracture_volumes_at_first_bridge: first_bridge
            .map(|i| rows[i].injected_fracture_volumes),
        first_bridge_depth_m: first_bridge.and_then(|i| rows[i].deepest_bridge_m),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::timeseries::tests::row;

    #[test]
    fn a_seal_that_reaches_the_inlet_is_not_lost_when_the_inflow_falls() {
        // A seal from row 10 whose pressure difference rises to 1 MPa; from row 60 the zone
        // shrinks by a slice and the pressure difference halves and more. With the inflow
        // halving too (the seal packs the inlet, eps U A falls), the resistance holds: no
        // loss. With the inflow unchanged, the resistance falls: a loss.
        let series = |inflow_falls: bool| -> Vec<Row> {
            (0..100)
                .map(|i| {
                    let late = i >= 60;
                    let mut r = row(
                        i as f64 * 1e-4,
                        if i < 10 {
                            1e4
                        } else if late {
                            4e5
                        } else {
                            1e6
                        },
                        if i < 10 {
                            0
                        } else if late {
                            4
                        } else {
                            5
                        },
                    );
                    if late && inflow_falls {
                        r.inlet_flow_m3_s *= 0.4;
                    }
                    r
                })
                .collect()
        };
        let m = summarize(&series(true), &SealingCriteria::default(), 1e-3, None);
        assert_eq!((m.collapses, m.seal_lost), (0, false));
        let m = summarize(&series(false), &SealingCriteria::default(), 1e-3, None);
        assert_eq!(m.collapses, 1);
        assert!(m.seal_lost);
    }

    #[test]
    fn bridging_initiation_is_the_first_particle_bridge() {
        // Bridges from row 25 (one at 45 mm), the first closed cross-section at row 40.
        let rows: Vec<Row> = (0..100)
            .map(|i| {
                let mut r = row(i as f64 * 1e-4, 100.0, (i >= 40) as usize);
                if (25..40).contains(&i) {
                    r.particle_bridges = Some(1);
                    r.deepest_bridge_m = Some(0.045);
                }
                r
            })
            .collect();
        let m = summarize(&rows, &SealingCriteria::default(), 1e-3, None);
        assert_eq!(m.first_bridge_time_s, Some(25e-4));
        assert_eq!(m.injected_fracture_volumes_at_first_bridge, Some(25e-3));
        assert_eq!(m.first_bridge_depth_m, Some(0.045));
        assert_eq!(m.bridging_time_s, Some(40e-4));
    }

    #[test]
    fn sliding_mean_over_the_trailing_window() {
        let rows: Vec<Row> = (0..5).map(|i| row(i as f64, i as f64, 0)).collect();
        // Window 1 s: the row itself and the one before.
        assert_eq!(
            sliding_mean(&rows, 1.0, |r| r.pressure_difference_pa),
            vec![0.0, 0.5, 1.5, 2.5, 3.5]
        );
    }

    #[test]
    fn no_rise_no_seal() {
        let rows: Vec<Row> = (0..10).map(|i| row(i as f64 * 1e-4, 100.0, 1)).collect();
        assert!(!summarize(&rows, &SealingCriteria::default(), 1e-3, None).sealed);
    }

    /// Rows every 1e-5 s (injected volume 10 t): 10 kPa plus `noise(n)` until 30 ms, then a
    /// closed cross-section at 25 kPa (2.5 times the single-phase 10 kPa).
    fn noisy_run(noise: impl Fn(usize) -> f64) -> SealingMetrics {
        let rows: Vec<Row> = (1..=4000)
            .map(|n| {
                let t = n as f64 * 1e-5;
                let closed = usize::from(t > 0.03);
                let dp = if closed > 0 { 2.5e4 } else { 1e4 + noise(n) };
                row(t, dp, closed)
            })
            .collect();
        summarize(
            &rows,
            &SealingCriteria::default(),
            FILTER_WINDOW_S,
            Some(1e4),
        )
    }

    #[test]
    fn the_noise_before_bridging_is_measured_and_sets_the_seal_margin() {
        // Step-to-step noise +-3 kPa: the raw part is 3 kPa, the 50-row sliding mean keeps
        // at most 3 kPa / 50 of it, and the seal stands far above it.
        let m = noisy_run(|n| if n % 2 == 0 { 3e3 } else { -3e3 });
        let (raw, slow) = (
            m.pressure_noise_before_bridging_pa.unwrap(),
            m.pressure_noise_filtered_before_bridging_pa.unwrap(),
        );
        assert!((raw / 3e3 - 1.0).abs() < 0.02, "{raw}");
        assert!(slow < 3e3 / 50.0 + 1.0, "{slow}");
        assert!(
            m.sealed && m.seal_margin_over_noise.unwrap() > 100.0,
            "{m:?}"
        );
        // A slow swing the filter passes (4 ms period, 10 kPa): its filtered standard deviation
        // is about 10 kPa / sqrt 2 times the window's attenuation sin(pi/8)/(pi/8) = 0.974,
        // and 15 kPa of rise is about 2.2 of those: the factor 2 is met, the margin is not.
        let swing = |n: usize| 1e4 * (2.0 * std::f64::consts::PI * n as f64 * 1e-5 / 4e-3).sin();
        let m = noisy_run(swing);
        let slow = m.pressure_noise_filtered_before_bridging_pa.unwrap();
        assert!(
            (slow / (1e4 / 2f64.sqrt() * 0.974) - 1.0).abs() < 0.05,
            "{slow}"
        );
        assert!(!m.sealed, "{m:?}");
        assert!((m.seal_margin_over_noise.unwrap() - 1.5e4 / slow).abs() < 1e-9);
        // Without the swing, the same end is sealed.
        assert!(noisy_run(|_| 0.0).sealed);
    }
}
