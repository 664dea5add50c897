"""fly() against heli-sim run: for every controller of the table on three shipped scenarios, the
summary is the same numbers bit for bit and the log's arrays are log.csv's columns (the first and
last 200 rows printed character for character as log.csv prints them, every row within the
rounding of its 10 printed digits)."""

import numpy as np
import pytest

import helicontrol as hc
from conftest import SCENARIOS, flying_preset, heli_sim_run


def csv_text(values):
    """An array's values as log.csv writes them (std::ostream, precision 10: printf's %.10g)."""
    if values.dtype.kind in "iu":
        return [str(int(v)) for v in values]
    return ["%.10g" % v for v in values]


CASES = [(s, e["name"], flying_preset(e)) for s in SCENARIOS for e in hc.controllers()]


@pytest.mark.parametrize("scenario,name,preset", CASES)
def test_fly_matches_heli_sim_run(tmp_path, heli_sim, scenario, name, preset):
    summary, header, rows = heli_sim_run(tmp_path, scenario, name, preset)
    flight = hc.fly(scenario, "%s/%s" % (name, preset))
    assert flight.summary == summary
    # The same floats, not only the same text: JSON keeps every bit of a double.
    for key in ("rmse_total", "rmse_x", "rmse_y", "rmse_z", "rmse_psi", "peak_tilt_rad"):
        assert np.float64(flight.summary[key]).tobytes() == np.float64(summary[key]).tobytes()
    assert flight.log.columns == header
    assert len(flight.log) == len(rows)
    columns = list(zip(*rows))
    ends = list(range(200)) + list(range(len(rows) - 200, len(rows)))
    for i, name_ in enumerate(header):
        ours, text = flight.log[name_], columns[i]
        # The first and last 200 rows printed as log.csv prints them, character for character...
        assert csv_text(ours[ends]) == [text[k] for k in ends], name_
        # ... and every row within the rounding of its 10 significant digits.
        theirs = np.array(text, dtype=float)
        assert np.all(np.abs(theirs - ours) <= 5e-10 * np.abs(ours)), name_


def test_seed_and_latency_as_heli_sim(tmp_path, heli_sim):
    scenario = "examples/scenarios/latency_compensated.json"
    summary, _, _ = heli_sim_run(tmp_path, scenario, "di-enmpc", "balanced", seed=7, latency=2)
    sc = hc.scenario(scenario)
    flight = hc.fly(sc, sc.controller(name="di-enmpc", preset="balanced", latency_ticks=2), seed=7, log=False)
    assert flight.summary == summary
    assert flight.log is None


def test_scenario_section_as_heli_sim(tmp_path, heli_sim):
    scenario = "examples/scenarios/latency_compensated.json"
    summary, _, _ = heli_sim_run(tmp_path, scenario)
    assert hc.fly(scenario, log=False).summary == summary


def test_builtin_scenario_as_heli_sim(tmp_path, heli_sim):
    """The built-in paper benchmark written by heli-sim scenario and read back flies the same."""
    from conftest import run_heli_sim
    _, text, _ = run_heli_sim(["scenario", "--name", "paper-benchmark"])
    path = tmp_path / "paper.json"
    path.write_text(text)
    summary, _, _ = heli_sim_run(tmp_path, str(path), "enmpc", "balanced", seed=3)
    assert hc.fly("paper-benchmark", "enmpc/balanced", seed=3, log=False).summary == summary
