//! Records the git commit fracseal is built from (when built from a checkout), for the
//! provenance in every results folder's summary.json.

fn main() {
    // Where git keeps them: `.git/...` in a clone, elsewhere in a worktree (whose `.git` is
    // a file: a path under it would never exist, and cargo would rerun this on every build).
    let watched = ["HEAD", "refs/heads", "index"];
    let paths = std::process::Command::new("git")
        .arg("rev-parse")
        .args(watched.iter().flat_map(|p| ["--git-path", p]))
        .output()
        .ok()
        .filter(|o| o.status.success())
        .map(|o| {
            String::from_utf8_lossy(&o.stdout)
                .lines()
                .map(String::from)
                .collect()
        })
        .unwrap_or_else(|| {
            watched
                .iter()
                .map(|p| format!(".git/{p}"))
                .collect::<Vec<_>>()
        });
    for p in paths {
        println!("cargo:rerun-if-changed={p}");
    }
    let commit = std::process::Command::new("git")
        .args(["rev-parse", "HEAD"])
        .output()
        .ok()
        .filter(|o| o.status.success())
        .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string());
    let dirty = std::process::Command::new("git")
        .args(["status", "--porcelain", "--untracked-files=no"])
        .output()
        .ok()
        .filter(|o| o.status.success())
        .is_some_and(|o| !o.stdout.is_empty());
    if let Some(c) = commit {
        let c = if dirty { format!("{c}-dirty") } else { c };
        println!("cargo:rustc-env=FRACSEAL_GIT_COMMIT={c}");
    }
}
