//! The `liggghts` process: started with `-echo none -log FILE`, fed commands through its
//! stdin (kept open), watched for death and for `ERROR` in its log. Every wait polls the
//! process and the log, so a LIGGGHTS failure comes back as an error carrying the log's last
//! lines within a fraction of a second, never as a hang.

use anyhow::{anyhow, Context, Result};
use std::collections::VecDeque;
use std::fs::File;
use std::io::{Read, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};
use std::process::{Child, ChildStdin, Command, Stdio};
use std::time::{Duration, Instant};

/// Lines of the log kept for error reports.
const TAIL_LINES: usize = 20;

/// The program to run: `$FRACSEAL_LIGGGHTS` or `liggghts` on PATH.
pub fn program() -> String {
    std::env::var("FRACSEAL_LIGGGHTS").unwrap_or_else(|_| "liggghts".into())
}

/// Is LIGGGHTS installed (the program starts)?
pub fn available() -> bool {
    Command::new(program())
        .args(["-log", "none", "-echo", "none"])
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .status()
        .is_ok()
}

pub struct Process {
    child: Child,
    stdin: Option<ChildStdin>,
    log_path: PathBuf,
    screen_path: PathBuf,
    /// Bytes of the log already scanned.
    log_offset: u64,
    /// Unfinished last line of the scanned log.
    partial: String,
    tail: VecDeque<String>,
    /// Set once a failure was seen, so later calls report the same one.
    failed: Option<String>,
    /// `LIGGGHTS-PUBLIC 3.8.0`, from the log's first line.
    pub version: Option<String>,
    /// Sum of the `Loop time of T ...` figures in the log so far, s, and their count.
    pub loop_time_s: f64,
    pub loop_runs: u64,
    /// The first ERROR line the log showed.
    error_seen: Option<String>,
}

/// The version in LIGGGHTS's banner `LIGGGHTS (Version LIGGGHTS-PUBLIC 3.8.0, compiled ...)`.
pub fn parse_version(line: &str) -> Option<String> {
    let rest = line.split_once("(Version ")?.1;
    let end = rest.find([',', ')'])?;
    Some(rest[..end].trim().to_string())
}

/// The installed LIGGGHTS's version, as it prints it on start (empty input).
pub fn installed_version() -> Result<String> {
    let out = Command::new(program())
        .args(["-log", "none", "-echo", "none"])
        .stdin(Stdio::null())
        .output()
        .with_context(|| {
            format!(
                "cannot run `{}` (scripts/setup-liggghts.sh installs it)",
                program()
            )
        })?;
    String::from_utf8_lossy(&out.stdout)
        .lines()
        .find_map(parse_version)
        .ok_or_else(|| anyhow!("`{}` printed no `LIGGGHTS (Version ...)` banner", program()))
}

impl Process {
    /// Start LIGGGHTS in `dir` on `processes` MPI ranks (1: the program alone; more: under
    /// `mpirun -n N`, `--oversubscribe` where N exceeds the CPUs, or the launcher
    /// `$FRACSEAL_MPIRUN` names, `srun` in a SLURM job: [`crate::external::mpi_command`]), logging to
    /// `dir/log.liggghts` (screen output to `dir/screen.liggghts`). Under MPI, rank 0 reads
    /// the commands on stdin and broadcasts them, the atomfile variables are read by rank 0,
    /// and the state dump is gathered and sorted by id: the exchange is the same. OpenMPI
    /// refuses to run as root unless its environment says otherwise
    /// (`OMPI_ALLOW_RUN_AS_ROOT=1`, `OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1`): fracseal does not
    /// set it; the tests do, where they run as root.
    pub fn spawn(dir: &Path, processes: usize) -> Result<Process> {
        let log_path = dir.join("log.liggghts");
        let screen_path = dir.join("screen.liggghts");
        for p in [&log_path, &screen_path] {
            let _ = std::fs::remove_file(p);
        }
        let screen = File::create(&screen_path)
            .with_context(|| format!("cannot create {}", screen_path.display()))?;
        let screen_err = screen.try_clone()?;
        let prog = program();
        let mut command = if processes > 1 {
            crate::external::mpi_command(processes, &prog)
        } else {
            Command::new(&prog)
        };
        // Only fracseal ends it (`quit`, the end of its stdin): see the shield's docs.
        crate::external::shield_from_run_signals(&mut command);
        let child = command
            .args(["-echo", "none", "-log", "log.liggghts"])
            .current_dir(dir)
            .stdin(Stdio::piped())
            .stdout(Stdio::from(screen))
            .stderr(Stdio::from(screen_err))
            .spawn()
            .with_context(|| {
                format!(
                    "cannot start `{prog}` (LIGGGHTS 3.8.0): is it installed? Run scripts/setup-liggghts.sh"
                )
            })?;
        let mut p = Process {
            child,
            stdin: None,
            log_path,
            screen_path,
            log_offset: 0,
            partial: String::new(),
            tail: VecDeque::new(),
            failed: None,
            version: None,
            loop_time_s: 0.0,
            loop_runs: 0,
            error_seen: None,
        };
        p.stdin = p.child.stdin.take();
        Ok(p)
    }

    pub fn pid(&self) -> u32 {
        self.child.id()
    }

    /// Send commands (one or more lines).
    pub fn send(&mut self, text: &str) -> Result<()> {
        self.check()?;
        let res = match self.stdin.as_mut() {
            Some(s) => s
                .write_all(text.as_bytes())
                .and_then(|_| {
                    if text.ends_with('\n') {
                        Ok(())
                    } else {
                        s.write_all(b"\n")
                    }
                })
                .and_then(|_| s.flush()),
            None => Err(std::io::Error::other("stdin closed")),
        };
        if let Err(e) = res {
            return Err(self.broken(&format!("cannot write to LIGGGHTS's stdin: {e}")));
        }
        Ok(())
    }

