"""Property test (hypothesis, derandomized): random dicts and values fed to the scenario, plan and
knob setters and to Controller.step raise only ValueError or TypeError, never crash the
interpreter, and every command the controller returns keeps the safety contract (docs/safety.md,
clause 1): finite, and the saturated and applied commands inside the input box."""

import math

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import helicontrol as hc

SETTINGS = settings(derandomize=True, database=None, deadline=None, max_examples=150,
                    suppress_health_check=[HealthCheck.too_slow])

FLOATS = st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.sampled_from([0.0, -0.0, 1e308, -1e308, 5e-324]))
SCALARS = st.one_of(st.none(), st.booleans(), st.integers(min_value=-2 ** 70, max_value=2 ** 70), FLOATS,
                    st.text(max_size=8))
VALUES = st.recursive(SCALARS, lambda inner: st.one_of(st.lists(inner, max_size=5),
                                                        st.dictionaries(st.text(max_size=6), inner, max_size=4)),
                      max_leaves=12)


def key_paths(d, prefix=()):
    """Every key path of a nested dict (the file format's keys)."""
    for k, v in d.items():
        yield prefix + (k,)
        if isinstance(v, dict):
            yield from key_paths(v, prefix + (k,))


BASE = hc.scenario("examples/scenarios/large_pitch.json").to_dict()
PATHS = sorted(set(key_paths(BASE)) | {("reference", "waypoints"), ("reference", "shape"), ("reference", "polynomial"),
                                       ("reference", "track"), ("faults",), ("wind", "gusts"), ("base",)})


def with_value(d, path, value):
    node = d
    for k in path[:-1]:
        if not isinstance(node.get(k), dict):
            node[k] = {}
        node = node[k]
    node[path[-1]] = value
    return d


@st.composite
def scenario_dicts(draw):
    d = {}
    for _ in range(draw(st.integers(1, 4))):
        path = draw(st.sampled_from(PATHS))
        d = with_value(d, path, draw(VALUES))
    if draw(st.booleans()):
        d[draw(st.text(max_size=5))] = draw(VALUES)
    return d


@SETTINGS
@given(scenario_dicts())
def test_random_scenario_dicts_raise_only_value_or_type_errors(d):
    try:
        sc = hc.scenario(d)
    except (ValueError, TypeError):
        return
    assert sc.ticks > 0  # accepted: a scenario that can be asked about


@SETTINGS
@given(st.sampled_from(PATHS), VALUES)
def test_random_changes_raise_only_value_or_type_errors(path, value):
    try:
        hc.scenario("examples/scenarios/large_pitch.json").changed(with_value({}, path, value))
    except (ValueError, TypeError):
        pass


PLAN_KINDS = ["waypoints", "shape", "polynomial", "track", "hold", "paper"]


@SETTINGS
@given(st.sampled_from(PLAN_KINDS), VALUES, st.lists(FLOATS, max_size=4))
def test_random_plans_raise_only_value_or_type_errors(kind, body, times):
    try:
        p = hc.plan({"profile": kind, "derivatives": "analytic", kind.replace("-", "_"): body})
        p.sample(np.array(times, dtype=float))
    except (ValueError, TypeError):
        pass


ENTRIES = hc.controllers()


@SETTINGS
@given(st.sampled_from(ENTRIES), st.data())
def test_random_knobs_raise_only_value_or_type_errors(entry, data):
    keys = list(entry["knobs"]) + ["not_a_knob"]
    gains = data.draw(st.dictionaries(st.sampled_from(keys), st.one_of(FLOATS, SCALARS, VALUES), max_size=4))
    try:
        c = hc.controller(entry["name"], entry["presets"][-1]["name"], gains=gains)
    except (ValueError, TypeError):
        return
    for k, v in gains.items():  # accepted: every value inside its range
        lo, hi = entry["knobs"][k]["lo"], entry["knobs"][k]["hi"]
        assert lo <= c.knobs()[k] <= hi and c.knobs()[k] == v


def in_box(cmd, limits):
    for u in (cmd.saturated, cmd.applied):
        if not (np.all(np.isfinite(u)) and limits["T_min"] <= u[0] <= limits["M_t"]):
            return False
        if np.any(np.abs(u[1:]) > np.array(limits["M_r"])):
            return False
    return bool(np.all(np.isfinite(cmd.commanded)))


WILD = st.one_of(FLOATS, st.floats(min_value=-20, max_value=20))
HOVER = hc.measurement_vector([0, 0, -3.5])


@settings(derandomize=True, database=None, deadline=None, max_examples=60)
@given(st.sampled_from(ENTRIES), st.lists(st.tuples(st.lists(WILD, min_size=12, max_size=12),
                                                    st.lists(WILD, min_size=18, max_size=18),
                                                    st.booleans()), min_size=1, max_size=25))
def test_step_keeps_the_safety_contract(entry, ticks):
    preset = "balanced" if "balanced" in hc.presets(entry["name"]) else entry["presets"][0]["name"]
    ctl = hc.controller(entry["name"], preset).build()
    limits = ctl.limits()
    ctl.reset(HOVER)
    r0 = hc.reference_vector([0, 0, -3.5])
    for y, r, near_hover in ticks:
        y = np.array(y)
        if near_hover:  # mostly plausible flight, with a few wild fields
            y = np.where(np.abs(y) < 0.5, HOVER + y, y)
        cmd = ctl.step(y, np.array(r) if not near_hover else r0 + np.where(np.abs(r) < 1, r, 0.0))
        assert in_box(cmd, limits), (cmd.commanded, cmd.saturated, cmd.applied, cmd.status)


@SETTINGS
@given(VALUES, VALUES)
def test_step_with_random_objects_raises_only_value_or_type_errors(y, r):
    ctl = hc.controller("dob-csmc", "balanced").build()
    ctl.reset(HOVER)
    try:
        cmd = ctl.step(y, r)
    except (ValueError, TypeError):
        return
    assert in_box(cmd, ctl.limits())
