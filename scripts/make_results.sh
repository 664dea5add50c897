#!/usr/bin/env bash
# Regenerates the recorded benchmark result: runs `heli-sim table1` on the built-in Table I
# scenario (seeds 1-20, every preset; docs/protocol.md), copies table1.json, table1.md and the plots to docs/results/, and replaces the table
# between the markers of docs/results.md. The prose of docs/results.md is written by hand and
# must be reread after a change of numbers; tests/benchmark (ctest -L benchmark) guards the record.
# Usage: scripts/make_results.sh [build-dir]
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build-main}
bash scripts/install_deps.sh gnuplot-nox
cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=Release -DHELICONTROL_BUILD_TESTS=OFF
cmake --build "$build" --target heli-sim -j "$(nproc)"
"$build/src/heli-sim" table1 --out out/table1
mkdir -p docs/results
cp out/table1/table1.json out/table1/table1.md docs/results/
cp out/table1/positions.png out/table1/attitudes.png out/table1/inputs.png docs/results/
if [ -f out/table1/fronts.png ]; then cp out/table1/fronts.png docs/results/; fi
source scripts/splice.sh
splice docs/results.md table1 docs/results/table1.md
echo "make_results: docs/results/ and the table in docs/results.md regenerated"
