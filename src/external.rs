//! What every external program fracseal drives (fracsealFoam, LIGGGHTS) shares when it is
//! started.

use std::os::unix::process::CommandExt as _;
use std::process::Command;
use std::time::{Duration, Instant};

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

/// The environment variable that names the MPI launcher (a program and its options).
pub const MPI_LAUNCHER_ENV: &str = "FRACSEAL_MPIRUN";

/// The MPI launcher: `$FRACSEAL_MPIRUN` split at whitespace (a program and its options, e.g.
/// `srun --mpi=pmix --cpus-per-task=1 --input=0`, which `fracseal generate`'s job.slurm exports under
/// SLURM), else `mpirun`.
pub fn mpi_launcher() -> Vec<String> {
    launcher_words(std::env::var(MPI_LAUNCHER_ENV).ok().as_deref())
}

fn launcher_words(value: Option<&str>) -> Vec<String> {
    let words: Vec<String> = value
        .unwrap_or("")
        .split_whitespace()
        .map(String::from)
        .collect();
    if words.is_empty() {
        vec!["mpirun".into()]
    } else {
        words
    }
}

/// The launch of `program` on `processes` MPI ranks with `launcher` (see [`mpi_launcher`]):
/// the launcher's words, `-n N` (the rank count of mpirun, mpiexec and srun alike), and,
/// where the launcher is mpirun/mpiexec and N exceeds `cpus`, OpenMPI's `--oversubscribe`
/// (srun places its tasks in the job's allocation and takes no such flag). Returns the
/// program to start and its arguments, `program` last.
pub fn mpi_argv(
    launcher: &[String],
    processes: usize,
    cpus: usize,
    program: &str,
) -> (String, Vec<String>) {
    let (first, options) = launcher.split_first().expect("a launcher has a program");
    let mut args: Vec<String> = options.to_vec();
    args.push("-n".into());
    args.push(processes.to_string());
    let name = std::path::Path::new(first)
        .file_name()
        .map_or("", |n| n.to_str().unwrap_or(""));
    if processes > cpus && matches!(name, "mpirun" | "mpiexec" | "orterun") {
        args.push("--oversubscribe".into());
    }
    args.push(program.into());
    (first.clone(), args)
}

/// OpenMPI's mpirun refuses to start as root unless two environment variables allow it, and
/// its refusal names only the first. Before starting `processes` ranks for the case key
/// `key`: an error naming both, where that refusal would come (fracseal leaves the choice to
/// the user, docs/clusters.md).
pub fn check_mpi_as_root(key: &str, processes: usize) -> anyhow::Result<()> {
    let launcher = mpi_launcher();
    let name = std::path::Path::new(&launcher[0])
        .file_name()
        .map_or(String::new(), |n| n.to_string_lossy().into_owned());
    let allowed = |v: &str| std::env::var(v).is_ok_and(|x| !x.is_empty() && x != "0");
    // SAFETY: geteuid has no preconditions.
    let root = unsafe { libc::geteuid() } == 0;
    if processes > 1
        && root
        && matches!(name.as_str(), "mpirun" | "mpiexec" | "orterun")
        && !(allowed("OMPI_ALLOW_RUN_AS_ROOT") && allowed("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM"))
    {
        anyhow::bail!(
            "`{key}` = {processes}: OpenMPI's {name} refuses to run as root; run as another user, or allow it with OMPI_ALLOW_RUN_AS_ROOT=1 and OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 in the environment (fracseal does not set them for you), or name another launcher in ${MPI_LAUNCHER_ENV}"
        );
    }
    Ok(())
}

/// [`mpi_argv`] as a command, with this machine's CPUs and `$FRACSEAL_MPIRUN`.
pub fn mpi_command(processes: usize, program: &str) -> Command {
    let cpus = std::thread::available_parallelism().map_or(1, |n| n.get());
    let (launcher, args) = mpi_argv(&mpi_launcher(), processes, cpus, program);
    let mut c = Command::new(launcher);
    c.args(args);
    c
}

/// A gap between two checks of a [`Deadline`] longer than this is time the run was stopped
/// (the waits check every 20-200 ms).
pub const STOPPED_GAP: Duration = Duration::from_secs(2);

