//! `fracseal check CASE`: the resolved case and its derived quantities.

use anyhow::Result;
use fracseal::case::{Case, Override};
use fracseal::run::cost::{human, CostModel};
use std::path::Path;

pub fn run(path: &Path, set: &[Override], json: bool) -> Result<()> {
    let case = Case::load_with(path, set)?;
    let d = case.derived();
    if json {
        let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
        let estimate = CostModel::load()?.and_then(|m| m.estimate(&case, threads));
        let out = serde_json::json!({ "case": case, "derived": d, "estimate": estimate });
        outln!("{}", serde_json::to_string_pretty(&out)?);
        return Ok(());
    }
    outln!("# resolved case ({})", path.display());
    outln!("{}", case.to_toml());
    outln!("# derived quantities");
    let rows: Vec<(&str, String)> = vec![
        (
            "fracture volume",
            format!("{:.4e} m3", d.fracture_volume_m3),
        ),
        (
            "fluid inflow (eps = 1)",
            format!("{:.4e} m3/s", d.fluid_inflow_m3_s),
        ),
        (
            "slurry injection rate",
            format!("{:.4e} m3/s", d.slurry_rate_m3_s),
        ),
        (
            "particle insertion rate",
            format!("{:.4e} 1/s", d.particle_rate_per_s),
        ),
        (
            "particles per fracture volume",
            format!("{:.0}", d.particles_per_fracture_volume),
        ),
        (
            "end time",
            format!(
                "{:.4} s ({} fracture volumes)",
                d.end_time_s, case.time.fracture_volumes
            ),
        ),
        ("Rayleigh time", format!("{:.4e} s", d.rayleigh_time_s)),
        (
            "Hertz time (pair, at inlet speed)",
            format!("{:.4e} s", d.hertz_time_s),
        ),
        (
            "drag relaxation time at eps clamp",
            format!("{:.4e} s", d.drag_relaxation_time_s),
        ),
        (
            "DEM step",
            format!("{:.4e} s (limited by {})", d.dem_step_s, d.dem_step_limit),
        ),
        (
            "DEM step / Rayleigh time",
            format!("{:.1} %", 100.0 * d.dem_step_rayleigh_fraction),
        ),
        (
            "DEM steps per contact",
            format!("{:.1}", d.dem_steps_per_contact),
        ),
        (
            "DEM steps per coupling step",
            format!("{}", d.dem_steps_per_coupling),
        ),
        ("cell x / d", format!("{:.2}", d.cell_x_over_d)),
        ("cell z / d", format!("{:.2}", d.cell_z_over_d)),
        (
            "cell y at inlet / d",
            format!("{:.2}", d.cell_y_inlet_over_d),
        ),
        ("d / W_fi", format!("{:.3}", d.d_over_inlet_width)),
        (
            "d / outlet aperture",
            format!("{:.3}", d.d_over_outlet_width),
        ),
    ];
    for (k, v) in rows.into_iter().chain(d.estimate_rows()) {
        outln!("{k:<36} {v}");
    }
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    match CostModel::load()? {
        Some(m) => {
            if let Some(e) = m.estimate(&case, threads) {
                outln!(
                    "{:<36} {} to {} on {} thread(s) (a mean {:.0} particles if it never seals, {:.0} if it seals at once; measured by `fracseal bench run` on {}, {})",
                    "estimated wall time here",
                    human(e.low_s),
                    human(e.high_s),
                    e.threads,
                    e.particles_no_seal,
                    e.particles_sealed,
                    m.state,
                    m.measured_utc
                );
            }
        }
        None => outln!(
            "{:<36} unknown: run `fracseal bench run` once on this machine to calibrate",
            "estimated wall time here"
        ),
    }
    for w in &d.warnings {
        outln!("warning: `{}`: {}", w.key, w.message);
    }
    Ok(())
}
