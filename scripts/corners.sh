#!/usr/bin/env bash
# Regenerates the corner study of docs/di_enmpc.md ("What the box's corners do"): `heli-sim corners`
# flies the protocol's eight training flights on all 16 corners of its box (the protocol's half
# fraction and its complement; tool/corners.hpp), every set told the protocol's latency (1 tick,
# servo lags 0.05 s), and writes docs/robustness/corners.{json,md}. Seconds on 2 cores.
# Usage: scripts/corners.sh [build-dir] [extra heli-sim corners options, e.g. --set ...]
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build-main}
shift || true
cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=Release -DHELICONTROL_BUILD_TESTS=OFF >/dev/null
cmake --build "$build" --target heli-sim -j "$(nproc)"
"$build/src/heli-sim" corners --out out/corners "$@"
mkdir -p docs/robustness
cp out/corners/corners.json docs/robustness/corners.json
{ echo "Recorded by \`scripts/corners.sh\` at $(git rev-parse --short HEAD 2>/dev/null || echo unknown)."; echo
  cat out/corners/corners.md; } > docs/robustness/corners.md
echo "corners: wrote docs/robustness/corners.{json,md}; reread docs/di_enmpc.md"
