//! Steady laminar flow of the native fluid solver against the reference formulas
//! (src/physics/flow_reference.rs): a straight slot against the rectangular-duct series, the
//! resolved wedge against lubrication + side walls + inertia, and the production one-cell-thick
//! wedge against its own analytic value. Run with `cargo test --profile release-test`.

mod support;
use support::fluid::*;

#[test]
fn slot_matches_rectangular_duct_series() {
    // Gap w across y, height 25 w across z, 28 w long; Re = rho U w / mu = 0.5.
    let (w, nyc, nzc, nx) = (1.0e-3, 20, 56, 28);
    let (h, length) = (25.0 * w, 28.0 * w);
    let (rho, mu, u) = (1000.0, 0.02, 0.01);
    let patches = Mesh::duct_patches();
    let mesh = Mesh::cuboid(
        Vec3::zeros(),
        Vec3::new(length, w, h),
        nx,
        nyc,
        nzc,
        patches,
    );
    // relTol 0: the finer slot cells diverged with relTol 0.01 at dt = 0.01 s.
    let settings = NativeFluidSettings {
        n_correctors: 10,
        ..Default::default()
    };
    let mut fluid = NativeFluid::new(mesh, props(rho, mu, u), settings).unwrap();
    let fields = CouplingFields::clear(fluid.mesh().n_cells());
    let t = Instant::now();
    let r = fluid.run_to_steady(2e-3, &fields, 1e-7, 300).unwrap();
    let q = u * w * h;
    assert!((r.last.inlet_flow / q - 1.0).abs() < 1e-12);

    // Area-weighted mean p_rgh over cell planes at least 10 gaps from the inlet (past the
    // plug inlet's odd-even ripple) and 5 from the outlet, an even number of cells apart.
    let m = fluid.mesh();
    let plane_mean = |i: usize| {
        let (mut s, mut a) = (0.0, 0.0);
        for k in 0..m.nz {
            for j in 0..m.ny {
                let c = m.cell(i, j, k);
                let area = m.cell_volumes[c];
                s += fluid.pressure()[c] * area;
                a += area;
            }
        }
        (s / a, m.cell_centres[m.cell(i, 0, 0)].x)
    };
    let i1 = (0..m.nx)
        .find(|&i| m.cell_centres[m.cell(i, 0, 0)].x >= 10.0 * w)
        .unwrap();
    let mut i2 = (0..m.nx)
        .rev()
        .find(|&i| m.cell_centres[m.cell(i, 0, 0)].x <= length - 5.0 * w)
        .unwrap();
    if (i2 - i1) % 2 == 1 {
        i2 -= 1;
    }
    let ((p1, x1), (p2, x2)) = (plane_mean(i1), plane_mean(i2));
    let dpdx = (p2 - p1) / (x2 - x1);
    let reference = duct_pressure_gradient(mu, w, h, q);
    let err = dpdx / reference - 1.0;
    println!(
        "slot {nx}x{nyc}x{nzc}: {} steps in {:.2} s; dp/dx = {dpdx:.3} Pa/m between x = {x1:.4} \
         and {x2:.4} m, duct series {reference:.3} Pa/m (plates {:.3}): error {:+.3} %",
        r.steps,
        t.elapsed().as_secs_f64(),
        -12.0 * mu * u / (w * w),
        100.0 * err
    );
    assert!(err.abs() < 0.015, "slot dp/dx off by {:.3} %", 100.0 * err);
}

#[test]
fn one_cell_wedge_matches_plug_flow_value() {
    for mu in [0.01, 0.15] {
        let (dp, _) = wedge_drop(mu, 1, 13, 0.01, 2, 1e-8);
        let reference = baseline_wedge(mu).one_cell_drop();
        let err = dp / reference - 1.0;
        println!(
            "one-cell wedge mu {mu}: dp {dp:.1} Pa, reference {reference:.1} Pa, error {:+.3} %",
            100.0 * err
        );
        assert!(
            err.abs() < 0.01,
            "one-cell wedge off by {:.3} %",
            100.0 * err
        );
    }
}

#[test]
fn production_step_is_stable_and_heads_for_the_steady_drop() {
    let mu = 0.01;
    let (steady, _) = wedge_drop(mu, 1, 13, 0.01, 2, 1e-8);
    let mesh = Mesh::wedge(&Case::default());
    let mut fluid =
        NativeFluid::new(mesh, props(1700.0, mu, 1.0), NativeFluidSettings::default()).unwrap();
    let fields = CouplingFields::clear(fluid.mesh().n_cells());
    let dt = 1e-5;
    let t = Instant::now();
    let mut drops = Vec::new();
    for n in 0..200 {
        let r = fluid.step(dt, &fields).unwrap();
        assert!(r.continuity_error < 1e-8, "step {n}: {r:?}");
        let umax = fluid
            .velocity()
            .iter()
            .map(|u| u.norm())
            .fold(0.0, f64::max);
        // Continuity alone needs U_in w_in / w_out = 2.94 m/s at the outlet.
        assert!(umax < 5.0, "step {n}: |U| reached {umax}");
        drops.push(fluid.inlet_outlet_pressure_difference());
    }
    let us = t.elapsed().as_secs_f64() / 200.0 * 1e6;
    let gap = |d: f64| (d / steady - 1.0).abs();
    println!(
        "dt 1e-5 on 50x1x13 at mu {mu}: dp after 10 / 50 / 200 steps = {:.1} / {:.1} / {:.1} Pa, \
         steady (dt 0.01) {steady:.1} Pa; {us:.0} us per step",
        drops[9], drops[49], drops[199]
    );
    assert!(
        gap(drops[199]) < 0.01,
        "dp after 200 steps {:.1}",
        drops[199]
    );
    assert!(gap(drops[199]) <= gap(drops[9]) + 1e-4);
}
