//! `fracseal generate CASE --out DIR`: the external programs' cases of a fracseal case, and
//! what a cluster needs to run them.
//!
//! - DIR/openfoam/ is a complete OpenFOAM v1912 case for fracsealFoam (and, for a check, for
//!   Debian's stock simpleFoam): `DIR/openfoam/Allrun` meshes it, checks the mesh and runs
//!   simpleFoam's single-phase flow in DIR/openfoam/single-phase/ (fracsealFoam itself is
//!   stepped by fracseal's coupler and does not run alone).
//! - DIR/liggghts/ holds the LIGGGHTS 3.8.0 inputs (in.setup, in.coupling, STL meshes) and a
//!   DEM-only in.standalone with LIGGGHTS's own insertion: `cd DIR/liggghts && liggghts -in
//!   in.standalone`.
//! - DIR/case.toml is the resolved case; DIR/job.slurm (templates/cluster/job.slurm.j2) runs
//!   `fracseal run case.toml --fluid F --particles P --out results` as one SLURM task with
//!   `--cpus`, `--mem` and `--time`, checkpoints on the time-limit warning and requeues
//!   itself, and resumes on a requeued start (the template's header says how). The run makes
//!   its own OpenFOAM and LIGGGHTS inputs from case.toml: the job does not read DIR/openfoam/
//!   or DIR/liggghts/, and says so. DIR/manifest.toml (templates/cluster/manifest.toml.j2)
//!   records fracseal's version, the OpenFOAM and LIGGGHTS versions found here (as the
//!   programs report them; "not installed" where they are missing: generating needs neither),
//!   the case hash, which the run's summary.json repeats, and what the job asks SLURM for.
//! - Process counts and launch lines. The manifest records the processes the run starts:
//!   `liggghts_processes` (`external.liggghts_processes`; 0 with the native particles) and
//!   `openfoam_processes` (`external.openfoam_processes`; 0 with the native fluid; above 1
//!   the run decomposes its OpenFOAM case, writes no checkpoints, and so the job does not
//!   requeue). The job asks for `--cpus`, raised to one CPU
//!   per process where they outnumber it (one task on one node: rank 0 of LIGGGHTS must run
//!   beside the coupler, which talks to it through named pipes). fracseal itself starts
//!   LIGGGHTS's ranks (`FRACSEAL_MPIRUN`, else `mpirun`, with `-n N` appended:
//!   `fracseal::external::mpi_argv`), so the launch line is chosen by that variable, not
//!   written out as a command: under SLURM the job exports `FRACSEAL_MPIRUN` as
//!   [`SRUN_LAUNCHER`] (one task of one CPU per rank, a job step inside the job's
//!   allocation, LIGGGHTS's commands on rank 0's stdin only); run without SLURM (`bash
//!   job.slurm`, a local `fracseal run`) it stays mpirun. The job script and the manifest
//!   print the resulting line. No user-facing script sets OpenMPI's run-as-root settings.

use anyhow::{bail, ensure, Context, Result};
use fracseal::case::{Case, Override};
use fracseal::fluid::openfoam::case::write_case;
use fracseal::io::write_atomic;
use fracseal::run::{FluidBackend, ParticleBackend};
use minijinja::{context, Environment};
use std::path::Path;

const JOB_TEMPLATE: &str = include_str!("../../templates/cluster/job.slurm.j2");
const MANIFEST_TEMPLATE: &str = include_str!("../../templates/cluster/manifest.toml.j2");
const ALLRUN_TEMPLATE: &str = include_str!("../../templates/openfoam/Allrun.j2");

/// SLURM's warning before the time limit (`--signal=B:USR1@WARNING_S`): time for fracseal to
/// write its checkpoint and for the job to requeue itself. SLURM may send it up to a minute
/// early, hence the shortest limit generate accepts.
const WARNING_S: u64 = 120;
const MIN_TIME_S: u64 = 300;

