//! Issue 7, "validation on the external pair": single-sphere settling (issue 4's set-up,
//! `fracseal::validation::settling`) on openfoam + liggghts against the native pair, with the
//! same case, settings and coupler. In every one of the six cases, the external run's error
//! against the drag law's own terminal velocity lies within 1 percentage point of the native
//! run's.
//!
//! Release profile: `cargo test --profile release-test --test external_validate -- --nocapture`.
//! Needs scripts/setup-openfoam.sh and scripts/setup-liggghts.sh (fails, saying so, without).
//!
//! Each run is the production setting (the undisturbed-velocity correction on), about 1000
//! coupling steps; an external run takes 4-10 ms a step on this 2-core machine (3.6-11.7 s a
//! case, about 50 s for the file with both tests side by side, split at Re 1). Measured: every
//! difference below 3e-3 pp (the fluids agree to 1e-14 in the settling box,
//! tests/openfoam_box_flow.rs, and openfoam + native differs by 0 pp: what is left comes from
//! the particle side, LIGGGHTS against the native DEM).

mod support;

use fracseal::run::{Backends, FluidBackend, ParticleBackend};
use fracseal::validation::percent;
use fracseal::validation::settling::{self, SettlingCase, SettlingSettings};
use std::path::Path;

/// The error against the drag law, %, and the wall time, s.
fn error(c: &SettlingCase, backends: &Backends) -> (f64, f64) {
    let r = settling::run(c, &SettlingSettings::default(), backends)
        .unwrap_or_else(|e| panic!("{}: {e:#}", c.label()));
    (percent(r.velocity, c.drag_law_velocity()), r.seconds)
}

/// The external programs ran in `dir`: their logs are there and the solver answered steps.
fn assert_ran(dir: &Path, openfoam: bool, liggghts: bool) {
    let of = std::fs::read_to_string(dir.join("openfoam/log.fracsealFoam"));
    if openfoam {
        let log = of.unwrap();
        assert!(log.contains("FRACSEAL done"), "fracsealFoam log:\n{log}");
    }
    let lig = std::fs::read_to_string(dir.join("liggghts/log.liggghts"));
    if liggghts {
        let log = lig.unwrap();
        assert!(log.contains("LIGGGHTS"), "LIGGGHTS log:\n{log}");
    }
}

fn check(keep: impl Fn(&SettlingCase) -> bool, also_openfoam_native: bool) {
    support::openfoam::require_openfoam();
    support::liggghts::require_liggghts();
    let cases: Vec<SettlingCase> = settling::cases().into_iter().filter(|c| keep(c)).collect();
    assert_eq!(cases.len(), 3);
    let mut failures = Vec::new();
    for (n, c) in cases.iter().enumerate() {
        let dir = tempfile::tempdir().unwrap();
        let external = Backends::new(
            FluidBackend::Openfoam,
            ParticleBackend::Liggghts,
            dir.path(),
        );
        let (native, t_native) = error(c, &Backends::native());
        let (ext, t_ext) = error(c, &external);
        assert_ran(dir.path(), true, true);
        println!(
            "{} (Re {:.2e}): native+native {native:+.5} % ({t_native:.1} s), \
             openfoam+liggghts {ext:+.5} % ({t_ext:.1} s): {:+.2e} pp",
            c.label(),
            c.reynolds(c.drag_law_velocity()),
            ext - native
        );
        if (ext - native).abs() > 1.0 {
            failures.push(format!(
                "{}: openfoam+liggghts {ext:+.3} % against native {native:+.3} %",
                c.label()
            ));
        }
        if also_openfoam_native && n == 0 {
            // The fluid alone on the external side.
            let dir = tempfile::tempdir().unwrap();
            let of_native =
                Backends::new(FluidBackend::Openfoam, ParticleBackend::Native, dir.path());
            let (e, t) = error(c, &of_native);
            assert_ran(dir.path(), true, false);
            println!(
                "{}: openfoam+native {e:+.5} % ({t:.1} s): {:+.2e} pp",
                c.label(),
                e - native
            );
            if (e - native).abs() > 1.0 {
                failures.push(format!(
                    "{}: openfoam+native {e:+.3} % against native {native:+.3} %",
                    c.label()
                ));
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// The three cases below Re 1 (7.7e-6, 9.6e-4, 0.78), where the self-induced velocity and its
/// correction matter most; the first also on openfoam + native.
#[test]
fn external_settling_below_re_1_within_1_pp_of_native() {
    check(|c| c.reynolds(c.drag_law_velocity()) < 1.0, true);
}

/// The three cases above Re 1 (5.6, 134, 924), where inertia and LIGGGHTS's explicit drag
/// matter most.
#[test]
fn external_settling_above_re_1_within_1_pp_of_native() {
    check(|c| c.reynolds(c.drag_law_velocity()) > 1.0, false);
}

/// Issue 4's Ergun packed bed on the external pair: the bed poured in LIGGGHTS (a different
/// random bed from the native one: another DEM), frozen, and the flow through it on OpenFOAM.
/// At every velocity the simulated gradient is within 3 % of the Di Felice value implied by
/// that bed's own eps field, as on the native pair (measured: +0.9 %, about 30 s).
#[test]
fn external_ergun_bed_matches_the_di_felice_implied_gradient() {
    use fracseal::validation::ergun::{self, ErgunSettings};
    support::openfoam::require_openfoam();
    support::liggghts::require_liggghts();
    let dir = tempfile::tempdir().unwrap();
    let external = Backends::new(
        FluidBackend::Openfoam,
        ParticleBackend::Liggghts,
        dir.path(),
    );
    let s = ErgunSettings::default();
    let r = ergun::validate(&s, &external).unwrap_or_else(|e| panic!("{e:#}"));
    println!("{}", ergun::table(&r));
    assert_ran(dir.path(), true, true);
    assert!(r.pour.final_max_speed < r.pour.rest_speed);
    assert!(r.mean_eps > 0.36 && r.mean_eps < 0.5, "eps {}", r.mean_eps);
    support::assert_bed_points(&r, s.velocities.len());
}
