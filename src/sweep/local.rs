//! Running a sweep's points on this machine: one `fracseal run` child process and one results
//! folder per run, N at a time.
//!
//! - **The folder.** `--out DIR` gets fracseal's marker and a sweep marker
//!   ([`SWEEP_MARKER`]). A folder holding the sweep marker is resumed; any other non-empty
//!   folder is refused, and `--overwrite` removes it only under [`claim_folder`]'s rules. A
//!   folder lock ([`crate::io::lock`]) keeps a second writer out of it.
//! - **Each run** gets `DIR/cases/<run>.toml` (its resolved case) and is started as
//!   `fracseal run DIR/cases/<run>.toml --out DIR/runs/<run> --threads T --quiet`, its stderr
//!   in `DIR/logs/<run>.log`. Children get their own process group, so a terminal's Ctrl-C
//!   reaches them once, through the sweep.
//! - **Resume.** A run whose summary.json says complete with the planned case hash is
//!   skipped; one of the same case that is not complete continues with `fracseal run --resume
//!   DIR/runs/<run>` where its folder holds a `checkpoint/` folder, and starts again
//!   (`--overwrite`) otherwise. A run of the planned case but for a smaller
//!   `time.fracture_volumes`, with a checkpoint (a complete run keeps its final one), is run on
//!   to the planned end (`fracseal run --resume DIR --fracture-volumes V`). A complete run of
//!   another case (the sweep file changed) or on other backends is an error before anything
//!   runs: choose another --out or pass --overwrite. A run that cannot be started counts as failed; the others go on.
//! - **Signals.** SIGINT, SIGTERM or SIGHUP to the sweep (its [`StopToken`]) is forwarded to
//!   every running child, which ends "partial" with its rows on disk; no new run starts, the
//!   tables, figures and report are written from what is there, and the sweep says what is
//!   left.

use super::collect::{self, Collected};
use super::manifest::{Manifest, ManifestRun, MANIFEST};
use super::Sweep;
use crate::io::write_atomic;
use crate::run::results::claim_folder;
use crate::run::{FluidBackend, ParticleBackend, StopToken};
use anyhow::{bail, ensure, Context, Result};
use indicatif::{MultiProgress, ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// The file that says a folder is a sweep folder.
pub const SWEEP_MARKER: &str = ".fracseal-sweep";

/// How to run a sweep locally.
#[derive(Debug, Clone)]
pub struct LocalOptions {
    /// Runs at a time.
    pub jobs: usize,
    /// Threads per run.
    pub threads: usize,
    pub fluid: FluidBackend,
    pub particles: ParticleBackend,
    /// Start the sweep folder again (under `claim_folder`'s rules).
    pub overwrite: bool,
    /// No progress bars or lines.
    pub quiet: bool,
    /// The fracseal binary the runs use.
    pub exe: PathBuf,
}

/// What happened to each run of a sweep call.
#[derive(Debug, Clone, Default)]
pub struct SweepOutcome {
    /// Complete before this call: skipped.
    pub skipped: usize,
    /// Completed by this call.
    pub completed: usize,
    /// Ended partial or failed in this call.
    pub failed: Vec<String>,
    /// Not started (the sweep was stopped).
    pub not_started: usize,
    /// The stop's reason, where the sweep was stopped.
    pub stopped: Option<String>,
    /// The tables' rows.
    pub collected: Option<Collected>,
}

/// What to do with one run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Action {
    Skip,
    Fresh,
    Resume,
    Restart,
    /// The run's case is the planned one but for a smaller end volume: run it on to the
    /// planned end (`run --resume DIR --fracture-volumes V`).
    Extend,
}

/// Whether the run in `folder` is the planned case `planned` but for a smaller
/// `time.fracture_volumes`: the planned case with the folder's end hashes as the folder's.
fn runs_on_to(folder: &Path, planned: &crate::case::Case) -> bool {
    let Ok(theirs) = crate::case::Case::load(&folder.join("case.toml")) else {
        return false;
    };
    let end = theirs.time.fracture_volumes;
    let mut shorter = planned.clone();
    shorter.time.fracture_volumes = end;
    end < planned.time.fracture_volumes
        && crate::run::case_hash(&shorter) == crate::run::case_hash(&theirs)
}

