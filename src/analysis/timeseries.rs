//! The time series of a run (one row per sample) and the sealing metrics summarised from it.
//! The summary depends on the rows alone, so `compare` can recompute it from any results folder.

use super::sealing::{BridgeType, SealState, SealingCriteria};
use serde::{Deserialize, Serialize};
use std::io::{BufRead, Write};

/// One sample of a run: one line of timeseries.csv, whose header is the field names. Pressures
/// in Pa, flows in m3/s, lengths in m. Reals are written in Rust's `{:e}` form (the shortest
/// that reads back to the same double).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Row {
    #[serde(serialize_with = "sci")]
    pub time_s: f64,
    /// Slurry (fluid + particles) injected, in fracture volumes.
    #[serde(serialize_with = "sci", alias = "injected_volumes")]
    pub injected_fracture_volumes: f64,
    /// Inlet minus outlet pressure (area-weighted patch means of p_rgh), Pa.
    #[serde(serialize_with = "sci")]
    pub pressure_difference_pa: f64,
    #[serde(serialize_with = "sci")]
    pub inlet_flow_m3_s: f64,
    #[serde(serialize_with = "sci")]
    pub outlet_flow_m3_s: f64,
    /// Fluid out of the outlet since the start, m3.
    #[serde(serialize_with = "sci")]
    pub cumulative_loss_m3: f64,
    /// Particles with centres inside the fracture (0 <= x <= L).
    pub particles_in_fracture: usize,
    /// Immobile particles with centres inside the fracture (0 <= x <= L), like
    /// `particles_in_fracture`.
    #[serde(alias = "immobile")]
    pub immobile_in_fracture: usize,
    /// Closed slices, in the inlet channel and the fracture.
    pub closed_slices: usize,
    /// Sealing zone ends from the inlet (negative in the inlet channel; NaN: no zone):
    /// upstream end, and the downstream end (the depth).
    #[serde(serialize_with = "sci")]
    pub seal_start_m: f64,
    #[serde(serialize_with = "sci", alias = "seal_depth_m")]
    pub seal_depth_m: f64,
    #[serde(serialize_with = "sci")]
    pub seal_porosity: f64,
    pub bridge: String,
    /// Particle bridges (single plus dual) in the fracture, and the deepest one's x, m from
    /// the inlet (NaN: none). Both absent from files written before them (December 2026): None there.
    #[serde(default)]
    pub particle_bridges: Option<usize>,
    #[serde(default, serialize_with = "sci_opt", deserialize_with = "opt_real")]
    pub deepest_bridge_m: Option<f64>,
    /// Particles asleep (the native DEM with sleeping on; empty otherwise, and absent from
    /// files written before it: None there).
    #[serde(default)]
    pub particles_asleep: Option<usize>,
}

/// The particle-bridge columns, added last; a file written before them reads with None.
const BRIDGE_COLUMNS: [&str; 3] = ["particle_bridges", "deepest_bridge_m", ASLEEP_COLUMN];

/// The sleeping column, added after the bridge columns; a file written before it reads with
/// None.
const ASLEEP_COLUMN: &str = "particles_asleep";

/// A real in `{:e}` form (1e-3, NaN), as the time series has always been written.
fn sci<S: serde::Serializer>(v: &f64, s: S) -> Result<S::Ok, S::Error> {
    s.collect_str(&format_args!("{v:e}"))
}

/// An optional real: `{:e}`, NaN for None (as the seal columns write a missing zone).
fn sci_opt<S: serde::Serializer>(v: &Option<f64>, s: S) -> Result<S::Ok, S::Error> {
    sci(&v.unwrap_or(f64::NAN), s)
}

/// Reads what [`sci_opt`] writes: NaN (or an empty field) is None.
fn opt_real<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Option<f64>, D::Error> {
    Ok(Option::<f64>::deserialize(d)?.filter(|v| !v.is_nan()))
}

impl Row {
    /// Fill the seal columns from a monitor sample.
    pub fn set_seal(&mut self, s: &SealState) {
        self.immobile_in_fracture = s.immobile_in_fracture;
        self.closed_slices = s.closed_slices;
        let (a, b) = s.zone.unwrap_or((f64::NAN, f64::NAN));
        self.seal_start_m = a;
        self.seal_depth_m = b;
        self.seal_porosity = s.porosity;
        self.bridge = s.bridge.unwrap_or(BridgeType::None).as_str().into();
        self.particle_bridges = Some(s.particle_bridges);
        self.deepest_bridge_m = s.deepest_bridge;
    }
}

