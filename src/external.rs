//! What every external program fracseal drives (fracsealFoam, LIGGGHTS) shares when it is
//! started.

use std::os::unix::process::CommandExt as _;
use std::process::Command;

/// The program leaves when fracseal says so (its end command, or the end of its stdin), never
/// on a signal meant for the run: in a process group of its own, Ctrl-C and a closed terminal
/// do not reach it, and it ignores SIGINT, SIGTERM and SIGHUP (a batch system's time limit
/// signals every process of the job), so that the run it belongs to can still write its
/// checkpoint through it. fracseal kills it if fracseal itself goes.
pub fn shield_from_run_signals(command: &mut Command) {
    command.process_group(0);
    // SAFETY: between fork and exec only signal(2), which is async-signal-safe.
    unsafe {
        command.pre_exec(|| {
            for sig in [libc::SIGINT, libc::SIGTERM, libc::SIGHUP] {
                libc::signal(sig, libc::SIG_IGN);
            }
            Ok(())
        });
    }
}
