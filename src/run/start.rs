//! How a [`Run`] starts: a new run (the results folder, the backends, the single-phase
//! start-up) or a resume from the folder's checkpoint, which reads everything it goes on from
//! out of the checkpoint alone.

use super::backends::{Backends, FluidBackend, ParticleBackend};
use super::checkpoint::{self, Checkpointer};
use super::output::{self, Output};
use super::pressure_test::PressureTestRun;
use super::results::{ResultsFolder, Status};
use super::run_loop::Run;
use super::summary::{CaseChange, RunInfo};
use super::{case_hash, RunOutcome, RunSpec, StopToken};
use crate::analysis::sealing::SealingMonitor;
use crate::case::Case;
use crate::coupling::Coupler;
use anyhow::{ensure, Context, Result};
use std::time::Instant;

/// Fluid steps the single-phase start-up may take, and its relative tolerance.
const START_UP_STEPS: usize = 20_000;
const START_UP_TOLERANCE: f64 = 1e-6;

impl<'s> Run<'s> {
    /// A new run: the results folder, the backends, the single-phase start-up. `Err(outcome)`:
    /// stopped by a signal during the start-up (the folder says partial).
    pub(super) fn fresh(
        spec: &'s RunSpec,
        stop: &StopToken,
        info: RunInfo,
    ) -> Result<std::result::Result<Run<'s>, RunOutcome>> {
        let case = &spec.case;
        super::backends::refuse_unsupported(&spec.case, spec.fluid)?;
        let results =
            ResultsFolder::create(&spec.out, case, Some(&spec.case_file), spec.overwrite, info)?;
        results.log(&format!(
            "fracseal {} run of {} ({} fluid, {} particles, {})",
            version(),
            spec.case_file.display(),
            spec.fluid.name(),
            spec.particles.name(),
            threads_phrase()
        ))?;
        for w in &case.derived().warnings {
            results.log(&format!("warning: `{}`: {}", w.key, w.message))?;
        }
        if spec.fluid == FluidBackend::Openfoam {
            results.log("OpenFOAM's case and logs: openfoam/ (log.fracsealFoam)")?;
        }
        if spec.particles == ParticleBackend::Liggghts {
            results.log("LIGGGHTS's inputs and log: liggghts/ (log.liggghts)")?;
            if case.particles.sleep {
                let w = "warning: `particles.sleep`: LIGGGHTS does not sleep; this run computes every particle (its summary says sleep: false)";
                eprintln!("{w}");
                results.log(w)?;
            }
        }
        let started = Instant::now();
        // The external backends write their cases inside the results folder.
        let backends = Backends::new(spec.fluid, spec.particles, &spec.out);
        let source = spec.case_file.display().to_string();
        let begun = backends.coupler(case, &source).and_then(|mut c| {
            let dp = c
                .initialise_fluid_until(START_UP_STEPS, START_UP_TOLERANCE, &|| stop.is_stopped())
                .context("starting the single-phase flow")?;
            Ok((c, dp))
        });
        let (coupler, single_phase_dp) = match begun {
            Ok(b) => b,
            Err(e) => {
                let reason = if stop.is_stopped() {
                    format!("{} during the start-up", stop.reason())
                } else {
                    format!("failed to start: {e:#}")
                };
                results.log(&format!("partial: {reason}"))?;
                let summary = results.finish(
                    Status::Partial(reason.clone()),
                    &case.sealing,
                    None,
                    None,
                    case,
                )?;
                if stop.is_stopped() {
                    return Ok(Err(RunOutcome {
                        status: Status::Partial(reason),
                        summary,
                    }));
                }
                return Err(e).context(format!(
                    "the run could not start; {} is marked partial",
                    spec.out.display()
                ));
            }
        };
        results.log(&format!(
            "single-phase pressure difference {single_phase_dp:.6e} Pa; coupling starts"
        ))?;
        let mut checkpointer = checkpointer_for(spec, &coupler);
        if !checkpointer.enabled {
            results
                .log("checkpoints: these backends do not write them; this run cannot be resumed")?;
        }
        (checkpointer.single_phase_dp, checkpointer.started) = (single_phase_dp, started);
        let mut output = Output::new(results, case);
        output.initial_snapshot(&coupler.state())?;
        Ok(Ok(Run {
            spec,
            coupler,
            monitor: new_monitor(case),
            output,
            steps: 0,
            checkpointer,
            pending: false,
            test: PressureTestRun::of_case(case),
        }))
    }

    /// A run that goes on from its folder's checkpoint, with `info` and the record of the
    /// resumes before this one, which the checkpoint holds. The checkpoint is read and the
    /// coupler restored before the folder is touched, so a refused resume changes nothing.
    pub(super) fn resume(spec: &'s RunSpec, mut info: RunInfo) -> Result<Run<'s>> {
        let dir = &spec.out;
        super::backends::refuse_unsupported(&spec.case, spec.fluid)?;
        // One writer: before anything reads the checkpoint (a second resume at once is refused
        // here, with the first named) or a backend writes its case into the folder.
        let lock = crate::io::lock::FolderLock::acquire(dir)?;
        let ckpt = checkpoint::find(dir)?;
        let manifest = checkpoint::manifest(&ckpt)?;
        // The checkpoint is of the folder's case as it stands, with its own end volume where
        // this resume changes it.
        let folder_case = spec
            .case_before
            .clone()
            .unwrap_or_else(|| spec.case.clone());
        let hash = case_hash(&folder_case);
        ensure!(
            manifest.case_hash == hash,
            "the checkpoint in {} is of case {} but {}/case.toml is now case {hash}: the case was changed since; restore it or start a new run",
            dir.display(),
            manifest.case_hash,
            dir.display()
        );
        ensure!(
            (
                manifest.fluid_backend.as_str(),
                manifest.particle_backend.as_str()
            ) == (spec.fluid.name(), spec.particles.name()),
            "the checkpoint in {} is of a run with --fluid {} --particles {}; resume it with those",
            dir.display(),
            manifest.fluid_backend,
            manifest.particle_backend
        );
        let state = checkpoint::loop_state(&ckpt)?;
        let backends = Backends::new(spec.fluid, spec.particles, dir);
        let source = spec.case_file.display().to_string();
        let mut coupler = backends.coupler(&spec.case, &source)?;
        ensure!(
            coupler.checkpoints(),
            "the {} and {} backends cannot resume from checkpoints",
            spec.fluid.name(),
            spec.particles.name()
        );
        coupler
            .load_checkpoint(&ckpt)
            .with_context(|| format!("restoring the run from {}", ckpt.display()))?;
        let checkpoint::LoopState {
            steps,
            monitor,
            output,
            single_phase_dp,
            wall_time_s,
            case_file: _,
            mut resumed_at_steps,
            mut previous_end_fracture_volumes,
            mut changed_on_resume,
            pressure_test,
        } = state;
        // A test under way goes on; one switched on by this resume starts once the injection
        // is done (at once on a complete run, after its pending last step is sampled).
        let test = pressure_test.or_else(|| PressureTestRun::of_case(&spec.case));
        resumed_at_steps.push(steps);
        previous_end_fracture_volumes.extend(spec.end_before);
        for key in &spec.changed_keys {
            let value = |c: &Case| {
                let t: toml::Value = toml::from_str(&c.to_toml()).expect("a case reads back");
                key.split('.')
                    .try_fold(&t, |v, k| v.get(k))
                    .map_or_else(String::new, |v| v.to_string())
            };
            changed_on_resume.push(CaseChange {
                coupling_step: steps,
                key: key.clone(),
                from: value(&folder_case),
                to: value(&spec.case),
            });
        }
        (
            info.resumed_at_steps,
            info.previous_end_fracture_volumes,
            info.changed_on_resume,
        ) = (
            resumed_at_steps,
            previous_end_fracture_volumes,
            changed_on_resume,
        );
        if spec.case_before.is_some() {
            // Nothing was refused: from here on the folder is of the changed case.
            crate::io::write_atomic(&dir.join("case.toml"), spec.case.to_toml().as_bytes())?;
        }
        let output::OutputState {
            folder,
            immobile,
            next_view,
        } = output;
        let results = ResultsFolder::reopen(dir, info, folder, lock)?;
        results.log(&format!(
            "fracseal {} resumed the run from its checkpoint at coupling step {steps} (t = {:.6e} s, {:.4} fracture volumes; {} fluid, {} particles, {})",
            version(),
            manifest.time_s,
            manifest.injected_fracture_volumes,
            spec.fluid.name(),
            spec.particles.name(),
            threads_phrase()
        ))?;
        if let Some(end) = spec.end_before {
            results.log(&format!(
                "the end volume is now {} fracture volumes (was {end}; case.toml changed with it)",
                spec.case.time.fracture_volumes
            ))?;
        }
        for key in &spec.changed_keys {
            results.log(&format!(
                "`{key}` changed on this resume (case.toml changed with it; summary: changed_on_resume)"
            ))?;
        }
        let mut output = Output::resume(results, &spec.case, immobile, next_view);
        if spec.end_before.is_some() {
            output.respace_side_views(manifest.injected_fracture_volumes);
        }
        let mut checkpointer = checkpointer_for(spec, &coupler);
        checkpointer.single_phase_dp = single_phase_dp;
        checkpointer.wall_before = wall_time_s;
        Ok(Run {
            spec,
            coupler,
            monitor,
            output,
            steps,
            checkpointer,
            pending: manifest.final_step,
            test,
        })
    }
}

