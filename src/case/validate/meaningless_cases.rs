//! Cases that once ran to "complete" with meaningless results: each is an error naming its key
//! and line; the paper's Table 3 extremes still pass.

use crate::case::{Case, CaseError, MAX_CONCENTRATION};
use std::path::Path;

fn refused(text: &str, key: &str, line: usize) -> CaseError {
    let e = Case::from_toml(text, "t").expect_err(text);
    assert_eq!((e.key.as_str(), e.line), (key, Some(line)), "{e}");
    e
}

#[test]
fn cfd_step_of_one_second_is_refused_by_the_courant_number() {
    let e = refused("[time]\ncfd_step = 1.0\n", "time.cfd_step", 2);
    assert!(e.message.contains("Courant"), "{e}");
}

#[test]
fn too_few_coupling_steps_per_fracture_volume_are_refused() {
    // One cell along: the Courant number is 0.03, but 60 steps per fracture volume.
    let e = refused(
        "[mesh]\nnx = 1\n[time]\ncfd_step = 1e-3\n",
        "time.cfd_step",
        4,
    );
    assert!(e.message.contains("per fracture volume"), "{e}");
    assert!(e.message.contains("`inlet.velocity`"), "{e}");
}

#[test]
fn inlet_channel_of_zero_length_is_refused() {
    let e = refused(
        "[fracture]\ninlet_channel_length = 0\n",
        "fracture.inlet_channel_length",
        2,
    );
    assert!(e.message.contains("diameters"), "{e}");
    // Two diameters pass (the paper's d = W_fi = 1 mm with the default 2 mm channel).
    Case::from_toml("[particles]\ndiameter = 1e-3\n", "t").unwrap();
}

#[test]
fn concentration_the_insertion_cannot_deliver_is_refused() {
    refused(
        "[injection]\nconcentration = 0.59\n",
        "injection.concentration",
        2,
    );
    Case::from_toml(
        &format!("[injection]\nconcentration = {MAX_CONCENTRATION}\n"),
        "t",
    )
    .unwrap();
}

#[test]
fn particle_taller_than_the_fracture_is_refused() {
    let e = refused(
        "[fracture]\nheight = 0.3e-3\n[particles]\ndiameter = 0.33e-3\n",
        "particles.diameter",
        4,
    );
    assert!(e.message.contains("`fracture.height` (line 2)"), "{e}");
    // Wider than the channel: the default diameter has no line; the message names the key
    // that is set.
    let e = Case::from_toml(
        "[fracture]\ninlet_width = 0.3e-3\noutlet_width = 0.2e-3\n",
        "t",
    )
    .unwrap_err();
    assert_eq!(
        (e.key.as_str(), e.line),
        ("particles.diameter", None),
        "{e}"
    );
    assert!(e.message.contains("`fracture.inlet_width` (line 2)"), "{e}");
}

#[test]
fn absurd_magnitudes_are_refused() {
    refused("[inlet]\nvelocity = 1e-300\n", "inlet.velocity", 2);
    refused(
        "[particles]\nyoungs_modulus = 1e308\n",
        "particles.youngs_modulus",
        2,
    );
    refused("[fluid]\nviscosity = 1e300\n", "fluid.viscosity", 2);
    refused(
        "[particles]\nrestitution = 1e-300\n",
        "particles.restitution",
        2,
    );
    refused("[fracture]\nlength = inf\n", "fracture.length", 2);
    refused("[fluid]\ndensity = nan\n", "fluid.density", 2);
}

#[test]
fn mesh_of_4096_cubed_is_refused_by_memory() {
    let e = refused("[mesh]\nnx = 4096\nny = 4096\nnz = 4096\n", "mesh.nx", 2);
    assert!(e.message.contains("bytes"), "{e}");
    assert!(e.message.contains("`mesh.nz` (line 4)"), "{e}");
}

