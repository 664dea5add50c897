"""helicontrol from Python (docs/python.md).

The compiled core (``helicontrol._core``) binds the C++ tool layer that ``heli-sim`` is made of:
scenario files and their reader, the controller table with its presets and knobs, flights scored
online, the benchmark protocol's objective and the evaluation suite. This package adds the Python
face: logs as numpy arrays (and pandas frames), batches with a progress bar, and
``helicontrol.cluster`` for the same batches on a Dask cluster.

Every refusal is an exception with the C++ message: ``ValueError`` for a value the rules refuse
(naming the key path, the value and the rule), ``TypeError`` for a value of the wrong kind,
``FileNotFoundError`` for a missing file.
"""

import os
import sys

import numpy as np

from . import _core
from ._core import (Command, Controller, ControllerSpec, Plan, RunScore, Scenario, TrainingRun, balanced_weight,
                    protocol_version, protocol_weights, status_bits)

__all__ = [
    "Command", "Controller", "ControllerSpec", "Flight", "Log", "Plan", "RunScore", "Scenario", "TrainingRun",
    "balanced_weight", "controller", "controllers", "evaluation_flights", "fly", "fly_many", "fly_runs", "knobs",
    "measurement_vector", "objective", "plan", "presets", "protocol_objective", "protocol_version",
    "protocol_weights", "reference_vector", "scenario", "status_bits", "status_names", "suite", "training_runs",
]

#: The protocol folder heli-sim reads by default (relative to the working directory).
DEFAULT_PROTOCOL = os.path.join("examples", "protocol", "v1")


# ---- the controller table -------------------------------------------------------------------------

def controllers():
    """The controller table: per controller its name, presets (with Table I's marked, their origin
    and whether they fly), knobs with their ranges, and whether it has latency compensation. A
    controller of your own compiled into the module (HELICONTROL_PYTHON_CONTROLLERS,
    docs/python.md) appears here too, after the built-in ones."""
    return _core.controllers()


def _entry(name):
    if not isinstance(name, str):
        raise TypeError("controller: expected a controller name (str), got a %s" % type(name).__name__)
    for e in _core.controllers():
        if e["name"] == name:
            return e
    raise ValueError('controller = "%s": not one of %s' % (name, ", ".join(e["name"] for e in _core.controllers())))


def knobs(name):
    """The knobs of a controller: ``{key: {"lo", "hi", "unit", "sets", "note", "refinement"}}``."""
    return _entry(name)["knobs"]


def presets(name):
    """The preset names of a controller, Table I's first."""
    return [p["name"] for p in _entry(name)["presets"]]


def controller(name, preset=None, gains=None, latency_ticks=None, latency_servo_tau_s=None):
    """A controller of the table with its parameters, read as a scenario's ``"controller"`` section
    (docs/scenarios.md): ``preset`` (default ``"tuned"``), ``gains`` (knob values, range-checked),
    ``latency_ticks`` (0-8) and ``latency_servo_tau_s`` (4 lags, s) for a controller with latency
    compensation."""
    section = {"name": name}
    if preset is not None:
        section["preset"] = preset
    if gains is not None:
        section["gains"] = gains
    if latency_ticks is not None:
        section["latency_ticks"] = latency_ticks
    if latency_servo_tau_s is not None:
        section["latency_servo_tau_s"] = latency_servo_tau_s
    return ControllerSpec.from_section(section)


# ---- scenarios and plans --------------------------------------------------------------------------

def scenario(source):
    """A scenario: a built-in one by name (``"paper-benchmark"``, ``"tuning"``), a file by path, or
    a dict with the file's keys (read and refused as the file reader does)."""
    if isinstance(source, Scenario):
        return source
    if isinstance(source, dict):
        return Scenario.from_dict(source)
    if isinstance(source, os.PathLike):
        source = os.fspath(source)
    if not isinstance(source, str):
        raise TypeError("scenario: expected a built-in name, a path or a dict, got a %s" % type(source).__name__)
    if source in ("paper-benchmark", "tuning"):
        return Scenario.builtin(source)
    return Scenario.load(source)


def plan(reference, control_period_s=0.004):
    """A flight plan from a scenario's ``"reference"`` section as a dict (docs/plans.md);
    ``sample(t)`` evaluates it on a numpy time array, ``sample_ticks(k)`` gives what a controller
    is handed at the ticks k."""
    return Plan.from_dict(reference, control_period_s)


def _vector(name, value, n):
    a = np.asarray(value, dtype=float)
    if a.ndim == 0:
        a = np.full(n, float(a))
    if a.shape != (n,):
        raise ValueError("%s: expected %d numbers, got shape %s" % (name, n, a.shape))
    return a


