//! About 2,000 soft spheres (E = 10 MPa, d = 2 mm) poured into a box and settled under
//! gravity, on LIGGGHTS (through the backend) and on the native DEM, from the same created
//! particles. The settled bulk packing fraction of frictional (mu = 0.6) monodisperse spheres
//! lies between random loose and random close packing, lowered a little by the walls of a box
//! ten diameters wide; the two backends must agree within 2 %.

mod support;
use support::liggghts::*;

use fracseal::particles::liggghts::{Friction, Setup};
use fracseal::Vec3;

#[test]
fn pour_settles_to_the_same_random_packing_on_both_backends() {
    let p = pour(2000);
    let setup = Setup::closed_box(p.origin, p.size, p.material, p.dt, 2.0 * p.radius)
        .with_friction(Friction {
            particle: p.friction,
            wall: p.friction,
        })
        .with_gravity(Vec3::new(0.0, 0.0, -9.81));
    let (mut lig, _dir) = liggghts_on(&setup);
    let (pl, sl, vl, wl) = run_pour(&mut lig, &p, 0.4);
    drop(lig);
    println!(
        "LIGGGHTS pour: packing fraction {pl:.4}, surface {:.2} mm, mean speed {vl:.2e} m/s, {wl:.1} s",
        sl * 1e3
    );
    assert!(vl < 5e-3, "not settled: mean speed {vl}");
    assert!(pl > 0.50 && pl < 0.64, "packing fraction {pl}");
    // The surface matches the packing: N V_p = phi A h (within the wall-layer slack).
    let vp = fracseal::physics::sphere_volume(p.radius);
    let h = p.particles.len() as f64 * vp / (pl * p.size.x * p.size.y);
    assert!((sl / h - 1.0).abs() < 0.1, "surface {sl} vs {h}");

    let (pn, sn, vn, wn) = run_pour(&mut native_on(&setup), &p, 0.4);
    println!(
        "native pour:   packing fraction {pn:.4} ({:+.2} % from LIGGGHTS), surface {:.2} mm, mean speed {vn:.2e} m/s, {wn:.1} s",
        100.0 * (pn / pl - 1.0),
        sn * 1e3
    );
    assert!(vn < 5e-3, "native not settled: {vn}");
    assert!((pn / pl - 1.0).abs() < 0.02);
}
