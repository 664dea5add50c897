#!/usr/bin/env bash
# Benchmark protocol version 1 (docs/protocol.md), end to end:
#   fronts: tunes every controller's front on the training flights (heli-sim fronts: 15 points of
#           400 evaluations, about 40 minutes on 2 cores) and writes
#           include/helicontrol/control/protocol_presets.hpp and docs/results/fronts.{json,md};
#   suite:  rebuilds heli-sim with those presets and flies the evaluation suite (heli-sim suite:
#           10 flights x 20 seeds x every preset, a few minutes) into docs/results/suite.{json,md},
#           then the Table I flight on its 20 seeds (scripts/make_results.sh).
# The tuning is deterministic: the same commit gives the same presets. For a batch scheduler,
# `heli-sim fronts --shard i/n` and `heli-sim suite --shard i/n` split the work and `--merge`
# joins it (docs/scenarios.md).
# Usage: scripts/protocol.sh [build-dir] [fronts|suite|all]   (the build is configured with the tests off)
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build-main}
what=${2:-all}
bash scripts/install_deps.sh gnuplot-nox  # the suite's and the fronts' plots
cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=Release -DHELICONTROL_BUILD_TESTS=OFF >/dev/null
mkdir -p docs/results
source scripts/splice.sh
if [ "$what" = fronts ] || [ "$what" = all ]; then
  cmake --build "$build" --target heli-sim -j "$(nproc)"
  start=$SECONDS
  "$build/src/heli-sim" fronts --out out/fronts --write-header include/helicontrol/control/protocol_presets.hpp
  echo "protocol: fronts tuned in $((SECONDS - start)) s on $(nproc) cores"
  cp out/fronts/fronts.json out/fronts/fronts.md docs/results/
  splice docs/results.md fronts docs/results/fronts.md
fi
if [ "$what" = suite ] || [ "$what" = all ]; then
  cmake --build "$build" --target heli-sim -j "$(nproc)"
  start=$SECONDS
  "$build/src/heli-sim" suite --out out/suite
  echo "protocol: suite flown in $((SECONDS - start)) s on $(nproc) cores"
  cp out/suite/suite.json out/suite/suite.md out/suite/suite_fronts.png out/suite/suite_rmse.png docs/results/
  splice docs/results.md suite docs/results/suite.md
  bash scripts/make_results.sh "$build"
fi
