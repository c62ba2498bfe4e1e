//! The one backend factory: which solver answers each phase, built the same way for `run`,
//! `validate`, `bench`, sweeps and the tests.
//!
//! - The wedge (a case's fracture): [`Backends::wedge_fluid`], [`Backends::wedge_particles`],
//!   and [`Backends::coupler`], which puts them under one coupler.
//! - The validation boxes: [`Backends::box_fluid`], [`Backends::box_particles`].
//! - The fluid probe the coupler measures its self-response on: the native solver for every
//!   pair (`coupling/self_response.rs` says why), handed in by [`Backends::probe`].
//!
//! External programs run in `dir/openfoam` and `dir/liggghts`.

use crate::case::Case;
use crate::coupling::Coupler;
use crate::fluid::native::{NativeFluid, NativeFluidSettings, NativeProbe};
use crate::fluid::openfoam::{OpenFoamFluid, Timeouts};
use crate::fluid::{FluidProbe, FluidProperties, FluidSolver};
use crate::geometry::walls::box_walls;
use crate::geometry::Mesh;
use crate::particles::liggghts::{Friction, LiggghtsSolver, Options, Setup};
use crate::particles::native::{NativeDem, NativeDemSettings};
use crate::particles::ParticleSolver;
use crate::Vec3;
use anyhow::{Context, Result};
use serde::Serialize;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Duration;

/// The fluid phase's backend.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum FluidBackend {
    /// The built-in volume-averaged PISO solver.
    Native,
    /// The project's fracsealFoam in OpenFOAM v1912.
    Openfoam,
}

/// The particle phase's backend.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum ParticleBackend {
    /// The built-in Hertz-Mindlin DEM.
    Native,
    /// LIGGGHTS 3.8.0 driven through its stdin.
    Liggghts,
}

impl FluidBackend {
    /// Every fluid backend.
    pub const ALL: [FluidBackend; 2] = [FluidBackend::Native, FluidBackend::Openfoam];

    pub fn name(self) -> &'static str {
        match self {
            FluidBackend::Native => "native",
            FluidBackend::Openfoam => "openfoam",
        }
    }

    /// The backend called `name` (as [`FluidBackend::name`] writes it, in a manifest).
    pub fn from_name(name: &str) -> Option<FluidBackend> {
        FluidBackend::ALL.into_iter().find(|b| b.name() == name)
    }

    /// Whether this backend's solver writes checkpoints (its `FluidSolver::checkpoints`),
    /// for what must know before a solver exists (the job script of `fracseal generate`).
    pub fn checkpoints(self) -> bool {
        matches!(self, FluidBackend::Native | FluidBackend::Openfoam)
    }
}

impl ParticleBackend {
    /// Every particle backend.
    pub const ALL: [ParticleBackend; 2] = [ParticleBackend::Native, ParticleBackend::Liggghts];

    pub fn name(self) -> &'static str {
        match self {
            ParticleBackend::Native => "native",
            ParticleBackend::Liggghts => "liggghts",
        }
    }

    /// The backend called `name` (as [`ParticleBackend::name`] writes it, in a manifest).
    pub fn from_name(name: &str) -> Option<ParticleBackend> {
        ParticleBackend::ALL.into_iter().find(|b| b.name() == name)
    }

    /// Whether this backend's solver writes checkpoints (its `ParticleSolver::checkpoints`).
    pub fn checkpoints(self) -> bool {
        matches!(self, ParticleBackend::Native | ParticleBackend::Liggghts)
    }
}

/// The output interval of the validation's OpenFOAM cases: they read nothing but the exchange
/// fields, so no full-field folders are written before the end.
const NO_FIELD_OUTPUT: f64 = 1e30;

/// A choice of backends and the folder external programs run in.
#[derive(Debug, Clone)]
pub struct Backends {
    pub fluid: FluidBackend,
    pub particles: ParticleBackend,
    /// External programs run in `dir/openfoam` and `dir/liggghts`.
    pub dir: PathBuf,
}

impl Backends {
    /// The built-in pair (nothing is written to `dir`).
    pub fn native() -> Backends {
        Backends::new(
            FluidBackend::Native,
            ParticleBackend::Native,
            Path::new("."),
        )
    }

    pub fn new(fluid: FluidBackend, particles: ParticleBackend, dir: &Path) -> Backends {
        Backends {
            fluid,
            particles,
            dir: dir.to_path_buf(),
        }
    }

    /// The fluid solver the coupler measures its self-response on.
    pub fn probe(&self) -> Arc<dyn FluidProbe> {
        Arc::new(NativeProbe)
    }

    /// The fluid solver of a case's wedge; `source` names the case file in OpenFOAM's
    /// banners.
    pub fn wedge_fluid(&self, case: &Case, source: &str) -> Result<Box<dyn FluidSolver>> {
        match self.fluid {
            FluidBackend::Native => Ok(Box::new(NativeFluid::new(
                Mesh::wedge(case),
                FluidProperties::of_case(case),
                NativeFluidSettings::default(),
            )?)),
            FluidBackend::Openfoam => Ok(Box::new(
                OpenFoamFluid::with_timeouts(
                    case,
                    source,
                    &self.dir,
                    Timeouts::uniform(case.external.timeout_s),
                )
                .context(
                    "starting the openfoam fluid backend (scripts/setup-openfoam.sh installs it)",
                )?,
            )),
        }
    }

