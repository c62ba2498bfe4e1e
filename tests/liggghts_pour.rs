//! About 2,000 soft spheres (E = 10 MPa) poured into a box and settled under gravity through
//! the LIGGGHTS backend, from particles the test creates. The settled bulk packing fraction of
//! frictional (mu = 0.6) monodisperse spheres lies between random loose and random close
//! packing, lowered a little by the walls of a box ten diameters wide.

mod liggghts_common;
use liggghts_common::*;

use fracseal::particles::liggghts::Setup;
use fracseal::Vec3;

#[test]
fn pour_settles_to_a_random_packing() {
    let p = pour(2000);
    let setup = Setup::closed_box(
        p.origin,
        p.size,
        p.material,
        p.friction,
        p.friction,
        Vec3::new(0.0, 0.0, -9.81),
        p.dt,
        2.0 * p.radius,
    );
    let (mut s, _dir) = liggghts_on(&setup);
    let (phi, surface, speed, wall) = run_pour(&mut s, &p, 0.4);
    println!(
        "LIGGGHTS pour: packing fraction {phi:.4}, surface {:.2} mm, mean speed {speed:.2e} m/s, {wall:.1} s",
        surface * 1e3
    );
    assert!(speed < 5e-3, "not settled: mean speed {speed}");
    assert!(phi > 0.50 && phi < 0.64, "packing fraction {phi}");
    // The surface matches the packing: N V_p = phi A h (within the wall-layer slack).
    let vp = 4.0 / 3.0 * std::f64::consts::PI * p.radius.powi(3);
    let h = 2000.0 * vp / (phi * p.size.x * p.size.y);
    assert!((surface / h - 1.0).abs() < 0.1, "surface {surface} vs {h}");
}
