#!/usr/bin/env python3
"""A controller driven tick by tick from Python, as a user's own simulator or autopilot would
drive it (docs/python.md): DOB-CSMC's `balanced` preset is handed the measurements and references
of a simulated flight one tick at a time, its commands are compared with the ones the simulator's
own loop logged, and a bad measurement shows the status bits and the held command.

    PYTHONPATH=<build>/python /usr/bin/python3 examples/python/step_controller.py
"""

import numpy as np

import helicontrol as hc

MEASUREMENT = ["meas_" + c for c in ("x", "y", "z", "vx", "vy", "vz", "phi", "theta", "psi", "p", "q", "r")]
APPLIED = ["app_T_m", "app_T_t", "app_a1s", "app_b1s"]


def main():
    scenario = hc.scenario("examples/scenarios/large_pitch.json")
    spec = hc.controller("dob-csmc", "balanced")
    log = hc.fly(scenario, spec, seed=1).log  # the simulator's loop, for its measurements and commands
    reference = scenario.plan().sample_ticks(log["tick"])  # what the controller was handed per tick

    controller = spec.build()
    controller.reset(np.array([log[c][0] for c in MEASUREMENT]))
    same = 0
    for k in range(len(log)):
        y = np.array([log[c][k] for c in MEASUREMENT])
        r = hc.reference_vector(*(reference[f][k] for f in ("position", "velocity", "acceleration", "jerk", "snap",
                                                              "yaw", "yaw_rate", "yaw_acceleration")))
        command = controller.step(y, r)
        same += bool(np.array_equal(command.applied, [log[c][k] for c in APPLIED]))
    print("%s stepped from Python for %d ticks: %d commands identical to the simulator's" % (
        controller.name, len(log), same))

    bad = y.copy()
    bad[3] = np.nan  # a velocity the sensor lost
    held = controller.step(bad, r)
    print("a NaN velocity: status 0x%x (%s), command held: %s, rejected ticks %d" % (
        held.status, ", ".join(hc.status_names(held.status)), np.array_equal(held.applied, command.applied),
        held.rejected_ticks))
    limits = controller.limits()
    print("input box: T_m in [%.2f, %.2f] N, |T_t| <= %.2f N, |a1s|, |b1s| <= %.3f, %.3f rad" % (
        limits["T_min"], limits["M_t"], limits["M_r"][0], limits["M_r"][1], limits["M_r"][2]))


if __name__ == "__main__":
    main()
