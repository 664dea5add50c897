"""Compares two versions of the evaluation records (docs/results/table1.json and suite.json):
what a change of the simulator's numbers did to them (docs/performance.md, "Third pass").

For every Table I row and every (suite flight, preset):
  - the RMSe mean of the new record against the old record's 95 % t interval (inside or not) and
    the move in units of the old half-width;
  - the divergence counts, old and new, and the two-sided Fisher exact p of the two counts (the
    protocol guard's rule: they agree when p >= 0.001, docs/protocol.md);
and for every paired comparison of the suite whether its outcome (win/tie/trade/loss) changed.
Standard library only (Debian's /usr/bin/python3).
Usage: compare_records.py OLD_DIR NEW_DIR   (each holding table1.json and suite.json)
"""
import json
import math
import sys

# Two-sided Student t quantiles at 0.975 for n - 1 degrees of freedom (n = 2..30), as the
# records' intervals use (tool/statistics.hpp).
T975 = [12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228, 2.201, 2.179, 2.160,
        2.145, 2.131, 2.120, 2.110, 2.101, 2.093, 2.086, 2.080, 2.074, 2.069, 2.064, 2.060, 2.056,
        2.052, 2.048, 2.045]


def log_choose(n, k):
    return math.lgamma(n + 1) - math.lgamma(k + 1) - math.lgamma(n - k + 1)


def fisher_p(k1, n1, k2, n2):
    """Two-sided Fisher exact test of k1 of n1 against k2 of n2 (sum of tables as unlikely)."""
    K, N = k1 + k2, n1 + n2
    lo, hi = max(0, K - n2), min(K, n1)
    def p(a):
        return math.exp(log_choose(n1, a) + log_choose(n2, K - a) - log_choose(N, K))
    p0 = p(k1)
    return min(1.0, sum(p(a) for a in range(lo, hi + 1) if p(a) <= p0 * (1 + 1e-7)))


def interval(values):
    n = len(values)
    if n < 2:
        return (values[0], values[0], values[0]) if n else (0.0, 0.0, 0.0)
    m = sum(values) / n
    sd = math.sqrt(sum((v - m) ** 2 for v in values) / (n - 1))
    h = T975[n - 2] * sd / math.sqrt(n) if n - 2 < len(T975) else 1.96 * sd / math.sqrt(n)
    return m, m - h, m + h


def row_line(name, old_m, old_lo, old_hi, new_m, old_d, new_d, n):
    half = 0.5 * (old_hi - old_lo)
    inside = old_lo <= new_m <= old_hi
    moved = abs(new_m - old_m) / half if half > 0 else float("inf") if new_m != old_m else 0.0
    p = fisher_p(old_d, n, new_d, n)
    return inside, p, (f"{name:42} {old_m:9.4f} [{old_lo:.4f}, {old_hi:.4f}] {new_m:9.4f} "
                       f"{moved:6.2f} {'yes' if inside else 'NO':>6} {old_d:>3}/{n:<3} {new_d:>3}/{n:<3} {p:7.3f}")


