"""Benchmark of the adaptive design (issue 16): how many runs it needs to find the full grid's optimum.

The "simulation" is the paper's Table 3 (the 12 × 6 grid of total wear areas, a = 0.94 … 1.05 ×
k_outer = 298 … 798 kN/m) interpolated by scipy's ``RegularGridInterpolator`` (``--method``
linear by default, or cubic). The target is the optimum of Kriging fitted on all 72 Table 3
points (what the full-grid study reports). For each criterion (EI, MSE) and seed, one
:func:`surrogate.adaptive.adaptive_minimum` run from a 12-point LHS goes on to ``--max-runs``
without stopping; from its rounds (the same rounds a stopping run makes up to its stop):

* ``stop``: the run count at which the stop rule (the optimum moved < 0.002 in a and < 10 kN/m
  in k_outer, ``patience`` = 1 and 2 consecutive rounds) stops, and whether its optimum then lies
  within that tolerance of the full-grid optimum (``found``), with the errors |Δa|, |Δk|;
* ``first``: the run count at which an optimum first lies within the tolerance of the full-grid
  optimum; ``reach``: the run count from which every later optimum does ("-": not by
  ``--max-runs``). With the linear interpolant, whose own minimum is the grid node (1.03, 298),
  dense sampling near the optimum can move it away from the smooth 72-point Kriging optimum again.

Prints one row per run and a summary (median, min–max) per criterion. Measured (10 seeds, linear;
cubic in brackets): EI stops after 13–15 runs, median 13.5 (13–19, 15.5), with the optimum within
the tolerance of the full grid's in 3 of 10 (5 of 10); it first gets there after a median of 15
runs (16); MSE stops after 13–15 (13–21) runs, there in 0 of 10 (1 of 10). Deterministic: a rerun
prints the same table.

    .venv/bin/python benchmarks/bench_infill.py [--seeds 10] [--max-runs 40] [--method linear|cubic]
"""
from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
TABLE3 = ROOT.parent / "shared" / "reference" / "paper" / "table3_wear_area.csv"
BOUNDS = [[0.94, 1.05], [298.0, 798.0]]
TOLERANCE = (0.002, 10.0)


def table3_evaluator(path: Path = TABLE3, method: str = "linear"):
    """(evaluate, X (72, 2), y (72,)): Table 3 as points and values, and its interpolant
    ``evaluate(points (m, 2)) -> wear area (m,) [mm²]``."""
    from scipy.interpolate import RegularGridInterpolator

    data = np.loadtxt(path, delimiter=",", comments="#", skiprows=2)
    a, k = np.unique(data[:, 0]), np.unique(data[:, 1])
    order = np.lexsort((data[:, 1], data[:, 0]))             # a slowest, as the paper's table
    grid = data[order, 2].reshape(a.size, k.size)
    f = RegularGridInterpolator((a, k), grid, method=method)
    return (lambda pts: f(np.atleast_2d(pts))), data[:, :2], data[:, 2]


def full_grid_optimum(X, y) -> np.ndarray:
    """Optimum (a, k_outer) of Kriging fitted on every grid point (the full-grid study)."""
    from railwear.surrogate import KrigingSurrogate, surrogate_minimum
    from railwear.surrogate.adaptive import one_blas_thread

    with one_blas_thread():
        sm = KrigingSurrogate().fit(X, y, bounds=BOUNDS)
        return np.asarray(surrogate_minimum(sm, seed=0).x)


