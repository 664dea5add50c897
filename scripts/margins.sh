#!/usr/bin/env bash
# Regenerates the measured margins of docs/robustness.md ("Margins") and docs/latency.md: every
# preset of the three controllers on the Table I flight and its five seeds, flown by
# `heli-sim margins` twice:
#   - none: as the presets are (no latency compensation), every sweep: delay, servo rate limit,
#     effectiveness and the wrong-estimate table;
#   - matched: every controller told each point's delay (with the servo lag model), the delay sweep.
# Copies margins.json, margins.md and the plots to docs/robustness/margins_{none,matched}* and
# replaces the generated blocks of docs/robustness.md. A few minutes on 2 cores.
# Usage: scripts/margins.sh [build-dir]   (configured with the tests off: not the test build)
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build-main}
bash scripts/install_deps.sh gnuplot-nox
cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=Release -DHELICONTROL_BUILD_TESTS=OFF >/dev/null
cmake --build "$build" --target heli-sim -j "$(nproc)"
mkdir -p docs/robustness
for mode in none matched; do
  args=()
  [ "$mode" = matched ] && args=(--latency-ticks matched --sweeps delay)
  "$build/src/heli-sim" margins --out "out/margins/$mode" "${args[@]}"
  cp "out/margins/$mode/margins.json" "docs/robustness/margins_$mode.json"
  { echo "Recorded by \`scripts/margins.sh\` at $(git rev-parse --short HEAD 2>/dev/null || echo unknown)."; echo
    cat "out/margins/$mode/margins.md"; } > "docs/robustness/margins_$mode.md"
  for png in out/margins/$mode/margins_*.png; do cp "$png" "docs/robustness/$(basename "$png" .png)_$mode.png"; done
done
source scripts/splice.sh
for name in margins_none margins_matched; do splice docs/robustness.md "$name" "docs/robustness/$name.md"; done
echo "margins: wrote docs/robustness/margins_{none,matched}.{json,md} and the plots; reread docs/robustness.md"
