//! The job script of `fracseal generate` on a real SLURM scheduler (issue 16): Debian's
//! slurm-wlm as a one-node cluster on this machine, set up by scripts/setup-slurm.sh.
//!
//! - The native pair's job.slurm for the CI case, submitted with `sbatch`, runs, and its
//!   results folder is complete and equal to a local run of the case (timeseries.csv byte for
//!   byte, summary.json apart from `fracseal::run::results::VOLATILE_KEYS`).
//! - The end of a time limit: the warning SLURM sends before it (`--signal=B:USR1@120` in the
//!   job, sent here at once with `scancel --signal=USR1 --batch`) stops the run with a
//!   checkpoint and a partial folder, the job requeues itself, and the requeued job resumes
//!   with `fracseal run --resume` to the same result as the local run.
//! - The external pair's job.slurm (openfoam+liggghts, generate's default) for the CI case cut
//!   to its first fracture volume (about 7 s): it runs to the local external run's result
//!   (the pair is deterministic: timeseries.csv byte for byte, the summary apart from the
//!   volatile keys); its script checkpoints and requeues on the warning too (every pair
//!   checkpoints), which is not exercised here.
//! - The sweep's job array: `fracseal sweep --emit slurm` of the tiny sweep of tests/sweep.rs
//!   (2 points x 2 seeds, 0.2 fracture volumes), submitted with `sbatch`: every task ends
//!   COMPLETED with exit 0:0, each run equals the local sweep's, and `fracseal sweep collect`
//!   writes the local sweep's tables (sweep.csv's metrics, no volatile column; points.csv;
//!   regime.csv).
//! - LIGGGHTS on 2 MPI ranks with the native fluid (`external.liggghts_processes = 2`, the
//!   first fracture volume): the job makes fracseal's launcher srun (`FRACSEAL_MPIRUN`, the
//!   manifest's counts), LIGGGHTS runs on a 2 by 1 by 1 grid, and the result equals a local
//!   run's under mpirun (the same comparison as the external pair's).
//!
//! The daemons belong to this test binary: it (re)starts them with scripts/setup-slurm.sh
//! (quick once installed: scripts/test.sh has installed and started them before `cargo test`)
//! and stops them by their pid files when it ends, passed or failed (the `Cluster` guard).
//! So the cases run one after another in one #[test], and no other test binary may use the
//! scheduler: a SLURM case of another feature joins the sequence here.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

mod support;
use support::liggghts::require_liggghts;
use support::openfoam::require_openfoam;
use support::results::{assert_results_files, bin, case_path, stderr};
use support::sweep::{
    assert_collect_equals_local, assert_same_runs, emit_slurm, run_sweep, sweep_file, TINY,
};

const SETUP: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/scripts/setup-slurm.sh");

/// The running scheduler; dropping it cancels the jobs submitted and stops the daemons.
struct Cluster {
    jobs: Vec<String>,
}

impl Cluster {
    fn start() -> Cluster {
        let found = Command::new("sh")
            .args(["-c", "command -v sbatch"])
            .output()
            .is_ok_and(|o| o.status.success());
        assert!(
            found,
            "sbatch not found: run scripts/setup-slurm.sh (as root; scripts/test.sh runs it) to install and start a one-node SLURM here"
        );
        // The guard exists before the daemons start, so a failed start stops what it began.
        let cluster = Cluster { jobs: Vec::new() };
        let o = Command::new(SETUP).output().unwrap();
        assert!(
            o.status.success(),
            "scripts/setup-slurm.sh failed:\n{}{}",
            String::from_utf8_lossy(&o.stdout),
            String::from_utf8_lossy(&o.stderr)
        );
        cluster
    }

    /// `sbatch job.slurm` in `dir`, with this build's fracseal (and the OpenFOAM solver the
    /// tests use); returns the job id.
    fn submit(&mut self, dir: &Path) -> String {
        self.submit_script(dir, "job.slurm")
    }

