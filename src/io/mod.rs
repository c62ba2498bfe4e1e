//! File formats, a leaf of the crate: OpenFOAM field files (ASCII and binary) and VTK for
//! ParaView (vtkio). It imports nothing above geometry; what goes into a results folder is
//! decided by `run/`.

pub mod foam;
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
