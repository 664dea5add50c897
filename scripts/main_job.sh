#!/usr/bin/env bash
# The README's main job: installs what is missing, builds, and runs the paper's Table I benchmark
# (`heli-sim table1`: DI-ENMPC, ENMPC+DOB and DOB-CSMC with every preset, 20 paired seeds of
# the perturbed, windy, noisy flight of docs/results.md and docs/protocol.md). Prints the table
# with its intervals; writes out/table1/table1.json, table1.md, the first seed's logs (CSV),
# positions.png, attitudes.png, inputs.png and fronts.png. Then flies the protocol's evaluation suite
# (`heli-sim suite`: every preset on every evaluation flight, 20 paired seeds; out/suite/) and ends
# with the verdict in a few lines (`heli-sim verdict`): per pair of `balanced` presets the wins,
# ties, trades and losses over the suite, and their paired differences on the Table I flight.
# Usage: scripts/main_job.sh [build-dir]
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build-main}
bash scripts/install_deps.sh gnuplot-nox
cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=Release -DHELICONTROL_BUILD_TESTS=OFF
cmake --build "$build" -j "$(nproc)"
"$build/src/heli-sim" table1 --out out/table1
echo "main_job: the table above is in out/table1/table1.md (and .json); plots: out/table1/*.png"
"$build/src/heli-sim" suite --protocol examples/protocol/v1 --out out/suite >/dev/null
echo "main_job: the suite's tables are in out/suite/suite.md (and .json)"
echo
"$build/src/heli-sim" verdict --table1 out/table1/table1.json --suite out/suite/suite.json
