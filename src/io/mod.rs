//! File formats, a leaf of the crate: OpenFOAM field files (ASCII and binary) and VTK for
//! ParaView (vtkio). It imports nothing above geometry; what goes into a results folder is
//! decided by `run/`.

pub mod foam;
pub mod lock;
pub mod vtk;

use anyhow::{anyhow, Context, Result};
use std::io::Write;
use std::path::Path;

/// Write `bytes` to `path` through a hidden temporary file in the same folder (`.NAME.tmp`)
/// and a rename, so a reader sees the old file or the new one, never half a file. No fsync:
/// the exchange files are rewritten every coupling step, and readers are other processes on
/// the same machine.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let name = path
        .file_name()
        .ok_or_else(|| anyhow!("{} is not a file path", path.display()))?;
    let tmp = path.with_file_name(format!(".{}.tmp", name.to_string_lossy()));
    let mut f =
        std::fs::File::create(&tmp).with_context(|| format!("cannot create {}", tmp.display()))?;
    f.write_all(bytes)
        .with_context(|| format!("cannot write {}", tmp.display()))?;
    drop(f);
    std::fs::rename(&tmp, path)
        .with_context(|| format!("cannot rename {} to {}", tmp.display(), path.display()))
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
