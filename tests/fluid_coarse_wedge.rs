//! The single-phase fluid on coarse wedges (issue 28): the native solver's steady field at the
//! production step (1e-5 s) against Debian's stock simpleFoam (SIMPLEC, `consistent yes`) run
//! through the generated Allrun, on every shipped mesh (the quick, CI and baseline cases) and
//! on the quick wedge refined along x (nx = 5, 10, 20, 40).
//!
//! On coarse meshes stock's own answer moves with its under-relaxation (at nx = 5: about
//! 7,850 / 8,070 / 8,360 Pa at U relaxation 0.9 / 0.7 / 0.5), so each mesh runs stock at all
//! three and the checks are:
//! - nx < 10: the native pressure difference inside stock's band, widened by 1 %;
//! - nx >= 10: within 3 % of stock's default (0.9), and every cell velocity within 3 %;
//! - no odd-even ripple: the largest second difference along x of U times the cell's mean
//!   aperture at most 2 % of its mean (the decoupled solver's cell velocities alternated by
//!   +-40 %, a second difference of about 90 %). U times the aperture is not constant on the
//!   coarse meshes for any cell-centred solver (stock's varies by 5 % at nx = 5: a cell
//!   velocity is not q over the cell's mean aperture in a converging channel), so the ripple
//!   is measured by the second difference; stock's own is 1.7-2.5 % at nx = 5-10, from the
//!   smooth trend near the outlet.
//! - The steady state independent of the step: dt = 1e-4, 1e-5 and 1e-6 s within 0.1 % on the
//!   quick and the baseline meshes.
//!
//! Needs scripts/setup-openfoam.sh (the tests fail, saying so, without it).

mod support;

use fracseal::case::Case;
use fracseal::fluid::native::NativeFluid;
use fracseal::fluid::{CouplingFields, FluidSolver};
use fracseal::geometry::Mesh;
use std::path::{Path, PathBuf};
use std::process::Command;
use support::openfoam::*;

const DT: f64 = 1e-5;
/// Stock simpleFoam's U relaxation factors: the generated case's (0.9) and two others.
const RELAXATION: [f64; 3] = [0.9, 0.7, 0.5];

/// The case file with its mesh set along x (`None`: the file's own).
fn case_with(file: &str, nx: Option<usize>) -> (Case, PathBuf, Vec<String>) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(file);
    let mut case = Case::load(&path).unwrap_or_else(|e| panic!("{e}"));
    let mut sets = Vec::new();
    if let Some(nx) = nx {
        case.mesh.nx = nx;
        sets.push(format!("mesh.nx={nx}"));
    }
    (case, path, sets)
}

/// Stock simpleFoam through the generated Allrun at U relaxation `relax`: (p Pa, U x) per cell.
fn stock(path: &Path, sets: &[String], case: &Case, relax: f64) -> (Vec<f64>, Vec<f64>) {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("gen");
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_fracseal"));
    cmd.arg("generate").arg(path).arg("--out").arg(&out);
    for s in sets {
        cmd.args(["--set", s]);
    }
    let o = cmd.output().unwrap();
    assert!(o.status.success(), "fracseal generate: {o:?}");
    let of = out.join("openfoam");
    foam_set(
        &of,
        "system/fvSolution",
        "relaxationFactors/equations/U",
        &format!("{relax}"),
    );
    let o = Command::new(of.join("Allrun"))
        .env("WM_PROJECT_DIR", "/usr/share/openfoam")
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "Allrun at relaxation {relax}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    let sp = of.join("single-phase");
    let p = latest_pressure(case, &sp);
    let last = latest_time(&sp);
    let n = Mesh::wedge(case).n_cells();
    let u = fracseal::io::foam::read_vector_field(&sp.join(last).join("U"), n)
        .unwrap_or_else(|e| panic!("{e:#}"));
    (p, u.iter().map(|v| v.x).collect())
}

/// The native solver stepped at `dt` for `time` seconds of flow from `start` (or from rest):
/// its state and the pressure difference. Asserts that the last tenth of the run changed the
/// pressure difference by less than 1e-6 (relative): the field is steady.
fn native_steady(
    case: &Case,
    dt: f64,
    time: f64,
    start: Option<NativeFluid>,
) -> (NativeFluid, f64) {
    let mut fluid = start.unwrap_or_else(|| native(case));
    let fields = CouplingFields::clear(fluid.mesh().n_cells());
    let steps = (time / dt).round() as usize;
    let mut at_nine_tenths = f64::NAN;
    for n in 0..steps {
        fluid.step(dt, &fields).unwrap_or_else(|e| panic!("{e:#}"));
        if n + 1 == steps * 9 / 10 {
            at_nine_tenths = fluid.inlet_outlet_pressure_difference();
        }
    }
    let dp = fluid.inlet_outlet_pressure_difference();
    assert!(
        ((dp - at_nine_tenths) / dp).abs() < 1e-6,
        "not steady after {time} s at dt = {dt}: {at_nine_tenths} -> {dp} Pa"
    );
    (fluid, dp)
}

/// The mid-height row of cells along x: (cell, mean aperture of the cell).
fn row(case: &Case, mesh: &Mesh) -> Vec<(usize, f64)> {
    let dx = case.fracture.length / mesh.nx as f64;
    let dz = case.fracture.height / mesh.nz as f64;
    (0..mesh.nx)
        .map(|i| {
            let c = mesh.cell(i, 0, mesh.nz / 2);
            (c, mesh.cell_volumes[c] / (dx * dz))
        })
        .collect()
}

