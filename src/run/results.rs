//! The results folder of a run (DESIGN.md section 5):
//!
//! - `case.toml`: the resolved case, defaults filled in;
//! - `timeseries.csv`: one row per sample (see [`crate::analysis::timeseries::Row`]);
//! - `summary.json`: `"status"` is `"running"` while the run goes, then `"complete"` or
//!   `"partial"` (stopped or failed, with the reason); the sealing metrics, backends, wall time;
//! - `vtk/particles.pvd`, `vtk/fluid.pvd`: ParaView series;
//! - `flow.svg`, `side-view.svg`: figures;
//! - `pressure-test.csv`, `pressure-test.svg`: a pressure test's windows and figure
//!   (src/run/pressure_test.rs), where the case has one.
//!
//! A folder whose summary does not say `"complete"` is not a finished run.

use crate::analysis::contacts::coordination_numbers;
use crate::analysis::plots::{self, SideView};
use crate::analysis::sealing::SealingCriteria;
use crate::analysis::timeseries::{summarize, CsvWriter, Row, FILTER_WINDOW_S};
use crate::case::Case;
use crate::coupling::CouplerState;
use crate::io::vtk::{self, Array, PvdSeries};
use crate::io::write_atomic;
use anyhow::{ensure, Context, Result};
use serde_json::{json, Value};
use std::fs::File;
use std::path::{Path, PathBuf};
use std::time::Instant;

pub use super::folder::{claim_folder, shell_quote, written_by_a_run, MARKER};
pub use super::summary::{utc_now, RunEnd, RunInfo, SETTING_KEYS, VOLATILE_KEYS};
pub use crate::io::lock::host_name;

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
    csv: CsvWriter<crate::io::Guarded<File>>,
    rows: Vec<Row>,
    particles_pvd: PvdSeries,
    fluid_pvd: PvdSeries,
    snapshots: usize,
    side_views: Vec<SideView>,
    info: RunInfo,
    /// When the running summary's heartbeat was last written.
    beat: Instant,
    /// One writer per folder, for the run's life.
    _lock: crate::io::lock::FolderLock,
}

/// Where a results folder stands at a checkpoint: what [`ResultsFolder::reopen`] needs to
/// go on writing it as if the run had not stopped.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct FolderState {
    /// Rows in timeseries.csv at the checkpoint (a resume reads them back from the file: the
    /// `{:e}` form reads back to the same doubles).
    pub rows: usize,
    /// Bytes of timeseries.csv holding exactly those rows (a resume cuts it there).
    pub timeseries_bytes: u64,
    pub particles_pvd: Vec<(f64, String)>,
    pub fluid_pvd: Vec<(f64, String)>,
    pub snapshots: usize,
    pub side_views: Vec<SideView>,
}

/// The ParaView script written into every results folder (`pvbatch view.py --screenshot
/// view.png`, or `paraview --script=view.py`).
const VIEW_SCRIPT: &str = include_str!("../../templates/paraview/view.py");

/// The fracture's two faces and the inlet channel's as a surface for ParaView: the wedge is
/// symmetric about y = 0, each face at y = +-w(x)/2 from x = 0 to L, the channel's at
/// +-W_fi/2 from x = -inlet_channel_length to 0, all over the height z = 0..H.
fn write_walls(path: &Path, f: &crate::case::Fracture) -> Result<()> {
    let (h, l, c) = (f.height, f.length, f.inlet_channel_length);
    let (wi, wo) = (0.5 * f.inlet_width, 0.5 * f.outlet_width);
    let mut points = Vec::new();
    let mut quads = Vec::new();
    for side in [-1.0, 1.0] {
        for (x0, y0, x1, y1) in [(-c, wi, 0.0, wi), (0.0, wi, l, wo)] {
            if x1 <= x0 {
                continue;
            }
            let b = points.len() as u64;
            points.extend([
                crate::Vec3::new(x0, side * y0, 0.0),
                crate::Vec3::new(x1, side * y1, 0.0),
                crate::Vec3::new(x1, side * y1, h),
                crate::Vec3::new(x0, side * y0, h),
            ]);
            quads.push([b, b + 1, b + 2, b + 3]);
        }
    }
    vtk::write_quads(path, &points, &quads)
}

