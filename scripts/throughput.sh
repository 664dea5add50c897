#!/usr/bin/env bash
# Campaign throughput (issue 6, docs/performance.md): builds heli-sim in Release and flies the
# campaign examples/campaigns/throughput_1000.json (1000 flights of 80 s: the Table I flight cut
# at 80 s, 4 plant substeps per tick, wind, gusts and sensors on, DI-ENMPC tuned, one seed per
# run) once per thread count, then checks that every thread count and a two-shard run merged
# with `heli-sim merge` give the same records. Then times one evaluation of the protocol's
# objective (heli-sim objective, each controller's balanced preset, 2 threads). Writes
# docs/performance/throughput.txt with the flights' wall time and the process's CPU time (on a
# shared machine the wall time also counts the time spent waiting for a core).
# Usage: scripts/throughput.sh [build-dir] [runs]   (THREADS="1 2" by default; runs defaults to
# the file's 1000; SKIP_BUILD=1 uses the heli-sim already in build-dir)
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build-bench}
runs=${2:-}
threads_list=${THREADS:-"1 2"}
file=examples/campaigns/throughput_1000.json
out=docs/performance
work=${TMPDIR:-/tmp}/helicontrol_throughput.$$
commit=${HELICONTROL_COMMIT:-$(git rev-parse --short HEAD 2>/dev/null || echo unknown)}
if git rev-parse --git-dir >/dev/null 2>&1 && ! git diff --quiet HEAD -- include src; then commit="$commit (modified)"; fi

if [ "${SKIP_BUILD:-0}" != 1 ]; then  # SKIP_BUILD=1: use the heli-sim already built in build-dir
  bash scripts/install_deps.sh
  cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=Release -DHELICONTROL_BUILD_BENCH=ON >/dev/null
  cmake --build "$build" -j "${JOBS:-1}" --target heli-sim
fi
sim="$build/src/heli-sim"
runs_arg=()
[ -n "$runs" ] && runs_arg=(--runs "$runs")
mkdir -p "$work" "$out"
trap 'rm -rf "$work"' EXIT

report="$work/report.txt"
{
  echo "# heli-sim campaign throughput: $file ${runs:+(--runs $runs)}"
  echo "# machine: $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2- | sed 's/^ *//'), $(nproc) cores"
  echo "# commit: $commit"
  echo "# load average before the runs: $(cut -d' ' -f1-3 /proc/loadavg)"
  echo "# wall time of the flights (sampling, trim, 20 000 ticks, scoring; not the JSON output)"
} >"$report"

first=""
for t in $threads_list; do
  # bash's time: the process's CPU time (user + sys) next to the flights' wall time, which on a
  # shared machine also counts the time spent waiting for a core.
  TIMEFORMAT='%U %S %R'
  { time "$sim" campaign --file "$file" --out "$work/t$t" --threads "$t" "${runs_arg[@]}" >"$work/t$t.out"; } 2>"$work/t$t.time"
  line=$(grep '^campaign ' "$work/t$t.out")
  read -r user sys real <"$work/t$t.time"
  echo "threads $t: ${line#campaign }" | tee -a "$report"
  echo "threads $t: process CPU time $(awk -v u="$user" -v s="$sys" 'BEGIN { printf "%.2f", u + s }') s (user $user, sys $sys), process wall $real s" | tee -a "$report"
  # The records without the header's file name (identical runs must give identical records).
  python3 -c 'import json,sys; j=json.load(open(sys.argv[1])); print(json.dumps([j["runs"], j["summary"]], sort_keys=True))' \
    "$work/t$t/campaign.json" >"$work/t$t.records"
  if [ -z "$first" ]; then
    first=$t
  elif cmp -s "$work/t$first.records" "$work/t$t.records"; then
    echo "determinism: records with $t threads identical to $first thread(s)" | tee -a "$report"
  else
    echo "determinism: records with $t threads DIFFER from $first thread(s)" | tee -a "$report"
    status=1
  fi
done

# Two shards on one thread each, merged, against the single run.
for i in 0 1; do
  "$sim" campaign --file "$file" --out "$work/s$i" --threads 1 --shard "$i/2" "${runs_arg[@]}" >/dev/null
done
"$sim" merge --out "$work/merged" "$work/s0/campaign.json" "$work/s1/campaign.json" >/dev/null
python3 -c 'import json,sys; j=json.load(open(sys.argv[1])); print(json.dumps([j["runs"], j["summary"]], sort_keys=True))' \
  "$work/merged/campaign.json" >"$work/merged.records"
if cmp -s "$work/t$first.records" "$work/merged.records"; then
  echo "shards: --shard 0/2 and 1/2 merged with heli-sim merge identical to the single run" | tee -a "$report"
else
  echo "shards: the merged shards DIFFER from the single run" | tee -a "$report"
  status=1
fi
python3 -c 'import json,sys; j=json.load(open(sys.argv[1])); r=j["summary"]["rows"][0]; print("outcome: %d runs, %d successes, %d diverged, RMSe median %.4f" % (r["runs"], r["successes"], r["diverged"], r["rmse_median"]))' \
  "$work/t$first/campaign.json" | tee -a "$report"

# One evaluation of the protocol's objective (docs/protocol.md: the 64 training runs, each scored
# online; src/tool/protocol.hpp's fly_runs) at each controller's balanced preset, w = 0.1, timed
# over OBJECTIVE_REPEAT evaluations (10 by default) on 2 threads.
echo "# the protocol objective: heli-sim objective --set C/balanced --repeat ${OBJECTIVE_REPEAT:-10} --threads 2" >>"$report"
for set in di-enmpc/balanced enmpc/balanced dob-csmc/balanced; do
  "$sim" objective --set "$set" --repeat "${OBJECTIVE_REPEAT:-10}" --threads 2 | grep '^objective ' | tee -a "$report"
done
cp "$report" "$out/throughput.txt"
echo "throughput: wrote $out/throughput.txt"
exit "${status:-0}"
