#!/usr/bin/env bash
# The accuracy of core/trig.hpp's sincos_small and sincos (issue 6, docs/performance.md, and the
# figures of trig.hpp's file comment): builds tests/bench/trig_accuracy in Release and runs the
# full measurement (every float of the float ranges; 4 million seeded arguments and every
# multiple of pi/2 in double) against std::sin / std::cos in higher precision. About two minutes.
# Writes docs/performance/trig_accuracy.txt; exits 1 if a mirror check (odd sine, even cosine)
# fails.
# Usage: scripts/trig_accuracy.sh [build-dir]
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build-bench}
out=docs/performance
start=$SECONDS
commit=${HELICONTROL_COMMIT:-$(git rev-parse --short HEAD 2>/dev/null || echo unknown)}
if git rev-parse --git-dir >/dev/null 2>&1 && ! git diff --quiet HEAD -- include; then commit="$commit (include/ modified)"; fi
cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=Release -DHELICONTROL_BUILD_BENCH=ON >/dev/null
cmake --build "$build" -j "${JOBS:-1}" --target trig_accuracy
mkdir -p "$out"
{
  echo "# worst error in ulps of core/trig.hpp against std::sin / std::cos in long double (double) or double (float) (scripts/trig_accuracy.sh)"
  echo "# machine: $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2- | sed 's/^ *//'); $(g++ --version | head -1)"
  echo "# commit: $commit"
} >"$out/trig_accuracy.txt"
status=0
"$build/tests/bench/trig_accuracy" >>"$out/trig_accuracy.txt" || status=$?
cat "$out/trig_accuracy.txt"
echo "trig_accuracy: wrote $out/trig_accuracy.txt in $((SECONDS - start)) s"
exit "$status"
