//! `fracseal generate CASE --out DIR`: the external programs' cases of a fracseal case, and
//! what a cluster needs to run them.
//!
//! - DIR/openfoam/ is a complete OpenFOAM v1912 case for fracsealFoam (and, for a check, for
//!   Debian's stock simpleFoam): run `blockMesh -case DIR/openfoam` to mesh it.
//! - DIR/liggghts/ holds the LIGGGHTS 3.8.0 inputs (in.setup, in.coupling, STL meshes) and a
//!   DEM-only in.standalone with LIGGGHTS's own insertion: `cd DIR/liggghts && liggghts -in
//!   in.standalone`.
//! - DIR/case.toml is the resolved case; DIR/job.slurm (templates/cluster/job.slurm.j2) runs
//!   `fracseal run case.toml --fluid openfoam --particles liggghts --out results` on one SLURM
//!   node; DIR/manifest.toml (templates/cluster/manifest.toml.j2) records fracseal's version,
//!   the OpenFOAM and LIGGGHTS versions found here (as the programs report them; "not
//!   installed" where they are missing: generating needs neither) and the case hash, which
//!   the run's summary.json repeats.

use anyhow::{Context, Result};
use fracseal::case::{Case, Override};
use fracseal::fluid::openfoam::case::write_case;
use fracseal::io::write_atomic;
use minijinja::{context, Environment};
use std::path::Path;

const JOB_TEMPLATE: &str = include_str!("../../templates/cluster/job.slurm.j2");
const MANIFEST_TEMPLATE: &str = include_str!("../../templates/cluster/manifest.toml.j2");

/// A string safe inside a TOML basic string or a shell comment.
fn escape(s: &str) -> String {
    s.replace('\\', "\\\\")
        .replace('"', "\\\"")
        .replace(['\n', '\r'], " ")
}

pub fn run(case_path: &Path, set: &[Override], out: &Path, overwrite: bool) -> Result<()> {
    let case = Case::load_with(case_path, set)?;
    fracseal::run::results::claim_folder(out, overwrite, Some(case_path))?;
    let dir = write_case(
        &case,
        &case_path.display().to_string(),
        &out.join("openfoam"),
    )?;
    outln!("wrote the OpenFOAM case {}", dir.display());
    outln!(
        "  mesh it: WM_PROJECT_DIR=/usr/share/openfoam blockMesh -case {}",
        dir.display()
    );
    let lig = fracseal::particles::liggghts::generate(&case, out)?;
    outln!("wrote the LIGGGHTS inputs {}", lig.display());
    outln!(
        "  DEM-only run: cd {} && liggghts -in in.standalone",
        lig.display()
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
    let ctx = context! {
        title => escape(&case.title),
        fracseal_version => env!("CARGO_PKG_VERSION"),
        case_file => escape(&case_path.display().to_string()),
        case_hash => fracseal::run::case_hash(&case),
        openfoam_version => escape(&openfoam),
        liggghts_version => escape(&liggghts),
        job_name => format!("fracseal-{job_name}"),
        folder_hint => escape(&out.display().to_string()),
        cpus => 3,
        time_limit => "24:00:00",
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
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        let job = out.join("job.slurm");
        std::fs::set_permissions(&job, std::fs::Permissions::from_mode(0o755))
            .with_context(|| format!("cannot make {} executable", job.display()))?;
    }
    outln!(
        "wrote the SLURM job {} and {} (OpenFOAM: {openfoam}; LIGGGHTS: {liggghts})",
        out.join("job.slurm").display(),
        out.join("manifest.toml").display()
    );
    outln!("  on a cluster: cd {} && sbatch job.slurm", out.display());
    Ok(())
}
