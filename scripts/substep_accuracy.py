"""Reads the runs of scripts/substep_accuracy.sh and prints, per flight, set and N, the largest
differences from the 64-substep reference over the seeds (standard library only)."""
import csv
import json
import math
import sys

POSITION_BOUND_M = 0.2e-3
RMSE_BOUND_M = 6.5e-6


def load(work, f, n, c, p, seed):
    d = f"{work}/run.{f}.{n}.{c}.{p}.{seed}"
    summary = json.load(open(f"{d}/summary.json"))
    with open(f"{d}/log.csv", newline="") as fh:
        rows = [(float(r["x"]), float(r["y"]), float(r["z"])) for r in csv.DictReader(fh)]
    return summary, rows


def main():
    work, flights, sets = sys.argv[1], sys.argv[2].split(), [s.split(":") for s in sys.argv[3].split()]
    print(f"{'flight':7} {'set':18} {'N':>3} {'max |dp| (m)':>13} {'max |dRMSe| (m)':>16} {'RMSe_64 (mean)':>15} {'diverged':>9} {'verdict':>8}")
    worst = {}
    all_ok = True
    for f in flights:
        for c, p in sets:
            ref = {seed: load(work, f, 64, c, p, seed) for seed in range(1, 6)}
            for n in (1, 2, 4):
                dp = drmse = 0.0
                same_divergence = True
                diverged = 0
                for seed in range(1, 6):
                    s, rows = load(work, f, n, c, p, seed)
                    s64, rows64 = ref[seed]
                    diverged += s["diverged"]
                    if s["diverged"] != s64["diverged"] or s["divergence_time_s"] != s64["divergence_time_s"]:
                        same_divergence = False
                    m = min(len(rows), len(rows64))
                    if not s64["diverged"]:
                        dp = max(dp, max(math.dist(rows[k], rows64[k]) for k in range(m)))
                        drmse = max(drmse, abs(s["rmse_total"] - s64["rmse_total"]))
                ok = same_divergence and dp <= POSITION_BOUND_M and drmse <= RMSE_BOUND_M
                if n == 1:
                    all_ok = all_ok and ok
                mean64 = sum(ref[seed][0]["rmse_total"] for seed in ref) / 5
                worst[n] = (max(worst.get(n, (0, 0))[0], dp), max(worst.get(n, (0, 0))[1], drmse))
                print(f"{f:7} {c + ' ' + p:18} {n:>3} {dp:13.3e} {drmse:16.3e} {mean64:15.6f} {diverged:>6}/5 "
                      f"{'within' if ok else 'OUTSIDE':>8}")
    for n in (1, 2, 4):
        print(f"worst over every flight and set, N = {n}: max |dp| {worst[n][0]:.3e} m, max |dRMSe| {worst[n][1]:.3e} m")
    print("N = 1 within every bound" if all_ok else "N = 1 OUTSIDE a bound")
    return 0 if all_ok else 1


if __name__ == "__main__":
    sys.exit(main())
