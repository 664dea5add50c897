#!/usr/bin/env bash
# Benchmark protocol version 3's search (docs/protocol.md, "Tuning, version 3"): builds heli-sim's
# library and the Python package in <build-dir> (Release), then runs scripts/protocol_v3.py with
# Debian's interpreter: `search` (resumes every run from its archive in docs/results/v3/search/,
# evaluating on a Dask LocalCluster of this machine's cores, or on --scheduler ADDRESS), `status`
# (the convergence rule) or `select` (docs/results/v3/search.json). Hours of CPU: never a test.
# Stop a search cleanly between two rounds with `touch docs/results/v3/search/STOP`.
# Usage: scripts/protocol_v3.sh [build-dir] search|status|select [--budget B] [--entries ...]
set -euo pipefail
cd "$(dirname "$0")/.."
build=build-main
if [ $# -gt 0 ] && [ "${1#-}" = "$1" ] && [ "$1" != search ] && [ "$1" != status ] && [ "$1" != select ]; then
  build=$1
  shift
fi
bash scripts/install_deps.sh --python python3-cmaes
cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=Release -DHELICONTROL_BUILD_PYTHON=ON >/dev/null
cmake --build "$build" -j "$(nproc)" --target helicontrol_python >/dev/null
PYTHONPATH="$build/python" exec /usr/bin/python3 scripts/protocol_v3.py "$@"
