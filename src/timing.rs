//! Where an external backend's time goes, summed over a run.
//!
//! Per coupling step an external backend spends time in three exchange phases and in the
//! program's own solve:
//! - `write_s`: fracseal writing the fields or per-particle data (files, pipes, commands);
//! - `handshake_s`: waiting for the program to ask for or acknowledge the data, and its own
//!   input handling outside the solve (for LIGGGHTS: reading the pipes, `create_atoms`, the
//!   `pre yes` set-up, the state dump);
//! - `read_s`: fracseal reading and converting what the program wrote;
//! - `solver_s`: the program's solve (OpenFOAM: `go` to `done`, which includes the solver's
//!   own reading of the three exchanged fields and writing of four; LIGGGHTS: its own `Loop
//!   time` of the DEM sub-steps, from its log).

use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct ExchangeTiming {
    /// Coupling steps (exchanges) timed.
    pub steps: u64,
    pub write_s: f64,
    pub handshake_s: f64,
    pub read_s: f64,
    pub solver_s: f64,
}

/// What was timed between two readings (the later minus the earlier).
impl std::ops::Sub for ExchangeTiming {
    type Output = ExchangeTiming;
    fn sub(self, a: ExchangeTiming) -> ExchangeTiming {
        ExchangeTiming {
            steps: self.steps - a.steps,
            write_s: self.write_s - a.write_s,
            handshake_s: self.handshake_s - a.handshake_s,
            read_s: self.read_s - a.read_s,
            solver_s: self.solver_s - a.solver_s,
        }
    }
}

impl ExchangeTiming {
    /// Exchange time (write + handshake + read), summed, s.
    pub fn exchange_s(&self) -> f64 {
        self.write_s + self.handshake_s + self.read_s
    }

    /// The summary's figures: per-step means in seconds and the exchange over the solve.
    pub fn to_json(&self) -> serde_json::Value {
        let n = self.steps.max(1) as f64;
        serde_json::json!({
            "steps": self.steps,
            "write_per_step_s": self.write_s / n,
            "handshake_per_step_s": self.handshake_s / n,
            "read_per_step_s": self.read_s / n,
            "exchange_per_step_s": self.exchange_s() / n,
            "solver_per_step_s": self.solver_s / n,
            "exchange_over_solver": if self.solver_s > 0.0 { self.exchange_s() / self.solver_s } else { f64::NAN },
        })
    }
}

/// The fields of `/proc/PID/stat` (`self` for this process) after the command name, which is in
/// parentheses and may hold spaces: field k of the whole line (1-based, `man 5 proc`) is at
/// `k - 3`. None where the file cannot be read (not Linux, no such process).
pub fn proc_stat_fields(pid: &str) -> Option<Vec<String>> {
    let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).ok()?;
    let rest = &stat[stat.rfind(')')? + 1..];
    Some(rest.split_whitespace().map(str::to_string).collect())
}

/// Clock ticks per second of the times in /proc/PID/stat (sysconf(_SC_CLK_TCK); 100 on
/// common Linux builds, but not by law).
pub fn clock_ticks_per_second() -> f64 {
    // SAFETY: sysconf reads a constant of the system; no memory is passed.
    let t = unsafe { libc::sysconf(libc::_SC_CLK_TCK) };
    if t > 0 {
        t as f64
    } else {
        100.0
    }
}

/// Seconds in the sum of /proc/self/stat fields `fields` (1-based), 0 where unreadable.
fn self_ticks_s(fields: [usize; 2]) -> f64 {
    let Some(f) = proc_stat_fields("self") else {
        return 0.0;
    };
    let ticks: f64 = fields
        .iter()
        .filter_map(|&k| f.get(k - 3).and_then(|v| v.parse::<f64>().ok()))
        .sum();
    ticks / clock_ticks_per_second()
}

/// User + system CPU time of this process, s (fields 14 and 15; 0 where unavailable).
pub fn process_cpu_seconds() -> f64 {
    self_ticks_s([14, 15])
}

/// User + system CPU time of this process's waited-for children, s (fields 16 and 17).
pub fn children_cpu_seconds() -> f64 {
    self_ticks_s([16, 17])
}

#[cfg(test)]
mod proc_tests {
    use super::*;

    #[test]
    fn this_process_has_cpu_time_and_a_start_time() {
        let t0 = process_cpu_seconds();
        let mut x = 0u64;
        let start = std::time::Instant::now();
        while start.elapsed().as_millis() < 50 {
            x = x.wrapping_mul(6364136223846793005).wrapping_add(1);
        }
        assert!(x != 7);
        assert!(
            process_cpu_seconds() > t0,
            "50 ms of work booked no CPU time"
        );
        let f = proc_stat_fields("self").unwrap();
        // Field 3 is the state, field 22 the start time in ticks after boot.
        assert!(f[0].len() == 1, "{f:?}");
        assert!(f[22 - 3].parse::<u64>().is_ok(), "{f:?}");
        assert!(clock_ticks_per_second() >= 1.0);
    }
}
