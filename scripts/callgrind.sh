#!/usr/bin/env bash
# Instructions per control step (issue 6, docs/performance.md): runs tests/bench/step_driver under
# valgrind --tool=callgrind for N and 2N steps of each controller, in double and float, and reports
# (I(2N) - I(N)) / N, the cost of one step without the set-up (recording the input ring, building
# the controller), which is the same in both runs. N is a multiple of the ring (1024 ticks), so
# both runs cover whole laps of it. Then profiles the DI-ENMPC step alone (callgrind's
# --toggle-collect on DiEnmpcController<S>::step) and lists where its instructions go, with the
# calls per step of every callee (sin, cos, ...).
# Writes docs/performance/instructions.txt and docs/performance/callgrind_di_enmpc_{double,float}.txt.
# Installs valgrind when missing.
# Usage: scripts/callgrind.sh [build-dir] [N]
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build-bench}
n=${2:-4096}
out=docs/performance
start=$SECONDS
# The commit measured (HELICONTROL_COMMIT names it for a tree exported without .git).
commit=${HELICONTROL_COMMIT:-$(git rev-parse --short HEAD 2>/dev/null || echo unknown)}
if git rev-parse --git-dir >/dev/null 2>&1 && ! git diff --quiet HEAD -- include; then commit="$commit (include/ modified)"; fi

bash scripts/install_deps.sh valgrind
cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build "$build" -j "${JOBS:-1}" --target step_driver
driver=$build/tests/bench/step_driver
work=$build/callgrind
mkdir -p "$work" "$out"

# Total instructions (Ir) of one run.
instructions() {
  local file=$work/$1.$2.$3.out
  valgrind --tool=callgrind --callgrind-out-file="$file" "$driver" "$1" "$2" "$3" >/dev/null 2>"$work/valgrind.log"
  awk '/^(summary|totals):/ {print $2; exit}' "$file"
}

result=$out/instructions.txt
{
  echo "# instructions per control step: (I(2N) - I(N)) / N under callgrind, N = $n (scripts/callgrind.sh)"
  echo "# machine: $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2- | sed 's/^ *//'); $(valgrind --version); $(g++ --version | head -1)"
  echo "# commit: $commit"
  printf "%-10s %-7s %14s %14s %12s\n" controller scalar "I(N)" "I(2N)" "per step"
} >"$result"
for controller in di-enmpc enmpc dob-csmc; do
  for scalar in double float; do
    i1=$(instructions "$controller" "$scalar" "$n")
    i2=$(instructions "$controller" "$scalar" $((2 * n)))
    awk -v c="$controller" -v s="$scalar" -v a="$i1" -v b="$i2" -v n="$n" \
      'BEGIN { printf "%-10s %-7s %14d %14d %12.1f\n", c, s, a, b, (b - a) / n }' >>"$result"
  done
done
awk '$1 == "di-enmpc" && $2 == "double" { printf "target di-enmpc double <= 700 instructions per step: %.1f, %s\n", $5, ($5 <= 700 ? "met" : "missed") }' \
  "$result" >>"$result"
cat "$result"

# Profile of the DI-ENMPC step alone: inclusive cost per function, per step, and calls per step.
for scalar in double float; do
  file=$work/profile.di-enmpc.$scalar.out
  valgrind --tool=callgrind --callgrind-out-file="$file" \
    --toggle-collect="helicontrol::DiEnmpcController<$scalar>::step*" \
    "$driver" di-enmpc "$scalar" "$n" >/dev/null 2>"$work/valgrind.log"
  profile=$out/callgrind_di_enmpc_$scalar.txt
  {
    echo "# DI-ENMPC ($scalar) step profile: callgrind --toggle-collect on DiEnmpcController<$scalar>::step, $n steps (scripts/callgrind.sh)"
    echo "# commit: $commit"
    echo "## self cost per function (instructions, total over $n steps; divide by $n for one step)"
    callgrind_annotate --inclusive=no --threshold=99.5 "$file" 2>/dev/null | sed -n '/^-\{10,\}/,$p' | grep -v '^$' | head -40 | cut -c1-200
    echo
    echo "## calls per step of each called function (from the callgrind call records)"
    # cfn= names the callee of the following calls= line; the name may be a compressed "(id)".
    awk -v n="$n" '
      /^fn=/  { name = substr($0, 4); if (match(name, /^\([0-9]+\)/)) { id = substr(name, 1, RLENGTH); rest = substr(name, RLENGTH + 2); if (rest != "") names[id] = rest } }
      /^cfn=/ { name = substr($0, 5); if (match(name, /^\([0-9]+\)/)) { id = substr(name, 1, RLENGTH); rest = substr(name, RLENGTH + 2); if (rest != "") names[id] = rest; callee = id } else callee = name }
      /^calls=/ { split(substr($0, 7), c, " "); calls[callee] += c[1] }
      END { for (k in calls) { nm = (k in names) ? names[k] : k; printf "%10.2f  %s\n", calls[k] / n, nm } }' "$file" |
      sort -rn | head -40 | cut -c1-200
  } >"$profile"
  echo "wrote $profile"
done
echo "callgrind: wrote $result in $((SECONDS - start)) s"
