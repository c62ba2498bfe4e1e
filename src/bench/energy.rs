//! The energy balance of the DEM step (`fracseal bench energy`). From the checkpoint of a
//! native run, the same state is run on for a number of coupling steps at each DEM step, with
//! the native DEM's contact energy ledger on (`particles::native::EnergyLedger`): the work of
//! the contacts, of the fluid and of gravity, the dissipation by normal and tangential damping
//! and by sliding, the elastic energy in the contacts, the residual W_el + dE_el of the Hertz
//! force (the energy the time integration creates in the contacts) and of the Hertz force and
//! the tangential spring together, and the largest overlaps at any sub-step. The run's folder
//! is not touched.

use crate::case::{Case, Override};
use crate::particles::native::EnergyLedger;
use crate::run::Backends;
use anyhow::{Context, Result};
use serde::Serialize;
use std::path::PathBuf;
use std::time::Instant;

/// What [`energy`] measures.
#[derive(Debug, Clone)]
pub struct EnergySpec {
    /// The results folder of a native run with a checkpoint: its case and its state.
    pub from: PathBuf,
    /// Coupling steps to run from the checkpoint at each DEM step.
    pub steps: usize,
    /// The DEM steps to compare (`auto` or seconds, as the case key `time.dem_step` reads),
    /// each from the same state.
    pub dem_steps: Vec<String>,
}

/// The balance at one DEM step.
#[derive(Debug, Serialize)]
pub struct Balance {
    pub dem_step_s: f64,
    pub rayleigh_fraction: f64,
    pub dem_steps_per_coupling_step: usize,
    pub coupling_steps: usize,
    pub particles_at_end: usize,
    pub seconds: f64,
    pub ledger: EnergyLedger,
    /// W_el + dE_el of the Hertz normal force over what the contacts dissipated.
    pub normal_residual_over_dissipated: f64,
    /// The same of both elastic parts (with the incremental spring's own).
    pub contact_residual_over_dissipated: f64,
    /// The largest pair and wall overlaps over the particle diameter.
    pub max_pair_overlap_over_d: f64,
    pub max_wall_overlap_over_d: f64,
}

/// The figures of [`energy`]: one balance per DEM step, in the order asked.
#[derive(Debug, Serialize)]
#[serde(transparent)]
pub struct EnergyReport {
    pub balances: Vec<Balance>,
}

/// Run the checkpoint on at each DEM step (module docs).
pub fn energy(spec: &EnergySpec) -> Result<EnergyReport> {
    anyhow::ensure!(spec.steps > 0, "--steps must be at least 1");
    let balances = spec
        .dem_steps
        .iter()
        .map(|s| balance(spec, s))
        .collect::<Result<Vec<_>>>()?;
    Ok(EnergyReport { balances })
}

fn balance(spec: &EnergySpec, dem_step: &str) -> Result<Balance> {
    let value = crate::case::parse_value(dem_step)
        .map_err(|e| anyhow::anyhow!("--dem-step {dem_step}: {e}"))?;
    let set = Override::from_file("time.dem_step", value, "--dem-step", None);
    let case = Case::load_with(&spec.from.join("case.toml"), &[set])?;
    let ckpt = crate::run::checkpoint::find(&spec.from)?;
    let m = crate::run::checkpoint::manifest(&ckpt)?;
    m.ensure_native_pair(&ckpt, "the energy ledger is the native DEM's")?;
    let mut c = Backends::native().coupler(&case, "fracseal bench energy")?;
    c.load_checkpoint(&ckpt)
        .with_context(|| format!("restoring {}", ckpt.display()))?;
    anyhow::ensure!(
        c.particle_solver_mut().set_energy_ledger(true),
        "this particle backend keeps no energy ledger"
    );
    let d = case.derived();
    eprintln!(
        "DEM step {:.3e} s ({:.3} Rayleigh times, {} per coupling step): {} coupling steps from {} ...",
        d.dem_step_s, d.dem_step_rayleigh_fraction, d.dem_steps_per_coupling, spec.steps,
        ckpt.display()
    );
    let t0 = Instant::now();
    for _ in 0..spec.steps {
        c.step()?;
    }
    let ledger = c
        .particle_solver()
        .diagnostics()
        .and_then(|d| d.energy_ledger())
        .context("the ledger went off")?;
    let diameter = case.particles.diameter;
    Ok(Balance {
        dem_step_s: d.dem_step_s,
        rayleigh_fraction: d.dem_step_rayleigh_fraction,
        dem_steps_per_coupling_step: d.dem_steps_per_coupling,
        coupling_steps: spec.steps,
        particles_at_end: c.state().particles.len(),
        seconds: t0.elapsed().as_secs_f64(),
        normal_residual_over_dissipated: ledger.normal_residual_j() / ledger.dissipated_j(),
        contact_residual_over_dissipated: ledger.contact_residual_j() / ledger.dissipated_j(),
        max_pair_overlap_over_d: ledger.max_pair_overlap_m / diameter,
        max_wall_overlap_over_d: ledger.max_wall_overlap_m / diameter,
        ledger,
    })
}