/// How often a running summary's `heartbeat_utc` is refreshed, s of wall time.
pub const HEARTBEAT_S: f64 = 10.0;

/// Append a line, stamped with the time, to `dir`/run.log.
pub fn log_line(dir: &Path, line: &str) -> Result<()> {
    crate::io::append(
        &dir.join("run.log"),
        format!("{} {line}\n", utc_now()).as_bytes(),
    )
}

impl ResultsFolder {
    /// Create `dir` (see [`claim_folder`]; `case_file`'s folder is never removed) and write
    /// the resolved case. `info` goes into the summary (backends, versions, case hash...).
    pub fn create(
        dir: &Path,
        case: &Case,
        case_file: Option<&Path>,
        overwrite: bool,
        info: RunInfo,
    ) -> Result<Self> {
        let lock = claim_folder(dir, overwrite, case_file)?;
        std::fs::create_dir_all(dir.join("vtk"))
            .with_context(|| format!("creating {}", dir.display()))?;
        write_atomic(&dir.join("case.toml"), case.to_toml().as_bytes())?;
        write_walls(&dir.join("vtk/walls.vtp"), &case.fracture)?;
        write_atomic(&dir.join("view.py"), VIEW_SCRIPT.as_bytes())?;
        let csv_file =
            File::create(dir.join("timeseries.csv")).context("creating timeseries.csv")?;
        let folder = ResultsFolder {
            dir: dir.to_path_buf(),
            csv: CsvWriter::new(crate::io::Guarded(csv_file)).with_context(|| {
                format!("cannot write {}", dir.join("timeseries.csv").display())
            })?,
            rows: Vec::new(),
            particles_pvd: PvdSeries::new(dir.join("vtk/particles.pvd")),
            fluid_pvd: PvdSeries::new(dir.join("vtk/fluid.pvd")),
            snapshots: 0,
            side_views: Vec::new(),
            info,
            beat: Instant::now(),
            _lock: lock,
        };
        folder.write_summary("running", None, None)?;
        Ok(folder)
    }

    /// Open the folder of a run to go on from a checkpoint's `state`: timeseries.csv is cut
    /// back to the checkpoint's rows (whatever the lost part of the run wrote after it goes),
    /// the .pvd series to its snapshots, and the summary says "running" again with `info`.
    /// `lock` is the folder's, taken by the caller before it read the checkpoint.
    pub fn reopen(
        dir: &Path,
        info: RunInfo,
        state: FolderState,
        lock: crate::io::lock::FolderLock,
    ) -> Result<Self> {
        let path = dir.join("timeseries.csv");
        let csv_file = std::fs::OpenOptions::new()
            .append(true)
            .open(&path)
            .with_context(|| format!("opening {}", path.display()))?;
        let len = csv_file
            .metadata()
            .with_context(|| format!("reading {}", path.display()))?
            .len();
        ensure!(
            len >= state.timeseries_bytes,
            "{} holds {len} bytes, fewer than the {} it had at the checkpoint: it was changed since; the run cannot be resumed",
            path.display(),
            state.timeseries_bytes
        );
        // Rows are appended under the file's header: one written with other columns (by a
        // fracseal from before the particle-bridge columns) cannot take today's rows.
        let first_line = std::io::BufRead::lines(std::io::BufReader::new(
            File::open(&path).with_context(|| format!("opening {}", path.display()))?,
        ))
        .next()
        .transpose()
        .with_context(|| format!("reading {}", path.display()))?
        .unwrap_or_default();
        let today = crate::analysis::timeseries::header().join(",");
        ensure!(
            first_line == today,
            "{} has the columns `{first_line}`, not this fracseal's `{today}`: it was written by another fracseal version; resume it with the binary that started it (its run.log names the command)",
            path.display()
        );
        csv_file
            .set_len(state.timeseries_bytes)
            .with_context(|| format!("cutting {} back to the checkpoint", path.display()))?;
        let rows = crate::analysis::timeseries::read_csv(std::io::BufReader::new(
            File::open(&path).with_context(|| format!("opening {}", path.display()))?,
        ))
        .with_context(|| format!("reading {}", path.display()))?;
        ensure!(
            rows.len() == state.rows,
            "{} holds {} rows up to the checkpoint, not the {} it had: it was changed since; the run cannot be resumed",
            path.display(),
            rows.len(),
            state.rows
        );
        // Snapshots the lost part of the run wrote after the checkpoint.
        for n in state.snapshots.. {
            let stale = [
                dir.join(format!("vtk/particles_{n:05}.vtp")),
                dir.join(format!("vtk/fluid_{n:05}.vtu")),
            ];
            if !stale.iter().any(|p| p.exists()) {
                break;
            }
            for p in stale.iter().filter(|p| p.exists()) {
                std::fs::remove_file(p).with_context(|| format!("removing {}", p.display()))?;
            }
        }
        let folder = ResultsFolder {
            dir: dir.to_path_buf(),
            csv: CsvWriter::append(crate::io::Guarded(csv_file)),
            rows,
            particles_pvd: PvdSeries::resume(dir.join("vtk/particles.pvd"), state.particles_pvd)?,
            fluid_pvd: PvdSeries::resume(dir.join("vtk/fluid.pvd"), state.fluid_pvd)?,
            snapshots: state.snapshots,
            side_views: state.side_views,
            info,
            beat: Instant::now(),
            _lock: lock,
        };
        folder.write_summary("running", None, None)?;
        Ok(folder)
    }

