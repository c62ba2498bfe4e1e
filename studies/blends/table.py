#!/usr/bin/env python3
"""The blend study's table: per point, the sealing measured (points.csv, the runs' summaries)
beside the sizing rules' verdicts (`fracseal check --json` on the point's case).
  python3 studies/blends/table.py SWEEP_DIR [FRACSEAL]
SWEEP_DIR holds points.csv and runs/<run>/{summary.json,case.toml} (a sweep folder, or the
kept one in studies/blends/)."""
import csv, json, subprocess, sys, statistics
from pathlib import Path

sweep = Path(sys.argv[1])
fracseal = sys.argv[2] if len(sys.argv) > 2 else "fracseal"
rows = list(csv.DictReader(open(sweep / "points.csv")))
runs = sorted(p for p in (sweep / "runs").iterdir() if (p / "summary.json").exists())
short = {"1/3 rule (Abrams 1977)": "1/3", "1/2-2/3 rule (Luo and Luo 1992)": "1/2-2/3",
         "D90 rule (Hands et al. 1998)": "D90", "ideal packing (Dick et al. 2000)": "ideal"}
print("| point | sealed | seal depth, mm | max dp filtered, MPa | injected D10 / D50 / D90, mm | first bridges' d, mm | rules met at the inlet | at the outlet | 1/2-2/3 rule's place, mm |")
print("|---|---|---|---|---|---|---|---|---|")
for r in rows:
    name = r["point"]
    mine = [p for p in runs if p.name.startswith(name + "-seed-")]
    s = [json.load(open(p / "summary.json")) for p in mine]
    def mean(k, scale=1.0):
        v = [x[k] for x in s if x.get(k) is not None]
        return f"{scale * statistics.mean(v):.3g}" if v else "-"
    check = json.loads(subprocess.run([fracseal, "check", str(mine[0] / "case.toml"), "--json", "--no-estimate"],
                                      capture_output=True, text=True, check=True).stdout)
    met = {"inlet": [], "outlet": []}
    for v in check["sizing_rules"]:
        if v["met"]:
            met[v["at"]].append(short[v["rule"]])
    place = [p for p in check["sizing_rule_places"] if p["rule"].startswith("1/2-2/3")][0]
    where = "-" if place["x_m"] is None else f"{1e3 * place['x_m'][0]:.1f}-{1e3 * place['x_m'][1]:.1f}"
    depths = [x["seal_depth_m"] for x in s if x.get("seal_depth_m") is not None]
    depth = "-" if not depths else f"{1e3 * statistics.mean(depths):.1f}"
    print(f"| {name} | {r['sealed']}/{r['complete']} | {depth} | {mean('max_pressure_difference_filtered_pa', 1e-6)} | "
          f"{mean('injected_d10_m', 1e3)} / {mean('injected_d50_m', 1e3)} / {mean('injected_d90_m', 1e3)} | "
          f"{mean('first_bridge_diameter_m', 1e3)} | {', '.join(met['inlet']) or 'none'} | {', '.join(met['outlet']) or 'none'} | {where} |")