#[test]
fn poisson_ratio_of_one_half_is_accepted_and_hertz_mindlin_stays_finite() {
    let c = Case::from_toml("[particles]\npoisson_ratio = 0.5\n", "t").unwrap();
    refused(
        "[particles]\npoisson_ratio = 0.51\n",
        "particles.poisson_ratio",
        2,
    );
    for nu in [0.0, 0.5] {
        let mut p = c.particles.clone();
        p.poisson_ratio = nu;
        let m = p.material();
        let (r, mass) = (p.radius(), m.sphere_mass(p.radius()));
        let (r_eff, m_eff) = crate::physics::contact::pair_effective(r, r, mass, mass);
        let hm = crate::physics::contact::HertzMindlin::at_overlap(
            1e-7 * r,
            r_eff,
            m_eff,
            m.effective_youngs(),
            m.effective_shear(),
            m.damping_beta(),
        );
        let t_h =
            crate::physics::contact::hertz_contact_time(m_eff, r_eff, m.effective_youngs(), 1.0);
        for v in [
            m.shear_modulus(),
            m.effective_youngs(),
            m.effective_shear(),
            m.rayleigh_time(r),
            hm.kn,
            hm.kt,
            hm.gamma_n,
            hm.gamma_t,
            t_h,
        ] {
            assert!(v.is_finite() && v != 0.0, "nu = {nu}: {v}");
        }
        let d = Case {
            particles: p,
            ..Case::default()
        }
        .derived();
        assert!(d.dem_step_s.is_finite() && d.dem_steps_per_coupling >= 1);
    }
}

#[test]
fn table_3_extremes_pass_with_their_estimates() {
    // d = 0.1 mm: about 330,000 particles per fracture volume, no refusal, no size warning.
    let c = Case::from_toml("[particles]\ndiameter = 0.1e-3\n", "t").unwrap();
    let d = c.derived();
    assert!(
        (d.particles_per_fracture_volume - 3.3e5).abs() < 0.1e5,
        "{}",
        d.particles_per_fracture_volume
    );
    assert!(!d
        .warnings
        .iter()
        .any(|w| w.message.contains("particles per fracture volume")));
    // d = 0.1 mm at 100 GPa: about 1,100 DEM steps per coupling step.
    let c = Case::from_toml(
        "[particles]\ndiameter = 0.1e-3\nyoungs_modulus = 100e9\n",
        "t",
    )
    .unwrap();
    let d = c.derived();
    assert!(
        (1000..1200).contains(&d.dem_steps_per_coupling),
        "{}",
        d.dem_steps_per_coupling
    );
    assert!(!d
        .warnings
        .iter()
        .any(|w| w.message.contains("DEM steps per coupling")));
    for text in [
        "[particles]\ndiameter = 1.0e-3\n",
        "[particles]\nyoungs_modulus = 0.1e9\n",
        "[particles]\npoisson_ratio = 0.1\n",
        "[particles]\nfriction = 0.0\nwall_friction = 1.0\n",
        "[fluid]\nviscosity = 0.0001\n",
        "[fluid]\nviscosity = 0.15\n",
    ] {
        Case::from_toml(text, "t").unwrap_or_else(|e| panic!("{text}: {e}"));
    }
    for f in ["wedge-baseline.toml", "wedge-quick.toml", "wedge-ci.toml"] {
        Case::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("cases").join(f)).unwrap();
    }
}

#[test]
fn estimates_are_reported_and_cfdem_checks_warn() {
    let d = Case::default().derived();
    assert_eq!(d.cells, 650.0);
    assert!(
        (d.courant_number - 1e-5 / 2e-3 / 0.34).abs() < 1e-6,
        "{}",
        d.courant_number
    );
    assert!(
        (d.coupling_steps_per_fracture_volume - 6030.0).abs() < 10.0,
        "{}",
        d.coupling_steps_per_fracture_volume
    );
    assert!(d.memory_estimate_bytes > 650.0 * 200.0 && d.memory_estimate_bytes < 1e9);
    assert!(d.acceleration_number < 0.1 && d.cell_per_particle_volume > 10.0);
    assert!(d.warnings.is_empty(), "{:?}", d.warnings);
    // CFDEM's acceleration number: d = 0.1 mm in 150 mPa s relaxes in about one step.
    let c = Case::from_toml(
        "[particles]\ndiameter = 0.1e-3\n[fluid]\nviscosity = 0.15\n",
        "t",
    )
    .unwrap();
    let d = c.derived();
    assert!(d.acceleration_number > 0.1);
    assert!(
        d.warnings
            .iter()
            .any(|w| w.message.contains("acceleration number")),
        "{:?}",
        d.warnings
    );
    // Cell-to-particle volume: d = W_fi leaves 2.5 particle volumes in an outlet cell.
    let d = Case::from_toml("[particles]\ndiameter = 1.0e-3\n", "t")
        .unwrap()
        .derived();
    assert!(
        d.warnings
            .iter()
            .any(|w| w.message.contains("minAllowedVcellByVparcel")),
        "{:?}",
        d.warnings
    );
}

