//! The packed bed of two sizes (issue 35): 1 mm and 0.5 mm spheres, half the solid volume
//! each, poured, frozen and flowed through as the one-size bed of tests/validate_ergun.rs.
//! At every velocity the simulated pressure gradient is within 3 % of the drag law's own value
//! for the measured eps field, each cell weighted by the share of its solids in each size
//! (per-particle Di Felice, each size at its own Re_p: src/validation/ergun/bed.rs); the gap to
//! Ergun at the bed's Sauter mean diameter d32 (0.667 mm) is printed beside it: per-particle Di
//! Felice is not Ergun at d32 by construction (DESIGN.md section 3; polydisperse corrections
//! such as van der Hoef et al. 2005 or Beetstra et al. 2007 are not offered).

mod support;

use fracseal::run::Backends;
use fracseal::validation::ergun::{self, ErgunSettings, Fines};

#[test]
fn two_size_bed_matches_the_drag_law_implied_gradient() {
    let t = std::time::Instant::now();
    let s = ErgunSettings {
        particles: 3200,
        width_d: 6.0,
        cells_across: 2,
        fines: Some(Fines {
            diameter: 0.5e-3,
            volume_fraction: 0.5,
        }),
        ..ErgunSettings::default()
    };
    let radii = s.radii();
    let fines = radii.iter().filter(|r| **r < 0.4e-3).count();
    let v = |r: f64| r.powi(3);
    let fine_volume: f64 = radii.iter().filter(|r| **r < 0.4e-3).map(|r| v(*r)).sum();
    let all_volume: f64 = radii.iter().map(|r| v(*r)).sum();
    println!(
        "{} spheres, {fines} of them fines ({:.3} of the solid volume), d32 {:.4} mm",
        radii.len(),
        fine_volume / all_volume,
        1e3 * s.sauter_diameter()
    );
    assert!((fine_volume / all_volume - 0.5).abs() < 0.01);
    let r = ergun::validate(&s, &Backends::native()).unwrap();
    support::print_bed(&r, t);
    for p in &r.points {
        println!(
            "U {:.1e} m/s: simulated {:+.2} % from the drag law's implied value and {:+.2} % from Ergun at d32 (the implied value itself {:+.2} % from Ergun)",
            p.superficial_velocity, p.error_implied, p.error_ergun, p.implied_vs_ergun
        );
    }
    assert!(
        r.mean_eps > 0.3 && r.mean_eps < 0.5,
        "a random packed bed: eps {}",
        r.mean_eps
    );
    assert!(r.columns.len() >= 3, "{} measured columns", r.columns.len());
    assert!(r.pour.final_max_speed < r.pour.rest_speed);
    support::assert_bed_points(&r, s.velocities.len());
}
