//! ParaView output with vtkio: particles as a point cloud (.vtp), the fluid mesh as hexahedra
//! (.vtu), and a .pvd collection per series so ParaView animates them.

use super::write_atomic;
use crate::geometry::Mesh;
use crate::Vec3;
use anyhow::{Context, Result};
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

/// A named array of a VTK file: one value or vector per point (particles) or per cell
/// (fluid): float64 scalars or 3-vectors, or unsigned 64-bit integers (ids).
pub enum Array<'a> {
    Scalars(&'a str, Vec<f64>),
    Vectors(&'a str, &'a [Vec3]),
    Ids(&'a str, &'a [u64]),
}

impl Array<'_> {
    fn attribute(self) -> Attribute {
        match self {
            Array::Scalars(name, v) => {
                Attribute::DataArray(DataArray::scalars(name, 1).with_data(v))
            }
            Array::Vectors(name, v) => {
                Attribute::DataArray(DataArray::vectors(name).with_data(flat(v)))
            }
            Array::Ids(name, v) => {
                Attribute::DataArray(DataArray::scalars(name, 1).with_data(v.to_vec()))
            }
        }
    }
}

/// Write `v` as VTK XML through [`write_atomic`] (whole, or the old file left).
fn export(path: &Path, v: Vtk) -> Result<()> {
    let mut bytes = Vec::new();
    v.write_xml(&mut bytes)
        .with_context(|| format!("encoding {}", path.display()))?;
    write_atomic(path, &bytes)
}

/// A point cloud (.vtp): one vertex per position, with per-point arrays.
pub fn write_points(path: &Path, position: &[Vec3], arrays: Vec<Array>) -> Result<()> {
    let n = position.len() as u64;
    let piece = PolyDataPiece {
        points: flat(position).into(),
        verts: Some(VertexNumbers::XML {
            connectivity: (0..n).collect(),
            offsets: (1..=n).collect(),
        }),
        data: Attributes {
            point: arrays.into_iter().map(Array::attribute).collect(),
            cell: vec![],
        },
        ..Default::default()
    };
    export(path, vtk("fracseal particles", DataSet::inline(piece)))
}

/// A surface of quadrilaterals (.vtp): `quads` index `points` counter-clockwise.
pub fn write_quads(path: &Path, points: &[Vec3], quads: &[[u64; 4]]) -> Result<()> {
    let piece = PolyDataPiece {
        points: flat(points).into(),
        polys: Some(VertexNumbers::XML {
            connectivity: quads.iter().flatten().copied().collect(),
            offsets: (1..=quads.len() as u64).map(|q| 4 * q).collect(),
        }),
        ..Default::default()
    };
    export(path, vtk("fracseal walls", DataSet::inline(piece)))
}

/// The mesh's cells as hexahedra (.vtu), with per-cell arrays.
pub fn write_cells(path: &Path, mesh: &Mesh, arrays: Vec<Array>) -> Result<()> {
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
            cell: arrays.into_iter().map(Array::attribute).collect(),
        },
    };
    export(path, vtk("fracseal fluid", DataSet::inline(piece)))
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
    /// A series that goes on from `entries` (a resumed run): the .pvd is rewritten with
    /// them at once, dropping what a later, lost part of the run had added.
    pub fn resume(path: PathBuf, entries: Vec<(f64, String)>) -> Result<Self> {
        let series = PvdSeries { path, entries };
        series.write()?;
        Ok(series)
    }

    /// The (time, file) entries so far.
    pub fn entries(&self) -> &[(f64, String)] {
        &self.entries
    }

    /// Add a file (relative to the .pvd's folder) at time `t`.
    pub fn add(&mut self, t: f64, file: &str) -> Result<()> {
        self.entries.push((t, file.to_string()));
        self.write()
    }

    fn write(&self) -> Result<()> {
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
