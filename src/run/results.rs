//! The results folder of a run (DESIGN.md section 5):
//!
//! - `case.toml`: the resolved case, defaults filled in;
//! - `timeseries.csv`: one row per sample (see [`crate::analysis::timeseries::Row`]);
//! - `summary.json`: `"status"` is `"running"` while the run goes, then `"complete"` or
//!   `"partial"` (stopped or failed, with the reason); the sealing metrics, backends, wall time;
//! - `vtk/particles.pvd`, `vtk/fluid.pvd`: ParaView series;
//! - `flow.svg`, `side-view.svg`: figures.
//!
//! A folder whose summary does not say `"complete"` is not a finished run.

use crate::analysis::plots::{self, SideView};
use crate::analysis::sealing::SealingCriteria;
use crate::analysis::timeseries::{summarize, CsvWriter, Row};
use crate::case::Case;
use crate::coupling::CouplerState;
use crate::io::vtk::{self, Array, PvdSeries};
use crate::io::write_atomic;
use anyhow::{bail, Context, Result};
use serde_json::{json, Value};
use std::fs::File;
use std::path::{Path, PathBuf};

/// How a run ended.
#[derive(Debug, Clone, PartialEq)]
pub enum Status {
    Complete,
    /// Stopped early (interrupted or failed), with the reason.
    Partial(String),
}

/// An open results folder.
pub struct ResultsFolder {
    dir: PathBuf,
    csv: CsvWriter<File>,
    rows: Vec<Row>,
    particles_pvd: PvdSeries,
    fluid_pvd: PvdSeries,
    snapshots: usize,
    side_views: Vec<SideView>,
    info: Value,
}

impl ResultsFolder {
    /// Create `dir` (it must not exist or be empty unless `overwrite`) and write the resolved
    /// case. `info` goes into the summary as is (backends, versions, case hash...).
    pub fn create(dir: &Path, case: &Case, overwrite: bool, info: Value) -> Result<Self> {
        if dir.exists() {
            let empty = dir
                .read_dir()
                .map(|mut d| d.next().is_none())
                .unwrap_or(false);
            if !empty && !overwrite {
                bail!("the results folder {} exists and is not empty; choose another --out or pass --overwrite", dir.display());
            }
            if !empty {
                std::fs::remove_dir_all(dir)
                    .with_context(|| format!("clearing {}", dir.display()))?;
            }
        }
        std::fs::create_dir_all(dir.join("vtk"))
            .with_context(|| format!("creating {}", dir.display()))?;
        write_atomic(&dir.join("case.toml"), case.to_toml().as_bytes())?;
        let csv_file =
            File::create(dir.join("timeseries.csv")).context("creating timeseries.csv")?;
        let folder = ResultsFolder {
            dir: dir.to_path_buf(),
            csv: CsvWriter::new(csv_file)?,
            rows: Vec::new(),
            particles_pvd: PvdSeries::new(dir.join("vtk/particles.pvd")),
            fluid_pvd: PvdSeries::new(dir.join("vtk/fluid.pvd")),
            snapshots: 0,
            side_views: Vec::new(),
            info,
        };
        folder.write_summary("running", None, None)?;
        Ok(folder)
    }

    pub fn dir(&self) -> &Path {
        &self.dir
    }
    pub fn rows(&self) -> &[Row] {
        &self.rows
    }

    /// Append a time-series row.
    pub fn record(&mut self, row: Row) -> Result<()> {
        self.csv.write(&row).context("writing timeseries.csv")?;
        self.rows.push(row);
        Ok(())
    }

