#!/usr/bin/env bash
# Debian's chromium, for the test that opens a sweep's report.html headless (tests/report.rs,
# `chromium --headless --no-sandbox --dump-dom`). Idempotent: a second run only checks.
set -euo pipefail
if ! command -v chromium >/dev/null; then
    echo "setup-chromium: installing chromium"
    export DEBIAN_FRONTEND=noninteractive
    apt-get update -q >/dev/null
    apt-get install -y -q --no-install-recommends chromium fonts-dejavu-core >/dev/null
fi
echo "setup-chromium: $(chromium --version 2>/dev/null | head -1)"