    /// `sbatch SCRIPT` in `dir`, as [`Cluster::submit`].
    fn submit_script(&mut self, dir: &Path, script: &str) -> String {
        let mut sbatch = Command::new("sbatch");
        sbatch
            .args(["--parsable", script])
            .current_dir(dir)
            .env("FRACSEAL", env!("CARGO_BIN_EXE_fracseal"))
            // The job script chooses the MPI launcher (srun under SLURM).
            .env_remove("FRACSEAL_MPIRUN");
        if let Ok(solver) = fracseal::fluid::openfoam::solver_path() {
            sbatch.env("FRACSEAL_OPENFOAM_SOLVER", solver);
        }
        let o = sbatch.output().unwrap();
        assert!(
            o.status.success(),
            "sbatch: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        let id = String::from_utf8_lossy(&o.stdout).trim().to_string();
        assert!(
            id.parse::<u64>().is_ok(),
            "sbatch --parsable printed {id:?}"
        );
        self.jobs.push(id.clone());
        id
    }
}

impl Drop for Cluster {
    fn drop(&mut self) {
        for id in &self.jobs {
            let _ = Command::new("scancel").arg(id).status();
        }
        match Command::new(SETUP).arg("stop").output() {
            Ok(o) if o.status.success() => {}
            Ok(o) => eprintln!(
                "scripts/setup-slurm.sh stop: {}",
                String::from_utf8_lossy(&o.stderr)
            ),
            Err(e) => eprintln!("scripts/setup-slurm.sh stop: {e}"),
        }
    }
}

/// A job (or one task of a job array) as `scontrol show job` tells it.
#[derive(Debug)]
struct Job {
    state: String,
    restarts: u32,
    exit_code: String,
    /// The array task's index ("2"; "1-3" for tasks still pending together), if any.
    array_task: Option<String>,
}

/// The states in which a job has ended.
const ENDED: [&str; 6] = [
    "COMPLETED",
    "FAILED",
    "CANCELLED",
    "TIMEOUT",
    "NODE_FAIL",
    "OUT_OF_MEMORY",
];

/// Every record `scontrol show job -o ID` prints: one for a job, one per array task (pending
/// tasks may share one) for a job array.
fn records(id: &str) -> Vec<Job> {
    let o = Command::new("scontrol")
        .args(["show", "job", "-o", id])
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "scontrol show job {id}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    let text = String::from_utf8_lossy(&o.stdout);
    text.lines()
        .filter(|l| !l.trim().is_empty())
        .map(|line| {
            let find = |name: &str| {
                line.split_whitespace()
                    .find_map(|w| w.strip_prefix(name)?.strip_prefix('='))
                    .map(String::from)
            };
            let field =
                |name: &str| find(name).unwrap_or_else(|| panic!("no {name} in scontrol's {line}"));
            Job {
                state: field("JobState"),
                restarts: field("Restarts").parse().unwrap(),
                exit_code: field("ExitCode"),
                array_task: find("ArrayTaskId"),
            }
        })
        .collect()
}

fn job(id: &str) -> Job {
    let mut all = records(id);
    assert_eq!(all.len(), 1, "job {id}: {all:?}");
    all.pop().unwrap()
}

fn wait_for<T>(what: &str, timeout_s: u64, mut done: impl FnMut() -> Option<T>) -> T {
    let t = Instant::now();
    loop {
        if let Some(v) = done() {
            return v;
        }
        assert!(
            t.elapsed() < Duration::from_secs(timeout_s),
            "timed out after {timeout_s} s waiting for {what}"
        );
        std::thread::sleep(Duration::from_millis(200));
    }
}

/// Wait until job `id` has ended; returns how.
fn wait_until_done(id: &str, dir: &Path, timeout_s: u64) -> Job {
    wait_for(
        &format!("job {id} to end ({})", output_of(dir)),
        timeout_s,
        || {
            let j = job(id);
            ENDED.contains(&j.state.as_str()).then_some(j)
        },
    )
}

/// Wait until every one of the `tasks` tasks of job array `id` has ended; returns them,
/// sorted by task index.
fn wait_until_array_done(id: &str, tasks: usize, logs: &Path, timeout_s: u64) -> Vec<Job> {
    let mut all = wait_for(
        &format!(
            "the {tasks} tasks of job array {id} to end ({})",
            output_of(logs)
        ),
        timeout_s,
        || {
            let all = records(id);
            (all.len() == tasks && all.iter().all(|j| ENDED.contains(&j.state.as_str())))
                .then_some(all)
        },
    );
    let index = |j: &Job| -> usize {
        j.array_task
            .as_deref()
            .and_then(|t| t.parse().ok())
            .unwrap_or_else(|| panic!("not one array task: {j:?}"))
    };
    all.sort_by_key(index);
    let got: Vec<usize> = all.iter().map(index).collect();
    assert_eq!(got, (0..tasks).collect::<Vec<_>>(), "job array {id}");
    all
}

/// The job's output file(s) in `dir`, for messages.
fn output_of(dir: &Path) -> String {
    let mut text = String::new();
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.extension().is_some_and(|x| x == "out") {
            text.push_str(&std::fs::read_to_string(&p).unwrap_or_default());
        }
    }
    text
}

