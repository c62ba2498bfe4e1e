#!/usr/bin/env python3
"""Before/after table of sealing metrics over seeds (issue 28): two sweep folders of the
same sweep file, one per build. Mean (range) per metric, Welch's t, and each run's verdict.

    studies/fluid-coupling/compare-builds.py BEFORE_SWEEP AFTER_SWEEP
"""
import json, math, sys
from pathlib import Path

METRICS = [
    ("single_phase_pressure_difference_pa", "single-phase pressure difference, kPa", 1e-3),
    ("injected_fracture_volumes_at_first_bridge", "first particle bridge, fracture volumes", 1),
    ("injected_fracture_volumes_at_bridging", "bridging, fracture volumes", 1),
    ("seal_porosity", "seal porosity", 1),
    ("seal_depth_m", "seal depth, mm", 1e3),
    ("final_pressure_difference_pa", "final pressure difference, kPa", 1e-3),
    ("max_pressure_difference_filtered_pa", "filtered maximum, kPa", 1e-3),
    ("final_outlet_flow_m3_s", "final outlet flow, 1e-6 m3/s", 1e6),
    ("collapses", "collapses", 1),
]


def runs(sweep):
    out = []
    for d in sorted((Path(sweep) / "runs").iterdir()):
        s = json.loads((d / "summary.json").read_text())
        out.append((d.name, s))
    return out


def stats(xs):
    n = len(xs)
    m = sum(xs) / n
    v = sum((x - m) ** 2 for x in xs) / (n - 1) if n > 1 else float("nan")
    return m, v, n


def main():
    a, b = runs(sys.argv[1]), runs(sys.argv[2])
    print("| metric | before: mean (range) | after: mean (range) | Welch t |")
    print("|---|---|---|---|")
    sealed = lambda rs: sum(1 for _, s in rs if s.get("sealed"))
    print(f"| sealed | {sealed(a)} of {len(a)} | {sealed(b)} of {len(b)} | |")
    types = lambda rs: ", ".join(sorted(set(s.get("bridge_type", "?") for _, s in rs)))
    print(f"| bridge type | {types(a)} | {types(b)} | |")
    for key, label, scale in METRICS:
        cols = []
        st = []
        for rs in (a, b):
            xs = [s[key] * scale for _, s in rs if isinstance(s.get(key), (int, float))]
            if not xs:
                cols.append("none")
                st.append(None)
                continue
            m, v, n = stats(xs)
            cols.append(f"{m:.4g} ({min(xs):.4g}-{max(xs):.4g})")
            st.append((m, v, n))
        t = ""
        if all(st) and st[0][2] > 1 and st[1][2] > 1:
            se = math.sqrt(st[0][1] / st[0][2] + st[1][1] / st[1][2])
            tiny = 1e-9 * max(abs(st[0][0]), abs(st[1][0]))
            t = f"{(st[1][0] - st[0][0]) / se:+.2f}" if se > tiny else ""
        print(f"| {label} | {cols[0]} | {cols[1]} | {t} |")
    print()
    print("| run | before: sealed, bridge, final kPa | after: sealed, bridge, final kPa, margin over noise |")
    print("|---|---|---|")
    for (n, s), (_, t) in zip(a, b):
        margin = t.get("seal_margin_over_noise")
        print(
            f"| {n} | {s['sealed']}, {s['bridge_type']}, {s['final_pressure_difference_pa'] / 1e3:.1f} | "
            f"{t['sealed']}, {t['bridge_type']}, {t['final_pressure_difference_pa'] / 1e3:.1f}, "
            f"{margin:.1f} |" if margin is not None else
            f"| {n} | {s['sealed']}, {s['bridge_type']}, {s['final_pressure_difference_pa'] / 1e3:.1f} | "
            f"{t['sealed']}, {t['bridge_type']}, {t['final_pressure_difference_pa'] / 1e3:.1f}, none |"
        )


main()
