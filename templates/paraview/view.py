# ParaView view of a fracseal results folder: particles as spheres of their diameter coloured by
# speed (viridis, in m/s, the inlet velocity marked in the bar's title; immobile ones grey, as in
# side-view.svg), the fracture walls translucent grey, seen from the side (x along the
# fracture, z up), the fracture filling the frame.
#
#   paraview --script=view.py                  (interactive; run from the results folder)
#   pvbatch view.py --screenshot view.png      (no window; the last time step)
#   pvbatch view.py --screenshot view.png --time 0.01
#
# Debian's ParaView renders through X even with --force-offscreen-rendering (it aborts with
# "bad X server connection" where there is no display): without a DISPLAY this script starts
# a virtual X server (Xvfb, Debian's xvfb package), runs the same command on it, stops it, and
# says so. A ParaView built for EGL or OSMesa needs none.
#
# Written by fracseal into every results folder; it reads the folder it sits in.
import argparse
import os
import shutil
import sys



def ensure_display():
    """Without an X display, render this same command on a virtual one (see the header)."""
    if os.environ.get("DISPLAY") or os.environ.get("FRACSEAL_VIEW_UNDER_XVFB"):
        return
    xvfb = shutil.which("Xvfb")
    if xvfb is None:
        print(
            "view.py: no X display (DISPLAY is not set) and no Xvfb: Debian's ParaView "
            "aborts without one. Install xvfb (apt-get install xvfb) or run "
            "`xvfb-run -a pvbatch view.py ...`; a ParaView built for EGL or OSMesa needs neither.",
            file=sys.stderr,
        )
        return
    import subprocess

    try:
        with open("/proc/self/cmdline", "rb") as f:
            argv = [a.decode() for a in f.read().split(b"\0") if a]
    except OSError:
        argv = ["pvbatch"] + sys.argv
    # Xvfb picks a free display itself and writes its number once it accepts connections
    # (-displayfd): no race with another X server starting beside it, as `xvfb-run -a` has.
    read_end, write_end = os.pipe()
    server = subprocess.Popen(
        [xvfb, "-displayfd", str(write_end), "-noreset", "-nolisten", "tcp",
         "-screen", "0", "1280x1024x24"],
        pass_fds=(write_end,),
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    os.close(write_end)
    number = b""
    with os.fdopen(read_end, "rb") as r:
        while not number.endswith(b"\n"):
            c = r.read(1)
            if not c:
                break
            number += c
    if not number.strip().isdigit():
        server.kill()
        sys.exit("view.py: Xvfb did not start (no display number)")
    print("view.py: no X display; rendering on a virtual one (Xvfb :%s)" % number.decode().strip(),
          file=sys.stderr)
    sys.stderr.flush()
    env = dict(os.environ, DISPLAY=":" + number.decode().strip(), FRACSEAL_VIEW_UNDER_XVFB="1")
    try:
        code = subprocess.call(argv, env=env)
    finally:
        server.terminate()
        server.wait()
    sys.exit(code)


here = os.path.dirname(os.path.abspath(sys.argv[0] if __name__ == "__main__" else __file__))
parser = argparse.ArgumentParser(description="ParaView view of a fracseal results folder")
parser.add_argument("--screenshot", help="write a PNG of the view and exit")
parser.add_argument("--time", type=float, help="the time to show [default: the last]")
parser.add_argument(
    "--size", help="screenshot size WxH in pixels [default: 1600 wide, the fracture's aspect]"
)
args, _ = parser.parse_known_args()
if args.screenshot:
    ensure_display()


def inlet_velocity():
    """The case's inlet.velocity (m/s) from the folder's case.toml; None if unreadable."""
    try:
        import tomllib

        with open(os.path.join(here, "case.toml"), "rb") as f:
            return float(tomllib.load(f)["inlet"]["velocity"])
    except Exception:  # noqa: BLE001 (an older Python, a hand-edited case: no mark)
        return None


from paraview.simple import *  # noqa: E402,F401,F403

INK = [0.08, 0.08, 0.08]
IMMOBILE = [0.43, 0.43, 0.43]  # side-view.svg's grey

particles = PVDReader(FileName=os.path.join(here, "vtk", "particles.pvd"))
walls = XMLPolyDataReader(FileName=[os.path.join(here, "vtk", "walls.vtp")])
view = GetActiveViewOrCreate("RenderView")
# Dark text on white (the default palette writes white text, unreadable on white).
try:
    LoadPalette("WhiteBackground")
except Exception:  # noqa: BLE001 (older ParaView: set by hand below)
    pass
view.Background = [1.0, 1.0, 1.0]
try:
    view.UseColorPaletteForBackground = 0
except AttributeError:
    pass
view.OrientationAxesVisibility = 1
try:
    view.OrientationAxesLabelColor = INK
except AttributeError:
    pass

try:
    times = [float(v) for v in particles.TimestepValues]
except TypeError:
    times = [float(particles.TimestepValues)]
t = args.time if args.time is not None else (times[-1] if times else 0.0)
view.ViewTime = t
GetAnimationScene().AnimationTime = t

# Spheres at true size: glyphs scaled by the diameter array (twice the radius in folders
# written before fracseal wrote a diameter).
particles.UpdatePipeline(t)
has_diameter = "diameter" in particles.PointData.keys()
glyph = Glyph(Input=particles, GlyphType="Sphere")
glyph.ScaleArray = ["POINTS", "diameter" if has_diameter else "radius"]
glyph.ScaleFactor = 1.0 if has_diameter else 2.0
glyph.GlyphMode = "All Points"


def immobile_band(lo, hi):
    """The glyphs whose `immobile` flag lies in [lo, hi]."""
    band = Threshold(Input=glyph)
    band.Scalars = ["POINTS", "immobile"]
    try:
        band.LowerThreshold = lo
        band.UpperThreshold = hi
    except AttributeError:  # ParaView before 5.10
        band.ThresholdRange = [lo, hi]
    return band


# Moving and immobile particles apart (one sphere drawn twice would flicker between colours).
moving = immobile_band(-0.5, 0.5)
gd = Show(moving, view)
ColorBy(gd, ("POINTS", "speed"))
lut = GetColorTransferFunction("speed")
lut.ApplyPreset("Viridis (matplotlib)", True)
gd.SetScalarBarVisibility(view, True)
# From 0 to the fastest particle shown, as side-view.svg's bar.
glyph.UpdatePipeline(t)
speed_range = glyph.PointData["speed"].GetRange() if "speed" in glyph.PointData.keys() else (0, 1)
lut.RescaleTransferFunction(0.0, max(speed_range[1], 1e-9))
try:
    lut.AutomaticRescaleRangeMode = "Never"
except AttributeError:
    pass
bar = GetScalarBar(lut, view)
bar.Title = "particle speed (m/s)"
v_in = inlet_velocity()
bar.ComponentTitle = "" if v_in is None else "(inlet %g m/s)" % v_in
bar.TitleColor = INK
bar.LabelColor = INK
bar.TitleFontSize = 16
bar.LabelFontSize = 14
bar.AutomaticLabelFormat = 0
bar.LabelFormat = "%.3g"
bar.RangeLabelFormat = "%.3g"
bar.WindowLocation = "Any Location"
bar.Orientation = "Vertical"
bar.Position = [0.84, 0.1]
bar.ScalarBarLength = 0.72
bar.ScalarBarThickness = 20

# Immobile particles (the sealing monitor's definition) in grey.
immobile = immobile_band(0.5, 1.5)
idisp = Show(immobile, view)
idisp.ColorArrayName = ["POINTS", ""]
idisp.DiffuseColor = IMMOBILE
idisp.AmbientColor = IMMOBILE

wd = Show(walls, view)
wd.ColorArrayName = ["POINTS", ""]
wd.DiffuseColor = [0.6, 0.6, 0.6]
wd.Opacity = 0.25

# Seen from the side (looking along +y, z up), the walls' box filling the frame left of the
# colour bar.
walls.UpdatePipeline()
x0, x1, y0, y1, z0, z1 = walls.GetDataInformation().GetBounds()
if args.size:
    w, h = (int(v) for v in args.size.lower().split("x"))
else:
    w = 1600
    h = int(min(1400, max(400, 1.1 * 0.8 * w * (z1 - z0) / max(x1 - x0, 1e-12))))
view.ViewSize = [w, h]  # fonts in pixels of the picture, not of a default window
aspect = 0.8 * w / h  # the share of the width left of the bar
# A first render first: paraview.simple resets the camera on a view's first render, which
# would undo the framing below.
view.ViewSize = [w, h]
Render(view)
cx, cz = 0.5 * (x0 + x1), 0.5 * (z0 + z1)
view.CameraPosition = [cx, y0 - 10.0 * (x1 - x0), cz]
# The focus right of the box's centre: the box sits in the frame's left 80 %.
view.CameraFocalPoint = [cx + 0.1 * (x1 - x0) / 0.8, 0.5 * (y0 + y1), cz]
view.CameraViewUp = [0.0, 0.0, 1.0]
view.CameraParallelProjection = 1
view.CameraParallelScale = 1.05 * max(0.5 * (z1 - z0), 0.5 * (x1 - x0) / aspect)
Render(view)

if args.screenshot:
    SaveScreenshot(args.screenshot, view, ImageResolution=[w, h])
    print("view.py: wrote %s (t = %g s)" % (args.screenshot, t))
