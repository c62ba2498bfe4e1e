//! Finding the installation: the compiled solver, OpenFOAM's utilities with the environment
//! Debian's build needs, and the installed version.

use anyhow::{anyhow, bail, Result};
use std::path::{Path, PathBuf};
use std::process::Command;

/// The solver application's name.
pub const SOLVER_NAME: &str = "fracsealFoam";

/// Where Debian's OpenFOAM keeps its etc/ folder; its binaries need it.
pub const WM_PROJECT_DIR: &str = "/usr/share/openfoam";

const SETUP_HINT: &str = "run scripts/setup-openfoam.sh";

/// The compiled solver: `$FRACSEAL_OPENFOAM_SOLVER` if set, else `bin/fracsealFoam` in
/// `$FRACSEAL_OPENFOAM_CACHE` (default: the repository's `.cache/openfoam`, where
/// scripts/setup-openfoam.sh builds it).
pub fn solver_path() -> Result<PathBuf> {
    if let Some(p) = std::env::var_os("FRACSEAL_OPENFOAM_SOLVER") {
        let p = PathBuf::from(p);
        if p.is_file() {
            return Ok(p);
        }
        bail!(
            "FRACSEAL_OPENFOAM_SOLVER={} is not a file ({SETUP_HINT})",
            p.display()
        );
    }
    let cache = std::env::var_os("FRACSEAL_OPENFOAM_CACHE")
        .map(PathBuf::from)
        .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join(".cache/openfoam"));
    let p = cache.join("bin").join(SOLVER_NAME);
    if p.is_file() {
        Ok(p)
    } else {
        bail!(
            "the OpenFOAM solver {SOLVER_NAME} is not installed (no {}): {SETUP_HINT}",
            p.display()
        )
    }
}

/// An OpenFOAM program (`blockMesh`, `checkMesh`, ...) or the solver, for the case `dir`,
/// with the environment Debian's build needs.
pub fn foam_command(program: impl AsRef<std::ffi::OsStr>, dir: &Path) -> Command {
    let mut c = Command::new(program);
    if std::env::var_os("WM_PROJECT_DIR").is_none() {
        c.env("WM_PROJECT_DIR", WM_PROJECT_DIR);
    }
    c.arg("-case").arg(dir);
    c
}

/// Run an OpenFOAM utility on the case `dir`, with its output in `dir/log.<name>`; an error
/// carries the log's last lines.
pub fn run_utility(name: &str, args: &[&str], dir: &Path) -> Result<String> {
    let out = foam_command(name, dir)
        .args(args)
        .output()
        .map_err(|e| match e.kind() {
            std::io::ErrorKind::NotFound => {
                anyhow!("OpenFOAM's {name} is not installed: {SETUP_HINT}")
            }
            _ => anyhow!("cannot run {name}: {e}"),
        })?;
    let mut log = String::from_utf8_lossy(&out.stdout).into_owned();
    log.push_str(&String::from_utf8_lossy(&out.stderr));
    let _ = std::fs::write(dir.join(format!("log.{name}")), &log);
    if !out.status.success() {
        let tail: Vec<&str> = log.lines().rev().take(20).collect();
        let tail: Vec<&str> = tail.into_iter().rev().collect();
        bail!(
            "{name} {} failed ({}) in {}:\n{}",
            args.join(" "),
            out.status,
            dir.display(),
            tail.join("\n")
        );
    }
    Ok(log)
}

/// OpenFOAM's version from a log's banner line `Build  : OPENFOAM=1912 patch=200626`, as
/// `v1912 (patch 200626)`.
pub fn parse_build_line(log: &str) -> Option<String> {
    let line = log.lines().find(|l| l.trim_start().starts_with("Build"))?;
    let rest = line.split_once(':')?.1;
    let mut version = None;
    let mut patch = None;
    for word in rest.split_whitespace() {
        if let Some(v) = word.strip_prefix("OPENFOAM=") {
            version = Some(v.to_string());
        } else if let Some(p) = word.strip_prefix("patch=") {
            patch = Some(p.to_string());
        }
    }
    let v = version?;
    Some(match patch {
        Some(p) => format!("OpenFOAM v{v} (patch {p})"),
        None => format!("OpenFOAM v{v}"),
    })
}

/// The installed OpenFOAM's version, as its utilities report it (`blockMesh -help`: `Using:
/// OpenFOAM- (1912)`, `Build:  (patch=200626)`), e.g. `v1912 (patch 200626)`.
pub fn installed_version() -> Result<String> {
    let out = foam_command("blockMesh", Path::new("."))
        .arg("-help")
        .output()
        .map_err(|e| anyhow!("cannot run OpenFOAM's blockMesh -help ({e}): {SETUP_HINT}"))?;
    let text = String::from_utf8_lossy(&out.stdout);
    let inside = |l: &str, key: &str| -> Option<String> {
        let l = l.split_once(key)?.1;
        let (a, b) = (l.find('(')?, l.find(')')?);
        Some(l[a + 1..b].trim().to_string())
    };
    let version = text
        .lines()
        .find_map(|l| inside(l, "Using:"))
        .ok_or_else(|| anyhow!("blockMesh -help printed no `Using: OpenFOAM- (...)` line"))?;
    let patch = text
        .lines()
        .find_map(|l| inside(l, "Build:"))
        .and_then(|p| p.strip_prefix("patch=").map(str::to_string));
    Ok(match patch {
        Some(p) => format!("OpenFOAM v{version} (patch {p})"),
        None => format!("OpenFOAM v{version}"),
    })
}

#[cfg(test)]
mod tests {
    #[test]
    fn build_line_parses() {
        let log = "| Version:   |\nBuild  : OPENFOAM=1912 patch=200626\nArch   : x\n";
        assert_eq!(
            super::parse_build_line(log).as_deref(),
            Some("OpenFOAM v1912 (patch 200626)")
        );
        assert_eq!(super::parse_build_line("nothing"), None);
    }
}
