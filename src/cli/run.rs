//! `fracseal run CASE`: the main job. Builds the two backends, drives the one coupler until the
//! case's fracture volumes are injected, samples the sealing metrics, and writes the results
//! folder. Ctrl-C stops cleanly: the folder stays valid and its summary says "partial".

use anyhow::{bail, Context, Result};
use clap::ValueEnum;
use fracseal::analysis::plots::SideView;
use fracseal::analysis::sealing::SealingMonitor;
use fracseal::analysis::timeseries::Row;
use fracseal::case::Case;
use fracseal::coupling::Coupler;
use fracseal::fluid::native::{NativeFluid, NativeFluidSettings};
use fracseal::fluid::openfoam::OpenFoamFluid;
use fracseal::fluid::{FluidProperties, FluidSolver};
use fracseal::geometry::Mesh;
use fracseal::io::results::{ResultsFolder, Status};
use fracseal::particles::native::{NativeDem, NativeDemSettings};
use fracseal::particles::ParticleSolver;
use fracseal::Vec3;
use indicatif::{ProgressBar, ProgressStyle};
use serde_json::json;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Instant;

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum FluidBackend {
    Native,
    Openfoam,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ParticleBackend {
    Native,
    Liggghts,
}

pub struct RunArgs {
    pub case: PathBuf,
    pub out: Option<PathBuf>,
    pub fluid: FluidBackend,
    pub particles: ParticleBackend,
    pub overwrite: bool,
    pub quiet: bool,
}

/// Build the fluid backend of a case.
pub fn fluid_backend(
    case: &Case,
    source: &str,
    kind: FluidBackend,
    out: &Path,
) -> Result<Box<dyn FluidSolver>> {
    let mesh = Mesh::wedge(case);
    let props = FluidProperties {
        density: case.fluid.density,
        viscosity: case.fluid.viscosity,
        inlet_velocity: Vec3::new(case.inlet.velocity, 0.0, 0.0),
        gravity: Vec3::new(0.0, 0.0, -case.fluid.gravity),
    };
    match kind {
        FluidBackend::Native => Ok(Box::new(NativeFluid::new(
            mesh,
            props,
            NativeFluidSettings::default(),
        )?)),
        FluidBackend::Openfoam => Ok(Box::new(
            OpenFoamFluid::with_timeouts(
                case,
                source,
                out,
                fracseal::fluid::openfoam::Timeouts::uniform(case.external.timeout_s),
            )
            .context("starting the openfoam fluid backend")?,
        )),
    }
}

/// Build the particle backend of a case. LIGGGHTS runs in OUT/liggghts (inputs, meshes, log,
/// exchange files).
pub fn particle_backend(
    case: &Case,
    kind: ParticleBackend,
    out: &Path,
) -> Result<Box<dyn ParticleSolver>> {
    match kind {
        ParticleBackend::Native => Ok(Box::new(NativeDem::new(NativeDemSettings::from_case(
            case,
        ))?)),
        ParticleBackend::Liggghts => {
            let setup = fracseal::particles::liggghts::Setup::from_case(case)?;
            let solver = fracseal::particles::liggghts::LiggghtsSolver::start(
                &setup,
                &out.join("liggghts"),
                fracseal::particles::liggghts::Options {
                    timeout: std::time::Duration::from_secs_f64(case.external.timeout_s),
                    ..Default::default()
                },
            )
            .context("starting the liggghts particle backend (scripts/setup-liggghts.sh installs LIGGGHTS)")?;
            Ok(Box::new(solver))
        }
    }
}

/// A short, stable fingerprint of the resolved case (FNV-1a 64 of its TOML).
pub fn case_hash(case: &Case) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in case.to_toml().bytes() {
        h ^= b as u64;
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    format!("{h:016x}")
}

pub fn run(args: RunArgs) -> Result<()> {
    // Validate everything before anything is written.
    let case = Case::load(&args.case)?;
    let derived = case.derived();
    for w in &derived.warnings {
        eprintln!("warning: `{}`: {}", w.key, w.message);
    }
    let out = args.out.clone().unwrap_or_else(|| {
        PathBuf::from("results").join(
            args.case
                .file_stem()
                .map(|s| s.to_os_string())
                .unwrap_or_else(|| "run".into()),
        )
    });
    let source = std::fs::read_to_string(&args.case)
        .with_context(|| format!("reading {}", args.case.display()))?;
    let fluid_name = args
        .fluid
        .to_possible_value()
        .map(|v| v.get_name().to_string())
        .unwrap_or_default();
    let particle_name = args
        .particles
        .to_possible_value()
        .map(|v| v.get_name().to_string())
        .unwrap_or_default();
    let info = json!({
        "fluid_backend": fluid_name,
        "particle_backend": particle_name,
        "fracseal_version": env!("CARGO_PKG_VERSION"),
        "case_file": args.case,
        "case_hash": case_hash(&case),
        "dem_step_s": derived.dem_step_s,
        "dem_steps_per_coupling": derived.dem_steps_per_coupling,
        "cfd_step_s": case.time.cfd_step,
        "threads": rayon::current_num_threads(),
    });
    let mut results = ResultsFolder::create(&out, &case, args.overwrite, info)?;
    // The external backends write their cases inside the results folder.
    let started = Instant::now();
    let backends = fluid_backend(&case, &source, args.fluid, &out)
        .and_then(|f| Ok((f, particle_backend(&case, args.particles, &out)?)))
        .and_then(|(f, p)| Coupler::new(case.clone(), f, p))
        .and_then(|mut c| {
            let dp = c
                .initialise_fluid(20_000, 1e-6)
                .context("starting the single-phase flow")?;
            Ok((c, dp))
        });
    let (mut coupler, single_phase_dp) = match backends {
        Ok(b) => b,
        Err(e) => {
            results.finish(
                Status::Partial(format!("failed to start: {e:#}")),
                &case.sealing,
                None,
                json!({}),
                &case,
            )?;
            return Err(e).context(format!(
                "the run could not start; {} is marked partial",
                out.display()
            ));
        }
    };

    let stop = Arc::new(AtomicBool::new(false));
    {
        let stop = stop.clone();
        // A second handler cannot be installed in one process (tests call `run` once per process).
        let _ = ctrlc::set_handler(move || stop.store(true, Ordering::SeqCst));
    }
    let end_time = derived.end_time_s;
    let bar = if args.quiet {
        ProgressBar::hidden()
    } else {
        ProgressBar::new(1000)
    };
    bar.set_style(
        ProgressStyle::with_template("{bar:30} {msg} [{elapsed_precise} < {eta_precise}]")
            .expect("a valid template"),
    );
    let mut monitor = SealingMonitor::new(
        case.sealing,
        &case.fracture,
        case.inlet.velocity,
        case.particles.diameter,
    );
    let sample_every = (case.output.sample_interval / case.time.cfd_step)
        .round()
        .max(1.0) as u64;
    let vtk_every = if case.output.vtk_interval > 0.0 {
        (case.output.vtk_interval / case.time.cfd_step)
            .round()
            .max(1.0) as u64
    } else {
        u64::MAX
    };
    let n_views = case.output.side_views.max(1);
    let mut next_view = 1;
    let mut failure: Option<anyhow::Error> = None;
    let mut steps = 0u64;
    {
        let s = coupler.state();
        results.snapshot(
            0.0,
            &s.particles,
            s.mesh,
            &s.fields.void_fraction,
            s.velocity,
            s.pressure,
        )?;
    }
    while !coupler.finished() {
        if stop.load(Ordering::SeqCst) {
            break;
        }
        let rec = match coupler.step() {
            Ok(r) => r,
            Err(e) => {
                failure = Some(e);
                break;
            }
        };
        steps += 1;
        let last = coupler.finished();
        if steps % sample_every == 0 || last {
            // Means over the steps since the last row: the instantaneous pressure carries the
            // fluid's inertial answer to each step's change of void fraction.
            let means = coupler.take_window_means();
            let s = coupler.state();
            let seal = monitor.sample(rec.time, &s.particles);
            let mut row = Row {
                time_s: rec.time,
                injected_volumes: rec.injected_volumes,
                pressure_difference_pa: means.pressure_difference,
                inlet_flow_m3_s: means.inlet_flow,
                outlet_flow_m3_s: means.outlet_flow,
                cumulative_loss_m3: rec.cumulative_loss,
                particles_in_fracture: rec.particles_in_fracture,
                immobile: 0,
                closed_slices: 0,
                seal_start_m: f64::NAN,
                seal_front_m: f64::NAN,
                seal_porosity: f64::NAN,
                bridge: String::new(),
            };
            row.set_seal(&seal);
            results.record(row)?;
            let frac = rec.injected_volumes / case.time.fracture_volumes;
            bar.set_position((1000.0 * frac.min(1.0)) as u64);
            bar.set_message(format!(
                "{:.2}/{} V_frac, t = {:.4}/{:.4} s, {} particles, dp {:.3e} Pa",
                rec.injected_volumes,
                case.time.fracture_volumes,
                rec.time,
                end_time,
                rec.particles,
                rec.pressure_difference
            ));
            if frac >= next_view as f64 / n_views as f64 || last {
                results.add_side_view(SideView {
                    time_s: rec.time,
                    injected_volumes: rec.injected_volumes,
                    particles: (0..s.particles.len())
                        .map(|n| {
                            let (x, v) = (s.particles.position[n], s.particles.velocity[n]);
                            (
                                x.x,
                                x.z,
                                v.norm(),
                                v.norm()
                                    < case.sealing.immobile_speed_fraction * case.inlet.velocity,
                            )
                        })
                        .collect(),
                });
                next_view += 1;
            }
        }
        if steps % vtk_every == 0 || last {
            let s = coupler.state();
            results.snapshot(
                rec.time,
                &s.particles,
                s.mesh,
                &s.fields.void_fraction,
                s.velocity,
                s.pressure,
            )?;
        }
    }
    bar.finish_and_clear();
    let wall = started.elapsed().as_secs_f64();
    let rec = *coupler.last_record();
    let status = match (&failure, stop.load(Ordering::SeqCst)) {
        (Some(e), _) => Status::Partial(format!("failed: {e:#}")),
        (None, true) => Status::Partial("interrupted".into()),
        (None, false) => Status::Complete,
    };
    let extra = json!({
        "fluid_version": coupler.fluid().version(),
        "particle_version": coupler.particle_solver().version(),
        "fluid_exchange": coupler.fluid().exchange_timing().map(|t| t.to_json()),
        "particle_exchange": coupler.particle_solver().exchange_timing().map(|t| t.to_json()),
        "wall_time_s": wall,
        "coupling_steps": steps,
        "simulated_time_s": rec.time,
        "injected_volumes": rec.injected_volumes,
        "particles_created": rec.created,
        "particles_queued": rec.queued,
        "particles_removed": rec.removed,
        "particles_at_end": rec.particles,
        "wall_time_per_step_s": wall / steps.max(1) as f64,
    });
    let summary = results.finish(
        status.clone(),
        &case.sealing,
        Some(single_phase_dp),
        extra,
        &case,
    )?;
    if let Some(e) = failure {
        return Err(e).context(format!(
            "the run stopped; the results in {} are partial",
            out.display()
        ));
    }
    if !args.quiet {
        println!("{}", serde_json::to_string_pretty(&summary)?);
        println!("results: {}", out.display());
    }
    if status != Status::Complete {
        bail!("interrupted; the results in {} are partial", out.display());
    }
    Ok(())
}
