//! Stopping a run from outside the loop, without signals: a sweep, a test or the binary's
//! signal handler sets the token; the loop checks it before every coupling step (and the
//! single-phase start-up before every fluid step), ends the run as "partial" with the reason,
//! and leaves every completed row on disk.

use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Arc;

/// Why a run was asked to stop: a signal number (SIGINT 2, SIGHUP 1, SIGTERM 15) or
/// [`StopToken::REQUESTED`] for a stop asked by code.
#[derive(Debug, Clone, Default)]
pub struct StopToken(Arc<AtomicUsize>);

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