def measurement_vector(position, velocity=0.0, euler=0.0, body_rate=0.0):
    """The 12-vector ``Controller.step`` reads: position, velocity (NED, m, m/s), Euler angles
    [phi, theta, psi] and body rates [p, q, r] (rad, rad/s)."""
    return np.concatenate([_vector("position", position, 3), _vector("velocity", velocity, 3),
                           _vector("euler", euler, 3), _vector("body_rate", body_rate, 3)])


def reference_vector(position, velocity=0.0, acceleration=0.0, jerk=0.0, snap=0.0, yaw=0.0, yaw_rate=0.0,
                     yaw_acceleration=0.0):
    """The 18-vector reference ``Controller.step`` reads (interface/reference.hpp's order)."""
    return np.concatenate([_vector("position", position, 3), _vector("velocity", velocity, 3),
                           _vector("acceleration", acceleration, 3), _vector("jerk", jerk, 3),
                           _vector("snap", snap, 3), [float(yaw), float(yaw_rate), float(yaw_acceleration)]])


def status_names(bits):
    """The names of the shared status bits set in ``bits`` (interface/controller.hpp); the bits 1-5
    that each controller defines for itself are named ``"controller_bit_<i>"``."""
    bits = int(bits)
    names = [n for n, b in status_bits.items() if bits & b]
    names += ["controller_bit_%d" % i for i in range(1, 8) if bits & (1 << i)]
    return names


# ---- flights --------------------------------------------------------------------------------------

class Log:
    """A flight's rows as numpy arrays, one per column of ``log.csv`` (docs/simulation.md), in its
    order: ``log["x"]``, ``log.columns``. The float columns share one read-only buffer; ``tick``,
    ``status``, ``faults`` and ``rate_limited`` are int64."""

    def __init__(self, arrays, decimate=1):
        self._arrays = arrays
        self.decimate = decimate

    @property
    def columns(self):
        return list(self._arrays)

    def __getitem__(self, name):
        try:
            return self._arrays[name]
        except KeyError:
            raise KeyError('"%s" is not a column of this log (%s)' % (name, ", ".join(self._arrays))) from None

    def __contains__(self, name):
        return name in self._arrays

    def __iter__(self):
        return iter(self._arrays)

    def __len__(self):
        return len(next(iter(self._arrays.values()))) if self._arrays else 0

    def items(self):
        return self._arrays.items()

    def to_pandas(self):
        """The log as a pandas DataFrame (Debian's python3-pandas)."""
        try:
            import pandas
        except ImportError as e:
            raise ImportError("Log.to_pandas needs pandas (Debian: python3-pandas)") from e
        return pandas.DataFrame({k: v for k, v in self._arrays.items()}, columns=self.columns)

    def __repr__(self):
        return "<helicontrol.Log %d rows x %d columns>" % (len(self), len(self._arrays))


class Flight:
    """One flight: ``summary`` (the numbers of ``heli-sim run``'s summary.json) and ``log`` (a
    Log, or None when the rows were not kept)."""

    def __init__(self, summary, log=None):
        self.summary = summary
        self.log = log

    def __repr__(self):
        s = self.summary
        return "<helicontrol.Flight %s/%s on %s, seed %d: RMSe %.4f%s>" % (
            s["controller"], s["gains"], s["scenario"], s["seed"], s["rmse_total"], ", DIVERGED" if s["diverged"] else "")


def _spec(sc, ctrl):
    if ctrl is None:
        return sc.controller()
    if isinstance(ctrl, ControllerSpec):
        return ctrl
    if isinstance(ctrl, str):
        name, _, preset = ctrl.partition("/")
        return sc.controller(name=name, preset=preset)
    raise TypeError("controller: expected a ControllerSpec, \"NAME\" or \"NAME/PRESET\", got a %s" % type(ctrl).__name__)


def _flight(result, decimate, where=""):
    ok, error, summary, arrays = result
    if not ok:
        raise ValueError(where + error)
    return Flight(summary, Log(arrays, decimate) if arrays is not None else None)


def fly(scenario_, controller=None, seed=None, log=True, decimate=1, columns=None):
    """Flies one scenario with one controller and seed as ``heli-sim run`` does (the same summary,
    bit for bit), keeping its rows in memory: every ``decimate``-th tick, the ``columns`` named
    (default: all of log.csv's). ``controller``: a ControllerSpec, ``"NAME"`` or ``"NAME/PRESET"``
    (on top of the scenario's controller section, as heli-sim's --controller and --preset), or None
    for the scenario's own. ``seed``: default the scenario's first."""
    sc = scenario(scenario_)
    spec = _spec(sc, controller)
    return _flight(_core.fly(sc, spec, seed, bool(log), decimate, columns), decimate)


