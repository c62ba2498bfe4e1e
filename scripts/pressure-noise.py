#!/usr/bin/env python3
"""The pressure noise before bridging in run folders (issue 28).

For each results folder (or kept folder with timeseries.csv.gz): the raw inlet-outlet
pressure difference from 0.1 fracture volumes to the first particle bridge or closed
cross-section (or to the end where none formed): mean, standard deviation, the standard
deviation about the sliding mean over the filter window (the step-to-step part, the
summary's pressure_noise_before_bridging_pa), that of the sliding mean itself
(pressure_noise_filtered_before_bridging_pa), the share of negative samples and the raw
maximum there, with the single-phase value beside them. Reads folders written before those
summary keys existed.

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


def sliding(t, p, window):
    """Trailing sliding mean over rows with t_i - t_j <= window, as analysis/timeseries.rs."""
    out, j, acc = [], 0, 0.0
    for i in range(len(p)):
        acc += p[i]
        while t[i] - t[j] > window:
            acc -= p[j]
            j += 1
        out.append(acc / (i - j + 1))
    return out


def main():
    print(
        "run | rows | single-phase kPa | mean kPa | std kPa | step-to-step kPa | "
        "filtered std kPa | negative | raw max kPa"
    )
    for arg in sys.argv[1:]:
        run = Path(arg)
        summary = json.loads((run / "summary.json").read_text())
        window = summary.get("filter_window_s", 0.5e-3)
        rs = rows(run)
        t = [float(r["time_s"]) for r in rs]
        p = [float(r["pressure_difference_pa"]) for r in rs]
        filt = sliding(t, p, window)
        # Up to the first particle bridge or closed cross-section, as the summary's
        # pressure_noise_before_bridging_pa.
        end = len(rs)
        for i, r in enumerate(rs):
            bridges = r.get("particle_bridges") or "0"
            if int(r["closed_slices"]) > 0 or int(bridges) > 0:
                end = i
                break
        sel = [i for i in range(end) if float(rs[i]["injected_fracture_volumes"]) >= 0.1]
        if len(sel) < 10:
            print(f"{run.name} | {len(sel)} rows: too few before the first bridge")
            continue
        m, s = stats([p[i] for i in sel])
        _, hf = stats([p[i] - filt[i] for i in sel])
        _, fs = stats([filt[i] for i in sel])
        neg = sum(1 for i in sel if p[i] < 0) / len(sel)
        single = summary.get("single_phase_pressure_difference_pa", float("nan"))
        print(
            f"{run.name} | {len(sel)} | {single / 1e3:.2f} | {m / 1e3:.2f} | {s / 1e3:.2f} | "
            f"{hf / 1e3:.2f} | {fs / 1e3:.2f} | {100 * neg:.0f} % | {max(p[i] for i in sel) / 1e3:.1f}"
        )


main()
