#!/usr/bin/env bash
# Timing benchmarks (issue 6, docs/performance.md): builds tests/bench/helicontrol_bench in Release
# and runs every benchmark with repetitions in random interleaved order; the summary (medians,
# ratio DI-ENMPC step / ENMPC step, the issue's targets) goes to docs/performance/bench_summary.txt
# and the full results to docs/performance/bench.json. Installs Debian's libbenchmark-dev when
# missing. Extra arguments go to the benchmark binary (e.g. --benchmark_filter='Step').
# Usage: scripts/bench.sh [build-dir] [benchmark args...]   (REPETITIONS=10 by default)
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build-bench}
shift || true
repetitions=${REPETITIONS:-10}
out=docs/performance
start=$SECONDS
# The commit measured (HELICONTROL_COMMIT names it for a tree exported without .git).
commit=${HELICONTROL_COMMIT:-$(git rev-parse --short HEAD 2>/dev/null || echo unknown)}
if git rev-parse --git-dir >/dev/null 2>&1 && ! git diff --quiet HEAD -- include; then commit="$commit (include/ modified)"; fi

bash scripts/install_deps.sh libbenchmark-dev
cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=Release -DHELICONTROL_BUILD_BENCH=ON >/dev/null
cmake --build "$build" -j "${JOBS:-1}" --target helicontrol_bench
mkdir -p "$out"
{
  echo "# machine: $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2- | sed 's/^ *//'), $(nproc) cores"
  echo "# commit: $commit"
} >"$out/bench_summary.head"
"$build/tests/bench/helicontrol_bench" \
  --benchmark_repetitions="$repetitions" \
  --benchmark_enable_random_interleaving=true \
  --benchmark_report_aggregates_only=true \
  --benchmark_out="$out/bench.json" --benchmark_out_format=json \
  --summary="$out/bench_summary.body" "$@"
cat "$out/bench_summary.head" "$out/bench_summary.body" >"$out/bench_summary.txt"
rm -f "$out/bench_summary.head" "$out/bench_summary.body"
echo "bench: wrote $out/bench_summary.txt and $out/bench.json in $((SECONDS - start)) s"
