//! `fracseal check CASE`: the resolved case and its derived quantities.

use anyhow::{bail, Result};
use fracseal::case::{Case, Override};
use fracseal::run::cost::human;
use fracseal::run::{FluidBackend, ParticleBackend};
use std::path::Path;

/// The external programs of the backends asked for, found or an error naming what is
/// missing and how to get it.
pub fn programs(fluid: Option<FluidBackend>, particles: Option<ParticleBackend>) -> Result<()> {
    if fluid == Some(FluidBackend::Openfoam) {
        let solver = fracseal::fluid::openfoam::solver_path()?;
        eprintln!("check: fluid openfoam: {}", solver.display());
    }
    if particles == Some(ParticleBackend::Liggghts) {
        let program = fracseal::particles::liggghts::process::program();
        match fracseal::external::find_program(&program) {
            Some(p) => eprintln!("check: particles liggghts: {}", p.display()),
            None => bail!(
                "LIGGGHTS (`{program}`) is not on PATH: install it (scripts/setup-liggghts.sh) or set FRACSEAL_LIGGGHTS=/path/to/liggghts"
            ),
        }
    }
    Ok(())
}

/// What the backends asked for cannot run of the case (`run::backends::refuse_unsupported`).
pub fn backends(path: &Path, set: &[Override], fluid: Option<FluidBackend>) -> Result<()> {
    if let Some(fluid) = fluid {
        let case = Case::load_with(path, set)?;
        fracseal::run::backends::refuse_unsupported(&case, fluid)?;
    }
    Ok(())
}

