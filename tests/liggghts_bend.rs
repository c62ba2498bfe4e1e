//! The inlet bend: where the straight inlet channel meets the fracture face (x = 0), a
//! particle touching the face must feel one wall contact, not one from the face and one from
//! the channel wall's extension.

mod support;
use support::liggghts::*;

use fracseal::case::Case;
use fracseal::geometry::walls::wedge_walls;
use fracseal::particles::liggghts::Setup;
use fracseal::physics::contact::hertz_contact_time;
use fracseal::Vec3;

#[test]
fn impact_at_the_inlet_bend_is_a_single_contact() {
    let dt = 1e-9;
    let v = 1.0;
    let mut case = Case::default();
    case.fluid.gravity = 0.0;
    case.particles.restitution = 1.0;
    let mut setup = Setup::from_case(&case).unwrap();
    setup.dt = dt;
    let face = wedge_walls(&case.fracture)[0];
    let mat = setup.material;
    let m = mat.sphere_mass(R);
    let t_h = hertz_contact_time(m, R, mat.effective_youngs(), v);
    for x in [2e-6, -2e-6, 1e-3] {
        let (mut s, _dir) = liggghts_on(&setup);
        let (point, n) = if x > 0.0 {
            (
                Vec3::new(x, 0.5 * case.fracture.aperture(x), 0.0127),
                face.normal,
            )
        } else {
            (
                Vec3::new(x, 0.5 * case.fracture.inlet_width, 0.0127),
                -Vec3::y(),
            )
        };
        let imp = wall_impact(&mut s, R, point, n, v, Vec3::zeros(), dt);
        let nat = wall_impact(&mut native_on(&setup), R, point, n, v, Vec3::zeros(), dt);
        println!(
            "x = {x:e}: contact LIGGGHTS {:.4e} s ({:+.2} % of Hertz), native {:.4e} s; rebound {:?} vs {:?}",
            imp.contact_time,
            100.0 * (imp.contact_time / t_h - 1.0),
            nat.contact_time,
            imp.velocity[0],
            nat.velocity[0]
        );
        assert!((imp.contact_time / t_h - 1.0).abs() < 0.02);
        assert!((nat.contact_time / imp.contact_time - 1.0).abs() < 0.02);
        assert!((nat.velocity[0] - imp.velocity[0]).norm() < 0.01 * v);
    }
}