fn summary(out: &Path) -> serde_json::Value {
    serde_json::from_slice(&std::fs::read(out.join("summary.json")).unwrap()).unwrap()
}

/// `fracseal generate` of `case` into `dir` for a 2-CPU node, with the pair `pair` (or
/// generate's default, the native pair, where None), and the `--set` overrides
/// `set`; returns job.slurm's text.
fn generate(case: &Path, dir: &Path, pair: Option<[&str; 2]>, set: &[&str]) -> String {
    let mut cmd = bin();
    cmd.arg("generate");
    if let Some([fluid, particles]) = pair {
        cmd.args(["--fluid", fluid, "--particles", particles]);
    }
    for s in set {
        cmd.args(["--set", s]);
    }
    let o = cmd
        .args(["--cpus", "2", "--mem", "1G", "--time", "10:00"])
        .arg(case)
        .arg("--out")
        .arg(dir)
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "fracseal generate: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    let job = std::fs::read_to_string(dir.join("job.slurm")).unwrap();
    for line in [
        "#SBATCH --cpus-per-task=2",
        "#SBATCH --mem=1G",
        "#SBATCH --time=10:00",
        "#SBATCH --signal=B:USR1@120",
        "#SBATCH --requeue",
    ] {
        assert!(job.contains(line), "job.slurm lacks {line}:\n{job}");
    }
    // OpenMPI's run-as-root settings belong to the tests, never to user-facing scripts.
    assert!(!job.contains("OMPI_ALLOW_RUN_AS_ROOT"), "{job}");
    let manifest: toml::Value =
        toml::from_str(&std::fs::read_to_string(dir.join("manifest.toml")).unwrap()).unwrap();
    let [fluid, particles] = pair.unwrap_or(["openfoam", "liggghts"]);
    let threads = if fluid == "native" && particles == "native" {
        2
    } else {
        1
    };
    assert_eq!(manifest["fluid_backend"].as_str(), Some(fluid));
    assert_eq!(manifest["particle_backend"].as_str(), Some(particles));
    assert_eq!(manifest["job"]["cpus_per_task"].as_integer(), Some(2));
    assert_eq!(manifest["job"]["threads"].as_integer(), Some(threads));
    assert_eq!(manifest["job"]["mem"].as_str(), Some("1G"));
    // Every backend pair writes checkpoints (LIGGGHTS's resume is inside the band).
    assert_eq!(manifest["job"]["checkpoints"].as_bool(), Some(true));
    // The manifest lists what the job reads, and the job reads no generated folder.
    let files = manifest["files"].as_array().unwrap();
    assert!(
        !files.iter().any(|f| f.as_str() == Some("openfoam/")),
        "the manifest lists a folder the job does not read: {files:?}"
    );
    job
}

