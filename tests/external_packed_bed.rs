//! A fixed packed bed on all four backend pairs (issue 7): 500 spheres of the CI case's
//! 0.33 mm packed at the bottom of its wedge (particles::packing), frozen in place
//! ([`Coupler::freeze_particles`]: zero DEM steps per coupling step, no insertion or removal;
//! the particle solver still takes the coupling forces and reports the state, so LIGGGHTS
//! holds the bed and hands back its positions). The steady inlet-outlet pressure difference
//! through and around the bed must agree within 2 % across the pairs.
//!
//! The fluid starts from rest with the bed in place and runs 400 CFD steps (4 ms: about 25
//! viscous times w^2/nu of the 1 mm inlet); the figure is the mean over the last 100 steps,
//! and it must have settled (the means over steps 201-300 and 301-400 within 0.2 %).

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

/// (mean dp over steps 201-300, over 301-400, bed particles reported by the solver)
fn bed_pressure_drop(openfoam: bool, liggghts: bool) -> (f64, f64, usize) {
    let (case, source) = ci_case();
    let dir = tempfile::tempdir().unwrap();
    let bed = wedge_packing(&case.fracture, case.particles.radius(), 500, 7).unwrap();
    let mut c = Coupler::new(
        case.clone(),
        fluid(&case, &source, openfoam, dir.path()),
        particles(&case, liggghts, dir.path()),
    )
    .unwrap();
    c.insert_particles(&bed).unwrap();
    c.freeze_particles(true);
    let mut windows = Vec::new();
    for n in 1..=400 {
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
    (windows[2], windows[3], s.particles.len())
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
    // The bed must matter: the clear-fluid drop of this wedge is single-phase only.
    for (name, dp) in &results {
        let rel = (dp - reference) / reference;
        println!("{name}: {:+.3} % against native+native", 100.0 * rel);
        assert!(rel.abs() < 0.02, "{name}: {dp} Pa vs {reference} Pa");
    }
}
