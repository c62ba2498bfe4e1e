//! File formats: OpenFOAM field files (ASCII and binary), VTK for ParaView (vtkio), and the
//! results folder of a run.

pub mod foam;
pub mod results;
pub mod timing;
pub mod vtk;
