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
    println!("{}", ergun::table(&r));
    println!(
        "pour: {:.3} s simulated in {} DEM steps of {:.2e} s ({:.1} s wall); whole test {:.1} s",
        r.pour.simulated_s,
        r.pour.dem_steps,
        r.pour.dem_step_s,
        r.pour_seconds,
        t.elapsed().as_secs_f64()
    );
    for c in &r.columns {
        println!(
            "  column at {:5.2} mm: eps {:.4}, simulated {:.4e} Pa/m, implied {:.4e} ({:+.2} %)",
            c.x * 1e3,
            c.eps,
            c.simulated,
            c.implied,
            100.0 * (c.simulated / c.implied - 1.0)
        );
    }
    assert!(
        r.mean_eps > 0.36 && r.mean_eps < 0.5,
        "a random packed bed: eps {}",
        r.mean_eps
    );
    assert!(r.columns.len() >= 3, "{} measured columns", r.columns.len());
    assert!(r.pour.final_max_speed < r.pour.rest_speed);
    support::assert_bed_points(&r, s.velocities.len());
}