#[derive(clap::Args)]
pub struct GenerateArgs {
    /// The case file (TOML).
    pub case: std::path::PathBuf,
    /// The folder to write into (new or empty).
    #[arg(long)]
    pub out: std::path::PathBuf,
    /// Replace the folder if an earlier `fracseal generate` or `run` made it.
    #[arg(long)]
    pub overwrite: bool,
    /// Set one case key over the file (repeatable), checked like the file's own keys:
    /// `--set particles.friction=0.4`.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<Override>,
    /// The fluid backend job.slurm runs (the native one by default: it needs nothing on the
    /// node but fracseal; `--fluid openfoam` needs the fracsealFoam solver built there).
    #[arg(long, value_parser = super::backends::fluid(), default_value = "native")]
    pub fluid: FluidBackend,
    /// The particle backend job.slurm runs (`--particles liggghts` needs LIGGGHTS on the node).
    #[arg(long, value_parser = super::backends::particles(), default_value = "native")]
    pub particles: ParticleBackend,
    /// CPUs job.slurm asks for (--cpus-per-task): the native pair's worker threads; with an
    /// external program, at least one for each of its processes (more are asked for where
    /// they outnumber --cpus; the coupler shares, in lockstep).
    #[arg(long, default_value_t = 2, value_parser = clap::value_parser!(u32).range(1..=4096))]
    pub cpus: u32,
    /// Memory job.slurm asks for (--mem), e.g. 4G or 500M.
    #[arg(long, default_value = "4G")]
    pub mem: String,
    /// Time limit job.slurm asks for (--time): MINUTES, HH:MM:SS, D-HH or D-HH:MM:SS...
    /// At least 5 minutes: SLURM warns the job 2 minutes before it. Default: the high end of
    /// `fracseal check`'s estimate on --cpus threads, doubled, plus 10 minutes (three times
    /// the native pair's for an external one), rounded up to 10 minutes.
    #[arg(long)]
    pub time: Option<String>,
}

/// Seconds in a SLURM time limit: "M", "M:S", "H:M:S", "D-H", "D-H:M", "D-H:M:S".
fn slurm_time_s(t: &str) -> Result<u64> {
    let bad = || {
        anyhow::anyhow!("--time {t}: give MINUTES, MM:SS, HH:MM:SS, D-HH, D-HH:MM or D-HH:MM:SS")
    };
    let num = |s: &str| -> Result<u64> {
        ensure!(
            !s.is_empty() && s.bytes().all(|b| b.is_ascii_digit()),
            bad()
        );
        s.parse().map_err(|_| bad())
    };
    let (days, rest) = match t.split_once('-') {
        Some((d, r)) => (Some(num(d)?), r),
        None => (None, t),
    };
    let parts = rest.split(':').map(num).collect::<Result<Vec<u64>>>()?;
    let s = match (days, parts.as_slice()) {
        (None, [m]) => m * 60,
        (None, [m, s]) => m * 60 + s,
        (None, [h, m, s]) | (Some(_), [h, m, s]) => h * 3600 + m * 60 + s,
        (Some(_), [h]) => h * 3600,
        (Some(_), [h, m]) => h * 3600 + m * 60,
        _ => bail!(bad()),
    };
    Ok(s + days.unwrap_or(0) * 86_400)
}

/// A SLURM memory size: digits with an optional K, M, G or T.
fn check_mem(m: &str) -> Result<()> {
    let digits = m.trim_end_matches(['K', 'M', 'G', 'T']);
    ensure!(
        !digits.is_empty()
            && digits.bytes().all(|b| b.is_ascii_digit())
            && m.len() - digits.len() <= 1
            && digits.parse::<u64>().is_ok_and(|n| n > 0),
        "--mem {m}: give a size such as 4G, 500M or 2000 (MB)"
    );
    Ok(())
}

/// A string safe inside a TOML basic string or a shell comment.
fn escape(s: &str) -> String {
    s.replace('\\', "\\\\")
        .replace('"', "\\\"")
        .replace(['\n', '\r'], " ")
}

/// A time limit for `case` from the wall-time estimate (see `GenerateArgs::time`), and how it
/// was reached.
fn time_from_estimate(case: &Case, threads: usize, external: bool) -> Result<(String, String)> {
    let model = fracseal::run::bench::cost_model_here(case, threads, "generate")?;
    let e = model
        .estimate(case, threads)
        .context("no wall-time estimate for this case: give --time")?;
    let text = fracseal::run::cost::job_time_limit(e.high_s, external, MIN_TIME_S);
    let why = format!(
        "--time {text}: twice the estimate's high end ({}{}) plus 10 minutes",
        fracseal::run::cost::human(e.high_s),
        if external {
            ", times 3 for the external pair"
        } else {
            ""
        }
    );
    Ok((text, why))
}