#[test]
fn inlet_modes_and_the_pressure_test_refuse_what_they_cannot_run() {
    // A key of another mode.
    let e = refused("[inlet]\nrate = 1e-5\n", "inlet.rate", 2);
    assert!(e.message.contains("`inlet.mode = \"rate\"`"), "{e}");
    refused("[inlet]\npressure_ramp = 1e6\n", "inlet.pressure_ramp", 2);
    // A rate inlet needs its rate; a pressure inlet a pressure that drives a flow.
    let e = Case::from_toml("[inlet]\nmode = \"rate\"\n", "t").unwrap_err();
    assert_eq!(e.key, "inlet.rate", "{e}");
    assert!(e.message.contains("`inlet.mode` (line 2)"), "{e}");
    refused("[inlet]\nmode = \"rate\"\nrate = -1e-5\n", "inlet.rate", 3);
    let e = Case::from_toml("[inlet]\nmode = \"pressure\"\n", "t").unwrap_err();
    assert_eq!(e.key, "inlet.pressure", "{e}");
    assert!(e.message.contains("drives no flow"), "{e}");
    // A negative ramp, a table not increasing in time, a table beside a pressure.
    refused(
        "[inlet]\nmode = \"pressure\"\npressure = 1e5\npressure_ramp = -1e6\n",
        "inlet.pressure_ramp",
        4,
    );
    let e = refused(
        "[inlet]\nmode = \"pressure\"\npressure_table = [[0.0, 1e5], [2e-3, 2e5], [1e-3, 3e5]]\n",
        "inlet.pressure_table",
        3,
    );
    assert!(
        e.message.contains("row 3") && e.message.contains("increase"),
        "{e}"
    );
    refused(
        "[inlet]\nmode = \"pressure\"\npressure = 1e5\npressure_table = [[0.0, 1e5]]\n",
        "inlet.pressure",
        3,
    );
    // A pressure that ends at or below the outlet's: no inflow, no end.
    refused(
        "[inlet]\nmode = \"pressure\"\npressure = -1e4\n",
        "inlet.pressure",
        3,
    );
    let e = refused(
        "[inlet]\nmode = \"pressure\"\npressure_table = [[0.0, 1e5], [1e-3, -1e3]]\n",
        "inlet.pressure_table",
        3,
    );
    assert!(e.message.contains("must be positive"), "{e}");
    let e = Case::from_toml("[inlet]\nmode = \"pump\"\n", "t").unwrap_err();
    assert_eq!(e.key, "inlet.mode", "{e}");
    // The pressure test: a negative ramp, and no seal to test.
    refused(
        "[pressure_test]\nenabled = true\nramp = -1e9\n",
        "pressure_test.ramp",
        3,
    );
    let e = refused(
        "[pressure_test]\nenabled = true\n[injection]\nconcentration = 0.0\n",
        "pressure_test.enabled",
        2,
    );
    assert!(e.message.contains("no seal to test"), "{e}");
    // What runs.
    for ok in [
        "[inlet]\nmode = \"rate\"\nrate = 1.1e-5\n",
        "[inlet]\nmode = \"pressure\"\npressure = 3e4\npressure_ramp = 1e8\n",
        "[inlet]\nmode = \"pressure\"\npressure_table = [[0.0, 1e4], [1e-2, 1e6]]\n",
        "[pressure_test]\nenabled = true\nramp = 5e8\n",
    ] {
        Case::from_toml(ok, "t").unwrap_or_else(|e| panic!("{ok}: {e}"));
    }
}

