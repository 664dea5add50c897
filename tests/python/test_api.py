"""The package's API against the C++ tools: the controller table as heli-sim lists it, scenarios
from files, built-ins and dicts, the stepping controller, plans, fly_many's determinism, the log's
decimation and columns, the protocol's objective and the suite's records as heli-sim computes them."""

import json
import math
import pickle
import re

import numpy as np
import pytest

import helicontrol as hc
from conftest import SCENARIOS, run_heli_sim


# ---- the controller table ----------------------------------------------------------------------

def test_table_is_heli_sims(heli_sim):
    _, text, _ = run_heli_sim(["controllers"])
    listed = re.findall(r"^(\S+): (\d+) knobs, latency compensation (yes|no)", text, re.M)
    table = hc.controllers()
    assert [(e["name"], str(len(e["knobs"])), "yes" if e["latency_compensation"] else "no") for e in table] == listed
    for e in table:
        block = ("\n" + text).split("\n" + e["name"] + ":", 1)[1].split("\n", 1)[1]
        presets = re.findall(r"^  (\S+)(  \[Table I\])?", block, re.M)[:len(e["presets"])]
        assert [(p["name"], bool(p["table1"])) for p in e["presets"]] == [(n, bool(t)) for n, t in presets]


def test_knobs_have_heli_sims_ranges(heli_sim):
    _, text, _ = run_heli_sim(["knobs"])
    rows = re.findall(r"^(\S+)  (\S+)  \[([^,]+), ([^\]]+)\]", text, re.M)
    ours = [(e["name"], k, "%g" % v["lo"], "%g" % v["hi"]) for e in hc.controllers() for k, v in e["knobs"].items()]
    assert ours == [(c, k, lo, hi) for c, k, lo, hi in rows]
    assert hc.knobs("di-enmpc")["eps_t"]["lo"] < hc.knobs("di-enmpc")["eps_t"]["hi"]
    assert "balanced" in hc.presets("enmpc")


def test_controller_spec():
    c = hc.controller("di-enmpc", "balanced", gains={"eps_t": 1.5}, latency_ticks=2, latency_servo_tau_s=[0.05] * 4)
    assert (c.name, c.preset, c.id, c.latency_ticks, c.has_latency_compensation) == ("di-enmpc", "balanced",
                                                                                     "di-enmpc/balanced", 2, True)
    assert c.knobs()["eps_t"] == 1.5
    assert c.knobs()["eps_r"] == hc.controller("di-enmpc", "balanced").knobs()["eps_r"]
    limits = c.limits()
    assert limits["T_min"] < limits["M_t"] and len(limits["M_r"]) == 3
    again = pickle.loads(pickle.dumps(c))
    assert again.section == c.section and again.knobs() == c.knobs()
    for e in hc.controllers():
        assert hc.controller(e["name"], e["presets"][0]["name"]).has_latency_compensation == e["latency_compensation"]


# ---- scenarios ---------------------------------------------------------------------------------

def test_scenarios_from_files_builtins_and_dicts():
    sc = hc.scenario(SCENARIOS[0])
    assert sc.name == "large-offset" or sc.name
    assert sc.ticks == round(sc.duration_s / sc.control_period_s)
    same = hc.Scenario.from_dict(sc.to_dict(), sc.folder)
    f1 = hc.fly(sc, "enmpc/balanced", log=False)
    assert hc.fly(same, "enmpc/balanced", log=False).summary == f1.summary
    assert hc.fly(pickle.loads(pickle.dumps(sc)), "enmpc/balanced", log=False).summary == f1.summary
    assert hc.scenario("tuning").name == "tuning"
    shorter = sc.changed({"duration_s": 5.0, "seeds": [4, 5]})
    assert (shorter.duration_s, shorter.seeds, sc.duration_s) == (5.0, [4, 5], 25.0)
    flight = hc.fly(shorter, "enmpc/balanced")
    assert flight.summary["seed"] == 4 and flight.summary["ticks"] == 1250 and len(flight.log) == 1250
    d = hc.scenario("paper-benchmark").to_dict()
    d["duration_s"] = 2.0
    assert hc.scenario(d).duration_s == 2.0


