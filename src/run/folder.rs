//! Claiming a folder for fracseal to write (a run's, a sweep's, a generated one): the
//! marker that says fracseal made it, the names it writes, and the checks `--overwrite` makes
//! before it removes anything; and a folder's path as one shell word, for the hints that name
//! it.

use crate::io::write_atomic;
use anyhow::{bail, ensure, Context, Result};
use std::path::{Path, PathBuf};

/// The file that says fracseal made a folder: `--overwrite` removes no folder without it. It
/// names the folder it was written for, so a marker copied into another folder does not make
/// that one fracseal's.
pub const MARKER: &str = ".fracseal";

/// The names fracseal writes at the top of the folders it makes (run, sweep and generated
/// folders), besides hidden `.*.tmp` files and SLURM's `*.out` logs: anything else in a folder
/// is a user's, and `--overwrite` refuses to remove it.
const WRITTEN: &[&str] = &[
    MARKER,
    crate::io::lock::LOCK_FILE,
    ".fracseal-sweep",
    ".sweep.lock",
    "case.toml",
    "timeseries.csv",
    "summary.json",
    "run.log",
    "flow.svg",
    "side-view.svg",
    "pressure-test.csv",
    "pressure-test.svg",
    "view.py",
    "view.png",
    "vtk",
    "checkpoint",
    "checkpoint.tmp",
    "checkpoint.old",
    "openfoam",
    "liggghts",
    "job.slurm",
    "manifest.toml",
    "manifest.json",
    "sweep.json",
    "sweep.toml",
    "sweep.slurm",
    "runs.txt",
    "runs",
    "cases",
    "logs",
    "figures",
    "sweep.csv",
    "points.csv",
    "regime.csv",
    "report.html",
];

/// Whether `name` is one of the files fracseal writes at the top of its folders.
pub fn written_by_a_run(name: &str) -> bool {
    WRITTEN.contains(&name)
}

/// The marker's text for `dir` (its canonical path).
fn marker_text(dir: &Path) -> String {
    format!(
        "This folder was written by fracseal; `--overwrite` may remove it whole.\nfolder: {}\n",
        dir.display()
    )
}

/// Entries at the top of `dir` that fracseal does not write (its lock files apart).
fn foreign_entries(dir: &Path) -> Result<Vec<String>> {
    let mut foreign = Vec::new();
    for e in dir
        .read_dir()
        .with_context(|| format!("reading {}", dir.display()))?
    {
        let name = e
            .with_context(|| format!("reading {}", dir.display()))?
            .file_name()
            .to_string_lossy()
            .into_owned();
        let ours = WRITTEN.contains(&name.as_str())
            || name.starts_with(".fracseal.lock.")
            || (name.starts_with('.') && name.ends_with(".tmp"))
            || name.ends_with(".out");
        if !ours {
            foreign.push(name);
        }
    }
    foreign.sort();
    Ok(foreign)
}

/// A live writer's lock anywhere under `dir` (a sweep's runs sit two levels down).
fn live_lock_under(dir: &Path, depth: usize) -> Option<(PathBuf, crate::io::lock::Holder)> {
    for e in dir.read_dir().ok()?.flatten() {
        let path = e.path();
        if e.file_type().is_ok_and(|t| t.is_dir()) {
            if let Some(h) = crate::io::lock::live_holder(&path) {
                return Some((path, h));
            }
            if depth > 0 {
                if let Some(found) = live_lock_under(&path, depth - 1) {
                    return Some(found);
                }
            }
        }
    }
    None
}

