//! Stopping a run from outside the loop, without signals: a sweep, a test or the binary's
//! signal handler sets the token; the loop checks it before every coupling step (and the
//! single-phase start-up before every fluid step), ends the run as "partial" with the reason,
//! and leaves every completed row on disk.

use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};
use std::sync::Arc;

/// Why a run was asked to stop: a signal number (SIGINT 2, SIGHUP 1, SIGTERM 15) or
/// [`StopToken::REQUESTED`] for a stop asked by code; and how many signals came (a sweep
/// passes each one on to its runs).
#[derive(Debug, Clone, Default)]
pub struct StopToken(Arc<AtomicUsize>, Arc<AtomicUsize>);

/// Signals within this time of the first are the same request (a scheduler or a script that
/// signals both the process and its group sends two at once), s.
pub const REPEAT_GRACE_S: f64 = 2.0;

impl StopToken {
    /// The reason code of a stop asked by code rather than a signal.
    pub const REQUESTED: usize = usize::MAX;

    pub fn new() -> StopToken {
        StopToken::default()
    }

    /// Ask the run to stop at the next step.
    pub fn stop(&self) {
        self.0.store(Self::REQUESTED, Ordering::SeqCst);
    }

    /// The shared cell a signal handler stores its signal number into.
    pub fn cell(&self) -> Arc<AtomicUsize> {
        self.0.clone()
    }

    /// Signals received so far (the handler counts them).
    pub fn signals_received(&self) -> usize {
        self.1.load(Ordering::SeqCst)
    }

    /// Install the handler for SIGINT, SIGTERM and SIGHUP: the first records its signal;
    /// each is counted; with `force_after_grace`, one that comes more than
    /// [`REPEAT_GRACE_S`] after the first ends the process at once (exit 128 + the signal:
    /// a user who insists), while quicker repeats are the same request.
    pub fn install_signal_handlers(&self, force_after_grace: bool) -> std::io::Result<()> {
        let first_ns = Arc::new(AtomicU64::new(0));
        for sig in [libc::SIGINT, libc::SIGTERM, libc::SIGHUP] {
            let (reason, count, first_ns) = (self.0.clone(), self.1.clone(), first_ns.clone());
            let action = move || {
                // Only async-signal-safe work here: atomics, clock_gettime, _exit.
                let now = monotonic_ns().max(1);
                match first_ns.compare_exchange(0, now, Ordering::SeqCst, Ordering::SeqCst) {
                    Ok(_) => reason.store(sig as usize, Ordering::SeqCst),
                    Err(first) => {
                        if force_after_grace
                            && now.saturating_sub(first) > (REPEAT_GRACE_S * 1e9) as u64
                        {
                            // SAFETY: _exit is async-signal-safe.
                            unsafe { libc::_exit(128 + sig) };
                        }
                    }
                }
                count.fetch_add(1, Ordering::SeqCst);
            };
            // SAFETY: the action does only async-signal-safe work (above).
            unsafe { signal_hook::low_level::register(sig, action) }?;
        }
        Ok(())
    }

    pub fn is_stopped(&self) -> bool {
        self.0.load(Ordering::SeqCst) != 0
    }

    /// The signal that stopped the run, if a signal did.
    pub fn signal(&self) -> Option<i32> {
        match self.0.load(Ordering::SeqCst) {
            0 | Self::REQUESTED => None,
            s => Some(s as i32),
        }
    }

    /// The reason in words, for the summary: "interrupted (SIGTERM)", "stopped".
    pub fn reason(&self) -> String {
        match self.signal() {
            Some(s) => format!("interrupted ({})", signal_name(s)),
            None => "stopped".into(),
        }
    }
}

fn monotonic_ns() -> u64 {
    let mut t = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: clock_gettime writes the timespec it is given; async-signal-safe.
    unsafe { libc::clock_gettime(libc::CLOCK_MONOTONIC, &mut t) };
    t.tv_sec as u64 * 1_000_000_000 + t.tv_nsec as u64
}

/// The usual name of the signals a run handles.
pub fn signal_name(signal: i32) -> String {
    match signal {
        1 => "SIGHUP".into(),
        2 => "SIGINT".into(),
        15 => "SIGTERM".into(),
        s => format!("signal {s}"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_stop_by_code_names_no_signal_and_a_signal_is_named() {
        let t = StopToken::new();
        assert!(!t.is_stopped());
        t.stop();
        assert!(t.is_stopped());
        assert_eq!(t.signal(), None);
        assert_eq!(t.reason(), "stopped");
        let t = StopToken::new();
        t.cell().store(15, Ordering::SeqCst);
        assert_eq!(t.signal(), Some(15));
        assert_eq!(t.reason(), "interrupted (SIGTERM)");
    }
}