def stop_round(rounds, patience: int):
    """The round at which the stop rule with ``patience`` stops (None: not within these rounds)."""
    streak = 0
    for r in rounds:
        streak = streak + 1 if r.within_tolerance else 0
        if streak >= patience:
            return r
    return None


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seeds", type=int, default=10, help="seeds 0 … N-1 per criterion (default 10)")
    ap.add_argument("--max-runs", type=int, default=40, help="runs per adaptive run (default 40)")
    ap.add_argument("--method", choices=("linear", "cubic"), default="linear",
                    help="interpolation of Table 3 (default linear)")
    ap.add_argument("--table", type=Path, default=TABLE3, help="Table 3 CSV")
    args = ap.parse_args(argv)
    if not args.table.is_file():
        print(f"Table 3 not found: {args.table} (clone ../shared beside the project)", file=sys.stderr)
        return 2
    from railwear.surrogate import adaptive_minimum

    evaluate, X, y = table3_evaluator(args.table, args.method)
    target = full_grid_optimum(X, y)
    tol = np.asarray(TOLERANCE)
    print(f"full 12 x 6 grid (72 runs): Kriging optimum a = {target[0]:.4f}, k_outer = {target[1]:.1f} kN/m; "
          f"Table 3 interpolated ({args.method}); tolerance {TOLERANCE[0]} / {TOLERANCE[1]} kN/m")
    print(f"{'crit':4s} {'seed':>4s} | {'stop(p=1)':>9s} {'found':>5s} {'|da|':>7s} {'|dk|':>6s} | "
          f"{'stop(p=2)':>9s} {'found':>5s} | {'first':>5s} {'reach':>5s} | {'time':>5s}")
    summary: dict[str, dict[str, list]] = {}
    for crit in ("ei", "mse"):
        s = summary.setdefault(crit, {"stop1": [], "found1": [], "stop2": [], "found2": [], "first": [],
                                      "reach": []})
        for seed in range(args.seeds):
            t0 = time.perf_counter()
            res = adaptive_minimum(evaluate, BOUNDS, criterion=crit, seed=seed, tolerance=TOLERANCE,
                                   max_runs=args.max_runs, patience=args.max_runs)   # never stops early
            cells = []
            for p in (1, 2):
                r = stop_round(res.rounds, p)
                if r is None:
                    cells.append((None, None, None))
                    continue
                err = np.abs(r.optimum - target)
                cells.append((r.n_runs, bool(np.all(err < tol)), err))
            reach = res.runs_to_reach(target)
            first = next((r.n_runs for r in res.rounds
                          if r.optimum is not None and np.all(np.abs(r.optimum - target) < tol)), None)
            s["first"].append(first)
            (n1, f1, e1), (n2, f2, _) = cells
            s["stop1"].append(n1), s["found1"].append(f1), s["stop2"].append(n2), s["found2"].append(f2)
            s["reach"].append(reach)
            fmt = lambda v: "-" if v is None else str(v)  # noqa: E731
            yn = lambda v: "-" if v is None else ("yes" if v else "no")  # noqa: E731
            print(f"{crit:4s} {seed:4d} | {fmt(n1):>9s} {yn(f1):>5s} "
                  f"{'-' if e1 is None else f'{e1[0]:.4f}':>7s} {'-' if e1 is None else f'{e1[1]:.1f}':>6s} | "
                  f"{fmt(n2):>9s} {yn(f2):>5s} | {fmt(first):>5s} {fmt(reach):>5s} | "
                  f"{time.perf_counter() - t0:4.1f}s", flush=True)
    print()
    print("summary (runs; the full grid needs 72):")
    for crit, s in summary.items():
        def stats(vals):
            v = [x for x in vals if x is not None]
            if not v:
                return "none"
            return f"median {statistics.median(v):g}, {min(v)}-{max(v)}" + (
                f" ({len(vals) - len(v)} of {len(vals)} not within {args.max_runs})" if len(v) < len(vals) else "")
        print(f"  {crit.upper():3s} stop rule (patience 1): {stats(s['stop1'])}; optimum found at the stop in "
              f"{sum(bool(f) for f in s['found1'])} of {len(s['found1'])}")
        print(f"  {crit.upper():3s} stop rule (patience 2): {stats(s['stop2'])}; optimum found at the stop in "
              f"{sum(bool(f) for f in s['found2'])} of {len(s['found2'])}")
        print(f"  {crit.upper():3s} runs until an optimum first lies within the tolerance of the full-grid "
              f"optimum: {stats(s['first'])}")
        print(f"  {crit.upper():3s} runs from which every optimum stays within it: {stats(s['reach'])}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
