//! What a run's summary.json says besides its sealing metrics, as typed fields: the run's
//! identity ([`RunInfo`], written from the start), its end ([`RunEnd`], written when it
//! finishes), and how the two are merged with the status and the metrics into the file.

use super::backends::{FluidBackend, ParticleBackend};
use super::RunSpec;
use anyhow::Result;
use serde::{Deserialize, Serialize};
use serde_json::{json, Value};
use std::path::PathBuf;

/// The summary's keys that differ between two identical runs (wall times and timings, the
/// process, the machine, when, from which build, where): every identity check (resume, a
/// sweep against its SLURM array, refactors) compares the rest. docs/outputs.md
/// lists them.
pub const VOLATILE_KEYS: &[&str] = &[
    "wall_time_s",
    "wall_time_per_step_s",
    "fluid_exchange",
    "particle_exchange",
    "threads",
    "pid",
    "host",
    "heartbeat_utc",
    "started_utc",
    "git_commit",
    "case_file",
    "resumed_at_steps",
    "previous_end_fracture_volumes",
];

/// The summary's keys that restate the case's settings (the steps, the filter window, sleeping), not
/// results: a sweep's points.csv gives no statistics of them (sweep.csv keeps them per run).
pub const SETTING_KEYS: &[&str] = &[
    "cfd_step_s",
    "dem_step_s",
    "dem_steps_per_coupling",
    "filter_window_s",
    "sleep",
];

/// Now, as RFC 3339 UTC to the second.
pub fn utc_now() -> String {
    humantime::format_rfc3339_seconds(std::time::SystemTime::now()).to_string()
}

/// A case key that `run --resume --set` changed (the summary's `changed_on_resume`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CaseChange {
    /// The checkpoint's coupling step the resume went on from.
    pub coupling_step: u64,
    pub key: String,
    /// The key's value before and after, as case.toml writes it.
    pub from: String,
    pub to: String,
}

/// Who ran the run, on what, and what its earlier parts did to it: the summary's keys from
/// the start of the run (a running summary holds them too).
#[derive(Debug, Clone, Serialize)]
pub struct RunInfo {
    pub fluid_backend: FluidBackend,
    pub particle_backend: ParticleBackend,
    pub fracseal_version: &'static str,
    pub case_file: PathBuf,
    pub case_hash: String,
    pub dem_step_s: f64,
    pub dem_steps_per_coupling: usize,
    pub cfd_step_s: f64,
    pub threads: usize,
    pub pid: u32,
    pub host: String,
    pub started_utc: String,
    /// Null where fracseal was not built from a checkout.
    pub git_commit: Option<&'static str>,
    /// The coupling steps at which the run was resumed so far, oldest first.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub resumed_at_steps: Vec<u64>,
    /// The end volumes a resume moved away from, oldest first.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub previous_end_fracture_volumes: Vec<f64>,
    /// The keys resumes changed, oldest first.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub changed_on_resume: Vec<CaseChange>,
}

impl RunInfo {
    /// The info of a run of `spec` starting now on the current thread pool (a resume adds its
    /// record from the checkpoint).
    pub fn new(spec: &RunSpec) -> RunInfo {
        let case = &spec.case;
        let derived = case.derived();
        RunInfo {
            fluid_backend: spec.fluid,
            particle_backend: spec.particles,
            fracseal_version: env!("CARGO_PKG_VERSION"),
            case_file: spec.case_file.clone(),
            case_hash: super::case_hash(case),
            dem_step_s: derived.dem_step_s,
            dem_steps_per_coupling: derived.dem_steps_per_coupling,
            cfd_step_s: case.time.cfd_step,
            threads: rayon::current_num_threads(),
            pid: std::process::id(),
            host: crate::io::lock::host_name(),
            started_utc: utc_now(),
            git_commit: option_env!("FRACSEAL_GIT_COMMIT"),
            resumed_at_steps: Vec::new(),
            previous_end_fracture_volumes: Vec::new(),
            changed_on_resume: Vec::new(),
        }
    }
}

/// What the run did, for the summary of a run that finished (complete or stopped): the
/// external programs, the wall time, the steps and the particles, sleeping, and how to go on.
#[derive(Debug, Clone, Serialize)]
pub struct RunEnd {
    pub fluid_version: Option<String>,
    pub particle_version: Option<String>,
    pub fluid_exchange: Option<Value>,
    pub particle_exchange: Option<Value>,
    pub wall_time_s: f64,
    pub coupling_steps: u64,
    pub simulated_time_s: f64,
    pub injected_fracture_volumes: f64,
    pub particles_created: u64,
    pub particles_queued: u64,
    pub particles_removed: u64,
    pub particles_at_end: usize,
    pub wall_time_per_step_s: f64,
    pub sleep: bool,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub particle_steps_asleep_fraction: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub particle_rows_skipped_fraction: Option<f64>,
    /// A stopped run's checkpoint step and the command that continues it.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub resume: Option<String>,
    /// The pressure test's keys, where the case has one.
    #[serde(flatten, skip_serializing_if = "Option::is_none")]
    pub pressure_test: Option<super::pressure_test::PressureTestReport>,
    /// What was injected and what the seal holds, by size.
    #[serde(flatten)]
    pub sizes: SizeReport,
}

