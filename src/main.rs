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
    /// Write the external programs' cases of a case file: DIR/openfoam/ (OpenFOAM v1912).
    Generate {
        /// The case file (TOML).
        case: PathBuf,
        /// The folder to write into.
        #[arg(long)]
        out: PathBuf,
    },
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result: Result<()> = match cli.command {
        Command::Check { case, json } => cli::check::run(&case, json),
        Command::Generate { case, out } => cli::generate::run(&case, &out),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}
