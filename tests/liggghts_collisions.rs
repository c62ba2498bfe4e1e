//! LIGGGHTS (through the backend) against Hertz physics, with the baseline material at a DEM
//! step of 1e-9 s (below the 1e-8 s the issue asks for).
//!
//! - head-on pair and wall impacts: restitution e within 1 %, and with e = 1 the contact
//!   time within 2 % of Hertz's 2.87 (m*^2 / (R* E*^2 v))^(1/5);
//! - an impact on an inclined fracture face (an STL mesh of the wedge): the same, with the
//!   wall's E* = E / (2 (1 - nu^2)), R* = R, m* = m;
//! - oblique wall impacts: at 45 degrees, angular momentum about the contact point is kept
//!   (v_t' + (2/5) R w' = v_t); past the sliding angle the tangential impulse is mu (1 + e) m v_n.

mod support;
use support::liggghts::*;

use fracseal::case::Case;
use fracseal::geometry::walls::{wedge_walls, Plane};
use fracseal::particles::liggghts::{Friction, Setup};
use fracseal::particles::ParticleSolver;
use fracseal::physics::contact::{hertz_contact_time, pair_effective, Material};
use fracseal::Vec3;

const DT: f64 = 1e-9;

fn box_setup(mat: Material, mu: f64) -> Setup {
    let size = 4e-3;
    Setup::closed_box(
        Vec3::repeat(-0.5 * size),
        Vec3::repeat(size),
        mat,
        DT,
        2.0 * R,
    )
    .with_friction(Friction {
        particle: mu,
        wall: mu,
    })
    .with_gravity(Vec3::zeros())
}

fn pct(a: f64, b: f64) -> f64 {
    100.0 * (a / b - 1.0)
}

#[test]
fn head_on_pair_restitution_and_hertz_time() {
    let v = 1.0;
    let mat = baseline();
    let m = mat.sphere_mass(R);
    let (r_eff, m_eff) = pair_effective(R, R, m, m);

    let (mut s, _dir) = liggghts_on(&box_setup(mat, 0.6));
    let imp = head_on(&mut s, R, v, DT);
    let e = (imp.velocity[1].x - imp.velocity[0].x) / (2.0 * v);
    println!(
        "head-on e = {e:.5} ({:+.3} %), contact {:.4e} s",
        pct(e, 0.5),
        imp.contact_time
    );
    assert!(pct(e, 0.5).abs() < 1.0, "restitution {e}");
    let (t_ref, e_ref, _) = hertz_normal_reference(
        m_eff,
        r_eff,
        mat.effective_youngs(),
        mat.damping_beta(),
        2.0 * v,
    );
    println!(
        "damped Hertz reference: contact {t_ref:.4e} s ({:+.3} %), e {e_ref:.5}",
        pct(imp.contact_time, t_ref)
    );
    assert!(pct(imp.contact_time, t_ref).abs() < 2.0);
    // Momentum: equal and opposite.
    assert!((imp.velocity[0].x + imp.velocity[1].x).abs() < 1e-9);

    let elastic = Material {
        restitution: 1.0,
        ..mat
    };
    let (mut s, _dir) = liggghts_on(&box_setup(elastic, 0.6));
    let imp = head_on(&mut s, R, v, DT);
    let t_h = hertz_contact_time(m_eff, r_eff, elastic.effective_youngs(), 2.0 * v);
    println!(
        "elastic head-on: contact {:.4e} s, Hertz {:.4e} s ({:+.3} %), e {:.5}",
        imp.contact_time,
        t_h,
        pct(imp.contact_time, t_h),
        imp.velocity[1].x / v
    );
    assert!(pct(imp.contact_time, t_h).abs() < 2.0);
    assert!(pct(imp.velocity[1].x, v).abs() < 0.1);
}

#[test]
fn box_wall_restitution_and_hertz_time() {
    let v = 1.0;
    let mat = baseline();
    let m = mat.sphere_mass(R);
    let floor = Vec3::new(0.0, 0.0, -2e-3);
    for (e, setup) in [
        (0.5, mat),
        (
            1.0,
            Material {
                restitution: 1.0,
                ..mat
            },
        ),
    ] {
        let (mut s, _dir) = liggghts_on(&box_setup(setup, 0.6));
        let imp = wall_impact(&mut s, R, floor, Vec3::z(), v, Vec3::zeros(), DT);
        let e_got = imp.velocity[0].z / v;
        let t_h = hertz_contact_time(m, R, setup.effective_youngs(), v);
        println!(
            "wall e {e}: got {e_got:.5} ({:+.3} %), contact {:.4e} s (Hertz elastic {:.4e})",
            pct(e_got, e),
            imp.contact_time,
            t_h
        );
        assert!(pct(e_got, e).abs() < 1.0);
        if e == 1.0 {
            assert!(pct(imp.contact_time, t_h).abs() < 2.0);
        }
    }
}

