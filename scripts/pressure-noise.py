#!/usr/bin/env python3
"""The pressure noise before bridging in run folders (issue 28).

For each results folder (or kept folder with timeseries.csv.gz): the raw inlet-outlet
pressure difference from 0.1 fracture volumes to the first particle bridge (or to the end
where none formed): mean, standard deviation, share of negative samples, the standard
deviation of its sliding mean over the sealing metrics' filter window, and the single-phase
value beside them.

    scripts/pressure-noise.py RUN_DIR [RUN_DIR ...]
"""
import csv, gzip, json, math, sys
from pathlib import Path


def rows(run):
    for name, opener in (("timeseries.csv", open), ("timeseries.csv.gz", gzip.open)):
        p = run / name
        if p.exists():
            with opener(p, "rt") as f:
                return list(csv.DictReader(f))
    sys.exit(f"{run}: no timeseries.csv(.gz)")


def stats(xs):
    n = len(xs)
    m = sum(xs) / n
    s = math.sqrt(sum((x - m) ** 2 for x in xs) / (n - 1)) if n > 1 else float("nan")
    return m, s


def main():
    print("run | rows | single-phase kPa | mean kPa | std kPa | negative | filtered std kPa | raw max kPa")
    for arg in sys.argv[1:]:
        run = Path(arg)
        summary = json.loads((run / "summary.json").read_text())
        end = summary.get("injected_fracture_volumes_at_first_bridge") or math.inf
        window = summary.get("filter_window_s", 0.5e-3)
        sel = [r for r in rows(run) if 0.1 <= float(r["injected_fracture_volumes"]) <= end]
        if len(sel) < 3:
            print(f"{run.name} | {len(sel)} rows: too few before the first bridge")
            continue
        t = [float(r["time_s"]) for r in sel]
        p = [float(r["pressure_difference_pa"]) for r in sel]
        m, s = stats(p)
        # Trailing sliding mean over the filter window, as analysis/timeseries.rs.
        filt, j, acc = [], 0, 0.0
        for i in range(len(p)):
            acc += p[i]
            while t[i] - t[j] >= window - 1e-12:
                acc -= p[j]
                j += 1
            filt.append(acc / (i - j + 1))
        _, fs = stats(filt[len(filt) // 10:])
        neg = sum(1 for x in p if x < 0) / len(p)
        single = summary.get("single_phase_pressure_difference_pa", float("nan"))
        print(
            f"{run.name} | {len(p)} | {single / 1e3:.2f} | {m / 1e3:.2f} | {s / 1e3:.2f} | "
            f"{100 * neg:.0f} % | {fs / 1e3:.2f} | {max(p) / 1e3:.1f}"
        )


main()
