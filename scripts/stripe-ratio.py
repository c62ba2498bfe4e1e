#!/usr/bin/env python3
"""The grid's imprint on the particles (issue 28): the stripe ratio of run folders.

Each CFD cell along x is cut into 10 bins of equal length; the particle centres of every VTK
snapshot before the run's first particle bridge (upstream of any bridge) are counted in them,
pooled over the cells between --from and --to (mm along the fracture, default all of it) and
over the snapshots of every run given. The stripe ratio is the two bins at the cell faces
(first and last) over the two mid-cell bins: 1 without an imprint, 1.5 when particles bunch
at the faces as they did in the paper's fracture at 0.9 volumes with the cell values
(coupling.fluid_at_particle = "cell"). Its 95 % interval comes from a bootstrap over the
snapshots (2,000 resamples, fixed seed): particles in one snapshot are not independent, the
snapshots nearly are.

    scripts/stripe-ratio.py [--from MM] [--to MM] [--skip-first N] RUN_DIR [RUN_DIR ...]
"""
import argparse, base64, json, random, re, struct, sys, tomllib
from pathlib import Path

BINS = 10


def points(vtp):
    text = vtp.read_text()
    m = re.search(r"<Points><DataArray[^>]*>([^<]*)</DataArray>", text)
    if not m or not m.group(1):
        return []
    raw = base64.b64decode(m.group(1))
    n = struct.unpack("<Q", raw[:8])[0] // 8
    xs = struct.unpack(f"<{n}d", raw[8 : 8 + 8 * n])
    return [xs[i] for i in range(0, n, 3)]


def snapshots(run, skip):
    summary = json.loads((run / "summary.json").read_text())
    case = tomllib.loads((run / "case.toml").read_text())
    length, nx = case["fracture"]["length"], case["mesh"]["nx"]
    end = summary.get("first_bridge_time_s")
    pvd = (run / "vtk" / "particles.pvd").read_text()
    found = re.findall(r'timestep="([^"]+)"[^>]*file="([^"]+)"', pvd)
    out = []
    for t, f in found[skip:]:
        if end is not None and float(t) >= end:
            break
        out.append(points(run / "vtk" / f))
    return length, nx, out


def counts(xs, length, nx, lo, hi):
    c = [0] * BINS
    dx = length / nx
    for x in xs:
        if lo <= x < hi and 0.0 <= x < length:
            f = (x % dx) / dx
            c[min(int(f * BINS), BINS - 1)] += 1
    return c


def ratio(c):
    mid = c[BINS // 2 - 1] + c[BINS // 2]
    return (c[0] + c[-1]) / mid if mid else float("nan")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--from", dest="lo", type=float, default=0.0)
    ap.add_argument("--to", dest="hi", type=float, default=1e9)
    ap.add_argument("--skip-first", type=int, default=1, help="snapshots to skip (t = 0)")
    ap.add_argument("runs", nargs="+")
    a = ap.parse_args()
    per_snapshot = []
    for r in a.runs:
        length, nx, snaps = snapshots(Path(r), a.skip_first)
        for xs in snaps:
            per_snapshot.append(counts(xs, length, nx, a.lo * 1e-3, a.hi * 1e-3))
    per_snapshot = [c for c in per_snapshot if sum(c) > 0]
    if not per_snapshot:
        sys.exit("no particles in the snapshots before the first bridge")
    total = [sum(c[i] for c in per_snapshot) for i in range(BINS)]
    rng = random.Random(1)
    boot = []
    for _ in range(2000):
        pick = [per_snapshot[rng.randrange(len(per_snapshot))] for _ in per_snapshot]
        boot.append(ratio([sum(c[i] for c in pick) for i in range(BINS)]))
    boot.sort()
    lo, hi = boot[int(0.025 * len(boot))], boot[int(0.975 * len(boot)) - 1]
    print(f"snapshots {len(per_snapshot)}, particle counts {sum(total)}")
    print("bins across a cell: " + " ".join(str(n) for n in total))
    print(f"stripe ratio {ratio(total):.3f} (95 % bootstrap interval {lo:.3f}-{hi:.3f})")


main()
