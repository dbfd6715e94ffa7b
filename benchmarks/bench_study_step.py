"""Benchmark of the study's wear step (issue 16): one dynamics pass per trip against the paper's
exactly-0.01-mm steps.

The study's case (``railwear/examples/ruebeland_study.toml``) runs a trip as ONE pass: the wear of
the trip on the new profiles, scaled to the trip (``step_mm`` above one trip's peak depth). The
paper's reading (``ruebeland_s1002.toml``, ``step_mm = 0.01``) splits the same trip into steps of
0.01 mm peak depth, each with its own dynamics pass on the updated profiles (four on this line).

Both start with the same pass: the first iteration of a 0.01 mm run is the one-pass run's only
dynamics, and its wear scaled by mileage / step distance is the one-pass result,

    A_one_pass = A_1 · M / D_1            (A_1: wear area of iteration 1, D_1: its step distance,
                                           M: the trip's mileage; wear linear in distance, §6 step 3)

so a 0.01 mm result file gives both numbers. Given one-pass result files as well (``--one-pass``,
matched by wheel.a and k_outer), it also checks that identity (the difference is round-off).

    .venv/bin/python benchmarks/bench_study_step.py FIXED.h5 [FIXED.h5 ...] [--one-pass ONE.h5 ...]

Prints per file: the total wear area and per wheel, 0.01 mm steps against one pass (%), the passes
and wall time of each (the one-pass cost is iteration 1's wall time).
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


def one_pass_area(area, step_distance_m, mileage_m) -> np.ndarray:
    """(8,) wear area [m²] of one pass over the trip: iteration 1's ``area`` (k, 8) scaled from its
    step distance to the run's mileage (``mileage_m`` (k,) cumulative)."""
    area = np.asarray(area, float)
    return area[0] * (float(mileage_m[-1]) / float(step_distance_m[0]))


def _key(res) -> tuple:
    import tomllib

    case = tomllib.loads(res.meta.case_toml) if getattr(res.meta, "case_toml", None) else {}
    wheel, veh = case.get("wheel", {}), case.get("vehicle", {})
    a = wheel.get("a", 1.0 if wheel.get("profile", "S1002") == "S1002" else float("nan"))
    return round(float(a), 6), round(float(veh.get("k_outer_kN_per_m", 498.0)), 3)


def main(argv=None) -> int:
    from railwear import open_result

    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("fixed", nargs="+", type=Path, help="results of the 0.01 mm step (several iterations)")
    p.add_argument("--one-pass", nargs="*", type=Path, default=[], help="results of one pass per trip")
    args = p.parse_args(argv)
    singles = {}
    for path in args.one_pass:
        r = open_result(path)
        singles[_key(r)] = r
    for path in args.fixed:
        r = open_result(path)
        w = r.wear
        if r.failed or w is None or len(w.iteration) < 2:
            print(f"{path}: not a complete run of several 0.01 mm steps, skipped")
            continue
        full = w.total_area
        one = one_pass_area(w.area, w.step_distance_m, w.mileage_m)
        a, k = _key(r)
        print(f"{path.name}: a = {a:g}, k_outer = {k:g} kN/m, mileage {w.mileage_m[-1] / 1e3:.2f} km")
        print(f"  0.01 mm steps: {len(w.iteration)} passes, {w.wall_time_s.sum():.0f} s; total {full.sum() * 1e6:.4f} mm²")
        print(f"  one pass:      1 pass,   {w.wall_time_s[0]:.0f} s; total {one.sum() * 1e6:.4f} mm² "
              f"({100 * (one.sum() / full.sum() - 1):+.2f} %), cost ratio {w.wall_time_s[0] / w.wall_time_s.sum():.2f}")
        print("  per wheel      " + " ".join(f"{n:>7}" for n in r.wheels))
        print("  0.01 mm [mm²]  " + " ".join(f"{v * 1e6:7.4f}" for v in full))
        print("  one pass [%]   " + " ".join(f"{100 * (o / f - 1):+7.2f}" for o, f in zip(one, full)))
        s = singles.get((a, k))
        if s is not None and s.wear is not None:
            got = s.wear.total_area
            print(f"  one-pass run {s.path.name}: total {got.sum() * 1e6:.6f} mm², against the scaled "
                  f"iteration 1: {100 * (got.sum() / one.sum() - 1):+.4f} % (max per wheel "
                  f"{100 * np.max(np.abs(got / one - 1)):.4f} %)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
