//! Waiting on what a test needs to see (a line of output, a file, a process's state) instead
//! of on the clock: each wait polls, or reads, until the state shows, with a generous deadline
//! and a failure message that names what never came. The deadlines bound a hang; they say
//! nothing about speed.

use std::io::{BufRead, BufReader, Read};
use std::process::{Command, Output, Stdio};
use std::sync::mpsc::{self, Receiver, RecvTimeoutError, Sender};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// Poll `done` until it holds; panics naming `what` once `limit` has passed without it.
pub fn wait_until(what: &str, limit: Duration, mut done: impl FnMut() -> bool) {
    let t = Instant::now();
    while !done() {
        assert!(
            t.elapsed() < limit,
            "timed out after {limit:?} waiting for {what}"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// The lines of a child's stdout or stderr, read on a thread of their own: the pipe never
/// fills while the test waits, and a wait can end at its deadline.
pub struct Lines {
    rx: Receiver<String>,
    seen: Vec<String>,
}

impl Lines {
    pub fn of(from: impl Read + Send + 'static) -> Lines {
        let (tx, rx) = mpsc::channel();
        std::thread::spawn(move || {
            for line in BufReader::new(from).lines() {
                let Ok(line) = line else { break };
                if tx.send(line).is_err() {
                    break;
                }
            }
        });
        Lines {
            rx,
            seen: Vec::new(),
        }
    }

    /// Wait for a line that holds `needle` and return it; panics, showing the lines so far,
    /// where the output ends first or `limit` passes.
    pub fn wait_for(&mut self, needle: &str, limit: Duration) -> String {
        let deadline = Instant::now() + limit;
        loop {
            let left = deadline.saturating_duration_since(Instant::now());
            match self.rx.recv_timeout(left) {
                Ok(line) => {
                    let hit = line.contains(needle);
                    self.seen.push(line);
                    if hit {
                        return self.seen.last().cloned().unwrap_or_default();
                    }
                }
                Err(RecvTimeoutError::Timeout) => panic!(
                    "no line with `{needle}` after {limit:?}; the output so far:\n{}",
                    self.seen.join("\n")
                ),
                Err(RecvTimeoutError::Disconnected) => panic!(
                    "the output ended without a line with `{needle}`:\n{}",
                    self.seen.join("\n")
                ),
            }
        }
    }
}

/// Kills the process `pid` where it outlives `limit` (a hang), so that the test fails with
/// a message instead of hanging with it.
pub struct Watchdog {
    stop: Option<Sender<()>>,
    thread: Option<JoinHandle<bool>>,
}

impl Watchdog {
    pub fn new(pid: u32, limit: Duration) -> Watchdog {
        let (stop, rx) = mpsc::channel::<()>();
        let thread = std::thread::spawn(move || match rx.recv_timeout(limit) {
            Err(RecvTimeoutError::Timeout) => {
                // SAFETY: kill(2) has no memory preconditions.
                unsafe { libc::kill(pid as i32, libc::SIGKILL) };
                true
            }
            _ => false,
        });
        Watchdog {
            stop: Some(stop),
            thread: Some(thread),
        }
    }

    /// Stop watching; whether the process had to be killed.
    pub fn fired(mut self) -> bool {
        drop(self.stop.take());
        self.thread
            .take()
            .map(|t| t.join().unwrap_or(true))
            .unwrap_or(false)
    }
}

impl Drop for Watchdog {
    fn drop(&mut self) {
        drop(self.stop.take());
    }
}

/// `cmd` run to its end with its output captured and no stdin, as [`Command::output`];
/// panics naming `what` where it is still running after `limit` (a hang: it is killed).
pub fn output_within(cmd: &mut Command, limit: Duration, what: &str) -> Output {
    let child = cmd
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let dog = Watchdog::new(child.id(), limit);
    let out = child.wait_with_output().unwrap();
    assert!(
        !dog.fired(),
        "{what}: still running after {limit:?} (a hang), killed"
    );
    out
}

/// The state letter of process `pid` in /proc (R running, S sleeping, T stopped, Z zombie,
/// ...), or None where it is gone.
pub fn process_state(pid: u32) -> Option<char> {
    let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).ok()?;
    // pid (comm) state ...: comm may hold spaces and parentheses.
    let close = stat.rfind(')')?;
    stat[close + 1..].split_whitespace().next()?.chars().next()
}
