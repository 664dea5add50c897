#!/usr/bin/env bash
# The README's main job: installs what is missing, builds, flies DI-ENMPC on the paper's circle and
# on position hold (perturbed plant, wind, gust, sensor noise), and writes logs and plots to out/.
# Until the baselines and the Table I benchmark exist (docs/results.md), these flights are the job.
# Usage: scripts/main_job.sh [build-dir]
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build-main}
bash scripts/install_deps.sh gnuplot-nox
cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=Release -DHELICONTROL_BUILD_TESTS=OFF
cmake --build "$build" -j "$(nproc)"
mkdir -p out
"$build/examples/paper_circle" out/paper_circle.csv paper-fixed 60 10
"$build/examples/position_hold" out/position_hold.csv paper-fixed 40
"$build/examples/open_loop_trim" out/open_loop_trim.csv 20
bash scripts/plot_flight.sh out/paper_circle.csv out/paper_circle.png "DI-ENMPC (paper-fixed), paper circle"
bash scripts/plot_flight.sh out/position_hold.csv out/position_hold.png "DI-ENMPC (paper-fixed), position hold"
bash scripts/plot_flight.sh out/open_loop_trim.csv out/open_loop_trim.png "open loop at the plant trim"
echo "main_job: logs (CSV) and plots (PNG) in out/"
