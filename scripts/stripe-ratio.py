#!/usr/bin/env python3
"""The grid's imprint on the particles (issue 28): the stripe ratio of run folders.

Each CFD cell along x is cut into 10 bins of equal length; the particle centres of every VTK
snapshot (but the first, at t = 0) are counted in them, pooled over the whole cells between
--from and --to (mm along the fracture, default all of it) that lie upstream of any bridge at
that moment: upstream of the deepest particle bridge and of the sealing zone's start (the time
series row of the snapshot), less one cell. Pooled over the snapshots of every run given. The
stripe ratio is the two bins at the cell faces (first and last) over the two mid-cell bins:
1 without an imprint, 1.5 where particles bunched at the faces in the paper's fracture at 0.9
volumes. Its 95 % interval comes from a bootstrap over the snapshots (2,000 resamples, fixed
seed): particles in one snapshot are not independent, the snapshots nearly are.

    scripts/stripe-ratio.py [--from MM] [--to MM] [--times T0 T1] RUN_DIR [RUN_DIR ...]

--times keeps the snapshots with T0 <= t <= T1 (s), to compare runs at the same stage.
"""
import csv
import argparse, base64, json, random, re, struct, sys, tomllib, math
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


def snapshots(run, lo, hi, times):
    """(cell length, [(x centres, upper limit)]) of the snapshots after t = 0."""
    case = tomllib.loads((run / "case.toml").read_text())
    length, nx = case["fracture"]["length"], case["mesh"]["nx"]
    dx = length / nx
    with open(run / "timeseries.csv") as f:
        rows = [(float(r["time_s"]), r) for r in csv.DictReader(f)]
    pvd = (run / "vtk" / "particles.pvd").read_text()
    out = []
    for t, name in re.findall(r'timestep="([^"]+)"[^>]*file="([^"]+)"', pvd)[1:]:
        t = float(t)
        if not times[0] - 1e-12 <= t <= times[1] + 1e-12:
            continue
        row = None
        for rt, r in rows:
            if rt > t + 1e-12:
                break
            row = r
        limit = min(hi, length)
        if row is not None:
            for key in ("seal_start_m", "deepest_bridge_m"):
                v = row.get(key)
                if v not in (None, "", "NaN") and not math.isnan(float(v)):
                    limit = min(limit, float(v) - dx)
        # Whole cells only, so every bin spans the same cells.
        limit = math.floor(limit / dx + 1e-9) * dx
        start = math.ceil(lo / dx - 1e-9) * dx
        if limit > start:
            out.append((points(run / "vtk" / name), start, limit, dx))
    return out


def counts(xs, start, limit, dx):
    c = [0] * BINS
    for x in xs:
        if start <= x < limit:
            f = (x - start) / dx % 1.0
            c[min(int(f * BINS), BINS - 1)] += 1
    return c


def ratio(c):
    mid = c[BINS // 2 - 1] + c[BINS // 2]
    return (c[0] + c[-1]) / mid if mid else float("nan")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--from", dest="lo", type=float, default=0.0)
    ap.add_argument("--to", dest="hi", type=float, default=1e9)
    ap.add_argument("--times", nargs=2, type=float, default=[0.0, math.inf])
    ap.add_argument("runs", nargs="+")
    a = ap.parse_args()
    per_snapshot = []
    for r in a.runs:
        for xs, start, limit, dx in snapshots(Path(r), a.lo * 1e-3, a.hi * 1e-3, a.times):
            per_snapshot.append(counts(xs, start, limit, dx))
    per_snapshot = [c for c in per_snapshot if sum(c) > 0]
    if not per_snapshot:
        sys.exit("no particles upstream of the bridges in the snapshots")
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