/// A local run of `case` with the given pair on `threads` threads into `out` (LIGGGHTS on
/// several ranks under fracseal's default launcher, mpirun, with OpenMPI's run-as-root
/// settings where the test runs as root).
fn run_locally(case: &Path, out: &Path, pair: [&str; 2], threads: &str) {
    let mut cmd = bin();
    cmd.env_remove("FRACSEAL_MPIRUN");
    // SAFETY: geteuid has no preconditions.
    if unsafe { libc::geteuid() } == 0 {
        cmd.env("OMPI_ALLOW_RUN_AS_ROOT", "1")
            .env("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1");
    }
    let o = cmd
        .args(["run", "--quiet", "--threads", threads])
        .args(["--fluid", pair[0], "--particles", pair[1], "--out"])
        .arg(out)
        .arg(case)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

/// The job's results folder equals the local run's: a complete folder, timeseries.csv byte
/// for byte (the native pair is deterministic), the summary apart from the volatile keys.
fn assert_same_as_local(out: &Path, local: &Path, label: &str) {
    assert_results_files(out, label);
    assert!(
        std::fs::read(out.join("timeseries.csv")).unwrap()
            == std::fs::read(local.join("timeseries.csv")).unwrap(),
        "{label}: timeseries.csv differs from the local run's"
    );
    let (s, r) = (summary(out), summary(local));
    assert_eq!(s["status"], "complete", "{label}");
    let volatile = fracseal::run::results::VOLATILE_KEYS;
    let (s, r) = (s.as_object().unwrap(), r.as_object().unwrap());
    for key in s.keys().chain(r.keys()) {
        if !volatile.contains(&key.as_str()) {
            assert_eq!(s.get(key), r.get(key), "{label}: summary.json key {key}");
        }
    }
    let m: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("checkpoint/manifest.json")).unwrap())
            .unwrap();
    assert_eq!(m["final_step"], true, "{label}: the final checkpoint: {m}");
}

