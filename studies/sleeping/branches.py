#!/usr/bin/env python3
"""Issue 29: two branches of one run (sleeping on and off from the same checkpoint), compared
at matched injected volumes: pressure difference (filtered over the 0.5 ms window), seal
porosity, sealing zone (start, depth; in cells of the mesh's dx) and outlet flow.

    python3 studies/sleeping/branches.py ON_DIR OFF_DIR [FROM_VOLUME] [STEP]
"""
import csv
import sys

on_dir, off_dir = sys.argv[1], sys.argv[2]
start = float(sys.argv[3]) if len(sys.argv) > 3 else 3.0
step = float(sys.argv[4]) if len(sys.argv) > 4 else 0.1
DX = 0.1 / 50  # the baseline mesh: 50 cells along 0.1 m


def rows(d):
    out = []
    for r in csv.DictReader(open(f"{d}/timeseries.csv")):
        out.append({k: float(v) if v not in ("", "none", "single", "dual", "multiple") else v
                    for k, v in r.items()})
    return out


def at(series, v, key, window=10):
    """Mean of `key` over the `window` rows before the first row at or past volume v."""
    for i, r in enumerate(series):
        if r["injected_fracture_volumes"] >= v:
            vals = [s[key] for s in series[max(0, i - window + 1):i + 1]
                    if isinstance(s[key], float) and s[key] == s[key]]
            return sum(vals) / len(vals) if vals else float("nan")
    return None


a, b = rows(on_dir), rows(off_dir)
end = min(a[-1]["injected_fracture_volumes"], b[-1]["injected_fracture_volumes"])
print(f"on: {on_dir}\noff: {off_dir}\nmatched to {end:.3f} volumes")
print("| volumes | dp on / off, MPa | diff | porosity on / off | zone on / off, mm | zone diff, cells | outlet flow on / off, 1e-5 m3/s | asleep |")
print("|---|---|---|---|---|---|---|---|")
v = start + step
worst = [0.0, 0.0, 0.0]
while v <= end + 1e-9:
    pa, pb = at(a, v, "pressure_difference_pa"), at(b, v, "pressure_difference_pa")
    ea, eb = at(a, v, "seal_porosity", 1), at(b, v, "seal_porosity", 1)
    sa, sb = at(a, v, "seal_start_m", 1), at(b, v, "seal_start_m", 1)
    da, db = at(a, v, "seal_depth_m", 1), at(b, v, "seal_depth_m", 1)
    qa, qb = at(a, v, "outlet_flow_m3_s"), at(b, v, "outlet_flow_m3_s")
    asleep = at(a, v, "particles_asleep", 1)
    zone = max(abs(sa - sb), abs(da - db)) / DX
    rel = pa / pb - 1
    worst = [max(worst[0], abs(rel)), max(worst[1], abs(ea - eb)), max(worst[2], zone)]
    print(f"| {v:.2f} | {pa / 1e6:.3f} / {pb / 1e6:.3f} | {100 * rel:+.2f} % | {ea:.4f} / {eb:.4f} | "
          f"{1e3 * sa:.1f}-{1e3 * da:.1f} / {1e3 * sb:.1f}-{1e3 * db:.1f} | {zone:.1f} | "
          f"{qa / 1e-5:.4f} / {qb / 1e-5:.4f} | {asleep:.0f} |")
    v += step
print(f"largest: pressure difference {100 * worst[0]:.2f} %, porosity {worst[1]:.4f}, zone {worst[2]:.1f} cells")