    /// Where the folder stands now, for a checkpoint (flushes timeseries.csv).
    pub fn state(&mut self) -> Result<FolderState> {
        self.csv.flush().with_context(|| {
            format!("cannot write {}", self.dir.join("timeseries.csv").display())
        })?;
        let path = self.dir.join("timeseries.csv");
        let timeseries_bytes = std::fs::metadata(&path)
            .with_context(|| format!("reading {}", path.display()))?
            .len();
        Ok(FolderState {
            rows: self.rows.len(),
            timeseries_bytes,
            particles_pvd: self.particles_pvd.entries().to_vec(),
            fluid_pvd: self.fluid_pvd.entries().to_vec(),
            snapshots: self.snapshots,
            side_views: self.side_views.clone(),
        })
    }

    pub fn dir(&self) -> &Path {
        &self.dir
    }
    /// The run's info, as its summary says it (a checkpoint carries the resumes' record on).
    pub fn info(&self) -> &RunInfo {
        &self.info
    }
    pub fn rows(&self) -> &[Row] {
        &self.rows
    }

    /// Append a line to run.log (what the run reported: start, warnings, backends and their
    /// logs, the end and its reason).
    pub fn log(&self, line: &str) -> Result<()> {
        log_line(&self.dir, line)
    }

    /// Refresh the running summary's heartbeat if [`HEARTBEAT_S`] have passed: a "running"
    /// folder whose heartbeat is old belongs to a dead run.
    pub fn heartbeat(&mut self) -> Result<()> {
        if self.beat.elapsed().as_secs_f64() >= HEARTBEAT_S {
            self.beat = Instant::now();
            self.write_summary("running", None, None)?;
        }
        Ok(())
    }

    /// Append a time-series row.
    pub fn record(&mut self, row: Row) -> Result<()> {
        self.csv.write(&row).with_context(|| {
            format!("cannot write {}", self.dir.join("timeseries.csv").display())
        })?;
        self.rows.push(row);
        Ok(())
    }

