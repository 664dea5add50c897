#!/usr/bin/env bash
# The README's test command: installs what is missing, configures, builds and runs the default
# test suite: labels "unit" and "benchmark" (the Table I regression guard, a few seconds); long
# campaigns are opt-in labels. It builds what those tests need (the test binaries, heli-sim and
# heli-replay, the firmware translation unit, the Python package for Debian's /usr/bin/python3 with
# its pytest tests, docs/python.md) and nothing else: the examples and the performance
# instruments of tests/bench are built by .ci/run's "examples and instruments" stage and by the
# scripts that use them.
# Usage: scripts/run_tests.sh [build-dir]
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build}
bash scripts/install_deps.sh --python
cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=Release -DHELICONTROL_BUILD_EXAMPLES=OFF -DHELICONTROL_BUILD_BENCH=OFF \
  -DHELICONTROL_BUILD_PYTHON=ON -DHELICONTROL_PYTHON=/usr/bin/python3
cmake --build "$build" -j "$(nproc)"
ctest --test-dir "$build" -L "unit|benchmark" --output-on-failure -j "$(nproc)"
