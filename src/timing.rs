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
