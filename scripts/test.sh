#!/usr/bin/env bash
# The test entry point (README, CI): installs what the tests need, then runs every test.
# Physics tests run in release mode (with debug assertions), so they finish in minutes.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo test --profile release-test --all-targets "$@"
