//! Checkpoints of a run, and what `fracseal run --resume DIR` reads back (DESIGN.md section 5).
//!
//! A checkpoint is the raw state of everything the next coupling step depends on, so that
//! nothing is rebuilt on resume (a rebuild re-sorts the particles and changes the summation
//! order): the backends' own state, the coupler's, and the run loop's (the sealing monitor's
//! timers and filters, the results folder's rows, snapshot and side-view cursors). On the
//! native pair a resumed run therefore writes the same timeseries.csv, byte for byte, as one
//! that never stopped, on any thread count (the kernels are bitwise the same across thread
//! counts).
//!
//! Layout, inside the results folder:
//!
//! ```text
//! checkpoint/manifest.json   what the checkpoint is: format, case hash, backends, step, time
//! checkpoint/run.bin         the run loop's state (bincode)
//! checkpoint/coupler.bin     the coupler's state
//! checkpoint/fluid/          the fluid backend's files
//! checkpoint/particles/      the particle backend's files
//! ```
//!
//! It is written atomically: into `checkpoint.tmp/`, the manifest last, then renamed over the
//! old one (kept as `checkpoint.old/` for the moment between the two renames). A folder
//! without its manifest is never read. The manifest lists every other file of the checkpoint
//! with its size and FNV-1a 64 checksum; reading the manifest checks them, so a file changed,
//! cut, missing or added since is named as corruption before anything is loaded or written
//! (8 bytes overwritten in the fluid's state used to resume quietly into other results). A complete run keeps its final checkpoint
//! ([`Manifest::final_step`]), from which `run --resume DIR --fracture-volumes V` goes on.

use super::output::{Output, OutputState};
use super::summary::CaseChange;
use crate::analysis::sealing::SealingMonitor;
use crate::coupling::Coupler;
use crate::io::{read_state, write_atomic, write_state};
use anyhow::{bail, ensure, Context, Result};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// The checkpoint's folder in a results folder.
pub const DIR: &str = "checkpoint";
const TMP: &str = "checkpoint.tmp";
const OLD: &str = "checkpoint.old";
/// Bumped when the layout of the state changes: an older checkpoint is refused by name.
/// 2: the manifest's checksums, and the coupler's `fluid_at_particle`.
/// 3: the backends' states as named structs, the native DEM's sleep state.
/// 4: the run's case file and its resumes' record in run.bin ([`LoopState`]): a resume reads
/// nothing back from summary.json.
/// 5: the coupler's inlet (a pressure test's ramp, the inlet's last condition) in
/// coupler.bin, and the pressure test's state in run.bin.
/// 6: a blend's insertion (its size distribution, the queued particle's radius, the created
/// diameters) in coupler.bin, the seal's sizes in the sealing monitor (run.bin).
/// 7: blends of several materials: each particle's component (the native DEM's and
/// LIGGGHTS's states, the queued particle's in coupler.bin), the walls' material in the
/// monitor's fracture and the seal's component shares (run.bin).
/// 8: each native particle's Coulomb margin at sleep (near-limit sleepers'
/// wake tolerances).
pub const FORMAT: u32 = 8;

/// One file of a checkpoint as its manifest lists it.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct FileSum {
    /// Relative to the checkpoint folder, '/'-separated.
    pub path: String,
    pub bytes: u64,
    /// FNV-1a 64 of the contents, 16 hex digits.
    pub fnv1a64: String,
}

/// FNV-1a, 64 bit: a checksum against corruption (not against tampering).
fn fnv1a64(bytes: &[u8]) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    format!("{h:016x}")
}

/// Every file under `dir` but the manifest, sorted by path, with its checksum.
fn file_sums(dir: &Path) -> Result<Vec<FileSum>> {
    fn walk(root: &Path, at: &Path, out: &mut Vec<FileSum>) -> Result<()> {
        for entry in std::fs::read_dir(at).with_context(|| format!("listing {}", at.display()))? {
            let path = entry?.path();
            if path.is_dir() {
                walk(root, &path, out)?;
                continue;
            }
            let rel = path.strip_prefix(root).expect("under the root");
            let rel: Vec<String> = rel
                .components()
                .map(|c| c.as_os_str().to_string_lossy().into_owned())
                .collect();
            let rel = rel.join("/");
            if rel == "manifest.json" {
                continue;
            }
            let bytes =
                std::fs::read(&path).with_context(|| format!("reading {}", path.display()))?;
            out.push(FileSum {
                path: rel,
                bytes: bytes.len() as u64,
                fnv1a64: fnv1a64(&bytes),
            });
        }
        Ok(())
    }
    let mut out = Vec::new();
    walk(dir, dir, &mut out)?;
    out.sort_by(|a, b| a.path.cmp(&b.path));
    Ok(out)
}