def test_scenario_controller_section():
    sc = hc.scenario("examples/scenarios/latency_compensated.json")
    assert sc.controller_section["latency_ticks"] == 3
    c = sc.controller(name="enmpc", preset="balanced")
    assert (c.name, c.latency_ticks) == ("enmpc", 3)


# ---- the stepping controller -------------------------------------------------------------------

def test_step_from_python_is_the_simulators_controller():
    """Driving a controller by hand with the logged measurements and references of a flight gives
    the logged commands (the simulator calls the same controller the same way)."""
    flight = hc.fly(SCENARIOS[1], "dob-csmc/balanced", columns=None)
    log = flight.log
    plan = hc.scenario(SCENARIOS[1]).plan()
    ticks = plan.sample_ticks(np.arange(400))
    ctl = hc.controller("dob-csmc", "balanced").build()
    meas = ["meas_" + c for c in ("x", "y", "z", "vx", "vy", "vz", "phi", "theta", "psi", "p", "q", "r")]
    y0 = np.array([log[c][0] for c in meas])
    ctl.reset(y0)
    for k in range(400):
        y = np.array([log[c][k] for c in meas])
        r = hc.reference_vector(ticks["position"][k], ticks["velocity"][k], ticks["acceleration"][k],
                                ticks["jerk"][k], ticks["snap"][k], ticks["yaw"][k], ticks["yaw_rate"][k],
                                ticks["yaw_acceleration"][k])
        cmd = ctl.step(y, r)
        assert cmd.status == log["status"][k]
        np.testing.assert_array_equal(cmd.applied, [log["app_" + u][k] for u in ("T_m", "T_t", "a1s", "b1s")])


def test_step_reports_a_rejected_measurement():
    ctl = hc.controller("di-enmpc", "balanced").build()
    y = hc.measurement_vector([0, 0, -3.5])
    r = hc.reference_vector([0, 0, -3.5])
    ctl.reset(y)
    good = ctl.step(y, r)
    bad = y.copy()
    bad[0] = math.nan
    cmd = ctl.step(bad, r)
    assert cmd.status & hc.status_bits["measurement_rejected"] and cmd.status & hc.status_bits["bad_position"]
    assert "measurement_rejected" in hc.status_names(cmd.status)
    np.testing.assert_array_equal(cmd.applied, good.applied)
    assert cmd.rejected_ticks == 1 and set(cmd.diagnostics) == set(ctl.diagnostic_names)


# ---- plans -------------------------------------------------------------------------------------

WAYPOINTS = {"profile": "waypoints", "derivatives": "analytic",
             "waypoints": {"start_s": 1.0, "continuity": "snap",
                           "points": [{"position_m": [0, 0, -3]}, {"position_m": [4, 2, -4], "yaw_rad": 0.5},
                                      {"position_m": [0, 4, -3], "hold_s": 1.0}]}}


def test_plan_sampled_in_time():
    p = hc.plan(WAYPOINTS)
    t = np.linspace(0.0, 20.0, 2001)
    s = p.sample(t)
    assert s["position"].shape == (2001, 3) and s["yaw"].shape == (2001,)
    np.testing.assert_allclose(s["position"][0], [0, 0, -3])
    # Derivatives by central differences of the position, to the snap.
    h = 1e-3
    for lower, upper in (("position", "velocity"), ("velocity", "acceleration"), ("acceleration", "jerk"),
                         ("jerk", "snap")):
        d = (p.sample(t + h)[lower] - p.sample(t - h)[lower]) / (2 * h)
        np.testing.assert_allclose(d, s[upper], atol=2e-3 * max(1.0, np.abs(s[upper]).max()))
    # Its ticks are the same plan at t = k T with analytic derivatives.
    k = np.arange(0, 5000, 7)
    np.testing.assert_array_equal(p.sample_ticks(k)["position"], p.sample(k * 0.004)["position"])