def main():
    old_dir, new_dir = sys.argv[1], sys.argv[2]
    header = (f"{'row':42} {'old mean':>9} {'old 95 % interval':>18} {'new mean':>9} {'moved':>6} {'inside':>6} "
              f"{'div old':>7} {'div new':>7} {'Fisher p':>7}")
    # Table I.
    old = {(r["controller"], r["gains"]): r for r in json.load(open(f"{old_dir}/table1.json"))["rows"]}
    new = {(r["controller"], r["gains"]): r for r in json.load(open(f"{new_dir}/table1.json"))["rows"]}
    print("## Table I (rmse_flown: the runs that did not diverge; moved: |new - old| / old half-width)")
    print(header)
    counts = {"rows": 0, "inside": 0, "div_equal": 0, "div_agree": 0}
    for key, o in old.items():
        if key not in new:
            print(f"{'/'.join(key):42} missing in the new record")
            continue
        nr = new[key]
        n = len(o["per_seed"])
        of, nf = o["rmse_flown"], nr["rmse_flown"]
        if of["n"] < 2 or nf["n"] < 1:
            print(f"{'/'.join(key):42} {'(fewer than 2 flown runs)':>38} {'':9} {'':6} {'':>6} "
                  f"{o['diverged_runs']:>3}/{n:<3} {nr['diverged_runs']:>3}/{n:<3} {fisher_p(o['diverged_runs'], n, nr['diverged_runs'], n):7.3f}")
            counts["div_equal"] += o["diverged_runs"] == nr["diverged_runs"]
            counts["div_agree"] += fisher_p(o["diverged_runs"], n, nr["diverged_runs"], n) >= 0.001
            counts["rows"] += 1
            counts["inside"] += 1
            continue
        inside, p, line = row_line("/".join(key), of["mean"], of["lo"], of["hi"], nf["mean"], o["diverged_runs"],
                                   nr["diverged_runs"], n)
        print(line)
        counts["rows"] += 1
        counts["inside"] += inside
        counts["div_equal"] += o["diverged_runs"] == nr["diverged_runs"]
        counts["div_agree"] += p >= 0.001
    print(f"Table I: {counts['inside']} of {counts['rows']} new means inside the old interval; divergence counts "
          f"equal in {counts['div_equal']}, agreeing (Fisher p >= 0.001) in {counts['div_agree']}")
    # Suite.
    so, sn = json.load(open(f"{old_dir}/suite.json")), json.load(open(f"{new_dir}/suite.json"))
    def by_item(s):
        out = {}
        for r in s["runs"]:
            out.setdefault((r["flight"], r["set"]), []).append(r)
        return out
    io, inew = by_item(so), by_item(sn)
    print()
    print("## Suite (RMSe of the runs that did not diverge, per flight and preset)")
    print(header)
    c = {"rows": 0, "inside": 0, "div_equal": 0, "div_agree": 0}
    for key, runs in sorted(io.items()):
        nruns = inew.get(key, [])
        n = len(runs)
        od = sum(r["diverged"] for r in runs)
        nd = sum(r["diverged"] for r in nruns)
        of = [r["rmse"] for r in runs if not r["diverged"]]
        nf = [r["rmse"] for r in nruns if not r["diverged"]]
        c["rows"] += 1
        c["div_equal"] += od == nd
        p = fisher_p(od, n, nd, len(nruns))
        c["div_agree"] += p >= 0.001
        if len(of) < 2 or not nf:
            print(f"{key[0] + ' ' + key[1]:42} {'(fewer than 2 flown runs)':>38} {'':9} {'':6} {'':>6} "
                  f"{od:>3}/{n:<3} {nd:>3}/{len(nruns):<3} {p:7.3f}")
            c["inside"] += 1
            continue
        m, lo, hi = interval(of)
        nm = sum(nf) / len(nf)
        inside, _, line = row_line(key[0] + " " + key[1], m, lo, hi, nm, od, nd, n)
        c["inside"] += inside
        print(line)
    print(f"Suite: {c['inside']} of {c['rows']} new means inside the old interval; divergence counts equal in "
          f"{c['div_equal']}, agreeing (Fisher p >= 0.001) in {c['div_agree']}")
    # Paired outcomes.
    def outcomes(s):
        out = {}
        for f in s["summary"]["flights"]:
            for pr in f["pairs"]:
                out[(f["flight"], pr["a"], pr["b"])] = pr["outcome"]
        return out
    oo, on = outcomes(so), outcomes(sn)
    changed = [(k, oo[k], on.get(k)) for k in sorted(oo) if on.get(k) != oo[k]]
    print()
    print(f"## Suite paired outcomes: {len(oo) - len(changed)} of {len(oo)} unchanged")
    for k, a, b in changed:
        print(f"changed: {k[0]} {k[1]} vs {k[2]}: {a} -> {b}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
