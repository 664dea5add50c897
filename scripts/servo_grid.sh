#!/usr/bin/env bash
# Regenerates the grid that chose DI-ENMPC's servo-inversion presets (docs/di_enmpc.md, "The servos
# in the inversion"): scripts/servo_inversion_grid.py over `heli-sim corners` on the protocol's
# training runs; writes docs/robustness/servo_grid.{tsv,md}. About 5 minutes on 2 cores.
# Usage: scripts/servo_grid.sh [build-dir]   (configured with the tests off)
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build-main}
cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=Release -DHELICONTROL_BUILD_TESTS=OFF >/dev/null
cmake --build "$build" --target heli-sim -j "$(nproc)"
mkdir -p docs/robustness
/usr/bin/python3 scripts/servo_inversion_grid.py "$build/src/heli-sim" out/servo_grid
{ echo; echo "Recorded by \`scripts/servo_grid.sh\` at $(git rev-parse --short HEAD 2>/dev/null || echo unknown)."; } >> docs/robustness/servo_grid.md
