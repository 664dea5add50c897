"""Shared fixtures of the package's tests (docs/python.md): the tests run from the source tree
(the scenario files and protocol folders are read by relative paths, as heli-sim reads them) and
compare with the heli-sim built from the same tree (HELI_SIM, set by ctest)."""

import json
import os
import subprocess

import pytest

try:  # no example database in the source tree: the property test is derandomized (seeded)
    from hypothesis import settings as _settings

    from hypothesis.configuration import set_hypothesis_home_dir

    _settings.register_profile("helicontrol", database=None, derandomize=True)
    _settings.load_profile("helicontrol")
    set_hypothesis_home_dir(os.path.join(os.getcwd(), ".hypothesis"))  # the build folder ctest runs in
except ImportError:
    pass


SOURCE = os.environ.get("HELICONTROL_SOURCE_DIR", os.path.dirname(os.path.dirname(os.path.dirname(__file__))))
os.chdir(SOURCE)

#: Three shipped scenarios of the bit-identity tests: a large start offset, a large pitch and a
#: recorded track (its CSV read relative to the scenario file).
SCENARIOS = ["examples/scenarios/large_offset.json", "examples/scenarios/large_pitch.json",
             "examples/scenarios/recorded_track.json"]


def heli_sim_path():
    path = os.environ.get("HELI_SIM")
    if not path or not os.path.exists(path):
        pytest.skip("HELI_SIM is not set to a built heli-sim (ctest sets it)")
    return path


@pytest.fixture(scope="session")
def heli_sim():
    return heli_sim_path()


def run_heli_sim(args, check=True):
    """heli-sim with the arguments; (exit code, stdout, stderr)."""
    p = subprocess.run([heli_sim_path()] + args, capture_output=True, text=True, timeout=600)
    if check and p.returncode not in (0, 1):
        raise AssertionError("heli-sim %s failed (%d): %s" % (" ".join(args), p.returncode, p.stderr))
    return p.returncode, p.stdout, p.stderr


def heli_sim_run(tmp_path, scenario, controller=None, preset=None, seed=None, latency=None):
    """heli-sim run's summary (dict) and log.csv's header and rows (lists of strings)."""
    out = tmp_path / ("run-%s-%s-%s" % (os.path.basename(scenario), controller, preset))
    args = ["run", "--scenario", scenario, "--out", str(out)]
    if controller:
        args += ["--controller", controller]
    if preset:
        args += ["--preset", preset]
    if seed is not None:
        args += ["--seed", str(seed)]
    if latency is not None:
        args += ["--latency-ticks", str(latency)]
    run_heli_sim(args)
    with open(out / "summary.json") as f:
        summary = json.load(f)
    with open(out / "log.csv") as f:
        lines = f.read().splitlines()
    return summary, lines[0].split(","), [l.split(",") for l in lines[1:]]


def flying_preset(entry):
    """The preset the tests fly a controller with: balanced where it has one, else its first."""
    names = [p["name"] for p in entry["presets"]]
    return "balanced" if "balanced" in names else names[0]
