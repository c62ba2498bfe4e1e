//! Single-sphere settling (issue 4, part 1), release profile:
//! `cargo test --profile release-test --test validate_settling -- --nocapture`.
//! Every case within 2 % of the drag law's own terminal velocity with the undisturbed-velocity
//! correction; the gaps to Concha per case and as a mean beside the paper's 7.30 %.

use fracseal::run::Backends;
use fracseal::validation::settling::{self, SettlingSettings};

fn run_cases(keep: impl Fn(&settling::SettlingCase) -> bool) -> Vec<settling::SettlingResult> {
    let s = SettlingSettings::default();
    let rows: Vec<_> = settling::cases()
        .iter()
        .filter(|c| keep(c))
        .map(|c| settling::validate(c, &s, &Backends::native()).unwrap())
        .collect();
    println!("{}", settling::table(&rows));
    for r in &rows {
        println!(
            "{}: drift {:+.3} %, eps {:.4}, {} steps of {:.2e} s, {:.1} s (with the correction {:.1} s, {} class(es) measured in {} fluid steps)",
            r.case.label(),
            100.0 * r.corrected.drift,
            r.corrected.eps,
            r.corrected.steps,
            r.corrected.cfd_step,
            r.corrected.seconds + r.uncorrected.seconds,
            r.corrected.seconds,
            r.corrected.self_response_classes,
            r.corrected.self_response_steps
        );
    }
    rows
}

/// Issue 4, part 1: every case within 2 % of the drag law's own terminal velocity with the
/// undisturbed-velocity correction (the coupler setting); below Re 1 the correction must also
/// remove most of the uncorrected error (15-23 %). The gaps to Concha are printed in the table.
#[test]
fn six_settling_cases_within_two_percent_of_the_drag_law() {
    let rows = run_cases(|_| true);
    assert_eq!(rows.len(), 6);
    for r in &rows {
        assert!(
            r.error_drag_law.abs() <= 2.0,
            "{}: {:+.2} % (uncorrected {:+.2} %)",
            r.case.label(),
            r.error_drag_law,
            r.error_drag_law_uncorrected
        );
        assert!(
            r.corrected.drift.abs() < 0.01,
            "{}: not terminal",
            r.case.label()
        );
        if r.reynolds < 1.0 {
            assert!(
                r.error_drag_law_uncorrected > 10.0
                    && r.error_drag_law.abs() < r.error_drag_law_uncorrected / 5.0,
                "{}: {:+.2} % against {:+.2} % uncorrected",
                r.case.label(),
                r.error_drag_law,
                r.error_drag_law_uncorrected
            );
        }
    }
    let (sim, law) = settling::mean_concha_gaps(&rows);
    assert!(sim.is_finite() && law.is_finite());
}

/// Each size settles at its own drag-law velocity (issue 35): a 1 mm and a 0.5 mm sphere
/// (Stokes regime, 1 Pa s) in the 1 mm case's box, each alone at its place off the axis, within
/// the single-sphere tolerance of 2 % of Di Felice's terminal velocity for its own diameter,
/// with the undisturbed-velocity correction: the per-particle drag follows each particle's
/// diameter. Side by side (two cells apart) the 1 mm sphere still does (its drag is 8 times the
/// small one's); the 0.5 mm one is slowed by the large one's return flow in the 25 d box,
/// printed, not asserted (measured -6.2 % against -0.2 % alone: a hydrodynamic interaction of
/// the confined box, not a drag-law error).
#[test]
fn each_size_settles_at_its_own_drag_law_velocity() {
    let c = settling::SettlingCase {
        diameter: 1e-3,
        particle_density: 2700.0,
        fluid_density: 1000.0,
        viscosity: 1.0,
    };
    let small = settling::SettlingCase {
        diameter: 0.5e-3,
        ..c
    };
    let d = c.diameter;
    let place = [(c, 7.5 * d), (small, 17.5 * d)];
    let error =
        |case: &settling::SettlingCase, v: f64| 100.0 * (v / case.drag_law_velocity() - 1.0);
    for (case, x) in &place {
        let alone = settling::run_spheres(
            &c,
            &[(case.diameter, Some(*x))],
            &SettlingSettings::default(),
            &Backends::native(),
        )
        .unwrap();
        let err = error(case, alone[0].velocity);
        println!(
            "d {:.1} mm alone at x = {:.1} mm: {err:+.2} % against its drag law",
            1e3 * case.diameter,
            1e3 * x
        );
        assert!(err.abs() <= 2.0, "d {}: {err:+.2} %", case.diameter);
    }
    let both = settling::run_spheres(
        &c,
        &[(d, Some(place[0].1)), (small.diameter, Some(place[1].1))],
        &SettlingSettings::default(),
        &Backends::native(),
    )
    .unwrap();
    let (large_err, small_err) = (error(&c, both[0].velocity), error(&small, both[1].velocity));
    println!("side by side: d 1.0 mm {large_err:+.2} %, d 0.5 mm {small_err:+.2} % (the large one's return flow)");
    assert!(
        large_err.abs() <= 2.0,
        "d 1 mm beside the small one: {large_err:+.2} %"
    );
}
