//! One writer per folder: the lock that every command writing a run, sweep or generated
//! folder takes for its whole life ([`FolderLock::acquire`]).
//!
//! flock alone does not hold on a cluster's shared file system (Lustre mounted with
//! `localflock` grants node-local locks that silently fail across nodes), so the lock is a
//! file, `DIR/.fracseal.lock`, made exclusively with link(2) (atomic on NFS and Lustre too)
//! from a whole temporary file: it is never seen half written. It names its holder (host,
//! pid, boot id, the process's start time from /proc/PID/stat, the command), and its mtime
//! is a heartbeat that a thread refreshes every [`HEARTBEAT_S`]. An flock on the folder is
//! taken as well, as an addition.
//!
//! A holder is alive when, on this machine and since the same boot, its pid runs with the
//! same start time (a reused pid belongs to another program and blocks nothing); on another
//! machine, when its heartbeat is younger than [`STALE_S`]. A dead holder's lock is taken
//! over: moved aside under a name of the taker's own, checked to be the one judged dead, then
//! replaced.

use anyhow::{bail, Context, Result};
use serde::{Deserialize, Serialize};
use std::fs::File;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Condvar, Mutex};
use std::time::{Duration, SystemTime};

/// The lock file's name in its folder.
pub const LOCK_FILE: &str = ".fracseal.lock";
/// How often the holder refreshes the lock's mtime, s.
pub const HEARTBEAT_S: u64 = 10;
/// A lock of another machine whose heartbeat is older than this is dead, s (six missed
/// heartbeats: clocks of a cluster's nodes agree far better than that).
pub const STALE_S: u64 = 60;

/// Who holds a folder: the lock file's content.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Holder {
    pub host: String,
    pub pid: u32,
    /// /proc/sys/kernel/random/boot_id: a pid of an earlier boot is no process now.
    pub boot_id: String,
    /// Field 22 of /proc/PID/stat (clock ticks after boot): a reused pid has another.
    pub start_time: u64,
    /// The command, for the message that names the holder (`fracseal run case.toml`).
    pub command: String,
    pub since_utc: String,
}

impl Holder {
    fn this_process() -> Holder {
        let pid = std::process::id();
        Holder {
            host: host_name(),
            pid,
            boot_id: boot_id(),
            start_time: start_time(pid).unwrap_or(0),
            command: command_line(),
            since_utc: humantime::format_rfc3339_seconds(SystemTime::now()).to_string(),
        }
    }

    /// Whether this holder is a process that still runs; `age` is the lock's heartbeat age.
    fn alive(&self, age: Duration) -> bool {
        let here = Holder::this_process();
        if self.host == here.host && self.boot_id == here.boot_id {
            start_time(self.pid) == Some(self.start_time)
        } else if self.host == here.host {
            false // this machine was restarted since
        } else {
            age < Duration::from_secs(STALE_S)
        }
    }

    /// "fracseal run case.toml (pid 123 on node7 since 2026-12-24T10:00:00Z)".
    pub fn describe(&self) -> String {
        format!(
            "`{}` (pid {} on {}, since {})",
            self.command, self.pid, self.host, self.since_utc
        )
    }
}

/// The heartbeat thread's stop flag and wake-up, shared with the lock.
type Beat = Arc<(Mutex<bool>, Condvar)>;

/// A held folder lock: released (its file removed) when dropped.
#[derive(Debug)]
pub struct FolderLock {
    path: PathBuf,
    holder: Holder,
    /// The flock on the folder, held as long as this handle is open.
    _folder: Option<File>,
    beat: Option<(Beat, std::thread::JoinHandle<()>)>,
}

/// The holder of `dir`'s lock where it is alive (a dead holder's lock is no lock). A lock
/// file that does not read as fracseal's names no holder here: [`FolderLock::acquire`]
/// refuses it with its own message (and no pid to signal).
pub fn live_holder(dir: &Path) -> Option<Holder> {
    let (holder, age) = read_lock(&dir.join(LOCK_FILE)).ok()??;
    holder.filter(|h| h.alive(age))
}

/// The lock file at `path`: its holder (None where it cannot be read as one) and the age of
/// its heartbeat; Ok(None) where there is no lock file.
fn read_lock(path: &Path) -> Result<Option<(Option<Holder>, Duration)>> {
    let text = match std::fs::read_to_string(path) {
        Ok(t) => t,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
        Err(e) => return Err(e).with_context(|| format!("reading {}", path.display())),
    };
    let age = std::fs::metadata(path)
        .and_then(|m| m.modified())
        .ok()
        .and_then(|m| SystemTime::now().duration_since(m).ok())
        .unwrap_or_default();
    Ok(Some((serde_json::from_str(&text).ok(), age)))
}

