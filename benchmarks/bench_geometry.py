"""Benchmark: contact-table building for one profile pair (issue 2 goal ≤ 1 s on one core).

Prints the median of several builds of the default table (y = −15 … +15 mm at 0.05 mm, solved
roll) for S1002 and S1002A103 on 60E1 1:40, and, as the baseline measured in the same run, the same
sweep done with a plain-numpy implementation of the search (vectorised over the wheel points, the
roll solved by bisection) on a subset of the y values, extrapolated to the full table.
Run: .venv/bin/python benchmarks/bench_geometry.py
"""
from __future__ import annotations

import math
import statistics
import time

import numpy as np
from scipy.optimize import brentq

from railwear.contact.geometry import WheelsetTrack
from railwear.contact.profiles import MM, rail_60e1, s1002, s1002_scaled


def numpy_sweep(wt: WheelsetTrack, y_values):
    """Same algorithm (min vertical gap, roll root) in plain numpy, for the baseline ratio."""
    (ywL, zwL, _), (ywR, zwR, _) = wt._wheel
    rails = wt._rail

    def min_gap(yw, zw, rail, y, phi):
        zr, y0, h = rail
        c, s = math.cos(phi), math.sin(phi)
        Y = y + yw * c - zw * s
        Z = yw * s + zw * c
        grid = y0 + h * np.arange(zr.size)
        zrail = np.interp(Y, grid, zr, left=-np.inf, right=-np.inf)
        return np.min(Z - zrail)

    rolls = []
    for y in y_values:
        f = lambda phi: min_gap(ywL, zwL, rails[0], y, phi) - min_gap(ywR, zwR, rails[1], y, phi)
        rolls.append(brentq(f, -wt.max_roll, wt.max_roll, xtol=1e-13))
    return np.array(rolls)


def main():
    rail = rail_60e1("1/40")
    rows = []
    for wheel in (s1002(), s1002_scaled(1.03)):
        t0 = time.perf_counter()
        wt = WheelsetTrack(wheel, rail)
        setup = time.perf_counter() - t0
        wt.table(0, 1 * MM)  # compile / load cache
        times = []
        for _ in range(7):
            t0 = time.perf_counter()
            tb = wt.table()
            times.append(time.perf_counter() - t0)
        sub = tb.y[::40]
        base = []
        for _ in range(3):
            t0 = time.perf_counter()
            rolls = numpy_sweep(wt, sub)
            base.append((time.perf_counter() - t0) * tb.y.size / sub.size)
        err = np.max(np.abs(rolls - tb.roll[::40]))
        rows.append((wheel.name, tb.y.size, setup, statistics.median(times), statistics.median(base), err))
    print("contact-table build, 601 y values (±15 mm @ 0.05 mm), one core, median of 7")
    print(f"{'wheel':<10} {'n_y':>5} {'setup s':>8} {'numba s':>8} {'numpy s':>8} {'ratio':>7} {'|Δroll| rad':>12}")
    for name, n, setup, t, b, err in rows:
        print(f"{name:<10} {n:5d} {setup:8.4f} {t:8.4f} {b:8.3f} {b / t:7.1f} {err:12.2e}")
    print("goal: ≤ 1 s per profile pair")


if __name__ == "__main__":
    main()
