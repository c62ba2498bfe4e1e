#!/usr/bin/env python3
"""Runs of the paper's fracture side by side at the same injected volumes (issue 28): the
filtered pressure difference (0.5 ms trailing mean), the inflow, the closed slices, the
immobile particles and the sealing zone at each volume, with the bridging events.

    studies/fluid-coupling/paper-at-volumes.py RUN [RUN ...] [--at 0.5,1,1.5,2]
"""
import csv, gzip, sys
from pathlib import Path


def rows(run):
    for name, opener in (("timeseries.csv", open), ("timeseries.csv.gz", gzip.open)):
        p = Path(run) / name
        if p.exists():
            with opener(p, "rt") as f:
                return list(csv.DictReader(f))
    sys.exit(f"{run}: no time series")


def main():
    args = sys.argv[1:]
    at = [0.5, 1.0, 1.25, 1.5, 2.0, 2.5, 3.0]
    if "--at" in args:
        i = args.index("--at")
        at = [float(v) for v in args[i + 1].split(",")]
        del args[i : i + 2]
    for run in args:
        rs = rows(run)
        t = [float(r["time_s"]) for r in rs]
        v = [float(r["injected_fracture_volumes"]) for r in rs]
        p = [float(r["pressure_difference_pa"]) for r in rs]
        first = next((v[i] for i, r in enumerate(rs) if r.get("particle_bridges") not in (None, "", "0")), None)
        closed = next((v[i] for i, r in enumerate(rs) if int(r["closed_slices"]) > 0), None)
        print(f"{Path(run).name}: first particle bridge {first and round(first, 3)}, first closed "
              f"slice {closed and round(closed, 3)}, to {v[-1]:.3f} volumes")
        for a in at:
            k = next((i for i, x in enumerate(v) if x >= a), None)
            if k is None:
                continue
            win = [p[j] for j in range(k + 1) if t[k] - t[j] <= 0.5e-3]
            r = rs[k]
            zone = ""
            if r["seal_start_m"] not in ("NaN", ""):
                zone = f", zone {1e3 * float(r['seal_start_m']):.1f}-{1e3 * float(r['seal_depth_m']):.1f} mm, porosity {float(r['seal_porosity']):.3f}"
            print(f"  {a:4.2f} volumes: filtered dp {sum(win) / len(win) / 1e3:8.1f} kPa, inflow "
                  f"{float(r['inlet_flow_m3_s']):.3e} m3/s, closed slices {r['closed_slices']}, "
                  f"immobile {r['immobile_in_fracture']}{zone}")


main()
