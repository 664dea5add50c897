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
  # Calls per callee (cfn= names the callee of the next calls= line; names may be compressed to
  # "(id)" after their first use). The step is also called by the flight that records the ring,
  # so everything is divided by the number of calls of the step itself.
  awk '
    /^fn=/  { name = substr($0, 4); if (match(name, /^\([0-9]+\)/)) { id = substr(name, 1, RLENGTH); rest = substr(name, RLENGTH + 2); if (rest != "") names[id] = rest; caller = id } else caller = name }
    /^cfn=/ { name = substr($0, 5); if (match(name, /^\([0-9]+\)/)) { id = substr(name, 1, RLENGTH); rest = substr(name, RLENGTH + 2); if (rest != "") names[id] = rest; callee = id } else callee = name }
    /^calls=/ { split(substr($0, 7), c, " "); calls[callee] += c[1]; pair[caller SUBSEP callee] += c[1] }
    END {
      for (k in calls) { nm = (k in names) ? names[k] : k; printf "%d\t%s\n", calls[k], nm }
      for (k in pair) {
        split(k, p, SUBSEP); a = (p[1] in names) ? names[p[1]] : p[1]; b = (p[2] in names) ? names[p[2]] : p[2]
        if (b ~ /(^|_)(sin|cos|sincos)f?(_|$)/) printf "%d\t%s <- %s\n", pair[k], b, a > "/dev/stderr"
      }
    }' "$file" >"$work/calls.$scalar.txt" 2>"$work/trig_callers.$scalar.txt"
  steps=$(awk -F'\t' -v s="$scalar" 'index($2, "helicontrol::DiEnmpcController<" s ">::step(") == 1 { print $1; exit }' "$work/calls.$scalar.txt")
  total=$(awk '/^(summary|totals):/ {print $2; exit}' "$file")
  {
    echo "# DI-ENMPC ($scalar) step profile: callgrind --toggle-collect on DiEnmpcController<$scalar>::step (scripts/callgrind.sh)"
    echo "# commit: $commit"
    awk -v t="$total" -v n="$steps" 'BEGIN { printf "# %d calls of the step profiled (the driver'"'"'s %d, plus the recording flight'"'"'s when it flies the same scalar), %.1f instructions per step\n", n, '"$n"', t / n }'
    echo
    echo "## instructions per step by function (self cost, callgrind_annotate)"
    callgrind_annotate --inclusive=no --threshold=99.5 "$file" 2>/dev/null |
      awk -v n="$steps" '/^ *[0-9,]+ \( *[0-9.]+%\)  / && !/PROGRAM TOTALS/ {
        line = $0
        match(line, /^ *[0-9,]+/); ir = substr(line, RSTART, RLENGTH); gsub(/[ ,]/, "", ir)
        match(line, /\( *[0-9.]+%\)/); pct = substr(line, RSTART + 1, RLENGTH - 2); gsub(/ /, "", pct)
        fn = substr(line, RSTART + RLENGTH); sub(/^ +/, "", fn); sub(/ \[[^]]*\]$/, "", fn)
        printf "%9.1f  %7s  %s\n", ir / n, pct, fn }' | cut -c1-200
    echo
    echo "## sin/cos calls per step by caller"
    awk -F'\t' -v n="$steps" '{ printf "%8.2f  %s\n", $1 / n, $2 }' "$work/trig_callers.$scalar.txt" | sort -rn | cut -c1-200
    echo
    echo "## calls per step of each function called inside the step"
    awk -F'\t' -v n="$steps" '{ printf "%8.2f  %s\n", $1 / n, $2 }' "$work/calls.$scalar.txt" | sort -rn |
      awk '$1 > 0' | cut -c1-200
  } >"$profile"
  echo "wrote $profile"
done
echo "callgrind: wrote $result in $((SECONDS - start)) s"
