#!/usr/bin/env bash
# The measurements behind protocol version 3's reasons (docs/protocol.md, "Version 3"): every
# preset of protocol v1's fronts evaluated on the training objective at w = 0.1 (is `balanced`
# the best of its own controller's points at its own weight?), and, from v1's tuning record
# docs/results/fronts.json, how far each search was still falling over its last quarter.
# Writes docs/results/v3/reasons.txt. About 10 s on 2 cores.
# Usage: scripts/protocol_v3_reasons.sh [build-dir]
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build-main}
out=docs/results/v3/reasons.txt
mkdir -p "$(dirname "$out")"
cmake --build "$build" -j "$(nproc)" --target heli-sim >/dev/null
sets=()
for c in di-enmpc enmpc dob-csmc; do
  for p in balanced front-0 front-0.03 front-0.3 front-1; do sets+=("$c/$p"); done
done
{
  echo "# protocol v1's front presets on the training objective at w = 0.1 (heli-sim objective --weight 0.1)"
  echo "# commit: $(git rev-parse --short HEAD)"
  "$build/src/heli-sim" objective --weight 0.1 --threads "$(nproc)" --set "${sets[@]}" | sed 's/; 1 evaluations.*//'
  echo
  echo "# v1's searches (docs/results/fronts.json): best J after 3/4 of the budget and at its end"
  /usr/bin/python3 - <<'PY'
import json
rec = json.load(open("docs/results/fronts.json"))
for p in rec["points"]:
    h, best = [], float("inf")
    for J in p["history"]:  # J of every evaluation, in order: the best so far
        best = min(best, J)
        h.append(best)
    n = len(h)
    q = h[(3 * n) // 4 - 1]
    print(f'{p["controller"]:9s} w {p["weight"]:<5g} evaluations {n}: best J {q:.4f} at {3 * n // 4}, '
          f'{h[-1]:.4f} at {n}: {100 * (h[-1] - q) / q:+.1f} % over the last quarter')
PY
} >"$out"
cat "$out"
