//! A fixed packed bed on all four backend pairs (issue 7): 500 spheres of the CI case's
//! 0.33 mm packed at the bottom of its wedge (particles::packing), frozen in place
//! ([`Coupler::freeze_particles`]: zero DEM steps per coupling step, no insertion or removal;
//! the particle solver still takes the coupling forces and reports the state, so LIGGGHTS
//! holds the bed and hands back its positions). The steady inlet-outlet pressure difference
//! through and around the bed must agree within 2 % across the pairs.
//!
//! The fluid starts from rest with the bed in place and runs 600 CFD steps (6 ms: about 35
//! viscous times w^2/nu of the 1 mm inlet); the figure is the mean over the last 100 steps,
//! and it must have settled (the means over steps 401-500 and 501-600 within 0.2 %). The bed
//! must matter: its drop is at least twice the clear wedge's single-phase drop.

use fracseal::case::Case;
use fracseal::coupling::Coupler;
use fracseal::fluid::native::{NativeFluid, NativeFluidSettings};
use fracseal::fluid::openfoam::{OpenFoamFluid, Timeouts};
use fracseal::fluid::{FluidProperties, FluidSolver};
use fracseal::geometry::Mesh;
use fracseal::particles::liggghts::{LiggghtsSolver, Options, Setup};
use fracseal::particles::native::{NativeDem, NativeDemSettings};
use fracseal::particles::packing::{packing_fraction, wedge_packing};
use fracseal::particles::ParticleSolver;
use fracseal::Vec3;
use std::path::Path;
use std::time::Instant;

fn ci_case() -> (Case, String) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("cases/wedge-ci.toml");
    let text = std::fs::read_to_string(&path).unwrap();
    (Case::from_toml(&text, "wedge-ci.toml").unwrap(), text)
}

fn fluid(case: &Case, source: &str, openfoam: bool, dir: &Path) -> Box<dyn FluidSolver> {
    if openfoam {
        Box::new(
            OpenFoamFluid::with_timeouts(case, source, dir, Timeouts::uniform(60.0))
                .expect("scripts/setup-openfoam.sh installs the OpenFOAM route"),
        )
    } else {
        let props = FluidProperties {
            density: case.fluid.density,
            viscosity: case.fluid.viscosity,
            inlet_velocity: Vec3::new(case.inlet.velocity, 0.0, 0.0),
            gravity: Vec3::new(0.0, 0.0, -case.fluid.gravity),
        };
        Box::new(
            NativeFluid::new(Mesh::wedge(case), props, NativeFluidSettings::default()).unwrap(),
        )
    }
}

fn particles(case: &Case, liggghts: bool, dir: &Path) -> Box<dyn ParticleSolver> {
    if liggghts {
        let setup = Setup::from_case(case).unwrap();
        Box::new(
            LiggghtsSolver::start(&setup, &dir.join("liggghts"), Options::default())
                .expect("scripts/setup-liggghts.sh installs LIGGGHTS"),
        )
    } else {
        Box::new(NativeDem::new(NativeDemSettings::from_case(case)).unwrap())
    }
}

/// (mean dp over steps 401-500, over 501-600, bed particles reported by the solver)
fn bed_pressure_drop(openfoam: bool, liggghts: bool) -> (f64, f64, usize) {
    let (case, source) = ci_case();
    let dir = tempfile::tempdir().unwrap();
    let bed = wedge_packing(&case.fracture, case.particles.radius(), 500, 7).unwrap();
    let mut c = Coupler::new(
        case.clone(),
        fluid(&case, &source, openfoam, dir.path()),
        particles(&case, liggghts, dir.path()),
        probe(),
    )
    .unwrap();
    c.insert_particles(&bed).unwrap();
    c.freeze_particles(true);
    let mut windows = Vec::new();
    for n in 1..=600 {
        c.step().unwrap();
        if n % 100 == 0 {
            windows.push(c.take_window_means().pressure_difference);
        }
    }
    let s = c.state();
    // Frozen: every particle still where the packing put it.
    assert_eq!(s.particles.len(), bed.len());
    for (i, id) in s.particles.id.iter().enumerate() {
        let p = &bed[(*id - 1) as usize];
        assert!(
            (s.particles.position[i] - p.position).norm() < 1e-12,
            "particle {id} moved"
        );
    }
    (windows[4], windows[5], s.particles.len())
}

#[test]
fn frozen_packed_bed_gives_the_same_pressure_drop_on_all_four_pairs() {
    let (case, _) = ci_case();
    let bed = wedge_packing(&case.fracture, case.particles.radius(), 500, 7).unwrap();
    println!(
        "bed: {} spheres, packing fraction over the fracture {:.3}",
        bed.len(),
        packing_fraction(&case.fracture, &bed)
    );
    let mut results = Vec::new();
    for (openfoam, liggghts) in [(false, false), (false, true), (true, false), (true, true)] {
        let t = Instant::now();
        let (a, b, n) = bed_pressure_drop(openfoam, liggghts);
        let name = format!(
            "{}+{}",
            if openfoam { "openfoam" } else { "native" },
            if liggghts { "liggghts" } else { "native" }
        );
        println!(
            "{name}: dp {b:.2} Pa (previous 100 steps {a:.2} Pa), {n} particles, {:.1} s",
            t.elapsed().as_secs_f64()
        );
        assert!(
            (b - a).abs() <= 2e-3 * b.abs(),
            "{name}: not settled ({a} -> {b})"
        );
        results.push((name, b));
    }
    let reference = results[0].1;
    // The clear wedge's single-phase drop, for scale.
    let single = {
        let (case, source) = ci_case();
        let dir = tempfile::tempdir().unwrap();
        let mut c = Coupler::new(
            case.clone(),
            fluid(&case, &source, false, dir.path()),
            particles(&case, false, dir.path()),
            probe(),
        )
        .unwrap();
        c.initialise_fluid(20_000, 1e-6).unwrap()
    };
    println!(
        "clear wedge: dp {single:.2} Pa; the bed's is {:.2} x",
        reference / single
    );
    assert!(reference > 2.0 * single, "the bed barely matters");
    for (name, dp) in &results {
        let rel = (dp - reference) / reference;
        println!("{name}: {:+.3} % against native+native", 100.0 * rel);
        assert!(rel.abs() < 0.02, "{name}: {dp} Pa vs {reference} Pa");
    }
}

/// The fluid probe the backend factory gives every coupler.
fn probe() -> std::sync::Arc<dyn fracseal::fluid::FluidProbe> {
    fracseal::run::Backends::native().probe()
}