/// Writes rows as CSV (the `csv` crate, serde field names as the header). Each row reaches
/// the writer whole, in one write: a reader of a live or killed run never sees half a row
/// from this writer (give it an unbuffered `File`).
pub struct CsvWriter<W: Write> {
    out: W,
}

impl<W: Write> CsvWriter<W> {
    /// Start a series: the header line.
    pub fn new(mut out: W) -> anyhow::Result<Self> {
        let mut w = csv::Writer::from_writer(Vec::new());
        w.write_record(header())?;
        out.write_all(&w.into_inner().map_err(|e| e.into_error())?)?;
        Ok(CsvWriter { out })
    }

    /// Continue a series already on disk (no header).
    pub fn append(out: W) -> Self {
        CsvWriter { out }
    }

    pub fn write(&mut self, r: &Row) -> anyhow::Result<()> {
        let mut w = csv::WriterBuilder::new()
            .has_headers(false)
            .from_writer(Vec::new());
        w.serialize(r)?;
        self.out
            .write_all(&w.into_inner().map_err(|e| e.into_error())?)?;
        Ok(())
    }

    pub fn flush(&mut self) -> std::io::Result<()> {
        self.out.flush()
    }
}

/// The header of timeseries.csv: the field names of [`Row`], as serde gives them (the csv
/// crate writes them before the first record; an empty row is serialised to get them).
pub fn header() -> Vec<String> {
    let blank = Row::default();
    let mut w = csv::Writer::from_writer(Vec::new());
    w.serialize(&blank).expect("a row serialises");
    let bytes = w.into_inner().expect("writing to memory");
    let mut r = csv::Reader::from_reader(bytes.as_slice());
    r.headers()
        .expect("the header just written")
        .iter()
        .map(str::to_string)
        .collect()
}

/// Read a time series written by [`CsvWriter`]. A last line without its newline is a row
/// still being written (a run in progress, or one killed mid-write) and is left out; any other
/// malformed line (bytes that are not UTF-8 text, a field that does not parse, a time that is
/// not finite or goes back) is an error naming its line.
pub fn read_csv(mut input: impl BufRead) -> anyhow::Result<Vec<Row>> {
    let mut bytes = Vec::new();
    input
        .read_to_end(&mut bytes)
        .map_err(|e| anyhow::anyhow!("time series: cannot read it: {e}"))?;
    // The torn last line goes first: it may end inside a character.
    let complete = match bytes.iter().rposition(|&c| c == b'\n') {
        Some(end) => &bytes[..=end],
        None => &[],
    };
    let complete = std::str::from_utf8(complete).map_err(|e| {
        let line = 1 + complete[..e.valid_up_to()]
            .iter()
            .filter(|&&c| c == b'\n')
            .count();
        anyhow::anyhow!("time series, line {line}: not UTF-8 text (a corrupt file)")
    })?;
    let mut reader = csv::Reader::from_reader(complete.as_bytes());
    let found: Vec<String> = reader
        .headers()
        .map_err(|e| anyhow::anyhow!("time series, header line: {e}"))?
        .iter()
        .map(str::to_string)
        .collect();
    anyhow::ensure!(
        !found.is_empty(),
        "time series: empty (not even its header line is complete)"
    );
    // Today's header; the one before the particle-bridge columns; or that one under its names
    // before the renames of the outputs.
    let before_bridges = header()
        .into_iter()
        .filter(|h| !BRIDGE_COLUMNS.contains(&h.as_str()))
        .collect::<Vec<_>>();
    let legacy = before_bridges
        .iter()
        .map(|h| match h.as_str() {
            "injected_fracture_volumes" => "injected_volumes".to_string(),
            "immobile_in_fracture" => "immobile".to_string(),
            "seal_depth_m" => "seal_depth_m".to_string(),
            h => h.to_string(),
        })
        .collect::<Vec<_>>();
    let before_asleep = header()
        .into_iter()
        .filter(|h| h != ASLEEP_COLUMN)
        .collect::<Vec<_>>();
    anyhow::ensure!(
        found == header() || found == before_asleep || found == before_bridges || found == legacy,
        "time series, line 1: unexpected header `{}`; fracseal writes `{}` (a file of another program, or a corrupt one)",
        found.join(","),
        header().join(",")
    );
    let mut rows: Vec<Row> = Vec::new();
    for r in reader.deserialize() {
        let row: Row = r.map_err(|e| match e.position() {
            Some(p) => anyhow::anyhow!("time series, line {}: {e}", p.line()),
            None => anyhow::anyhow!("time series: {e}"),
        })?;
        // Rows are samples in time order: anything else is a corrupt line, and the
        // comparisons (interpolation in time, trailing windows) would be garbage.
        let before = rows.last().map_or(f64::NEG_INFINITY, |r| r.time_s);
        anyhow::ensure!(
            row.time_s.is_finite() && row.time_s >= before,
            "time series, line {}: time_s {} {} (a corrupt file: samples are in time order)",
            rows.len() + 2,
            row.time_s,
            if row.time_s.is_finite() {
                format!("comes after {before}")
            } else {
                "is not a finite time".to_string()
            }
        );
        rows.push(row);
    }
    Ok(rows)
}

