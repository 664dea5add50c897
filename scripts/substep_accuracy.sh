#!/usr/bin/env bash
# Accuracy of the truth plant's integration against the number of RK4 substeps per 250 Hz tick
# (docs/simulation.md, "Substeps"; docs/performance.md). The same seeded closed-loop flights are
# flown with N = 1, 2 and 4 substeps and against the reference integration with 64: every run's
# largest true-position difference over the flight, its RMSe difference and whether it diverged.
# The flights: the Table I flight (examples/scenarios/paper_benchmark.json), and protocol v1's
# e02 (class servos, 1 tick of sensor delay) and e05 (class servos, 2 + 1 ticks of delay) with a
# computation delay of 1.5 ms added (a substep split in two), and e02 again without the servos'
# quantisation (e02-nq); the sets: DI-ENMPC tuned and
# balanced, ENMPC+DOB balanced, DOB-CSMC balanced; seeds 1-5 of each flight.
#
# The bounds, fixed before the first run of this script and written into the record:
#   position: max |p_N - p_64| <= 0.2 mm, 1 % of the smallest position noise the controllers see
#             (sigma 0.02 m, SensorParameters::nominal): a truth error no controller can tell from noise;
#   RMSe:     |RMSe_N - RMSe_64| <= 6.5e-6 m, 1 % of the smallest 95 % half-width of the Table I
#             record at the commit before the change (DOB-CSMC robust, 0.00065 m);
#   divergence: the same runs diverge, at the same tick.
# Writes docs/performance/substep_accuracy.txt and its copy in docs/simulation.md; exits 1 when
# N = 1 leaves a bound. Uses Debian's /usr/bin/python3 (standard library only).
# Usage: scripts/substep_accuracy.sh [build-dir]   (SKIP_BUILD=1: use the heli-sim in build-dir)
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build}
out=docs/performance/substep_accuracy.txt
commit=${HELICONTROL_COMMIT:-$(git rev-parse --short HEAD 2>/dev/null || echo unknown)}
if git rev-parse --git-dir >/dev/null 2>&1 && ! git diff --quiet HEAD -- include src; then commit="$commit (modified)"; fi
if [ "${SKIP_BUILD:-0}" != 1 ]; then
  bash scripts/install_deps.sh
  cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=Release >/dev/null
  cmake --build "$build" -j "$(nproc)" --target heli-sim
fi
sim="$build/src/heli-sim"
work=$(mktemp -d "${TMPDIR:-/tmp}/helicontrol_substeps.XXXXXX")
trap 'rm -rf "$work"' EXIT

# One scenario file per flight and N: the flight's JSON with "substeps" (and the delay) set.
# e02-nq: e02 without the servos' quantisation (plant.actuator_quantum 0), which separates the
# integration's error from the quantiser's rounding (docs/simulation.md, "Substeps").
flights="table1 e02 e05 e02-nq"
declare -A source=([table1]=examples/scenarios/paper_benchmark.json
                   [e02]=examples/protocol/v1/evaluation/e02-table1-servos.json
                   [e05]=examples/protocol/v1/evaluation/e05-latency-3.json
                   [e02-nq]=examples/protocol/v1/evaluation/e02-table1-servos.json)
for f in $flights; do
  for n in 1 2 4 64; do
    /usr/bin/python3 - "${source[$f]}" "$n" "$f" >"$work/$f.$n.json" <<'PY'
import json, sys
s = json.load(open(sys.argv[1]))
s["substeps"] = int(sys.argv[2])
s["seeds"] = [1, 2, 3, 4, 5]
if sys.argv[3] != "table1":
    s.setdefault("plant", {})["computation_delay_s"] = 0.0015
if sys.argv[3] == "e02-nq":
    s["plant"]["actuator_quantum"] = [0, 0, 0, 0]
print(json.dumps(s, indent=1))
PY
  done
done
sets="di-enmpc:tuned di-enmpc:balanced enmpc:balanced dob-csmc:balanced"
jobs=()
for f in $flights; do
  for n in 1 2 4 64; do
    for set in $sets; do
      for seed in 1 2 3 4 5; do
        jobs+=("$f $n ${set%%:*} ${set##*:} $seed")
      done
    done
  done
done
fly() {
  read -r f n c p seed <<<"$1"
  local dir="$work/run.$f.$n.$c.$p.$seed"
  # Exit code 1 is a diverged run (its files are written and compared); anything else is an error.
  local rc=0
  "$sim" run --scenario "$work/$f.$n.json" --controller "$c" --preset "$p" --seed "$seed" --out "$dir" >/dev/null || rc=$?
  [ "$rc" -le 1 ]
}
export -f fly
export work sim
printf '%s\n' "${jobs[@]}" | xargs -P "$(nproc)" -I{} bash -c 'fly "$@"' _ {}
status=0
{
  echo "# Plant integration against RK4 substeps per tick (scripts/substep_accuracy.sh); reference: 64 substeps"
  echo "# commit: $commit"
  echo "# bounds (fixed before the runs): max |p_N - p_64| <= 0.2 mm; |RMSe_N - RMSe_64| <= 6.5e-6 m; the same divergences"
  /usr/bin/python3 scripts/substep_accuracy.py "$work" "$flights" "$sets" || status=$?
} >"$out"
cat "$out"
# The record into docs/simulation.md ("Substeps"), between its markers.
source scripts/splice.sh
{ echo '```'; cat "$out"; echo '```'; } >"$work/table.md"
splice docs/simulation.md substep_accuracy "$work/table.md"
echo "substep_accuracy: wrote $out and docs/simulation.md"
exit "$status"
