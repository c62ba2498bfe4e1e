//! What a run is asked to do ([`RunSpec`]): a case file into a new results folder, or a
//! results folder to go on from its checkpoint, with what a resume may change.

use super::backends::{FluidBackend, ParticleBackend};
use super::checkpoint;
use crate::case::Case;
use anyhow::{bail, ensure, Context, Result};
use std::path::{Path, PathBuf};

/// What to run and where.
#[derive(Debug, Clone)]
pub struct RunSpec {
    /// The case file (named in the summary and in the external programs' banners).
    pub case_file: PathBuf,
    /// The loaded case.
    pub case: Case,
    /// The results folder.
    pub out: PathBuf,
    pub fluid: FluidBackend,
    pub particles: ParticleBackend,
    /// Replace an existing results folder.
    pub overwrite: bool,
    /// Worker threads (None: rayon's current pool, all cores by default).
    pub threads: Option<usize>,
    /// Go on from the checkpoint in `out` ([`RunSpec::resume`]) instead of starting.
    pub resume: bool,
    /// Where this resume changes the end volume ([`RunSpec::resume_to`]): the folder case's
    /// own (the checkpoint's case hash is of the case with it; the summary's
    /// `previous_end_fracture_volumes` gains it).
    pub end_before: Option<f64>,
    /// Where this resume changes the case (the end volume, or a key of [`RESUME_KEYS`]): the
    /// folder's case as its checkpoint was written, and the keys changed.
    pub case_before: Option<Case>,
    pub changed_keys: Vec<String>,
}

/// The case keys a resume may change (`run --resume DIR --set KEY=VALUE`): how the native DEM
/// treats resting particles, which a checkpoint continues under either way (a branch of the
/// same state with sleeping on and off is how sleeping is validated), and the pressure test
/// after the injection (a sealed run's checkpoint tested, at several ramps from one state).
/// Every other key would make the checkpoint's state the answer to another question.
pub const RESUME_KEYS: &[&str] = &[
    "particles.sleep",
    "particles.sleep_speed",
    "particles.sleep_time",
    "particles.wake_tolerance",
    "particles.wake_fluid_tolerance",
    "particles.sleep_near_limit",
    "pressure_test.enabled",
    "pressure_test.ramp",
    "pressure_test.resistance_fraction",
    "pressure_test.window",
    "pressure_test.max_pressure",
];

impl RunSpec {
    /// A run of the case file `case_file` with the native pair into `out`.
    pub fn load(case_file: &Path, out: &Path) -> Result<RunSpec> {
        RunSpec::load_with(case_file, out, &[])
    }

    /// [`RunSpec::load`] with case keys set on top of the file (`--set`; see
    /// [`Case::load_with`]): the run's resolved case holds them.
    pub fn load_with(
        case_file: &Path,
        out: &Path,
        overrides: &[crate::case::Override],
    ) -> Result<RunSpec> {
        Ok(RunSpec {
            case_file: case_file.to_path_buf(),
            case: Case::load_with(case_file, overrides)?,
            out: out.to_path_buf(),
            fluid: FluidBackend::Native,
            particles: ParticleBackend::Native,
            overwrite: false,
            threads: None,
            resume: false,
            end_before: None,
            case_before: None,
            changed_keys: Vec::new(),
        })
    }

    /// The run in the results folder `dir`, to go on from its checkpoint: the case is the
    /// folder's case.toml (the resolved case it started with), the backends the checkpoint's.
    /// Refuses a complete run, and a run whose process is still alive on this machine.
    pub fn resume(dir: &Path) -> Result<RunSpec> {
        RunSpec::resume_to(dir, None)
    }

    /// [`RunSpec::resume`], and with `fracture_volumes` the run goes on to that end volume
    /// instead of its own (`run --resume DIR --fracture-volumes V`): a complete run is run
    /// on from its final checkpoint, a partial one gets a new end. Nothing a step computes
    /// depends on the end volume, so the run equals one given V from the start (its side
    /// views apart: they are spaced over the end volume of each part). V must lie past the
    /// checkpoint's injected volume; the folder's case.toml takes V when the run starts.
    pub fn resume_to(dir: &Path, fracture_volumes: Option<f64>) -> Result<RunSpec> {
        RunSpec::resume_changing(dir, fracture_volumes, &[])
    }

