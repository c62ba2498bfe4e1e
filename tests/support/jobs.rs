//! Runs of the `fracseal` binary as jobs, a few at a time, and what their summaries say: the
//! harness of the tests that set several whole runs against each other (the backend pairs,
//! the blends).

use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

pub struct Job {
    pub name: String,
    pub case: PathBuf,
    pub fluid: &'static str,
    pub particles: &'static str,
    pub out: PathBuf,
}

pub fn start(job: &Job) -> Child {
    Command::new(env!("CARGO_BIN_EXE_fracseal"))
        .arg("run")
        .arg(&job.case)
        .args(["--fluid", job.fluid, "--particles", job.particles])
        .args(["--threads", "1", "--quiet", "--out"])
        .arg(&job.out)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("fracseal starts")
}

/// Run the jobs, `parallel` at a time; panic with stderr on a failed run.
pub fn run_all(jobs: &[Job], parallel: usize) {
    let mut pending: Vec<&Job> = jobs.iter().rev().collect();
    let mut running: Vec<(&Job, Child, Instant)> = Vec::new();
    while !pending.is_empty() || !running.is_empty() {
        while running.len() < parallel {
            let Some(j) = pending.pop() else { break };
            running.push((j, start(j), Instant::now()));
        }
        let mut i = 0;
        while i < running.len() {
            if let Some(status) = running[i].1.try_wait().unwrap() {
                let (j, child, t) = running.remove(i);
                let out = child.wait_with_output().unwrap();
                println!(
                    "{}: {} in {:.1} s",
                    j.name,
                    if status.success() { "ok" } else { "FAILED" },
                    t.elapsed().as_secs_f64()
                );
                assert!(
                    status.success(),
                    "{} failed:\n{}",
                    j.name,
                    String::from_utf8_lossy(&out.stderr)
                );
            } else {
                i += 1;
            }
        }
        std::thread::sleep(Duration::from_millis(50));
    }
}

pub fn summary(out: &Path) -> Value {
    serde_json::from_slice(&std::fs::read(out.join("summary.json")).unwrap()).unwrap()
}

pub fn f(s: &Value, k: &str) -> f64 {
    s[k].as_f64().unwrap_or(f64::NAN)
}

pub fn mean_std(v: &[f64]) -> (f64, f64) {
    let n = v.len() as f64;
    let m = v.iter().sum::<f64>() / n;
    let var = v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1.0);
    (m, var.sqrt())
}
