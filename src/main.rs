//! The `fracseal` command line.

use anyhow::Result;
use clap::{Parser, Subcommand};
use std::path::PathBuf;
use std::process::ExitCode;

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
    },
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
    },
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result: Result<()> = match cli.command {
        Command::Check { case, json } => cli::check::run(&case, json),
        Command::Compare { runs, figure, json } => cli::compare::run(&runs, &figure, json),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}
