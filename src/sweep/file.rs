//! The sweep file (docs/sweeps.md): a base case, the keys to vary, the mode, the seeds and
//! overrides for every point.
//!
//! ```toml
//! title = "friction, particle and wall together"   # optional
//! base = "../wedge-ci.toml"            # relative to the sweep file
//! mode = "one-at-a-time"               # or "grid"; one-at-a-time by default
//! seeds = 8                            # seeds 1..=8, or a list: seeds = [1, 2, 3]
//!
//! [vary]
//! "particles.friction+particles.wall_friction" = [0.0, 0.2, 0.4]   # both keys, one value
//! "fluid.viscosity" = { from = 0.01, to = 0.05, step = 0.01 }       # a range, `to` included
//!
//! [set]                                # every point
//! "time.fracture_volumes" = 4.0
//! ```
//!
//! Decisions:
//! - **one-at-a-time** (the paper's section 4): each `[vary]` entry is swept alone, every other
//!   key at the base case's value. The base case is not added as a point of its own; it is run
//!   where a list holds the base value (each of the paper's lists does). **grid**: every
//!   combination of the entries' values.
//! - Identical points (the same resolved case, for example the base value in two lists) are
//!   run once; the point keeps the first name and belongs to every entry that made it.
//! - An entry `"a+b" = [...]` sets every key joined by `+` to the same value (the paper varies
//!   the particle and the wall friction together). A list of tuples, `"a+b" = [[1, 10], [2,
//!   20]]`, gives each key its own value at each point (a fracture length with the cell count
//!   that keeps the cells 2 mm long); the first key's values name the points and are the
//!   figures' x, and must differ.
//! - `seeds` sets `injection.seed`: neither `[vary]` nor `[set]` may set it. `[set]` and
//!   `--set` may not set a key that `[vary]` varies. `--set` (the command line) comes after
//!   `[set]`, so it wins.
//! - Every run's case (every point, every seed) is built and validated before anything runs.
//!   An error about an overridden key names the sweep file, the line of its `[vary]` or
//!   `[set]` entry, and the point; an error about the base file's own keys names its line.
//! - Folder names are readable and stable: the last part of the entry's first key, its value,
//!   then the seed: `friction-0.4-seed-3`, `viscosity-1e-4-seed-1`, in a grid
//!   `friction-0.4-viscosity-0.01-seed-1`.

use super::at::{matching, parse_at, parse_seeds};
use super::entries::{flatten_set, flatten_vary, point_name};
pub use super::entries::{value_name, Vary, MAX_RUNS};
use crate::case::locate::KeyMap;
use crate::case::{read_case_file, Case, CaseError, Override};
use std::path::{Path, PathBuf};

/// How the points are made from the `[vary]` entries.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mode {
    OneAtATime,
    Grid,
}

impl Mode {
    pub fn name(self) -> &'static str {
        match self {
            Mode::OneAtATime => "one-at-a-time",
            Mode::Grid => "grid",
        }
    }
}

/// (entry index, value) of each entry a point sets.
pub type Assignments = Vec<(usize, toml::Value)>;

/// One point: a case, run once per seed.
#[derive(Debug, Clone)]
pub struct Point {
    pub name: String,
    /// (entry index, value) of each varied entry this point sets (grid: every entry).
    pub assignments: Assignments,
    /// The entries this point belongs to (one-at-a-time: the entries whose list made it).
    pub families: Vec<usize>,
    pub runs: Vec<PlannedRun>,
}

/// One run: a point with one seed.
#[derive(Debug, Clone)]
pub struct PlannedRun {
    /// Its folder's name: `friction-0.4-seed-3`.
    pub name: String,
    pub seed: u64,
    /// The resolved case.
    pub case: Case,
}

/// A loaded and fully validated sweep.
#[derive(Debug, Clone)]
pub struct Sweep {
    pub file: PathBuf,
    /// The sweep file's text (copied into the sweep folder).
    pub text: String,
    pub title: String,
    /// The base case file, as found from the sweep file's folder.
    pub base: PathBuf,
    /// The base case resolved with `[set]` and `--set` (no varied key, the base seed); where
    /// that case is not whole without the varied keys, at each family's first value.
    pub base_case: Case,
    pub mode: Mode,
    pub seeds: Vec<u64>,
    pub vary: Vec<Vary>,
    /// `[set]`, then `--set`.
    pub set: Vec<Override>,
    pub points: Vec<Point>,
}

const TOP_KEYS: &[&str] = &["title", "base", "mode", "seeds", "vary", "set", "at"];