/// Check the files of `checkpoint` against its manifest's list.
fn verify(checkpoint: &Path, listed: &[FileSum]) -> Result<()> {
    let found = file_sums(checkpoint)?;
    let corrupt = |what: String| {
        anyhow::anyhow!(
            "the checkpoint in {} is corrupt: {what}; it cannot be resumed (run the case again, or resume from a copy made before the damage)",
            checkpoint.display()
        )
    };
    for want in listed {
        match found.iter().find(|f| f.path == want.path) {
            None => return Err(corrupt(format!("{} is missing", want.path))),
            Some(f) if f.bytes != want.bytes => {
                return Err(corrupt(format!(
                    "{} holds {} bytes, its manifest says {}",
                    f.path, f.bytes, want.bytes
                )))
            }
            Some(f) if f.fnv1a64 != want.fnv1a64 => {
                return Err(corrupt(format!(
                    "{}'s checksum is {}, its manifest says {}",
                    f.path, f.fnv1a64, want.fnv1a64
                )))
            }
            Some(_) => {}
        }
    }
    if let Some(extra) = found
        .iter()
        .find(|f| !listed.iter().any(|l| l.path == f.path))
    {
        return Err(corrupt(format!("{} is not in its manifest", extra.path)));
    }
    Ok(())
}

/// What a checkpoint is (`manifest.json`, written last).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Manifest {
    pub format: u32,
    pub fracseal_version: String,
    /// The resolved case's hash: a resume refuses a folder whose case.toml changed.
    pub case_hash: String,
    pub fluid_backend: String,
    pub particle_backend: String,
    pub coupling_steps: u64,
    pub time_s: f64,
    pub injected_fracture_volumes: f64,
    pub written_utc: String,
    /// The final checkpoint of a run that reached its end volume, written after the last
    /// step but before that step's sample and outputs: `run --resume DIR --fracture-volumes V`
    /// runs it on from there, as if the run had been given V from the start. Absent (false)
    /// in the manifests of older builds, which removed a complete run's checkpoint.
    #[serde(default)]
    pub final_step: bool,
    /// Every other file of the checkpoint with its size and checksum ([`FileSum`]).
    pub files: Vec<FileSum>,
    /// The manifest's own FNV-1a 64, of its JSON with this field empty
    /// ([`Manifest::own_sum`]): a damaged manifest is named as such. Empty in the format-3
    /// manifests written before it, which are read unchecked.
    #[serde(default)]
    pub manifest_fnv1a64: String,
}

impl Manifest {
    /// An error unless this is a checkpoint of the native pair (`ckpt`, `what` needs it: the
    /// benchmarks and the energy ledger restore it into native backends).
    pub fn ensure_native_pair(&self, ckpt: &Path, what: &str) -> Result<()> {
        anyhow::ensure!(
            (self.fluid_backend.as_str(), self.particle_backend.as_str()) == ("native", "native"),
            "{} is a checkpoint of the {} and {} backends; {what}",
            ckpt.display(),
            self.fluid_backend,
            self.particle_backend
        );
        Ok(())
    }

    /// The checksum [`Manifest::manifest_fnv1a64`] holds.
    fn own_sum(&self) -> Result<String> {
        let bare = Manifest {
            manifest_fnv1a64: String::new(),
            ..self.clone()
        };
        Ok(fnv1a64(serde_json::to_string_pretty(&bare)?.as_bytes()))
    }
}

/// The run loop's state at a checkpoint (run.bin): with the backends' and the coupler's, all
/// a resume reads. `M` is the sealing monitor, borrowed where the state is written.
#[derive(Serialize, Deserialize)]
pub struct LoopState<M = SealingMonitor> {
    /// Coupling steps done.
    pub steps: u64,
    pub monitor: M,
    pub output: OutputState,
    /// The single-phase pressure difference of the start-up (the summary's reference).
    pub single_phase_dp: f64,
    /// Wall time of the run before this part, s.
    pub wall_time_s: f64,
    /// The case file the run started from, as it was given (the summary's `case_file`).
    pub case_file: PathBuf,
    /// The coupling steps at which the run was resumed so far.
    pub resumed_at_steps: Vec<u64>,
    /// The end volumes resumes moved away from so far, oldest first.
    pub previous_end_fracture_volumes: Vec<f64>,
    /// The case keys resumes changed so far, oldest first.
    pub changed_on_resume: Vec<CaseChange>,
    /// The pressure test (`[pressure_test]`), where the case has one.
    pub pressure_test: Option<super::pressure_test::PressureTestRun>,
}

