//! `fracseal generate`'s job script and manifest for the process counts of the run (issue 16):
//! the manifest records `external.liggghts_processes` (and fracsealFoam's one process), the
//! job asks for a CPU per process where they outnumber `--cpus`, and the script makes
//! fracseal's MPI launcher srun under SLURM and leaves it mpirun without (run here by hand
//! with a stand-in fracseal that prints the launcher it was given). No scheduler, no
//! external program needed.

use std::path::Path;
use std::process::Command;

mod support;
use support::results::{case_path, fracseal, stderr};

const SRUN: &str = "srun --mpi=pmix --cpus-per-task=1 --input=0";

/// `fracseal generate` of the CI case into `dir` with `--cpus 2` and `args`; returns
/// job.slurm's text and the manifest.
fn generate(dir: &Path, args: &[&str]) -> (String, toml::Value) {
    let ci = case_path("wedge-ci.toml");
    let mut all = vec!["generate", ci.to_str().unwrap(), "--out"];
    all.push(dir.to_str().unwrap());
    all.extend_from_slice(&["--cpus", "2", "--time", "10:00"]);
    all.extend_from_slice(args);
    let o = fracseal(&all);
    assert!(o.status.success(), "{args:?}: {}", stderr(&o));
    let job = std::fs::read_to_string(dir.join("job.slurm")).unwrap();
    assert!(!job.contains("OMPI_ALLOW_RUN_AS_ROOT"), "{job}");
    let manifest =
        toml::from_str(&std::fs::read_to_string(dir.join("manifest.toml")).unwrap()).unwrap();
    (job, manifest)
}

fn int(manifest: &toml::Value, key: &str) -> Option<i64> {
    manifest["job"].get(key).and_then(|v| v.as_integer())
}

/// `bash job.slurm` in `dir` with a stand-in fracseal; `slurm` sets SLURM_JOB_ID (as under
/// the scheduler). Returns what the script printed.
fn run_by_hand(dir: &Path, slurm: bool) -> String {
    let stub = dir.join("fracseal-stub");
    std::fs::write(
        &stub,
        "#!/bin/sh\necho \"stub: $* FRACSEAL_MPIRUN=${FRACSEAL_MPIRUN-unset}\"\n",
    )
    .unwrap();
    let mut cmd = Command::new("bash");
    cmd.arg("job.slurm")
        .current_dir(dir)
        .env("FRACSEAL", &stub)
        .env_remove("FRACSEAL_MPIRUN")
        .env_remove("SLURM_SUBMIT_DIR")
        .env_remove("SLURM_RESTART_COUNT");
    {
        use std::os::unix::fs::PermissionsExt;
        std::fs::set_permissions(&stub, std::fs::Permissions::from_mode(0o755)).unwrap();
    }
    if slurm {
        cmd.env("SLURM_JOB_ID", "4242");
    } else {
        cmd.env_remove("SLURM_JOB_ID");
    }
    let o = cmd.output().unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    String::from_utf8_lossy(&o.stdout).into_owned()
}