fn checkpointer_for(spec: &RunSpec, coupler: &Coupler) -> Checkpointer {
    Checkpointer::new(
        &spec.out,
        spec.case.output.checkpoint_interval,
        case_hash(&spec.case),
        (spec.fluid.name(), spec.particles.name()),
        coupler.checkpoints(),
    )
}

fn new_monitor(case: &Case) -> SealingMonitor {
    SealingMonitor::new(
        case.sealing,
        &case.fracture,
        case.inlet.velocity,
        case.particles.median_diameter(),
    )
}

/// The version and, when built from a checkout, the commit (a run resumed by another build
/// says so in its run.log: each part of the run names the build that ran it).
fn version() -> String {
    match option_env!("FRACSEAL_GIT_COMMIT") {
        Some(c) => {
            let (hash, dirty) = c.split_once('-').map_or((c, ""), |(h, _)| (h, "-dirty"));
            let short = &hash[..hash.len().min(12)];
            format!("{} (commit {short}{dirty})", env!("CARGO_PKG_VERSION"))
        }
        None => env!("CARGO_PKG_VERSION").to_string(),
    }
}

/// "1 thread" or "N threads": the pool the run's log names.
fn threads_phrase() -> String {
    match rayon::current_num_threads() {
        1 => "1 thread".to_string(),
        n => format!("{n} threads"),
    }
}
