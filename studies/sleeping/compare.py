#!/usr/bin/env python3
"""Issue 29: sleeping on against off in a sweep that varies `particles.sleep` over seeds.

For each metric: the mean and the seed standard deviation with sleeping off and on, the
difference of the means, and whether it is under half the off runs' seed standard deviation
(the issue's test of equivalence); the sealed verdicts seed by seed; the share of the
particle-steps spent asleep and the rows skipped.

    python3 studies/sleeping/compare.py SWEEP_DIR [SWEEP_DIR ...]
"""
import csv
import statistics
import sys

METRICS = [
    ("injected_fracture_volumes_at_bridging", "bridging volume", 1.0),
    ("seal_depth_m", "seal depth, mm", 1e3),
    ("seal_porosity", "seal porosity", 1.0),
    ("final_pressure_difference_pa", "final pressure difference, kPa", 1e-3),
    ("max_pressure_difference_filtered_pa", "filtered maximum, kPa", 1e-3),
    ("final_outlet_flow_m3_s", "final outlet flow, 1e-6 m3/s", 1e6),
]


def number(v):
    try:
        x = float(v)
    except (TypeError, ValueError):
        return None
    return None if x != x else x


def compare(folder):
    rows = list(csv.DictReader(open(f"{folder}/sweep.csv")))
    by = {"false": {}, "true": {}}
    for r in rows:
        by[r["particles.sleep"]][r["seed"]] = r
    seeds = sorted(by["false"], key=int)
    print(f"## {folder}: {len(seeds)} seeds")
    print()
    verdicts = [
        (s, by["false"][s]["sealed"], by["true"].get(s, {}).get("sealed")) for s in seeds
    ]
    same = all(a == b for _, a, b in verdicts)
    print("sealed (off / on), seed by seed: " + ", ".join(f"{s}: {a}/{b}" for s, a, b in verdicts)
          + ("  -> the same" if same else "  -> DIFFERENT"))
    asleep = [number(r["particle_steps_asleep_fraction"]) for r in by["true"].values()]
    skipped = [number(r["particle_rows_skipped_fraction"]) for r in by["true"].values()]
    wall = [(number(by["false"][s].get("wall_time_s")), number(by["true"][s].get("wall_time_s"))) for s in seeds]
    print(f"particle-steps asleep: {', '.join(f'{100 * a:.2f} %' for a in asleep if a is not None)}")
    print(f"rows skipped: {', '.join(f'{100 * a:.2f} %' for a in skipped if a is not None)}")
    print(f"wall time off / on: {', '.join(f'{a:.1f}/{b:.1f} s' for a, b in wall if a and b)}")
    print()
    print("| metric | off: mean (sd) | on: mean (sd) | difference of means | under half the sd |")
    print("|---|---|---|---|---|")
    for key, name, scale in METRICS:
        off = [number(by["false"][s][key]) for s in seeds]
        on = [number(by["true"][s].get(key)) for s in seeds if s in by["true"]]
        off = [x * scale for x in off if x is not None]
        on = [x * scale for x in on if x is not None]
        if len(off) < 2 or len(on) < 2:
            print(f"| {name} | {len(off)} values | {len(on)} values | - | - |")
            continue
        mo, mn = statistics.mean(off), statistics.mean(on)
        so, sn = statistics.stdev(off), statistics.stdev(on)
        d = mn - mo
        ok = abs(d) <= 0.5 * so if so > 0 else d == 0
        print(f"| {name} | {mo:.4g} ({so:.2g}) | {mn:.4g} ({sn:.2g}) | {d:+.3g} | {'yes' if ok else 'NO'} |")
    print()


for f in sys.argv[1:]:
    compare(f)
