"""The examples of examples/python run as a user runs them, and say what they should: the Table I
flight of the balanced presets with its plot (RMSe as fly's), the 200-flight campaign on a
LocalCluster with its histogram, and the controller stepped from Python matching the simulator."""

import os
import re
import subprocess
import sys

import helicontrol as hc


def run(name, *args):
    p = subprocess.run([sys.executable, os.path.join("examples", "python", name)] + list(args), capture_output=True,
                       text=True, timeout=240, env=dict(os.environ))
    assert p.returncode == 0, p.stderr
    return p.stdout


def test_table1_balanced(tmp_path):
    out = run("table1_balanced.py", "--out", str(tmp_path))
    assert (tmp_path / "table1_balanced_positions.png").stat().st_size > 10000
    for name in ("di-enmpc", "enmpc", "dob-csmc"):
        rmse = float(re.search(r"^%s\s+balanced  RMSe ([\d.]+)" % name, out, re.M).group(1))
        assert "%.4f" % rmse == "%.4f" % hc.fly("paper-benchmark", name + "/balanced", seed=1, log=False).summary["rmse_total"]


def test_campaign_histogram(tmp_path):
    out = run("campaign_histogram.py", "--out", str(tmp_path), "--workers", "2")
    assert re.search(r"^200 flights, \d+ diverged; RMSe mean [\d.]+", out, re.M), out
    assert (tmp_path / "campaign_rmse_histogram.png").stat().st_size > 10000


def test_step_controller():
    out = run("step_controller.py")
    m = re.search(r"stepped from Python for (\d+) ticks: (\d+) commands identical", out)
    assert m and m.group(1) == m.group(2) == "6250", out
    assert "measurement_rejected, bad_velocity" in out and "command held: True" in out
