"""Batches, campaigns, the protocol's objective and the suite on a Dask cluster (docs/python.md).

Every function takes a ``dask.distributed.Client``; without one it uses an embedded
``LocalCluster`` with one single-threaded worker process per core of this machine (made on first
use, closed at exit). A task carries a batch of flights, never a tick: it is one call of the same
C++ code that ``helicontrol.fly_many``, ``fly_runs`` and ``suite`` call locally, and each flight's
result depends on its item alone, so the results are bit-identical to the local ones whatever the
number of workers, the batch size or a worker lost on the way (its batches are flown again
elsewhere). Workers need the package importable (PYTHONPATH or the install of docs/python.md).
"""

import atexit
import os
import uuid

import helicontrol as hc
from helicontrol import _core

_local = None


def _package_path():
    return os.path.dirname(os.path.dirname(os.path.abspath(hc.__file__)))


def local_client(n_workers=None, threads_per_worker=1, **kwargs):
    """A Client of a new LocalCluster on this machine: ``n_workers`` processes (default: the cores),
    each with ``threads_per_worker`` threads; the package's folder is put on the workers' PYTHONPATH."""
    from dask.distributed import Client, LocalCluster

    path = os.pathsep.join(p for p in (_package_path(), os.environ.get("PYTHONPATH", "")) if p)
    cluster = LocalCluster(n_workers=n_workers or os.cpu_count() or 1, threads_per_worker=threads_per_worker,
                           processes=True, dashboard_address=None, env={"PYTHONPATH": path}, **kwargs)
    return Client(cluster)


def default_client():
    """The embedded LocalCluster's client, made on first use and closed at exit."""
    global _local
    if _local is None:
        _local = local_client()
        atexit.register(_close_local)
    return _local


def _close_local():
    global _local
    if _local is not None:
        cluster = _local.cluster
        _local.close()
        if cluster is not None:
            cluster.close()
        _local = None


def _client(client):
    return default_client() if client is None else client