/// Writes the checkpoints of one run: every `interval` of wall time, and when asked.
pub struct Checkpointer {
    dir: PathBuf,
    interval: Option<f64>,
    last: Instant,
    /// The manifest's fixed part.
    case_hash: String,
    backends: (String, String),
    pub single_phase_dp: f64,
    /// Wall time before this part of the run and when this part started.
    pub wall_before: f64,
    pub started: Instant,
    /// False where a backend cannot write checkpoints.
    pub enabled: bool,
}

impl Checkpointer {
    /// Checkpoints of the run in `run_dir`; `interval` in wall-clock seconds (0: only when
    /// asked, on a signal).
    pub fn new(
        run_dir: &Path,
        interval: f64,
        case_hash: String,
        backends: (&str, &str),
        enabled: bool,
    ) -> Checkpointer {
        Checkpointer {
            dir: run_dir.to_path_buf(),
            interval: (interval > 0.0).then_some(interval),
            last: Instant::now(),
            case_hash,
            backends: (backends.0.to_string(), backends.1.to_string()),
            single_phase_dp: f64::NAN,
            wall_before: 0.0,
            started: Instant::now(),
            enabled,
        }
    }

    /// Wall time of the whole run so far, s.
    pub fn wall_time_s(&self) -> f64 {
        self.wall_before + self.started.elapsed().as_secs_f64()
    }

    /// Whether the interval has passed since the last checkpoint.
    pub fn due(&self) -> bool {
        self.enabled
            && self
                .interval
                .is_some_and(|i| self.last.elapsed().as_secs_f64() >= i)
    }

    /// Write a checkpoint of the state after `steps` coupling steps (`final_step`: after the
    /// last step's coupling, before its sample and outputs; see [`Manifest::final_step`]).
    pub fn write(
        &mut self,
        coupler: &mut Coupler,
        steps: u64,
        monitor: &SealingMonitor,
        output: &mut Output,
        final_step: bool,
        test: Option<&super::pressure_test::PressureTestRun>,
    ) -> Result<()> {
        ensure!(
            self.enabled,
            "the backends of this run cannot write checkpoints"
        );
        // A failed checkpoint (a full disk) is tried again at the next interval, not at
        // every step, and leaves no half-written folder behind to fill the disk further.
        self.last = Instant::now();
        let written = self.write_parts(coupler, steps, monitor, output, final_step, test);
        if written.is_err() {
            let _ = std::fs::remove_dir_all(self.dir.join(TMP));
        }
        written
    }

    fn write_parts(
        &mut self,
        coupler: &mut Coupler,
        steps: u64,
        monitor: &SealingMonitor,
        output: &mut Output,
        final_step: bool,
        test: Option<&super::pressure_test::PressureTestRun>,
    ) -> Result<()> {
        let tmp = self.dir.join(TMP);
        if tmp.exists() {
            std::fs::remove_dir_all(&tmp).with_context(|| format!("clearing {}", tmp.display()))?;
        }
        std::fs::create_dir_all(&tmp).with_context(|| format!("creating {}", tmp.display()))?;
        coupler.save_checkpoint(&tmp)?;
        let rec = *coupler.last_record();
        let output_state = output.state()?;
        // The resumes' record is the summary's (the run's info), carried on from here.
        let info = output.folder.info();
        let state = LoopState {
            steps,
            monitor,
            output: output_state,
            single_phase_dp: self.single_phase_dp,
            wall_time_s: self.wall_time_s(),
            case_file: info.case_file.clone(),
            resumed_at_steps: info.resumed_at_steps.clone(),
            previous_end_fracture_volumes: info.previous_end_fracture_volumes.clone(),
            changed_on_resume: info.changed_on_resume.clone(),
            pressure_test: test.cloned(),
        };
        write_state(&tmp.join("run.bin"), &state)?;
        let manifest = Manifest {
            format: FORMAT,
            fracseal_version: env!("CARGO_PKG_VERSION").to_string(),
            case_hash: self.case_hash.clone(),
            fluid_backend: self.backends.0.clone(),
            particle_backend: self.backends.1.clone(),
            coupling_steps: steps,
            time_s: rec.time,
            injected_fracture_volumes: rec.injected_volumes,
            written_utc: super::summary::utc_now(),
            final_step,
            files: file_sums(&tmp)?,
            manifest_fnv1a64: String::new(),
        };
        let manifest = Manifest {
            manifest_fnv1a64: manifest.own_sum()?,
            ..manifest
        };
        write_atomic(
            &tmp.join("manifest.json"),
            serde_json::to_string_pretty(&manifest)?.as_bytes(),
        )?;
        let (current, old) = (self.dir.join(DIR), self.dir.join(OLD));
        if old.exists() {
            std::fs::remove_dir_all(&old).with_context(|| format!("clearing {}", old.display()))?;
        }
        if current.exists() {
            std::fs::rename(&current, &old)
                .with_context(|| format!("moving {} aside", current.display()))?;
        }
        std::fs::rename(&tmp, &current)
            .with_context(|| format!("renaming {} to {}", tmp.display(), current.display()))?;
        if old.exists() {
            std::fs::remove_dir_all(&old).with_context(|| format!("removing {}", old.display()))?;
        }
        Ok(())
    }
}

