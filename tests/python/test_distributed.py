"""helicontrol.cluster on Dask: a scheduler and two workers started as subprocesses on 127.0.0.1 fly
a 40-flight batch bit for bit as the local batch; one worker killed in the middle of a batch does
not change its results; the embedded LocalCluster gives the local batch, objective and suite. Every
wait is bounded and every process started here is ended here."""

import os
import signal
import subprocess
import sys
import time

import pytest

import helicontrol as hc
from helicontrol import cluster

distributed = pytest.importorskip("distributed")

LIMIT_S = 120  # the longest any wait of this file may take


def start(args, log):
    return subprocess.Popen([sys.executable, "-m"] + args, stdout=log, stderr=subprocess.STDOUT,
                            start_new_session=True, env=dict(os.environ))


def end(p):
    if p.poll() is None:
        os.killpg(p.pid, signal.SIGKILL)
    p.wait(timeout=30)


@pytest.fixture()
def two_workers(tmp_path):
    """A scheduler and two single-threaded workers (no nanny: a killed worker stays dead)."""
    file = tmp_path / "scheduler.json"
    log = open(tmp_path / "dask.log", "w")
    procs = [start(["distributed.cli.dask_scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard",
                    "--scheduler-file", str(file)], log)]
    try:
        deadline = time.monotonic() + LIMIT_S
        while not file.exists() or file.stat().st_size == 0:
            assert time.monotonic() < deadline and procs[0].poll() is None, "the scheduler did not start"
            time.sleep(0.1)
        for name in ("a", "b"):
            procs.append(start(["distributed.cli.dask_worker", "--scheduler-file", str(file), "--host", "127.0.0.1",
                                "--nthreads", "1", "--no-nanny", "--no-dashboard", "--name", name], log))
        client = distributed.Client(scheduler_file=str(file), timeout=LIMIT_S)
        try:
            client.wait_for_workers(2, timeout=LIMIT_S)
            yield client, {"a": procs[1], "b": procs[2]}
        finally:
            client.close()
    finally:
        for p in reversed(procs):
            end(p)
        log.close()


def batch(duration_s):
    sc = hc.scenario("examples/scenarios/large_pitch.json").changed({"duration_s": duration_s})
    return [(sc, c, seed) for c in ("enmpc/balanced", "cascaded-pid/first-principles") for seed in range(1, 21)]


def summaries(flights):
    return [f.summary for f in flights]


def test_two_workers_then_one_killed_mid_batch(two_workers):
    client, procs = two_workers
    items = batch(25.0)
    local = summaries(hc.fly_many(items, threads=2, progress=False))
    assert len(local) == 40
    assert summaries(cluster.fly_many(items, client=client, batch_size=3, progress=False)) == local
    # Longer flights, one per task, and worker b killed while it flies one of them.
    items = batch(150.0)
    local = summaries(hc.fly_many(items, threads=2, progress=False))
    futures = [cluster._submit(client, cluster._fly_batch, [it], 1, False, 1, None) for it in hc._items(items)]
    deadline = time.monotonic() + LIMIT_S
    while True:
        done = sum(f.done() for f in futures)
        busy = [t for w, ts in client.processing().items() for t in ts if w in _address(client, "b")]
        if done >= 4 and busy:
            break
        assert done < len(futures) and time.monotonic() < deadline, "the batch ended before a worker could be killed"
        time.sleep(0.02)
    os.killpg(procs["b"].pid, signal.SIGKILL)
    distributed.wait(futures, timeout=LIMIT_S)
    assert all(f.status == "finished" for f in futures)
    flights = [hc._flight(r[0], 1) for r in client.gather(futures)]
    assert summaries(flights) == local
    assert len(client.scheduler_info()["workers"]) == 1


def _address(client, name):
    return [a for a, w in client.scheduler_info()["workers"].items() if w.get("name") == name]


def test_embedded_local_cluster_is_local():
    items = batch(25.0)
    try:
        assert summaries(cluster.fly_many(items, progress=False)) == summaries(hc.fly_many(items, progress=False))
        spec = hc.controller("enmpc", "balanced")
        ours = cluster.objective(spec, 0.1, progress=False)
        theirs = hc.objective(spec, 0.1, threads=2)
        assert [ours[k] for k in ("J", "tracking", "effort", "penalty", "diverged")] == \
               [theirs[k] for k in ("J", "tracking", "effort", "penalty", "diverged")]
        flights = hc.evaluation_flights()[:2]
        sets = [hc.controller("enmpc", "balanced"), hc.controller("cascaded-pid", "first-principles")]
        flights = [f.changed({"seeds": [1, 2, 3]}) for f in flights]
        assert cluster.suite(sets, flights, tasks=5, progress=False) == hc.suite(sets, flights, threads=2)
        campaign = cluster.campaign("examples/scenarios/large_pitch.json", ["dob-csmc/balanced"], [1, 2, 3],
                                    progress=False)
        assert summaries(campaign) == summaries(hc.fly_many(
            [("examples/scenarios/large_pitch.json", "dob-csmc/balanced", s) for s in (1, 2, 3)], progress=False))
    finally:
        cluster._close_local()