#[test]
fn liggghts_on_two_ranks_is_counted_asked_for_and_launched_with_srun_under_slurm() {
    let tmp = tempfile::tempdir().unwrap();

    // The external pair (generate's default) with LIGGGHTS on 2 ranks: 3 processes.
    let dir = tmp.path().join("external-2");
    let (job, m) = generate(
        &dir,
        &[
            "--fluid",
            "openfoam",
            "--particles",
            "liggghts",
            "--set",
            "external.liggghts_processes=2",
        ],
    );
    assert_eq!(int(&m, "liggghts_processes"), Some(2), "{m}");
    assert_eq!(int(&m, "openfoam_processes"), Some(1), "{m}");
    assert_eq!(
        int(&m, "cpus_per_task"),
        Some(3),
        "one CPU per process: {m}"
    );
    assert_eq!(int(&m, "threads"), Some(1), "{m}");
    assert_eq!(m["job"]["mpi_launcher"].as_str(), Some(SRUN), "{m}");
    assert_eq!(
        m["job"]["liggghts_launch"].as_str(),
        Some(format!("{SRUN} -n 2 liggghts").as_str()),
        "{m}"
    );
    for line in [
        "#SBATCH --ntasks=1",
        "#SBATCH --cpus-per-task=3",
        "(3 CPUs, not the 2 of --cpus: one for each process the run starts.)",
        "LIGGGHTS runs on 2 MPI ranks (external.liggghts_processes in case.toml)",
        &format!("    export FRACSEAL_MPIRUN=\"{SRUN}\""),
    ] {
        assert!(job.contains(line), "job.slurm lacks {line:?}:\n{job}");
    }
    // Under SLURM the script makes the launcher srun; by hand it stays fracseal's mpirun.
    let under = run_by_hand(&dir, true);
    assert!(
        under.contains(&format!("LIGGGHTS on 2 ranks: {SRUN} -n 2 liggghts")),
        "{under}"
    );
    assert!(
        under.contains(&format!(
            "--fluid openfoam --particles liggghts --out results --quiet --threads 1 FRACSEAL_MPIRUN={SRUN}"
        )),
        "{under}"
    );
    let by_hand = run_by_hand(&dir, false);
    assert!(
        by_hand.contains("LIGGGHTS on 2 ranks: mpirun -n 2 liggghts"),
        "{by_hand}"
    );
    assert!(
        by_hand.contains("--threads 1 FRACSEAL_MPIRUN=unset"),
        "{by_hand}"
    );

    // The native fluid with LIGGGHTS on 2 ranks: 2 processes, within --cpus 2.
    let dir = tmp.path().join("native-liggghts-2");
    let (job, m) = generate(
        &dir,
        &[
            "--fluid",
            "native",
            "--particles",
            "liggghts",
            "--set",
            "external.liggghts_processes=2",
        ],
    );
    assert_eq!(int(&m, "liggghts_processes"), Some(2), "{m}");
    assert_eq!(int(&m, "openfoam_processes"), Some(0), "{m}");
    assert_eq!(int(&m, "cpus_per_task"), Some(2), "{m}");
    assert!(job.contains("#SBATCH --cpus-per-task=2"), "{job}");
    assert!(!job.contains("not the 2 of --cpus"), "{job}");
    assert!(job.contains("export FRACSEAL_MPIRUN="), "{job}");

    // One LIGGGHTS process: no MPI, no launcher; the counts are still recorded.
    let dir = tmp.path().join("external-1");
    let (job, m) = generate(&dir, &["--fluid", "openfoam", "--particles", "liggghts"]);
    assert_eq!(int(&m, "liggghts_processes"), Some(1), "{m}");
    assert_eq!(int(&m, "openfoam_processes"), Some(1), "{m}");
    assert_eq!(int(&m, "cpus_per_task"), Some(2), "{m}");
    assert!(m["job"].get("mpi_launcher").is_none(), "{m}");
    assert!(!job.contains("FRACSEAL_MPIRUN"), "{job}");
    let under = run_by_hand(&dir, true);
    assert!(under.contains("FRACSEAL_MPIRUN=unset"), "{under}");

    // The native pair: no external process, the threads are the CPUs.
    let dir = tmp.path().join("native");
    let (job, m) = generate(&dir, &["--fluid", "native", "--particles", "native"]);
    assert!(m["job"].get("liggghts_processes").is_none(), "{m}");
    assert_eq!(int(&m, "threads"), Some(2), "{m}");
    assert!(!job.contains("FRACSEAL_MPIRUN"), "{job}");
}

/// OpenFOAM decomposed (`external.openfoam_processes = 2`) with the native particles: the
/// manifest counts and launches its ranks, the job asks for a CPU each and exports the srun
/// launcher under SLURM, and, since a decomposed run writes no checkpoints, records that the
/// job cannot checkpoint (so it does not requeue at the time limit).
#[test]
fn openfoam_on_two_ranks_is_counted_launched_and_not_requeued() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("openfoam-2");
    let (job, m) = generate(
        &dir,
        &[
            "--fluid",
            "openfoam",
            "--particles",
            "native",
            "--set",
            "external.openfoam_processes=2",
        ],
    );
    assert_eq!(int(&m, "openfoam_processes"), Some(2), "{m}");
    assert_eq!(int(&m, "liggghts_processes"), Some(0), "{m}");
    assert_eq!(int(&m, "cpus_per_task"), Some(2), "{m}");
    assert_eq!(m["job"]["mpi_launcher"].as_str(), Some(SRUN), "{m}");
    assert_eq!(
        m["job"]["openfoam_launch"].as_str(),
        Some(format!("{SRUN} -n 2 fracsealFoam -parallel").as_str()),
        "{m}"
    );
    assert!(m["job"].get("liggghts_launch").is_none(), "{m}");
    assert_eq!(m["job"]["checkpoints"].as_bool(), Some(false), "{m}");
    assert!(
        job.contains("OpenFOAM runs decomposed on 2 MPI ranks"),
        "{job}"
    );
    let under = run_by_hand(&dir, true);
    assert!(
        under.contains(&format!(
            "OpenFOAM on 2 ranks: {SRUN} -n 2 fracsealFoam -parallel"
        )),
        "{under}"
    );
    let by_hand = run_by_hand(&dir, false);
    assert!(
        by_hand.contains("OpenFOAM on 2 ranks: mpirun -n 2 fracsealFoam -parallel"),
        "{by_hand}"
    );
}

/// The files a folder holds, recursively.
fn files_under(dir: &Path) -> Vec<std::path::PathBuf> {
    let mut out = Vec::new();
    for e in std::fs::read_dir(dir).unwrap().flatten() {
        let p = e.path();
        if p.is_dir() {
            out.extend(files_under(&p));
        } else {
            out.push(p);
        }
    }
    out
}

