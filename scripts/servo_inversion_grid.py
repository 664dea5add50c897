#!/usr/bin/python3
"""The grid that chose the servo-inversion presets of DI-ENMPC (docs/di_enmpc.md, "The servos in
the inversion"), on the protocol's training runs only (its 8 flights on its 8 corners, told 1 tick
and servo lags of 0.05 s; `heli-sim corners`, which also flies the 8 complement corners).

From the `tuned` preset (the first protocol's fast gains: eps_t 0.579 s, alpha_t of phi_d 0.0986
and of theta_d 0.95), with the servo inversion on at the class's nominal lag servo_inversion_tau = 0.05 s, over
  eps_r  in 0.205 (tuned's), 0.22, 0.25, 0.27, 0.30 s
  eps4   in 0.04, 0.07 (tuned's 0.0698 rounded), 0.10
  servo_inversion_target in 0.006, 0.01, 0.02 s
  K_beta_model in 0 (the printed model), 0.30, 0.54, 0.744 (robust_hub_stiffness: the centre) N m/rad
and, for comparison, the same grid with the inversion off (the printed form at those gains).
Rule, fixed before the run: among the points with no divergence on the 64 protocol runs, the least
mean RMSe over them ("servo-tuned"); a tie goes to fewer divergences on the 64 complement runs.
Writes docs/robustness/servo_grid.tsv (every point) and servo_grid.md (the summary).
Usage: scripts/servo_inversion_grid.py HELI_SIM [out-dir]
"""
import itertools
import json
import os
import subprocess
import sys

heli_sim = sys.argv[1]
out = sys.argv[2] if len(sys.argv) > 2 else "out/servo_grid"
os.makedirs(out, exist_ok=True)
grid = {
    "eps_r": [0.205, 0.22, 0.25, 0.27, 0.30],
    "eps4": [0.04, 0.07, 0.10],
    "servo_inversion_target": [0.006, 0.01, 0.02],
    "K_beta_model": [0.0, 0.30, 0.54, 0.744],
}


def fly(gains):
    path = os.path.join(out, "gains.json")
    with open(path, "w") as f:
        json.dump(gains, f)
    subprocess.run([heli_sim, "corners", "--set", "di-enmpc/tuned", "--gains", path, "--out", out],
                   check=True, stdout=subprocess.DEVNULL)
    with open(os.path.join(out, "corners.json")) as f:
        s = json.load(f)["sets"][0]
    protocol = [c for c in s["corners"] if c["protocol_corner"] >= 0]
    other = [c for c in s["corners"] if c["protocol_corner"] < 0]
    flown = sum(c["runs"] - c["diverged"] for c in protocol)
    rmse = sum((c["runs"] - c["diverged"]) * c["rmse_flown_mean"] for c in protocol if c["rmse_flown_mean"] is not None)
    return {
        "diverged_protocol": sum(c["diverged"] for c in protocol),
        "diverged_complement": sum(c["diverged"] for c in other),
        "rmse_protocol_flown": rmse / flown if flown else None,
        "failing_corners": " ".join(f"{c['corner']}:{c['diverged']}" for c in s["corners"] if c["diverged"]),
    }


rows = []
keys = list(grid)
for on in (True, False):
    for values in itertools.product(*(grid[k] for k in keys)):
        point = dict(zip(keys, values))
        if not on and point["servo_inversion_target"] != grid["servo_inversion_target"][0]:
            continue  # the target means nothing with the inversion off
        gains = dict(point)
        if point["K_beta_model"] == 0.0:
            del gains["K_beta_model"]  # the knob's range starts above 0: 0 is the preset's own model
        if on:
            gains["servo_inversion_tau"] = 0.05
        else:
            del gains["servo_inversion_target"]
        r = fly(gains)
        if not on:
            point["servo_inversion_target"] = None  # not flown: the inversion is off
        rows.append({"inversion": "on" if on else "off", **point, **r})
        print(rows[-1], flush=True)

with open("docs/robustness/servo_grid.tsv", "w") as f:
    cols = ["inversion"] + keys + ["diverged_protocol", "diverged_complement", "rmse_protocol_flown", "failing_corners"]
    f.write("\t".join(cols) + "\n")
    for r in rows:
        f.write("\t".join("" if r[c] is None else (f"{r[c]:.4f}" if isinstance(r[c], float) else str(r[c])) for c in cols) + "\n")


def best(inversion):
    ok = [r for r in rows if r["inversion"] == inversion and r["diverged_protocol"] == 0]
    return min(ok, key=lambda r: (r["rmse_protocol_flown"], r["diverged_complement"])) if ok else None


with open("docs/robustness/servo_grid.md", "w") as f:
    for inversion in ("on", "off"):
        n = sum(1 for r in rows if r["inversion"] == inversion)
        clean = sum(1 for r in rows if r["inversion"] == inversion and r["diverged_protocol"] == 0)
        f.write(f"- inversion {inversion}: {clean} of {n} grid points fly all 64 protocol runs")
        b = best(inversion)
        if b:
            f.write(f"; the best (least mean RMSe over them): eps_r {b['eps_r']}, eps4 {b['eps4']}, "
                    + (f"target {b['servo_inversion_target']}, " if inversion == "on" else "")
                    + f"K_beta_model {b['K_beta_model']}: RMSe {b['rmse_protocol_flown']:.4f}, "
                    f"{b['diverged_complement']} of 64 complement runs diverge")
        f.write("\n")
    fewest = min((r for r in rows if r["inversion"] == "off"), key=lambda r: r["diverged_protocol"])
    f.write(f"- inversion off, fewest protocol divergences: {fewest['diverged_protocol']} of 64 (eps_r {fewest['eps_r']}, "
            f"eps4 {fewest['eps4']}, K_beta_model {fewest['K_beta_model']}; corners {fewest['failing_corners']})\n")
print(open("docs/robustness/servo_grid.md").read())