/// The manifest's entry of the run `name` (the manifest is made from the sweep: it holds
/// every run).
fn planned<'a>(manifest: &'a Manifest, name: &str) -> &'a ManifestRun {
    manifest
        .points
        .iter()
        .flat_map(|p| &p.runs)
        .find(|r| r.name == name)
        .expect("the manifest holds every run")
}

/// What to do with `run`. `verify`: read its checkpoint (every file's checksum) to choose
/// between resuming and starting again; without, a checkpoint folder counts as resumable (the
/// check before anything runs only looks for refusals, and reading every run's checkpoint
/// twice would double the I/O of a large sweep's start).
fn action(
    dir: &Path,
    run: &ManifestRun,
    case: &crate::case::Case,
    opts: &LocalOptions,
    verify: bool,
) -> Result<Action> {
    let folder = dir.join("runs").join(&run.name);
    let empty = folder
        .read_dir()
        .map(|mut d| d.next().is_none())
        .unwrap_or(true);
    if empty {
        return Ok(Action::Fresh);
    }
    let row = collect::read_run(dir, run, 0);
    let backends = |key: &str, want: &str| {
        row.summary
            .get(key)
            .and_then(|v| v.as_str())
            .is_none_or(|got| got == want)
    };
    let same_backends = backends("fluid_backend", opts.fluid.name())
        && backends("particle_backend", opts.particles.name());
    Ok(match row.status.as_str() {
        "complete" if !same_backends => bail!(
            "{} holds a complete run on other backends than --fluid {} --particles {}; choose another --out, or pass --overwrite to run the whole sweep again",
            folder.display(),
            opts.fluid.name(),
            opts.particles.name()
        ),
        "complete" => Action::Skip,
        "other case"
            if same_backends
                && folder.join("checkpoint").is_dir()
                && runs_on_to(&folder, case) =>
        {
            Action::Extend
        }
        "other case" if row.summary.get("status").and_then(|s| s.as_str()) == Some("complete") => {
            bail!(
                "{} holds a complete run of another case than the sweep plans (its case_hash differs: the sweep or its base changed); choose another --out, or pass --overwrite to run the whole sweep again",
                folder.display()
            )
        }
        "other case" => Action::Restart,
        // A checkpoint that does not read (corrupt, another format) cannot be resumed, however
        // often it is tried: the run starts again.
        _ if same_backends
            && if verify {
                crate::run::checkpoint::find(&folder)
                    .and_then(|c| crate::run::checkpoint::manifest(&c))
                    .is_ok()
            } else {
                folder.join("checkpoint").is_dir()
            } =>
        {
            Action::Resume
        }
        _ => Action::Restart,
    })
}

/// The sweep (or other writer) alive in `dir`, by its folder lock.
pub fn running_sweep(dir: &Path) -> Option<crate::io::lock::Holder> {
    crate::io::lock::live_holder(dir)
}

/// Make `dir` the sweep's folder (module docs) and take its lock (held until the returned
/// lock drops).
pub(crate) fn prepare(
    dir: &Path,
    sweep: &Sweep,
    overwrite: bool,
) -> Result<crate::io::lock::FolderLock> {
    let nonempty = dir
        .read_dir()
        .map(|mut d| d.next().is_some())
        .unwrap_or(false);
    if nonempty && !overwrite {
        ensure!(
            dir.join(SWEEP_MARKER).is_file(),
            "{} exists and is not a sweep folder (no {SWEEP_MARKER} in it); choose another --out, or pass --overwrite to replace it (only a folder fracseal made)",
            dir.display()
        );
    }
    let lock = if overwrite || !nonempty {
        claim_folder(dir, overwrite, Some(&sweep.file))?
    } else {
        crate::io::lock::FolderLock::acquire(dir)?
    };
    write_atomic(
        &dir.join(SWEEP_MARKER),
        b"This folder holds a fracseal sweep; `fracseal sweep` resumes it.\n",
    )?;
    for sub in ["runs", "cases", "logs"] {
        std::fs::create_dir_all(dir.join(sub))
            .with_context(|| format!("creating {}", dir.join(sub).display()))?;
    }
    Ok(lock)
}

