//! `fracseal sweep SWEEP --out DIR`: run a sweep file's points locally, N at a time, and
//! write its tables (the library's [`fracseal::sweep`]).
//!
//! stderr carries one line per finished run and the bars (nothing with `--quiet`); stdout the
//! points' sealing probabilities and the regime table's verdicts at the end. A sweep stopped
//! by a signal exits 128 + the signal's number; one with a partial run exits 1. Running the
//! same command again resumes it.

use super::Exit;
use anyhow::{Context, Result};
use fracseal::case::Override;
use fracseal::run::{FluidBackend, ParticleBackend, StopToken};
use fracseal::sweep::{self, LocalOptions, Sweep};
use std::path::{Path, PathBuf};

#[derive(clap::Args)]
#[command(args_conflicts_with_subcommands = true, subcommand_negates_reqs = true)]
pub struct SweepArgs {
    #[command(subcommand)]
    pub command: Option<SweepCommand>,
    /// The sweep file (TOML; docs/sweeps.md).
    #[arg(required = true)]
    pub sweep: Option<PathBuf>,
    /// The sweep folder: runs/, cases/, logs/, sweep.csv, points.csv, regime.csv, figures/,
    /// report.html. An existing sweep folder is resumed.
    #[arg(long, required = true)]
    pub out: Option<PathBuf>,
    /// Runs at a time [default: the CPUs / --threads].
    #[arg(long)]
    pub jobs: Option<usize>,
    /// Worker threads per run; --jobs x --threads may not exceed the CPUs.
    #[arg(long, default_value_t = 1)]
    pub threads: usize,
    /// Fluid backend of every run.
    #[arg(long, value_parser = super::backends::fluid(), default_value = "native")]
    pub fluid: FluidBackend,
    /// Particle backend of every run.
    #[arg(long, value_parser = super::backends::particles(), default_value = "native")]
    pub particles: ParticleBackend,
    /// Start the sweep folder again: remove it whole (only a folder fracseal made).
    #[arg(long)]
    pub overwrite: bool,
    /// No bars, no per-run lines and no tables on stdout.
    #[arg(long, short)]
    pub quiet: bool,
    /// Set one case key in every point (repeatable, after the sweep file's [set]):
    /// `--set time.fracture_volumes=2`. It may not set a varied key or injection.seed.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<Override>,
    /// Run nothing: write the sweep into --out as a SLURM job array (sweep.slurm, one task per
    /// run, --threads CPUs each), to submit with `sbatch sweep.slurm` and gather with
    /// `fracseal sweep collect`.
    #[arg(long, value_enum, value_name = "KIND")]
    pub emit: Option<Emit>,
    /// With --emit slurm: each task's time limit (SLURM's --time). Default: from the longest
    /// run's wall-time estimate on --threads (`fracseal check`'s), doubled, plus 10 minutes.
    #[arg(long, requires = "emit")]
    pub time: Option<String>,
}

/// What `--emit` writes.
#[derive(Debug, Clone, Copy, clap::ValueEnum)]
pub enum Emit {
    /// A SLURM job array.
    Slurm,
}

#[derive(clap::Subcommand)]
pub enum SweepCommand {
    /// Gather the finished runs of a sweep folder (one this machine ran, or one whose
    /// runs/<run>/ folders were made elsewhere, e.g. by a SLURM array, and copied in) into
    /// sweep.csv, points.csv, regime.csv, figures/ and report.html. Runs that are not
    /// complete are listed and left out of the statistics.
    Collect {
        /// The sweep folder (it holds sweep.json).
        dir: PathBuf,
        /// Print nothing but errors.
        #[arg(long, short)]
        quiet: bool,
    },
}

pub fn run(args: SweepArgs, stop: &StopToken) -> Result<Exit> {
    if let Some(SweepCommand::Collect { dir, quiet }) = &args.command {
        return collect(dir, *quiet);
    }
    let (Some(file), Some(out)) = (&args.sweep, &args.out) else {
        anyhow::bail!(
            "fracseal sweep needs a sweep file and --out DIR (or: fracseal sweep collect DIR)"
        );
    };
    run_sweep(&args, file, out, stop)
}

fn collect(dir: &Path, quiet: bool) -> Result<Exit> {
    anyhow::ensure!(
        dir.is_dir(),
        "{} is not a folder: give a sweep folder (fracseal sweep FILE --out DIR made it)",
        dir.display()
    );
    if let Some(h) = sweep::local::running_sweep(dir) {
        anyhow::bail!(
            "a sweep is running in {}: {}; it writes the tables, figures and report when it ends",
            dir.display(),
            h.describe()
        );
    }
    // One writer: the tables are written under the folder's lock.
    let _lock = fracseal::io::lock::FolderLock::acquire(dir)?;
    let (c, figures) = sweep::write_outputs(dir, None)?;
    let incomplete: Vec<&sweep::collect::RunRow> =
        c.runs.iter().filter(|r| !r.complete()).collect();
    if !quiet {
        print_tables(&c)?;
        for r in &incomplete {
            eprintln!(
                "left out: {} ({}{})",
                r.name,
                r.status,
                r.reason
                    .as_ref()
                    .map(|x| format!(": {x}"))
                    .unwrap_or_default()
            );
        }
        eprintln!(
            "collected {} of {} runs ({} not complete, left out); wrote {d}/sweep.csv, points.csv, regime.csv, {} figures in figures/ and report.html",
            c.runs.len() - incomplete.len(),
            c.runs.len(),
            incomplete.len(),
            figures.iter().filter(|f| f.missing.is_none()).count(),
            d = dir.display(),
        );
    }
    Ok(Exit::Success)
}

