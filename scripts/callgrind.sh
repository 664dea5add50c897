#!/usr/bin/env bash
# Instructions per control step (issue 6, docs/performance.md): runs tests/bench/step_driver under
# valgrind --tool=callgrind for N and 2N steps of each controller, in double and float, and reports
# (I(2N) - I(N)) / N, the cost of one step without the set-up (recording the input ring, building
# the controller), which is the same in both runs. N is a multiple of the ring (1024 ticks), so
# both runs cover whole laps of it. Then lists where the DI-ENMPC step's instructions go, function
# by function, from the same two runs, with the calls per step of every function not inlined.
# Also counts, the same way, one RK4 step of the truth plant (N steps) and one tick of the DI-ENMPC
# 80 s flight (ticks 10000 to 20000 of it: sensors, reference, control, wind, 4 RK4 substeps).
# Then profiles the whole tick (docs/performance/callgrind_tick.txt) and one evaluation of the
# protocol's objective (docs/performance/callgrind_objective.txt), function by function.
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
cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=Release -DHELICONTROL_BUILD_BENCH=ON >/dev/null
cmake --build "$build" -j "${JOBS:-1}" --target step_driver heli-sim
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
  echo "# instructions per control step: (I(2N) - I(N)) / N under callgrind, N = $n (scripts/callgrind.sh);"
  echo "# plant: per RK4 step of the truth plant (N = $n); tick: per tick of the DI-ENMPC 80 s flight (N = 10000)"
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
# The simulator: one plant RK4 step (per step), one flight tick (per tick, over ticks 10000-20000).
for what in plant tick; do
  m=$n
  [ "$what" = tick ] && m=10000
  i1=$(instructions "$what" double "$m")
  i2=$(instructions "$what" double $((2 * m)))
  awk -v c="$what" -v a="$i1" -v b="$i2" -v n="$m" \
    'BEGIN { printf "%-10s %-7s %14d %14d %12.1f\n", c, "double", a, b, (b - a) / n }' >>"$result"
done
awk '$1 == "di-enmpc" && $2 == "double" { printf "target di-enmpc double <= 700 instructions per step: %.1f, %s\n", $5, ($5 <= 700 ? "met" : "missed") }' \
  "$result" >>"$result"
cat "$result"

# Profile of the DI-ENMPC step: the difference of the N-step and 2N-step runs above, function by
# function (self cost and calls), divided by N, i.e. what one more step costs in each function.
# (Collecting only inside step() with --toggle-collect loses the functions the compiler reaches
# from the step by a tail jump, so the two whole runs are compared instead.)
self_costs() {
  callgrind_annotate --inclusive=no --auto=no --threshold=100 "$1" 2>/dev/null |
    awk '/^ *[0-9,]+ \( *[0-9.]+%\)  / && !/PROGRAM TOTALS/ {
      line = $0
      match(line, /^ *[0-9,]+/); ir = substr(line, RSTART, RLENGTH); gsub(/[ ,]/, "", ir)
      match(line, /\( *[0-9.]+%\)/); fn = substr(line, RSTART + RLENGTH); sub(/^ +/, "", fn); sub(/ \[[^]]*\]$/, "", fn)
      sub(/^[^:]*:/, "", fn)
      print ir "\t" fn }'
}
# Calls per callee (cfn= names the callee of the next calls= line; names may be compressed to
# "(id)" after their first use).
call_counts() {
  awk '
    /^fn=/  { name = substr($0, 4); if (match(name, /^\([0-9]+\)/)) { id = substr(name, 1, RLENGTH); rest = substr(name, RLENGTH + 2); if (rest != "") names[id] = rest } }
    /^cfn=/ { name = substr($0, 5); if (match(name, /^\([0-9]+\)/)) { id = substr(name, 1, RLENGTH); rest = substr(name, RLENGTH + 2); if (rest != "") names[id] = rest; callee = id } else callee = name }
    /^calls=/ { split(substr($0, 7), c, " "); calls[callee] += c[1] }
    END { for (k in calls) { nm = (k in names) ? names[k] : k; printf "%d\t%s\n", calls[k], nm } }' "$1"
}
# Per-step difference of two "count<TAB>name" lists (2N run minus N run, over N; the divisor is
# the third argument when given).
per_step() {
  awk -F'\t' -v n="${3:-$n}" 'NR == FNR { a[$2] += $1; next } { b[$2] += $1 }
    END { for (k in b) { d = (b[k] - a[k]) / n; if (d >= 0.05) printf "%9.1f  %s\n", d, k } }' "$1" "$2" | sort -rn
}
for scalar in double float; do
  short=$work/di-enmpc.$scalar.$n.out
  long=$work/di-enmpc.$scalar.$((2 * n)).out
  self_costs "$short" >"$work/self.short.txt"
  self_costs "$long" >"$work/self.long.txt"
  call_counts "$short" >"$work/calls.short.txt"
  call_counts "$long" >"$work/calls.long.txt"
  profile=$out/callgrind_di_enmpc_$scalar.txt
  {
    echo "# DI-ENMPC ($scalar) step profile: per-function difference of the runs of $n and $((2 * n)) steps, over $n (scripts/callgrind.sh)"
    echo "# commit: $commit"
    awk -v c="di-enmpc" -v s="$scalar" '$1 == c && $2 == s { printf "# %.1f instructions per step\n", $5 }' "$result"
    echo
    echo "## instructions per step by function (self cost; inlined code counts in its caller)"
    per_step "$work/self.short.txt" "$work/self.long.txt" | cut -c1-200
    echo
    echo "## calls per step of each function that is not inlined"
    per_step "$work/calls.short.txt" "$work/calls.long.txt" | cut -c1-200
  } >"$profile"
  echo "wrote $profile"
