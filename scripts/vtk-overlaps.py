#!/usr/bin/env python3
"""The largest contact overlaps in a run's particle snapshots, relative to the diameter.

    scripts/vtk-overlaps.py RESULTS_DIR [--every K]

For each `vtk/particles_*.vtp` of the results folder (every K-th; the last one always), prints
the simulated time, the particle count, the largest particle-particle overlap
(r_i + r_j - |x_i - x_j|) / (r_i + r_j) and the largest particle-wall overlap (r - distance) / (2 r)
over the wedge's walls of the folder's case.toml (the two faces, bottom, top and the inlet
channel's faces, as `geometry::walls::wedge_walls`), and the 99.9th percentile of each.
A check of the DEM step (issue 17's step study): a step too large for the contact stiffness
shows as overlaps far above the few 1e-4 of the collision tests.

Standard library only (the snapshots are the VTK XML that `io::vtk` writes: binary, uncompressed,
UInt64 headers).
"""
import argparse, base64, glob, math, os, re, struct, sys, tomllib


def arrays(path):
    text = open(path).read()
    out = {}
    for m in re.finditer(r'<DataArray type="(\w+)"(?: Name="(\w+)")? format="binary" NumberOfComponents="(\d+)">([^<]*)</DataArray>', text):
        kind, name, comps, data = m.group(1), m.group(2) or "Points", int(m.group(3)), m.group(4).strip()
        raw = base64.b64decode(data)
        (nbytes,) = struct.unpack_from("<Q", raw, 0)
        fmt = {"Float64": "d", "UInt64": "Q"}[kind]
        vals = struct.unpack_from("<%d%s" % (nbytes // 8, fmt), raw, 8)
        out.setdefault(name, (comps, vals))
    time = re.search(r'TimeValue[^>]*>([^<]*)<', text)
    return out, (float(time.group(1).split()[0]) if time else math.nan)


def walls(case):
    f = case["fracture"]
    length, height, w_in, w_out = f["length"], f["height"], f["inlet_width"], f["outlet_width"]
    s = (w_out - w_in) / (2 * length)
    half = 0.5 * w_in
    planes = [((0, half, 0), (s, -1, 0)), ((0, -half, 0), (s, 1, 0)),
              ((0, 0, 0), (0, 0, 1)), ((0, 0, height), (0, 0, -1))]
    if f.get("inlet_channel_length", 0) > 0:
        planes += [((0, half, 0), (0, -1, 0)), ((0, -half, 0), (0, 1, 0))]
    unit = []
    for p, n in planes:
        norm = math.sqrt(sum(c * c for c in n))
        unit.append((p, tuple(c / norm for c in n)))
    return unit


def overlaps(snap, planes):
    comps, pts = snap["Points"]
    _, radius = snap["radius"]
    n = len(radius)
    x = [(pts[3 * i], pts[3 * i + 1], pts[3 * i + 2]) for i in range(n)]
    h = 2 * max(radius) if n else 1.0
    grid = {}
    for i, p in enumerate(x):
        grid.setdefault(tuple(int(math.floor(c / h)) for c in p), []).append(i)
    pair = []
    for i, p in enumerate(x):
        key = tuple(int(math.floor(c / h)) for c in p)
        for dx in (-1, 0, 1):
            for dy in (-1, 0, 1):
                for dz in (-1, 0, 1):
                    for j in grid.get((key[0] + dx, key[1] + dy, key[2] + dz), ()):
                        if j <= i:
                            continue
                        q = x[j]
                        d = math.sqrt((p[0] - q[0]) ** 2 + (p[1] - q[1]) ** 2 + (p[2] - q[2]) ** 2)
                        rs = radius[i] + radius[j]
                        if d < rs:
                            pair.append((rs - d) / rs)
    wall = []
    for i, p in enumerate(x):
        best = max(radius[i] - sum((p[k] - o[k]) * nn[k] for k in range(3)) for o, nn in planes)
        if best > 0:
            wall.append(best / (2 * radius[i]))
    return n, pair, wall


def stats(v):
    if not v:
        return 0.0, 0.0
    v = sorted(v)
    return v[-1], v[min(len(v) - 1, int(0.999 * len(v)))]


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("results")
    ap.add_argument("--every", type=int, default=1)
    a = ap.parse_args()
    case_path = os.path.join(a.results, "case.toml")
    try:
        case = tomllib.load(open(case_path, "rb"))
    except OSError as e:
        sys.exit(f"error: {case_path}: {e}")
    files = sorted(glob.glob(os.path.join(a.results, "vtk", "particles_*.vtp")))
    if not files:
        sys.exit(f"error: no vtk/particles_*.vtp in {a.results}")
    chosen = files[:: a.every]
    if files[-1] not in chosen:
        chosen.append(files[-1])
    planes = walls(case)
    print("snapshot particles pair_max pair_p99.9 wall_max wall_p99.9 (overlap / diameter)")
    worst = (0.0, 0.0)
    for f in chosen:
        snap, _ = arrays(f)
        n, pair, wall = overlaps(snap, planes)
        pm, pp = stats(pair)
        wm, wp = stats(wall)
        worst = (max(worst[0], pm), max(worst[1], wm))
        print(f"{os.path.basename(f)} {n} {pm:.3e} {pp:.3e} {wm:.3e} {wp:.3e}")
    print(f"largest: pair {worst[0]:.3e}, wall {worst[1]:.3e}")


if __name__ == "__main__":
    main()