/// The deadline of a wait on an external program, not counting the time fracseal itself was
/// stopped: `kill -STOP` and `kill -CONT` of a coupled run, Ctrl-Z and `fg`, a suspended
/// machine. A check that finds more than [`STOPPED_GAP`] since the check before takes the gap
/// as stopped time and moves the deadline by it; without that, a run stopped for longer than
/// its timeout failed on the step it was in as soon as it went on (a hang that was never
/// there). A program that really hangs still fails after the timeout of running time.
#[derive(Debug, Clone, Copy)]
pub struct Deadline {
    end: Instant,
    last: Instant,
}

impl Deadline {
    pub fn after(timeout: Duration) -> Deadline {
        Deadline::starting(Instant::now(), timeout)
    }

    pub fn starting(now: Instant, timeout: Duration) -> Deadline {
        Deadline {
            end: now + timeout,
            last: now,
        }
    }

    /// Whether the deadline has passed at `now` (after moving it by any stopped time).
    pub fn passed_at(&mut self, now: Instant) -> bool {
        let gap = now.saturating_duration_since(self.last);
        if gap > STOPPED_GAP {
            self.end += gap;
        }
        self.last = self.last.max(now);
        now > self.end
    }

    pub fn passed(&mut self) -> bool {
        self.passed_at(Instant::now())
    }

    /// Time left (zero once passed).
    pub fn remaining(&mut self) -> Duration {
        let now = Instant::now();
        if self.passed_at(now) {
            Duration::ZERO
        } else {
            self.end - now
        }
    }
}

/// The executable `program` names: itself where it holds a `/`, else the first on PATH.
pub fn find_program(program: &str) -> Option<std::path::PathBuf> {
    use std::os::unix::fs::PermissionsExt;
    let runnable = |p: &std::path::Path| {
        p.is_file() && std::fs::metadata(p).is_ok_and(|m| m.permissions().mode() & 0o111 != 0)
    };
    if program.contains('/') {
        let p = std::path::PathBuf::from(program);
        return runnable(&p).then_some(p);
    }
    std::env::split_paths(&std::env::var_os("PATH")?)
        .map(|d| d.join(program))
        .find(|p| runnable(p))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A gap longer than STOPPED_GAP between checks (the run was stopped) moves the deadline
    /// by the gap; checks as often as the waits make do not.
    #[test]
    fn a_deadline_does_not_count_stopped_time() {
        let t0 = Instant::now();
        let s = Duration::from_secs_f64;
        let mut d = Deadline::starting(t0, s(1.0));
        assert!(!d.passed_at(t0 + s(0.5)));
        // Stopped for 5 s: the deadline moves to 6 s.
        assert!(!d.passed_at(t0 + s(5.5)));
        assert!(!d.passed_at(t0 + s(5.9)));
        assert!(d.passed_at(t0 + s(6.1)));
        // Running all along: checks every 0.1 s pass the deadline after 1 s.
        let mut e = Deadline::starting(t0, s(1.0));
        let passed = (1..=20).find(|k| e.passed_at(t0 + s(0.1 * *k as f64)));
        assert_eq!(passed, Some(11));
    }

    fn words(s: &str) -> Vec<String> {
        s.split_whitespace().map(String::from).collect()
    }

    #[test]
    fn the_launcher_is_mpirun_unless_named() {
        assert_eq!(launcher_words(None), ["mpirun"]);
        assert_eq!(launcher_words(Some("  ")), ["mpirun"]);
        assert_eq!(
            launcher_words(Some(" srun --cpus-per-task=1  --input=0 ")),
            ["srun", "--cpus-per-task=1", "--input=0"]
        );
    }

    #[test]
    fn mpi_launch_lines() {
        let (p, a) = mpi_argv(&words("mpirun"), 2, 4, "liggghts");
        assert_eq!((p.as_str(), a), ("mpirun", words("-n 2 liggghts")));
        let (p, a) = mpi_argv(&words("/usr/bin/mpirun"), 4, 2, "liggghts");
        assert_eq!(
            (p.as_str(), a),
            ("/usr/bin/mpirun", words("-n 4 --oversubscribe liggghts"))
        );
        // srun: the job's allocation decides the placement; no OpenMPI flag.
        let (p, a) = mpi_argv(&words("srun --cpus-per-task=1 --input=0"), 4, 2, "liggghts");
        assert_eq!(
            (p.as_str(), a),
            ("srun", words("--cpus-per-task=1 --input=0 -n 4 liggghts"))
        );
    }
}
