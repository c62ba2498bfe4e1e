//! Fuzzing the case parser (issue 14 point 6): mutate one key of the baseline case file (every
//! key written out) at a time — its value, its type, its name, or the line's syntax — and
//! check that the case is either refused with an error naming that key and its line (directly,
//! or as `` `key` (line N) `` among the keys an error across keys depends on), or accepted and
//! valid (finite derived quantities, a DEM step that tiles the CFD step, a round trip).
//!
//! Short run (the test suite): 2,000 cases. Long run:
//! `PROPTEST_CASES=100000 cargo test --profile release-test --test case_fuzz`
//! (figures in BENCHMARKS.md). The run's seed is printed (`-- --nocapture`) and named by a
//! failure; `FRACSEAL_TEST_SEED=N` replays it.

mod support;

use fracseal::case::Case;
use proptest::prelude::*;
use support::seed::{replay, test_seed};

const BASELINE: &str = include_str!("../cases/wedge-baseline.toml");

/// A `key = value` line of the baseline: dotted key, 1-based line, the text before the value
/// (indentation and key), the value and what follows it (a comment).
#[derive(Debug, Clone)]
struct KeyLine {
    key: String,
    name: String,
    section: String,
    line: usize,
    value: String,
    comment: String,
}

fn key_lines() -> Vec<KeyLine> {
    let mut section = String::new();
    let mut out = Vec::new();
    for (i, raw) in BASELINE.lines().enumerate() {
        let t = raw.trim();
        if t.starts_with('#') || t.is_empty() {
            continue;
        }
        if let Some(h) = t.strip_prefix('[') {
            section = h.trim_end_matches(']').trim().to_string();
            continue;
        }
        let (k, rest) = t.split_once('=').expect("a key line");
        let (value, comment) = match rest.find(" #") {
            Some(p) if !rest[..p].contains('"') || rest[..p].matches('"').count() == 2 => {
                (rest[..p].trim(), &rest[p..])
            }
            _ => (rest.trim(), ""),
        };
        let name = k.trim().to_string();
        let key = if section.is_empty() {
            name.clone()
        } else {
            format!("{section}.{name}")
        };
        out.push(KeyLine {
            key,
            name,
            section: section.clone(),
            line: i + 1,
            value: value.to_string(),
            comment: comment.to_string(),
        });
    }
    out
}

/// A TOML float for `v` (TOML spells the non-finite ones nan, inf, -inf).
fn toml_float(v: f64) -> String {
    if v.is_nan() {
        "nan".into()
    } else if v.is_infinite() {
        if v > 0.0 { "inf" } else { "-inf" }.into()
    } else {
        format!("{v:e}")
    }
}

#[derive(Debug, Clone)]
enum Mutation {
    /// A new value of the same kind or a number of any magnitude.
    Value(String),
    /// A value of another TOML type.
    Type(String),
    /// A new key name.
    Name(String),
    /// A broken line (the index of the breakage).
    Syntax(usize),
}

fn value() -> impl Strategy<Value = String> {
    prop_oneof![
        any::<f64>().prop_map(toml_float),
        (-320i32..320, -9.9f64..9.9).prop_map(|(e, m)| toml_float(m * 10f64.powi(e))),
        any::<i64>().prop_map(|i| i.to_string()),
        (0i64..5000).prop_map(|i| i.to_string()),
        (-3.0f64..3.0).prop_map(|u| toml_float(10f64.powf(u))),
        (0.0f64..1.0).prop_map(toml_float),
        "[a-z]{0,8}".prop_map(|s| format!("\"{s}\"")),
        Just("\"auto\"".to_string()),
        Just("\"centre\"".to_string()),
        Just("\"gidaspow\"".to_string()),
    ]
}

fn other_type() -> impl Strategy<Value = String> {
    prop_oneof![
        Just("true".to_string()),
        Just("\"text\"".to_string()),
        Just("[1, 2]".to_string()),
        Just("{ a = 1 }".to_string()),
        Just("1979-05-27".to_string()),
        Just("07:32:00".to_string()),
        Just("0x1f".to_string()),
    ]
}