pub fn run(args: &GenerateArgs) -> Result<()> {
    let (case_path, out) = (args.case.as_path(), args.out.as_path());
    // The job's requests are checked before anything is written.
    if let Some(t) = &args.time {
        let time_s = slurm_time_s(t)?;
        ensure!(
            time_s >= MIN_TIME_S,
            "--time {t}: at least {} minutes (SLURM warns the job {WARNING_S} s before its limit, to checkpoint and requeue)",
            MIN_TIME_S / 60
        );
    }
    check_mem(&args.mem)?;
    let case = Case::load_with(case_path, &args.set)?;
    let external = args.fluid != FluidBackend::Native || args.particles != ParticleBackend::Native;
    let (time, time_why) = match &args.time {
        Some(t) => (t.clone(), None),
        None => {
            let (t, why) = time_from_estimate(&case, args.cpus as usize, external)?;
            (t, Some(why))
        }
    };
    let _lock = fracseal::run::results::claim_folder(out, args.overwrite, Some(case_path))?;
    let dir = write_case(
        &case,
        &case_path.display().to_string(),
        &out.join("openfoam"),
    )?;
    let allrun = dir.join("Allrun");
    let text = Environment::new()
        .render_str(
            ALLRUN_TEMPLATE,
            context! { case_file => escape(&case_path.display().to_string()) },
        )
        .context("rendering templates/openfoam/Allrun.j2")?;
    write_atomic(&allrun, text.as_bytes())?;
    make_executable(&allrun)?;
    outln!("wrote the OpenFOAM case {}", dir.display());
    outln!(
        "  mesh it and run the single-phase check: {}",
        allrun.display()
    );
    let lig = fracseal::particles::liggghts::generate(&case, out)?;
    outln!("wrote the LIGGGHTS inputs {}", lig.display());
    let ranks = case.external.liggghts_processes;
    outln!(
        "  DEM-only run: cd {} && {}liggghts -in in.standalone",
        lig.display(),
        if ranks > 1 {
            format!("mpirun -n {ranks} ")
        } else {
            String::new()
        }
    );
    write_atomic(&out.join("case.toml"), case.to_toml().as_bytes())?;
    let openfoam = fracseal::fluid::openfoam::installed_version()
        .unwrap_or_else(|e| format!("not installed here ({e})"));
    let liggghts = fracseal::particles::liggghts::process::installed_version()
        .unwrap_or_else(|e| format!("not installed here ({e})"));
    let job_name: String = case_path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "fracseal".into())
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '_' {
                c
            } else {
                '_'
            }
        })
        .collect();
    let external = args.fluid != FluidBackend::Native || args.particles != ParticleBackend::Native;
    let procs = Processes::of(&case, args.fluid, args.particles);
    // Every process the run starts gets a CPU: the job asks for --cpus, or more where the
    // external programs' processes outnumber them (the coupler shares, in lockstep).
    let cpus = args.cpus.max(procs.total());
    // The external pair's coupler runs on one thread beside the programs; the native pair's
    // solvers use every CPU given.
    let (threads, threads_note) = if external {
        (1, format!("1 (the coupler, beside {})", procs.describe()))
    } else {
        (
            cpus,
            "as many as the CPUs (SLURM_CPUS_PER_TASK)".to_string(),
        )
    };
    let ctx = context! {
        title => escape(&case.title),
        fracseal_version => env!("CARGO_PKG_VERSION"),
        case_file => escape(&case_path.display().to_string()),
        case_hash => fracseal::run::case_hash(&case),
        openfoam_version => escape(&openfoam),
        liggghts_version => escape(&liggghts),
        job_name => format!("fracseal-{job_name}"),
        folder_hint => escape(&out.display().to_string()),
        fluid => args.fluid.name(),
        particles => args.particles.name(),
        external => external,
        // A decomposed fracsealFoam writes no checkpoints (fluid/openfoam): no requeue.
        checkpoints => args.fluid.checkpoints() && args.particles.checkpoints() && procs.openfoam <= 1,
        cpus => cpus,
        cpus_asked => args.cpus,
        liggghts_processes => procs.liggghts,
        openfoam_processes => procs.openfoam,
        liggghts_mpi => procs.liggghts > 1,
        openfoam_mpi => procs.openfoam > 1,
        mpi => procs.liggghts > 1 || procs.openfoam > 1,
        srun_launcher => SRUN_LAUNCHER,
        threads => threads,
        threads_note => threads_note,
        mem => &args.mem,
        time_limit => &time,
        warning_s => WARNING_S,
    };
    let env = Environment::new();
    for (name, template) in [
        ("job.slurm", JOB_TEMPLATE),
        ("manifest.toml", MANIFEST_TEMPLATE),
    ] {
        let text = env
            .render_str(template, ctx.clone())
            .with_context(|| format!("rendering templates/cluster/{name}.j2"))?;
        write_atomic(&out.join(name), text.as_bytes())?;
    }
    make_executable(&out.join("job.slurm"))?;
    outln!(
        "wrote the SLURM job {} ({} fluid, {} particles; {} CPUs, {}, {}) and {} (OpenFOAM: {openfoam}; LIGGGHTS: {liggghts})",
        out.join("job.slurm").display(),
        args.fluid.name(),
        args.particles.name(),
        cpus,
        args.mem,
        time,
        out.join("manifest.toml").display()
    );
    if let Some(why) = time_why {
        outln!("  {why}");
    }
    if cpus > args.cpus {
        outln!(
            "  {cpus} CPUs, not --cpus {}: one for each of the run's {}",
            args.cpus,
            procs.describe()
        );
    }
    outln!("  on a cluster: cd {} && sbatch job.slurm", out.display());
    Ok(())
}

