#!/usr/bin/env bash
# Installs LIGGGHTS 3.8.0 from Debian's `liggghts` package, for the `liggghts` particle backend
# and its tests (tests/liggghts_*.rs). Idempotent: does nothing when `liggghts` already runs.
set -euo pipefail

say() { echo "setup-liggghts: $*"; }
fail() { echo "setup-liggghts: ERROR: $*" >&2; exit 1; }

# LIGGGHTS with no input reads stdin; feed it an empty one and look for its banner.
works() {
    command -v liggghts >/dev/null 2>&1 || return 1
    local out
    out=$(cd "${TMPDIR:-/tmp}" && timeout 20 liggghts -log none -echo none </dev/null 2>&1) || true
    grep -q "LIGGGHTS" <<<"$out"
}

if works; then
    say "liggghts already installed: $(command -v liggghts)"
    exit 0
fi

if ! command -v apt-get >/dev/null 2>&1; then
    fail "apt-get not found: install LIGGGHTS 3.8.0 (Debian package 'liggghts') by hand so that 'liggghts' is on PATH"
fi

SUDO=""
if [ "$(id -u)" -ne 0 ]; then
    command -v sudo >/dev/null 2>&1 || fail "not root and no sudo: run this script as root"
    SUDO="sudo"
fi

say "installing Debian's liggghts package (apt-get update; apt-get install -y liggghts)"
$SUDO apt-get update || fail "apt-get update failed (no network or broken sources?)"
DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y liggghts \
    || fail "apt-get install liggghts failed; check 'apt-cache policy liggghts'"

works || fail "liggghts was installed but does not run: try 'liggghts -log none < /dev/null' by hand"
say "liggghts works: $(command -v liggghts)"