def _batches(n, batch_size, client):
    """Index ranges of about 4 batches per worker (at least one flight each)."""
    if batch_size is None:
        workers = max(1, len(client.scheduler_info().get("workers", {})))
        batch_size = max(1, -(-n // (4 * workers)))
    if not isinstance(batch_size, int) or isinstance(batch_size, bool) or batch_size < 1:
        raise ValueError("batch_size = %r: must be an int >= 1" % (batch_size,))
    return [(i, min(n, i + batch_size)) for i in range(0, n, batch_size)]


def _submit(client, fn, *args):
    return client.submit(fn, *args, pure=False, key="helicontrol-%s-%s" % (fn.__name__.strip("_"), uuid.uuid4().hex))


def _fly_batch(batch, threads, log, decimate, columns):
    return _core.fly_many(batch, threads, log, decimate, columns, None)


def fly_many(items, client=None, batch_size=None, threads_per_task=1, log=False, decimate=1, columns=None,
             progress=None):
    """``helicontrol.fly_many`` on a Dask client: the items in batches of ``batch_size`` flights
    (default: about four batches per worker), each batch a task flown on ``threads_per_task`` C++
    threads. The Flights in the items' order, bit-identical to the local batch."""
    client = _client(client)
    batch = hc._items(items)
    ranges = _batches(len(batch), batch_size, client)
    futures = [_submit(client, _fly_batch, batch[a:b], threads_per_task, bool(log), decimate, columns) for a, b in ranges]
    results = _gather(client, futures, [b - a for a, b in ranges], progress, "fly_many")
    flat = [r for part in results for r in part]
    return [hc._flight(r, decimate, "items[%d]: " % i) for i, r in enumerate(flat)]


def campaign(scenario, controllers, seeds, client=None, batch_size=None, log=False, decimate=1, columns=None,
             progress=None):
    """A campaign: every controller (ControllerSpec, "NAME" or "NAME/PRESET") on every seed of one
    scenario (a Scenario, a path, a built-in name or a dict), controller-major, flown by fly_many
    on the client. Returns the Flights in that order."""
    sc = hc.scenario(scenario)
    items = [(sc, c, s) for c in controllers for s in seeds]
    return fly_many(items, client, batch_size, 1, log, decimate, columns, progress)


def _gather(client, futures, sizes, progress, label):
    """The futures' results in order, with the progress bar of helicontrol.fly_many."""
    from dask.distributed import as_completed

    update, close = hc._progress(progress, sum(sizes), label)
    try:
        if update is not None:
            done = 0
            index = {f.key: n for f, n in zip(futures, sizes)}
            for f in as_completed(futures):
                done += index[f.key]
                update(done)
        return client.gather(futures)
    finally:
        close()


def _fly_runs_batch(runs, controller, threads):
    return _core.fly_runs(runs, controller, threads)


def objective(controller, w=hc.balanced_weight, runs=None, client=None, batch_size=None,
              protocol=hc.DEFAULT_PROTOCOL, progress=None):
    """``helicontrol.objective`` on a Dask client: the training runs in batches, scored on the
    workers, J(p, w) and its parts computed from the scores by the C++ objective."""
    client = _client(client)
    runs = hc.training_runs(protocol) if runs is None else list(runs)
    ranges = _batches(len(runs), batch_size, client)
    futures = [_submit(client, _fly_runs_batch, runs[a:b], controller, 1) for a, b in ranges]
    scores = [s for part in _gather(client, futures, [b - a for a, b in ranges], progress, "objective") for s in part]
    parts = hc.protocol_objective(runs, scores, w)
    parts["scores"] = scores
    return parts


def objectives(controllers, w=hc.balanced_weight, runs=None, client=None, batch_size=None,
               protocol=hc.DEFAULT_PROTOCOL, progress=None):
    """The objective of several ControllerSpecs at once (one pass over the cluster): a list of the
    results of objective(), in order."""
    client = _client(client)
    runs = hc.training_runs(protocol) if runs is None else list(runs)
    ranges = _batches(len(runs), batch_size, client)
    futures, sizes = [], []
    for c in controllers:
        for a, b in ranges:
            futures.append(_submit(client, _fly_runs_batch, runs[a:b], c, 1))
            sizes.append(b - a)
    parts = _gather(client, futures, sizes, progress, "objectives")
    out = []
    for k in range(len(controllers)):
        scores = [s for part in parts[k * len(ranges):(k + 1) * len(ranges)] for s in part]
        o = hc.protocol_objective(runs, scores, w)
        o["scores"] = scores
        out.append(o)
    return out


def _suite_shard(flights, sets, shard, count):
    return _core.run_suite(flights, sets, 1, shard, count)


def suite(sets=None, flights=None, client=None, tasks=None, protocol=hc.DEFAULT_PROTOCOL, seeds_from=None,
          progress=None):
    """``helicontrol.suite`` on a Dask client: ``tasks`` shards (default: four per worker), each a
    task that flies items i with i % tasks == shard; the records are put back in the single run's
    order and summarised by the C++ suite summary."""
    client = _client(client)
    flights = hc.evaluation_flights(protocol) if flights is None else [hc.scenario(f) for f in flights]
    if seeds_from is not None:
        flights = [f.changed({"seeds": list(range(int(seeds_from), int(seeds_from) + 20))}) for f in flights]
    sets = _core.suite_sets() if sets is None else list(sets)
    total = sum(len(f.seeds) for f in flights) * len(sets)
    if tasks is None:
        tasks = max(1, min(total, 4 * max(1, len(client.scheduler_info().get("workers", {})))))
    futures = [_submit(client, _suite_shard, flights, sets, i, tasks) for i in range(tasks)]
    sizes = [len(range(i, total, tasks)) for i in range(tasks)]
    shards = _gather(client, futures, sizes, progress, "suite")
    runs = [None] * total
    for i, part in enumerate(shards):
        for k, record in enumerate(part):
            runs[i + k * tasks] = record
    return hc.suite_record(flights, sets, runs)