def test_paper_profile_has_ticks_only():
    p = hc.scenario("paper-benchmark").plan()
    assert p.profile == "paper"
    with pytest.raises(ValueError, match="profile of ticks"):
        p.sample(np.array([0.0]))
    assert p.sample_ticks([0, 10000])["position"].shape == (2, 3)


# ---- batches and logs --------------------------------------------------------------------------

def test_fly_many_is_deterministic_for_any_thread_count():
    sc = hc.scenario(SCENARIOS[0])
    items = [(sc, c, s) for c in ("enmpc/balanced", "cascaded-pid/first-principles") for s in (1, 2, 3)]
    one = [f.summary for f in hc.fly_many(items, threads=1, progress=False)]
    two = [f.summary for f in hc.fly_many(items, threads=2, progress=False)]
    many = [f.summary for f in hc.fly_many(items, threads=5, progress=False)]
    assert one == two == many
    assert one[4] == hc.fly(sc, "cascaded-pid/first-principles", seed=2, log=False).summary
    seen = []
    hc.fly_many(items, threads=2, progress=seen.append)
    assert seen[-1] == len(items) and seen == sorted(seen)


def test_log_decimation_columns_and_pandas():
    full = hc.fly(SCENARIOS[1], "enmpc/balanced").log
    tenth = hc.fly(SCENARIOS[1], "enmpc/balanced", decimate=10, columns=["t", "x", "status"]).log
    assert tenth.columns == ["t", "x", "status"] and len(tenth) == (len(full) + 9) // 10
    np.testing.assert_array_equal(tenth["x"], full["x"][::10])
    np.testing.assert_array_equal(tenth["status"], full["status"][::10])
    assert full["tick"].dtype == np.int64 and not full["x"].flags.writeable
    df = full.to_pandas()
    assert list(df.columns) == full.columns and len(df) == len(full)
    batch = hc.fly_many([(SCENARIOS[1], "enmpc/balanced", None)], log=True, decimate=10, progress=False)
    np.testing.assert_array_equal(batch[0].log["x"], tenth["x"])


def test_an_hour_in_memory_without_csv():
    """A one-hour flight held as arrays: 900 000 rows of three columns."""
    hour = hc.scenario("examples/scenarios/large_pitch.json").changed({"duration_s": 3600.0})
    log = hc.fly(hour, "cascaded-pid/first-principles", columns=["t", "x", "z"]).log
    assert len(log) == 900000 and log["t"][-1] == pytest.approx(3599.996)


# ---- the protocol and the suite ----------------------------------------------------------------

def test_objective_is_heli_sims(heli_sim):
    _, text, _ = run_heli_sim(["objective", "--set", "enmpc/balanced", "--weight", "0.3", "--threads", "2"])
    m = re.search(r"J ([\d.]+) \(tracking ([\d.]+), effort ([\d.]+), penalty ([\d.]+)\), (\d+) of (\d+)", text)
    o = hc.objective(hc.controller("enmpc", "balanced"), 0.3, threads=2)
    assert ["%.6f" % o[k] for k in ("J", "tracking", "effort", "penalty")] == list(m.groups()[:4])
    assert (o["diverged"], len(o["scores"])) == (int(m.group(5)), int(m.group(6)))
    runs = hc.training_runs()
    again = hc.protocol_objective(runs, pickle.loads(pickle.dumps(o["scores"])), 0.3)
    assert again["J"] == o["J"]
    assert pickle.loads(pickle.dumps(runs[3])).scenario.to_dict() == runs[3].scenario.to_dict()


def test_suite_records_are_heli_sims(tmp_path, heli_sim):
    # heli-sim writes suite.json before its plots (whose script it may refuse for a small shard).
    run_heli_sim(["suite", "--shard", "3/400", "--threads", "2", "--out", str(tmp_path)], check=False)
    with open(tmp_path / "suite.json") as f:
        record = json.load(f)
    ours = hc.suite(shard=3, count=400, threads=2)
    assert ours["runs"] == record["runs"] and ours["sets"] == record["sets"] and ours["flights"] == record["flights"]
    assert ours["summary"] == record["summary"]