/// The last injected volume a running run's timeseries.csv holds, in fracture volumes.
fn progress_of(folder: &Path) -> Option<f64> {
    use std::io::{Read, Seek, SeekFrom};
    let mut f = std::fs::File::open(folder.join("timeseries.csv")).ok()?;
    let len = f.metadata().ok()?.len();
    f.seek(SeekFrom::Start(len.saturating_sub(4096))).ok()?;
    let mut tail = String::new();
    f.read_to_string(&mut tail).ok()?;
    // The last whole line; column 2 is injected_fracture_volumes.
    let line = tail.strip_suffix('\n')?.rsplit('\n').next()?;
    line.split(',').nth(1)?.parse().ok()
}

struct Active {
    child: Child,
    name: String,
    bar: ProgressBar,
    started: Instant,
    end: f64,
}

/// Run `sweep` into `dir` (module docs). Runs that are complete are skipped; the tables are
/// written at the end, also after a stop.
pub fn run_local(
    sweep: &Sweep,
    dir: &Path,
    opts: &LocalOptions,
    stop: &StopToken,
) -> Result<SweepOutcome> {
    let cpus = std::thread::available_parallelism().map_or(1, |n| n.get());
    ensure!(
        opts.jobs >= 1 && opts.threads >= 1,
        "--jobs and --threads must be at least 1"
    );
    ensure!(
        opts.jobs * opts.threads <= cpus,
        "--jobs {} x --threads {} = {} exceeds the {cpus} CPUs available; lower one of them (e.g. --jobs {})",
        opts.jobs,
        opts.threads,
        opts.jobs * opts.threads,
        (cpus / opts.threads).max(1)
    );
    let manifest = Manifest::of(sweep);
    // Refuse before touching anything: a folder of another sweep's complete runs.
    if dir.join(SWEEP_MARKER).is_file() && !opts.overwrite {
        for (_, run) in sweep.runs() {
            action(dir, planned(&manifest, &run.name), &run.case, opts, false)?;
        }
    }
    let _lock = prepare(dir, sweep, opts.overwrite)?;
    run_in(sweep, dir, &manifest, opts, stop)
}

