//! The exchange files between fracseal and LIGGGHTS (format documented in the module docs of
//! [`super`]): the per-particle coupling data going in through named pipes, the particle
//! state coming out as an id-sorted dump.

use super::process::Process;
use crate::Vec3;
use anyhow::{bail, Context, Result};
use std::ffi::CString;
use std::fs::{File, OpenOptions};
use std::io::{ErrorKind, Write};
use std::os::unix::fs::OpenOptionsExt;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// The atomfile variables, in the order `next` names them and the pipes are written.
pub const PIPES: [&str; 7] = ["K", "ux", "uy", "uz", "Fx", "Fy", "Fz"];

/// Name of the state dump once complete (LIGGGHTS writes `state.tmp`, then renames it).
pub const STATE_FILE: &str = "state.dat";
pub const STATE_TMP: &str = "state.tmp";

/// Make a named pipe (removing whatever stale file had the name).
pub fn make_fifo(path: &Path) -> Result<()> {
    let _ = std::fs::remove_file(path);
    let c = CString::new(path.as_os_str().as_encoded_bytes())
        .context("exchange path holds a NUL byte")?;
    // SAFETY: `c` is a valid NUL-terminated path for the duration of the call.
    let rc = unsafe { libc::mkfifo(c.as_ptr(), 0o600) };
    if rc != 0 {
        return Err(std::io::Error::last_os_error())
            .with_context(|| format!("cannot create the named pipe {}", path.display()));
    }
    Ok(())
}

/// The write ends of the atomfile pipes, opened non-blocking once LIGGGHTS opens the read end.
pub struct Pipes {
    paths: Vec<PathBuf>,
    files: Vec<Option<File>>,
}

impl Pipes {
    pub fn create(dir: &Path) -> Result<Pipes> {
        let paths: Vec<PathBuf> = PIPES
            .iter()
            .map(|v| dir.join(format!("{v}.pipe")))
            .collect();
        for p in &paths {
            make_fifo(p)?;
        }
        Ok(Pipes {
            files: paths.iter().map(|_| None).collect(),
            paths,
        })
    }

    /// Write one block to each pipe (in [`PIPES`] order). LIGGGHTS reads them when it reaches
    /// the command that reads them (the variable definitions, or `next`); all pipes are
    /// written round-robin without blocking, so it does not matter how far it has got, and a
    /// LIGGGHTS that dies or stalls is noticed.
    pub fn write_blocks(
        &mut self,
        blocks: &[Vec<u8>],
        proc: &mut Process,
        timeout: Duration,
    ) -> Result<()> {
        assert_eq!(blocks.len(), self.paths.len());
        let start = Instant::now();
        let mut done = vec![0usize; blocks.len()];
        let mut pause = Duration::from_micros(10);
        loop {
            let mut progress = false;
            let mut all = true;
            for i in 0..blocks.len() {
                if done[i] == blocks[i].len() {
                    continue;
                }
                all = false;
                if self.files[i].is_none() {
                    match OpenOptions::new()
                        .write(true)
                        .custom_flags(libc::O_NONBLOCK)
                        .open(&self.paths[i])
                    {
                        Ok(f) => self.files[i] = Some(f),
                        // ENXIO: LIGGGHTS has not opened the read end yet.
                        Err(e) if e.raw_os_error() == Some(libc::ENXIO) => continue,
                        Err(e) => {
                            return Err(e).with_context(|| {
                                format!("cannot open {}", self.paths[i].display())
                            })
                        }
                    }
                }
                let f = self.files[i].as_mut().expect("opened above");
                match f.write(&blocks[i][done[i]..]) {
                    Ok(n) => {
                        done[i] += n;
                        progress |= n > 0;
                    }
                    Err(e) if e.kind() == ErrorKind::WouldBlock => {}
                    Err(e) if e.kind() == ErrorKind::Interrupted => {}
                    Err(e) => {
                        proc.check()?;
                        return Err(
                            proc.failure(&format!("cannot write {}: {e}", self.paths[i].display()))
                        );
                    }
                }
            }
            if all {
                return Ok(());
            }
            proc.check()?;
            if start.elapsed() > timeout {
                return Err(proc.failure(&format!(
                    "LIGGGHTS did not read the coupling pipes within {:.0} s",
                    timeout.as_secs_f64()
                )));
            }
            if progress {
                pause = Duration::from_micros(10);
            } else {
                std::thread::sleep(pause);
                pause = (pause * 2).min(Duration::from_millis(1));
            }
        }
    }
}