/// Largest |second difference| of U w along the row over its mean: the odd-even part.
fn ripple(uw: &[f64]) -> f64 {
    let mean = uw.iter().sum::<f64>() / uw.len() as f64;
    uw.windows(3)
        .map(|w| (w[0] - 2.0 * w[1] + w[2]).abs())
        .fold(0.0, f64::max)
        / mean
}

fn check_mesh(file: &str, nx: Option<usize>) {
    require_openfoam();
    let (case, path, sets) = case_with(file, nx);
    let mesh = Mesh::wedge(&case);
    let (fluid, dp) = native_steady(&case, DT, 0.5, None);
    let stocks: Vec<_> = RELAXATION
        .iter()
        .map(|&r| stock(&path, &sets, &case, r))
        .collect();
    let stock_dp: Vec<f64> = stocks
        .iter()
        .map(|(p, _)| pressure_drop(&mesh, p))
        .collect();
    let (lo, hi) = (
        stock_dp.iter().cloned().fold(f64::INFINITY, f64::min),
        stock_dp.iter().cloned().fold(f64::NEG_INFINITY, f64::max),
    );
    let err = dp / stock_dp[0] - 1.0;
    println!(
        "{file} nx = {}: native {dp:.1} Pa; stock simpleFoam {:.1} / {:.1} / {:.1} Pa at U \
         relaxation 0.9 / 0.7 / 0.5: native {:+.2} % against 0.9",
        mesh.nx,
        stock_dp[0],
        stock_dp[1],
        stock_dp[2],
        100.0 * err
    );
    let cells = row(&case, &mesh);
    let (p_stock, u_stock) = &stocks[0];
    let mut worst_u = 0.0f64;
    let (mut uw_native, mut uw_stock) = (Vec::new(), Vec::new());
    println!("    x mm   U native  U stock   (diff)   p native  p stock   Pa");
    for &(c, w) in &cells {
        let (un, us) = (fluid.velocity()[c].x, u_stock[c]);
        let du = un / us - 1.0;
        worst_u = worst_u.max(du.abs());
        uw_native.push(un * w);
        uw_stock.push(us * w);
        println!(
            "  {:6.2} {:9.4} {:9.4} ({:+.2} %) {:9.1} {:9.1}",
            1e3 * mesh.cell_centres[c].x,
            un,
            us,
            100.0 * du,
            fluid.pressure()[c],
            p_stock[c]
        );
    }
    let span = |v: &[f64]| {
        v.iter().cloned().fold(f64::NEG_INFINITY, f64::max)
            / v.iter().cloned().fold(f64::INFINITY, f64::min)
            - 1.0
    };
    println!(
        "  U w along x: native varies {:.2} %, odd-even part {:.2} %; stock {:.2} %, {:.2} %",
        100.0 * span(&uw_native),
        100.0 * ripple(&uw_native),
        100.0 * span(&uw_stock),
        100.0 * ripple(&uw_stock)
    );
    if mesh.nx < 10 {
        assert!(
            dp > 0.99 * lo && dp < 1.01 * hi,
            "native {dp:.1} Pa outside stock's band {lo:.1}..{hi:.1} Pa widened by 1 %"
        );
    } else {
        assert!(
            err.abs() < 0.03,
            "native {:+.2} % against stock",
            100.0 * err
        );
        assert!(
            worst_u < 0.03,
            "a cell velocity {:.2} % from stock's",
            100.0 * worst_u
        );
    }
    assert!(
        ripple(&uw_native) < 0.02,
        "odd-even ripple {:.2} % in U w along x",
        100.0 * ripple(&uw_native)
    );
}

#[test]
fn quick_nx5_against_stock_simple_foam() {
    check_mesh("cases/wedge-quick.toml", None);
}

#[test]
fn quick_nx10_against_stock_simple_foam() {
    check_mesh("cases/wedge-quick.toml", Some(10));
}

#[test]
fn quick_nx20_against_stock_simple_foam() {
    check_mesh("cases/wedge-quick.toml", Some(20));
}

#[test]
fn quick_nx40_against_stock_simple_foam() {
    check_mesh("cases/wedge-quick.toml", Some(40));
}

#[test]
fn ci_against_stock_simple_foam() {
    check_mesh("cases/wedge-ci.toml", None);
}

#[test]
fn baseline_against_stock_simple_foam() {
    check_mesh("cases/wedge-baseline.toml", None);
}

/// dt = 1e-4, 1e-5, 1e-6 s: the steady pressure difference within 0.1 %. Each finer step
/// starts from the coarser one's steady state (the steady state is unique; the warm start
/// only saves steps) and runs 0.2 s of flow, about ten of the slowest relaxation times
/// (the wall friction of the narrowest cells).
fn check_step_independence(file: &str) {
    let (case, _, _) = case_with(file, None);
    let (f4, dp4) = native_steady(&case, 1e-4, 0.5, None);
    let (f5, dp5) = native_steady(&case, 1e-5, 0.2, Some(f4));
    let (_, dp6) = native_steady(&case, 1e-6, 0.2, Some(f5));
    let all = [dp4, dp5, dp6];
    let spread = all.iter().cloned().fold(f64::NEG_INFINITY, f64::max)
        / all.iter().cloned().fold(f64::INFINITY, f64::min)
        - 1.0;
    println!(
        "{file}: steady pressure difference {dp4:.2} / {dp5:.2} / {dp6:.2} Pa at dt = 1e-4 / \
         1e-5 / 1e-6 s: spread {:.3} %",
        100.0 * spread
    );
    assert!(spread < 1e-3, "spread {:.3} %", 100.0 * spread);
}

#[test]
fn quick_steady_state_does_not_depend_on_the_step() {
    check_step_independence("cases/wedge-quick.toml");
}

#[test]
fn baseline_steady_state_does_not_depend_on_the_step() {
    check_step_independence("cases/wedge-baseline.toml");
}