impl FolderLock {
    /// Take the lock of the folder `dir` (created if missing) for this process, or refuse
    /// with its live holder named.
    pub fn acquire(dir: &Path) -> Result<FolderLock> {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
        let path = dir.join(LOCK_FILE);
        let holder = Holder::this_process();
        let text = serde_json::to_string_pretty(&holder)? + "\n";
        let tmp = dir.join(format!(".fracseal.lock.{}.{}", holder.host, holder.pid));
        std::fs::write(&tmp, &text).with_context(|| format!("writing {}", tmp.display()))?;
        let taken = Self::link(&tmp, &path, dir);
        let _ = std::fs::remove_file(&tmp);
        taken?;
        // The flock, an addition for this machine: a folder whose lock file someone removed
        // is still refused while its writer lives.
        let folder = File::open(dir).ok();
        if let Some(f) = &folder {
            if let Err(std::fs::TryLockError::WouldBlock) = f.try_lock() {
                let _ = std::fs::remove_file(&path);
                bail!(
                    "{} is being written by another process on this machine (its folder is flocked, though its lock file was removed); wait for it to end",
                    dir.display()
                );
            }
        }
        let state: Beat = Arc::new((Mutex::new(false), Condvar::new()));
        let beat = {
            let (shared, path) = (state.clone(), path.clone());
            std::thread::Builder::new()
                .name("fracseal-lock-heartbeat".into())
                .spawn(move || heartbeat(&path, &shared))
                .ok()
                .map(|h| (state, h))
        };
        Ok(FolderLock {
            path,
            holder,
            _folder: folder,
            beat,
        })
    }

    /// Link the whole temporary lock `tmp` to `path`, taking over a dead holder's lock.
    fn link(tmp: &Path, path: &Path, dir: &Path) -> Result<()> {
        for _ in 0..3 {
            match std::fs::hard_link(tmp, path) {
                Ok(()) => return Ok(()),
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {}
                Err(e) => {
                    return Err(e).with_context(|| format!("creating the lock {}", path.display()))
                }
            }
            let Some((holder, age)) = read_lock(path)? else {
                continue; // released meanwhile
            };
            match &holder {
                Some(h) if h.alive(age) => bail!(
                    "{} is in use by {}; wait for it to end or stop it (`kill -TERM {}` ends a run with a checkpoint)",
                    dir.display(),
                    h.describe(),
                    h.pid
                ),
                None if age < Duration::from_secs(STALE_S) => bail!(
                    "{} holds a lock file that is not fracseal's ({}); if no fracseal writes this folder, remove it",
                    dir.display(),
                    path.display()
                ),
                _ => {}
            }
            // Dead: move it aside under this process's own name; another taker that got
            // there first has put a live lock in its place, which goes back.
            let aside = path.with_file_name(format!(".fracseal.lock.dead.{}", std::process::id()));
            if std::fs::rename(path, &aside).is_err() {
                continue;
            }
            let moved = read_lock(&aside).ok().flatten().map(|(h, _)| h);
            if moved.as_ref() != Some(&holder) {
                let _ = std::fs::hard_link(&aside, path);
                let _ = std::fs::remove_file(&aside);
                continue;
            }
            let _ = std::fs::remove_file(&aside);
        }
        bail!(
            "{} is being locked by several processes at once; try again",
            dir.display()
        )
    }

    /// Who holds it (this process).
    pub fn holder(&self) -> &Holder {
        &self.holder
    }
}

fn heartbeat(path: &Path, state: &(Mutex<bool>, Condvar)) {
    let (stop, wake) = state;
    let mut stopped = stop.lock().unwrap_or_else(|e| e.into_inner());
    while !*stopped {
        let (s, timeout) = wake
            .wait_timeout(stopped, Duration::from_secs(HEARTBEAT_S))
            .unwrap_or_else(|e| e.into_inner());
        stopped = s;
        if timeout.timed_out() {
            if let Ok(f) = File::options().append(true).open(path) {
                let _ = f.set_modified(SystemTime::now());
            }
        }
    }
}

impl Drop for FolderLock {
    fn drop(&mut self) {
        if let Some((state, handle)) = self.beat.take() {
            *state.0.lock().unwrap_or_else(|e| e.into_inner()) = true;
            state.1.notify_all();
            let _ = handle.join();
        }
        // Only our own lock: one taken over by another (after a stall longer than STALE_S)
        // stays theirs.
        if let Ok(Some((Some(h), _))) = read_lock(&self.path) {
            if h == self.holder {
                let _ = std::fs::remove_file(&self.path);
            }
        }
    }
}

