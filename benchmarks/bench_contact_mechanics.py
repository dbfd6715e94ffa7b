"""Benchmark of the contact-mechanics kernels (prints a table; not a test).

Part 0 (issue 14), before vs after in the same run: the FaStrip of a baseline git revision
(``--baseline REV``, default the branch point 27d7ddd; its ``contact/tangential.py`` is loaded
from git into a temporary module) against the current one -- FaStrip 50x50 patches/s on one core,
``solve_patch`` per-call time and its Python-side overhead (call minus kernel), and the accuracy
against the public CONTACT sweep (``../shared/reference/contact/hertzian_sweep_40kN.json``, if
present): force error (% of mu N) and frictional-power error (% at |F| >= 0.5 mu N), median / p90 /
max, next to CONTACT's own FaStrip / FASTSIM columns.

Then: solve_patches FaStrip 50x50 on one core vs a plain-numpy implementation of the *baseline*
algorithm (vectorised over patches and strips, Python loop along the march), creep_forces batch
and scalar (from numba), and peak RSS for 1e6 patches in chunks (skipped with ``--quick``).
"""
from __future__ import annotations

import argparse
import importlib.util
import json
import math
import resource
import subprocess
import sys
import tempfile
from pathlib import Path
import statistics
import time

import numba
import numpy as np
from numba import njit

from railwear.contact.creep_law import creep_forces, creep_forces_batch_nb, creep_forces_nb, creep_table
from railwear.contact.kalker import kalker_coefficients
from railwear.contact import tangential
from railwear.contact.tangential import solve_patch, solve_patches

ROOT = Path(__file__).resolve().parents[1]
SWEEP = ROOT.parent / "shared" / "reference" / "contact" / "hertzian_sweep_40kN.json"


def load_baseline(rev):
    """contact/tangential.py of git revision ``rev`` as a module (None if git fails)."""
    try:
        src = subprocess.run(["git", "-C", str(ROOT), "show", f"{rev}:contact/tangential.py"],
                             check=True, capture_output=True, text=True).stdout
    except (OSError, subprocess.CalledProcessError):
        return None
    d = Path(tempfile.mkdtemp(prefix="railwear-bench-"))
    path = d / "tangential_baseline.py"
    path.write_text(src)
    spec = importlib.util.spec_from_file_location("tangential_baseline", path)
    mod = importlib.util.module_from_spec(spec)
    sys.modules["tangential_baseline"] = mod
    spec.loader.exec_module(mod)
    return mod


def _stats(e):
    return f"{np.median(e):5.2f} / {np.percentile(e, 90):5.2f} / {e.max():5.2f}"


def sweep_accuracy(mod, method="fastrip", bound="elliptic"):
    """(force error % mu N, power error % at |F| >= 0.5 mu N) arrays of ``mod.solve_patches``
    on the public sweep (None if the file is absent)."""
    if not SWEEP.exists():
        return None
    d = json.loads(SWEEP.read_text())
    geo = {k["ratio_a_over_b"]: (k["a"] * 1e-3, k["b"] * 1e-3) for k in d["kalker_linear"]}
    cs = d["cases"]
    ab = np.array([geo[c["ratio"]] for c in cs])
    col = lambda m, q: np.array([c["results"][m][q] for c in cs])
    fn = np.array([c["FN"] for c in cs])
    mu = np.array([c["mu"] for c in cs])
    r = mod.solve_patches(ab[:, 0], ab[:, 1], fn, [c["CKSI"] for c in cs], [c["CETA"] for c in cs],
                          [c["CPHI"] * 1e3 for c in cs], mu, d["materials"]["G"] * 1e6,
                          d["materials"]["nu"], method=method, bound=bound, grid=(50, 50))
    v = d["materials"]["VELOC"] * 1e-3
    fx, fy, pw = col("exact", "FX"), col("exact", "FY"), col("exact", "FRIC_POWER")
    sel = np.hypot(fx, fy) >= 0.5 * mu * fn
    out = {"ours": (np.hypot(r.fx - fx, r.fy - fy) / (mu * fn) * 100,
                    np.abs(-v * r.dissipation - pw)[sel] / np.abs(pw[sel]) * 100)}
    for m in ("fastrip_elliptic", "fastsim_elliptic", "fastsim_parabolic"):
        out[m] = (np.hypot(col(m, "FX") - fx, col(m, "FY") - fy) / (mu * fn) * 100,
                  np.abs(col(m, "FRIC_POWER") - pw)[sel] / np.abs(pw[sel]) * 100)
    return out