done

# Profile of one tick of the DI-ENMPC 80 s flight (ticks 10000 to 20000, the runs above), function
# by function: where the whole tick's instructions go (sensors, reference, controller, wind, plant).
short=$work/tick.double.10000.out
long=$work/tick.double.20000.out
self_costs "$short" >"$work/self.short.txt"
self_costs "$long" >"$work/self.long.txt"
call_counts "$short" >"$work/calls.short.txt"
call_counts "$long" >"$work/calls.long.txt"
profile=$out/callgrind_tick.txt
{
  echo "# One tick of the DI-ENMPC 80 s flight: per-function difference of the runs of 10000 and 20000 ticks, over 10000 (scripts/callgrind.sh)"
  echo "# commit: $commit"
  awk '$1 == "tick" { printf "# %.1f instructions per tick\n", $5 }' "$result"
  echo
  echo "## instructions per tick by function (self cost; inlined code counts in its caller)"
  per_step "$work/self.short.txt" "$work/self.long.txt" 10000 | cut -c1-200
  echo
  echo "## calls per tick of each function that is not inlined"
  per_step "$work/calls.short.txt" "$work/calls.long.txt" 10000 | cut -c1-200
} >"$profile"
echo "wrote $profile"

# Profile of one evaluation of the protocol's objective (64 training runs; heli-sim objective at
# DI-ENMPC balanced, w = 0.1, one thread): the difference of 1 and 2 evaluations. SKIP_PROTOCOL=1
# skips it (a few minutes under callgrind).
if [ "${SKIP_PROTOCOL:-0}" != 1 ]; then
  for r in 1 2; do
    valgrind --tool=callgrind --callgrind-out-file="$work/objective.$r.out" "$build/src/heli-sim" objective \
      --set di-enmpc/balanced --repeat "$r" --threads 1 >"$work/objective.$r.txt" 2>"$work/valgrind.log"
  done
  i1=$(awk '/^(summary|totals):/ {print $2; exit}' "$work/objective.1.out")
  i2=$(awk '/^(summary|totals):/ {print $2; exit}' "$work/objective.2.out")
  self_costs "$work/objective.1.out" >"$work/self.short.txt"
  self_costs "$work/objective.2.out" >"$work/self.long.txt"
  call_counts "$work/objective.1.out" >"$work/calls.short.txt"
  call_counts "$work/objective.2.out" >"$work/calls.long.txt"
  profile=$out/callgrind_objective.txt
  {
    echo "# One evaluation of the protocol objective (heli-sim objective --set di-enmpc/balanced, 64 training runs, 1 thread):"
    echo "# per-function difference of the runs of 2 and 1 evaluations (scripts/callgrind.sh)"
    echo "# commit: $commit"
    grep '^objective ' "$work/objective.1.txt" | sed 's/^/# /'
    awk -v a="$i1" -v b="$i2" 'BEGIN { printf "# %.0f instructions per evaluation\n", b - a }'
    echo
    echo "## instructions per evaluation by function (self cost; inlined code counts in its caller)"
    per_step "$work/self.short.txt" "$work/self.long.txt" 1 | awk '$1 >= 100000' | cut -c1-200
    echo
    echo "## calls per evaluation of each function that is not inlined"
    per_step "$work/calls.short.txt" "$work/calls.long.txt" 1 | awk '$1 >= 1000' | cut -c1-200
  } >"$profile"
  echo "wrote $profile"
fi
echo "callgrind: wrote $result in $((SECONDS - start)) s"
