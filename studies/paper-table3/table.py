#!/usr/bin/env python3
"""The paper's Table 3 sweeps: fracseal's value (mean and range over seeds) beside the paper's,
point by point, from the kept runs alone.
  python3 studies/paper-table3/table.py studies/paper-table3/viscosity
A sweep folder holds runs/<point>-seed-<n>/{summary.json,case.toml} (kept by
scripts/keep-run.sh) and sweep.json. A run that did not reach the paper's 10 volumes is judged
"provisional" at the volume it reached: the paper's figures are at about 10."""
import json, statistics, sys
from pathlib import Path

# The paper's values (section 4.1, Fig. 7), by viscosity in mPa s.
PAPER = {
    "viscosity": {
        "porosity": {150: 0.461, 100: 0.469, 50: 0.481, 10: 0.489, 1: 0.477, 0.1: 0.475},
        "dp_mpa": {150: 33.0, 0.1: 0.17},
        "outlet_m3_s": {150: 2.50e-5, 0.1: 1.16e-5},
    },
}

def point_value(case, sweep):
    if sweep == "viscosity":
        v = case["fluid"]["viscosity"] * 1e3
        return round(v, 6)
    raise SystemExit(f"no paper values for the sweep {sweep}")

def load_case(path):
    import tomllib
    return tomllib.loads(path.read_text())

def spread(xs, fmt):
    xs = [x for x in xs if x is not None]
    if not xs:
        return "-", None, None
    m = statistics.mean(xs)
    return (fmt(m) + (f" ({fmt(min(xs))}-{fmt(max(xs))})" if len(xs) > 1 else "")), m, (min(xs), max(xs))

def verdict(paper, mean, rng, kind):
    if paper is None or mean is None:
        return "n.a."
    if kind == "porosity":
        return "agrees" if abs(mean - paper) <= 0.01 else f"differs ({mean - paper:+.3f})"
    inside = rng[0] <= paper <= rng[1]
    near = abs(paper - mean) <= 0.2 * abs(mean)
    return "agrees" if inside or near else f"differs (x{mean / paper:.2g})"

sweep_dir = Path(sys.argv[1]).resolve()
sweep = sweep_dir.name
paper = PAPER[sweep]
points = {}
for run in sorted((sweep_dir / "runs").iterdir()):
    s = json.load(open(run / "summary.json"))
    c = load_case(run / "case.toml")
    points.setdefault(point_value(c, sweep), []).append((run.name, s))

print("| point | seeds | volumes reached | sealed | bridging at, volumes | seal zone, mm | porosity (paper) | verdict | pressure difference, MPa (paper) | verdict | outlet flow, m3/s (paper) | verdict | wall time, h |")
print("|---|---|---|---|---|---|---|---|---|---|---|---|---|")
for v in sorted(points):
    runs = points[v]
    ss = [s for _, s in runs]
    vols = [s["injected_fracture_volumes"] for s in ss]
    provisional = min(vols) < 9.99
    por, pm, pr = spread([s.get("seal_porosity") for s in ss], lambda x: f"{x:.3f}")
    dp, dm, dr = spread([s.get("final_pressure_difference_pa", 0) * 1e-6 for s in ss], lambda x: f"{x:.3g}")
    fl, fm, fr = spread([s.get("final_outlet_flow_m3_s") for s in ss], lambda x: f"{x:.3g}")
    br, _, _ = spread([s.get("injected_fracture_volumes_at_bridging") for s in ss], lambda x: f"{x:.2f}")
    zones = [f"{1e3 * (s['seal_depth_m'] - s['seal_length_m']):.1f}-{1e3 * s['seal_depth_m']:.1f}"
             for s in ss if s.get("seal_depth_m") is not None and s.get("seal_length_m") is not None]
    pp = paper["porosity"].get(v)
    pd = paper["dp_mpa"].get(v)
    pf = paper["outlet_m3_s"].get(v)
    tag = f"provisional at {min(vols):.2f}: " if provisional else ""
    wall = sum(s.get("wall_time_s", 0) for s in ss) / len(ss) / 3600
    print(f"| {v:g} mPa s | {len(ss)} | {min(vols):.2f}-{max(vols):.2f} | {sum(bool(s.get('sealed')) for s in ss)}/{len(ss)} | {br} | {', '.join(zones) or '-'} "
          f"| {por} ({pp if pp is not None else '-'}) | {tag}{verdict(pp, pm, pr, 'porosity')} "
          f"| {dp} ({pd if pd is not None else '-'}) | {tag}{verdict(pd, dm, dr, 'dp')} "
          f"| {fl} ({pf if pf is not None else '-'}) | {tag}{verdict(pf, fm, fr, 'flow')} | {wall:.2f} |")
