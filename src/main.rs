//! The `fracseal` command line.

use anyhow::Result;
use clap::{CommandFactory, Parser, Subcommand};
use cli::Exit;
use fracseal::run::StopToken;
use std::io::Write as _;
use std::path::PathBuf;
use std::process::ExitCode;

#[macro_use]
mod cli;

/// Unresolved CFD-DEM of lost-circulation material sealing a drilling fracture.
#[derive(Parser)]
#[command(name = "fracseal", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Read a case file, validate it, and print the resolved case and derived quantities.
    Check {
        /// The case file (TOML).
        case: PathBuf,
        /// Print the resolved case and derived quantities as JSON.
        #[arg(long)]
        json: bool,
        /// Set one case key over the file (repeatable), checked like the file's own keys:
        /// `--set particles.friction=0.4`.
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<fracseal::case::Override>,
        /// Threads the wall-time estimate is for (as `run --threads`) [default: all cores].
        #[arg(long, value_parser = clap::value_parser!(u64).range(1..=4096))]
        threads: Option<u64>,
        /// Also check that the external programs these backends need are here (the job
        /// scripts do, before they start): `--fluid openfoam` the fracsealFoam solver,
        /// `--particles liggghts` LIGGGHTS. Exits non-zero naming what is missing.
        #[arg(long, value_parser = cli::backends::fluid())]
        fluid: Option<fracseal::run::FluidBackend>,
        /// See --fluid.
        #[arg(long, value_parser = cli::backends::particles())]
        particles: Option<fracseal::run::ParticleBackend>,
        /// Skip the wall-time estimate (and the few seconds it measures where no cost model
        /// is saved).
        #[arg(long)]
        no_estimate: bool,
    },
    /// Write the external programs' cases of a case file (DIR/openfoam/, DIR/liggghts/) and a
    /// SLURM job that runs it (DIR/job.slurm, DIR/manifest.toml).
    Generate(cli::generate::GenerateArgs),
    /// Compare results folders: sealing metrics side by side, differences over time against
    /// the first, the spread over all (e.g. several seeds), and an overlay figure.
    Compare {
        /// Two or more results folders (written by `fracseal run`).
        #[arg(required = true, num_args = 2..)]
        runs: Vec<PathBuf>,
        /// Where to write the overlay figure (SVG).
        #[arg(long, default_value = "compare.svg")]
        figure: PathBuf,
        /// Print the comparison as JSON.
        #[arg(long)]
        json: bool,
        /// Compare runs that are not complete (running or partial) as they are.
        #[arg(long)]
        allow_partial: bool,
        /// A case key the runs differ in on purpose (repeatable), e.g. `--vary
        /// particles.friction --vary injection.seed`; any other difference is refused.
        #[arg(long, value_name = "KEY")]
        vary: Vec<String>,
        /// Compare runs of any cases, whatever they differ in.
        #[arg(long)]
        any_case: bool,
        /// Replace the figure file even if fracseal compare did not write it.
        #[arg(long)]
        overwrite: bool,
    },
    /// Run a case: inject LCM slurry into the fracture until the case's fracture volumes are
    /// injected, and write the results folder (time series, summary, VTK, figures).
    Run(cli::run::RunArgs),
    /// Run a sweep file's points (the paper's one-at-a-time sweeps, or a grid) with seeds,
    /// N runs at a time, and write sweep.csv, points.csv (sealing probabilities with 95 %
    /// Wilson intervals), regime.csv (each point against the paper), figures/ and report.html.
    /// Resumes a sweep folder; `sweep collect DIR` gathers runs made elsewhere.
    Sweep(cli::sweep::SweepArgs),
    /// The paper's validation: single-sphere settling and the Ergun packed bed. Prints the
    /// tables and writes CSV and SVG figures into --out.
    Validate(cli::validate::ValidateArgs),
    /// Benchmarks: print timings, not pass/fail.
    Bench {
        #[command(subcommand)]
        what: BenchWhat,
    },
    /// What each output of a run means: every column of timeseries.csv, key of summary.json
    /// and VTK array, with its unit; one output or case key by name (`fracseal explain
    /// fluid.viscosity`: unit, default, checked range); every case key with --cases.
    Explain {
        /// One output's or case key's name (e.g. seal_depth_m, particles.friction); all
        /// outputs without.
        name: Option<String>,
        /// Print the Markdown table of the outputs (docs/outputs.md), or with --cases of the case keys (docs/case-keys.md).
        #[arg(long)]
        markdown: bool,
        /// Every case key (unit, default, meaning) instead of the outputs.
        #[arg(long, conflicts_with = "name")]
        cases: bool,
    },
    /// Print a shell completion script (e.g. `fracseal completions bash > /etc/bash_completion.d/fracseal`).
    Completions {
        /// The shell.
        shell: clap_complete::Shell,
    },
    /// Print the man page (roff) of fracseal or of one command (`fracseal man run | man -l -`),
    /// or write every page into a folder (`fracseal man --dir /usr/local/share/man/man1`).
    Man {
        /// The command whose page to print (`run`, `bench run`...); fracseal's own without.
        #[arg(num_args = 0..=2)]
        command: Vec<String>,
        /// Write fracseal.1 and one page per command (fracseal-run.1, fracseal-bench-run.1...)
        /// into this folder.
        #[arg(long, value_name = "DIR", conflicts_with = "command")]
        dir: Option<PathBuf>,
    },
}

