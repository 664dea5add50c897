#!/usr/bin/env python3
"""The Table I flight (the built-in paper benchmark) with the three `balanced` presets of the
benchmark protocol, and a plot of their positions against the reference (docs/python.md).

    PYTHONPATH=<build>/python /usr/bin/python3 examples/python/table1_balanced.py --out out/python
"""

import argparse
import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

import helicontrol as hc  # noqa: E402


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="out/python", help="folder of the plot")
    parser.add_argument("--seed", type=int, default=1)
    args = parser.parse_args()
    os.makedirs(args.out, exist_ok=True)

    flight = hc.scenario("paper-benchmark")
    names = ["di-enmpc", "enmpc", "dob-csmc"]
    items = [(flight, "%s/balanced" % n, args.seed) for n in names]
    flights = hc.fly_many(items, log=True, decimate=5, columns=["t", "x", "y", "z", "ref_x", "ref_y", "ref_z"],
                          progress=False)

    fig, axes = plt.subplots(3, 1, figsize=(10, 8), sharex=True)
    reference = flights[0].log
    for ax, axis in zip(axes, "xyz"):
        ax.plot(reference["t"], reference["ref_" + axis], "k", lw=2, label="reference")
        for name, f in zip(names, flights):
            ax.plot(f.log["t"], f.log[axis], lw=1, label="%s (RMSe %.4f)" % (name, f.summary["rmse_total"]))
        ax.set_ylabel("%s (m, NED)" % axis)
        ax.grid(True)
    axes[0].legend(loc="upper right", fontsize=8)
    axes[-1].set_xlabel("t (s)")
    fig.suptitle("Table I flight, seed %d: the balanced presets" % args.seed)
    path = os.path.join(args.out, "table1_balanced_positions.png")
    fig.savefig(path, dpi=100)
    for name, f in zip(names, flights):
        s = f.summary
        print("%-9s balanced  RMSe %.4f (x %.4f y %.4f z %.4f psi %.4f)%s" % (
            name, s["rmse_total"], s["rmse_x"], s["rmse_y"], s["rmse_z"], s["rmse_psi"],
            "  DIVERGED" if s["diverged"] else ""))
    print("wrote %s" % path)


if __name__ == "__main__":
    main()
