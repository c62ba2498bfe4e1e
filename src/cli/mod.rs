//! One module per subcommand: each parses nothing (main.rs does), calls the library and
//! prints. Output to stdout goes through [`outln!`] / [`out!`], which return an error instead
//! of panicking when stdout is a closed pipe (`fracseal check CASE | head -1`); main.rs ends
//! such a run quietly.

/// `println!` to stdout that returns an I/O error (a closed pipe) instead of panicking.
macro_rules! outln {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        writeln!(std::io::stdout().lock(), $($arg)*)?
    }};
}

/// `print!` to stdout that returns an I/O error instead of panicking.
#[allow(unused_macros)]
macro_rules! out {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        write!(std::io::stdout().lock(), $($arg)*)?
    }};
}

pub mod backends;
pub mod bench;
pub mod bench_energy;
pub mod bench_run;
pub mod check;
pub mod compare;
pub mod explain;
pub mod generate;
pub mod man;
pub mod run;
pub mod sweep;
pub mod validate;

/// How the process ends.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Exit {
    Success,
    Failure,
    /// Stopped by this signal: exit 128 + its number (130 SIGINT, 143 SIGTERM, 129 SIGHUP).
    Signal(i32),
}

/// Pretty JSON on stdout.
pub fn print_json(v: &serde_json::Value) -> anyhow::Result<()> {
    outln!("{}", serde_json::to_string_pretty(v)?);
    Ok(())
}

/// Is this error (anywhere in its chain) a write to a closed pipe?
pub fn is_broken_pipe(e: &anyhow::Error) -> bool {
    e.chain().any(|c| {
        c.downcast_ref::<std::io::Error>()
            .is_some_and(|io| io.kind() == std::io::ErrorKind::BrokenPipe)
    })
}