/// The baseline case's wedge without gravity at step `DT`, its face y = +w(x)/2 (an inclined
/// STL mesh for LIGGGHTS) and the point of that face at x = 50 mm, mid-height.
fn wedge_face() -> (Setup, Plane, Vec3) {
    let mut case = Case::default();
    case.fluid.gravity = 0.0;
    let mut setup = Setup::from_case(&case).expect("wedge setup");
    setup.dt = DT;
    let face = wedge_walls(&case.fracture)[0];
    assert_eq!(face.name, "face+");
    let x = 0.05;
    let point = Vec3::new(x, 0.5 * case.fracture.aperture(x), 0.0127);
    (setup, face, point)
}

#[test]
fn fracture_face_mesh_impact() {
    // The wedge of the baseline case: the face y = +w(x)/2 is an inclined STL mesh.
    let v = 1.0;
    let (mut setup, face, point) = wedge_face();
    let mat = setup.material;
    let m = mat.sphere_mass(R);
    for e in [0.5, 1.0] {
        setup.material.restitution = e;
        let (mut s, _dir) = liggghts_on(&setup);
        let imp = wall_impact(&mut s, R, point, face.normal, v, Vec3::zeros(), DT);
        let vn = imp.velocity[0].dot(&face.normal);
        let vt = (imp.velocity[0] - face.normal * vn).norm();
        let t_h = hertz_contact_time(m, R, mat.effective_youngs(), v);
        println!(
            "face mesh e {e}: rebound {:.5} ({:+.3} %), tangential {vt:.2e}, contact {:.4e} s ({:+.3} % of Hertz)",
            vn / v,
            pct(vn / v, e),
            imp.contact_time,
            pct(imp.contact_time, t_h)
        );
        assert!(pct(vn / v, e).abs() < 1.0);
        assert!(vt < 1e-6);
        if e == 1.0 {
            assert!(pct(imp.contact_time, t_h).abs() < 2.0);
        }
    }
}

#[test]
fn oblique_wall_impacts() {
    let mat = baseline();
    let mu = 0.6;
    let floor = Vec3::new(0.0, 0.0, -2e-3);
    let vn = 1.0;

    // 45 degrees: the tangential spring sticks; angular momentum about the contact point is
    // conserved up to the overlap's lever arm (delta / R ~ 1e-3).
    let (mut s, _dir) = liggghts_on(&box_setup(mat, mu));
    let imp = wall_impact(&mut s, R, floor, Vec3::z(), vn, Vec3::new(vn, 0.0, 0.0), DT);
    let (vt, w) = (imp.velocity[0].x, imp.omega[0].y);
    let l = vt + 0.4 * R * w;
    println!(
        "45 deg: v_t' = {vt:.5}, w' R = {:.5}, v_t' + 2/5 R w' = {l:.5} (1 expected), v_n' = {:.5}",
        w * R,
        imp.velocity[0].z
    );
    assert!(
        (l - vn).abs() < 5e-3,
        "angular momentum about the contact: {l}"
    );
    // It slows below the free-rolling 5/7 only through the spring's recoil; it must neither
    // stop nor keep its speed.
    assert!(vt > 0.3 && vt < 0.95, "v_t' = {vt}");
    assert!(pct(imp.velocity[0].z, 0.5).abs() < 2.0);

    // Past the sliding angle (v_t > 3.5 mu (1 + e) v_n) it slides throughout. LIGGGHTS caps
    // the tangential force at mu |F_n|, with the damped and unclamped F_n, which pulls at the
    // end of the contact: so delta v_t = mu * integral |F_n| dt / m, above mu (1 + e) v_n.
    // The reference integrates the damped Hertz normal contact; w' = (5/2) delta v_t / R.
    let vt0 = 5.0 * vn;
    let (mut s, _dir) = liggghts_on(&box_setup(mat, mu));
    let imp = wall_impact(
        &mut s,
        R,
        floor,
        Vec3::z(),
        vn,
        Vec3::new(vt0, 0.0, 0.0),
        DT,
    );
    let m = mat.sphere_mass(R);
    let (_, e_ref, abs_impulse) =
        hertz_normal_reference(m, R, mat.effective_youngs(), mat.damping_beta(), vn);
    let dvt = vt0 - imp.velocity[0].x;
    let expected = mu * abs_impulse;
    println!(
        "sliding: delta v_t = {dvt:.5}, mu int|F_n|/m = {expected:.5} ({:+.3} %), mu (1 + e) v_n = {:.5}, w R = {:.5}",
        pct(dvt, expected),
        mu * (1.0 + e_ref) * vn,
        imp.omega[0].y * R
    );
    // While the spring is under the cap, LIGGGHTS adds the tangential damping -gamma_t v_t on
    // top of it (uncapped), which at a 5 m/s slip adds impulse early and late in the contact:
    // measured +9.6 %. So the capped impulse is a lower bound, and the excess stays small.
    assert!(
        dvt > 0.99 * expected && dvt < 1.15 * expected,
        "delta v_t {dvt}"
    );
    assert!(pct(imp.omega[0].y * R, 2.5 * dvt).abs() < 1.0);
}

