//! File formats: VTK for ParaView (vtkio), and the results folder of a run.

pub mod results;
pub mod vtk;