def _progress(progress, total, label):
    """A progress callback and its closer: tqdm on a terminal (progress=None), always (True),
    never (False), or the caller's function of the number of flights done."""
    if progress is False:
        return None, lambda: None
    if callable(progress):
        return progress, lambda: None
    if progress is None and not (hasattr(sys.stderr, "isatty") and sys.stderr.isatty()):
        return None, lambda: None
    try:
        from tqdm import tqdm
    except ImportError:
        return None, lambda: None
    bar = tqdm(total=total, desc=label, unit="flight")

    def update(done):
        bar.update(done - bar.n)

    return update, bar.close


def _items(items):
    out = []
    for i, item in enumerate(items):
        if not isinstance(item, (tuple, list)) or len(item) not in (2, 3):
            raise TypeError("items[%d]: expected (scenario, controller[, seed]), got %r" % (i, item))
        sc = scenario(item[0])
        out.append((sc, _spec(sc, item[1]), item[2] if len(item) == 3 else None))
    return out


def fly_many(items, threads=None, log=False, decimate=1, columns=None, progress=None):
    """Flies a batch of ``(scenario, controller, seed)`` on ``threads`` C++ threads (default: the
    machine's cores) with the interpreter's lock released. Flight i depends on item i alone, so the
    results are the same for any number of threads. A tqdm progress bar is shown on a terminal
    (``progress``: None on a terminal, True, False or a function of the count done). Returns the
    Flights in the items' order; Ctrl-C stops the batch after the flights under way."""
    batch = _items(items)
    update, close = _progress(progress, len(batch), "fly_many")
    try:
        results = _core.fly_many(batch, threads, bool(log), decimate, columns, update)
        if update is not None:
            update(len(batch))
    finally:
        close()
    return [_flight(r, decimate, "items[%d]: " % i) for i, r in enumerate(results)]


# ---- the protocol and the suite -------------------------------------------------------------------

def training_runs(protocol=DEFAULT_PROTOCOL):
    """The protocol's training set (docs/protocol.md): every flight of ``<protocol>/training`` on the
    eight corner plants, one seed per run."""
    return _core.training_runs(os.path.join(os.fspath(protocol), "training"))


def evaluation_flights(protocol=DEFAULT_PROTOCOL):
    """The protocol's evaluation flights (``<protocol>/evaluation``), as Scenarios."""
    return _core.evaluation_flights(os.path.join(os.fspath(protocol), "evaluation"))


def fly_runs(runs, controller_, threads=None):
    """Flies the training runs with a ControllerSpec, scored online: a RunScore per run."""
    return _core.fly_runs(list(runs), controller_, threads)


def protocol_objective(runs, scores, w=balanced_weight):
    """J(p, w) and its parts (docs/protocol.md, "Objective") from the runs' scores:
    ``{"J", "tracking", "effort", "penalty", "diverged"}``."""
    return _core.protocol_objective(list(runs), list(scores), float(w))


def objective(controller_, w=balanced_weight, runs=None, threads=None, protocol=DEFAULT_PROTOCOL):
    """The protocol's objective of a ControllerSpec at the weight w over the training runs (default:
    the protocol folder's): the parts of protocol_objective plus ``"scores"``, the RunScores."""
    runs = training_runs(protocol) if runs is None else list(runs)
    scores = fly_runs(runs, controller_, threads)
    parts = protocol_objective(runs, scores, w)
    parts["scores"] = scores
    return parts


def suite(sets=None, flights=None, threads=None, protocol=DEFAULT_PROTOCOL, seeds_from=None, shard=0, count=1):
    """The evaluation suite (docs/protocol.md, "Evaluation"): every set (default: heli-sim suite's)
    on every flight (default: the protocol's evaluation flights) and each of its seeds
    (``seeds_from``: 20 fresh seeds from that one on). Returns ``{"flights", "sets", "runs",
    "summary"}``: the per-run records and the summary heli-sim suite writes. ``shard``/``count``
    fly only the items i with i % count == shard (the summary is then of those)."""
    flights = evaluation_flights(protocol) if flights is None else [scenario(f) for f in flights]
    if seeds_from is not None:
        flights = [f.changed({"seeds": list(range(int(seeds_from), int(seeds_from) + 20))}) for f in flights]
    sets = _core.suite_sets() if sets is None else list(sets)
    runs = _core.run_suite(flights, sets, threads, shard, count)
    return suite_record(flights, sets, runs)


def suite_record(flights, sets, runs):
    """The suite's record from its per-run records: names, records and the C++ summary."""
    names = [f.name for f in flights]
    ids = [s.id for s in sets]
    return {"flights": names, "sets": ids, "runs": runs,
            "summary": _core.suite_summary(runs, names, ids, _core.compared_suite_sets(ids))}
