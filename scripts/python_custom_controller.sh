#!/usr/bin/env bash
# A controller of your own in the Python module (docs/python.md, "Controllers of your own"):
# builds the module in a build folder of its own with examples/python/lqr_controller.cpp (the LQR
# of examples/custom_controller) compiled in, and checks from Python that the entry is in the
# table with its preset and knobs, that its knobs are range-checked, and that fly, fly_many (1 and
# 2 threads alike) and the protocol's objective take it. Not part of the default tests: it builds
# the library and the module once more. Prints "python custom controller: OK" at the end.
# Usage: scripts/python_custom_controller.sh [build-dir]
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build-py-lqr}
bash scripts/install_deps.sh --python
cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=Release -DHELICONTROL_BUILD_EXAMPLES=OFF -DHELICONTROL_BUILD_BENCH=OFF \
  -DHELICONTROL_BUILD_TESTS=OFF -DHELICONTROL_BUILD_PYTHON=ON -DHELICONTROL_PYTHON=/usr/bin/python3 \
  -DHELICONTROL_PYTHON_CONTROLLERS="$PWD/examples/python/lqr_controller.cpp" >/dev/null
cmake --build "$build" -j "$(nproc)" --target helicontrol_python >/dev/null
PYTHONPATH="$build/python" /usr/bin/python3 - <<'PY'
import helicontrol as hc

names = [c["name"] for c in hc.controllers()]
assert names[-1] == "lqr-hover" and names[:4] == ["di-enmpc", "enmpc", "dob-csmc", "cascaded-pid"], names
assert hc.presets("lqr-hover") == ["nominal"]
assert hc.knobs("lqr-hover")["input_fraction"]["hi"] == 0.95
try:
    hc.controller("lqr-hover", "nominal", gains={"input_fraction": 2.0})
    raise AssertionError("an out-of-range knob was accepted")
except ValueError as e:
    assert "controller.gains.input_fraction: 2: must lie in [0.05, 0.95]" in str(e), e
hover = hc.scenario("examples/scenarios/large_pitch.json")
f = hc.fly(hover, "lqr-hover/nominal", seed=1)
print("lqr-hover/nominal on %s: RMSe %.4f, diverged %s, %d log rows" % (
    hover.name, f.summary["rmse_total"], f.summary["diverged"], len(f.log)))
items = [(hover, "lqr-hover/nominal", s) for s in range(1, 9)]
assert [x.summary for x in hc.fly_many(items, threads=1, progress=False)] == \
       [x.summary for x in hc.fly_many(items, threads=2, progress=False)]
o = hc.objective(hc.controller("lqr-hover", "nominal"), 0.1, threads=2)
print("its protocol objective at w = 0.1: J %.4f, %d of %d runs diverged" % (o["J"], o["diverged"], len(o["scores"])))
print("python custom controller: OK")
PY
