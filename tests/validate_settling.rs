//! Single-sphere settling (issue 4, part 1), release profile:
//! `cargo test --profile release-test --test validate_settling -- --nocapture`.
//! Every case within 2 % of the drag law's own terminal velocity with the undisturbed-velocity
//! correction; the gaps to Concha per case and as a mean beside the paper's 7.30 %.

use fracseal::validation::settling::{self, SettlingSettings};
use fracseal::validation::NativeBackends;

#[test]
fn six_settling_cases_within_two_percent_of_the_drag_law() {
    let s = SettlingSettings::default();
    let rows: Vec<_> = settling::cases()
        .iter()
        .map(|c| settling::validate(c, &s, &NativeBackends).unwrap())
        .collect();
    println!("{}", settling::table(&rows));
    for r in &rows {
        println!(
            "{}: drift {:+.3} %, eps {:.4}, {} steps of {:.2e} s, {:.1} s",
            r.case.label(),
            100.0 * r.corrected.drift,
            r.corrected.eps,
            r.corrected.steps,
            r.corrected.cfd_step,
            r.corrected.seconds + r.uncorrected.seconds
        );
    }
    for r in &rows {
        assert!(
            r.error_drag_law.abs() <= 2.0,
            "{}: {:+.2} %",
            r.case.label(),
            r.error_drag_law
        );
    }
}
