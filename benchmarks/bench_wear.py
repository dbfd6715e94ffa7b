"""Benchmark of the wear package: wear from recorded patches (FaStrip 50 x 50 + USFD + mapping).

Measures, in one run and on one core (numba threads = 1):

* the batched compiled path (:func:`wear.accumulate.accumulate_wear`) on ``--patches`` synthetic
  patches (default 10⁶): wall time, patches/s (median of ``--repeats``);
* a straightforward per-patch Python loop (``contact.solve_patch`` + the NumPy wear functions of
  :mod:`wear.depth`) on a ``--subset`` of the same patches: time per patch (median of repeats);
* the ratio of the two and the peak RSS of the process (``resource.getrusage``).

Goals (issue 4): <= 60 s for 10⁶ patches on one core, peak RSS <= 2 GB.
Usage: ``python benchmarks/bench_wear.py [--patches 1000000] [--subset 300] [--repeats 3]``.
"""
from __future__ import annotations

import argparse
import resource
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import numpy as np  # noqa: E402

from railwear.contact.profiles import s1002  # noqa: E402
from railwear.contact.tangential import solve_patch  # noqa: E402
from railwear.wear.accumulate import WearSettings, accumulate_wear  # noqa: E402
from railwear.wear.depth import NOMINAL_RADIUS, RHO_STEEL, patch_profile_depth  # noqa: E402
from railwear.wear.samples import synthetic_samples, wheel_sides  # noqa: E402

PATCHES_PER_SAMPLE = 8 * (1 + 0.3 + 0.05)     # synthetic_samples defaults


def peak_rss_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0   # Linux: KiB


def python_loop(samples, grid, idx, settings):
    sides = wheel_sides(samples.n_wheels)
    depth = np.zeros((samples.n_wheels, grid.n))
    for i, w, p in idx:
        r = solve_patch(samples.a[i, w, p], samples.b[i, w, p], samples.normal_force[i, w, p],
                        samples.creepage_x[i, w, p], samples.creepage_y[i, w, p],
                        samples.spin[i, w, p], samples.mu[i, w, p], settings.shear_modulus,
                        settings.poisson, method=settings.method, grid=settings.cells,
                        bound=settings.bound)
        d, _, _ = patch_profile_depth(r, grid, samples.wheel_y[i, w, p],
                                      samples.contact_angle[i, w, p], sides[w],
                                      samples.patch_speed(i, w, p), samples.dt[i],
                                      settings.model, settings.nominal_radius, settings.mapping)
        depth[w] += d
    return depth


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--patches", type=float, default=1e6, help="number of patches (default 1e6)")
    ap.add_argument("--subset", type=int, default=300, help="patches for the Python loop")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args(argv)

    prof = s1002()
    settings = WearSettings()
    t0 = time.perf_counter()
    accumulate_wear(synthetic_samples(4, seed=99), prof, settings, threads=1)   # compile / load cache
    t_compile = time.perf_counter() - t0

    n_samples = max(1, int(round(args.patches / PATCHES_PER_SAMPLE)))
    t0 = time.perf_counter()
    samples = synthetic_samples(n_samples, seed=args.seed)
    t_gen = time.perf_counter() - t0
    n_patch = samples.n_patches

    times = []
    result = None
    for _ in range(args.repeats):
        t0 = time.perf_counter()
        result = accumulate_wear(samples, prof, settings, threads=1)
        times.append(time.perf_counter() - t0)
    t_kernel = statistics.median(times)
    removed = (result.area + result.lost_area) * 2 * np.pi * NOMINAL_RADIUS * RHO_STEEL
    mass_err = float(np.max(np.abs(removed / result.mass - 1.0)))

    # Python loop on the first `subset` valid patches, and the kernel on the same subset
    idx = list(zip(*np.nonzero(samples.valid)))[: args.subset]
    last = int(idx[-1][0]) + 1
    sub = samples.subset(0, last)
    sub_idx = [t for t in zip(*np.nonzero(sub.valid))]
    grid = result.grids[0]
    py_times = []
    for _ in range(args.repeats):
        t0 = time.perf_counter()
        ref = python_loop(sub, grid, sub_idx, settings)
        py_times.append(time.perf_counter() - t0)
    t_py_patch = statistics.median(py_times) / len(sub_idx)
    sub_res = accumulate_wear(sub, prof, settings, threads=1)
    agree = float(np.max(np.abs(sub_res.depth - ref)) / max(ref.max(), 1e-300))

    per_patch = t_kernel / n_patch
    rows = [
        ("patches (valid records)", f"{n_patch:,d}"),
        ("compile / cache load [s]", f"{t_compile:.2f}"),
        ("sample generation [s]", f"{t_gen:.2f}"),
        (f"kernel wall time, median of {args.repeats} [s]", f"{t_kernel:.2f}"),
        ("kernel time per patch [µs]", f"{per_patch * 1e6:.2f}"),
        ("kernel patches/s", f"{1.0 / per_patch:,.0f}"),
        ("extrapolated 10^6 patches [s]", f"{per_patch * 1e6:.1f}  (goal <= 60)"),
        (f"Python loop per patch, {len(sub_idx)} patches [µs]", f"{t_py_patch * 1e6:.1f}"),
        ("speed-up kernel / Python loop", f"{t_py_patch / per_patch:.1f}x"),
        ("kernel vs loop max rel. depth diff", f"{agree:.1e}"),
        ("mass-balance error (max over wheels)", f"{mass_err:.1e}"),
        ("total wear area [mm²]", f"{result.total_area_mm2:.4f}"),
        ("peak RSS [MB]", f"{peak_rss_mb():.0f}  (goal <= 2048)"),
    ]
    w = max(len(r[0]) for r in rows)
    print("railwear wear benchmark (FaStrip 50x50 + USFD + profile mapping, 1 thread)")
    for k, v in rows:
        print(f"  {k:<{w}}  {v}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