/// The MPI launcher job.slurm exports as `FRACSEAL_MPIRUN` when it runs under SLURM (and
/// only then: run by hand it leaves fracseal's default, `mpirun`). fracseal appends `-n N`
/// and the program ([`fracseal::external::mpi_argv`]): a job step of one SLURM task of one
/// CPU per rank, inside this job's allocation; the ranks wired up through PMIx (`--mpi=pmix`:
/// Debian's OpenMPI, which LIGGGHTS is built with, starts under srun no other way; a site
/// whose MPI wants another plugin submits with its own `FRACSEAL_MPIRUN`); LIGGGHTS's
/// commands on rank 0's stdin alone (rank 0 reads them and broadcasts them). Direct launch
/// by srun needs none of OpenMPI's run-as-root settings.
const SRUN_LAUNCHER: &str = "srun --mpi=pmix --cpus-per-task=1 --input=0";

/// The processes of the external programs the job's run starts.
struct Processes {
    /// LIGGGHTS's MPI ranks (`external.liggghts_processes`; 0 with the native particles).
    liggghts: usize,
    /// fracsealFoam's processes (0 with the native fluid).
    openfoam: usize,
}

impl Processes {
    fn of(case: &Case, fluid: FluidBackend, particles: ParticleBackend) -> Processes {
        Processes {
            liggghts: if particles == ParticleBackend::Native {
                0
            } else {
                case.external.liggghts_processes
            },
            openfoam: if fluid == FluidBackend::Native {
                0
            } else {
                openfoam_processes(case)
            },
        }
    }

    fn total(&self) -> u32 {
        u32::try_from(self.liggghts + self.openfoam).unwrap_or(u32::MAX)
    }

    /// "2 LIGGGHTS ranks and 1 fracsealFoam process", for the job's comments and messages.
    fn describe(&self) -> String {
        let mut parts = Vec::new();
        match self.openfoam {
            0 => {}
            1 => parts.push("1 fracsealFoam process".to_string()),
            n => parts.push(format!("{n} fracsealFoam ranks")),
        }
        match self.liggghts {
            0 => {}
            1 => parts.push("1 LIGGGHTS process".to_string()),
            n => parts.push(format!("{n} LIGGGHTS MPI ranks")),
        }
        if parts.is_empty() {
            "no external program".into()
        } else {
            parts.join(" and ")
        }
    }
}

/// fracsealFoam's process count for the job: `external.openfoam_processes` (above 1 the run
/// decomposes the case and starts `fracsealFoam -parallel` through the same launcher as
/// LIGGGHTS, `fracseal::external::mpi_command`, so under SLURM it runs under srun too).
fn openfoam_processes(case: &Case) -> usize {
    case.external.openfoam_processes
}

fn make_executable(path: &Path) -> Result<()> {
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        std::fs::set_permissions(path, std::fs::Permissions::from_mode(0o755))
            .with_context(|| format!("cannot make {} executable", path.display()))?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn slurm_times() {
        for (t, s) in [
            ("30", 1800),
            ("5:30", 330),
            ("24:00:00", 86_400),
            ("1-0", 86_400),
            ("1-2:30", 95_400),
            ("2-00:00:10", 172_810),
        ] {
            assert_eq!(slurm_time_s(t).unwrap(), s, "{t}");
        }
        for t in ["", "1h", "1:2:3:4", "-5", "1-", "a:00"] {
            assert!(slurm_time_s(t).is_err(), "{t}");
        }
    }

    #[test]
    fn slurm_mem() {
        for m in ["4G", "500M", "2000", "1T"] {
            check_mem(m).unwrap();
        }
        for m in ["", "G", "4GB", "0", "-1G", "4 G"] {
            assert!(check_mem(m).is_err(), "{m}");
        }
    }
}