/// One atomfile block: the count, then `tag value` lines, values in round-trip precision.
pub fn atomfile_block(rows: impl ExactSizeIterator<Item = (u64, f64)>) -> Vec<u8> {
    let mut s = String::with_capacity(16 + rows.len() * 28);
    s.push_str(&rows.len().to_string());
    s.push('\n');
    for (tag, v) in rows {
        use std::fmt::Write as _;
        let _ = writeln!(s, "{tag} {v:e}");
    }
    s.into_bytes()
}

/// One particle row of the state dump.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DumpRow {
    pub tag: u64,
    pub position: Vec3,
    pub velocity: Vec3,
    pub omega: Vec3,
    pub radius: f64,
}

/// Columns the driver asks for, in order.
pub const DUMP_COLUMNS: &str = "id x y z vx vy vz omegax omegay omegaz radius";

/// Parse a LIGGGHTS `custom` dump with [`DUMP_COLUMNS`].
pub fn parse_dump(text: &str, file: &Path) -> Result<Vec<DumpRow>> {
    let mut lines = text.lines();
    let mut count: Option<usize> = None;
    while let Some(line) = lines.next() {
        if line.starts_with("ITEM: NUMBER OF ATOMS") {
            let n = lines.next().unwrap_or("");
            count = Some(
                n.trim()
                    .parse()
                    .with_context(|| format!("{}: bad atom count `{n}`", file.display()))?,
            );
        } else if let Some(cols) = line.strip_prefix("ITEM: ATOMS") {
            if cols.split_whitespace().collect::<Vec<_>>().join(" ") != DUMP_COLUMNS {
                bail!("{}: unexpected columns `{}`", file.display(), cols.trim());
            }
            break;
        }
    }
    let Some(n) = count else {
        bail!("{}: not a LIGGGHTS dump (no atom count)", file.display());
    };
    let mut rows = Vec::with_capacity(n);
    for (i, line) in lines.enumerate() {
        let mut it = line.split_ascii_whitespace();
        let mut next = |what: &str| -> Result<f64> {
            let tok = it
                .next()
                .with_context(|| format!("{}: row {} lacks {what}", file.display(), i + 1))?;
            tok.parse::<f64>()
                .with_context(|| format!("{}: row {}: bad {what} `{tok}`", file.display(), i + 1))
        };
        let tag = next("id")? as u64;
        let mut v = [0.0; 10];
        for (k, name) in [
            "x", "y", "z", "vx", "vy", "vz", "omegax", "omegay", "omegaz", "radius",
        ]
        .iter()
        .enumerate()
        {
            v[k] = next(name)?;
        }
        rows.push(DumpRow {
            tag,
            position: Vec3::new(v[0], v[1], v[2]),
            velocity: Vec3::new(v[3], v[4], v[5]),
            omega: Vec3::new(v[6], v[7], v[8]),
            radius: v[9],
        });
    }
    if rows.len() != n {
        bail!(
            "{}: holds {} particle rows, its header says {n}",
            file.display(),
            rows.len()
        );
    }
    if let Some(r) = rows.iter().find(|r| {
        !(r.position
            .iter()
            .chain(r.velocity.iter())
            .chain(r.omega.iter()))
        .all(|x| x.is_finite())
    }) {
        bail!(
            "LIGGGHTS state {}: particle {} is not finite (x {:?}, v {:?}): the DEM blew up (step too large?)",
            file.display(),
            r.tag,
            r.position,
            r.velocity
        );
    }
    Ok(rows)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dump_parses_and_round_trips() {
        let x = 1.0 / 3.0;
        let text = format!(
            "ITEM: TIMESTEP\n5\nITEM: NUMBER OF ATOMS\n1\nITEM: BOX BOUNDS ff ff ff\n0 1\n0 1\n0 1\n\
             ITEM: ATOMS {DUMP_COLUMNS} \n7 {x:.17e} 0 0 -1 0 0 0 0 2 1.65e-4 \n"
        );
        let rows = parse_dump(&text, Path::new("t")).unwrap();
        assert_eq!(rows.len(), 1);
        assert_eq!(rows[0].tag, 7);
        assert_eq!(rows[0].position.x, x);
        assert_eq!(rows[0].omega.z, 2.0);
        assert!(parse_dump("ITEM: NUMBER OF ATOMS\n2\nITEM: ATOMS id\n", Path::new("t")).is_err());
    }

    #[test]
    fn atomfile_block_has_count_then_rows() {
        let b = atomfile_block([(3u64, 0.1), (9, -2.5e-7)].into_iter());
        assert_eq!(String::from_utf8(b).unwrap(), "2\n3 1e-1\n9 -2.5e-7\n");
    }
}