    /// Write a VTK snapshot (docs/outputs.md's table of outputs lists every array): particles with
    /// velocity, speed, omega, radius, id and the immobile flag (`immobile`: 1 for the ids the
    /// sealing monitor called immobile at its last sample); cells with the void fraction, the
    /// interstitial velocity, p_rgh in Pa, and the coupling fields Us and Ksl.
    pub fn snapshot(
        &mut self,
        t: f64,
        s: &CouplerState<'_>,
        immobile: &std::collections::HashSet<u64>,
    ) -> Result<()> {
        let n = self.snapshots;
        self.snapshots += 1;
        let pf = format!("particles_{n:05}.vtp");
        let ff = format!("fluid_{n:05}.vtu");
        let p = &s.particles;
        let flag = |id: &u64| if immobile.contains(id) { 1.0 } else { 0.0 };
        let coordination = coordination_numbers(p);
        let contact = s
            .solver
            .diagnostics()
            .map(|d| d.contact_force())
            .filter(|f| f.len() == p.len());
        let fluid = s
            .solver
            .diagnostics()
            .map(|d| d.fluid_force())
            .filter(|f| f.len() == p.len());
        let mut arrays = vec![
            Array::Vectors("velocity", p.velocity),
            Array::Scalars("speed", p.velocity.iter().map(|v| v.norm()).collect()),
            Array::Vectors("omega", p.omega),
            Array::Scalars("radius", p.radius.to_vec()),
            Array::Scalars("diameter", p.radius.iter().map(|r| 2.0 * r).collect()),
            Array::Ids("id", p.id),
            Array::Scalars(
                "component",
                (0..p.len()).map(|i| f64::from(p.component_of(i))).collect(),
            ),
            Array::Scalars("immobile", p.id.iter().map(flag).collect()),
            Array::Scalars(
                "coordination",
                coordination.iter().map(|&c| c as f64).collect(),
            ),
        ];
        if let Some(a) = s
            .solver
            .diagnostics()
            .map(|d| d.asleep())
            .filter(|a| a.len() == p.len())
        {
            let flags = a.iter().map(|&b| if b { 1.0 } else { 0.0 }).collect();
            arrays.push(Array::Scalars("asleep", flags));
        }
        // Vectors as vectors (ParaView shows their magnitude); `speed` is the one magnitude
        // written on its own, the colour of the paper's snapshots.
        if let Some(f) = contact {
            arrays.push(Array::Vectors("contact_force", f));
        }
        if let Some(f) = &fluid {
            arrays.push(Array::Vectors("fluid_force", f));
        }
        vtk::write_points(&self.dir.join("vtk").join(&pf), p.position, arrays)?;
        vtk::write_cells(
            &self.dir.join("vtk").join(&ff),
            s.mesh,
            vec![
                Array::Scalars("voidfraction", s.fields.void_fraction.clone()),
                Array::Vectors("U_interstitial", s.velocity),
                Array::Scalars("p_rgh", s.pressure.to_vec()),
                Array::Vectors("Us", &s.fields.us),
                Array::Scalars("Ksl", s.fields.ksl.clone()),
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

    /// The summary of the run as it stands (see [`super::summary::compose`]).
    fn write_summary(
        &self,
        status: &str,
        reason: Option<&str>,
        metrics: Option<Value>,
    ) -> Result<()> {
        let s = super::summary::compose(status, reason, metrics, &self.info)?;
        write_atomic(
            &self.dir.join("summary.json"),
            serde_json::to_string_pretty(&s)?.as_bytes(),
        )
    }

    /// Close the folder: flush the series, draw the figures, write the summary with the metrics
    /// and the run's `end` (wall time, step counts...; none where the run never started).
    /// Returns the summary. Where a file
    /// cannot be written (a full disk), the run ends partial instead, with the reason naming
    /// the file in summary.json and run.log as far as the disk allows, and the error.
    pub fn finish(
        mut self,
        status: Status,
        criteria: &SealingCriteria,
        single_phase_dp: Option<f64>,
        end: Option<&RunEnd>,
        case: &Case,
    ) -> Result<Value> {
        match self.write_final(&status, criteria, single_phase_dp, end, case) {
            Ok(summary) => Ok(summary),
            Err(e) => {
                let reason = match &status {
                    Status::Partial(r) => format!("{r}; then {e:#}"),
                    Status::Complete => format!("failed to write the results: {e:#}"),
                };
                let _ = self.write_summary("partial", Some(&reason), None);
                let _ = self.log(&format!("partial: {reason}"));
                Err(e)
            }
        }
    }

    fn write_final(
        &mut self,
        status: &Status,
        criteria: &SealingCriteria,
        single_phase_dp: Option<f64>,
        end: Option<&RunEnd>,
        case: &Case,
    ) -> Result<Value> {
        let csv = self.dir.join("timeseries.csv");
        self.csv
            .flush()
            .with_context(|| format!("cannot write {}", csv.display()))?;
        // The sealing metrics are of the injection: a pressure test's rows (its own report)
        // come after it.
        let injection_rows = match end
            .and_then(|e| e.pressure_test.as_ref())
            .and_then(|t| t.pressure_test_start_time_s)
        {
            Some(t0) => &self.rows[..self.rows.partition_point(|r| r.time_s <= t0)],
            None => &self.rows[..],
        };
        let metrics = summarize(injection_rows, criteria, FILTER_WINDOW_S, single_phase_dp);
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
                // A blend's bed is Ergun's at the Sauter diameter.
                case.particles.sauter_diameter(),
            ));
        }
        if let (Value::Object(o), Some(Value::Object(e))) =
            (&mut m, end.map(serde_json::to_value).transpose()?)
        {
            o.extend(e);
        }
        let title = if case.title.is_empty() {
            "fracseal run".to_string()
        } else {
            case.title.clone()
        };
        // The title is the case file's and says nothing of `--set` or a sweep's changes: the
        // figure also states what was run.
        let title = format!("{title}\n{}", run_parameters(case));
        if !self.rows.is_empty() {
            plots::flow_parameters(
                &self.dir.join("flow.svg"),
                &self.rows,
                &title,
                &metrics,
                &metrics.seal_loss_times_s,
            )?;
        }
        if !self.side_views.is_empty() {
            plots::side_views(
                &self.dir.join("side-view.svg"),
                &self.side_views,
                &case.fracture,
                crate::case::expected_inlet_velocity(case),
                (case.output.side_view_colour == crate::case::ViewColour::Component)
                    .then(|| case.particles.component_names())
                    .as_deref(),
            )?;
        }
        let (status, reason) = match status {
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

/// The run's main parameters in one line, for its figure: viscosity, particle diameter,
/// fracture, DEM step, seed.
pub fn run_parameters(case: &Case) -> String {
    let f = &case.fracture;
    let step = match case.time.dem_step {
        crate::case::DemStep::Auto(_) => "automatic".to_string(),
        crate::case::DemStep::Fixed(s) => format!("{s:e} s"),
    };
    let milli = |x: f64| crate::analysis::style::short_number(1e3 * x);
    let size = if case.particles.sizes().is_monodisperse() {
        "d"
    } else {
        "D50"
    };
    format!(
        "{} mPa s, {size} = {} mm, fracture {} x {} mm ({} to {} mm), DEM step {step}, seed {}",
        milli(case.fluid.viscosity),
        milli(case.particles.median_diameter()),
        milli(f.length),
        milli(f.height),
        milli(f.inlet_width),
        milli(f.outlet_width),
        case.injection.seed,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The figure's parameter line says what was run, whatever the title says.
    #[test]
    fn the_parameter_line_names_what_was_run() {
        let mut case = Case::default();
        assert_eq!(
            run_parameters(&case),
            "10 mPa s, d = 0.33 mm, fracture 100 x 25.4 mm (1 to 0.34 mm), DEM step automatic, seed 1"
        );
        case.fluid.viscosity = 0.15;
        case.time.dem_step = crate::case::DemStep::Fixed(1e-7);
        case.injection.seed = 3;
        assert_eq!(
            run_parameters(&case),
            "150 mPa s, d = 0.33 mm, fracture 100 x 25.4 mm (1 to 0.34 mm), DEM step 1e-7 s, seed 3"
        );
    }
}
