#!/usr/bin/env bash
# PNGs of figures and reports as a browser shows them (headless chromium; scripts/setup-chromium.sh
# installs it): each SVG at its own size, each HTML page 1200 px wide and as tall as asked.
#   scripts/screenshots.sh OUT_DIR FILE... [--height PX]
# Used for the before/after pictures of studies/outputs-2/.
set -euo pipefail
out=$1
shift
height=4000
files=()
while [ $# -gt 0 ]; do
    case $1 in
    --height) height=$2; shift 2 ;;
    *) files+=("$1"); shift ;;
    esac
done
mkdir -p "$out"
for f in "${files[@]}"; do
    abs=$(realpath "$f")
    name=$(echo "$f" | tr '/' '_' | sed 's/^[._]*//')
    case $f in
    *.svg)
        w=$(grep -o -m1 '<svg[^>]*width="[0-9]*"' "$f" | grep -o 'width="[0-9]*"' | tr -dc 0-9)
        h=$(grep -o -m1 '<svg[^>]*height="[0-9]*"' "$f" | grep -o 'height="[0-9]*"' | tr -dc 0-9)
        size="${w:-1000},${h:-1000}"
        ;;
    *) size="1200,$height" ;;
    esac
    chromium --headless --no-sandbox --disable-gpu --hide-scrollbars \
        --window-size="$size" --screenshot="$out/${name%.*}.png" "file://$abs" >/dev/null 2>&1
    echo "$out/${name%.*}.png ($size)"
done
