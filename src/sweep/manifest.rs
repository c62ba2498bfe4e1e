//! The sweep manifest (`DIR/sweep.json`): what a sweep folder is meant to hold, written
//! before the runs start: the points, their varied values, the paper's parameters of each
//! point, the runs and the case hash each run must have.

use super::Sweep;
use anyhow::{Context, Result};
use serde::{Deserialize, Serialize};
use serde_json::Value;
use std::collections::BTreeMap;
use std::path::Path;

/// The manifest's file name in a sweep folder.
pub const MANIFEST: &str = "sweep.json";

/// What a sweep folder is meant to hold: written before the runs start.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Manifest {
    pub fracseal_version: String,
    pub title: String,
    pub sweep_file: String,
    pub base: String,
    /// "one-at-a-time" or "grid".
    pub mode: String,
    pub vary: Vec<ManifestVary>,
    pub points: Vec<ManifestPoint>,
}

/// A `[vary]` entry.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct ManifestVary {
    pub label: String,
    pub keys: Vec<String>,
    /// The base case's value of the first key.
    pub base_value: Value,
}

/// A point of the sweep.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct ManifestPoint {
    pub name: String,
    /// The point's value of each `[vary]` entry (its first key, from the resolved case).
    pub values: Vec<Value>,
    /// The entries whose lists made this point (indices into `vary`).
    pub families: Vec<usize>,
    /// The parameters the paper swept, as this point's case has them
    /// (`fluid.viscosity`, `particles.diameter`, `particles.diameter_over_inlet_width`, ...).
    pub parameters: BTreeMap<String, f64>,
    /// The fracture the point's verdicts are for.
    pub wedge: String,
    /// The fracture is the paper's (Table 3's defaults).
    pub paper_wedge: bool,
    pub runs: Vec<ManifestRun>,
}

/// A run of a point.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct ManifestRun {
    pub name: String,
    pub seed: u64,
    /// [`crate::run::case_hash`] of its resolved case: a run folder with another hash is not
    /// this run.
    pub case_hash: String,
}

fn value_at(case: &crate::case::Case, key: &str) -> Value {
    let v = serde_json::to_value(case).unwrap_or(Value::Null);
    v.pointer(&format!("/{}", key.replace('.', "/")))
        .cloned()
        .unwrap_or(Value::Null)
}

/// "L 10 mm x H 5 mm, W_fi 1 mm to 0.34 mm".
pub fn wedge(f: &crate::case::Fracture) -> String {
    let mm = |x: f64| (x * 1e3 * 1e6).round() / 1e6;
    format!(
        "L {} mm x H {} mm, W_fi {} mm to {} mm",
        mm(f.length),
        mm(f.height),
        mm(f.inlet_width),
        mm(f.outlet_width)
    )
}

impl Manifest {
    pub fn of(sweep: &Sweep) -> Manifest {
        let vary = sweep
            .vary
            .iter()
            .map(|v| ManifestVary {
                label: v.label.clone(),
                keys: v.keys.clone(),
                base_value: value_at(&sweep.base_case, &v.keys[0]),
            })
            .collect();
        let points = sweep
            .points
            .iter()
            .map(|p| {
                let c = &p.runs[0].case;
                let parameters = BTreeMap::from([
                    ("fluid.viscosity".to_string(), c.fluid.viscosity),
                    // A blend's D50 by volume.
                    (
                        "particles.diameter".to_string(),
                        c.particles.median_diameter(),
                    ),
                    (
                        "particles.diameter_over_inlet_width".to_string(),
                        c.particles.median_diameter() / c.fracture.inlet_width,
                    ),
                    (
                        "particles.youngs_modulus".to_string(),
                        c.particles.youngs_modulus,
                    ),
                    (
                        "particles.poisson_ratio".to_string(),
                        c.particles.poisson_ratio,
                    ),
                    ("particles.friction".to_string(), c.particles.friction),
                    (
                        "particles.wall_friction".to_string(),
                        c.particles.wall_friction,
                    ),
                ]);
                ManifestPoint {
                    name: p.name.clone(),
                    values: sweep.vary.iter().map(|v| value_at(c, &v.keys[0])).collect(),
                    families: p.families.clone(),
                    parameters,
                    wedge: wedge(&c.fracture),
                    paper_wedge: c.fracture == crate::case::Fracture::default(),
                    runs: p
                        .runs
                        .iter()
                        .map(|r| ManifestRun {
                            name: r.name.clone(),
                            seed: r.seed,
                            case_hash: crate::run::case_hash(&r.case),
                        })
                        .collect(),
                }
            })
            .collect();
        Manifest {
            fracseal_version: env!("CARGO_PKG_VERSION").into(),
            title: sweep.title.clone(),
            sweep_file: sweep.file.display().to_string(),
            base: sweep.base.display().to_string(),
            mode: sweep.mode.name().into(),
            vary,
            points,
        }
    }

    pub fn read(dir: &Path) -> Result<Manifest> {
        let path = dir.join(MANIFEST);
        let text = std::fs::read(&path).with_context(|| {
            format!(
                "reading {} (is {} a sweep folder?)",
                path.display(),
                dir.display()
            )
        })?;
        serde_json::from_slice(&text).with_context(|| format!("reading {}", path.display()))
    }
}
