"""Benchmark of the wagon model (issue 5).

1. The loaded wagon on a 2 km curvy stretch (R 250–600 m, clothoids, ERRI low irregularities) at
   50 km/h: wall seconds per simulated second on one core with the chosen solver/step
   (generalized-α, h = 5 ms), and the shares of wall time in the one Python force call and in
   the contact kernel.
2. The contact kernel per call: numba (all 8 wheels in one call) against a plain-numpy
   implementation of the same algorithm (vectorised over the wheels; the creep law evaluated by
   its batch function), both measured in this run; median of repeats.
3. Accuracy of the chosen step: 3 s of the same run at h = 5 ms and at h = 0.5 ms; the difference
   of the normal forces and creepages at common sample times, as % of each signal's range.
4. The ``@kernel`` functions (contact._kernel: numba without reference counting) against the
   same code compiled as plain ``njit``: a 600 m run of the same wagon in this process and in a
   child process whose kernels count references (own numba cache; its compile time excluded).

Run: .venv/bin/python benchmarks/bench_wagon.py [--quick]   (--quick: 600 m, no part 4)
"""
from __future__ import annotations

import math
import statistics
import sys
import time
from pathlib import Path


def _use_reference_counting():
    """Make ``contact._kernel.kernel`` a plain ``njit(cache=True)`` for this process (the
    baseline of part 4); must run before any railwear module is imported."""
    import atexit
    import importlib.util
    import os
    import shutil
    import tempfile

    cache = tempfile.mkdtemp(prefix="railwear-refcount-")
    atexit.register(shutil.rmtree, cache, ignore_errors=True)
    os.environ["NUMBA_CACHE_DIR"] = cache
    from numba import njit

    path = Path(__file__).resolve().parents[1] / "contact" / "_kernel.py"
    spec = importlib.util.spec_from_file_location("railwear.contact._kernel", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)

    def kernel(fn=None, **options):
        wrap = njit(cache=True, **options)
        return wrap(fn) if fn is not None else wrap

    module.kernel = kernel
    sys.modules["railwear.contact._kernel"] = module


if __name__ == "__main__" and "--reference-counting" in sys.argv:
    _use_reference_counting()

import numpy as np  # noqa: E402

from railwear.contact.creep_law import creep_forces
from railwear.contact.profiles import rail_60e1, s1002
from railwear.wagon_model.irregularities import TrackIrregularities
from railwear.wagon_model.model import WagonModel
from railwear.wagon_model.parameters import SgnssWagon
from railwear.wagon_model.track import Track, arc, clothoid, straight
from railwear.wagon_model.contact_tables import (F_A1, F_B1, F_D1, F_DELTA, F_GAP, F_LEVER, F_RADIUS, F_VALID,
                                                F_WEIGHT, F_WHEEL_Y, dynamics_table)
from railwear.wagon_model.track_arrays import T_CANT, T_HEAD, T_X, T_Y, T_YL, T_YR, T_ZL, T_ZR
from railwear.wagon_model.wheel_rail import P_B0, P_DAMP, P_G, P_MU, P_NU, P_R0, P_VMIN

V = 50 / 3.6


def curvy_track(length=2000.0):
    segs, s, k = [straight(40.0)], 40.0, 0
    radii = [400.0, -300.0, 600.0, -250.0, 350.0, -450.0]
    while s < length - 200.0:
        R = radii[k % len(radii)]
        u = min(0.10, 1.5 * V**2 / (9.81 * abs(R)) * 0.7) * math.copysign(1, R)
        L_arc = 120.0 + 40.0 * (k % 3)
        segs += [clothoid(50.0, None, R, 0.0, u), arc(L_arc, R, u), clothoid(50.0, R, None, u, 0.0),
                 straight(60.0)]
        s += 160.0 + L_arc
        k += 1
    segs.append(straight(max(length - s, 50.0) + 100.0))
    return Track(segs).sample(0.05)


