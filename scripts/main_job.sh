#!/usr/bin/env bash
# The README's main job: installs what is missing, builds, flies, and writes logs and plots to out/.
# Usage: scripts/main_job.sh [build-dir]
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build-main}
bash scripts/install_deps.sh gnuplot-nox
cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=Release -DHELICONTROL_BUILD_TESTS=OFF
cmake --build "$build" -j "$(nproc)"
mkdir -p out
"$build/examples/open_loop_trim" out/open_loop_trim.csv 20
bash scripts/plot_flight.sh out/open_loop_trim.csv out/open_loop_trim.png "open loop at the plant trim, light turbulence"
echo "main_job: logs and plots in out/"