/// This machine's host name ("unknown" where it cannot be read).
pub fn host_name() -> String {
    std::fs::read_to_string("/proc/sys/kernel/hostname")
        .map(|h| h.trim().to_string())
        .ok()
        .filter(|h| !h.is_empty())
        .or_else(|| std::env::var("HOSTNAME").ok())
        .unwrap_or_else(|| "unknown".into())
}

fn boot_id() -> String {
    std::fs::read_to_string("/proc/sys/kernel/random/boot_id")
        .map(|b| b.trim().to_string())
        .unwrap_or_default()
}

/// Field 22 of /proc/PID/stat, the process's start time; None where no such process runs.
pub fn start_time(pid: u32) -> Option<u64> {
    crate::timing::proc_stat_fields(&pid.to_string())?
        .get(22 - 3)?
        .parse()
        .ok()
}

fn command_line() -> String {
    let args: Vec<String> = std::env::args().collect();
    let name = args
        .first()
        .and_then(|a| Path::new(a).file_name())
        .map_or("fracseal".into(), |n| n.to_string_lossy().into_owned());
    std::iter::once(name)
        .chain(args.iter().skip(1).take(6).cloned())
        .collect::<Vec<_>>()
        .join(" ")
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Age the lock's heartbeat past [`STALE_S`].
    fn make_stale(dir: &Path) {
        let old = SystemTime::now() - Duration::from_secs(STALE_S + 5);
        File::options()
            .append(true)
            .open(dir.join(LOCK_FILE))
            .unwrap()
            .set_modified(old)
            .unwrap();
    }

    fn write_lock(dir: &Path, h: &Holder) {
        std::fs::write(dir.join(LOCK_FILE), serde_json::to_string(h).unwrap()).unwrap();
    }

    #[test]
    fn a_second_writer_is_refused_with_the_holder_named_and_a_release_frees_the_folder() {
        let dir = tempfile::tempdir().unwrap();
        let lock = FolderLock::acquire(dir.path()).unwrap();
        let e = FolderLock::acquire(dir.path()).unwrap_err().to_string();
        assert!(e.contains("is in use by"), "{e}");
        assert!(e.contains(&format!("pid {}", std::process::id())), "{e}");
        assert_eq!(live_holder(dir.path()).as_ref(), Some(lock.holder()));
        drop(lock);
        assert!(!dir.path().join(LOCK_FILE).exists());
        assert!(live_holder(dir.path()).is_none());
        FolderLock::acquire(dir.path()).unwrap();
    }

    #[test]
    fn a_reused_pid_or_a_dead_process_or_an_earlier_boot_does_not_hold_the_folder() {
        let dir = tempfile::tempdir().unwrap();
        let me = Holder::this_process();
        // pid 1 runs, but not since our start time: a reused pid.
        for h in [
            Holder {
                pid: 1,
                start_time: u64::MAX,
                ..me.clone()
            },
            Holder {
                pid: u32::MAX - 7,
                ..me.clone()
            },
            Holder {
                boot_id: "an-earlier-boot".into(),
                ..me.clone()
            },
        ] {
            write_lock(dir.path(), &h);
            assert!(live_holder(dir.path()).is_none(), "{h:?}");
            let lock = FolderLock::acquire(dir.path()).unwrap();
            assert_eq!(lock.holder(), &me);
            drop(lock);
        }
        // No stray files from the takeovers.
        assert_eq!(dir.path().read_dir().unwrap().count(), 0);
    }

    #[test]
    fn another_machines_lock_holds_while_its_heartbeat_is_fresh() {
        let dir = tempfile::tempdir().unwrap();
        let other = Holder {
            host: "another-node".into(),
            ..Holder::this_process()
        };
        write_lock(dir.path(), &other);
        let e = FolderLock::acquire(dir.path()).unwrap_err().to_string();
        assert!(e.contains("on another-node"), "{e}");
        make_stale(dir.path());
        assert!(live_holder(dir.path()).is_none());
        FolderLock::acquire(dir.path()).unwrap();
    }

    #[test]
    fn a_lock_file_that_is_not_fracseals_is_refused_while_fresh_and_names_no_pid() {
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(dir.path().join(LOCK_FILE), "something else\n").unwrap();
        assert!(live_holder(dir.path()).is_none());
        let e = FolderLock::acquire(dir.path()).unwrap_err().to_string();
        assert!(e.contains("not fracseal's") && !e.contains("kill"), "{e}");
        make_stale(dir.path());
        drop(FolderLock::acquire(dir.path()).unwrap());
        assert_eq!(dir.path().read_dir().unwrap().count(), 0);
    }

    #[test]
    fn the_start_time_of_this_process_is_read() {
        let t = start_time(std::process::id()).unwrap();
        assert!(t > 0);
        assert_eq!(start_time(std::process::id()), Some(t));
        assert_eq!(start_time(u32::MAX - 7), None);
    }
}
