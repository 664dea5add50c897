"""The Python package's costs (docs/python.md, "Costs"): fly() against heli-sim run on the same
flight, the protocol objective against heli-sim objective, and fly_many on one and two threads.
Wall times are medians of repeated runs; the machine's load average is printed with them, since a
busy core changes the speed-up. Run by scripts/python_bench.sh."""

import os
import statistics
import subprocess
import sys
import tempfile
import time

import helicontrol as hc

HELI_SIM = sys.argv[1]
REPEAT = 9


def median_wall(fn, repeat=REPEAT):
    walls = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        walls.append(time.perf_counter() - t0)
    return statistics.median(walls)


def main():
    print("load average before: %.2f %.2f %.2f" % os.getloadavg())
    print("cores: %d" % os.cpu_count())

    # 1. The Table I flight (120 s, 30 000 ticks) with DI-ENMPC balanced, seed 1.
    out = tempfile.mkdtemp(prefix="python-bench-")
    cmd = [HELI_SIM, "run", "--scenario", "examples/scenarios/paper_benchmark.json", "--controller", "di-enmpc",
           "--preset", "balanced", "--seed", "1", "--out", out]
    sim = median_wall(lambda: subprocess.run(cmd, check=True, capture_output=True))
    sc = hc.scenario("examples/scenarios/paper_benchmark.json")
    spec = sc.controller(name="di-enmpc", preset="balanced")
    kept = median_wall(lambda: hc.fly(sc, spec, seed=1))
    bare = median_wall(lambda: hc.fly(sc, spec, seed=1, log=False))
    print("fly vs heli-sim run, Table I flight, di-enmpc/balanced, seed 1 (median of %d):" % REPEAT)
    print("  heli-sim run (process, flight, log.csv written): %.4f s" % sim)
    print("  fly(log=True), every column kept as arrays:       %.4f s  (%+.1f %% against heli-sim run)" % (
        kept, 100 * (kept / sim - 1)))
    print("  fly(log=False), the summary only:                 %.4f s  (%+.1f %%)" % (bare, 100 * (bare / sim - 1)))

    # 2. The same 64 training runs without logs: heli-sim objective's own timing against objective().
    text = subprocess.run([HELI_SIM, "objective", "--set", "di-enmpc/balanced", "--repeat", str(REPEAT), "--threads",
                           "1"], check=True, capture_output=True, text=True).stdout
    per_eval = float(text.rsplit(":", 1)[1].split("s per evaluation")[0])
    runs = hc.training_runs()
    ours = median_wall(lambda: hc.objective(spec, runs=runs, threads=1))
    print("objective, 64 training runs of di-enmpc/balanced on 1 thread:")
    print("  heli-sim objective --repeat %d: %.4f s per evaluation (mean)" % (REPEAT, per_eval))
    print("  helicontrol.objective:          %.4f s (median of %d)  (%+.1f %%)" % (ours, REPEAT,
                                                                                  100 * (ours / per_eval - 1)))

    # 3. fly_many: 40 flights of the Table I flight (DI-ENMPC and DOB-CSMC balanced, seeds 1-20).
    items = [(sc, c, s) for c in ("di-enmpc/balanced", "dob-csmc/balanced") for s in range(1, 21)]
    one = median_wall(lambda: hc.fly_many(items, threads=1, progress=False), 5)
    two = median_wall(lambda: hc.fly_many(items, threads=2, progress=False), 5)
    same = [f.summary for f in hc.fly_many(items, threads=1, progress=False)] == \
           [f.summary for f in hc.fly_many(items, threads=2, progress=False)]
    print("fly_many, 40 Table I flights (median of 5):")
    print("  1 thread: %.3f s, 2 threads: %.3f s: speed-up %.2fx; results identical: %s" % (one, two, one / two, same))
    print("load average after: %.2f %.2f %.2f" % os.getloadavg())


if __name__ == "__main__":
    main()
