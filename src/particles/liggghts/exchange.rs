//! The exchange between fracseal and LIGGGHTS (format documented in the module docs of
//! [`super`]): the per-particle coupling data going in through named pipes (text atomfile
//! blocks), the particle state coming out through another as a binary dump.

use super::process::Process;
use crate::external::Deadline;
use crate::Vec3;
use anyhow::{bail, Context, Result};
use std::ffi::CString;
use std::fs::{File, OpenOptions};
use std::io::{ErrorKind, Read, Write};
use std::os::fd::{AsRawFd, RawFd};
use std::os::unix::fs::OpenOptionsExt;
use std::path::{Path, PathBuf};
use std::time::Duration;

/// The atomfile variables, in the order `next` names them and the pipes are written.
/// K is the drag coefficient, G = K u + F the drag's constant part plus the explicit force:
/// LIGGGHTS applies G - K v, which is K (u - v) + F with four per-atom values instead of seven.
pub const PIPES: [&str; 4] = ["K", "Gx", "Gy", "Gz"];

/// The state dump's named pipe. The `.bin` ending makes LIGGGHTS write it binary.
pub const STATE_PIPE: &str = "state.bin";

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

/// Largest pipe buffer asked for (Linux's default `pipe-max-size` for unprivileged users):
/// a block that fits is written at once, and LIGGGHTS parses it while the next is formatted.
const PIPE_BYTES: libc::c_int = 1 << 20;

/// Grow a pipe's buffer to [`PIPE_BYTES`]; where the system refuses, the default (64 KiB)
/// stays and the writer waits on LIGGGHTS more often, which is slower but equally correct.
fn grow_pipe(f: &File) {
    // SAFETY: fcntl on an open descriptor we own; failure only leaves the size unchanged.
    unsafe {
        libc::fcntl(f.as_raw_fd(), libc::F_SETPIPE_SZ, PIPE_BYTES);
    }
}

/// Wait until one of `fds` is ready for `events`, or `timeout` passes (EINTR counts as a
/// wake-up; the caller re-checks everything anyway).
fn poll_any(fds: &[RawFd], events: libc::c_short, timeout: Duration) {
    let mut p: Vec<libc::pollfd> = fds
        .iter()
        .map(|&fd| libc::pollfd {
            fd,
            events,
            revents: 0,
        })
        .collect();
    let ms = timeout.as_millis().clamp(1, 1000) as libc::c_int;
    // SAFETY: `p` is a valid array of `p.len()` pollfd structs for the duration of the call.
    unsafe {
        libc::poll(p.as_mut_ptr(), p.len() as libc::nfds_t, ms);
    }
}

/// How often a wait on a pipe wakes up to check that LIGGGHTS is alive.
const CHECK_EVERY: Duration = Duration::from_millis(20);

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

    /// Write one block to each pipe (in [`PIPES`] order); `block(i)` makes block `i`, when it
    /// is first needed. LIGGGHTS reads them when it reaches the command that reads them (the
    /// variable definitions, or `next`); all pipes are written round-robin without blocking,
    /// so it does not matter how far it has got, LIGGGHTS parses block `i` while block `i + 1`
    /// is made, and a LIGGGHTS that dies or stalls is noticed. The wait for room in a pipe is
    /// a `poll`, which wakes as soon as LIGGGHTS has read.
    pub fn write_blocks(
        &mut self,
        mut block: impl FnMut(usize) -> Vec<u8>,
        proc: &mut Process,
        timeout: Duration,
    ) -> Result<()> {
        let n = self.paths.len();
        let mut deadline = Deadline::after(timeout);
        let mut blocks: Vec<Option<Vec<u8>>> = vec![None; n];
        let mut done = vec![0usize; n];
        let mut pause = Duration::from_micros(10);
        loop {
            let mut all = true;
            let mut unopened = false;
            let mut waiting: Vec<RawFd> = Vec::new();
            for i in 0..n {
                if blocks[i].as_ref().is_some_and(|b| done[i] == b.len()) {
                    continue;
                }
                all = false;
                if self.files[i].is_none() {
                    match OpenOptions::new()
                        .write(true)
                        .custom_flags(libc::O_NONBLOCK)
                        .open(&self.paths[i])
                    {
                        Ok(f) => {
                            grow_pipe(&f);
                            self.files[i] = Some(f);
                        }
                        // ENXIO: LIGGGHTS has not opened the read end yet.
                        Err(e) if e.raw_os_error() == Some(libc::ENXIO) => {
                            unopened = true;
                            continue;
                        }
                        Err(e) => {
                            return Err(e).with_context(|| {
                                format!("cannot open {}", self.paths[i].display())
                            })
                        }
                    }
                }
                let data = blocks[i].get_or_insert_with(|| block(i));
                let f = self.files[i].as_mut().expect("opened above");
                match f.write(&data[done[i]..]) {
                    Ok(k) => {
                        done[i] += k;
                        if done[i] < data.len() {
                            waiting.push(f.as_raw_fd());
                        }
                    }
                    Err(e) if e.kind() == ErrorKind::WouldBlock => waiting.push(f.as_raw_fd()),
                    Err(e) if e.kind() == ErrorKind::Interrupted => waiting.push(f.as_raw_fd()),
                    Err(e) => {
                        return Err(proc.broken(&format!(
                            "LIGGGHTS stopped reading {}: {e}",
                            self.paths[i].display()
                        )));
                    }
                }
            }
            if all && blocks.iter().all(|b| b.is_some()) {
                return Ok(());
            }
            proc.check()?;
            if deadline.passed() {
                return Err(proc.failure(&format!(
                    "LIGGGHTS did not read the coupling pipes within {:.0} s",
                    timeout.as_secs_f64()
                )));
            }
            if unopened {
                // Only at start-up, while LIGGGHTS works through the variable definitions.
                std::thread::sleep(pause);
                pause = (pause * 2).min(Duration::from_millis(1));
            } else if !waiting.is_empty() {
                poll_any(&waiting, libc::POLLOUT, CHECK_EVERY);
            }
        }
    }
}