def per_call_us(mod, n=2000):
    """(solve_patch us/call, kernel us/call) for one 50x50 FaStrip patch."""
    args = (6e-3, 4e-3, 8e4, 1e-3, -4e-4, 0.3, 0.3, 82e9, 0.28)
    mod.solve_patch(*args)
    t = time.perf_counter()
    for _ in range(n):
        mod.solve_patch(*args)
    t_call = (time.perf_counter() - t) / n
    arr = [np.empty((50, 50)) for _ in range(5)] + [np.empty(50), np.empty(50)]
    mod.patch_cells_nb(*args, mod.METHOD_FASTRIP, mod.BOUND_ELLIPTIC, *arr)
    t = time.perf_counter()
    for _ in range(n):
        mod.patch_cells_nb(*args, mod.METHOD_FASTRIP, mod.BOUND_ELLIPTIC, *arr)
    t_kern = (time.perf_counter() - t) / n
    return t_call * 1e6, t_kern * 1e6


def part0(rev):
    """Before (baseline revision) vs after, same process, one core."""
    base = load_baseline(rev)
    mods = [("before " + rev, base)] if base is not None else []
    mods.append(("after (this tree)", tangential))
    m = 20_000
    args = _inputs(m)
    print(f"part 0: FaStrip before vs after (issue 14), one core, numba {numba.__version__}; "
          "best of 7 interleaved repeats")
    print(f"{'':32s} {'patches/s':>11s} {'solve_patch us':>15s} {'kernel us':>10s} "
          f"{'overhead us':>12s}")
    # the machine is shared: interleave the repeats of before/after and take the best of each,
    # so that both see the same load
    for _, mod in mods:
        mod.solve_patches(*(v[:10] for v in args), 0.28)
        per_call_us(mod, n=10)
    best = {name: [math.inf, math.inf, math.inf] for name, _ in mods}
    for _ in range(7):
        for name, mod in mods:
            t = time.perf_counter()
            mod.solve_patches(*args, 0.28, method="fastrip", grid=(50, 50))
            t = time.perf_counter() - t
            call, kern = per_call_us(mod, n=300)
            b = best[name]
            best[name] = [min(b[0], t), min(b[1], call), min(b[2], kern)]
    rates = {}
    for name, _ in mods:
        t, call, kern = best[name]
        rates[name] = m / t
        print(f"{name:32s} {m / t:11,.0f} {call:15.1f} {kern:10.1f} {call - kern:12.1f}")
    if len(rates) == 2:
        r = list(rates.values())
        print(f"{'ratio after / before':32s} {r[1] / r[0]:11.2f}")
    acc = {name: sweep_accuracy(mod) for name, mod in mods}
    if all(v is not None for v in acc.values()):
        print("accuracy vs exact CONTACT, public sweep (120 cases, 50x50): median / p90 / max")
        print(f"{'':32s} {'force [% mu N]':>22s} {'power [%], |F|>=0.5muN':>24s}")
        for name, _ in mods:
            f, p = acc[name]["ours"]
            print(f"{'ours FaStrip ' + name:32s} {_stats(f):>22s} {_stats(p):>24s}")
        f, p = sweep_accuracy(tangential, "fastsim", "parabolic")["ours"]
        print(f"{'ours FASTSIM parabolic (after)':32s} {_stats(f):>22s} {_stats(p):>24s}")
        for k in ("fastrip_elliptic", "fastsim_elliptic", "fastsim_parabolic"):
            f, p = acc[name][k]
            print(f"{'CONTACT ' + k:32s} {_stats(f):>22s} {_stats(p):>24s}")
    else:
        print(f"(accuracy part skipped: {SWEEP} not found)")
    print()