    /// The particle solver of a case's wedge (its walls, material and DEM step).
    ///
    /// Test hook: `FRACSEAL_PARALLEL_MIN=N` sets the native DEM's parallel threshold
    /// ([`NativeDem::set_parallel_min`]; 0 = always parallel on a pool of several threads), so
    /// that a test runs the parallel path on a case smaller than
    /// [`crate::particles::native::PARALLEL_MIN`]. The results do not depend on it.
    pub fn wedge_particles(&self, case: &Case) -> Result<Box<dyn ParticleSolver>> {
        match self.particles {
            ParticleBackend::Native => {
                let mut dem = NativeDem::new(NativeDemSettings::from_case(case))?;
                if let Some(n) = parallel_min_override()? {
                    dem.set_parallel_min(n);
                }
                Ok(Box::new(dem))
            }
            ParticleBackend::Liggghts => {
                let setup = Setup::from_case(case)?;
                let options = Options {
                    timeout: Duration::from_secs_f64(case.external.timeout_s),
                    processes: case.external.liggghts_processes,
                    ..Default::default()
                };
                Ok(Box::new(
                    LiggghtsSolver::start(&setup, &self.dir.join("liggghts"), options).context(
                        "starting the liggghts particle backend (scripts/setup-liggghts.sh installs LIGGGHTS)",
                    )?,
                ))
            }
        }
    }

    /// Both wedge solvers under one coupler.
    pub fn coupler(&self, case: &Case, source: &str) -> Result<Coupler> {
        let fluid = self.wedge_fluid(case, source)?;
        let particles = self.wedge_particles(case)?;
        Coupler::new(case.clone(), fluid, particles, self.probe())
    }

    /// A fluid solver on a validation box `mesh` with `props`. Each OpenFOAM box run replaces
    /// the previous run's folder (the validation drops a run's solvers before it builds the
    /// next).
    pub fn box_fluid(
        &self,
        case: &Case,
        mesh: Mesh,
        props: FluidProperties,
    ) -> Result<Box<dyn FluidSolver>> {
        match self.fluid {
            FluidBackend::Native => Ok(Box::new(NativeFluid::new(
                mesh,
                props,
                NativeFluidSettings::default(),
            )?)),
            FluidBackend::Openfoam => {
                let of = self.dir.join("openfoam");
                if of.exists() {
                    std::fs::remove_dir_all(&of).with_context(|| {
                        format!("cannot remove the previous run's {}", of.display())
                    })?;
                }
                let mut case = case.clone();
                case.output.field_interval = NO_FIELD_OUTPUT;
                let fluid = OpenFoamFluid::on_mesh(
                    &case,
                    mesh,
                    props,
                    "fracseal validate",
                    &self.dir,
                    Timeouts::uniform(case.external.timeout_s),
                )
                .context(
                    "starting the openfoam fluid backend (scripts/setup-openfoam.sh installs it)",
                )?;
                Ok(Box::new(fluid))
            }
        }
    }

    /// A particle solver for the case's material, friction and gravity (along -z), with the
    /// six walls of the box [origin, origin + size] and the DEM step `dem_step` (LIGGGHTS; the
    /// native DEM takes the step it is given at each advance).
    pub fn box_particles(
        &self,
        case: &Case,
        origin: Vec3,
        size: Vec3,
        dem_step: f64,
    ) -> Result<Box<dyn ParticleSolver>> {
        match self.particles {
            ParticleBackend::Native => {
                let mut s = NativeDemSettings::from_case(case);
                s.walls = box_walls(origin, size);
                Ok(Box::new(NativeDem::new(s)?))
            }
            ParticleBackend::Liggghts => {
                let p = &case.particles;
                let setup =
                    Setup::closed_box(origin, size, p.material(), dem_step, p.median_diameter())
                        .with_friction(Friction {
                            particle: p.friction,
                            wall: p.wall_friction,
                        })
                        .with_gravity(Vec3::new(0.0, 0.0, -case.fluid.gravity));
                Ok(Box::new(
                    LiggghtsSolver::start(&setup, &self.dir.join("liggghts"), Options::default())
                        .context("starting LIGGGHTS (scripts/setup-liggghts.sh installs it)")?,
                ))
            }
        }
    }
}

/// `FRACSEAL_PARALLEL_MIN` ([`Backends::wedge_particles`]), where it is set.
fn parallel_min_override() -> Result<Option<usize>> {
    match std::env::var("FRACSEAL_PARALLEL_MIN") {
        Ok(v) => v.trim().parse().map(Some).map_err(|_| {
            anyhow::anyhow!(
                "FRACSEAL_PARALLEL_MIN={v}: give a particle count (0 = always parallel)"
            )
        }),
        Err(_) => Ok(None),
    }
}

/// What a backend pair cannot run, refused before a results folder is touched (and by
/// `fracseal check --fluid`): a pressure test on the OpenFOAM fluid, whose generated case
/// fixes the inlet's boundary type for the whole run (the test switches a velocity inlet to a
/// pressure inlet).
pub fn refuse_unsupported(case: &crate::case::Case, fluid: FluidBackend) -> anyhow::Result<()> {
    anyhow::ensure!(
        !(case.pressure_test.enabled && fluid == FluidBackend::Openfoam),
        "`pressure_test.enabled`: the pressure test runs on the native fluid only (the OpenFOAM case's inlet keeps its boundary type for the whole run); run it with `--fluid native`"
    );
    Ok(())
}