/// The state dump's pipe: LIGGGHTS's `write_dump` writes one binary dump into it per
/// coupling step, fracseal reads it as it comes. fracseal holds the read end and a write end
/// of its own, so LIGGGHTS's `fopen` never blocks, and the read end never sees end-of-file
/// (nor a poll hang-up) between dumps: a dump ends where its header says
/// ([`dump_size`]).
pub struct StatePipe {
    path: PathBuf,
    read: File,
    _keep_open: File,
    buf: Vec<u8>,
    chunk: Vec<u8>,
}

impl StatePipe {
    pub fn create(path: &Path) -> Result<StatePipe> {
        make_fifo(path)?;
        let read = OpenOptions::new()
            .read(true)
            .custom_flags(libc::O_NONBLOCK)
            .open(path)
            .with_context(|| format!("cannot open {}", path.display()))?;
        let keep = OpenOptions::new()
            .write(true)
            .custom_flags(libc::O_NONBLOCK)
            .open(path)
            .with_context(|| format!("cannot open {}", path.display()))?;
        grow_pipe(&keep);
        Ok(StatePipe {
            path: path.to_path_buf(),
            read,
            _keep_open: keep,
            buf: Vec::new(),
            chunk: vec![0; 1 << 18],
        })
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Wait for the first bytes of the next dump (the end of LIGGGHTS's run) for at most
    /// `timeout`, watching the process.
    pub fn wait(&mut self, proc: &mut Process, timeout: Duration, what: &str) -> Result<()> {
        self.buf.clear();
        let mut deadline = Deadline::after(timeout);
        while self.buf.is_empty() {
            self.fill(proc)?;
            if !self.buf.is_empty() {
                break;
            }
            if deadline.passed() {
                return Err(proc.failure(&format!(
                    "LIGGGHTS did not {what} within {:.0} s (no state dump in {})",
                    timeout.as_secs_f64(),
                    self.path.display()
                )));
            }
            poll_any(&[self.read.as_raw_fd()], libc::POLLIN, CHECK_EVERY);
        }
        Ok(())
    }

    /// Read the rest of the dump whose first bytes [`StatePipe::wait`] saw, and parse it.
    pub fn finish(&mut self, proc: &mut Process, timeout: Duration) -> Result<Vec<DumpRow>> {
        let mut deadline = Deadline::after(timeout);
        loop {
            if let Some(total) = dump_size(&self.buf) {
                if self.buf.len() > total {
                    // A bad header names itself; otherwise something else wrote here.
                    parse_dump(&self.buf, &self.path)?;
                    bail!(
                        "{}: {} bytes where a dump of {total} was due (a second writer?)",
                        self.path.display(),
                        self.buf.len()
                    );
                }
                if self.buf.len() == total {
                    return parse_dump(&self.buf, &self.path);
                }
            }
            if !self.fill(proc)? {
                if deadline.passed() {
                    return Err(proc.failure(&format!(
                        "LIGGGHTS did not finish writing its state dump within {:.0} s ({} of {} bytes)",
                        timeout.as_secs_f64(),
                        self.buf.len(),
                        dump_size(&self.buf).map_or("?".into(), |n| n.to_string())
                    )));
                }
                poll_any(&[self.read.as_raw_fd()], libc::POLLIN, CHECK_EVERY);
            }
        }
    }

    /// Append what the pipe holds now; false when it held nothing. Checks the process when
    /// the pipe is empty.
    fn fill(&mut self, proc: &mut Process) -> Result<bool> {
        let mut got = false;
        loop {
            match self.read.read(&mut self.chunk) {
                Ok(0) => return Ok(got),
                Ok(k) => {
                    self.buf.extend_from_slice(&self.chunk[..k]);
                    got = true;
                }
                Err(e) if e.kind() == ErrorKind::WouldBlock => {
                    if !got {
                        proc.check()?;
                    }
                    return Ok(got);
                }
                Err(e) if e.kind() == ErrorKind::Interrupted => {}
                Err(e) => {
                    return Err(proc.broken(&format!(
                        "cannot read LIGGGHTS's state dump {}: {e}",
                        self.path.display()
                    )))
                }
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
const NCOLS: usize = 11;

/// Bytes of the binary dump header of an orthogonal box: timestep and atom count (i64),
/// triclinic flag (i32), boundary flags (6 x i32), box bounds (6 x f64), values per atom and
/// chunk count (i32 each).
const HEADER_BYTES: usize = 8 + 8 + 4 + 24 + 48 + 4 + 4;

/// A little cursor over native-endian values (LIGGGHTS `fwrite`s them on this machine).
struct Cursor<'a> {
    b: &'a [u8],
    at: usize,
}

impl Cursor<'_> {
    fn take<const N: usize>(&mut self) -> Option<[u8; N]> {
        let s = self.b.get(self.at..self.at + N)?;
        self.at += N;
        s.try_into().ok()
    }
    fn i32(&mut self) -> Option<i32> {
        self.take().map(i32::from_ne_bytes)
    }
    fn i64(&mut self) -> Option<i64> {
        self.take().map(i64::from_ne_bytes)
    }
}

/// The size in bytes of the binary dump (see [`parse_dump`]) whose header `head` starts
/// with, or `None` while `head` holds less than the header. A nonsensical header gives the
/// header's own size, so a reader stops there and [`parse_dump`] names the problem.
pub fn dump_size(head: &[u8]) -> Option<usize> {
    let mut c = Cursor { b: head, at: 8 };
    let n = c.i64()?;
    c.at = HEADER_BYTES - 8;
    let size_one = c.i32()?;
    let chunks = c.i32()?;
    // Checked: the counts come from the pipe, and a size that overflows is as nonsensical
    // as a negative one.
    let body = usize::try_from(n)
        .ok()
        .filter(|_| size_one > 0 && chunks >= 0)
        .and_then(|n| n.checked_mul(8 * size_one as usize))
        .and_then(|b| b.checked_add(4 * chunks as usize))
        .and_then(|b| b.checked_add(HEADER_BYTES));
    Some(body.unwrap_or(HEADER_BYTES))
}

/// Parse a LIGGGHTS binary `custom` dump (file name ending in `.bin`) of [`DUMP_COLUMNS`]:
/// the header ([`HEADER_BYTES`]), then per writing process an i32 count of doubles and the
/// doubles, row by row; the id comes as a double too. Every value is the double LIGGGHTS
/// holds, bit for bit. Non-finite positions, velocities and spins pass: the driver reports
/// them as a divergence. An id that is not a whole number from 1, an id twice, a radius that
/// is not positive, or counts that do not match the bytes are errors naming the file.
pub fn parse_dump(bytes: &[u8], file: &Path) -> Result<Vec<DumpRow>> {
    let bad = |what: &str| anyhow::anyhow!("{}: {what}", file.display());
    let mut c = Cursor { b: bytes, at: 0 };
    let _step = c.i64().ok_or_else(|| bad("truncated dump header"))?;
    let n = c.i64().ok_or_else(|| bad("truncated dump header"))?;
    let triclinic = c.i32().ok_or_else(|| bad("truncated dump header"))?;
    if triclinic != 0 {
        bail!(
            "{}: triclinic box in the dump, expected an orthogonal one",
            file.display()
        );
    }
    c.at = HEADER_BYTES - 8;
    let size_one = c.i32().ok_or_else(|| bad("truncated dump header"))?;
    let chunks = c.i32().ok_or_else(|| bad("truncated dump header"))?;
    if size_one as usize != NCOLS {
        bail!(
            "{}: {size_one} values per atom, expected {NCOLS} ({DUMP_COLUMNS})",
            file.display()
        );
    }
    if n < 0 || chunks < 0 {
        bail!(
            "{}: bad dump header ({n} atoms, {chunks} chunks)",
            file.display()
        );
    }
    // The header's count against the bytes there, before anything is allocated from it.
    let left = bytes.len() - HEADER_BYTES;
    let n = usize::try_from(n)
        .ok()
        .filter(|n| n.checked_mul(8 * NCOLS).is_some_and(|b| b <= left))
        .ok_or_else(|| {
            bad(&format!(
                "its header says {n} atoms of {NCOLS} values ({:.3e} bytes), {left} bytes follow the header (a truncated or corrupt dump)",
                n as f64 * (8 * NCOLS) as f64
            ))
        })?;
    let mut values: Vec<f64> = Vec::with_capacity(n * NCOLS);
    for _ in 0..chunks {
        let m = c.i32().ok_or_else(|| bad("truncated dump"))?;
        let m = usize::try_from(m).map_err(|_| bad("negative chunk size"))?;
        let raw =
            c.b.get(c.at..c.at + 8 * m)
                .ok_or_else(|| bad("truncated dump"))?;
        c.at += 8 * m;
        values.extend(
            raw.chunks_exact(8)
                .map(|d| f64::from_ne_bytes(d.try_into().expect("8 bytes"))),
        );
    }
    if c.at != bytes.len() {
        bail!(
            "{}: {} bytes after the last chunk",
            file.display(),
            bytes.len() - c.at
        );
    }
    if values.len() != n * NCOLS {
        bail!(
            "{}: holds {} values, its header says {n} atoms of {NCOLS}",
            file.display(),
            values.len()
        );
    }
    let rows: Vec<DumpRow> = values
        .chunks_exact(NCOLS)
        .enumerate()
        .map(|(i, v)| {
            // LIGGGHTS tags are whole numbers from 1; anything else is a corrupt id, not a
            // particle to look up (`as u64` would make NaN or -3 into tag 0).
            let id = v[0];
            if !((1.0..=MAX_TAG).contains(&id) && id.fract() == 0.0) {
                bail!(
                    "{}: atom {} of {n} has the id {id}, not a whole number from 1 to 2^53 (a corrupt dump)",
                    file.display(),
                    i + 1
                );
            }
            if !(v[10] > 0.0 && v[10].is_finite()) {
                bail!(
                    "{}: atom {id} has the radius {}, not a positive number (a corrupt dump)",
                    file.display(),
                    v[10]
                );
            }
            Ok(DumpRow {
                tag: id as u64,
                position: Vec3::new(v[1], v[2], v[3]),
                velocity: Vec3::new(v[4], v[5], v[6]),
                omega: Vec3::new(v[7], v[8], v[9]),
                radius: v[10],
            })
        })
        .collect::<Result<_>>()?;
    // Each tag once: the driver counts the rows to find the particles that left.
    let mut tags: Vec<u64> = rows.iter().map(|r| r.tag).collect();
    tags.sort_unstable();
    if let Some(w) = tags.windows(2).find(|w| w[0] == w[1]) {
        bail!(
            "{}: the atom id {} appears twice (a corrupt dump)",
            file.display(),
            w[0]
        );
    }
    Ok(rows)
}

/// The largest id a double carries exactly.
const MAX_TAG: f64 = 9007199254740992.0;

#[cfg(test)]
mod tests {
    use super::*;

    /// A dump laid out as LIGGGHTS 3.8.0 writes it (checked against a real one).
    fn binary_dump(rows: &[[f64; NCOLS]], chunks: usize) -> Vec<u8> {
        let mut b = Vec::new();
        b.extend(5i64.to_ne_bytes());
        b.extend((rows.len() as i64).to_ne_bytes());
        b.extend(0i32.to_ne_bytes());
        for _ in 0..6 {
            b.extend(1i32.to_ne_bytes());
        }
        for x in [0.0f64, 1.0, 0.0, 1.0, 0.0, 1.0] {
            b.extend(x.to_ne_bytes());
        }
        b.extend((NCOLS as i32).to_ne_bytes());
        b.extend((chunks as i32).to_ne_bytes());
        let per = rows.len().div_ceil(chunks);
        for k in 0..chunks {
            let part = &rows[(k * per).min(rows.len())..((k + 1) * per).min(rows.len())];
            b.extend(((part.len() * NCOLS) as i32).to_ne_bytes());
            for r in part {
                for x in r {
                    b.extend(x.to_ne_bytes());
                }
            }
        }
        b
    }

    #[test]
    fn binary_dump_parses_bit_for_bit() {
        let x = 1.0 / 3.0;
        let rows = [
            [7.0, x, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, 0.0, 2.0, 1.65e-4],
            [9.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1e-300],
        ];
        for chunks in [1, 2] {
            let b = binary_dump(&rows, chunks);
            assert_eq!(dump_size(&b[..HEADER_BYTES]), Some(b.len()));
            assert_eq!(dump_size(&b[..HEADER_BYTES - 1]), None);
            let got = parse_dump(&b, Path::new("t")).unwrap();
            assert_eq!(got.len(), 2);
            assert_eq!(got[0].tag, 7);
            assert_eq!(got[0].position.x.to_bits(), x.to_bits());
            assert_eq!(got[0].omega.z, 2.0);
            assert_eq!(got[1].tag, 9);
            assert_eq!(got[1].radius, 1e-300);
        }
        let b = binary_dump(&rows, 1);
        assert!(
            parse_dump(&b[..b.len() - 1], Path::new("t")).is_err(),
            "truncated"
        );
        let mut long = b.clone();
        long.push(0);
        assert!(parse_dump(&long, Path::new("t")).is_err(), "trailing bytes");
        let mut wrong = b.clone();
        wrong[HEADER_BYTES - 8] = 10; // 10 values per atom
        assert!(parse_dump(&wrong, Path::new("t")).is_err(), "other columns");
    }

    /// Forged counts are errors before anything is allocated from them (10^18 atoms used to
    /// be `Vec::with_capacity(11 * 10^18)`, and `dump_size` overflowed); a corrupt id or
    /// radius is named, not looked up as tag 0.
    #[test]
    fn forged_counts_and_corrupt_rows_are_named() {
        let rows = [[7.0, 0.1, 0.2, 0.3, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1e-4]];
        let b = binary_dump(&rows, 1);
        let p = Path::new("dump.bin");
        for n in [1_000_000_000_000_000_000i64, i64::MAX, 2] {
            let mut f = b.clone();
            f[8..16].copy_from_slice(&n.to_ne_bytes());
            if n != 2 {
                assert_eq!(
                    dump_size(&f),
                    Some(HEADER_BYTES),
                    "{n} atoms overflow the size"
                );
            }
            let e = format!("{:#}", parse_dump(&f, p).unwrap_err());
            assert!(
                e.contains("dump.bin") && e.contains(&format!("says {n} atoms")),
                "{e}"
            );
        }
        for (id, what) in [
            (f64::NAN, "the id NaN"),
            (-3.0, "the id -3"),
            (1.5, "the id 1.5"),
            (0.0, "the id 0"),
        ] {
            let mut r = rows;
            r[0][0] = id;
            let e = format!("{:#}", parse_dump(&binary_dump(&r, 1), p).unwrap_err());
            assert!(e.contains(what), "{e}");
        }
        let mut r = rows;
        r[0][10] = f64::NAN;
        let e = format!("{:#}", parse_dump(&binary_dump(&r, 1), p).unwrap_err());
        assert!(e.contains("radius NaN"), "{e}");
        let twice = [rows[0], rows[0]];
        let e = format!("{:#}", parse_dump(&binary_dump(&twice, 2), p).unwrap_err());
        assert!(e.contains("id 7 appears twice"), "{e}");
    }

    #[test]
    fn atomfile_block_has_count_then_rows() {
        let b = atomfile_block([(3u64, 0.1), (9, -2.5e-7)].into_iter());
        assert_eq!(String::from_utf8(b).unwrap(), "2\n3 1e-1\n9 -2.5e-7\n");
    }
}
