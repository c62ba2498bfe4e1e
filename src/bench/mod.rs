//! The benchmarks as a library: each measures and returns a typed report, which `fracseal
//! bench ...` prints (DESIGN.md section 7). They print timings, not pass/fail.
//!
//! - [`dem`]: the native DEM on a settled dense wedge packing, on 1 thread and on all, and
//!   optionally LIGGGHTS on the same packing;
//! - [`coupled`]: the coupled native run on a bed or a run's checkpoint (the measurement
//!   itself is [`crate::run::bench`], which `check` also uses), its cost model, and
//!   optionally LIGGGHTS's loop on the same state;
//! - [`exchange`]: the LIGGGHTS backend's exchange overhead per coupling step;
//! - [`energy`]: the DEM step's energy balance on a run's state.

pub mod coupled;
pub mod dem;
pub mod energy;
pub mod exchange;

pub use coupled::{coupled, CoupledReport, CoupledSpec};
pub use dem::{dem, DemReport, DemSpec};
pub use energy::{energy, EnergyReport, EnergySpec};
pub use exchange::{exchange, ExchangeReport, ExchangeSpec};

/// The CPU's model name (from /proc/cpuinfo), for the reports.
pub fn cpu_model() -> String {
    std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split(':').nth(1))
                .map(|m| m.trim().to_string())
        })
        .unwrap_or_else(|| "unknown".into())
}

/// Logical CPUs available to this process.
pub fn logical_cpus() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}
