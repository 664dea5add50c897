#!/usr/bin/env bash
# Instructions per cycle (issue 6, docs/performance.md): combines the instruction counts of
# scripts/callgrind.sh (docs/performance/instructions.txt) with the CPU times and the measured
# clock (benchmark Machine/Clock) of scripts/bench.sh (docs/performance/bench_summary.txt):
# cycles = CPU time x clock, IPC = instructions / cycles. A step that waits on its dependency
# chains shows a low IPC; one that is bound by how many instructions it executes shows a high one.
# Writes docs/performance/ipc.txt. Run the two scripts first, on the same commit.
# Usage: scripts/ipc.sh
set -euo pipefail
cd "$(dirname "$0")/.."
out=docs/performance
instr=$out/instructions.txt
bench=$out/bench_summary.txt
for f in "$instr" "$bench"; do
  [ -f "$f" ] || { echo "ipc: $f is missing (run scripts/callgrind.sh and scripts/bench.sh)" >&2; exit 1; }
done
c1=$(awk '/^# commit:/ {print $3; exit}' "$instr")
c2=$(awk '/^# commit:/ {print $3; exit}' "$bench")
awk -v c1="$c1" -v c2="$c2" '
  FNR == 1 { file++ }
  file == 1 && $1 !~ /^#/ && NF == 5 && $5 ~ /^[0-9.]+$/ { ins[$1 "/" $2] = $5 }
  file == 2 && $1 == "Machine/Clock" { for (i = 1; i <= NF; i++) if ($i == "clock") ghz = $(i + 1) }
  file == 2 && $2 ~ /^[0-9.]+$/ && ($3 == "ns" || $3 == "ms") { ns[$1] = ($3 == "ms") ? $2 * 1e6 : $2 }
  END {
    if (ghz == "") { print "ipc: no Machine/Clock line in the benchmark summary" > "/dev/stderr"; exit 1 }
    print "# instructions per cycle: instructions (scripts/callgrind.sh, commit " c1 ") over cycles ="
    print "# CPU time x measured clock (scripts/bench.sh, commit " c2 "; Machine/Clock " ghz " GHz) (scripts/ipc.sh)"
    if (c1 != c2) print "# WARNING: the two files come from different commits"
    printf "%-22s %-30s %12s %10s %10s %6s\n", "part", "benchmark", "instructions", "ns", "cycles", "IPC"
    n = split("di-enmpc/double DiEnmpc/Step/double 1;di-enmpc/float DiEnmpc/Step/float 1;" \
              "enmpc/double Enmpc/Step/double 1;enmpc/float Enmpc/Step/float 1;" \
              "dob-csmc/double DobCsmc/Step/double 1;dob-csmc/float DobCsmc/Step/float 1;" \
              "plant/double Plant/Integrate/double 1;tick/double Flight/DiEnmpc/80s 20000", rows, ";")
    for (r = 1; r <= n; r++) {
      split(rows[r], f, " ")
      if (!(f[1] in ins) || !(f[2] in ns)) continue
      t = ns[f[2]] / f[3]; cyc = t * ghz
      label = f[2]; if (f[3] > 1) label = label " / " f[3]
      printf "%-22s %-30s %12.1f %10.1f %10.1f %6.2f\n", f[1], label, ins[f[1]], t, cyc, ins[f[1]] / cyc
    }
  }' "$instr" "$bench" >"$out/ipc.txt"
cat "$out/ipc.txt"
