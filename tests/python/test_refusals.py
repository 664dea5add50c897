"""Bad input raises ValueError, TypeError or FileNotFoundError with the C++ message, never a crash:
scenario dicts are refused exactly as heli-sim refuses the same file, knobs outside their range,
bad seeds, missing files, wrong types and wrong shapes."""

import json
import math

import numpy as np
import pytest

import helicontrol as hc
from conftest import run_heli_sim

BAD_SCENARIOS = [
    {"duration_s": -1},
    {"duration_s": "long"},
    {"reference": {"profil": "hold"}},
    {"reference": {"profile": "spiral"}},
    {"seeds": [1, -2]},
    {"plant": {"mass_scale": 20.0, "actuator_tau_s": [0.1, 0.1]}},
    {"wind": {"gusts": [{"start_s": 1.0, "rise_s": 0.0}]}},
    {"faults": [{"start_s": 1.0}]},
    {"reference": {"profile": "waypoints", "waypoints": {"points": [{"yaw_rad": 1.0}]}}},
    {"sensors": {"position": {"noise_std": "high"}}},
    {"base": "paper"},
]


@pytest.mark.parametrize("bad", BAD_SCENARIOS, ids=[json.dumps(b)[:40] for b in BAD_SCENARIOS])
def test_scenario_dict_refused_as_the_file_reader_refuses(tmp_path, heli_sim, bad):
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(bad))
    code, _, err = run_heli_sim(["run", "--scenario", str(path), "--out", str(tmp_path / "out")], check=False)
    assert code == 2
    expected = err.split("refused:\n", 1)[1].rstrip("\n").splitlines()
    with pytest.raises(ValueError) as e:
        hc.scenario(bad)
    assert str(e.value).split("refused:\n", 1)[1].splitlines() == expected
    with pytest.raises(ValueError) as e:  # the file through the package: the same lines
        hc.scenario(str(path))
    assert str(e.value).split("refused:\n", 1)[1].splitlines() == expected


def test_changes_refused_with_key_paths():
    sc = hc.scenario("paper-benchmark")
    with pytest.raises(ValueError, match=r"duration_s: 0: must lie in \(0, 36000\)"):
        sc.changed({"duration_s": 0})
    with pytest.raises(ValueError, match=r"base: not a change"):
        sc.changed({"base": "tuning"})
    with pytest.raises(ValueError, match=r"reference.hold.position_m\[0\] = nan: must be a finite number"):
        sc.changed({"reference": {"hold": {"position_m": [math.nan, 0, 0]}}})
    with pytest.raises(TypeError, match=r"wind.w20_mps: a object is not a value of the file format"):
        sc.changed({"wind": {"w20_mps": object()}})
    with pytest.raises(TypeError, match=r"key 3 is a int, not a string"):
        sc.changed({3: 1})
    with pytest.raises(TypeError, match=r"changes: expected a dict"):
        sc.changed([1, 2])


def test_missing_files():
    with pytest.raises(FileNotFoundError, match=r"cannot read no/such.json"):
        hc.scenario("no/such.json")
    with pytest.raises(FileNotFoundError, match=r"no/such/training: no such folder"):
        hc.training_runs("no/such")
    with pytest.raises(ValueError, match=r"reference.track.csv: .*missing.csv"):
        hc.scenario({"reference": {"profile": "track", "track": {"csv": "missing.csv"}}})


def test_bad_json_file(tmp_path):
    path = tmp_path / "broken.json"
    path.write_text("{\"duration_s\": ")
    with pytest.raises(ValueError, match=r"not valid JSON"):
        hc.scenario(str(path))


def test_controller_refusals_name_the_key_and_the_rule():
    with pytest.raises(ValueError, match=r'controller.name: "lqr" is not one of "di-enmpc"'):
        hc.controller("lqr")
    with pytest.raises(ValueError, match=r'controller.preset: "fast" is not a preset of enmpc \(paper, tuned'):
        hc.controller("enmpc", "fast")
    lo, hi = hc.knobs("di-enmpc")["eps_t"]["lo"], hc.knobs("di-enmpc")["eps_t"]["hi"]
    with pytest.raises(ValueError, match=r"controller.gains.eps_t: 100: must lie in \[%g, %g\]" % (lo, hi)):
        hc.controller("di-enmpc", "balanced", gains={"eps_t": 100.0})
    with pytest.raises(ValueError, match=r"controller.gains.nope: unknown key"):
        hc.controller("di-enmpc", "balanced", gains={"nope": 1.0})
    with pytest.raises(ValueError, match=r"controller.latency_ticks: 9: must lie in \[0, 8\]"):
        hc.controller("di-enmpc", "balanced", latency_ticks=9)
    with pytest.raises(ValueError, match=r"controller.gains.eps_t: expected a number, got a string"):
        hc.controller("di-enmpc", "balanced", gains={"eps_t": "1"})
    with pytest.raises(TypeError, match=r"expected a controller name"):
        hc.knobs(3)


