//! `fracseal run CASE` and `fracseal run --resume DIR`: parse, call the library's run loop
//! ([`fracseal::run`]), print.
//!
//! stdout carries the summary JSON alone (nothing with `--quiet`); the results folder's path
//! and warnings go to stderr. A run stopped by a signal exits 128 + the signal's number.

use super::Exit;
use anyhow::Result;
use fracseal::run::{self, FluidBackend, ParticleBackend, Progress, RunSpec, Status, StopToken};
use std::path::PathBuf;

#[derive(clap::Args)]
pub struct RunArgs {
    /// The case file (TOML).
    #[arg(required_unless_present = "resume")]
    pub case: Option<PathBuf>,
    /// Results folder [default: results/<case name>].
    #[arg(long, conflicts_with = "resume")]
    pub out: Option<PathBuf>,
    /// Go on with the run in this results folder from its last checkpoint (written every
    /// output.checkpoint_interval seconds and when a signal stops the run). The case and the
    /// backends are the folder's; the outputs are cut back to the checkpoint.
    #[arg(long, value_name = "DIR", conflicts_with_all = ["case", "fluid", "particles", "overwrite"])]
    pub resume: Option<PathBuf>,
    /// With --resume: run on to this end volume (injected fracture volumes) instead of the
    /// case's time.fracture_volumes. A complete run goes on from its final checkpoint; the
    /// result equals a run given this end from the start (its side views apart), and the
    /// folder's case.toml takes the new value.
    #[arg(long, value_name = "V", requires = "resume")]
    pub fracture_volumes: Option<f64>,
    /// Fluid backend.
    #[arg(long, value_parser = super::backends::fluid(), default_value = "native")]
    pub fluid: FluidBackend,
    /// Particle backend.
    #[arg(long, value_parser = super::backends::particles(), default_value = "native")]
    pub particles: ParticleBackend,
    /// Replace the results folder if fracseal made it (never the case file's, the current
    /// or the home folder).
    #[arg(long)]
    pub overwrite: bool,
    /// Worker threads, at most the CPUs available [default: all cores].
    #[arg(long)]
    pub threads: Option<usize>,
    /// No progress bar and nothing on stdout (the summary is in the results folder).
    #[arg(long, short)]
    pub quiet: bool,
    /// Set one case key over the file (repeatable), checked like the file's own keys and
    /// kept in the resolved case: `--set particles.friction=0.4`. With --resume, only the
    /// sleep keys (`particles.sleep`, `sleep_speed`, `sleep_time`, `wake_tolerance`,
    /// `wake_fluid_tolerance`, `sleep_near_limit`) and the pressure test's: a branch of the
    /// run from its checkpoint.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<fracseal::case::Override>,
}

pub fn run(args: RunArgs, stop: &StopToken) -> Result<Exit> {
    // clap's `requires` does not fire beside the positional case file: checked here, or the
    // value was silently ignored.
    if let (Some(v), None) = (args.fracture_volumes, &args.resume) {
        anyhow::bail!(
            "--fracture-volumes {v} goes with --resume DIR (to run a run on); a new run takes its end from the case: --set time.fracture_volumes={v}"
        );
    }
    let mut spec = match (&args.resume, &args.case) {
        (Some(dir), _) => RunSpec::resume_changing(dir, args.fracture_volumes, &args.set)?,
        (None, Some(case)) => {
            let out = args.out.clone().unwrap_or_else(|| run::default_out(case));
            let mut spec = RunSpec::load_with(case, &out, &args.set)?;
            (spec.fluid, spec.particles) = (args.fluid, args.particles);
            spec.overwrite = args.overwrite;
            spec
        }
        (None, None) => anyhow::bail!("give a case file, or --resume DIR"),
    };
    spec.threads = args.threads;
    let out = spec.out.clone();
    for w in &spec.case.derived().warnings {
        eprintln!("warning: `{}`: {}", w.key, w.message);
    }
    let mut progress = Progress::new(&spec.case, args.quiet);
    let outcome = run::run(&spec, stop, &mut [&mut progress])?;
    if !args.quiet {
        super::print_json(&outcome.summary)?;
    }
    eprintln!("results: {}", out.display());
    match outcome.status {
        Status::Complete => Ok(Exit::Success),
        Status::Partial(reason) => {
            eprintln!(
                "error: {reason}; the results in {} are partial",
                out.display()
            );
            Ok(stop.signal().map_or(Exit::Failure, Exit::Signal))
        }
    }
}