#[derive(Subcommand)]
enum BenchWhat {
    /// The native DEM on a dense packing in the default wedge, on 1 thread and on all threads.
    Dem(cli::bench::DemBenchArgs),
    /// The LIGGGHTS backend's exchange overhead: per coupling step, the time spent writing
    /// the coupling data, in the handshake and reading the state, against LIGGGHTS's own loop,
    /// on a packed bed in the baseline wedge (native fluid), without and with insertions.
    Exchange(cli::bench::ExchangeBenchArgs),
    /// The coupled native run on a dense bed in the baseline wedge with flow: particle-steps
    /// per second, wall time per coupling step, contacts, and the share of each phase, on 1
    /// thread and on all threads.
    Run(cli::bench_run::RunBenchArgs),
    /// The energy balance of the DEM step on a run's state: from its checkpoint, the same
    /// coupling steps at each --dem-step with the contact energy ledger (work, dissipation,
    /// elastic energy, the integration's residual, the largest overlaps).
    Energy(cli::bench_energy::EnergyBenchArgs),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let stop = StopToken::new();
    // Only `run` and `sweep` watch the token (they stop at the next step with a true results
    // folder); every other command keeps the default, so a signal ends it at once instead of
    // being swallowed.
    // A run ends at once on a signal that comes more than REPEAT_GRACE_S after the first; a
    // sweep never does: it passes every signal on to its runs and waits for them.
    if matches!(cli.command, Command::Run(_) | Command::Sweep(_)) {
        let force = matches!(cli.command, Command::Run(_));
        if let Err(e) = stop.install_signal_handlers(force) {
            eprintln!("error: installing the signal handlers: {e:#}");
            return ExitCode::FAILURE;
        }
    }
    let result = dispatch(cli, &stop);
    match result {
        Ok(Exit::Success) => ExitCode::SUCCESS,
        Ok(Exit::Failure) => ExitCode::FAILURE,
        Ok(Exit::Signal(s)) => ExitCode::from((128 + s).clamp(0, 255) as u8),
        // A closed pipe on stdout (`fracseal check CASE | head -1`): the reader has what it
        // wanted.
        Err(e) if cli::is_broken_pipe(&e) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            match stop.signal() {
                Some(s) => ExitCode::from((128 + s).clamp(0, 255) as u8),
                None => ExitCode::FAILURE,
            }
        }
    }
}

fn dispatch(cli: Cli, stop: &StopToken) -> Result<Exit> {
    let done = |r: Result<()>| r.map(|_| Exit::Success);
    match cli.command {
        Command::Check {
            case,
            json,
            set,
            threads,
            fluid,
            particles,
            no_estimate,
        } => done(
            cli::check::programs(fluid, particles)
                .and_then(|()| cli::check::backends(&case, &set, fluid))
                .and_then(|()| {
                    cli::check::run(&case, &set, json, !no_estimate, threads.map(|t| t as usize))
                }),
        ),
        Command::Generate(args) => done(cli::generate::run(&args)),
        Command::Compare {
            runs,
            figure,
            json,
            allow_partial,
            vary,
            any_case,
            overwrite,
        } => done(cli::compare::run(
            &runs,
            &figure,
            json,
            &cli::compare::Honesty {
                allow_partial,
                vary,
                any_case,
                overwrite,
            },
        )),
        Command::Run(args) => cli::run::run(args, stop),
        Command::Sweep(args) => cli::sweep::run(args, stop),
        Command::Validate(args) => done(cli::validate::run(args)),
        Command::Bench {
            what: BenchWhat::Dem(args),
        } => done(cli::bench::run_dem(&args)),
        Command::Bench {
            what: BenchWhat::Exchange(args),
        } => done(cli::bench::run_exchange(&args)),
        Command::Bench {
            what: BenchWhat::Run(args),
        } => done(cli::bench_run::run(&args)),
        Command::Bench {
            what: BenchWhat::Energy(args),
        } => done(cli::bench_energy::run(&args)),
        Command::Explain {
            name,
            markdown,
            cases,
        } => done(cli::explain::run(name.as_deref(), markdown, cases)),
        Command::Completions { shell } => {
            let mut out = Vec::new();
            clap_complete::generate(shell, &mut Cli::command(), "fracseal", &mut out);
            std::io::stdout().write_all(&out)?;
            Ok(Exit::Success)
        }
        Command::Man { command, dir } => {
            let pages = cli::man::pages(Cli::command())?;
            match dir {
                Some(dir) => {
                    for (name, roff) in &pages {
                        fracseal::io::write_atomic(&dir.join(format!("{name}.1")), roff)?;
                    }
                    eprintln!("wrote {} man pages into {}", pages.len(), dir.display());
                }
                None => {
                    let name = std::iter::once("fracseal".to_string())
                        .chain(command.iter().cloned())
                        .collect::<Vec<_>>()
                        .join("-");
                    let Some((_, roff)) = pages.iter().find(|(n, _)| *n == name) else {
                        anyhow::bail!(
                            "no command `{}`: the pages are {}",
                            command.join(" "),
                            pages
                                .iter()
                                .map(|(n, _)| n.as_str())
                                .collect::<Vec<_>>()
                                .join(", ")
                        );
                    };
                    std::io::stdout().write_all(roff)?;
                }
            }
            Ok(Exit::Success)
        }
    }
}