/// The sizes of what was injected and of what stopped (docs/outputs.md): D10, D50 and D90
/// by volume, m; null where there is none (no particle injected, no sealing zone, no bridge).
#[derive(Debug, Clone, Default, Serialize)]
pub struct SizeReport {
    pub injected_d10_m: Option<f64>,
    pub injected_d50_m: Option<f64>,
    pub injected_d90_m: Option<f64>,
    pub seal_d10_m: Option<f64>,
    pub seal_d50_m: Option<f64>,
    pub seal_d90_m: Option<f64>,
    pub first_bridge_diameter_m: Option<f64>,
    /// A blend of several components: each one's share of the sealing zone's solid volume
    /// at the injection's end, by name (absent for one material; null without a zone).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub seal_component_shares: Option<Option<std::collections::BTreeMap<String, f64>>>,
}

impl SizeReport {
    /// `components`: the blend's component names (empty for one material).
    pub fn new(
        injected: Option<[f64; 3]>,
        seal: crate::analysis::sealing::SealSizes,
        components: &[String],
    ) -> SizeReport {
        let shares = (!components.is_empty()).then(|| {
            (!seal.zone_component_shares.is_empty()).then(|| {
                components
                    .iter()
                    .enumerate()
                    .map(|(k, name)| {
                        let share = seal.zone_component_shares.get(k).copied().unwrap_or(0.0);
                        (name.clone(), share)
                    })
                    .collect()
            })
        });
        SizeReport {
            injected_d10_m: injected.map(|d| d[0]),
            injected_d50_m: injected.map(|d| d[1]),
            injected_d90_m: injected.map(|d| d[2]),
            seal_d10_m: seal.zone.map(|d| d[0]),
            seal_d50_m: seal.zone.map(|d| d[1]),
            seal_d90_m: seal.zone.map(|d| d[2]),
            first_bridge_diameter_m: seal.first_bridge_diameter,
            seal_component_shares: shares,
        }
    }
}

/// The content of summary.json: the status (and a partial run's reason), then the metrics
/// (with the run's end), then the info, each later key over an earlier one of the same name.
pub fn compose(
    status: &str,
    reason: Option<&str>,
    metrics: Option<Value>,
    info: &RunInfo,
) -> Result<Value> {
    let mut s = json!({ "status": status, "heartbeat_utc": utc_now() });
    if let Some(r) = reason {
        s["reason"] = json!(r);
    }
    if let (Some(Value::Object(m)), Value::Object(o)) = (metrics, &mut s) {
        o.extend(m);
    }
    if let (Value::Object(info), Value::Object(o)) = (serde_json::to_value(info)?, &mut s) {
        o.extend(info);
    }
    Ok(s)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The info and the end write the keys the untyped summary wrote: nulls kept, the
    /// resumes' record and the sleep shares absent when there is none, NaN as null.
    #[test]
    fn the_typed_summary_writes_the_keys_it_wrote_untyped() {
        let spec = RunSpec::load(
            std::path::Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/cases/wedge-ci.toml")),
            std::path::Path::new("out"),
        )
        .unwrap();
        let info = RunInfo::new(&spec);
        let v = serde_json::to_value(&info).unwrap();
        let keys: Vec<&str> = v.as_object().unwrap().keys().map(String::as_str).collect();
        assert_eq!(
            keys,
            [
                "case_file",
                "case_hash",
                "cfd_step_s",
                "dem_step_s",
                "dem_steps_per_coupling",
                "fluid_backend",
                "fracseal_version",
                "git_commit",
                "host",
                "particle_backend",
                "pid",
                "started_utc",
                "threads"
            ]
        );
        assert_eq!(v["fluid_backend"], "native");
        assert_eq!(v["particle_backend"], "native");
        let resumed = RunInfo {
            resumed_at_steps: vec![40],
            previous_end_fracture_volumes: vec![3.0],
            changed_on_resume: vec![CaseChange {
                coupling_step: 40,
                key: "particles.sleep".into(),
                from: "false".into(),
                to: "true".into(),
            }],
            ..info.clone()
        };
        let s = compose("running", None, None, &resumed).unwrap();
        assert_eq!(s["resumed_at_steps"], json!([40]));
        assert_eq!(s["previous_end_fracture_volumes"], json!([3.0]));
        assert_eq!(
            s["changed_on_resume"],
            json!([{"coupling_step": 40, "key": "particles.sleep", "from": "false", "to": "true"}])
        );
        let end = RunEnd {
            fluid_version: None,
            particle_version: None,
            fluid_exchange: None,
            particle_exchange: None,
            wall_time_s: 1.5,
            coupling_steps: 3,
            simulated_time_s: f64::NAN,
            injected_fracture_volumes: 0.25,
            particles_created: 7,
            particles_queued: 0,
            particles_removed: 1,
            particles_at_end: 6,
            wall_time_per_step_s: 0.5,
            sleep: false,
            particle_steps_asleep_fraction: None,
            particle_rows_skipped_fraction: None,
            resume: None,
            pressure_test: None,
            sizes: SizeReport::new(
                Some([0.1e-3, 0.2e-3, 0.3e-3]),
                crate::analysis::sealing::SealSizes::default(),
                &[],
            ),
        };
        let e = serde_json::to_value(&end).unwrap();
        // The sizes: flat keys, null where there is no seal.
        assert_eq!(e["injected_d50_m"], json!(0.2e-3));
        assert_eq!(e["seal_d50_m"], Value::Null);
        assert_eq!(e["fluid_version"], Value::Null);
        assert_eq!(e["simulated_time_s"], Value::Null);
        assert!(e.get("particle_steps_asleep_fraction").is_none() && e.get("resume").is_none());
        let s = compose("partial", Some("stopped"), Some(e), &info).unwrap();
        assert_eq!(
            (&s["status"], &s["reason"]),
            (&json!("partial"), &json!("stopped"))
        );
        assert!(s.get("resumed_at_steps").is_none() && s.get("changed_on_resume").is_none());
    }
}
