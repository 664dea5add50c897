#!/usr/bin/env bash
# Flies every shipped scenario (examples/scenarios/*.json) with one gain set and writes a table of
# the outcomes: RMSe, peak tilt and whether the run diverged (heli-sim run, the scenario's first
# seed). The record for the cascaded PID's first-principles preset is
# docs/results/shipped_scenarios_cascaded-pid.md (docs/baselines.md, "In the benchmark").
# Usage: scripts/fly_shipped_scenarios.sh [build-dir] [controller] [preset]
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build-main}
controller=${2:-cascaded-pid}
preset=${3:-first-principles}
cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=Release -DHELICONTROL_BUILD_TESTS=OFF >/dev/null
cmake --build "$build" --target heli-sim -j "$(nproc)" >/dev/null
out=docs/results/shipped_scenarios_$controller.md
{
  echo "Recorded by \`scripts/fly_shipped_scenarios.sh\` at $(git rev-parse --short HEAD 2>/dev/null || echo unknown):"
  echo "$controller/$preset on every shipped scenario, its first seed."
  echo
  echo "| scenario | RMSe (paper's sum) | peak tilt (rad) | diverged |"
  echo "|---|---|---|---|"
  for f in examples/scenarios/*.json; do
    name=$(basename "$f" .json)
    rc=0
    "$build/src/heli-sim" run --scenario "$f" --controller "$controller" --preset "$preset" --out "out/shipped/$name" \
      >/dev/null 2>"out/shipped_$name.err" || rc=$?
    if [ "$rc" -gt 1 ]; then echo "| $name | refused: $(head -c 200 "out/shipped_$name.err" | tr '\n' ' ') | | |"; continue; fi
    /usr/bin/python3 - "$name" "out/shipped/$name/summary.json" <<'PY'
import json, sys
s = json.load(open(sys.argv[2]))
div = "yes, at %.1f s" % s["divergence_time_s"] if s["diverged"] else "no"
print("| %s | %.4f | %.3f | %s |" % (sys.argv[1], s["rmse_total"], s["peak_tilt_rad"], div))
PY
  done
} > "$out"
cat "$out"