def test_controller_refusal_is_heli_sims(tmp_path, heli_sim):
    gains = tmp_path / "gains.json"
    gains.write_text(json.dumps({"eps_t": 100.0, "eps_r": -1}))
    code, _, err = run_heli_sim(["run", "--scenario", "examples/scenarios/large_pitch.json", "--controller", "di-enmpc",
                                 "--preset", "balanced", "--gains", str(gains), "--out", str(tmp_path / "o")], check=False)
    assert code == 2
    sc = hc.scenario("examples/scenarios/large_pitch.json")
    with pytest.raises(ValueError) as e:
        sc.controller(name="di-enmpc", preset="balanced", gains={"eps_t": 100.0, "eps_r": -1})
    assert "heli-sim: " + str(e.value) + "\n" == err


@pytest.mark.parametrize("seed,error,text", [
    (-1, ValueError, r"seed = -1: must be in \[0, 2\^64\)"),
    (2 ** 64, ValueError, r"seed = 18446744073709551616"),
    (1.5, TypeError, r"seed: expected an int, got a float"),
    (True, TypeError, r"seed: expected an int, got a bool"),
    ("1", TypeError, r"seed: expected an int, got a str"),
])
def test_bad_seeds(seed, error, text):
    with pytest.raises(error, match=text):
        hc.fly("examples/scenarios/large_pitch.json", "enmpc/balanced", seed=seed)
    with pytest.raises(error, match=r"items\[1\]\[2\]: " + text):
        hc.fly_many([("examples/scenarios/large_pitch.json", "enmpc/balanced", 1),
                     ("examples/scenarios/large_pitch.json", "enmpc/balanced", seed)], progress=False)


def test_bad_flight_options():
    sc = "examples/scenarios/large_pitch.json"
    with pytest.raises(ValueError, match=r"decimate = 0: must be >= 1"):
        hc.fly(sc, "enmpc/balanced", decimate=0)
    with pytest.raises(ValueError, match=r'columns: "height" is not a column of'):
        hc.fly(sc, "enmpc/balanced", columns=["t", "height"])
    with pytest.raises(TypeError, match=r"columns: expected a list"):
        hc.fly(sc, "enmpc/balanced", columns="t")
    with pytest.raises(ValueError, match=r"threads = 0: must be in \[1, 1024\]"):
        hc.fly_many([(sc, "enmpc/balanced", 1)], threads=0)
    with pytest.raises(TypeError, match=r"controller: expected a ControllerSpec"):
        hc.fly(sc, 42)
    with pytest.raises(TypeError, match=r"items\[0\]: expected \(scenario, controller"):
        hc.fly_many([sc])
    with pytest.raises(TypeError, match=r"scenario: expected a built-in name, a path or a dict"):
        hc.fly(3.0)
    with pytest.raises(KeyError, match=r'"height" is not a column'):
        hc.fly(sc, "enmpc/balanced", columns=["t"]).log["height"]


def test_bad_step_inputs():
    ctl = hc.controller("enmpc", "balanced").build()
    y = hc.measurement_vector([0, 0, -3.5])
    r = hc.reference_vector([0, 0, -3.5])
    with pytest.raises(ValueError, match=r"call reset\(y\) first"):
        ctl.step(y, r)
    ctl.reset(y)
    with pytest.raises(ValueError, match=r"y \(position, velocity, euler, body_rate\): expected 12 numbers, got 11"):
        ctl.step(y[:11], r)
    with pytest.raises(ValueError, match=r"r \(position, .*\): expected 18 numbers, got 36 in 2"):
        ctl.step(y, np.zeros((2, 18)))
    with pytest.raises(TypeError, match=r"expected 12 numbers, got a str"):
        ctl.step("y", r)
    with pytest.raises(TypeError, match=r"expected 18 numbers, got a NoneType"):
        ctl.step(y, None)
    with pytest.raises(TypeError, match=r"expected 12 numbers, got a list"):
        ctl.reset([1, 2, "x"] * 4)


def test_bad_plans():
    with pytest.raises(ValueError, match=r"reference.waypoints.points\[0\].position_m: is required"):
        hc.plan({"profile": "waypoints", "waypoints": {"points": [{"yaw_rad": 0.0}]}})
    with pytest.raises(TypeError, match=r"reference: expected a dict"):
        hc.plan("waypoints")
    p = hc.plan({"profile": "shape", "derivatives": "analytic", "shape": {"kind": "circle", "radius_m": 2.0}})
    with pytest.raises(ValueError, match=r"t\[1\] = inf: must be finite"):
        p.sample(np.array([0.0, np.inf]))
    with pytest.raises(TypeError, match=r"t: expected an array of times"):
        p.sample("now")
    with pytest.raises(ValueError, match=r"k\[0\] = -1: must be >= 0"):
        p.sample_ticks([-1])


def test_objective_refusals():
    runs = hc.training_runs()
    scores = hc.fly_runs(runs[:2], hc.controller("enmpc", "balanced"), threads=1)
    with pytest.raises(ValueError, match=r"scores: 2 scores for 64 runs"):
        hc.protocol_objective(runs, scores)
    with pytest.raises(ValueError, match=r"w = -1.000000: must be finite and >= 0"):
        hc.protocol_objective(runs[:2], scores, -1.0)
    with pytest.raises(ValueError, match=r"shard 2/2: needs 0 <= shard < count"):
        hc.suite(shard=2, count=2)
