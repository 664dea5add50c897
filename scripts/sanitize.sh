#!/usr/bin/env bash
# Builds the test binaries with AddressSanitizer and UndefinedBehaviorSanitizer
# (-DHELICONTROL_SANITIZE=ON) and runs the unit tests under them (docs/safety.md, "Sanitizers").
# Any sanitizer report fails the run (-fno-sanitize-recover=all, halt_on_error).
# Usage: scripts/sanitize.sh [build-dir]        (default build-san)
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build-san}
bash scripts/install_deps.sh
# -O1: the sanitizers' usual optimisation level (at -O0 the Eigen-heavy tests would run many times
# slower). No debug information by default: a report still names every function of its stack, and
# line tables (-g1) lengthen the compile of this stage, the longest of .ci/run. For line
# numbers when reproducing a report: SANITIZE_DEBUG_FLAGS=-g1 bash scripts/sanitize.sh.
debug_flags=${SANITIZE_DEBUG_FLAGS:-}
cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 $debug_flags -DNDEBUG" \
  -DHELICONTROL_SANITIZE=ON \
  -DHELICONTROL_BUILD_EXAMPLES=OFF -DHELICONTROL_BUILD_TOOLS=OFF >/dev/null
# Only the binaries of the unit label: the benchmark regression, Google Benchmark and fuzz
# targets are never run here, and the package test builds a separate consumer project.
targets=(test_model test_sim test_environment test_control test_estimate test_tool test_safety test_firmware_float)
cmake --build "$build" -j "${JOBS:-$(nproc)}" --target "${targets[@]}"
export ASAN_OPTIONS=detect_leaks=1:abort_on_error=1:strict_string_checks=1
export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
ctest --test-dir "$build" -L unit -LE package --output-on-failure -j "$(nproc)"