/// Make `dir` ready to be written by fracseal and take its lock ([`FolderLock`]: one writer
/// per folder, held until the returned lock is dropped): create it, or accept it empty; a
/// non-empty folder is cleared only with `overwrite`, only if fracseal made it (it holds a
/// [`MARKER`] written for this folder), holds nothing fracseal did not write, no live writer
/// works under it, and it is none of the folders that hold a user's files: the folder of
/// `keep` (the case file), the current folder, the home folder, `/`. Then write the marker.
///
/// [`FolderLock`]: crate::io::lock::FolderLock
pub fn claim_folder(
    dir: &Path,
    overwrite: bool,
    keep: Option<&Path>,
) -> Result<crate::io::lock::FolderLock> {
    ensure!(
        !dir.exists() || dir.is_dir(),
        "{} exists and is not a folder",
        dir.display()
    );
    let lock = crate::io::lock::FolderLock::acquire(dir)?;
    let real = dir
        .canonicalize()
        .with_context(|| format!("resolving {}", dir.display()))?;
    let entries: Vec<PathBuf> = dir
        .read_dir()
        .with_context(|| format!("reading {}", dir.display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.file_name() != Some(std::ffi::OsStr::new(crate::io::lock::LOCK_FILE)))
        .collect();
    if !entries.is_empty() {
        ensure!(
            overwrite,
            "the folder {} exists and is not empty; choose another --out or pass --overwrite",
            dir.display()
        );
        let mut protected: Vec<PathBuf> = vec![PathBuf::from("/")];
        protected.extend(std::env::current_dir().ok());
        protected.extend(std::env::var_os("HOME").map(PathBuf::from));
        if let Some(k) = keep.and_then(|k| k.canonicalize().ok()) {
            protected.extend(k.parent().map(Path::to_path_buf));
        }
        for p in protected {
            if p.canonicalize()
                .is_ok_and(|p| p == real || p.starts_with(&real))
            {
                bail!(
                    "--overwrite refuses to remove {}: it holds {} (the current, home or case file's folder); choose another --out",
                    dir.display(),
                    p.display()
                );
            }
        }
        let marker = std::fs::read_to_string(dir.join(MARKER)).map_err(|_| {
            anyhow::anyhow!(
                "--overwrite refuses to remove {}: fracseal did not make it (no {MARKER} file in it); remove it yourself or choose another --out",
                dir.display()
            )
        })?;
        // Markers of fracseal builds before this one name no folder.
        if let Some(made_for) = marker.lines().find_map(|l| l.strip_prefix("folder: ")) {
            ensure!(
                Path::new(made_for) == real,
                "--overwrite refuses to remove {}: its {MARKER} was written for {made_for} (copied or moved here); remove the folder yourself or choose another --out",
                dir.display()
            );
        }
        let foreign = foreign_entries(dir)?;
        ensure!(
            foreign.is_empty(),
            "--overwrite refuses to remove {}: it holds files fracseal did not write: {}; move them out (or remove the folder yourself) and run again",
            dir.display(),
            foreign.join(", ")
        );
        if let Some((sub, h)) = live_lock_under(dir, 2) {
            bail!(
                "--overwrite refuses to remove {}: {} is in use by {}; wait for it to end or stop it",
                dir.display(),
                sub.display(),
                h.describe()
            );
        }
        for p in entries {
            let removed = if p.is_dir() && !p.is_symlink() {
                std::fs::remove_dir_all(&p)
            } else {
                std::fs::remove_file(&p)
            };
            removed.with_context(|| format!("clearing {}", p.display()))?;
        }
    }
    write_atomic(&dir.join(MARKER), marker_text(&real).as_bytes())?;
    Ok(lock)
}

/// `path` as one shell word: as it is where that is safe, else in single quotes (a `'`
/// inside as `'\''`), so a hint like `fracseal run --resume DIR` can be pasted.
pub fn shell_quote(path: &Path) -> String {
    let s = path.display().to_string();
    let safe = |c: char| c.is_ascii_alphanumeric() || "_./-+=:,@%".contains(c);
    if !s.is_empty() && s.chars().all(safe) {
        s
    } else {
        format!("'{}'", s.replace('\'', "'\\''"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// b78a3a1: the marker was the same text everywhere, so a copied marker let `--overwrite`
    /// wipe any folder, and a user's files in a results folder went with it unannounced.
    #[test]
    fn a_path_is_quoted_for_the_shell_only_where_it_needs_it() {
        assert_eq!(shell_quote(Path::new("results/ci-1")), "results/ci-1");
        assert_eq!(shell_quote(Path::new("o u t2")), "'o u t2'");
        assert_eq!(shell_quote(Path::new("it's")), "'it'\\''s'");
        assert_eq!(shell_quote(Path::new("$HOME/x")), "'$HOME/x'");
    }

    #[test]
    fn an_overwrite_refuses_a_copied_marker_and_a_folder_with_a_users_files() {
        let dir = tempfile::tempdir().unwrap();
        let run = dir.path().join("run");
        drop(claim_folder(&run, false, None).unwrap());
        std::fs::write(run.join("summary.json"), "{}").unwrap();
        // A user's notes beside the outputs: listed, and nothing is removed.
        std::fs::write(run.join("notes.txt"), "mine").unwrap();
        let e = claim_folder(&run, true, None).unwrap_err().to_string();
        assert!(e.contains("files fracseal did not write: notes.txt"), "{e}");
        assert!(run.join("notes.txt").is_file() && run.join("summary.json").is_file());
        std::fs::remove_file(run.join("notes.txt")).unwrap();
        // The marker copied into another folder does not make that one fracseal's.
        let other = dir.path().join("other");
        std::fs::create_dir(&other).unwrap();
        std::fs::copy(run.join(MARKER), other.join(MARKER)).unwrap();
        std::fs::write(other.join("case.toml"), "").unwrap();
        let e = claim_folder(&other, true, None).unwrap_err().to_string();
        assert!(e.contains("was written for"), "{e}");
        assert!(other.join("case.toml").is_file());
        // Its own folder is cleared (the lock apart, released after).
        drop(claim_folder(&run, true, None).unwrap());
        let left: Vec<_> = run
            .read_dir()
            .unwrap()
            .flatten()
            .map(|e| e.file_name())
            .collect();
        assert_eq!(left, [std::ffi::OsString::from(MARKER)]);
    }
}