/// `estimate`: print the wall-time estimate on `threads` threads (None: all cores).
pub fn run(
    path: &Path,
    set: &[Override],
    json: bool,
    estimate: bool,
    threads: Option<usize>,
) -> Result<()> {
    let case = Case::load_with(path, set)?;
    let d = case.derived();
    let threads =
        threads.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    let model = match estimate {
        true => Some(fracseal::run::bench::cost_model_here(
            &case, threads, "check",
        )?),
        false => None,
    };
    let sizes = case.particles.sizes();
    let verdicts =
        fracseal::analysis::sizing::verdicts(&sizes, case.injection.concentration, &case.fracture);
    let places = fracseal::analysis::sizing::places(&sizes, &case.fracture);
    if json {
        let estimate = model.as_ref().and_then(|m| m.estimate(&case, threads));
        let size_info = serde_json::json!({
            "kind": case.particles.size_kind(),
            "d10_m": sizes.volume_percentile(0.1),
            "d50_m": sizes.volume_percentile(0.5),
            "d90_m": sizes.volume_percentile(0.9),
            "sauter_diameter_m": sizes.sauter_diameter(),
            "smallest_m": sizes.smallest(),
            "largest_m": sizes.largest(),
        });
        let out = serde_json::json!({ "case": case, "derived": d, "estimate": estimate, "cost_model": model, "sizes": size_info, "sizing_rules": verdicts, "sizing_rule_places": places, "materials": materials_json(&case) });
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
    if let Some((m, e)) = model
        .as_ref()
        .and_then(|m| Some((m, m.estimate(&case, threads)?)))
    {
        outln!(
            "{:<36} {} to {} on {} thread(s) (a mean {:.0} particles if it never seals, {:.0} if it seals at once; cost measured on {}, {})",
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
    if let Some(t) = case.conditions.temperature_c {
        outln!("# read at the downhole temperature, {t} degrees C (conditions.temperature_c)");
        let resolved = toml::Value::try_from(&case).ok();
        let value_of = |key: &str| -> Option<f64> {
            let v = resolved.as_ref()?;
            let (s, k) = key.split_once('.')?;
            v.get(s)?.get(k)?.as_float()
        };
        for key in case.conditions.tables.keys() {
            if let Some(v) = value_of(key) {
                outln!("{key:<36} {v:.6e}");
            }
        }
        if !case.conditions.size_factor.is_empty() {
            outln!(
                "{:<36} {:.4} (every diameter as made times this)",
                "conditions.size_factor",
                case.particles.size_factor
            );
        }
    }
    outln!("# particle sizes (by volume)");
    let mm = |x: f64| format!("{:.4} mm", 1e3 * x);
    outln!(
        "{:<36} {}: D10 {}, D50 {}, D90 {}, Sauter d32 {}, {} to {}",
        "size distribution",
        case.particles.size_kind(),
        mm(sizes.volume_percentile(0.1)),
        mm(sizes.volume_percentile(0.5)),
        mm(sizes.volume_percentile(0.9)),
        mm(sizes.sauter_diameter()),
        mm(sizes.smallest()),
        mm(sizes.largest())
    );
    if case.has_own_materials() {
        print_materials(&case)?;
    }
    outln!("# sizing rules (field rules of thumb, as the paper cites them; docs/case-files.md)");
    for v in &verdicts {
        outln!(
            "{:<36} {:<6} {:.3} mm: {:<8} {}",
            v.rule,
            v.at,
            1e3 * v.aperture_m,
            if v.met { "met" } else { "not met" },
            v.detail
        );
    }
    for p in &places {
        outln!(
            "{:<36} apertures {:.3} to {:.3} mm: {}",
            p.rule,
            1e3 * p.apertures_m.0,
            1e3 * p.apertures_m.1,
            match p.x_m {
                Some((a, b)) => format!("x = {:.1} to {:.1} mm from the inlet", 1e3 * a, 1e3 * b),
                None => "nowhere in this fracture".into(),
            }
        );
    }
    for w in &d.warnings {
        outln!("warning: `{}`: {}", w.key, w.message);
    }
    Ok(())
}

/// Each component's material, share and sizes, then the properties of every pair (the
/// mixing rule's where the case lists none) and the walls'.
fn print_materials(case: &Case) -> Result<()> {
    use fracseal::physics::materials::MaterialTable;
    let t = case.materials();
    let views = case.particles.component_views();
    let sizes = case.particles.sizes();
    let shares = sizes.count_shares();
    let count = |k: usize| shares.get(k).copied().unwrap_or(1.0);
    outln!("# materials (physics::materials; pairs not listed follow the mixing rule, the mean)");
    for (k, (m, v)) in t.materials.iter().zip(&views).enumerate() {
        let share = case
            .particles
            .components
            .get(k)
            .map_or(1.0, |c| c.volume_fraction);
        outln!(
            "{:<36} {:.0} % of the solid volume, {:.0} % of the particles; E {:.3e} Pa, nu {}, e {}, {} kg/m3; D50 {:.4} mm",
            format!("component {}", t.names[k]),
            100.0 * share,
            100.0 * count(k),
            m.youngs_modulus,
            m.poisson_ratio,
            m.restitution,
            m.density,
            1e3 * v.median_diameter()
        );
    }
    outln!(
        "{:<36} E {:.3e} Pa, nu {}",
        "walls",
        t.wall.youngs_modulus,
        t.wall.poisson_ratio
    );
    let mut rows = Vec::new();
    for a in 0..t.len() {
        for b in a..t.len() {
            let e = MaterialTable::effective_youngs(&t.materials[a], &t.materials[b]);
            rows.push((t.names[a].clone(), t.names[b].clone(), e, *t.pair(a, b)));
        }
        let e = MaterialTable::effective_youngs(&t.materials[a], &t.wall);
        rows.push((t.names[a].clone(), "wall".into(), e, t.wall_pairs[a]));
    }
    for (a, b, e_eff, p) in rows {
        outln!(
            "{:<36} E* {:.3e} Pa, friction {}, restitution {}, rolling friction {}",
            format!("pair {a} - {b}"),
            e_eff,
            p.friction,
            p.restitution,
            p.rolling_friction
        );
    }
    Ok(())
}

/// [`print_materials`] for `--json`: null for a case of one material.
fn materials_json(case: &Case) -> serde_json::Value {
    if !case.has_own_materials() {
        return serde_json::Value::Null;
    }
    let t = case.materials();
    let mat = |m: &fracseal::physics::contact::Material| serde_json::json!({ "youngs_modulus_pa": m.youngs_modulus, "poisson_ratio": m.poisson_ratio, "restitution": m.restitution, "density_kg_m3": m.density });
    let pair = |p: &fracseal::physics::materials::PairProperties| serde_json::json!({ "friction": p.friction, "restitution": p.restitution, "rolling_friction": p.rolling_friction });
    let n = t.len();
    serde_json::json!({
        "components": t.names,
        "materials": t.materials.iter().map(mat).collect::<Vec<_>>(),
        "wall": mat(&t.wall),
        "pairs": (0..n).map(|a| (0..n).map(|b| pair(t.pair(a, b))).collect::<Vec<_>>()).collect::<Vec<_>>(),
        "wall_pairs": t.wall_pairs.iter().map(pair).collect::<Vec<_>>(),
    })
}
