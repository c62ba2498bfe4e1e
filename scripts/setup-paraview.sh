#!/usr/bin/env bash
# Debian's VTK (python3-vtk9) and ParaView (pvbatch, python3-paraview) for the tests that load
# every output with VTK's own readers and render the results folder's view.py offscreen
# (under xvfb: Debian's ParaView renders through X). Idempotent: a second run only checks.
set -euo pipefail
need=()
/usr/bin/python3 -c "import vtk" 2>/dev/null || need+=(python3-vtk9)
command -v pvbatch >/dev/null || need+=(paraview)
/usr/bin/python3 -c "import paraview.simple" 2>/dev/null || need+=(python3-paraview)
command -v xvfb-run >/dev/null || need+=(xvfb xauth)
if [ ${#need[@]} -gt 0 ]; then
    echo "setup-paraview: installing ${need[*]}"
    export DEBIAN_FRONTEND=noninteractive
    apt-get update -q >/dev/null
    apt-get install -y -q "${need[@]}" >/dev/null
fi
/usr/bin/python3 -c "import vtk; print('setup-paraview: VTK', vtk.vtkVersion.GetVTKVersion())"
echo "setup-paraview: $(pvbatch --version 2>/dev/null | head -1)"