/// The checkpoint folder of the run in `run_dir`: `checkpoint/`, or `checkpoint.old/` where a
/// checkpoint was being replaced when the run died. Only a folder with its manifest counts.
pub fn find(run_dir: &Path) -> Result<PathBuf> {
    for sub in [DIR, OLD] {
        let p = run_dir.join(sub);
        if p.join("manifest.json").is_file() {
            return Ok(p);
        }
    }
    bail!(
        "{} holds no checkpoint to resume from: a run writes one every output.checkpoint_interval seconds and when SIGINT, SIGTERM or SIGHUP stops it",
        run_dir.display()
    )
}

/// Read a checkpoint's manifest and check the checkpoint's files against it.
pub fn manifest(checkpoint: &Path) -> Result<Manifest> {
    let path = checkpoint.join("manifest.json");
    let text = std::fs::read(&path).with_context(|| format!("reading {}", path.display()))?;
    // The format first: an older manifest lacks fields this one needs.
    #[derive(Deserialize)]
    struct Format {
        format: u32,
        #[serde(default)]
        fracseal_version: String,
    }
    let corrupt = |what: &str| {
        anyhow::anyhow!(
            "the checkpoint in {} is corrupt: {what}; it cannot be resumed (run the case again, or resume from a copy made before the damage)",
            checkpoint.display()
        )
    };
    let f: Format = serde_json::from_slice(&text)
        .map_err(|e| corrupt(&format!("manifest.json does not read ({e})")))?;
    ensure!(
        f.format == FORMAT,
        "{} is a checkpoint of format {} (fracseal {}); this fracseal reads format {FORMAT}: resume it with that version, or run the case again",
        checkpoint.display(),
        f.format,
        f.fracseal_version
    );
    let m: Manifest = serde_json::from_slice(&text)
        .map_err(|e| corrupt(&format!("manifest.json does not read ({e})")))?;
    if !m.manifest_fnv1a64.is_empty() && m.own_sum()? != m.manifest_fnv1a64 {
        return Err(corrupt(&format!(
            "manifest.json's own checksum is {}, it says {}",
            m.own_sum()?,
            m.manifest_fnv1a64
        )));
    }
    verify(checkpoint, &m.files)?;
    Ok(m)
}

