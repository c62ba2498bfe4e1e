//! The exchange of the LIGGGHTS backend at 5,000 particles, measured by the library function
//! `fracseal bench exchange` prints ([`fracseal::bench::exchange`]): the baseline case (70 GPa,
//! the automatic DEM step: 0.2 Rayleigh times) with 5,100 spheres packed at the bottom of its
//! wedge at the start, no injection, native fluid; the first coupling step (which also creates
//! the bed in LIGGGHTS: one `create_atoms` + `set` each, and the first `pre yes` set-up), 29
//! plain steps, then steps that each insert a particle in the inlet channel, as an injecting
//! run does.
//!
//! How large the exchange is against LIGGGHTS's loop is the benchmark's figure, printed here,
//! not asserted (a speed on a shared machine). Asserted: the steps each stretch timed, the
//! particles the run kept, and figures that are finite, non-negative and add up.

use fracseal::bench::exchange::ExchangeFigures;
use fracseal::bench::{exchange, ExchangeSpec};
use fracseal::case::Case;

/// The LIGGGHTS loop and the exchange per step of one stretch, and the exchange's share.
fn per_step(f: &ExchangeFigures) -> String {
    format!(
        "{} steps: LIGGGHTS loop {:.1} ms, exchange {:.2} ms (write {:.2}, handshake {:.2}, read {:.2}) = {:.2} % of the loop",
        f.steps,
        f.liggghts_loop_ms,
        f.exchange_ms,
        f.write_ms,
        f.handshake_ms,
        f.read_ms,
        100.0 * f.exchange_over_loop
    )
}

/// Equal to rounding: the per-step figures divide each sum by the steps.
fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-9 * a.abs().max(b.abs())
}

#[test]
fn liggghts_exchange_at_5000_particles_times_every_step_and_adds_up() {
    let spec = ExchangeSpec {
        count: 5100,
        steps: 29,
        insert_steps: 4,
    };
    let report = exchange(&spec).expect("scripts/setup-liggghts.sh installs LIGGGHTS");
    for (what, f) in [
        ("first (creates the bed)", &report.first_step),
        ("without insertion", &report.without_insertion),
        ("with one insertion", &report.with_insertion),
    ] {
        println!("{what}: {}", per_step(f));
    }
    println!(
        "{} particles at the end of {} packed and {} inserted, {} DEM steps per coupling step ({})",
        report.particles,
        report.bed,
        report.inserted,
        report.dem_steps_per_coupling_step,
        report.liggghts_version.as_deref().unwrap_or("LIGGGHTS")
    );

    assert_eq!(report.first_step.steps, 1);
    assert_eq!(report.without_insertion.steps, spec.steps as u64);
    assert_eq!(report.with_insertion.steps, spec.insert_steps as u64);
    let case = Case::from_toml("[injection]\nconcentration = 0.0\n", "overhead").unwrap();
    assert_eq!(
        report.dem_steps_per_coupling_step,
        case.derived().dem_steps_per_coupling
    );
    assert_eq!(report.bed, spec.count);
    assert_eq!(report.inserted, spec.insert_steps);
    // A few of the bed's top layer may leave the LIGGGHTS box; the bed stays.
    assert!(
        report.particles >= 5000 && report.particles <= report.bed + report.inserted,
        "{} particles",
        report.particles
    );
    assert!(report.liggghts_version.is_some());
    for f in [
        &report.first_step,
        &report.without_insertion,
        &report.with_insertion,
    ] {
        for (name, x) in [
            ("loop", f.liggghts_loop_ms),
            ("write", f.write_ms),
            ("handshake", f.handshake_ms),
            ("read", f.read_ms),
            ("exchange", f.exchange_ms),
            ("exchange over loop", f.exchange_over_loop),
        ] {
            assert!(x.is_finite() && x >= 0.0, "{name}: {x} ({})", per_step(f));
        }
        assert!(f.liggghts_loop_ms > 0.0, "{}", per_step(f));
        assert!(
            close(f.exchange_ms, f.write_ms + f.handshake_ms + f.read_ms),
            "{}",
            per_step(f)
        );
        assert!(
            close(f.exchange_over_loop, f.exchange_ms / f.liggghts_loop_ms),
            "{}",
            per_step(f)
        );
    }
}