const SYNTAX: usize = 6;

fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        4 => value().prop_map(Mutation::Value),
        1 => other_type().prop_map(Mutation::Type),
        2 => prop_oneof![
            "[a-z_]{1,14}",
            Just("density".to_string()),
            Just("diameter".to_string()),
            Just("nx".to_string()),
            Just("seed".to_string()),
        ]
        .prop_map(Mutation::Name),
        2 => (0..SYNTAX).prop_map(Mutation::Syntax),
    ]
}

/// The baseline with line `k.line` replaced, and the key the error must name.
fn apply(k: &KeyLine, m: &Mutation) -> (String, String) {
    let (line, key) = match m {
        Mutation::Value(v) | Mutation::Type(v) => {
            (format!("{} = {v}{}", k.name, k.comment), k.key.clone())
        }
        Mutation::Name(n) => {
            let key = if k.section.is_empty() {
                n.clone()
            } else {
                format!("{}.{n}", k.section)
            };
            (format!("{n} = {}{}", k.value, k.comment), key)
        }
        Mutation::Syntax(i) => {
            let (n, v, c) = (&k.name, &k.value, &k.comment);
            let line = match i {
                0 => format!("{n} {v}{c}"),
                1 => format!("{n} = = {v}{c}"),
                2 => format!("{n} ={c}"),
                3 => format!("{n} = {v} x{c}"),
                4 => format!("{n} = \"{}{c}", v.trim_matches('"')),
                _ => format!("{n} = {v},{c}"),
            };
            (line, k.key.clone())
        }
    };
    let text: Vec<String> = BASELINE
        .lines()
        .enumerate()
        .map(|(i, l)| {
            if i + 1 == k.line {
                line.clone()
            } else {
                l.to_string()
            }
        })
        .collect();
    (text.join("\n") + "\n", key)
}

/// The line of `key` in the baseline (for a renamed key that collides with another one).
fn line_in_baseline(keys: &[KeyLine], key: &str) -> Option<usize> {
    keys.iter().find(|k| k.key == key).map(|k| k.line)
}

/// Ok(true): accepted and valid; Ok(false): refused naming the key and its line.
fn check(keys: &[KeyLine], k: &KeyLine, m: &Mutation) -> Result<bool, String> {
    let (text, key) = apply(k, m);
    match Case::from_toml(&text, "fuzz.toml") {
        Ok(case) => {
            let d = case.derived();
            let finite = [
                d.fracture_volume_m3,
                d.end_time_s,
                d.dem_step_s,
                d.rayleigh_time_s,
                d.courant_number,
                d.memory_estimate_bytes,
                d.particles_per_fracture_volume,
            ];
            if finite.iter().any(|v| !v.is_finite()) || d.dem_step_s <= 0.0 {
                return Err(format!(
                    "accepted with non-finite derived quantities {finite:?}"
                ));
            }
            if d.dem_steps_per_coupling == 0
                || (d.dem_step_s * d.dem_steps_per_coupling as f64 / case.time.cfd_step - 1.0).abs()
                    > 1e-9
            {
                return Err(format!(
                    "DEM step {} does not tile the CFD step",
                    d.dem_step_s
                ));
            }
            let back = Case::from_toml(&case.to_toml(), "round trip")
                .map_err(|e| format!("accepted, but its resolved TOML is refused: {e}"))?;
            if back != case {
                return Err("accepted, but the round trip differs".into());
            }
            Ok(true)
        }
        Err(e) => {
            let mut lines = vec![k.line];
            if let Mutation::Name(_) = m {
                // A duplicate of another key: the parser reports the later of the two.
                lines.extend(line_in_baseline(keys, &key));
            }
            let named = lines.iter().any(|&l| {
                // An inline table as the value: the error may name a key inside it.
                ((e.key == key || e.key.starts_with(&format!("{key}."))) && e.line == Some(l))
                    || e.message.contains(&format!("`{key}` (line {l})"))
            });
            if named {
                Ok(false)
            } else {
                Err(format!(
                    "expected `{key}` at line {}, got {e}\n--- line: {:?}",
                    k.line,
                    text.lines().nth(k.line - 1)
                ))
            }
        }
    }
}

