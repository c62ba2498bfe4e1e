//! File formats, a leaf of the crate: OpenFOAM field files (ASCII and binary) and VTK for
//! ParaView (vtkio). It imports nothing above geometry; what goes into a results folder is
//! decided by `run/`.

pub mod foam;
pub mod lock;
pub mod vtk;

use anyhow::{anyhow, Context, Result};
use std::io::Write;
use std::path::Path;
use std::sync::atomic::{AtomicI64, Ordering};
use std::sync::OnceLock;

/// The fault-injection hook of the tests (no root needed for a full disk): with
/// `FRACSEAL_FAULT_DISK_FULL_AFTER=N` in the environment, every write of a result through this
/// module ([`write_atomic`], [`append`], [`Guarded`]) that does not fit in what is left of N
/// bytes for this process fails with ENOSPC, as on a disk that fills up.
pub const FAULT_DISK_FULL_AFTER: &str = "FRACSEAL_FAULT_DISK_FULL_AFTER";

fn budget() -> Option<&'static AtomicI64> {
    static BUDGET: OnceLock<Option<AtomicI64>> = OnceLock::new();
    BUDGET
        .get_or_init(|| {
            std::env::var(FAULT_DISK_FULL_AFTER)
                .ok()
                .and_then(|v| v.parse().ok())
                .map(AtomicI64::new)
        })
        .as_ref()
}

/// Count `n` bytes against the fault hook's budget: ENOSPC where fewer are left (the bytes
/// are not taken: a nearly full disk still takes a small file after a large one failed).
fn charge(n: usize) -> std::io::Result<()> {
    let Some(b) = budget() else {
        return Ok(());
    };
    let n = n as i64;
    b.fetch_update(Ordering::SeqCst, Ordering::SeqCst, |left| {
        (left >= n).then_some(left - n)
    })
    .map(|_| ())
    .map_err(|_| std::io::Error::from_raw_os_error(libc::ENOSPC))
}

/// A writer whose writes go through the fault hook (timeseries.csv, appended row by row).
#[derive(Debug)]
pub struct Guarded<W: Write>(pub W);

impl<W: Write> Write for Guarded<W> {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        charge(buf.len())?;
        self.0.write(buf)
    }
    fn flush(&mut self) -> std::io::Result<()> {
        self.0.flush()
    }
}

/// Append `bytes` to `path` (created if missing): run.log's lines.
pub fn append(path: &Path, bytes: &[u8]) -> Result<()> {
    let mut f = std::fs::OpenOptions::new()
        .create(true)
        .append(true)
        .open(path)
        .with_context(|| format!("cannot open {}", path.display()))?;
    charge(bytes.len())
        .and_then(|()| f.write_all(bytes))
        .with_context(|| format!("cannot write {}", path.display()))
}

/// Write `bytes` to `path` through a hidden temporary file in the same folder (`.NAME.tmp`)
/// and a rename, so a reader sees the old file or the new one, never half a file. No fsync:
/// the exchange files are rewritten every coupling step, and readers are other processes on
/// the same machine.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let name = path
        .file_name()
        .ok_or_else(|| anyhow!("{} is not a file path", path.display()))?;
    let tmp = path.with_file_name(format!(".{}.tmp", name.to_string_lossy()));
    let written = std::fs::File::create(&tmp)
        .and_then(|mut f| {
            charge(bytes.len())?;
            f.write_all(bytes)
        })
        .and_then(|()| std::fs::rename(&tmp, path));
    if let Err(e) = written {
        // No stray temporary file, whatever failed (a full disk leaves a 0-byte one).
        let _ = std::fs::remove_file(&tmp);
        return Err(e).with_context(|| format!("cannot write {}", path.display()));
    }
    Ok(())
}

/// Write `value` as a raw binary image (bincode: exact f64 bits, the order of every array
/// kept) through [`write_atomic`]: a checkpoint's parts.
pub fn write_state<T: serde::Serialize + ?Sized>(path: &Path, value: &T) -> Result<()> {
    let bytes = bincode::serialize(value)
        .with_context(|| format!("encoding the state for {}", path.display()))?;
    write_atomic(path, &bytes)
}

/// Read what [`write_state`] wrote. A truncated or foreign file is an error naming it.
pub fn read_state<T: serde::de::DeserializeOwned>(path: &Path) -> Result<T> {
    let bytes = std::fs::read(path).with_context(|| format!("reading {}", path.display()))?;
    bincode::deserialize(&bytes).with_context(|| {
        format!(
            "{} is not a checkpoint this fracseal can read (truncated, or from another version)",
            path.display()
        )
    })
}
