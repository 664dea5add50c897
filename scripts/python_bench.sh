#!/usr/bin/env bash
# The Python package's costs (docs/python.md, "Costs"): builds heli-sim and the package in a build
# folder of its own, then runs scripts/python_bench.py with Debian's /usr/bin/python3 and appends
# its output, with the commit, to docs/performance/python_bench.txt.
# Usage: scripts/python_bench.sh [build-dir]
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build-py-bench}
bash scripts/install_deps.sh --python
cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=Release -DHELICONTROL_BUILD_EXAMPLES=OFF -DHELICONTROL_BUILD_BENCH=OFF \
  -DHELICONTROL_BUILD_PYTHON=ON -DHELICONTROL_PYTHON=/usr/bin/python3 >/dev/null
cmake --build "$build" -j "$(nproc)" --target heli-sim helicontrol_python >/dev/null
record=docs/performance/python_bench.txt
{
  echo "command: bash scripts/python_bench.sh    commit: $(git rev-parse --short HEAD)$(git diff --quiet HEAD -- include src python || echo ' (with uncommitted changes)')    $(date -u +%Y-%m-%d)"
  PYTHONPATH="$build/python" /usr/bin/python3 scripts/python_bench.py "$build/src/heli-sim"
  echo
} | tee -a "$record"
