//! The Ergun packed bed (issue 4, part 2), release profile:
//! `cargo test --profile release-test --test validate_ergun -- --nocapture`.
//! A poured, frozen bed; every velocity within 3 % of the drag law's own value for the measured
//! eps field; the gap to Ergun printed beside the paper's "within 10 %".

use fracseal::validation::ergun::{self, ErgunSettings};
use fracseal::validation::NativeBackends;

#[test]
#[ignore = "issue 4 open: the pour of 1,500 spheres does not come to rest within its cap yet, so no Ergun figures exist; run with --ignored"]
fn packed_bed_matches_the_di_felice_implied_gradient() {
    let r = ergun::validate(&ErgunSettings::default(), &NativeBackends).unwrap();
    println!("{}pour {:.1} s", ergun::table(&r), r.pour_seconds);
    assert!(
        r.mean_eps > 0.36 && r.mean_eps < 0.5,
        "a random packed bed: eps {}",
        r.mean_eps
    );
    for p in &r.points {
        assert!(p.reynolds < 1.0);
        assert!(
            p.error_implied.abs() <= 3.0,
            "U {}: {:+.2} %",
            p.superficial_velocity,
            p.error_implied
        );
    }
}