impl Sweep {
    /// Read, check and expand a sweep file, with `cli` (`--set`) over every point.
    pub fn load(path: &Path, cli: &[Override]) -> anyhow::Result<Sweep> {
        let text = std::fs::read_to_string(path).map_err(|e| CaseError {
            file: path.display().to_string(),
            key: "(file)".into(),
            line: None,
            message: format!("cannot read the sweep file: {e}"),
        })?;
        Sweep::from_toml(&text, path, cli)
    }

    /// [`Sweep::load`] of a sweep file's text; `path` names it and anchors `base`.
    pub fn from_toml(text: &str, path: &Path, cli: &[Override]) -> anyhow::Result<Sweep> {
        let file = path.display().to_string();
        let table: toml::Table = toml::from_str(text).map_err(|e| {
            let line = e
                .span()
                .map(|s| KeyMap::lines(text).line_at(s.start.min(text.len())));
            CaseError {
                file: file.clone(),
                key: "(sweep)".into(),
                line,
                message: e.message().trim().to_string(),
            }
        })?;
        let keys = KeyMap::of(text).unwrap_or_else(|_| KeyMap::lines(text));
        let err = |key: &str, message: String| CaseError {
            file: file.clone(),
            key: key.to_string(),
            line: keys.line_of(key),
            message,
        };
        for k in table.keys() {
            if !TOP_KEYS.contains(&k.as_str()) {
                return Err(err(
                    k,
                    format!(
                        "is not a sweep key; a sweep file takes: {}",
                        TOP_KEYS.join(", ")
                    ),
                )
                .into());
            }
        }
        let title = match table.get("title") {
            None => String::new(),
            Some(toml::Value::String(s)) => s.clone(),
            Some(_) => return Err(err("title", "must be a string".into()).into()),
        };
        let base_name = match table.get("base") {
            Some(toml::Value::String(s)) => s.clone(),
            Some(_) => {
                return Err(err("base", "must be the base case file's path (a string)".into()).into())
            }
            None => {
                return Err(err(
                    "base",
                    "is missing: name the base case file, e.g. base = \"../wedge-ci.toml\" (relative to the sweep file)".into(),
                )
                .into())
            }
        };
        let base = path.parent().unwrap_or(Path::new(".")).join(&base_name);
        let mode = match table.get("mode") {
            None => Mode::OneAtATime,
            Some(toml::Value::String(s)) if s == "one-at-a-time" => Mode::OneAtATime,
            Some(toml::Value::String(s)) if s == "grid" => Mode::Grid,
            Some(v) => {
                return Err(err(
                    "mode",
                    format!("must be \"one-at-a-time\" or \"grid\", got {v}"),
                )
                .into())
            }
        };
        let seeds = match table.get("seeds") {
            None => None,
            Some(v) => Some(parse_seeds(v, MAX_RUNS).map_err(|m| err("seeds", m))?),
        };
        let mut vary = Vec::new();
        match table.get("vary") {
            None => {}
            Some(toml::Value::Table(t)) => flatten_vary(t, "", &keys, &file, &mut vary)?,
            Some(_) => return Err(err("vary", "must be a table: [vary]".into()).into()),
        }
        // The file's order (the parsed table is sorted by name): names, columns, grid order.
        vary.sort_by_key(|v| v.line.unwrap_or(usize::MAX));
        let mut set = Vec::new();
        match table.get("set") {
            None => {}
            Some(toml::Value::Table(t)) => flatten_set(t, "", &keys, &file, &mut set),
            Some(_) => return Err(err("set", "must be a table: [set]".into()).into()),
        }
        set.sort_by_key(|o| o.line.unwrap_or(usize::MAX));
        // Who owns which key.
        let varied: Vec<&str> = vary
            .iter()
            .flat_map(|v| v.keys.iter().map(String::as_str))
            .collect();
        for (i, k) in varied.iter().enumerate() {
            if varied[..i].contains(k) {
                let v = vary.iter().find(|v| v.keys.iter().any(|x| x == k)).unwrap();
                return Err(err(
                    &format!("vary.{}", v.label),
                    format!("`{k}` is varied by two [vary] entries; vary it once"),
                )
                .into());
            }
        }
        if let Some(v) = vary
            .iter()
            .find(|v| v.keys.iter().any(|k| k == "injection.seed"))
        {
            return Err(err(
                &format!("vary.{}", v.label),
                "`injection.seed` belongs to `seeds`: write seeds = [...] instead".into(),
            )
            .into());
        }
        for o in set.iter().chain(cli) {
            let bad = if o.key == "injection.seed" && seeds.is_some() {
                Some("`injection.seed` belongs to `seeds`; remove one of them".to_string())
            } else if varied.contains(&o.key.as_str()) {
                Some(format!(
                    "`{}` is varied by [vary]; an override would make every point alike: remove one of them",
                    o.key
                ))
            } else {
                None
            };
            if let Some(message) = bad {
                return Err(CaseError {
                    file: o.origin.clone(),
                    key: o.key.clone(),
                    line: o.line,
                    message,
                }
                .into());
            }
        }
        set.extend(cli.iter().cloned());
        let at = parse_at(table.get("at"), &vary, &keys, &file, MAX_RUNS)?;

        let base_text = read_case_file(&base).map_err(|mut e| {
            e.message = format!(
                "{} (the sweep's base, {}{})",
                e.message,
                file,
                keys.line_of("base")
                    .map(|l| format!(" line {l}"))
                    .unwrap_or_default()
            );
            e
        })?;
        let base_file = base.display().to_string();
        let base_case = match Case::from_toml_with(&base_text, &base_file, &set) {
            Ok(c) => c,
            // A [set] whose case is whole only with the varied keys (a blend's kind in [set],
            // its sizes in [vary]): the base is taken at each family's first value, and the
            // error of the base alone stands if that fails too.
            Err(e) => {
                let mut o = set.clone();
                for v in &vary {
                    if let Some(first) = v.values.first() {
                        for (i, k) in v.keys.iter().enumerate() {
                            o.push(Override::from_file(
                                k,
                                v.value_of_key(i, first),
                                &file,
                                v.line,
                            ));
                        }
                    }
                }
                Case::from_toml_with(&base_text, &base_file, &o).map_err(|_| e)?
            }
        };
        let seeds = seeds.unwrap_or_else(|| vec![base_case.injection.seed]);
        let seed_line = keys.line_of("seeds");

        // Points, every run's case validated.
        let combos: Vec<(Assignments, Vec<usize>)> = match mode {
            _ if vary.is_empty() => vec![(vec![], vec![])],
            Mode::OneAtATime => vary
                .iter()
                .enumerate()
                .flat_map(|(e, v)| {
                    v.values
                        .iter()
                        .map(move |x| (vec![(e, x.clone())], vec![e]))
                })
                .collect(),
            Mode::Grid => {
                let mut all: Vec<Assignments> = vec![vec![]];
                for (e, v) in vary.iter().enumerate() {
                    all = all
                        .into_iter()
                        .flat_map(|c| {
                            v.values.iter().map(move |x| {
                                let mut c = c.clone();
                                c.push((e, x.clone()));
                                c
                            })
                        })
                        .collect();
                    if all.len() * seeds.len() > MAX_RUNS {
                        break;
                    }
                }
                let families: Vec<usize> = (0..vary.len()).collect();
                all.into_iter().map(|c| (c, families.clone())).collect()
            }
        };
        let most_seeds = at
            .iter()
            .filter_map(|a| a.seeds.as_ref().map(Vec::len))
            .fold(seeds.len(), usize::max);
        if combos.len() * most_seeds > MAX_RUNS {
            return Err(err(
                "vary",
                format!(
                    "plans {} runs, more than {MAX_RUNS}; shorten the lists or the seeds",
                    combos.len() * most_seeds
                ),
            )
            .into());
        }
        let mut points: Vec<Point> = Vec::new();
        let mut cases: Vec<Case> = Vec::new();
        let mut errors: Vec<String> = Vec::new();
        for (assignments, families) in combos {
            let name = point_name(&vary, &assignments);
            let mut overrides = set.clone();
            for (e, value) in &assignments {
                let v = &vary[*e];
                for (i, k) in v.keys.iter().enumerate() {
                    overrides.push(Override::from_file(
                        k,
                        v.value_of_key(i, value),
                        &file,
                        v.line,
                    ));
                }
            }
            // [[at]] tables: their keys over [set] and --set, the last one's seeds.
            let mut point_seeds = &seeds;
            for a in matching(&at, &assignments) {
                overrides.extend(a.set.iter().cloned());
                if let Some(s) = &a.seeds {
                    point_seeds = s;
                }
            }
            let mut runs = Vec::new();
            for &seed in point_seeds {
                let mut o = overrides.clone();
                o.push(Override::from_file(
                    "injection.seed",
                    toml::Value::Integer(seed as i64),
                    &file,
                    seed_line,
                ));
                match Case::from_toml_with(&base_text, &base_file, &o) {
                    Ok(case) => runs.push(PlannedRun {
                        name: format!("{name}-seed-{seed}"),
                        seed,
                        case,
                    }),
                    Err(e) => {
                        let msg = format!("{e} (point {name})");
                        if !errors.contains(&msg) {
                            errors.push(msg);
                        }
                    }
                }
            }
            if runs.len() < point_seeds.len() {
                continue;
            }
            // The same case as an earlier point: run it once, in both families.
            let mut key = runs[0].case.clone();
            key.injection.seed = 0;
            if let Some(i) = cases.iter().position(|c| *c == key) {
                for f in families {
                    if !points[i].families.contains(&f) {
                        points[i].families.push(f);
                    }
                }
                continue;
            }
            cases.push(key);
            points.push(Point {
                name,
                assignments,
                families,
                runs,
            });
        }
        if !errors.is_empty() {
            anyhow::bail!(
                "{} of the sweep's points cannot run; nothing was run:\n  {}",
                errors.len(),
                errors.join("\n  ")
            );
        }
        // Distinct folder names, whatever the values' spelling.
        let mut seen = std::collections::HashSet::new();
        for p in &mut points {
            let mut name = p.name.clone();
            let mut n = 2;
            while !seen.insert(name.clone()) {
                name = format!("{}-{n}", p.name);
                n += 1;
            }
            if name != p.name {
                for r in &mut p.runs {
                    r.name = format!("{name}-seed-{}", r.seed);
                }
                p.name = name;
            }
        }
        Ok(Sweep {
            file: path.to_path_buf(),
            text: text.to_string(),
            title,
            base,
            base_case,
            mode,
            seeds,
            vary,
            set,
            points,
        })
    }