fn run_in(
    sweep: &Sweep,
    dir: &Path,
    manifest: &Manifest,
    opts: &LocalOptions,
    stop: &StopToken,
) -> Result<SweepOutcome> {
    write_atomic(&dir.join("sweep.toml"), sweep.text.as_bytes())?;
    write_atomic(
        &dir.join(MANIFEST),
        serde_json::to_string_pretty(manifest)?.as_bytes(),
    )?;
    let started = Instant::now();
    let mut queue = Vec::new();
    let mut outcome = SweepOutcome::default();
    for (_, run) in sweep.runs() {
        let planned = planned(manifest, &run.name);
        write_atomic(
            &dir.join("cases").join(format!("{}.toml", run.name)),
            run.case.to_toml().as_bytes(),
        )?;
        match action(dir, planned, &run.case, opts, true)? {
            Action::Skip => outcome.skipped += 1,
            a => queue.push((a, run.name.clone(), run.case.time.fracture_volumes)),
        }
    }
    let total = queue.len() + outcome.skipped;
    let mp = if opts.quiet {
        MultiProgress::with_draw_target(ProgressDrawTarget::hidden())
    } else {
        MultiProgress::new()
    };
    let say = |line: String| {
        if opts.quiet {
        } else if mp.is_hidden() {
            eprintln!("{line}");
        } else {
            let _ = mp.println(line);
        }
    };
    let overall = mp.add(ProgressBar::new(total as u64));
    overall.set_style(
        ProgressStyle::with_template("sweep [{bar:30}] {pos}/{len} runs {msg} ({elapsed})")
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> "),
    );
    overall.set_position(outcome.skipped as u64);
    if outcome.skipped > 0 {
        say(format!(
            "{} of {total} runs are complete already: skipped",
            outcome.skipped
        ));
    }
    let style = ProgressStyle::with_template("  {prefix:32} [{bar:24}] {msg}")
        .unwrap_or_else(|_| ProgressStyle::default_bar())
        .progress_chars("=> ");
    let mut active: Vec<Active> = Vec::new();
    let mut queue = queue.into_iter();
    // Signals passed on so far: every one the sweep receives goes on to every running run
    // (a run takes quick repeats as one request), and the sweep waits for them to end.
    let mut forwarded = 0;
    let mut done = outcome.skipped;
    loop {
        let received = stop.signals_received().max(usize::from(stop.is_stopped()));
        if received > forwarded {
            let sig = stop.signal().unwrap_or(libc::SIGTERM);
            for _ in forwarded..received {
                for a in &active {
                    // SAFETY: signalling our own child by its pid.
                    unsafe { libc::kill(a.child.id() as i32, sig) };
                }
            }
            if forwarded == 0 {
                say(format!(
                    "sweep: {}; stopping {} running runs",
                    stop.reason(),
                    active.len()
                ));
            }
            forwarded = received;
        }
        while active.len() < opts.jobs && !stop.is_stopped() {
            let Some((act, name, end)) = queue.next() else {
                break;
            };
            // A run still alive in its folder (left by an earlier sweep that was killed, or
            // started by hand) is never started a second time.
            if let Some(h) = crate::io::lock::live_holder(&dir.join("runs").join(&name)) {
                done += 1;
                overall.set_position(done as u64);
                say(format!(
                    "[{done}/{total}] {name}: not started: still running as {}",
                    h.describe()
                ));
                outcome.failed.push(name);
                continue;
            }
            let child = match spawn(dir, &name, act, end, opts) {
                Ok(c) => c,
                Err(e) => {
                    done += 1;
                    overall.set_position(done as u64);
                    say(format!("[{done}/{total}] {name}: could not start: {e:#}"));
                    outcome.failed.push(name);
                    continue;
                }
            };
            let bar = mp.insert_before(&overall, ProgressBar::new(1000));
            bar.set_style(style.clone());
            bar.set_prefix(name.clone());
            bar.set_message(match act {
                Action::Resume => "resuming",
                Action::Restart => "starting again",
                Action::Extend => "running on",
                _ => "starting",
            });
            active.push(Active {
                child,
                name,
                bar,
                started: Instant::now(),
                end,
            });
        }
        if active.is_empty() {
            break;
        }
        let mut i = 0;
        while i < active.len() {
            let a = &mut active[i];
            let folder = dir.join("runs").join(&a.name);
            if let Some(v) = progress_of(&folder) {
                a.bar
                    .set_position(((v / a.end).clamp(0.0, 1.0) * 1000.0) as u64);
                a.bar.set_message(format!("{v:.2}/{} V_frac", a.end));
            }
            match a.child.try_wait().context("waiting for a run")? {
                None => i += 1,
                Some(status) => {
                    let a = active.swap_remove(i);
                    a.bar.finish_and_clear();
                    done += 1;
                    overall.set_position(done as u64);
                    let row = collect::read_run(
                        dir,
                        &ManifestRun {
                            name: a.name.clone(),
                            seed: 0,
                            case_hash: String::new(),
                        },
                        0,
                    );
                    let secs = a.started.elapsed().as_secs_f64();
                    let line = if row.summary.get("status").and_then(|s| s.as_str())
                        == Some("complete")
                        && status.success()
                    {
                        outcome.completed += 1;
                        let sealed = row.summary.get("sealed").and_then(|s| s.as_bool());
                        format!(
                            "[{done}/{total}] {}: complete in {secs:.0} s ({})",
                            a.name,
                            if sealed == Some(true) {
                                "sealed"
                            } else {
                                "not sealed"
                            }
                        )
                    } else {
                        outcome.failed.push(a.name.clone());
                        // The run's own last error where it wrote one (a refused
                        // resume leaves the summary's older reason in place).
                        let why = last_error(&dir.join("logs").join(format!("{}.log", a.name)))
                            .filter(|_| !status.success())
                            .or_else(|| row.reason.clone())
                            .unwrap_or_else(|| format!("{status}; see logs/{}.log", a.name));
                        format!(
                            "[{done}/{total}] {}: partial after {secs:.0} s: {why}",
                            a.name
                        )
                    };
                    say(line);
                }
            }
        }
        std::thread::sleep(Duration::from_millis(200));
    }
    outcome.not_started = queue.len();
    overall.finish_and_clear();
    if stop.is_stopped() {
        outcome.stopped = Some(stop.reason());
    }
    outcome.collected =
        Some(super::report::write_outputs(dir, Some(started.elapsed().as_secs_f64()))?.0);
    Ok(outcome)
}

