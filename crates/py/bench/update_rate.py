"""Calls per second of impadm.Controller.update from a tight Python loop (BENCHMARKS.md, "Python").

Run from the repository root: .venv/bin/python crates/py/bench/update_rate.py
"""

import time

import numpy as np

import impadm

N = 100_000
CASES = [
    ("mass, hybrid n = 0.6", "scenarios/fig2_11_mass_ke1300.toml", "hybrid n=0.6"),
    ("mass, estimated map + supervisor", "scenarios/estimate_mass.toml", "estimated map + supervisor"),
    ("arm, hybrid n = 0.6", "scenarios/fig3_3_arm_ke1400.toml", "hybrid n=0.6"),
]


def rate(ctl):
    T = ctl.sample_period
    if ctl.plant == "mass":
        pos, vel, force = 0.01, 0.0, -13.0
    else:
        pos, vel, force = np.radians([90.0, -120.0]), np.zeros(2), np.array([-5.0, 5.0])
    update = ctl.update
    best = 0.0
    for _ in range(3):
        ctl.reset()
        start = time.perf_counter()
        for k in range(N):
            update(k * T, pos, vel, force)
        best = max(best, N / (time.perf_counter() - start))
    return best


if __name__ == "__main__":
    for label, path, run in CASES:
        ctl = impadm.Controller(path, run=run)
        print(f"{label:36s} {ctl.name:28s} {rate(ctl) / 1e6:.2f} M calls/s")
