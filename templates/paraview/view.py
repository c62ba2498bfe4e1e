# ParaView view of a fracseal results folder, coloured like the paper's snapshots: particles
# as spheres coloured by speed (immobile ones black), the fracture walls translucent grey,
# seen from the side (x along the fracture, z up).
#
#   paraview --script=view.py                  (interactive; run from the results folder)
#   pvbatch view.py --screenshot view.png      (offscreen, the last time step)
#   pvbatch view.py --screenshot view.png --time 0.01
#
# Written by fracseal into every results folder; it reads the folder it sits in.
import argparse
import os
import sys

from paraview.simple import *  # noqa: F401,F403

here = os.path.dirname(os.path.abspath(sys.argv[0] if __name__ == "__main__" else __file__))
parser = argparse.ArgumentParser(description="ParaView view of a fracseal results folder")
parser.add_argument("--screenshot", help="write a PNG of the view and exit")
parser.add_argument("--time", type=float, help="the time to show [default: the last]")
parser.add_argument("--size", default="1600x500", help="screenshot size WxH in pixels")
args, _ = parser.parse_known_args()

particles = PVDReader(FileName=os.path.join(here, "vtk", "particles.pvd"))
walls = XMLPolyDataReader(FileName=[os.path.join(here, "vtk", "walls.vtp")])
view = GetActiveViewOrCreate("RenderView")
view.Background = [1.0, 1.0, 1.0]
try:
    view.UseColorPaletteForBackground = 0
except AttributeError:
    pass
view.OrientationAxesVisibility = 1

try:
    times = [float(v) for v in particles.TimestepValues]
except TypeError:
    times = [float(particles.TimestepValues)]
t = args.time if args.time is not None else (times[-1] if times else 0.0)
view.ViewTime = t
GetAnimationScene().AnimationTime = t

# Spheres at true size: glyphs scaled by the radius array (diameter = 2 r).
glyph = Glyph(Input=particles, GlyphType="Sphere")
glyph.ScaleArray = ["POINTS", "radius"]
glyph.ScaleFactor = 2.0
glyph.GlyphMode = "All Points"
gd = Show(glyph, view)
ColorBy(gd, ("POINTS", "speed"))
lut = GetColorTransferFunction("speed")
lut.ApplyPreset("Jet", True)
gd.SetScalarBarVisibility(view, True)

# Immobile particles (the sealing monitor's definition) drawn over them in black.
immobile = Threshold(Input=glyph)
immobile.Scalars = ["POINTS", "immobile"]
try:
    immobile.LowerThreshold = 0.5
    immobile.UpperThreshold = 1.5
except AttributeError:
    immobile.ThresholdRange = [0.5, 1.5]
idisp = Show(immobile, view)
idisp.ColorArrayName = ['POINTS', '']
idisp.DiffuseColor = [0.0, 0.0, 0.0]
idisp.AmbientColor = [0.0, 0.0, 0.0]

wd = Show(walls, view)
wd.ColorArrayName = ['POINTS', '']
wd.DiffuseColor = [0.6, 0.6, 0.6]
wd.Opacity = 0.25

# Seen from the side: looking along +y, z up.
view.CameraPosition = [0.0, -1.0, 0.0]
view.CameraFocalPoint = [0.0, 0.0, 0.0]
view.CameraViewUp = [0.0, 0.0, 1.0]
view.CameraParallelProjection = 1
view.ResetCamera()
GetActiveCamera().Zoom(1.6)
Render(view)

if args.screenshot:
    w, h = (int(v) for v in args.size.lower().split("x"))
    SaveScreenshot(args.screenshot, view, ImageResolution=[w, h])
