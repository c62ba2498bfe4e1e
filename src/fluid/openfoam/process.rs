//! The solver process: started once, driven line by line, watched.
//!
//! Its stdout carries OpenFOAM's log and the protocol lines (prefixed `FRACSEAL `); a reader
//! thread passes protocol lines on through a channel and keeps every line (stdout and stderr)
//! in the log file and in a ring buffer of the last lines. Waiting for an answer uses a timeout,
//! and a closed stdout (the process died) ends the wait at once, so nothing ever hangs.

use anyhow::{anyhow, bail, Context, Result};
use std::collections::VecDeque;
use std::io::{BufRead, BufReader, Write};
use std::path::Path;
use std::process::{Child, ChildStdin, Command, Stdio};
use std::sync::mpsc::{channel, Receiver, RecvTimeoutError};
use std::sync::{Arc, Mutex};
use std::time::Duration;

/// Log lines kept for error reports.
const TAIL_LINES: usize = 25;

type Tail = Arc<Mutex<VecDeque<String>>>;

pub struct SolverProcess {
    child: Child,
    stdin: Option<ChildStdin>,
    protocol: Receiver<String>,
    stderr_done: Receiver<()>,
    tail: Tail,
    name: String,
    failed: bool,
}

impl SolverProcess {
    /// Start `command`, with its output logged to `log`.
    pub fn start(mut command: Command, name: &str, log: &Path) -> Result<SolverProcess> {
        command
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped());
        // Only fracseal ends it (`end`, the end of its stdin), so that a signal to the run
        // leaves the solver able to write the run's checkpoint.
        crate::external::shield_from_run_signals(&mut command);
        let mut child = command
            .spawn()
            .with_context(|| format!("cannot start {name} ({command:?})"))?;
        // Appended: a resumed run restarts the solver and keeps the earlier parts' log.
        let log_file = std::fs::OpenOptions::new()
            .create(true)
            .append(true)
            .open(log)
            .with_context(|| format!("cannot create the log {}", log.display()))?;
        let log_file = Arc::new(Mutex::new(log_file));
        let tail: Tail = Arc::new(Mutex::new(VecDeque::with_capacity(TAIL_LINES)));
        let (tx, protocol) = channel();
        let stdout = child.stdout.take().expect("piped stdout");
        let (t, l) = (tail.clone(), log_file.clone());
        std::thread::spawn(move || {
            for line in BufReader::new(stdout).lines() {
                let Ok(line) = line else { break };
                keep(&t, &l, &line);
                if let Some(msg) = line.strip_prefix("FRACSEAL ") {
                    if tx.send(msg.to_string()).is_err() {
                        break;
                    }
                }
            }
        });
        let stderr = child.stderr.take().expect("piped stderr");
        let (done_tx, stderr_done) = channel();
        let (t, l) = (tail.clone(), log_file);
        std::thread::spawn(move || {
            for line in BufReader::new(stderr).lines() {
                let Ok(line) = line else { break };
                keep(&t, &l, &line);
            }
            let _ = done_tx.send(());
        });
        let stdin = child.stdin.take();
        Ok(SolverProcess {
            child,
            stdin,
            protocol,
            stderr_done,
            tail,
            name: name.to_string(),
            failed: false,
        })
    }

    pub fn pid(&self) -> u32 {
        self.child.id()
    }

    /// Send one line.
    pub fn send(&mut self, line: &str) -> Result<()> {
        if self.failed {
            bail!("{} failed earlier", self.name);
        }
        let stdin = self.stdin.as_mut().ok_or_else(|| anyhow!("stdin closed"))?;
        let sent = stdin
            .write_all(line.as_bytes())
            .and_then(|_| stdin.write_all(b"\n"))
            .and_then(|_| stdin.flush());
        if let Err(e) = sent {
            return Err(self.failure(&format!("cannot send `{line}` ({e})")));
        }
        Ok(())
    }

    /// The next protocol line, which must start with `verb`; returns the rest of it.
    pub fn expect(&mut self, verb: &str, timeout: Duration) -> Result<String> {
        if self.failed {
            bail!("{} failed earlier", self.name);
        }
        // In slices, so that time fracseal was stopped does not count (`external::Deadline`).
        let mut deadline = crate::external::Deadline::after(timeout);
        let got = loop {
            let left = deadline.remaining();
            if left.is_zero() {
                break Err(RecvTimeoutError::Timeout);
            }
            match self
                .protocol
                .recv_timeout(left.min(Duration::from_millis(200)))
            {
                Err(RecvTimeoutError::Timeout) => continue,
                other => break other,
            }
        };
        match got {
            Ok(msg) => {
                let mut parts = msg.splitn(2, ' ');
                if parts.next() == Some(verb) {
                    Ok(parts.next().unwrap_or("").to_string())
                } else {
                    Err(self.failure(&format!("expected `{verb}`, got `{msg}`")))
                }
            }
            Err(RecvTimeoutError::Timeout) => Err(self.failure(&format!(
                "no `{verb}` within {:.1} s (the solver hangs or is too slow; it was stopped)",
                timeout.as_secs_f64()
            ))),
            Err(RecvTimeoutError::Disconnected) => {
                Err(self.failure(&format!("its output ended while waiting for `{verb}`")))
            }
        }
    }

    /// Stop the process (if alive) and build an error with its exit status and last log lines.
    pub fn failure(&mut self, what: &str) -> anyhow::Error {
        self.failed = true;
        // Give a dying process a moment to finish writing its error, then make sure it is gone.
        let mut status = None;
        for _ in 0..20 {
            if let Ok(Some(s)) = self.child.try_wait() {
                status = Some(s);
                break;
            }
            std::thread::sleep(Duration::from_millis(10));
        }
        if status.is_none() {
            self.kill();
            status = self.child.wait().ok();
        }
        let _ = self.stderr_done.recv_timeout(Duration::from_millis(500));
        let state = match status {
            Some(s) => format!("{s}"),
            None => "unknown exit status".into(),
        };
        anyhow!(
            "{}: {what} [{state}]\n--- last lines of its log ---\n{}",
            self.name,
            self.tail()
        )
    }

    /// The last log lines, joined.
    pub fn tail(&self) -> String {
        let t = self.tail.lock().unwrap_or_else(|e| e.into_inner());
        t.iter().cloned().collect::<Vec<_>>().join("\n")
    }

    /// Ask the process to end with `line`, wait up to `timeout`, kill it otherwise.
    pub fn finish(&mut self, line: &str, timeout: Duration) -> Result<()> {
        if self.failed {
            bail!("{} failed earlier", self.name);
        }
        self.send(line)?;
        self.expect("bye", timeout)?;
        self.stdin = None;
        for _ in 0..((timeout.as_millis() / 10).max(1)) {
            if let Ok(Some(s)) = self.child.try_wait() {
                self.failed = true; // nothing more to say to it
                if s.success() {
                    return Ok(());
                }
                bail!("{} ended with {s}:\n{}", self.name, self.tail());
            }
            std::thread::sleep(Duration::from_millis(10));
        }
        Err(self.failure("did not exit after `end`"))
    }
}

impl SolverProcess {
    /// SIGKILL to the process and its process group (its own, from
    /// [`crate::external::shield_from_run_signals`]): under `mpirun`, the ranks with it.
    fn kill(&mut self) {
        if let Ok(pid) = i32::try_from(self.child.id()) {
            // SAFETY: kill(2) has no memory preconditions; the child is not reaped yet, so its
            // pid still names its group.
            unsafe {
                libc::kill(-pid, libc::SIGKILL);
            }
        }
        let _ = self.child.kill();
    }
}

impl Drop for SolverProcess {
    fn drop(&mut self) {
        if let Ok(None) = self.child.try_wait() {
            self.kill();
            let _ = self.child.wait();
        }
    }
}

fn keep(tail: &Tail, log: &Arc<Mutex<std::fs::File>>, line: &str) {
    if let Ok(mut f) = log.lock() {
        let _ = writeln!(f, "{line}");
    }
    let mut t = tail.lock().unwrap_or_else(|e| e.into_inner());
    if t.len() == TAIL_LINES {
        t.pop_front();
    }
    t.push_back(line.to_string());
}