def numpy_contact(m: WagonModel, q, qt):
    """Plain-numpy version of wagon_model.wheel_rail.all_wheelsets (same algorithm; one rail
    inclination, rigid track)."""
    el = m.contact
    from railwear.wagon_model.rotations import rotation_matrix  # noqa: F401 (numba; not used here)
    n = len(el.nodes)
    f = np.zeros(6 * n)
    par = el.par
    trk, s0, ds = el.trk, el.s0, el.ds
    for i in range(n):
        o = 6 * i
        p = el.qref[o:o + 3] + q[o:o + 3]
        v = qt[o:o + 3]
        nu_ = el.qref[o + 3:o + 6] + q[o + 3:o + 6]
        th = np.linalg.norm(nu_)
        K = np.array([[0, -nu_[2], nu_[1]], [nu_[2], 0, -nu_[0]], [-nu_[1], nu_[0], 0]]) / max(th, 1e-300)
        R = np.eye(3) + math.sin(th) * K + (1 - math.cos(th)) * K @ K
        s = el.s_state[i]
        for _ in range(5):
            u = (s - s0) / ds
            kk = int(np.clip(math.floor(u), 0, trk.shape[0] - 2))
            row = trk[kk] + (u - kk) * (trk[kk + 1] - trk[kk])
            t = np.array([math.cos(row[T_HEAD]), math.sin(row[T_HEAD]), 0.0])
            s += (p - np.array([row[T_X], row[T_Y], 0.0])) @ t
        th_c = -row[T_CANT]
        n0 = np.array([-t[1], t[0], 0.0])
        nl = math.cos(th_c) * n0 + math.sin(th_c) * np.array([0, 0, 1.0])
        up = np.cross(t, nl)
        d = p - np.array([row[T_X], row[T_Y], 0.0])
        y_rel, z_rel = d @ nl, d @ up
        ax = R[:, 1]
        roll = math.asin(ax @ up)
        yaw = math.atan2(-(ax @ t), ax @ nl)
        uw = up - (ax @ up) * ax
        uw /= np.linalg.norm(uw)
        w = R @ qt[o + 3:o + 6]
        Vn = max(abs(v @ t), par[P_VMIN])
        F, M = np.zeros(3), np.zeros(3)
        for side, sgn in ((0, 1.0), (1, -1.0)):
            # the zero-roll table read where the roll moved the nominal rolling point (the kernel
            # also re-reads slots at their own radius, _roll_shift_slots: not done here)
            yw = (y_rel - row[T_YL if side == 0 else T_YR] + par[P_R0] * math.sin(roll)
                  - sgn * par[P_B0] * (1 - math.cos(roll)))
            z_irr = row[T_ZL if side == 0 else T_ZR]
            u = (yw - el.ty0) / el.tdy
            k = int(np.clip(math.floor(u), 0, el.fields.shape[2] - 2))
            tt = u - k
            fk = el.fields[i, 0, k, side] * (1 - tt) + el.fields[i, 0, k + 1, side] * tt
            h = el.rigid[i, 0, k, side] * (1 - tt) + el.rigid[i, 0, k + 1, side] * tt
            ok = (el.fields[i, 0, k, side, :, F_VALID] > 0.5) & (el.fields[i, 0, k + 1, side, :, F_VALID] > 0.5)
            delta_t = fk[:, F_DELTA] + sgn * roll
            cd, sd = np.cos(delta_t), np.sin(delta_t)
            z_roll = par[P_R0] * (1 - math.cos(roll))
            pen = (-(z_rel - h) - roll * fk[:, F_LEVER] - z_roll - fk[:, F_GAP] + z_irr) * cd
            ok &= pen > 0
            if not ok.any():
                continue
            nc = cd[:, None] * up - sgn * sd[:, None] * nl
            lc = cd[:, None] * nl + sgn * sd[:, None] * up
            Yw = sgn * (par[P_B0] + fk[:, F_WHEEL_Y])
            x_sh = -sgn * fk[:, F_RADIUS] * np.tan(delta_t) * math.tan(yaw)
            rr = Yw[:, None] * ax - fk[:, F_RADIUS, None] * uw + x_sh[:, None] * t
            vp = v + np.cross(w, rr)
            n_el = np.where(ok, np.maximum(pen, 0) / np.where(ok, fk[:, F_D1], 1.0), 0.0) ** 1.5
            N = fk[:, F_WEIGHT] * (n_el + par[P_DAMP] * -(np.sum(vp * nc, 1)))
            ok &= N > 0
            if not ok.any():
                continue
            sc = np.cbrt(n_el)
            fx, fy, mz = creep_forces(np.maximum(fk[ok, F_A1] * sc[ok], 1e-6), np.maximum(fk[ok, F_B1] * sc[ok], 1e-6),
                                      N[ok], (vp[ok] @ t) / Vn, np.sum(vp[ok] * lc[ok], 1) / Vn,
                                      (nc[ok] @ w) / Vn, par[P_MU], par[P_G], par[P_NU])
            Fc = fx[:, None] * t + fy[:, None] * lc[ok] + N[ok, None] * nc[ok]
            F += Fc.sum(0)
            M += np.cross(rr[ok], Fc).sum(0) + (mz[:, None] * nc[ok]).sum(0)
        f[o:o + 3] = F
        f[o + 3:o + 6] = R.T @ M
    return f


