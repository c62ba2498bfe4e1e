//! The time series of a run (one row per sample): timeseries.csv written and read back. The
//! sealing metrics summarised from it are in `summary` (re-exported here).

use super::sealing::{BridgeType, SealState};
use serde::{Deserialize, Serialize};
use std::io::{BufRead, Write};

mod summary;

pub use summary::{
    pressure_noise, sliding_mean, summarize, SealingMetrics, FILTER_WINDOW_S,
    NOISE_FROM_FRACTURE_VOLUMES, SEAL_NOISE_MARGIN,
};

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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::sealing::SealingCriteria;

    /// A row at time `t` with pressure difference `dp` and `closed` closed slices (a seal
    /// from the first closed one).
    pub(super) fn row(t: f64, dp: f64, closed: usize) -> Row {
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
}
