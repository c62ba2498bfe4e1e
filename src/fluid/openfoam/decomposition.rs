//! A decomposed case (`external.openfoam_processes` > 1): decomposePar's cell addressing,
//! which maps each processor's cells to the native cells.

use crate::io::foam;
use anyhow::{bail, Result};
use std::path::{Path, PathBuf};

/// A decomposed case's cell addressing (decomposePar's
/// `processorK/constant/polyMesh/cellProcAddressing`): for each processor K, the native
/// (global) cell of each of its cells, in its own order.
#[derive(Debug, Clone, PartialEq)]
pub struct Decomposition {
    pub cells: Vec<Vec<usize>>,
}

impl Decomposition {
    /// Read the addressing of `processors` processors of the case `dir`: together they must
    /// hold each of the `n_cells` cells exactly once.
    pub fn read(dir: &Path, processors: usize, n_cells: usize) -> Result<Decomposition> {
        let mut seen = vec![false; n_cells];
        let mut cells = Vec::with_capacity(processors);
        for k in 0..processors {
            let path = processor_dir(dir, k).join("constant/polyMesh/cellProcAddressing");
            let list = foam::read_label_list(&path)?;
            let mut local = Vec::with_capacity(list.len());
            for c in list {
                let ok = usize::try_from(c).ok().filter(|&c| c < n_cells);
                let Some(c) = ok.filter(|&c| !std::mem::replace(&mut seen[c], true)) else {
                    bail!(
                        "{}: cell {c} is not a cell of the {n_cells}-cell mesh or is held twice",
                        path.display()
                    );
                };
                local.push(c);
            }
            cells.push(local);
        }
        if let Some(c) = seen.iter().position(|s| !s) {
            bail!(
                "the decomposition of {} into {processors} processors leaves cell {c} out",
                dir.display()
            );
        }
        Ok(Decomposition { cells })
    }

    /// Processor `k`'s values of the global list `global`.
    pub(super) fn local<T: Copy>(&self, k: usize, global: &[T]) -> Vec<T> {
        self.cells[k].iter().map(|&c| global[c]).collect()
    }

    /// Put processor `k`'s values `local` into the global list `global`.
    pub(super) fn put<T: Copy>(&self, k: usize, local: &[T], global: &mut [T]) {
        for (&c, v) in self.cells[k].iter().zip(local) {
            global[c] = *v;
        }
    }
}

/// `<case>/processorK`.
pub fn processor_dir(dir: &Path, k: usize) -> PathBuf {
    dir.join(format!("processor{k}"))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn write_addressing(dir: &Path, k: usize, cells: &[i32]) {
        let folder = processor_dir(dir, k).join("constant/polyMesh");
        std::fs::create_dir_all(&folder).unwrap();
        let list: Vec<String> = cells.iter().map(|c| c.to_string()).collect();
        let text = format!(
            "FoamFile {{ version 2.0; format ascii; class labelList; object cellProcAddressing; }}\n{}\n(\n{}\n)\n",
            cells.len(),
            list.join("\n")
        );
        std::fs::write(folder.join("cellProcAddressing"), text).unwrap();
    }

    #[test]
    fn addressing_maps_each_processor_to_native_cells() {
        let dir = tempfile::tempdir().unwrap();
        write_addressing(dir.path(), 0, &[0, 1, 5]);
        write_addressing(dir.path(), 1, &[2, 3, 4]);
        let d = Decomposition::read(dir.path(), 2, 6).unwrap();
        assert_eq!(d.cells, vec![vec![0, 1, 5], vec![2, 3, 4]]);
        let global: Vec<f64> = (0..6).map(|c| c as f64 * 10.0).collect();
        assert_eq!(d.local(0, &global), vec![0.0, 10.0, 50.0]);
        let mut back = vec![0.0; 6];
        for k in 0..2 {
            let local = d.local(k, &global);
            d.put(k, &local, &mut back);
        }
        assert_eq!(back, global);
        // A cell held twice, a cell out of the mesh, a cell left out: refused.
        write_addressing(dir.path(), 1, &[2, 3, 5]);
        let e = format!("{:#}", Decomposition::read(dir.path(), 2, 6).unwrap_err());
        assert!(e.contains("cell 5") && e.contains("held twice"), "{e}");
        write_addressing(dir.path(), 1, &[2, 3, 6]);
        let e = format!("{:#}", Decomposition::read(dir.path(), 2, 6).unwrap_err());
        assert!(e.contains("cell 6"), "{e}");
        write_addressing(dir.path(), 1, &[2, 3]);
        let e = format!("{:#}", Decomposition::read(dir.path(), 2, 6).unwrap_err());
        assert!(e.contains("leaves cell 4 out"), "{e}");
        let e = format!("{:#}", Decomposition::read(dir.path(), 3, 6).unwrap_err());
        assert!(e.contains("processor2"), "{e}");
    }
}