    /// The error for a pipe to LIGGGHTS that broke (`what`). Most likely it died: give it a
    /// moment to be reaped, so the error says how it ended, then report its log.
    pub fn broken(&mut self, what: &str) -> anyhow::Error {
        let deadline = Instant::now() + Duration::from_secs(2);
        while Instant::now() < deadline {
            if let Err(e) = self.check() {
                return e;
            }
            std::thread::sleep(Duration::from_millis(5));
        }
        self.failure(what)
    }

    /// Ok while LIGGGHTS runs and its log shows no ERROR.
    pub fn check(&mut self) -> Result<()> {
        if let Some(msg) = &self.failed {
            return Err(anyhow!("{msg}"));
        }
        let error_line = self.scan_log();
        if let Some(line) = error_line {
            // It exits after an error; let it finish writing, then make sure it is gone.
            let deadline = Instant::now() + Duration::from_millis(500);
            while Instant::now() < deadline {
                if matches!(self.child.try_wait(), Ok(Some(_))) {
                    break;
                }
                std::thread::sleep(Duration::from_millis(5));
            }
            self.scan_log();
            return Err(self.failure(&format!("LIGGGHTS reported an error: {line}")));
        }
        match self.child.try_wait() {
            Ok(None) => Ok(()),
            Ok(Some(status)) => {
                self.scan_log();
                Err(self.failure(&format!("LIGGGHTS exited unexpectedly ({status})")))
            }
            Err(e) => Err(self.failure(&format!("cannot query the LIGGGHTS process: {e}"))),
        }
    }

    /// Read what the log gained since the last scan; return the first ERROR line in it.
    fn scan_log(&mut self) -> Option<String> {
        let mut found = self.error_seen.clone();
        let Ok(mut f) = File::open(&self.log_path) else {
            return found;
        };
        if f.seek(SeekFrom::Start(self.log_offset)).is_err() {
            return found;
        }
        let mut buf = Vec::new();
        if f.read_to_end(&mut buf).is_err() || buf.is_empty() {
            return found;
        }
        self.log_offset += buf.len() as u64;
        self.partial.push_str(&String::from_utf8_lossy(&buf));
        let text = std::mem::take(&mut self.partial);
        let mut lines: Vec<&str> = text.split('\n').collect();
        let last = lines.pop().unwrap_or("");
        for line in lines {
            if found.is_none() && line.contains("ERROR") {
                found = Some(line.trim().to_string());
            }
            if self.version.is_none() && line.starts_with("LIGGGHTS (Version") {
                self.version = parse_version(line);
            }
            if line.starts_with("Loop time of ") {
                if let Some(t) = line
                    .split_whitespace()
                    .nth(3)
                    .and_then(|t| t.parse::<f64>().ok())
                {
                    self.loop_time_s += t;
                    self.loop_runs += 1;
                }
            }
            self.push_tail(line);
        }
        self.partial = last.to_string();
        self.error_seen = found.clone();
        found
    }

    fn push_tail(&mut self, line: &str) {
        self.tail.push_back(line.to_string());
        while self.tail.len() > TAIL_LINES {
            self.tail.pop_front();
        }
    }

    /// Read what the log gained (version, loop times), ignoring errors found.
    pub fn refresh(&mut self) {
        // An ERROR line found here stays in `error_seen` for the next `check`.
        let _ = self.scan_log();
    }

    /// The last lines LIGGGHTS wrote (log, or screen output where the log has nothing).
    pub fn last_lines(&mut self) -> String {
        self.scan_log();
        let mut lines: Vec<String> = self.tail.iter().cloned().collect();
        if !self.partial.is_empty() {
            lines.push(self.partial.clone());
        }
        if lines.is_empty() {
            if let Ok(s) = std::fs::read_to_string(&self.screen_path) {
                let all: Vec<&str> = s.lines().collect();
                let from = all.len().saturating_sub(TAIL_LINES);
                lines = all[from..].iter().map(|l| l.to_string()).collect();
            }
        }
        lines.join("\n")
    }

    /// An error naming `what`, with the log's last lines; the process is stopped.
    pub fn failure(&mut self, what: &str) -> anyhow::Error {
        let msg = match &self.failed {
            Some(m) => m.clone(),
            None => {
                let tail = self.last_lines();
                let m = format!(
                    "{what}\n--- last lines of {} ---\n{tail}",
                    self.log_path.display()
                );
                self.failed = Some(m.clone());
                m
            }
        };
        self.kill();
        anyhow!("{msg}")
    }

    fn kill(&mut self) {
        self.stdin = None;
        if matches!(self.child.try_wait(), Ok(None)) {
            let _ = self.child.kill();
        }
        let _ = self.child.wait();
    }

    /// Ask LIGGGHTS to quit, and stop it if it does not within a second.
    pub fn close(&mut self) {
        if self.failed.is_none() {
            if let Some(s) = self.stdin.as_mut() {
                let _ = s.write_all(b"quit\n").and_then(|_| s.flush());
            }
        }
        self.stdin = None;
        let deadline = Instant::now() + Duration::from_secs(1);
        while Instant::now() < deadline {
            if !matches!(self.child.try_wait(), Ok(None)) {
                return;
            }
            std::thread::sleep(Duration::from_millis(2));
        }
        self.kill();
    }
}

impl Drop for Process {
    fn drop(&mut self) {
        self.close();
    }
}
