#!/bin/sh
# Keep a study run's small outputs in the repository, where they outlive the machine:
#   scripts/keep-run.sh RESULTS_DIR studies/paper-fracture/NAME
# copies summary.json, case.toml, run.log and flow.svg, and gzips the time series and the side
# view (side-view.svgz: 14 MB of circles on the paper's fracture, 1.6 MB gzipped; browsers and
# Inkscape open it as it is). The VTK snapshots and checkpoints stay behind (tens of MB a run).
set -eu
[ $# -eq 2 ] || { echo "usage: scripts/keep-run.sh RESULTS_DIR DEST" >&2; exit 2; }
run=$1 dest=$2
for f in summary.json case.toml run.log timeseries.csv; do
    [ -f "$run/$f" ] || { echo "keep-run: $run/$f is missing: not a fracseal results folder" >&2; exit 1; }
done
if grep -q '"status": *"running"' "$run/summary.json"; then
    echo "keep-run: $run is still running (summary.json says so); stop it first (SIGTERM)" >&2
    exit 1
fi
mkdir -p "$dest"
cp "$run/summary.json" "$run/case.toml" "$run/run.log" "$dest/"
if [ -f "$run/flow.svg" ]; then cp "$run/flow.svg" "$dest/"; fi
if [ -f "$run/side-view.svg" ]; then gzip -9 -n -c "$run/side-view.svg" > "$dest/side-view.svgz"; fi
gzip -9 -n -c "$run/timeseries.csv" > "$dest/timeseries.csv.gz"
echo "kept $run in $dest: $(du -sh "$dest" | cut -f1)"
