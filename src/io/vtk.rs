//! ParaView output with vtkio: particles as a point cloud (.vtp), the fluid mesh as hexahedra
//! (.vtu), and a .pvd collection per series so ParaView animates them.

use crate::geometry::Mesh;
use crate::particles::ParticleState;
use crate::Vec3;
use anyhow::{Context, Result};
use std::io::Write;
use std::path::{Path, PathBuf};
use vtkio::model::*;

fn flat(v: &[Vec3]) -> Vec<f64> {
    v.iter().flat_map(|p| [p.x, p.y, p.z]).collect()
}

fn vtk(title: &str, data: DataSet) -> Vtk {
    Vtk {
        version: Version::new((1, 0)),
        title: title.into(),
        byte_order: ByteOrder::LittleEndian,
        data,
        file_path: None,
    }
}

/// Particles: points with velocity, speed, angular velocity, radius and id.
pub fn write_particles(path: &Path, p: &ParticleState) -> Result<()> {
    let n = p.len() as u64;
    let piece = PolyDataPiece {
        points: flat(p.position).into(),
        verts: Some(VertexNumbers::XML {
            connectivity: (0..n).collect(),
            offsets: (1..=n).collect(),
        }),
        data: Attributes {
            point: vec![
                Attribute::DataArray(DataArray::vectors("velocity").with_data(flat(p.velocity))),
                Attribute::DataArray(
                    DataArray::scalars("speed", 1)
                        .with_data(p.velocity.iter().map(|v| v.norm()).collect::<Vec<f64>>()),
                ),
                Attribute::DataArray(DataArray::vectors("omega").with_data(flat(p.omega))),
                Attribute::DataArray(DataArray::scalars("radius", 1).with_data(p.radius.to_vec())),
                Attribute::DataArray(DataArray::scalars("id", 1).with_data(p.id.to_vec())),
            ],
            cell: vec![],
        },
        ..Default::default()
    };
    vtk("fracseal particles", DataSet::inline(piece))
        .export(path)
        .with_context(|| format!("writing {}", path.display()))
}

/// Fluid cells: hexahedra with void fraction, velocity and dynamic pressure p_rgh (Pa).
pub fn write_fluid(path: &Path, mesh: &Mesh, eps: &[f64], u: &[Vec3], p: &[f64]) -> Result<()> {
    let (nx, ny) = (mesh.nx, mesh.ny);
    let pt = |i: usize, j: usize, k: usize| (i + (nx + 1) * (j + (ny + 1) * k)) as u64;
    let mut connectivity = Vec::with_capacity(8 * mesh.n_cells());
    for k in 0..mesh.nz {
        for j in 0..ny {
            for i in 0..nx {
                connectivity.extend([
                    pt(i, j, k),
                    pt(i + 1, j, k),
                    pt(i + 1, j + 1, k),
                    pt(i, j + 1, k),
                    pt(i, j, k + 1),
                    pt(i + 1, j, k + 1),
                    pt(i + 1, j + 1, k + 1),
                    pt(i, j + 1, k + 1),
                ]);
            }
        }
    }
    let n = mesh.n_cells() as u64;
    let piece = UnstructuredGridPiece {
        points: flat(&mesh.points).into(),
        cells: Cells {
            cell_verts: VertexNumbers::XML {
                connectivity,
                offsets: (1..=n).map(|c| 8 * c).collect(),
            },
            types: vec![CellType::Hexahedron; mesh.n_cells()],
        },
        data: Attributes {
            point: vec![],
            cell: vec![
                Attribute::DataArray(DataArray::scalars("voidfraction", 1).with_data(eps.to_vec())),
                Attribute::DataArray(DataArray::vectors("U").with_data(flat(u))),
                Attribute::DataArray(DataArray::scalars("p_rgh", 1).with_data(p.to_vec())),
            ],
        },
    };
    vtk("fracseal fluid", DataSet::inline(piece))
        .export(path)
        .with_context(|| format!("writing {}", path.display()))
}

/// A ParaView collection (.pvd) of time steps; rewritten whole (atomically) on each addition,
/// so it is valid at any moment of a run.
pub struct PvdSeries {
    path: PathBuf,
    entries: Vec<(f64, String)>,
}

impl PvdSeries {
    pub fn new(path: PathBuf) -> Self {
        PvdSeries {
            path,
            entries: Vec::new(),
        }
    }
    /// Add a file (relative to the .pvd's folder) at time `t`.
    pub fn add(&mut self, t: f64, file: &str) -> Result<()> {
        self.entries.push((t, file.to_string()));
        let mut s = String::from("<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n  <Collection>\n");
        for (t, f) in &self.entries {
            s.push_str(&format!(
                "    <DataSet timestep=\"{t:e}\" group=\"\" part=\"0\" file=\"{f}\"/>\n"
            ));
        }
        s.push_str("  </Collection>\n</VTKFile>\n");
        write_atomic(&self.path, s.as_bytes())
    }
}

/// Write a file through a temporary sibling and a rename, so readers never see half a file.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let tmp = path.with_extension(format!(
        "{}.tmp",
        path.extension().and_then(|e| e.to_str()).unwrap_or("")
    ));
    let mut f =
        std::fs::File::create(&tmp).with_context(|| format!("creating {}", tmp.display()))?;
    f.write_all(bytes)?;
    f.sync_all().ok();
    std::fs::rename(&tmp, path)
        .with_context(|| format!("renaming {} to {}", tmp.display(), path.display()))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::case::Case;

    #[test]
    fn writes_readable_files() {
        let dir = tempfile::tempdir().unwrap();
        let mesh = Mesh::wedge(&Case::default());
        let n = mesh.n_cells();
        write_fluid(
            &dir.path().join("f.vtu"),
            &mesh,
            &vec![1.0; n],
            &vec![Vec3::x(); n],
            &vec![0.0; n],
        )
        .unwrap();
        let x = vec![Vec3::new(0.01, 0.0, 0.01); 3];
        let st = ParticleState {
            id: &[1, 2, 3],
            position: &x,
            velocity: &x,
            omega: &x,
            radius: &[1e-4; 3],
        };
        write_particles(&dir.path().join("p.vtp"), &st).unwrap();
        let back = Vtk::import(dir.path().join("f.vtu")).unwrap();
        match back.data {
            DataSet::UnstructuredGrid { pieces, .. } => assert_eq!(pieces.len(), 1),
            other => panic!("unexpected {other:?}"),
        }
        Vtk::import(dir.path().join("p.vtp")).unwrap();
        let mut pvd = PvdSeries::new(dir.path().join("s.pvd"));
        pvd.add(0.0, "p.vtp").unwrap();
        assert!(std::fs::read_to_string(dir.path().join("s.pvd"))
            .unwrap()
            .contains("p.vtp"));
    }
}