/// Read a checkpoint's run-loop state.
pub fn loop_state(checkpoint: &Path) -> Result<LoopState> {
    read_state(&checkpoint.join("run.bin"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fnv1a64_has_its_published_values() {
        // The FNV test vectors (Fowler, Noll, Vo): "" and "a".
        assert_eq!(fnv1a64(b""), "cbf29ce484222325");
        assert_eq!(fnv1a64(b"a"), "af63dc4c8601ec8c");
        assert_eq!(fnv1a64(b"foobar"), "85944171f73967e8");
    }

    /// A checkpoint of an older format is named as such before anything of it is read: its
    /// run.bin lacks what this format's resume reads.
    #[test]
    fn an_older_format_is_refused_by_name() {
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(
            dir.path().join("manifest.json"),
            r#"{"format": 3, "fracseal_version": "0.1.0"}"#,
        )
        .unwrap();
        let e = format!("{:#}", manifest(dir.path()).unwrap_err());
        assert!(
            e.contains("a checkpoint of format 3 (fracseal 0.1.0)")
                && e.contains(&format!("this fracseal reads format {FORMAT}")),
            "{e}"
        );
    }

    /// run.bin's layout is tied to [`FORMAT`]: a field added, removed or retyped in
    /// [`LoopState`] changes the bytes of a fixed state, and this test asks for the format to
    /// be bumped with it. The state written with the monitor borrowed reads back whole.
    #[test]
    fn the_loop_state_layout_is_that_of_its_format() {
        let case = crate::case::Case::default();
        let monitor = SealingMonitor::new(
            case.sealing,
            &case.fracture,
            crate::case::expected_inlet_velocity(&case),
            case.particles.diameter,
        );
        let output = OutputState {
            folder: super::super::results::FolderState {
                rows: 2,
                timeseries_bytes: 300,
                particles_pvd: vec![(0.0, "particles_00000.vtp".into())],
                fluid_pvd: vec![(0.0, "fluid_00000.vtu".into())],
                snapshots: 1,
                side_views: Vec::new(),
            },
            immobile: vec![3, 5],
            next_view: 2,
        };
        let state = LoopState {
            steps: 40,
            monitor: &monitor,
            output,
            single_phase_dp: 1234.5,
            wall_time_s: 6.5,
            case_file: PathBuf::from("cases/wedge-ci.toml"),
            resumed_at_steps: vec![20],
            previous_end_fracture_volumes: vec![3.0],
            changed_on_resume: vec![CaseChange {
                coupling_step: 20,
                key: "particles.sleep".into(),
                from: "false".into(),
                to: "true".into(),
            }],
            pressure_test: None,
        };
        let dir = tempfile::tempdir().unwrap();
        write_state(&dir.path().join("run.bin"), &state).unwrap();
        let bytes = std::fs::read(dir.path().join("run.bin")).unwrap();
        assert_eq!(
            (FORMAT, bytes.len()),
            (8, 15875),
            "run.bin's layout changed: bump checkpoint::FORMAT and record its new length here"
        );
        let back = loop_state(dir.path()).unwrap();
        assert_eq!(
            (back.steps, back.output.immobile, back.output.next_view),
            (40, vec![3, 5], 2)
        );
        assert_eq!(back.case_file, state.case_file);
        assert_eq!(back.resumed_at_steps, [20]);
        assert_eq!(back.previous_end_fracture_volumes, [3.0]);
        assert_eq!(back.changed_on_resume, state.changed_on_resume);
        assert_eq!(
            bincode::serialize(&back.monitor).unwrap(),
            bincode::serialize(&monitor).unwrap()
        );
    }

    #[test]
    fn a_changed_cut_missing_or_added_file_is_named_as_corruption() {
        let dir = tempfile::tempdir().unwrap();
        let ck = dir.path();
        std::fs::create_dir_all(ck.join("fluid")).unwrap();
        std::fs::write(ck.join("run.bin"), [1u8, 2, 3, 4]).unwrap();
        std::fs::write(ck.join("fluid/native-fluid.bin"), vec![7u8; 64]).unwrap();
        std::fs::write(ck.join("manifest.json"), b"{}").unwrap();
        let listed = file_sums(ck).unwrap();
        assert_eq!(
            listed.iter().map(|f| f.path.as_str()).collect::<Vec<_>>(),
            ["fluid/native-fluid.bin", "run.bin"]
        );
        verify(ck, &listed).unwrap();
        let err = |listed: &[FileSum]| format!("{:#}", verify(ck, listed).unwrap_err());
        // 8 bytes overwritten, the size unchanged.
        let mut bytes = vec![7u8; 64];
        bytes[20..28].copy_from_slice(&[0xff; 8]);
        std::fs::write(ck.join("fluid/native-fluid.bin"), &bytes).unwrap();
        let e = err(&listed);
        assert!(
            e.contains("corrupt") && e.contains("fluid/native-fluid.bin's checksum"),
            "{e}"
        );
        // Cut.
        std::fs::write(ck.join("fluid/native-fluid.bin"), &bytes[..60]).unwrap();
        assert!(err(&listed).contains("holds 60 bytes, its manifest says 64"));
        // Missing, and added.
        std::fs::remove_file(ck.join("fluid/native-fluid.bin")).unwrap();
        assert!(err(&listed).contains("fluid/native-fluid.bin is missing"));
        std::fs::write(ck.join("fluid/native-fluid.bin"), vec![7u8; 64]).unwrap();
        std::fs::write(ck.join("stray.bin"), b"x").unwrap();
        assert!(err(&listed).contains("stray.bin is not in its manifest"));
    }
}