// ---- LIGGGHTS against the native DEM, the same measurement code on both ----

fn both(setup: &Setup, f: &dyn Fn(&mut dyn ParticleSolver) -> Impact) -> (Impact, Impact) {
    let (mut lig, _dir) = liggghts_on(setup);
    let l = f(&mut lig);
    let mut nat = native_on(setup);
    let n = f(&mut nat);
    (l, n)
}

/// Prints and checks LIGGGHTS's impact `l` against the native `n`: the rebound velocities
/// `(vl, vn)` within 1 %, the contact times within 2 %.
fn rebound_and_contact_agree(
    what: &str,
    lig_note: &str,
    nat_note: &str,
    (vl, vn): (f64, f64),
    l: &Impact,
    n: &Impact,
) {
    println!(
        "{what}: rebound LIGGGHTS{lig_note} {vl:.6} native{nat_note} {vn:.6} ({:+.3} %); contact {:.5e} vs {:.5e} s ({:+.3} %)",
        pct(vn, vl),
        l.contact_time,
        n.contact_time,
        pct(n.contact_time, l.contact_time)
    );
    assert!(pct(vn, vl).abs() < 1.0);
    assert!(pct(n.contact_time, l.contact_time).abs() < 2.0);
}

#[test]
fn native_agrees_on_head_on_pair() {
    let v = 1.0;
    let (l, n) = both(&box_setup(baseline(), 0.6), &|s| head_on(s, R, v, DT));
    let (vl, vn) = (l.velocity[1].x, n.velocity[1].x);
    rebound_and_contact_agree("head-on", "", "", (vl, vn), &l, &n);
    assert!(pct(n.velocity[0].x, l.velocity[0].x).abs() < 1.0);
}

#[test]
fn native_agrees_on_fracture_face_impact() {
    let v = 1.0;
    let (setup, face, point) = wedge_face();
    let (l, n) = both(&setup, &|s| {
        wall_impact(s, R, point, face.normal, v, Vec3::zeros(), DT)
    });
    let (vl, vn) = (
        l.velocity[0].dot(&face.normal),
        n.velocity[0].dot(&face.normal),
    );
    rebound_and_contact_agree("face", " (STL mesh)", " (plane)", (vl, vn), &l, &n);
}

#[test]
fn native_agrees_on_oblique_45_degree_wall_impact() {
    let vn0 = 1.0;
    let floor = Vec3::new(0.0, 0.0, -2e-3);
    let (l, n) = both(&box_setup(baseline(), 0.6), &|s| {
        wall_impact(s, R, floor, Vec3::z(), vn0, Vec3::new(vn0, 0.0, 0.0), DT)
    });
    let (tl, tn) = (l.velocity[0].x, n.velocity[0].x);
    let (wl, wn) = (l.omega[0].y, n.omega[0].y);
    println!(
        "45 deg: v_t' LIGGGHTS {tl:.6} native {tn:.6} ({:+.3} %); w' {wl:.2} vs {wn:.2} rad/s ({:+.3} %); v_n' {:.5} vs {:.5}",
        pct(tn, tl),
        pct(wn, wl),
        l.velocity[0].z,
        n.velocity[0].z
    );
    assert!(pct(tn, tl).abs() < 2.0);
    assert!(pct(wn, wl).abs() < 2.0);
    assert!(pct(n.velocity[0].z, l.velocity[0].z).abs() < 1.0);
}

#[test]
fn native_agrees_on_sliding_wall_impact() {
    // v_t = 5 v_n: slides through the contact, where the friction cap mu |F_n| acts.
    let vn0 = 1.0;
    let floor = Vec3::new(0.0, 0.0, -2e-3);
    let (l, n) = both(&box_setup(baseline(), 0.6), &|s| {
        wall_impact(
            s,
            R,
            floor,
            Vec3::z(),
            vn0,
            Vec3::new(5.0 * vn0, 0.0, 0.0),
            DT,
        )
    });
    let (tl, tn) = (l.velocity[0].x, n.velocity[0].x);
    let (wl, wn) = (l.omega[0].y, n.omega[0].y);
    println!(
        "sliding: v_t' LIGGGHTS {tl:.6} native {tn:.6} ({:+.3} %); w' {wl:.1} vs {wn:.1} rad/s ({:+.3} %)",
        pct(tn, tl),
        pct(wn, wl)
    );
    assert!(pct(tn, tl).abs() < 2.0);
    assert!(pct(wn, wl).abs() < 2.0);
}