    /// Write a VTK snapshot of the particles (velocity, speed, omega, radius, id) and the
    /// fluid (voidfraction, U interstitial, p_rgh in Pa).
    pub fn snapshot(&mut self, t: f64, s: &CouplerState<'_>) -> Result<()> {
        let n = self.snapshots;
        self.snapshots += 1;
        let pf = format!("particles_{n:05}.vtp");
        let ff = format!("fluid_{n:05}.vtu");
        let p = &s.particles;
        vtk::write_points(
            &self.dir.join("vtk").join(&pf),
            p.position,
            vec![
                Array::Vectors("velocity", p.velocity),
                Array::Scalars("speed", p.velocity.iter().map(|v| v.norm()).collect()),
                Array::Vectors("omega", p.omega),
                Array::Scalars("radius", p.radius.to_vec()),
                Array::Ids("id", p.id),
            ],
        )?;
        vtk::write_cells(
            &self.dir.join("vtk").join(&ff),
            s.mesh,
            vec![
                Array::Scalars("voidfraction", s.fields.void_fraction.clone()),
                Array::Vectors("U", s.velocity),
                Array::Scalars("p_rgh", s.pressure.to_vec()),
            ],
        )?;
        self.particles_pvd.add(t, &pf)?;
        self.fluid_pvd.add(t, &ff)?;
        self.csv.flush()?;
        Ok(())
    }

    /// Keep a side view for the figure.
    pub fn add_side_view(&mut self, view: SideView) {
        self.side_views.push(view);
    }

    fn write_summary(
        &self,
        status: &str,
        reason: Option<&str>,
        metrics: Option<Value>,
    ) -> Result<()> {
        let mut s = json!({ "status": status });
        if let Some(r) = reason {
            s["reason"] = json!(r);
        }
        if let (Some(Value::Object(m)), Value::Object(o)) = (metrics, &mut s) {
            o.extend(m);
        }
        if let (Value::Object(info), Value::Object(o)) = (&self.info, &mut s) {
            for (k, v) in info {
                o.insert(k.clone(), v.clone());
            }
        }
        write_atomic(
            &self.dir.join("summary.json"),
            serde_json::to_string_pretty(&s)?.as_bytes(),
        )
    }

    /// Close the folder: flush the series, draw the figures, write the summary with the metrics
    /// and `extra` fields (wall time, step counts...). Returns the summary.
    pub fn finish(
        mut self,
        status: Status,
        criteria: &SealingCriteria,
        single_phase_dp: Option<f64>,
        extra: Value,
        case: &Case,
    ) -> Result<Value> {
        self.csv.flush().context("writing timeseries.csv")?;
        let metrics = summarize(&self.rows, criteria, 0.5e-3, single_phase_dp);
        let mut m = serde_json::to_value(&metrics)?;
        // The Di Felice bed estimate of the final seal (zone, porosity, final outlet flow).
        if let (Some(depth), Some(length), Some(porosity)) = (
            metrics.seal_depth_m,
            metrics.seal_length_m,
            metrics.seal_porosity,
        ) {
            let zone = (depth - length, depth);
            m["seal_bed_estimate_pa"] = json!(crate::analysis::sealing::seal_bed_estimate(
                &case.fracture,
                zone,
                porosity,
                metrics.final_outlet_flow_m3_s,
                case.fluid.density,
                case.fluid.viscosity,
                case.particles.diameter,
            ));
        }
        if let (Value::Object(o), Value::Object(e)) = (&mut m, extra) {
            o.extend(e);
        }
        let title = if case.title.is_empty() {
            "fracseal run".to_string()
        } else {
            case.title.clone()
        };
        if !self.rows.is_empty() {
            plots::flow_parameters(&self.dir.join("flow.svg"), &self.rows, &title)?;
        }
        if !self.side_views.is_empty() {
            let f = &case.fracture;
            plots::side_views(
                &self.dir.join("side-view.svg"),
                &self.side_views,
                (-f.inlet_channel_length, f.length),
                f.height,
                case.inlet.velocity,
            )?;
        }
        let (status, reason) = match &status {
            Status::Complete => ("complete", None),
            Status::Partial(r) => ("partial", Some(r.as_str())),
        };
        m["status"] = json!(status);
        self.write_summary(status, reason, Some(m.clone()))?;
        Ok(serde_json::from_slice(&std::fs::read(
            self.dir.join("summary.json"),
        )?)?)
    }
}
