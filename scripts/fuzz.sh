#!/usr/bin/env bash
# Fuzzes the three controllers with libFuzzer + AddressSanitizer + UndefinedBehaviorSanitizer
# (docs/safety.md, "Fuzzing"): installs clang if missing, builds tests/fuzz in its own build
# directory, runs it for the given time on a copy of the seed corpus tests/fuzz/corpus.
# Exits non-zero when an input breaks the safety contract or crashes (the input is kept as
# build-fuzz/crash-*).
# Usage: scripts/fuzz.sh [seconds] [build-dir]      (default 60 s, build-fuzz)
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${1:-60}
build=${2:-build-fuzz}
bash scripts/install_deps.sh clang
cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_COMPILER=clang++ \
  -DHELICONTROL_FUZZ=ON -DHELICONTROL_BUILD_TESTS=OFF -DHELICONTROL_BUILD_EXAMPLES=OFF \
  -DHELICONTROL_BUILD_TOOLS=OFF >/dev/null
cmake --build "$build" --target fuzz_controllers -j "$(nproc)"
# libFuzzer writes new inputs into the first corpus directory: fuzz a copy, keep the seeds clean.
work="$build/corpus"
mkdir -p "$work"
cp -n tests/fuzz/corpus/* "$work"/ 2>/dev/null || true
export ASAN_OPTIONS=detect_leaks=1:abort_on_error=1
export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
"$build/fuzz_controllers" -max_total_time="$seconds" -max_len=512 -timeout=10 -rss_limit_mb=2048 \
  -artifact_prefix="$build/" -print_final_stats=1 "$work"
