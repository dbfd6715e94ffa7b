"""The track as the dynamics kernels read it: centre line, cant, curvature, rail irregularities
and rail inclination sampled uniformly in the arc length (:func:`pack_track`), with the compiled
interpolation (:func:`_track_at`) and projection of a point onto the centre line
(:func:`project_on_track`).
"""
from __future__ import annotations

import math

import numpy as np

from railwear.contact._kernel import kernel
from railwear.contact.errors import ContactError

# -- packed track fields ----------------------------------------------------------------------
T_X, T_Y, T_HEAD, T_CANT, T_KAPPA, T_ZL, T_ZR, T_YL, T_YR, T_INCL = range(10)
N_TRACK_FIELDS = 10
#: ``T_INCL`` is the position of the local rail inclination in the element's list of table
#: inclinations (0 … K−1, fractional on a ramp between two of them)

#: irregularities are faded in over this distance from the start of the track sample [m], so
#: that a run starts from the static equilibrium on the nominal track
IRREGULARITY_FADE_IN = 30.0


def pack_track(sample: dict, irregularities=None, table_gauge: float | None = None,
               fade_in: float = IRREGULARITY_FADE_IN, fade_start: float | None = None,
               inclinations=None) -> tuple[np.ndarray, float, float]:
    """Track arrays for the kernel from :meth:`wagon_model.track.Track.sample` (uniform s).

    The contact tables are built for one gauge (``table_gauge``); a wider gauge along the track
    (curve widening, paper Eq. 1) moves each rail outwards by half the difference, handled like
    a lateral rail irregularity of each wheel's own contact (an approximation for widening of a
    few mm).

    ``inclinations``: the increasing rail inclinations tan δ of the element's tables (K ≥ 2) when
    the inclination varies along the track; the track's ``inclination`` becomes the fractional
    table position ``T_INCL`` (it must lie within the tables' range, ±1e-6)."""
    s = np.asarray(sample["s"], dtype=float)
    if s.size < 2 or np.any(np.diff(s) <= 0):
        raise ContactError("track sample must have increasing s")
    ds = float(s[1] - s[0])
    if not np.allclose(np.diff(s), ds, rtol=1e-6, atol=1e-9):
        raise ContactError("track sample must be uniform in s")
    trk = np.zeros((s.size, N_TRACK_FIELDS))
    trk[:, T_X] = sample["x"]
    trk[:, T_Y] = sample["y"]
    trk[:, T_HEAD] = sample["heading"]
    trk[:, T_CANT] = sample["cant_angle"]
    trk[:, T_KAPPA] = sample["curvature"]
    if irregularities is not None:
        r = irregularities.rails(s)
        s_f = s[0] if fade_start is None else fade_start
        x = np.clip((s - s_f) / fade_in, 0.0, 1.0) if fade_in > 0 else np.ones_like(s)
        w = x * x * (3.0 - 2.0 * x)
        trk[:, T_ZL], trk[:, T_ZR] = w * r.z_left, w * r.z_right
        trk[:, T_YL], trk[:, T_YR] = w * r.y_left, w * r.y_right
    if inclinations is not None and len(inclinations) > 1:
        incl = np.asarray(inclinations, dtype=float)
        tan_d = np.asarray(sample["inclination"], dtype=float) * np.ones_like(s)
        if np.any(np.diff(incl) <= 0):
            raise ContactError("table inclinations must increase")
        if tan_d.min() < incl[0] - 1e-6 or tan_d.max() > incl[-1] + 1e-6:
            raise ContactError(f"rail inclination along the track (tan δ {tan_d.min():.4f} … {tan_d.max():.4f}) "
                               f"outside the contact tables' ({incl[0]:.4f} … {incl[-1]:.4f})")
        trk[:, T_INCL] = np.interp(tan_d, incl, np.arange(incl.size, dtype=float))
    if table_gauge is not None and "gauge" in sample:
        widening = np.asarray(sample["gauge"], dtype=float) - table_gauge
        trk[:, T_YL] += 0.5 * widening
        trk[:, T_YR] -= 0.5 * widening
    return np.ascontiguousarray(trk), float(s[0]), ds



@kernel
def _track_at(trk, s0, ds, s, out):
    """Linear interpolation of the track fields at ``s`` into ``out`` (clamped at the ends)."""
    u = (s - s0) / ds
    n = trk.shape[0]
    k = int(math.floor(u))
    if k < 0:
        k, t = 0, 0.0
    elif k >= n - 1:
        k, t = n - 2, 1.0
    else:
        t = u - k
    for j in range(trk.shape[1]):
        out[j] = trk[k, j] * (1.0 - t) + trk[k + 1, j] * t


@kernel
def project_on_track(trk, s0, ds, px, py, s_guess, buf):
    """Arc length of the centre-line point nearest to (px, py) by Newton from ``s_guess``."""
    s = s_guess
    for _ in range(20):
        _track_at(trk, s0, ds, s, buf)
        ch, sh = math.cos(buf[T_HEAD]), math.sin(buf[T_HEAD])
        e = (px - buf[T_X]) * ch + (py - buf[T_Y]) * sh
        # d/ds of the tangential distance is 1 - κ·(lateral offset)
        lat = -(px - buf[T_X]) * sh + (py - buf[T_Y]) * ch
        den = 1.0 - buf[T_KAPPA] * lat
        step = e / den if den > 0.1 else e
        s += step
        if abs(step) < 1e-10:
            break
    _track_at(trk, s0, ds, s, buf)
    return s
