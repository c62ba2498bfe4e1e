//! `fracseal bench energy`: its arguments, and the energy balance of the DEM step
//! ([`fracseal::bench::energy`]: from the checkpoint of a native run, the same state run on at
//! each `--dem-step` with the native DEM's contact energy ledger) printed as a table, one column
//! per DEM step. The run's folder is not touched.

use anyhow::Result;
use fracseal::bench::energy::Balance;
use fracseal::bench::EnergySpec;
use std::path::PathBuf;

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

pub fn run(args: &EnergyBenchArgs) -> Result<()> {
    let report = fracseal::bench::energy(&EnergySpec {
        from: args.from.clone(),
        steps: args.steps,
        dem_steps: args.dem_steps.clone(),
    })?;
    let balances = &report.balances;
    if args.json {
        return super::print_json(&serde_json::to_value(balances)?);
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
