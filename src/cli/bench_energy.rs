//! `fracseal bench energy`: the energy balance of the DEM step. From the
//! checkpoint of a native run, the same state is run on for `--steps` coupling steps at each
//! `--dem-step`, with the native DEM's contact energy ledger on
//! (`particles::native::EnergyLedger`): the work of the contacts, of the fluid and of
//! gravity, the dissipation by normal and tangential damping and by sliding, the elastic
//! energy in the contacts, the residual W_el + dE_el of the Hertz force (the energy the time
//! integration creates in the contacts) and of the Hertz force and the tangential spring
//! together, and the largest overlaps at any sub-step. The run's folder is not touched.

use anyhow::{Context, Result};
use fracseal::case::{Case, Override};
use fracseal::particles::native::EnergyLedger;
use fracseal::run::Backends;
use serde::Serialize;
use std::path::PathBuf;
use std::time::Instant;

#[derive(Debug, Clone, clap::Args)]
pub struct EnergyBenchArgs {
    /// The results folder of a native run with a checkpoint: its case and its state.
    #[arg(long, value_name = "DIR")]
    pub from: PathBuf,
    /// Coupling steps to run from the checkpoint at each DEM step.
    #[arg(long, default_value_t = 20)]
    pub steps: usize,
    /// The DEM steps to compare (`auto` or seconds), each from the same state (repeatable).
    #[arg(long = "dem-step", value_name = "auto|S", default_values_t = ["auto".to_string(), "1e-7".to_string()])]
    pub dem_steps: Vec<String>,
    /// Print the figures as JSON.
    #[arg(long)]
    pub json: bool,
}

#[derive(Debug, Serialize)]
struct Balance {
    dem_step_s: f64,
    rayleigh_fraction: f64,
    dem_steps_per_coupling_step: usize,
    coupling_steps: usize,
    particles_at_end: usize,
    seconds: f64,
    ledger: EnergyLedger,
    /// W_el + dE_el of the Hertz normal force over what the contacts dissipated.
    normal_residual_over_dissipated: f64,
    /// The same of both elastic parts (with the incremental spring's own).
    contact_residual_over_dissipated: f64,
    /// The largest pair and wall overlaps over the particle diameter.
    max_pair_overlap_over_d: f64,
    max_wall_overlap_over_d: f64,
}

fn balance(args: &EnergyBenchArgs, dem_step: &str) -> Result<Balance> {
    let value = fracseal::case::parse_value(dem_step)
        .map_err(|e| anyhow::anyhow!("--dem-step {dem_step}: {e}"))?;
    let set = Override::from_file("time.dem_step", value, "--dem-step", None);
    let case = Case::load_with(&args.from.join("case.toml"), &[set])?;
    let ckpt = fracseal::run::checkpoint::find(&args.from)?;
    let m = fracseal::run::checkpoint::manifest(&ckpt)?;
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
        d.dem_step_s, d.dem_step_rayleigh_fraction, d.dem_steps_per_coupling, args.steps,
        ckpt.display()
    );
    let t0 = Instant::now();
    for _ in 0..args.steps {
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
        coupling_steps: args.steps,
        particles_at_end: c.state().particles.len(),
        seconds: t0.elapsed().as_secs_f64(),
        normal_residual_over_dissipated: ledger.normal_residual_j() / ledger.dissipated_j(),
        contact_residual_over_dissipated: ledger.contact_residual_j() / ledger.dissipated_j(),
        max_pair_overlap_over_d: ledger.max_pair_overlap_m / diameter,
        max_wall_overlap_over_d: ledger.max_wall_overlap_m / diameter,
        ledger,
    })
}

pub fn run(args: &EnergyBenchArgs) -> Result<()> {
    anyhow::ensure!(args.steps > 0, "--steps must be at least 1");
    let balances = args
        .dem_steps
        .iter()
        .map(|s| balance(args, s))
        .collect::<Result<Vec<_>>>()?;
    if args.json {
        return super::print_json(&serde_json::to_value(&balances)?);
    }
    outln!(
        "energy balance from {}, {} coupling steps each (J):",
        args.from.display(),
        args.steps
    );
    let row = |name: &str, f: &dyn Fn(&Balance) -> String| -> Result<()> {
        let cells: Vec<String> = balances.iter().map(f).collect();
        outln!("  {name:<34} {}", cells.join("  "));
        Ok(())
    };
    let e = |x: f64| format!("{x:>12.4e}");
    row("DEM step, s", &|b| e(b.dem_step_s))?;
    row("  Rayleigh times", &|b| {
        format!("{:>12.3}", b.rayleigh_fraction)
    })?;
    row("particles at the end", &|b| {
        format!("{:>12}", b.particles_at_end)
    })?;
    row("work of the contacts", &|b| e(b.ledger.contact_work_j))?;
    row("  of the Hertz normal force", &|b| {
        e(b.ledger.normal_elastic_work_j)
    })?;
    row("  of the tangential spring", &|b| {
        e(b.ledger.tangential_spring_work_j)
    })?;
    row("work of the fluid", &|b| e(b.ledger.fluid_work_j))?;
    row("work of gravity", &|b| e(b.ledger.gravity_work_j))?;
    row("change of kinetic energy", &|b| {
        e(b.ledger.kinetic_change_j)
    })?;
    row("dissipated: normal damping", &|b| {
        e(b.ledger.normal_damping_j)
    })?;
    row("            tangential damping", &|b| {
        e(b.ledger.tangential_damping_j)
    })?;
    row("            sliding", &|b| e(b.ledger.sliding_j))?;
    row("change of the Hertz energy", &|b| {
        e(b.ledger.normal_elastic_change_j)
    })?;
    row("change of the spring energy", &|b| {
        e(b.ledger.tangential_spring_change_j)
    })?;
    row("elastic energy at the end", &|b| e(b.ledger.elastic_now_j))?;
    row("residual, Hertz (the step's error)", &|b| {
        e(b.ledger.normal_residual_j())
    })?;
    row("  over the dissipation", &|b| {
        format!("{:>12.3e}", b.normal_residual_over_dissipated)
    })?;
    row("residual, Hertz and spring", &|b| {
        e(b.ledger.contact_residual_j())
    })?;
    row("  over the dissipation", &|b| {
        format!("{:>12.3e}", b.contact_residual_over_dissipated)
    })?;
    row("kinetic residual (bookkeeping)", &|b| {
        e(b.ledger.kinetic_residual_j())
    })?;
    row("largest pair overlap / d", &|b| {
        format!("{:>12.3e}", b.max_pair_overlap_over_d)
    })?;
    row("largest wall overlap / d", &|b| {
        format!("{:>12.3e}", b.max_wall_overlap_over_d)
    })?;
    row("wall time, s", &|b| format!("{:>12.1}", b.seconds))?;
    Ok(())
}