fn cases() -> u32 {
    std::env::var("PROPTEST_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(2000)
}

/// Outcomes per mutation kind: [accepted, refused].
#[derive(Debug, Default)]
struct Tally([[u64; 2]; 4]);

impl Tally {
    fn add(&mut self, m: &Mutation, accepted: bool) {
        let kind = match m {
            Mutation::Value(_) => 0,
            Mutation::Type(_) => 1,
            Mutation::Name(_) => 2,
            Mutation::Syntax(_) => 3,
        };
        self.0[kind][usize::from(!accepted)] += 1;
    }
}

#[test]
fn one_mutated_key_is_named_with_its_line_or_the_case_is_valid() {
    use proptest::test_runner::{Config, RngSeed, TestRunner};
    let keys = key_lines();
    let tally = std::cell::RefCell::new(Tally::default());
    let seed = test_seed("case_fuzz");
    let mut runner = TestRunner::new(Config {
        cases: cases(),
        failure_persistence: None,
        rng_seed: RngSeed::Fixed(seed),
        ..Config::default()
    });
    let start = std::time::Instant::now();
    let result = runner.run(&(0..keys.len(), mutation()), |(index, m)| {
        let k = &keys[index];
        match check(&keys, k, &m) {
            Ok(accepted) => {
                tally.borrow_mut().add(&m, accepted);
                Ok(())
            }
            Err(msg) => Err(TestCaseError::fail(format!("{} ({m:?}): {msg}", k.key))),
        }
    });
    let t = tally.into_inner().0;
    println!(
        "{} cases in {:.1} s; accepted/refused: value {:?}, type {:?}, name {:?}, syntax {:?}",
        cases(),
        start.elapsed().as_secs_f64(),
        t[0],
        t[1],
        t[2],
        t[3]
    );
    if let Err(e) = result {
        panic!("{e} ({})", replay(seed));
    }
}

#[test]
fn the_baseline_has_every_key_on_its_own_line() {
    let keys = key_lines();
    // The baseline writes every case key but the drag law's two options and the external
    // programs' three, which the paper's case leaves at their defaults, the size keys of the
    // other kinds of size distribution (a case gives one kind: writing them is an error) and
    // `[conditions]` (the paper's baseline is at no set temperature; its keys' mistakes are
    // tested in src/case/temperature.rs), and a blend's components and pairs, the walls' own
    // material and the side view by component (the paper's particles and walls are one
    // material; their mistakes are tested in src/case/validate/components.rs): the fuzzing
    // below covers all the rest.
    let left_out = [
        "conditions.size_factor",
        "conditions.temperature_c",
        "particles.size_distribution",
        "particles.diameters",
        "particles.volume_fractions",
        "particles.d50",
        "particles.geometric_sd",
        "particles.d_min",
        "particles.d_max",
        "coupling.drag_law",
        "coupling.undisturbed_velocity",
        "external.liggghts_processes",
        "external.openfoam_processes",
        "external.timeout_s",
        "fracture.wall_youngs_modulus",
        "fracture.wall_poisson_ratio",
        "particles.component",
        "particles.pair",
        "output.side_view_colour",
        "particles.sleep_near_limit",
    ];
    let mut want: Vec<&str> = fracseal::case::keys::CASE_KEYS
        .iter()
        .map(|k| k.name)
        .filter(|k| !left_out.contains(k))
        .collect();
    let mut have: Vec<&str> = keys.iter().map(|k| k.key.as_str()).collect();
    want.sort_unstable();
    have.sort_unstable();
    assert_eq!(have, want, "the baseline's keys against the case keys");
    Case::from_toml(BASELINE, "baseline").unwrap();
    for k in &keys {
        // Every syntax breakage of every line names it.
        for i in 0..SYNTAX {
            match check(&keys, k, &Mutation::Syntax(i)) {
                Ok(false) => {}
                Ok(true) => panic!("{} (syntax {i}): a broken line was accepted", k.key),
                Err(msg) => panic!("{} (syntax {i}): {msg}", k.key),
            }
        }
    }
}