fn print_tables(c: &sweep::Collected) -> Result<()> {
    outln!("point                                sealed  probability  95 % Wilson");
    for (i, p) in c.manifest.points.iter().enumerate() {
        let (k, n, (lo, hi)) = c.sealing(i);
        let prob = if n > 0 { k as f64 / n as f64 } else { f64::NAN };
        outln!(
            "{:<36} {k:>2}/{n:<3}  {prob:>11.2}  [{lo:.3}, {hi:.3}]",
            p.name
        );
    }
    outln!();
    outln!("regime (paper's finding: agrees?)");
    for r in c.regimes() {
        outln!(
            "{:<36} {:<20} {:<10} {}{}",
            r.point,
            r.regime,
            r.agrees,
            r.paper,
            if r.note.is_empty() {
                String::new()
            } else {
                format!(" ({})", r.note)
            }
        );
    }
    Ok(())
}

/// Each array task's time limit from the longest run's estimate (one measurement, on the base
/// case's wedge, where no cost model is saved), three times that for an external pair.
fn task_time_limit(sweep: &Sweep, threads: usize, args: &SweepArgs) -> Result<String> {
    use fracseal::run::cost::{human, job_time_limit};
    let model = fracseal::run::bench::cost_model_here(&sweep.base_case, threads, "sweep")?;
    let high = sweep
        .runs()
        .filter_map(|(_, r)| model.estimate(&r.case, threads))
        .map(|e| e.high_s)
        .fold(0.0, f64::max);
    let external = args.fluid != fracseal::run::FluidBackend::Native
        || args.particles != fracseal::run::ParticleBackend::Native;
    let t = job_time_limit(high, external, 300);
    if !args.quiet {
        eprintln!(
            "sweep: --time {t} a task: twice the longest run's estimated high end ({}{}) plus 10 minutes",
            human(high),
            if external { ", times 3 for the external pair" } else { "" }
        );
    }
    Ok(t)
}

fn run_sweep(args: &SweepArgs, file: &Path, out: &Path, stop: &StopToken) -> Result<Exit> {
    let sweep = Sweep::load(file, &args.set)?;
    let cpus = std::thread::available_parallelism().map_or(1, |n| n.get());
    let threads = args.threads;
    let jobs = args.jobs.unwrap_or((cpus / threads.max(1)).max(1));
    let runs = sweep.runs().count();
    if !args.quiet {
        // Only what this call does: an emitted array runs nothing here.
        let how = match args.emit {
            Some(Emit::Slurm) => format!("a SLURM array on {threads} thread(s) a task"),
            None => format!("{jobs} at a time on {threads} thread(s) each"),
        };
        let seeds = if sweep
            .points
            .iter()
            .all(|p| p.runs.len() == sweep.seeds.len())
        {
            format!("x {} seeds ", sweep.seeds.len())
        } else {
            "with their seeds ([[at]]) ".to_string()
        };
        eprintln!(
            "sweep {}: {} points {seeds}= {runs} runs ({}), {how}",
            file.display(),
            sweep.points.len(),
            sweep.mode.name()
        );
    }
    let opts = LocalOptions {
        jobs,
        threads,
        fluid: args.fluid,
        particles: args.particles,
        overwrite: args.overwrite,
        quiet: args.quiet,
        exe: std::env::current_exe().context("finding the fracseal binary")?,
    };
    if let Some(Emit::Slurm) = args.emit {
        let time_limit = match &args.time {
            Some(t) => t.clone(),
            None => task_time_limit(&sweep, threads, args)?,
        };
        let slurm = sweep::SlurmOptions {
            time_limit,
            warning_s: 120,
        };
        let script = sweep::emit_slurm(&sweep, out, &opts, &slurm)?;
        if !args.quiet {
            outln!(
                "{}: a job array of {runs} tasks; submit with `cd {} && sbatch sweep.slurm`, then `fracseal sweep collect {}`",
                script.display(),
                out.display(),
                out.display()
            );
        }
        return Ok(Exit::Success);
    }
    let outcome = sweep::run_local(&sweep, out, &opts, stop)?;
    if !args.quiet {
        if let Some(c) = &outcome.collected {
            print_tables(c)?;
        }
        eprintln!(
            "tables: {0}/sweep.csv, {0}/points.csv, {0}/regime.csv; figures: {0}/figures/; report: {0}/report.html",
            out.display()
        );
    }
    if let Some(reason) = &outcome.stopped {
        eprintln!(
            "sweep {reason}: {} runs complete, {} partial, {} not started; run the same command again to resume",
            outcome.skipped + outcome.completed,
            outcome.failed.len(),
            outcome.not_started
        );
        return Ok(stop.signal().map_or(Exit::Failure, Exit::Signal));
    }
    if !outcome.failed.is_empty() {
        eprintln!(
            "error: {} runs ended partial ({}); see their run.log and {}/logs/; run the same command again to retry them",
            outcome.failed.len(),
            outcome.failed.join(", "),
            out.display()
        );
        return Ok(Exit::Failure);
    }
    Ok(Exit::Success)
}
