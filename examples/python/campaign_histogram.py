#!/usr/bin/env python3
"""A 200-flight campaign on a Dask LocalCluster: DI-ENMPC's `balanced` preset on the Table I flight
with seeds 1-200 (each seed its own wind, gusts and sensor noise), flown in batches on the
cluster's workers, and the histogram of the RMSe (docs/python.md).

    PYTHONPATH=<build>/python /usr/bin/python3 examples/python/campaign_histogram.py --out out/python
"""

import argparse
import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import helicontrol as hc  # noqa: E402
from helicontrol import cluster  # noqa: E402


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="out/python", help="folder of the histogram")
    parser.add_argument("--flights", type=int, default=200)
    parser.add_argument("--workers", type=int, default=None, help="LocalCluster workers (default: the cores)")
    args = parser.parse_args()
    os.makedirs(args.out, exist_ok=True)

    client = cluster.local_client(n_workers=args.workers)
    try:
        flights = cluster.campaign("paper-benchmark", ["di-enmpc/balanced"], range(1, args.flights + 1),
                                   client=client)
    finally:
        local = client.cluster
        client.close()
        local.close()
    flown = [f.summary["rmse_total"] for f in flights if not f.summary["diverged"]]
    diverged = len(flights) - len(flown)
    rmse = np.array(flown)

    fig, ax = plt.subplots(figsize=(8, 5))
    ax.hist(rmse, bins=20, color="tab:blue", edgecolor="black")
    ax.set_xlabel("RMSe (paper's sum, m + rad)")
    ax.set_ylabel("flights")
    ax.set_title("DI-ENMPC balanced on the Table I flight: %d seeds, %d diverged" % (len(flights), diverged))
    ax.grid(True)
    path = os.path.join(args.out, "campaign_rmse_histogram.png")
    fig.savefig(path, dpi=100)
    print("%d flights, %d diverged; RMSe mean %.4f, median %.4f, 5-95 %% [%.4f, %.4f]" % (
        len(flights), diverged, rmse.mean(), np.median(rmse), np.percentile(rmse, 5), np.percentile(rmse, 95)))
    print("wrote %s" % path)


if __name__ == "__main__":
    main()