/// The last `error: ...` line of a run's log (its stderr), if any in its last 16 kB.
fn last_error(log: &Path) -> Option<String> {
    use std::io::{Read, Seek, SeekFrom};
    let mut f = std::fs::File::open(log).ok()?;
    let len = f.metadata().ok()?.len();
    f.seek(SeekFrom::Start(len.saturating_sub(16 * 1024)))
        .ok()?;
    let mut tail = String::new();
    f.read_to_string(&mut tail).ok()?;
    tail.lines()
        .rev()
        .find_map(|l| l.strip_prefix("error: "))
        .map(str::to_string)
}

/// Start the run `name` (`end`: its planned end volume).
fn spawn(dir: &Path, name: &str, act: Action, end: f64, opts: &LocalOptions) -> Result<Child> {
    use std::os::unix::process::CommandExt as _;
    let folder = dir.join("runs").join(name);
    let mut cmd = Command::new(&opts.exe);
    cmd.arg("run");
    if act == Action::Resume {
        cmd.arg("--resume").arg(&folder);
    } else if act == Action::Extend {
        cmd.arg("--resume")
            .arg(&folder)
            .arg("--fracture-volumes")
            .arg(end.to_string());
    } else {
        cmd.arg(dir.join("cases").join(format!("{name}.toml")))
            .arg("--out")
            .arg(&folder)
            .arg("--fluid")
            .arg(opts.fluid.name())
            .arg("--particles")
            .arg(opts.particles.name());
        if act == Action::Restart {
            cmd.arg("--overwrite");
        }
    }
    cmd.arg("--threads")
        .arg(opts.threads.to_string())
        .arg("--quiet");
    let log = std::fs::OpenOptions::new()
        .create(true)
        .append(true)
        .open(dir.join("logs").join(format!("{name}.log")))
        .context("opening the run's log")?;
    let sweep_pid = std::process::id() as libc::pid_t;
    cmd.stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(log)
        // Its own process group: a terminal's Ctrl-C reaches it through the sweep only.
        .process_group(0);
    // The run dies with the sweep: SIGTERM (a checkpoint, then partial) when the sweep ends
    // without stopping it, even by SIGKILL. The parent-death signal fires when the thread
    // that spawned the child exits: runs are spawned from the sweep's main thread, which
    // lives as long as the process. A sweep that died before the prctl leaves the child
    // orphaned already: it ends at once.
    // SAFETY: prctl, getppid and _exit are async-signal-safe, as pre_exec requires.
    unsafe {
        cmd.pre_exec(move || {
            if libc::prctl(libc::PR_SET_PDEATHSIG, libc::SIGTERM) != 0 {
                return Err(std::io::Error::last_os_error());
            }
            if libc::getppid() != sweep_pid {
                libc::_exit(143);
            }
            Ok(())
        });
    }
    cmd.spawn()
        .with_context(|| format!("starting {} for {name}", opts.exe.display()))
}
