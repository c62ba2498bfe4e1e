#!/usr/bin/env bash
# Benchmark of `fracseal check`'s wall-time estimate out of the box (no saved cost model, so
# check measures a few seconds itself): for the CI case, the quick case and the paper's
# fracture to 0.9 fracture volumes (its 10 volumes take hours), the printed range and the
# measured wall time of the run, on THREADS threads. Prints a table; BENCHMARKS.md
# "Estimates" records it with the machine. Not a test: timings on a shared machine are noisy.
#   scripts/bench-estimate.sh [THREADS] [FRACSEAL]   (default 1, target/release/fracseal)
set -euo pipefail
threads=${1:-1}
bin=${2:-target/release/fracseal}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
export FRACSEAL_COST_MODEL="$work/no-model.json"
printf '%-34s %10s %10s %10s %s\n' case low_s high_s measured_s inside
for spec in "cases/wedge-ci.toml" "cases/wedge-quick.toml" "cases/wedge-baseline.toml time.fracture_volumes=0.9"; do
    read -r case set <<<"$spec"
    args=()
    [ -n "${set:-}" ] && args=(--set "$set")
    est=$("$bin" check "$case" "${args[@]}" --threads "$threads" --json 2>/dev/null |
        python3 -c 'import json,sys; e=json.load(sys.stdin)["estimate"]; print(e["low_s"], e["high_s"])')
    read -r low high <<<"$est"
    out="$work/run-$(basename "$case" .toml)"
    "$bin" run "$case" "${args[@]}" --threads "$threads" --out "$out" --quiet >/dev/null
    measured=$(python3 -c 'import json,sys; print(json.load(open(sys.argv[1]))["wall_time_s"])' "$out/summary.json")
    inside=$(python3 -c 'import sys; l,h,m=map(float,sys.argv[1:]); print("yes" if l<=m<=h else "NO")' "$low" "$high" "$measured")
    printf '%-34s %10.0f %10.0f %10.0f %s\n' "$(basename "$case")${set:+ $set}" "$low" "$high" "$measured" "$inside"
done
