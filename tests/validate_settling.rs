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