    /// Every planned run, point by point.
    pub fn runs(&self) -> impl Iterator<Item = (&Point, &PlannedRun)> {
        self.points
            .iter()
            .flat_map(|p| p.runs.iter().map(move |r| (p, r)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sweep(text: &str) -> anyhow::Result<Sweep> {
        let file = Path::new(env!("CARGO_MANIFEST_DIR")).join("cases/x.toml");
        Sweep::from_toml(
            &text.replace("../wedge-ci.toml", "wedge-ci.toml"),
            &file,
            &[],
        )
    }

    /// A list of tuples gives each key joined by `+` its own value (the taper study: each
    /// length with the cell count that keeps 2 mm cells); the first key names the points.
    #[test]
    fn a_list_of_tuples_sets_each_key_its_own_value() {
        let s = sweep(
            "base = \"../wedge-ci.toml\"\nseeds = [1, 2]\n[vary]\n\
             \"fracture.length+mesh.nx\" = [[0.01, 5], [0.02, 10]]\n",
        )
        .unwrap();
        assert_eq!(s.points.len(), 2);
        let got: Vec<(String, f64, usize)> = s
            .points
            .iter()
            .flat_map(|p| p.runs.iter())
            .map(|r| (r.name.clone(), r.case.fracture.length, r.case.mesh.nx))
            .collect();
        assert_eq!(
            got,
            vec![
                ("length-0.01-seed-1".to_string(), 0.01, 5),
                ("length-0.01-seed-2".to_string(), 0.01, 5),
                ("length-0.02-seed-1".to_string(), 0.02, 10),
                ("length-0.02-seed-2".to_string(), 0.02, 10),
            ]
        );
        for (text, says) in [
            (
                "\"fracture.length+mesh.nx\" = [[0.01, 5], [0.02]]",
                "with 1 values for the 2 keys",
            ),
            (
                "\"fracture.length\" = [[0.01], [0.02]]",
                "one key takes a list of values",
            ),
            (
                "\"fracture.length+mesh.nx\" = [[0.01, 5], [0.01, 10]]",
                "twice as the first key's value",
            ),
            (
                "\"fracture.length+mesh.nx\" = [[0.01, 5], 0.02]",
                "each value must be a number",
            ),
        ] {
            let e = sweep(&format!("base = \"../wedge-ci.toml\"\n[vary]\n{text}\n"))
                .unwrap_err()
                .to_string();
            assert!(e.contains(says) && e.contains("x.toml:3:"), "{text}: {e}");
        }
    }

    #[test]
    fn one_at_a_time_dedupes_the_base_and_grid_multiplies() {
        let s = sweep(
            "base = \"../wedge-ci.toml\"\nseeds = [1, 2]\n[vary]\n\
             \"particles.friction+particles.wall_friction\" = [0.2, 0.6]\n\
             \"particles.poisson_ratio\" = [0.3, 0.4]\n",
        )
        .unwrap();
        // friction 0.6 and poisson 0.3 are both the base case: one point, two families.
        assert_eq!(
            s.points.len(),
            3,
            "{:?}",
            s.points.iter().map(|p| &p.name).collect::<Vec<_>>()
        );
        assert_eq!(s.points[1].name, "friction-0.6");
        assert_eq!(s.points[1].families, vec![0, 1]);
        assert_eq!(s.points[0].runs[1].name, "friction-0.2-seed-2");
        assert_eq!(s.points[0].runs[0].case.particles.wall_friction, 0.2);
        assert_eq!(s.points[0].runs[1].case.injection.seed, 2);
        let g = sweep(
            "base = \"../wedge-ci.toml\"\nmode = \"grid\"\n[vary]\n\
             \"particles.friction\" = [0.2, 0.6]\n\"fluid.viscosity\" = [0.01, 1e-4]\n",
        )
        .unwrap();
        assert_eq!(g.points.len(), 4);
        assert_eq!(g.points[1].name, "friction-0.2-viscosity-1e-4");
        assert_eq!(g.seeds, vec![1]);
    }

    /// `[[at]]`: the points of an entry at some values take their own seeds and keys (the
    /// paper's f = 0.2 with three seeds to 14 volumes), matched by value (a range's 0.2).
    #[test]
    fn at_tables_give_points_their_own_seeds_and_keys() {
        let s = sweep(
            "base = \"../wedge-ci.toml\"\nseeds = [2, 3]\n[vary]\n\
             \"particles.friction+particles.wall_friction\" = { from = 0.0, to = 0.6, step = 0.2 }\n\
             [[at]]\nvary = \"particles.friction+particles.wall_friction\"\nvalues = [0.2, 0.4]\n\
             seeds = [2, 3, 4]\n\
             [[at]]\nvary = \"particles.friction+particles.wall_friction\"\nvalues = [0.2]\n\
             set = { \"time.fracture_volumes\" = 14.0 }\n",
        )
        .unwrap();
        let got: Vec<(String, usize, f64)> = s
            .points
            .iter()
            .map(|p| {
                (
                    p.name.clone(),
                    p.runs.len(),
                    p.runs[0].case.time.fracture_volumes,
                )
            })
            .collect();
        let v = s.base_case.time.fracture_volumes;
        assert_eq!(
            got,
            vec![
                ("friction-0".to_string(), 2, v),
                ("friction-0.2".to_string(), 3, 14.0),
                ("friction-0.4".to_string(), 3, v),
                ("friction-0.6".to_string(), 2, v),
            ]
        );
        assert_eq!(s.points[1].runs[2].name, "friction-0.2-seed-4");
        assert_eq!(s.points[1].runs[2].case.injection.seed, 4);
        assert_eq!(s.points[1].runs[2].case.particles.wall_friction, 0.2);
        for (at, says) in [
            ("vary = \"fluid.viscosity\"\nvalues = [0.2]\nseeds = 3", "is not a [vary] entry"),
            ("vary = \"particles.friction\"\nvalues = [0.3]\nseeds = 3", "0.3 is not one of"),
            (
                "vary = \"particles.friction\"\nvalues = [0.2]\nset = { \"particles.friction\" = 0.1 }",
                "which [vary] varies",
            ),
            ("vary = \"particles.friction\"\nvalues = [0.2]\nseed = 3", "`seed` is not a key of [[at]]"),
            ("vary = \"particles.friction\"\nvalues = [0.2]", "gives neither seeds nor set"),
        ] {
            let e = sweep(&format!(
                "base = \"../wedge-ci.toml\"\n[vary]\n\"particles.friction\" = [0.2, 0.6]\n[[at]]\n{at}\n"
            ))
            .unwrap_err()
            .to_string();
            assert!(e.contains(says) && e.contains("at[1]"), "{at}: {e}");
        }
    }

    #[test]
    fn errors_name_the_sweep_key_and_line() {
        let e = sweep("base = \"../wedge-ci.toml\"\nsedes = 3\n").unwrap_err();
        let e = e.downcast::<CaseError>().unwrap();
        assert_eq!((e.key.as_str(), e.line), ("sedes", Some(2)));
        let e = sweep("base = \"../wedge-ci.toml\"\n[vary]\n\"particles.friction\" = 0.3\n")
            .unwrap_err()
            .downcast::<CaseError>()
            .unwrap();
        assert_eq!(e.line, Some(3));
        let e = sweep(
            "base = \"../wedge-ci.toml\"\n[vary]\n\"particles.friction\" = [0.3]\n[set]\n\"particles.friction\" = 0.2\n",
        )
        .unwrap_err()
        .downcast::<CaseError>()
        .unwrap();
        assert_eq!((e.key.as_str(), e.line), ("particles.friction", Some(5)));
    }
}