    /// [`RunSpec::resume_to`], changing the keys of [`RESUME_KEYS`] that `set` gives (the
    /// summary lists them under `changed_on_resume`).
    pub fn resume_changing(
        dir: &Path,
        fracture_volumes: Option<f64>,
        set: &[crate::case::Override],
    ) -> Result<RunSpec> {
        for o in set {
            ensure!(
                RESUME_KEYS.contains(&o.key.as_str()),
                "{}: a resumed run keeps its case (its folder's case.toml); a resume may change only {}",
                o.reference(),
                RESUME_KEYS.join(", ")
            );
        }
        // The folder's status is its summary's (the checkpoint is written before the run
        // knows how it ends); all the resume goes on from is the checkpoint's.
        let status = super::read_summary(dir)
            .with_context(|| {
                format!(
                    "{} is not the results folder of a run (no readable summary.json)",
                    dir.display()
                )
            })?
            .get("status")
            .and_then(|s| s.as_str().map(str::to_string));
        // A live writer (its lock: on this machine the same process since the same boot, on
        // another its heartbeat fresh) is named; a dead one's "running" is a crash's.
        if let Some(h) = crate::io::lock::live_holder(dir) {
            bail!(
                "the run in {} is still running: {}; stop it first (`kill -TERM {}` leaves a checkpoint)",
                dir.display(),
                h.describe(),
                h.pid
            );
        }
        let case_toml = dir.join("case.toml");
        let mut case = Case::load(&case_toml)?;
        let end = case.time.fracture_volumes;
        // A complete run goes on with a pressure test switched on by this resume.
        let tests_now = !case.pressure_test.enabled
            && set
                .iter()
                .any(|o| o.key == "pressure_test.enabled" && o.value == toml::Value::Boolean(true));
        match status.as_deref() {
            Some("complete") if fracture_volumes.is_none_or(|v| v == end) && !tests_now => bail!(
                "the run in {} is complete (at {end} fracture volumes): nothing to resume; to run it on, give `--fracture-volumes V` with V above {end}, or test its seal with `--set pressure_test.enabled=true`",
                dir.display()
            ),
            _ => {}
        }
        let case_before = case.clone();
        let ckpt = checkpoint::find(dir).map_err(|e| match status.as_deref() {
            Some("complete") => anyhow::anyhow!(
                "the run in {} is complete and kept no checkpoint (fracseal builds before --fracture-volumes removed it): it cannot be run on; run the case again with the new time.fracture_volumes",
                dir.display()
            ),
            _ => e,
        })?;
        let manifest = checkpoint::manifest(&ckpt)?;
        let mut end_before = None;
        if let Some(v) = fracture_volumes.filter(|&v| v != end) {
            // The case's own check first (the range, NaN), then the checkpoint's volume.
            let set = crate::case::Override::from_file(
                "time.fracture_volumes",
                toml::Value::Float(v),
                "--fracture-volumes",
                None,
            );
            case = Case::load_with(&case_toml, &[set])?;
            ensure!(
                v > manifest.injected_fracture_volumes,
                "--fracture-volumes {v}: the run in {} is already at {:.4} fracture volumes (its checkpoint); give a larger end volume",
                dir.display(),
                manifest.injected_fracture_volumes
            );
            end_before = Some(end);
        }
        let mut changed_keys = Vec::new();
        if !set.is_empty() {
            let mut all = set.to_vec();
            if let Some(v) = fracture_volumes.filter(|&v| v != end) {
                all.push(crate::case::Override::from_file(
                    "time.fracture_volumes",
                    toml::Value::Float(v),
                    "--fracture-volumes",
                    None,
                ));
            }
            case = Case::load_with(&case_toml, &all)?;
            changed_keys = set.iter().map(|o| o.key.clone()).collect();
        }
        let fluid = FluidBackend::from_name(&manifest.fluid_backend).ok_or_else(|| {
            anyhow::anyhow!(
                "{}: unknown fluid backend {:?}",
                ckpt.display(),
                manifest.fluid_backend
            )
        })?;
        let particles =
            ParticleBackend::from_name(&manifest.particle_backend).ok_or_else(|| {
                anyhow::anyhow!(
                    "{}: unknown particle backend {:?}",
                    ckpt.display(),
                    manifest.particle_backend
                )
            })?;
        Ok(RunSpec {
            case_file: checkpoint::loop_state(&ckpt)?.case_file,
            case,
            out: dir.to_path_buf(),
            fluid,
            particles,
            overwrite: false,
            threads: None,
            resume: true,
            end_before,
            case_before: (end_before.is_some() || !changed_keys.is_empty()).then_some(case_before),
            changed_keys,
        })
    }
}
