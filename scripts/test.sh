#!/usr/bin/env bash
# The test entry point (README.md's test command, CI): installs what the tests need, then runs every test.
#  1. scripts/setup-openfoam.sh: Debian's OpenFOAM, its headers, and the project's solver
#     (cached: a second run takes a fraction of a second);
#     scripts/setup-liggghts.sh: Debian's LIGGGHTS 3.8.0;
#     scripts/setup-paraview.sh: Debian's VTK and ParaView (the output readers and view.py tests);
#     scripts/setup-slurm.sh: Debian's slurm-wlm and munge as a one-node cluster on this machine,
#     daemons started (tests/slurm.rs submits jobs to it and stops the daemons when it ends);
#     scripts/setup-chromium.sh: Debian's chromium (the sweep report's headless browser test);
#     scripts/setup-shellcheck.sh: Debian's shellcheck (the generated job scripts are checked clean);
#  2. cargo test in release mode with debug assertions (physics tests need the speed).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup-openfoam.sh
scripts/setup-liggghts.sh
scripts/setup-paraview.sh
scripts/setup-slurm.sh
scripts/setup-chromium.sh
scripts/setup-shellcheck.sh
cargo test --profile release-test --all-targets "$@"
