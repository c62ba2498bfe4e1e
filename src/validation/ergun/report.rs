//! The packed bed's table and CSV files.

use super::*;

/// The table as text.
pub fn table(r: &ErgunResult) -> String {
    let sizes = if r.fines_fraction > 0.0 {
        format!(
            "{:.1} mm with {:.0} % of the solid volume in fines (Ergun at the Sauter d32 {:.3} mm)",
            r.diameter * 1e3,
            100.0 * r.fines_fraction,
            r.sauter_diameter * 1e3
        )
    } else {
        format!("{:.1} mm", r.diameter * 1e3)
    };
    let mut t = format!(
        "Packed bed ({:?} drag): {} spheres of {sizes}, mean eps {:.4} over {} columns ({:.1} mm), mu {} Pa s\n",
        r.drag_law,
        r.particles,
        r.mean_eps,
        r.columns.len(),
        r.measured_length * 1e3,
        r.viscosity
    );
    t.push_str(&format!(
        "pour: {:.3} s in {} DEM steps of {:.2e} s, at rest (fastest sphere {:.2e} m/s < {:.2e}), {:.1} s wall\n",
        r.pour.simulated_s,
        r.pour.dem_steps,
        r.pour.dem_step_s,
        r.pour.final_max_speed,
        r.pour.rest_speed,
        r.pour_seconds
    ));
    t.push_str(&format!(
        "{:>10} {:>8} {:>12} {:>12} {:>12} {:>10} {:>10} {:>10}\n",
        "U (m/s)", "Re", "sim (Pa/m)", "implied", "Ergun", "vs impl %", "vs Ergun %", "impl-Ergun"
    ));
    for p in &r.points {
        t.push_str(&format!(
            "{:>10.2e} {:>8.3} {:>12.5e} {:>12.5e} {:>12.5e} {:>+10.2} {:>+10.2} {:>+10.2}\n",
            p.superficial_velocity,
            p.reynolds,
            p.simulated,
            p.law_implied,
            p.ergun,
            p.error_implied,
            p.error_ergun,
            p.implied_vs_ergun
        ));
    }
    let range = |f: fn(&ErgunPoint) -> f64| {
        r.points
            .iter()
            .map(f)
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
                (a.min(x), b.max(x))
            })
    };
    let (s0, s1) = range(|p| p.error_ergun);
    let (l0, l1) = range(|p| p.implied_vs_ergun);
    t.push_str(&format!(
        "gap to Ergun: simulated {s0:+.1} to {s1:+.1} %, of which the drag law's own {l0:+.1} to {l1:+.1} %; the paper: within 10 %\n"
    ));
    t
}

/// The points of every bed as CSV.
pub fn csv(results: &[ErgunResult]) -> String {
    let mut s = String::from("drag_law,superficial_velocity_m_s,reynolds,mean_eps,simulated_pa_m,implied_pa_m,ergun_pa_m,error_implied_pct,error_ergun_pct,implied_vs_ergun_pct,steps\n");
    for r in results {
        for p in &r.points {
            s.push_str(&format!(
                "{:?},{:.6e},{:.5},{:.5},{:.6e},{:.6e},{:.6e},{:.4},{:.4},{:.4},{}\n",
                r.drag_law,
                p.superficial_velocity,
                p.reynolds,
                r.mean_eps,
                p.simulated,
                p.law_implied,
                p.ergun,
                p.error_implied,
                p.error_ergun,
                p.implied_vs_ergun,
                p.steps
            ));
        }
    }
    s
}

/// The measured columns of every bed (at its highest velocity) as CSV.
pub fn columns_csv(results: &[ErgunResult]) -> String {
    let mut s = String::from("drag_law,superficial_velocity_m_s,x_m,eps,simulated_pa_m,implied_pa_m,error_pct,cell_superficial_over_u\n");
    for r in results {
        let u = r.points.last().map_or(f64::NAN, |p| p.superficial_velocity);
        for c in &r.columns {
            s.push_str(&format!(
                "{:?},{:.6e},{:.6e},{:.5},{:.6e},{:.6e},{:.4},{:.5}\n",
                r.drag_law,
                u,
                c.x,
                c.eps,
                c.simulated,
                c.implied,
                percent(c.simulated, c.implied),
                c.cell_superficial
            ));
        }
    }
    s
}