#[test]
fn slurm_job_runs_and_a_requeued_job_resumes() {
    let t0 = Instant::now();
    let mut cluster = Cluster::start();
    println!("scheduler ready in {:.1} s", t0.elapsed().as_secs_f64());
    let tmp = tempfile::tempdir().unwrap();

    // The local run the native jobs must reproduce.
    let ci = case_path("wedge-ci.toml");
    let local = tmp.path().join("local");
    run_locally(&ci, &local, ["native", "native"], "2");
    println!("local run: {:.1} s", t0.elapsed().as_secs_f64());

    // 1. The job runs to a complete result.
    let t = Instant::now();
    let dir = tmp.path().join("job");
    generate(&ci, &dir, Some(["native", "native"]), &[]);
    let id = cluster.submit(&dir);
    let j = wait_until_done(&id, &dir, 180);
    let log = output_of(&dir);
    assert_eq!(j.state, "COMPLETED", "job {id}: {j:?}\n{log}");
    assert_eq!(j.exit_code, "0:0", "{log}");
    assert_eq!(j.restarts, 0, "{log}");
    assert_same_as_local(&dir.join("results"), &local, "the job");
    println!("job {id}: complete in {:.1} s", t.elapsed().as_secs_f64());

    // 2. The time-limit warning: checkpoint, partial folder, requeue, resume.
    let t = Instant::now();
    let dir = tmp.path().join("requeue");
    generate(&ci, &dir, Some(["native", "native"]), &[]);
    let id = cluster.submit(&dir);
    let results = dir.join("results");
    // Past the start-up (a run stopped there has nothing to resume), well before the end.
    wait_for(
        &format!("rows from job {id} ({})", output_of(&dir)),
        120,
        || {
            std::fs::metadata(results.join("timeseries.csv"))
                .is_ok_and(|m| m.len() > 20_000)
                .then_some(())
        },
    );
    let ok = Command::new("scancel")
        .args(["--signal=USR1", "--batch", &id])
        .status()
        .unwrap();
    assert!(ok.success(), "scancel --signal=USR1 --batch {id}");
    // The requeued job waits (SLURM makes a requeued batch job eligible about two minutes
    // later); its first run's folder is what the warning left.
    wait_for(
        &format!("job {id} to requeue ({})", output_of(&dir)),
        60,
        || {
            let j = job(&id);
            (j.restarts == 1 && j.state == "PENDING").then_some(())
        },
    );
    let s = summary(&results);
    assert_eq!(s["status"], "partial", "{}", output_of(&dir));
    assert_eq!(s["reason"], "interrupted (SIGTERM)");
    assert!(
        results.join("checkpoint/manifest.json").is_file(),
        "no checkpoint after the warning"
    );
    let stopped_at = s["coupling_steps"].as_u64().unwrap();
    let log = output_of(&dir);
    assert!(log.contains("time-limit warning (SIGUSR1)"), "{log}");
    assert!(log.contains(&format!("requeueing job {id}")), "{log}");
    // Started again within a second of its requeue, slurmd refuses the job ("Job credential
    // revoked": it compares whole seconds), which is why SLURM waits: let the node finish the
    // first run, then a little more.
    wait_for("the node to be idle after the requeue", 60, || {
        let o = Command::new("sinfo")
            .args(["-h", "-o", "%T"])
            .output()
            .unwrap();
        (String::from_utf8_lossy(&o.stdout).trim() == "idle").then_some(())
    });
    std::thread::sleep(Duration::from_secs(2));
    let ok = Command::new("scontrol")
        .args(["update", &format!("JobId={id}"), "StartTime=now"])
        .status()
        .unwrap();
    assert!(ok.success(), "scontrol update JobId={id} StartTime=now");
    let j = wait_until_done(&id, &dir, 180);
    let log = output_of(&dir);
    assert_eq!(j.state, "COMPLETED", "job {id}: {j:?}\n{log}");
    assert_eq!(j.exit_code, "0:0", "{log}");
    assert!(
        log.contains("resuming results/ from its checkpoint (restart 1)"),
        "{log}"
    );
    let s = summary(&results);
    assert_eq!(
        s["resumed_at_steps"],
        serde_json::json!([stopped_at]),
        "resumed once, from the warning's checkpoint"
    );
    assert_same_as_local(&results, &local, "the requeued job");
    println!(
        "job {id}: warned at coupling step {stopped_at}, requeued, resumed, complete in {:.1} s",
        t.elapsed().as_secs_f64()
    );

    // 3. The sweep's job array: `fracseal sweep --emit slurm`, every task through sbatch,
    // then `fracseal sweep collect`, against the local sweep.
    let t = Instant::now();
    let sweep_dir = tmp.path().join("sweep");
    std::fs::create_dir(&sweep_dir).unwrap();
    let file = sweep_file(&sweep_dir, TINY);
    let (local_sweep, array) = (sweep_dir.join("local"), sweep_dir.join("array"));
    let o = run_sweep(&file, &local_sweep);
    assert!(o.status.success(), "{}", stderr(&o));
    let local_s = t.elapsed().as_secs_f64();
    let t = Instant::now();
    let (names, script) = emit_slurm(&file, &array, &["--time", "10:00"]);
    assert_eq!(names.len(), 4, "2 points x 2 seeds");
    assert!(script.contains("#SBATCH --cpus-per-task=1"), "{script}");
    let id = cluster.submit_script(&array, "sweep.slurm");
    let logs = array.join("logs");
    let tasks = wait_until_array_done(&id, names.len(), &logs, 180);
    for (i, j) in tasks.iter().enumerate() {
        assert_eq!(
            j.state,
            "COMPLETED",
            "task {i} of {id}: {j:?}\n{}",
            output_of(&logs)
        );
        assert_eq!(j.exit_code, "0:0", "task {i} of {id}: {}", output_of(&logs));
    }
    assert_same_runs(&local_sweep, &array, &names);
    let (head, rows) = assert_collect_equals_local(&local_sweep, &array);
    println!(
        "sweep array job {id}: {} tasks COMPLETED (exit 0:0) in {:.1} s (the local sweep: {local_s:.1} s); sweep collect's {rows} runs x {} columns, points.csv and regime.csv equal the local sweep's",
        tasks.len(),
        t.elapsed().as_secs_f64(),
        head.len()
    );

    // 4. The external pair, on the CI case's first fracture volume.
    require_openfoam();
    require_liggghts();
    let t = Instant::now();
    let short = first_fracture_volume(tmp.path());
    let local = tmp.path().join("local-external");
    run_locally(&short, &local, ["openfoam", "liggghts"], "1");
    let dir = tmp.path().join("external");
    let script = generate(&short, &dir, Some(["openfoam", "liggghts"]), &[]);
    for line in [
        "THREADS=1",
        "--fluid openfoam --particles liggghts --out results",
        "this job does not read them",
    ] {
        assert!(script.contains(line), "job.slurm lacks {line}:\n{script}");
    }
    let id = cluster.submit(&dir);
    let j = wait_until_done(&id, &dir, 180);
    let log = output_of(&dir);
    assert_eq!(j.state, "COMPLETED", "job {id}: {j:?}\n{log}");
    assert_eq!(j.exit_code, "0:0", "{log}");
    let results = dir.join("results");
    assert!(results.join("openfoam/log.fracsealFoam").is_file(), "{log}");
    assert!(results.join("liggghts/log.liggghts").is_file(), "{log}");
    assert_same_as_local(&results, &local, "the external job");
    println!(
        "job {id} (openfoam+liggghts, 1 fracture volume) and its local run: {:.1} s",
        t.elapsed().as_secs_f64()
    );

    // 5. LIGGGHTS on 2 MPI ranks with the native fluid: the job makes fracseal's launcher
    // srun, against a local run under mpirun.
    let t = Instant::now();
    let mpi_case = tmp.path().join("wedge-ci-1fv-mpi.toml");
    let text = std::fs::read_to_string(&short).unwrap();
    std::fs::write(
        &mpi_case,
        format!("{text}\n[external]\nliggghts_processes = 2\n"),
    )
    .unwrap();
    let local = tmp.path().join("local-mpi");
    run_locally(&mpi_case, &local, ["native", "liggghts"], "1");
    let local_s = t.elapsed().as_secs_f64();
    let t = Instant::now();
    let dir = tmp.path().join("mpi");
    let script = generate(&mpi_case, &dir, Some(["native", "liggghts"]), &[]);
    let srun = "srun --mpi=pmix --cpus-per-task=1 --input=0";
    assert!(
        script.contains(&format!("export FRACSEAL_MPIRUN=\"{srun}\"")),
        "{script}"
    );
    let manifest: toml::Value =
        toml::from_str(&std::fs::read_to_string(dir.join("manifest.toml")).unwrap()).unwrap();
    assert_eq!(manifest["job"]["liggghts_processes"].as_integer(), Some(2));
    assert_eq!(manifest["job"]["openfoam_processes"].as_integer(), Some(0));
    let id = cluster.submit(&dir);
    let j = wait_until_done(&id, &dir, 180);
    let log = output_of(&dir);
    assert_eq!(j.state, "COMPLETED", "job {id}: {j:?}\n{log}");
    assert_eq!(j.exit_code, "0:0", "{log}");
    assert!(
        log.contains(&format!("LIGGGHTS on 2 ranks: {srun} -n 2 liggghts")),
        "{log}"
    );
    let results = dir.join("results");
    for (out, label) in [
        (&results, "the job (srun)"),
        (&local, "the local run (mpirun)"),
    ] {
        let lig = std::fs::read_to_string(out.join("liggghts/log.liggghts")).unwrap();
        assert!(
            lig.contains("2 by 1 by 1 MPI processor grid"),
            "{label}: LIGGGHTS did not run on 2 ranks"
        );
    }
    assert_same_as_local(&results, &local, "the LIGGGHTS x 2 job");
    println!(
        "job {id} (native+liggghts x 2 under srun, 1 fracture volume): equal to the local mpirun run; {:.1} s (the local run: {local_s:.1} s)",
        t.elapsed().as_secs_f64()
    );
    println!("all: {:.1} s", t0.elapsed().as_secs_f64());
}

/// The CI case ended at its first fracture volume, written into `dir`.
fn first_fracture_volume(dir: &Path) -> PathBuf {
    let text = std::fs::read_to_string(case_path("wedge-ci.toml")).unwrap();
    let short = text.replacen("fracture_volumes = 6.0", "fracture_volumes = 1.0", 1);
    assert_ne!(
        short, text,
        "cases/wedge-ci.toml has no fracture_volumes = 6.0"
    );
    let path = dir.join("wedge-ci-1fv.toml");
    std::fs::write(&path, short).unwrap();
    path
}
