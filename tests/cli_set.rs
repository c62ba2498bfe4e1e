//! `--set KEY=VALUE` on `check`, `run` and `generate`: an override changes the resolved case
//! (the one a results folder keeps), and a bad one exits non-zero naming its key.

const CI: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/cases/wedge-ci.toml");

mod support;
use support::results::{fracseal, stderr};

fn resolved(args: &[&str]) -> serde_json::Value {
    let o = fracseal(&[&["check", "--json", CI], args].concat());
    assert!(o.status.success(), "{}", stderr(&o));
    serde_json::from_slice::<serde_json::Value>(&o.stdout).unwrap()["case"].clone()
}

#[test]
fn an_override_changes_the_resolved_case_and_nothing_else() {
    let plain = resolved(&[]);
    let set = resolved(&[
        "--set",
        "particles.friction=0.2",
        "--set",
        "coupling.void_fraction=centre",
    ]);
    assert_eq!(plain["particles"]["friction"], 0.6);
    assert_eq!(set["particles"]["friction"], 0.2);
    assert_eq!(set["coupling"]["void_fraction"], "centre");
    // Everything else is the file's: remove the two keys and the cases agree.
    let mut rest = set.clone();
    rest["particles"]["friction"] = plain["particles"]["friction"].clone();
    rest["coupling"]["void_fraction"] = plain["coupling"]["void_fraction"].clone();
    assert_eq!(rest, plain);
    // The last of two overrides of one key wins.
    let twice = resolved(&["--set", "inlet.velocity=0.5", "--set", "inlet.velocity=0.8"]);
    assert_eq!(twice["inlet"]["velocity"], 0.8);
}

#[test]
fn an_unknown_key_is_an_error_naming_it() {
    for key in [
        "particles.frictio",
        "particle.friction",
        "fluid.viscosity.x",
    ] {
        let o = fracseal(&["check", CI, "--set", &format!("{key}=0.2")]);
        assert!(!o.status.success(), "{key}");
        let err = stderr(&o);
        assert!(err.contains(&format!("--set {key}=0.2")), "{err}");
        assert!(err.contains(&format!("`{key}`")), "{err}");
        assert!(!err.contains("panicked"), "{err}");
    }
    // A section is not a key: the error lists the section's keys.
    let err = stderr(&fracseal(&["check", CI, "--set", "particles=1"]));
    assert!(err.contains("particles.wall_friction"), "{err}");
}

#[test]
fn an_out_of_range_or_mistyped_value_is_an_error_naming_the_key() {
    let o = fracseal(&["check", CI, "--set", "particles.friction=7"]);
    assert!(!o.status.success());
    let err = stderr(&o);
    assert!(
        err.contains("--set particles.friction=7") && err.contains("`particles.friction`"),
        "{err}"
    );
    assert!(err.contains("between"), "{err}");
    let err = stderr(&fracseal(&["check", CI, "--set", "mesh.nx=many"]));
    assert!(
        err.contains("`mesh.nx`") && err.contains("--set mesh.nx"),
        "{err}"
    );
    // An error across keys names the override where the other key comes from, and the
    // file's own key with its line in the file.
    let err = stderr(&fracseal(&[
        "check",
        CI,
        "--set",
        "fracture.inlet_width=0.2e-3",
    ]));
    let line = std::fs::read_to_string(CI)
        .unwrap()
        .lines()
        .position(|l| l.starts_with("outlet_width"))
        .unwrap()
        + 1;
    assert!(
        err.contains(&format!("wedge-ci.toml:{line}: `fracture.outlet_width`")),
        "{err}"
    );
    assert!(err.contains("(--set fracture.inlet_width=0.2e-3)"), "{err}");
    // Not KEY=VALUE at all: clap's usage error.
    let o = fracseal(&["check", CI, "--set", "particles.friction"]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("KEY=VALUE"), "{}", stderr(&o));
}

#[test]
fn run_and_generate_keep_the_override_in_their_resolved_case() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run");
    let o = fracseal(&[
        "run",
        CI,
        "--quiet",
        "--threads",
        "1",
        "--out",
        out.to_str().unwrap(),
        "--set",
        "time.fracture_volumes=0.05",
        "--set",
        "particles.wall_friction=0.3",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let case = fracseal::case::Case::load(&out.join("case.toml")).unwrap();
    assert_eq!(case.particles.wall_friction, 0.3);
    assert_eq!(case.time.fracture_volumes, 0.05);
    let gen = dir.path().join("gen");
    let o = fracseal(&[
        "generate",
        CI,
        "--out",
        gen.to_str().unwrap(),
        "--set",
        "particles.friction=0.4",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let case = fracseal::case::Case::load(&gen.join("case.toml")).unwrap();
    assert_eq!(case.particles.friction, 0.4);
    // A bad override writes nothing.
    let bad = dir.path().join("bad");
    let o = fracseal(&[
        "run",
        CI,
        "--out",
        bad.to_str().unwrap(),
        "--set",
        "particles.friction=-1",
    ]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("`particles.friction`"));
    assert!(!bad.exists());
}