/// Issue 31: the job scripts are shellcheck clean (b78a3a1: `cd "${SLURM_SUBMIT_DIR:-.}"`
/// without `|| exit`, SC2164), and no generated file holds the path of the binary that wrote
/// it (b78a3a1's sweep.slurm did: the nodes need fracseal on PATH or FRACSEAL). Needs
/// scripts/setup-shellcheck.sh (scripts/test.sh runs it).
#[test]
fn job_scripts_are_shellcheck_clean_and_name_no_build_path() {
    let version = Command::new("shellcheck").arg("--version").output();
    assert!(
        version.is_ok_and(|o| o.status.success()),
        "shellcheck is not installed: run scripts/setup-shellcheck.sh"
    );
    let dir = tempfile::tempdir().unwrap();
    let mut scripts = Vec::new();
    for (name, args) in [
        ("native", vec![]),
        (
            "external",
            vec!["--fluid", "openfoam", "--particles", "liggghts"],
        ),
        (
            "mpi",
            vec![
                "--particles",
                "liggghts",
                "--set",
                "external.liggghts_processes=2",
            ],
        ),
    ] {
        let out = dir.path().join(name);
        generate(&out, &args);
        scripts.push(out.join("job.slurm"));
        scripts.push(out.join("openfoam/Allrun"));
    }
    let sweep = dir.path().join("sweep.toml");
    std::fs::write(
        &sweep,
        format!(
            "base = {:?}\nseeds = 2\n[vary]\n\"particles.friction\" = [0.2, 0.4]\n",
            case_path("wedge-ci.toml")
        ),
    )
    .unwrap();
    let array = dir.path().join("array");
    let o = fracseal(&[
        "sweep",
        sweep.to_str().unwrap(),
        "--out",
        array.to_str().unwrap(),
        "--emit",
        "slurm",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        !stderr(&o).contains("at a time"),
        "an emitted array runs nothing here: {}",
        stderr(&o)
    );
    // Emitted again over itself: every file in it is fracseal's (sweep.json among them).
    let again = fracseal(&[
        "sweep",
        sweep.to_str().unwrap(),
        "--out",
        array.to_str().unwrap(),
        "--emit",
        "slurm",
        "--overwrite",
    ]);
    assert!(again.status.success(), "{}", stderr(&again));
    scripts.push(array.join("sweep.slurm"));
    let o = Command::new("shellcheck").args(&scripts).output().unwrap();
    assert!(
        o.status.success(),
        "shellcheck:\n{}",
        String::from_utf8_lossy(&o.stdout)
    );
    let exe = env!("CARGO_BIN_EXE_fracseal");
    for f in files_under(dir.path()) {
        if let Ok(text) = std::fs::read_to_string(&f) {
            assert!(!text.contains(exe), "{} names {exe}", f.display());
        }
    }
}

/// Without `--time`, job.slurm asks for twice the estimate's high end on --cpus threads plus
/// 10 minutes (the saved cost model's estimate here; a made-up model, so the figure is known),
/// not a fixed 24 hours, and says how it came to it.
#[test]
fn the_default_time_limit_follows_the_estimate() {
    let dir = tempfile::tempdir().unwrap();
    let model = dir.path().join("cost.json");
    let m = fracseal::run::cost::CostModel {
        host: fracseal::run::results::host_name(),
        measured_utc: "2026-12-24T00:00:00Z".into(),
        state: "a test".into(),
        seconds_per_particle_step: vec![(1, 2e-6), (2, 1e-6)],
        seconds_per_cell_step: 0.0,
        sleeping: None,
    };
    std::fs::write(&model, serde_json::to_string(&m).unwrap()).unwrap();
    let ci = case_path("wedge-ci.toml");
    let out = dir.path().join("job");
    let o = Command::new(env!("CARGO_BIN_EXE_fracseal"))
        .args(["generate", ci.to_str().unwrap(), "--cpus", "2", "--out"])
        .arg(&out)
        .env("FRACSEAL_COST_MODEL", &model)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let case = fracseal::case::Case::load(&ci).unwrap();
    let high = m.estimate(&case, 2).unwrap().high_s;
    let want = fracseal::run::cost::job_time_limit(high, false, 300);
    assert_ne!(want, "24:00:00");
    let job = std::fs::read_to_string(out.join("job.slurm")).unwrap();
    assert!(
        job.contains(&format!("#SBATCH --time={want}\n")),
        "{want}: {job}"
    );
    let said = String::from_utf8_lossy(&o.stdout);
    assert!(said.contains("twice the estimate's high end"), "{said}");
}

/// The job of an external pair checks its programs on the node before it starts (`fracseal
/// check --fluid openfoam`, which names a missing solver); the native pair's needs none.
#[test]
fn an_external_jobs_checks_its_programs_first() {
    let dir = tempfile::tempdir().unwrap();
    let (job, _) = generate(&dir.path().join("foam"), &["--fluid", "openfoam"]);
    let check = job
        .find("check case.toml --fluid openfoam --particles native --no-estimate")
        .expect("no program check");
    assert!(
        check < job.find("set -- run").unwrap(),
        "checked after the run starts"
    );
    let (job, _) = generate(&dir.path().join("native"), &[]);
    assert!(!job.contains("check case.toml"), "{job}");
}