/// A blend's keys: each mistake is an error naming its key and line, and a well-formed blend
/// passes with its sizes as given.
#[test]
fn size_distribution_mistakes_are_refused_by_key() {
    let lognormal = "[particles]\nsize_distribution = \"lognormal\"\nd50 = 0.3e-3\ngeometric_sd = 1.4\nd_min = 0.1e-3\nd_max = 0.6e-3\n";
    let c = Case::from_toml(lognormal, "t").unwrap();
    assert_eq!(c.particles.largest_diameter(), 0.6e-3);
    assert_eq!(c.particles.smallest_diameter(), 0.1e-3);
    // The resolved case writes the log-normal's keys only, and reads back the same.
    let written = c.to_toml();
    assert!(
        written.contains("d50 = ") && !written.contains("diameter = "),
        "{written}"
    );
    assert_eq!(Case::from_toml(&written, "case.toml").unwrap(), c);
    // A monodisperse case writes none of them.
    let mono = Case::default().to_toml();
    assert!(
        !mono.contains("size_distribution") && !mono.contains("d50"),
        "{mono}"
    );

    // A key of another kind.
    let e = refused(
        &format!("{lognormal}diameter = 0.5e-3\n"),
        "particles.diameter",
        7,
    );
    assert!(e.message.contains("\"lognormal\""), "{e}");
    refused("[particles]\nd50 = 0.3e-3\n", "particles.d50", 2);
    // A missing log-normal key, a median outside its bounds, bounds that keep nothing.
    let e = Case::from_toml(
        "[particles]\nsize_distribution = \"lognormal\"\nd50 = 0.3e-3\nd_min = 0.1e-3\nd_max = 0.6e-3\n",
        "t",
    )
    .unwrap_err();
    assert_eq!(e.key, "particles.geometric_sd", "{e}");
    assert!(e.message.contains("(line 2)"), "{e}");
    refused(
        &lognormal.replace("d50 = 0.3e-3", "d50 = 0.7e-3"),
        "particles.d50",
        3,
    );
    refused(
        &lognormal.replace("geometric_sd = 1.4", "geometric_sd = 1.0"),
        "particles.geometric_sd",
        4,
    );
    let e = refused(
        &lognormal
            .replace(
                "d_min = 0.1e-3\nd_max = 0.6e-3",
                "d_min = 0.58e-3\nd_max = 0.6e-3",
            )
            .replace("d50 = 0.3e-3", "d50 = 0.59e-3")
            .replace("geometric_sd = 1.4", "geometric_sd = 4.0"),
        "particles.d_min",
        5,
    );
    assert!(e.message.contains("widen"), "{e}");
    // The largest particle must fit: a log-normal's d_max names itself.
    let e = refused(
        &lognormal.replace("d_max = 0.6e-3", "d_max = 1.2e-3"),
        "particles.d_max",
        6,
    );
    assert!(e.message.contains("inlet channel"), "{e}");

    // Discrete: one fraction per diameter, positive, summing to 1, no diameter twice.
    let discrete = "[particles]\nsize_distribution = \"discrete\"\ndiameters = [0.2e-3, 0.4e-3]\nvolume_fractions = [0.3, 0.7]\n";
    let c = Case::from_toml(discrete, "t").unwrap();
    assert_eq!(c.particles.median_diameter(), 0.4e-3);
    refused(
        &discrete.replace("[0.3, 0.7]", "[1.0]"),
        "particles.volume_fractions",
        4,
    );
    refused(
        &discrete.replace("[0.3, 0.7]", "[0.3, 0.6]"),
        "particles.volume_fractions",
        4,
    );
    refused(
        &discrete.replace("[0.3, 0.7]", "[0.0, 1.0]"),
        "particles.volume_fractions",
        4,
    );
    refused(
        &discrete.replace("[0.2e-3, 0.4e-3]", "[0.4e-3, 0.4e-3]"),
        "particles.diameters",
        3,
    );
    refused(
        &discrete.replace("[0.2e-3, 0.4e-3]", "[-0.2e-3, 0.4e-3]"),
        "particles.diameters",
        3,
    );
    let e = Case::from_toml(
        "[particles]\nsize_distribution = \"discrete\"\nvolume_fractions = [1.0]\n",
        "t",
    )
    .unwrap_err();
    assert_eq!(e.key, "particles.diameters", "{e}");
    // The DEM step follows the smallest particles: a fixed step fine for 0.33 mm is refused
    // for a blend with 0.02 mm fines, naming the key of the smallest size.
    let e = refused(
        "[time]\ndem_step = 1.5e-7\n[particles]\nsize_distribution = \"discrete\"\ndiameters = [0.02e-3, 0.4e-3]\nvolume_fractions = [0.1, 0.9]\n",
        "time.dem_step",
        2,
    );
    assert!(e.message.contains("`particles.diameters`"), "{e}");
}
