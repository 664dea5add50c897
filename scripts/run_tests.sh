#!/usr/bin/env bash
# The README's test command: installs what is missing, configures, builds and runs the default
# test suite: labels "unit" and "benchmark" (the Table I regression guard, a few seconds); long
# campaigns are opt-in labels.
# Usage: scripts/run_tests.sh [build-dir]
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build}
bash scripts/install_deps.sh
cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=Release
cmake --build "$build" -j "$(nproc)"
ctest --test-dir "$build" -L "unit|benchmark" --output-on-failure -j "$(nproc)"
