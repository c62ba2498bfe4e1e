//! The Ergun packed bed (issue 4, part 2), release profile:
//! `cargo test --profile release-test --test validate_ergun -- --nocapture`.
//! A poured, frozen random bed; at every velocity the simulated pressure gradient is within
//! 3 % of the drag law's own value for the measured eps field (cell by cell, full C_d(Re_p) and
//! chi(Re_p)); the gap to Ergun is printed beside the paper's "within 10 %".

mod support;

use fracseal::run::Backends;
use fracseal::validation::ergun::{self, ErgunSettings};

#[test]
fn packed_bed_matches_the_di_felice_implied_gradient() {
    let t = std::time::Instant::now();
    let s = ErgunSettings::default();
    let r = ergun::validate(&s, &Backends::native()).unwrap();
    support::print_bed(&r, t);
    assert!(
        r.mean_eps > 0.36 && r.mean_eps < 0.5,
        "a random packed bed: eps {}",
        r.mean_eps
    );
    assert!(r.columns.len() >= 3, "{} measured columns", r.columns.len());
    assert!(r.pour.final_max_speed < r.pour.rest_speed);
    support::assert_bed_points(&r, s.velocities.len());
}