def numpy_fastrip(a, b, fn, cx, cy, sp, mu, g, nu, nx=50, ny=50):
    """Same algorithm as contact.tangential (FaStrip, elliptic bound), numpy over (M, ny)."""
    c11, c22, c23, _ = kalker_coefficients(a / b, nu)
    L1 = 8 * a / (3 * c11 * g); L2 = 8 * a / (3 * c22 * g)
    L3 = math.pi * a * np.sqrt(a / b) / (4 * c23 * g)
    p0 = 1.5 * fn / (math.pi * a * b)
    kf = 2 * (1 - nu) * g / (math.pi**2 * mu * p0)
    xp, ep = -kf * c11 * cx, -kf * c22 * cy
    pp = -3 * g * np.sqrt(a * b) * c23 * sp / (2 * math.pi * mu * p0)
    dy = 2 * b / ny
    y = -b[:, None] + (np.arange(ny)[None, :] + 0.5) * dy[:, None]
    r = 1 - (y / b[:, None]) ** 2
    aj = a[:, None] * np.sqrt(r)
    dxj = 2 * aj / nx
    A = a[:, None]
    # strip theory: slip length in the form regular at |phi'| = 1 (as contact.tangential)
    P = pp[:, None]
    E = ep[:, None]
    ex = xp[:, None] - P * y / A
    disc = E**2 + (1 - P**2) * ex**2
    den0 = np.sqrt(np.maximum(disc, 0.0)) - E * P
    num = E**2 + ex**2
    full = (disc < 0) | ((num > 0) & (den0 <= 0))
    dd = np.where(num > 0, num / np.where(den0 > 0, den0, 1.0), 0.0) * A / (1 - nu)
    full |= dd >= aj
    dd = np.where(full, aj, dd)
    ey = E + P * dd / A
    den = np.sqrt(np.maximum(1e-40, ex**2 + ey**2))
    kap, lam = ex / den, ey / den
    lamp = lam - P
    # traction-bound check at the leading edge (exact for the continuous strip)
    t = np.sqrt(np.maximum(0.0, (aj - dd) / aj))
    full |= (1 - t) ** 2 + 2 * lam * P * t * (1 - t) + P**2 * t**2 > 1 + 1e-9
    xlim = np.where(full, aj, 2 * dd - aj)
    ad = aj - dd
    pxp = np.zeros_like(y); pyp = np.zeros_like(y)
    fx = np.zeros_like(y); fy = np.zeros_like(y)
    mup0a = (mu * p0 / a)[:, None]
    for i in range(nx):
        x = aj - (i + 0.5) * dxj
        pz = p0[:, None] * np.sqrt(np.maximum(0.0, r - x**2 / A**2))
        tx = pxp - (cx[:, None] / L1[:, None] - sp[:, None] * y / L3[:, None]) * dxj
        ty = pyp - (cy[:, None] / L2[:, None] + sp[:, None] * x / L3[:, None]) * dxj
        gg = mu[:, None] * pz
        t = np.hypot(tx, ty)
        sc = np.where(t > gg, gg / np.maximum(t, 1e-300), 1.0)
        qx, qy = tx * sc, ty * sc
        pxp, pyp = qx, qy
        adh = x > xlim
        sq_c = np.sqrt(np.maximum(0.0, aj**2 - x**2))
        sq_a = np.sqrt(np.maximum(0.0, ad**2 - (x - dd) ** 2))
        qx = np.where(adh, mup0a * kap * (sq_c - sq_a), qx)
        qy = np.where(adh, mup0a * (lam * sq_c - lamp * sq_a), qy)
        fx += qx; fy += qy
    da = dxj * dy[:, None]
    return (fx * da).sum(1), (fy * da).sum(1)


def _inputs(m, seed=0):
    rng = np.random.default_rng(seed)
    aob = np.exp(rng.uniform(np.log(0.3), np.log(3), m))
    c = rng.uniform(3e-3, 7e-3, m)
    return (c * np.sqrt(aob), c / np.sqrt(aob), rng.uniform(2e4, 1.2e5, m), rng.normal(0, 2e-3, m),
            rng.normal(0, 2e-3, m), rng.normal(0, 0.8, m), np.full(m, 0.3), np.full(m, 82e9))