def timed_run(length: float):
    """The laden wagon over ``length`` m of the curvy track after a 0.2 s warm-up run (numba
    cache load or compile, creep table): (setup, model, result); setup = (wagon, table, track,
    irregularities)."""
    table = dynamics_table(s1002(), rail_60e1("1/40"))
    track = curvy_track(length)
    irr = TrackIrregularities("low", seed=1)
    wagon = SgnssWagon("laden")
    WagonModel(wagon, table, track, V, irregularities=irr, s_start=12.0).run(0.2)
    m = WagonModel(wagon, table, track, V, irregularities=irr, s_start=12.0)
    r = m.run((track["s"][-1] - 130.0) / V, sample_every=4)
    return (wagon, table, track, irr), m, r


def main(quick=False):
    (wagon, table, track, irr), m, r = timed_run(600.0 if quick else 2000.0)
    t_stretch = r.time[-1]
    wall = r.wall_time
    print(f"wagon (laden, {wagon.total_mass / 1e3:.1f} t) on {r.s[-1] - r.s[0]:.0f} m curvy track with ERRI low "
          f"irregularities at {V * 3.6:.0f} km/h; generalized-α, h = 5 ms, modified Newton")
    print(f"  simulated {r.time[-1]:.1f} s in {wall:.1f} s wall: {wall / r.time[-1]:.4f} wall-s per simulated s "
          f"(goal ≤ 0.05), {r.time[-1] / wall:.1f}× real time")
    print(f"  force calls (contact + suspension in one Python call): {m.contact.calls} "
          f"({m.contact.calls / (r.time[-1] / 0.005):.2f} per step)")
    # share of wall time in the Python force call, from a second (instrumented, shorter) run
    m2 = WagonModel(wagon, table, track, V, irregularities=irr, s_start=12.0)
    calls = {"call": 0.0}
    uf = m2._susp_uf

    def timed_call(*a):
        t0 = time.perf_counter()
        out = uf(*a)
        calls["call"] += time.perf_counter() - t0
        return out

    m2.mbs.SetObjectParameter(m2.force_object, "forceUserFunction", timed_call)
    r2 = m2.run(min(t_stretch, 40.0), sample_every=4)
    share_call = calls["call"] / r2.wall_time
    # kernel ratio
    q = np.zeros(24)
    qt = np.zeros(24)
    for i in range(4):
        qt[6 * i], qt[6 * i + 4] = V, V / 0.46
    el = m.contact
    el.s_state[:] = [12.0 + x for x in (8.0, 6.2, -6.2, -8.0)]
    reps_nb, reps_np = [], []
    for _ in range(7):
        t0 = time.perf_counter()
        for _ in range(2000):
            el.evaluate(q, qt)
        reps_nb.append((time.perf_counter() - t0) / 2000)
        t0 = time.perf_counter()
        for _ in range(20):
            f_np = numpy_contact(m, q, qt)
        reps_np.append((time.perf_counter() - t0) / 20)
    f_nb = el.evaluate(q, qt)
    t_nb, t_np = statistics.median(reps_nb), statistics.median(reps_np)
    print(f"  contact kernel, 8 wheels per call: numba {t_nb * 1e6:.1f} µs, numpy {t_np * 1e6:.0f} µs, "
          f"ratio {t_np / t_nb:.0f}×; max |Δf| {np.max(np.abs(f_np - f_nb)):.2e} N of {np.max(np.abs(f_nb)):.3g} N")
    print(f"  share of wall time in the Python force call (contact + suspension): {100 * share_call:.1f} %; "
          f"in the contact kernel ≈ {100 * t_nb * m2.contact.calls / r2.wall_time:.1f} % "
          f"(its time per call × calls, instrumented run)")
    # step accuracy
    res = {}
    for h in (5e-3, 5e-4):
        mm = WagonModel(wagon, table, track, V, irregularities=irr, s_start=12.0, step=h)
        res[h] = mm.run(6.0, sample_every=int(round(0.01 / h)))
    a, b = res[5e-3], res[5e-4]
    n = min(a.time.size, b.time.size)
    print("  step accuracy, 6 s at h = 5 ms vs 0.5 ms (max difference as % of the signal range, 8 wheels):")
    from railwear.wagon_model.wheel_rail import R_ETA, R_N, R_SPIN, R_XI

    def carrying(res, j):
        """Per wheel, the value at the contact point carrying the largest normal force."""
        k = np.argmax(res.record[:n, :, :, R_N], axis=2)
        return np.take_along_axis(res.record[:n, :, :, j], k[..., None], 2)[..., 0]

    rows = [("wheel load Q", a.Q[:n], b.Q[:n])]
    rows += [(name, carrying(a, j), carrying(b, j)) for name, j in
             (("creepage x", R_XI), ("creepage y", R_ETA), ("spin", R_SPIN))]
    for name, xa, xb in rows:
        rng = np.ptp(xb, axis=0).max()
        err = np.abs(xa - xb)
        print(f"    {name:<13} max {100 * err.max() / rng:6.2f} %   rms {100 * np.sqrt(np.mean(err**2)) / rng:6.2f} %")


def short_run_speed() -> float:
    """Wall-s per simulated s of :func:`timed_run` over 600 m."""
    r = timed_run(600.0)[2]
    return r.wall_time / r.time[-1]


def kernel_comparison():
    """Part 4: the 600 m run with @kernel (this process) and with reference counting (a child)."""
    import subprocess

    ours = short_run_speed()
    child = subprocess.run([sys.executable, __file__, "--reference-counting"], capture_output=True, text=True)
    line = [ln for ln in child.stdout.splitlines() if ln.startswith("refcount s/s ")]
    if child.returncode != 0 or not line:
        last = (child.stderr.strip().splitlines() or ["no output"])[-1]
        print(f"  reference-counting baseline failed: {last}")
        return
    base = float(line[0].split()[-1])
    print(f"  @kernel (no reference counting) vs plain njit, 600 m: {ours:.4f} vs {base:.4f} wall-s per "
          f"simulated s, {base / ours:.2f}× faster")


if __name__ == "__main__":
    if "--reference-counting" in sys.argv:
        print(f"refcount s/s {short_run_speed():.5f}")
    else:
        main(quick="--quick" in sys.argv)
        if "--quick" not in sys.argv:   # the child compiles every kernel afresh (~25 s)
            kernel_comparison()