/// The sealing metrics of a run (DESIGN.md section 5). NaN where a metric does not apply
/// (serialised as null).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SealingMetrics {
    pub sealed: bool,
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
        super::sealing::hydraulic_resistance(
            r.pressure_difference_pa,
            r.inlet_flow_m3_s,
            single_inflow,
        )
    };
    let (loss_times, seal_lost) = super::sealing::seal_losses(
        &rows.iter().map(|r| r.time_s).collect::<Vec<_>>(),
        &rows.iter().map(|r| r.closed_slices).collect::<Vec<_>>(),
        &sliding_mean(rows, filter_window_s, resistance),
        filter_window_s,
        criteria.pressure_rise_factor
            * super::sealing::hydraulic_resistance(single.abs(), single_inflow, single_inflow),
    );
    let at_end = |f: fn(&Row) -> f64| last.and_then(|r| finite(f(r)));
    SealingMetrics {
        sealed,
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

    fn row(t: f64, dp: f64, closed: usize) -> Row {
        Row {
            time_s: t,
            injected_fracture_volumes: t * 10.0,
            pressure_difference_pa: dp,
            inlet_flow_m3_s: 2.5e-5,
            outlet_flow_m3_s: 2.4e-5,
            cumulative_loss_m3: t * 2.4e-5,
            particles_in_fracture: 10,
            immobile_in_fracture: closed * 5,
            closed_slices: closed,
            seal_start_m: if closed > 0 { 0.01 } else { f64::NAN },
            seal_depth_m: if closed > 0 { 0.02 } else { f64::NAN },
            seal_porosity: if closed > 0 { 0.45 } else { f64::NAN },
            bridge: if closed > 0 {
                "dual".into()
            } else {
                "none".into()
            },
            particle_bridges: Some(closed * 2),
            deepest_bridge_m: (closed > 0).then_some(0.02),
            particles_asleep: Some(closed),
        }
    }

    #[test]
    fn csv_round_trips_and_summary_follows_the_definitions() {
        let rows: Vec<Row> = (0..100)
            .map(|i| {
                row(
                    i as f64 * 1e-4,
                    if i < 50 { 100.0 } else { 1000.0 },
                    (i >= 40) as usize,
                )
            })
            .collect();
        let mut buf = Vec::new();
        let mut w = CsvWriter::new(&mut buf).unwrap();
        rows.iter().for_each(|r| w.write(r).unwrap());
        let back = read_csv(&buf[..]).unwrap();
        assert_eq!(back.len(), rows.len());
        for (a, b) in back.iter().zip(&rows) {
            assert_eq!(a.time_s, b.time_s);
            assert_eq!(a.seal_depth_m.is_nan(), b.seal_depth_m.is_nan());
            assert_eq!(a.bridge, b.bridge);
        }
        // A row cut off mid-write (a run in progress) is left out; a bad complete row is not.
        let mut cut = buf.clone();
        cut.extend_from_slice(b"0.0101,1.2,34");
        assert_eq!(read_csv(&cut[..]).unwrap().len(), rows.len());
        cut.push(b'\n');
        let err = read_csv(&cut[..]).unwrap_err().to_string();
        assert!(err.contains("line 102"), "{err}");
        // Bytes that are not UTF-8 text, a time that is not finite or goes back: named by
        // line (a torn last line is still left out, even one cut inside a character).
        let mut bad = buf.clone();
        bad.extend_from_slice(b"\xc3");
        assert_eq!(read_csv(&bad[..]).unwrap().len(), rows.len());
        bad.push(b'\n');
        let err = read_csv(&bad[..]).unwrap_err().to_string();
        assert!(err.contains("line 102: not UTF-8"), "{err}");
        let text = String::from_utf8(buf.clone()).unwrap();
        let mut lines: Vec<&str> = text.lines().collect();
        let (first, third) = (lines[1].to_string(), lines[3].to_string());
        lines[3] = &first;
        let err = read_csv(lines.join("\n").as_bytes())
            .unwrap_err()
            .to_string();
        assert!(err.contains("line 4: time_s 0 comes after 0.0001"), "{err}");
        let nan = third.replacen("2e-4", "NaN", 1);
        lines[3] = &nan;
        let err = read_csv((lines.join("\n") + "\n").as_bytes())
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("line 4: time_s NaN is not a finite time"),
            "{err}"
        );
        let m = summarize(&back, &SealingCriteria::default(), 1e-3, None);
        assert!(m.sealed);
        assert_eq!(m.bridging_time_s, Some(40.0 * 1e-4));
        assert_eq!(m.seal_depth_m, Some(0.02));
        assert!((m.seal_length_m.unwrap() - 0.01).abs() < 1e-15);
        assert_eq!(m.max_pressure_difference_raw_pa, 1000.0);
        assert_eq!(m.bridge_type, "dual");
        assert!((m.loss_before_seal_m3 - 40e-4 * 2.4e-5).abs() < 1e-18);
        // Filtered maximum: the window holds 11 samples, all at 1000 Pa by the end.
        assert_eq!(m.max_pressure_difference_filtered_pa, 1000.0);
        assert_eq!(back[50].particle_bridges, Some(2));
        assert_eq!(back[50].deepest_bridge_m, Some(0.02));
        assert_eq!(back[10].deepest_bridge_m, None, "NaN reads as None");
    }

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
    fn a_series_written_before_the_bridge_columns_reads_with_none() {
        let rows: Vec<Row> = (0..10).map(|i| row(i as f64 * 1e-4, 100.0, 1)).collect();
        let mut buf = Vec::new();
        let mut w = CsvWriter::new(&mut buf).unwrap();
        rows.iter().for_each(|r| w.write(r).unwrap());
        // Drop the last two fields of every line: the file of a fracseal before them.
        let old: String = String::from_utf8(buf)
            .unwrap()
            .lines()
            .map(|l| {
                let f: Vec<&str> = l.split(',').collect();
                f[..f.len() - BRIDGE_COLUMNS.len()].join(",") + "\n"
            })
            .collect();
        assert!(old.starts_with("time_s,") && old.lines().next().unwrap().ends_with(",bridge"));
        let back = read_csv(old.as_bytes()).unwrap();
        assert_eq!(back.len(), 10);
        assert!(back.iter().all(|r| r.particle_bridges.is_none()));
        let m = summarize(&back, &SealingCriteria::default(), 1e-3, None);
        assert_eq!(m.first_bridge_time_s, None);
        assert_eq!(m.bridging_time_s, Some(0.0));
    }

    #[test]
    fn a_series_written_before_the_sleep_column_reads_with_none() {
        let rows: Vec<Row> = (0..4).map(|i| row(i as f64 * 1e-4, 100.0, 1)).collect();
        let mut buf = Vec::new();
        let mut w = CsvWriter::new(&mut buf).unwrap();
        rows.iter().for_each(|r| w.write(r).unwrap());
        let old: String = String::from_utf8(buf)
            .unwrap()
            .lines()
            .map(|l| l.rsplit_once(',').unwrap().0.to_string() + "\n")
            .collect();
        assert!(old.lines().next().unwrap().ends_with(",deepest_bridge_m"));
        let back = read_csv(old.as_bytes()).unwrap();
        assert_eq!(back.len(), 4);
        assert!(back.iter().all(|r| r.particles_asleep.is_none()));
        assert!(back.iter().all(|r| r.particle_bridges.is_some()));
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
