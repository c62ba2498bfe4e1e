#!/usr/bin/env bash
# Debian's shellcheck, for the tests that check the generated job scripts (job.slurm,
# sweep.slurm) are clean (tests/cli_generate.rs). Idempotent: a second run only checks.
set -euo pipefail
if ! command -v shellcheck >/dev/null; then
    echo "setup-shellcheck: installing shellcheck"
    export DEBIAN_FRONTEND=noninteractive
    apt-get update -q >/dev/null
    apt-get install -y -q --no-install-recommends shellcheck >/dev/null
fi
echo "setup-shellcheck: $(shellcheck --version | sed -n 2p)"
