//! The resolved wedge (50 x 16 x 41 cells) of the native fluid solver against lubrication +
//! side walls + inertia (src/physics/flow_reference.rs), and its ratio to the one-cell mesh.
//! A file of its own: it is the slowest fluid test. Run with `cargo test --profile release-test`.

mod support;
use support::fluid::*;

#[test]
fn resolved_wedge_matches_lubrication_side_walls_and_inertia() {
    let mu = 0.15;
    let (dp, _) = wedge_drop(mu, 16, 41, 1e-3, 10, 1e-6);
    let w = baseline_wedge(mu);
    let reference = w.resolved_drop();
    let err = dp / reference - 1.0;
    println!(
        "resolved wedge: dp {dp:.0} Pa; reference {reference:.0} Pa = lubrication {:.0} + side \
         walls {:.0} + inertia {:.0}; error {:+.3} %",
        w.lubrication_drop(),
        w.side_wall_correction(),
        w.inertia_drop(),
        100.0 * err
    );
    assert!(
        err.abs() < 0.02,
        "resolved wedge off by {:.3} %",
        100.0 * err
    );
    let (one, _) = wedge_drop(mu, 1, 13, 0.01, 2, 1e-8);
    println!(
        "resolved (50x16x41) / one-cell (50x1x13) pressure drop at {mu} Pa s: {:.3}",
        dp / one
    );
}