def _median_time(fn, repeats=5):
    ts = []
    for _ in range(repeats):
        t = time.perf_counter(); fn(); ts.append(time.perf_counter() - t)
    return statistics.median(ts)


@njit
def _scalar_loop(table, n):
    s = 0.0
    for k in range(n):
        r = creep_forces_nb(table, 6e-3, 4e-3, 8e4, 1e-3 * (1 + 1e-6 * k), -5e-4, 0.3, 0.3, 82e9, 0.28)
        s += r[0]
    return s


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--baseline", default="27d7ddd", help="git revision for 'before' (part 0)")
    ap.add_argument("--quick", action="store_true", help="part 0 only")
    opt = ap.parse_args()
    numba.set_num_threads(1)
    part0(opt.baseline)
    if opt.quick:
        return
    nu = 0.28
    m = 20_000
    args = _inputs(m)
    solve_patches(*(v[:10] for v in args), nu)  # compile
    t_nb = _median_time(lambda: solve_patches(*args, nu, method="fastrip", grid=(50, 50)))
    sub = 2_000
    sargs = [v[:sub] for v in args]
    fxn, fyn = numpy_fastrip(*sargs, nu)
    base = sys.modules.get("tangential_baseline")
    ref = (base.solve_patches if base is not None else solve_patches)(*sargs, nu)
    agree = np.max(np.abs(fyn - ref.fy) / (0.3 * sargs[2]))
    t_np = _median_time(lambda: numpy_fastrip(*sargs, nu), repeats=3)
    nb_rate, np_rate = m / t_nb, sub / t_np

    table = creep_table(nu)
    mc = 1_000_000
    cargs = _inputs(mc, 1)
    out = np.empty((3, mc))
    creep_forces_batch_nb(table, *(v[:10] for v in cargs), nu, out[:, :10])
    t_b = _median_time(lambda: creep_forces_batch_nb(table, *cargs, nu, out))
    _scalar_loop(table, 10)
    ns = 1_000_000
    t_s = _median_time(lambda: _scalar_loop(table, ns)) / ns
    t_py = _median_time(lambda: creep_forces(*cargs, nu), repeats=3)

    # 1e6 patches in chunks (all threads), peak RSS
    big = _inputs(1_000_000, 2)
    numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
    t_big = time.perf_counter()
    solve_patches(*big, nu, chunk_size=100_000)
    t_big = time.perf_counter() - t_big
    rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024  # MiB (Linux: KiB)

    print("contact-mechanics benchmark (numba %s)" % numba.__version__)
    print(f"{'item':58s} {'value':>14s} {'goal':>12s}")
    rows = [
        ("solve_patches FaStrip 50x50, 1 core [patches/s]", f"{nb_rate:,.0f}", ">= 20,000"),
        ("plain-numpy baseline algorithm, 1 core [patches/s]", f"{np_rate:,.0f}", ""),
        ("ratio numba / numpy", f"{nb_rate / np_rate:,.1f}", ""),
        ("numpy vs baseline numba max |dFy|/(mu N) (same algorithm)", f"{agree:.2e}", ""),
        ("creep_forces_batch_nb, 1 core [contacts/s]", f"{mc / t_b:,.0f}", ">= 1e6"),
        ("creep_forces (Python API, validated) [contacts/s]", f"{mc / t_py:,.0f}", ""),
        ("creep_forces_nb scalar from numba [us/call]", f"{t_s * 1e6:.3f}", "<= 1"),
        (f"1e6 patches FaStrip 50x50 in chunks, {numba.config.NUMBA_NUM_THREADS} threads [s]", f"{t_big:.1f}", ""),
        ("peak RSS of this process [MiB]", f"{rss:,.0f}", "<= 2048"),
    ]
    for r in rows:
        print(f"{r[0]:58s} {r[1]:>14s} {r[2]:>12s}")


if __name__ == "__main__":
    main()
