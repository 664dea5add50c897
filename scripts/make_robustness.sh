#!/usr/bin/env bash
# Regenerates the robustness results of docs/robustness.md: the four Monte-Carlo campaigns of
# examples/campaigns/ (299 runs each, every flying gain set of the three controllers on the same
# sampled runs: the paper's and tuned presets, the DI-ENMPC refinements and the robust presets)
# and the region-of-attraction grids, then copies the tables, records and heat maps to
# docs/robustness/ and replaces the generated blocks of docs/robustness.md. About 25 minutes on
# 2 cores. The prose of docs/robustness.md is written by hand and must be reread after a change.
# Usage: scripts/make_robustness.sh [build-dir]
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build-main}
bash scripts/install_deps.sh gnuplot-nox
cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=Release -DHELICONTROL_BUILD_TESTS=OFF
cmake --build "$build" --target heli-sim -j "$(nproc)"
mkdir -p docs/robustness
campaigns=(mc_hover_light mc_hover_moderate mc_hover_severe mc_circle_light)
for c in "${campaigns[@]}"; do
  "$build/src/heli-sim" campaign --file "examples/campaigns/$c.json" --out "out/robustness/$c"
  cp "out/robustness/$c/campaign.md" "docs/robustness/$c.md"
  cp "out/robustness/$c/campaign.json" "docs/robustness/$c.json"
done
# The region-of-attraction grids fly the default gain sets plus the robustness presets
# (docs/robustness.md, "Refinements"); the campaign files list their sets themselves.
"$build/src/heli-sim" roa --out out/robustness/roa \
  --add di-enmpc/refined --add di-enmpc/robust --add di-enmpc/paper-fixed+hub --add di-enmpc/paper-fixed+servo \
  --add di-enmpc/paper-fixed+tilt --add di-enmpc/paper-fixed+governor --add enmpc/robust --add dob-csmc/robust
cp out/robustness/roa/roa.md out/robustness/roa/roa.json out/robustness/roa/roa_*.png docs/robustness/
# The summary of the four campaigns: per gain set, successes (diverged) and median RMSe.
awk -F' *[|] *' '
  FNR == 1 { c++ }
  /^[|] [a-z-]+\/[a-z+-]+ [|] [0-9]+\/[0-9]+ [|]/ {
    id = $2; if (!(id in seen)) { seen[id] = 1; order[++n] = id }
    split($3, s, "/"); cell[id, c] = s[1] " (" $5 ") " $6
  }
  END {
    print "| gain set | mc_hover_light | mc_hover_moderate | mc_hover_severe | mc_circle_light |"
    print "|---|---|---|---|---|"
    for (i = 1; i <= n; i++) {
      line = "| " order[i]
      for (k = 1; k <= 4; k++) line = line " | " ((order[i], k) in cell ? cell[order[i], k] : "-")
      print line " |"
    }
  }' $(for c in "${campaigns[@]}"; do echo "docs/robustness/$c.md"; done) > docs/robustness/summary.md
source scripts/splice.sh
for c in "${campaigns[@]}" roa summary; do splice docs/robustness.md "$c" "docs/robustness/$c.md"; done
echo "make_robustness: docs/robustness/ and the tables of docs/robustness.md regenerated"
