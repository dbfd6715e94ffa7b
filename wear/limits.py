"""When the wheels reach the EN 15313 limits: the re-profiling mileage (issue 19).

Four limit checks on the flange measures of :mod:`wear.flange` (Sh, Sd, qR per wheel), with the
limit values of :class:`wear.flange.FlangeLimits` (920 mm wheel, **assumed values [A]**, see
there):

=========  ============================  ===================================
name       reached when                  worn by
=========  ============================  ===================================
``Sh_max`` Sh ≥ sh_max (36 mm)           tread wear at the rolling circle
``Sd_min`` Sd ≤ sd_min (22 mm)           flange wear
``Sd_max`` Sd ≥ sd_max (33 mm)           tread wear (the Sd point moves down the flange)
``qR_min`` qR ≤ qR_min (6.5 mm)          flange wear steepening the flange face
=========  ============================  ===================================

The measures are known at the step mileages only; the mileage at which a limit is reached is
**interpolated linearly between the two step mileages around it** (the last step at which the
measure was inside the limit and the first at which it was not): with the margin
``m(M) = limit − value`` (``value − limit`` for the minimum limits), ``M* = M_j + m_j /
(m_j − m_k) · (M_k − M_j)``. A measure that is not measurable (NaN) at a step is skipped. A limit
already reached by the new profile is reached at the first mileage given (0).

**Projection** (:func:`project_limits`), for a run that ended before a limit: a straight line
fitted by least squares to each margin over the last ``window_fraction`` of the run's mileage
(the run-in of the new profile left out), ``m(M) ≈ α + β·M``, gives the projected mileage
``M* = −α/β`` where β < 0 (the measure approaches its limit), not earlier than the run's last
mileage. The fits on each half of the window, with the whole one, give a range. It is an extrapolation of the
run's trend, not a run to the limit: the wear rate may change further on (the paper's Fig. 14
reading, made explicit).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from railwear.wear.errors import WearError
from railwear.wear.flange import FlangeLimits

__all__ = ["LIMIT_NAMES", "LimitReached", "LimitProjection", "limit_margins", "limit_crossings", "first_limit",
           "limits_reached", "project_limits", "PROJECTION_WINDOW"]

#: the limit checks, in this order everywhere (result files, tables)
LIMIT_NAMES = ("Sh_max", "Sd_min", "Sd_max", "qR_min")
#: (index of the measure in (Sh, Sd, qR), +1 for an upper limit / -1 for a lower one, FlangeLimits field)
_CHECKS = ((0, +1, "sh_max"), (1, -1, "sd_min"), (1, +1, "sd_max"), (2, -1, "qr_min"))


def limits_from_values(value_m) -> FlangeLimits:
    """:class:`FlangeLimits` from the 4 values [m] in :data:`LIMIT_NAMES` order (a result
    file's ``limits/value_m``)."""
    v = np.asarray(value_m, dtype=float).reshape(-1)
    if v.shape != (len(LIMIT_NAMES),):
        raise WearError("value_m", f"must hold {len(LIMIT_NAMES)} limits ({', '.join(LIMIT_NAMES)}), got {v.size}")
    return FlangeLimits(**{field: float(v[j]) for j, (_, _, field) in enumerate(_CHECKS)})


@dataclass(frozen=True)
class LimitReached:
    """The first limit reached: ``mileage`` [m], ``wheel`` (index), ``limit`` (name, one of
    :data:`LIMIT_NAMES`)."""

    mileage: float
    wheel: int
    limit: str


def _limits(limits) -> FlangeLimits:
    if limits is None:
        return FlangeLimits()
    if not isinstance(limits, FlangeLimits):
        raise WearError("limits", f"must be a FlangeLimits, not {type(limits).__name__}")
    return limits


def limit_margins(flange, limits: FlangeLimits | None = None) -> np.ndarray:
    """Margins to the limits, ``(..., 4)`` [m] for flange measures ``(..., 3)`` (Sh, Sd, qR) [m]:
    positive inside the limit, ≤ 0 reached; NaN where the measure is NaN."""
    lim = _limits(limits)
    f = np.asarray(flange, dtype=float)
    if f.ndim < 1 or f.shape[-1] != 3:
        raise WearError("flange", f"must have the measures Sh, Sd, qR on its last axis, got shape {f.shape}")
    out = np.empty(f.shape[:-1] + (len(_CHECKS),))
    for j, (m, sense, field) in enumerate(_CHECKS):
        bound = getattr(lim, field)
        out[..., j] = (bound - f[..., m]) if sense > 0 else (f[..., m] - bound)
    return out


def limits_reached(flange, limits: FlangeLimits | None = None, stop_on=LIMIT_NAMES) -> np.ndarray:
    """``(..., 4)`` bool: the limits of ``stop_on`` reached by the measures ``(..., 3)`` [m]."""
    names = _names(stop_on)
    marg = limit_margins(flange, limits)
    with np.errstate(invalid="ignore"):
        hit = np.isfinite(marg) & (marg <= 0.0)
    hit[..., [j for j, n in enumerate(LIMIT_NAMES) if n not in names]] = False
    return hit


def _names(stop_on) -> tuple:
    names = tuple(stop_on)
    bad = [n for n in names if n not in LIMIT_NAMES]
    if bad:
        raise WearError("stop_on", f"unknown limit {bad[0]!r} (allowed: {', '.join(LIMIT_NAMES)})")
    return names


def limit_crossings(mileage, flange, limits: FlangeLimits | None = None) -> np.ndarray:
    """Mileage [m] at which each wheel reaches each limit, ``(n_wheels, 4)``, NaN where it is not
    reached within the steps given (interpolated between steps, see the module docstring).

    ``mileage`` (k+1,) [m] increasing (0 = the new profile), ``flange`` (k+1, n_wheels, 3) [m]."""
    M = np.asarray(mileage, dtype=float)
    marg = limit_margins(flange, limits)
    if marg.ndim != 3 or marg.shape[0] != M.shape[0] or M.ndim != 1:
        raise WearError("flange", f"must be (k+1, n_wheels, 3) with k+1 = {M.shape[0]} mileages, "
                                  f"got {np.shape(flange)}")
    if np.any(~np.isfinite(M)) or np.any(np.diff(M) < 0):
        raise WearError("mileage", "must be finite and non-decreasing")
    out = np.full(marg.shape[1:], np.nan)
    for w in range(marg.shape[1]):
        for j in range(marg.shape[2]):
            out[w, j] = _crossing(M, marg[:, w, j])
    return out


def _crossing(M: np.ndarray, m: np.ndarray) -> float:
    last = None                              # last step with a finite margin > 0
    for k in range(m.size):
        if not math.isfinite(m[k]):
            continue
        if m[k] <= 0.0:
            if last is None:
                return float(M[k])
            mj, Mj = m[last], M[last]
            return float(Mj + mj / (mj - m[k]) * (M[k] - Mj))
        last = k
    return math.nan


def first_limit(crossings, stop_on=LIMIT_NAMES) -> LimitReached | None:
    """The first of the ``stop_on`` limits reached in ``crossings`` (n_wheels, 4) [m]
    (:func:`limit_crossings`), or None when none is reached; ties go to the lower wheel and the
    earlier limit of :data:`LIMIT_NAMES`."""
    names = _names(stop_on)
    c = np.asarray(crossings, dtype=float)
    if c.ndim != 2 or c.shape[1] != len(LIMIT_NAMES):
        raise WearError("crossings", f"must be (n_wheels, {len(LIMIT_NAMES)}), got {c.shape}")
    best = None
    for w in range(c.shape[0]):
        for j, name in enumerate(LIMIT_NAMES):
            if name in names and math.isfinite(c[w, j]) and (best is None or c[w, j] < best.mileage):
                best = LimitReached(float(c[w, j]), w, name)
    return best


#: a margin whose fitted fall over the projection window is below this does not approach [m]
FLAT = 1e-9
#: the fraction of a run's mileage (its end) whose trend a projection fits [A]
PROJECTION_WINDOW = 0.5


class LimitProjection(NamedTuple):
    """Projected mileages [m] at which each wheel reaches each limit (:func:`project_limits`)."""

    mileage: np.ndarray     #: (n_wheels, 4) the whole window's fit (NaN: the trend does not approach)
    low: np.ndarray         #: (n_wheels, 4) the earliest of the whole and the two half-window fits
    high: np.ndarray        #: (n_wheels, 4) the latest (inf: one of them does not approach)
    window: tuple           #: (first, last) mileage of the fitted steps [m]
    reached: np.ndarray     #: (n_wheels, 4) bool: reached within the run (the crossing, not a fit)


def _fit_crossing(M: np.ndarray, m: np.ndarray, m_end: float) -> float:
    """Mileage where the least-squares line through (M, m) reaches 0, not before ``m_end``;
    inf when it does not approach 0 (the fitted fall over the points is below ``FLAT`` [m]); NaN
    with fewer than 2 points."""
    if M.size < 2 or np.ptp(M) <= 0:
        return math.nan
    beta, alpha = np.polyfit(M, m, 1)
    if not -beta * np.ptp(M) > FLAT:
        return math.inf
    return max(-alpha / beta, m_end)


def project_limits(mileage, flange, limits: FlangeLimits | None = None, window_fraction: float = PROJECTION_WINDOW,
                   min_steps: int = 4) -> LimitProjection:
    """Project when each wheel reaches each limit from the trend of its margin (module doc).

    ``mileage`` (k+1,) [m] and ``flange`` (k+1, n_wheels, 3) [m] as for :func:`limit_crossings`;
    the fit takes the steps with M >= (1 − ``window_fraction``)·M_k, at least ``min_steps`` of
    them with a finite margin (else NaN). A limit reached within the run gets its crossing."""
    if isinstance(window_fraction, bool) or not (isinstance(window_fraction, (int, float))
                                                 and 0.0 < window_fraction <= 1.0):
        raise WearError("window_fraction", f"must be in (0, 1], got {window_fraction!r}")
    if isinstance(min_steps, bool) or not isinstance(min_steps, int) or min_steps < 4:
        raise WearError("min_steps", f"must be an integer >= 4, got {min_steps!r}")
    crossings = limit_crossings(mileage, flange, limits)
    M = np.asarray(mileage, dtype=float)
    marg = limit_margins(flange, limits)
    m_end = float(M[-1])
    sel = M >= (1.0 - window_fraction) * m_end - 1e-9 * max(m_end, 1.0)
    n_w, n_l = crossings.shape
    proj, low, high = (np.full((n_w, n_l), np.nan) for _ in range(3))
    reached = np.isfinite(crossings)
    for w in range(n_w):
        for j in range(n_l):
            if reached[w, j]:
                proj[w, j] = low[w, j] = high[w, j] = crossings[w, j]
                continue
            ok = sel & np.isfinite(marg[:, w, j])
            Mw, mw = M[ok], marg[ok, w, j]
            if Mw.size < min_steps:
                continue
            proj[w, j] = _fit_crossing(Mw, mw, m_end)
            half = Mw.size // 2
            fits = (proj[w, j], _fit_crossing(Mw[:half], mw[:half], m_end),
                    _fit_crossing(Mw[half:], mw[half:], m_end))
            low[w, j], high[w, j] = min(fits), max(fits)
    proj[np.isinf(proj)] = np.nan
    return LimitProjection(proj, low, high, (float(M[sel][0]) if sel.any() else math.nan, m_end), reached)
