"""Equivalent conicity tanγe(ŷ) by the EN 15302 integration method (Annex B principle).

The kinematic (Klingel) equations of a wheelset with a nonlinear rolling-radius difference Δr(y),
``y' = ψ`` and ``ψ' = -Δr(y)/(e·r0)``, have the first integral

    ψ² = (2/(e·r0))·(C − S(y)),   S(y) = ∫_{y0}^{y} Δr dy',   Δr(y0) = 0,

so the oscillation between the turning points y_min < y0 < y_max (S(y_min) = S(y_max) = C) has the
half wavelength ``λ/2 = ∫ dy/ψ``. The equivalent conicity is the cone tangent whose Klingel
wavelength ``λ = 2π·√(e·r0/(2·tanγe))`` is the same; ``e·r0`` cancels, leaving

    tanγe = π² / I²,   I = ∫_{y_min}^{y_max} dy / √(C − S(y)),

with the amplitude ŷ = (y_max − y_min)/2. Not harmonic linearisation (trap T6 of the domain brief):
Δr with jumps is integrated as it is. The end singularities are removed with
``y = ȳ − ŷ·cos t``. Δr must have the sign of y (a stable profile pair); tables in the opposite
sign convention (e.g. Δr = r_right − r_left of EN 15302 Annex E with y to the right) give the same
result because only S(y) ≥ 0 matters.
"""
from __future__ import annotations

import numpy as np

from railwear.contact.errors import ContactError


def _prepare(y, dr):
    y = np.asarray(y, dtype=float)
    dr = np.asarray(dr, dtype=float)
    if y.ndim != 1 or y.shape != dr.shape or y.size < 5:
        raise ContactError("conicity: y and dr must be 1-D arrays of equal length (≥ 5 points)")
    if not (np.all(np.isfinite(y)) and np.all(np.isfinite(dr))):
        raise ContactError("conicity: y and dr must be finite")
    if np.any(np.diff(y) <= 0):
        raise ContactError("conicity: y must be strictly increasing")
    # orientation: Δr rising through its zero (flip a table given as r_right - r_left)
    if np.polyfit(y, dr, 1)[0] < 0:
        dr = -dr
    return y, dr


def _zero_crossing(y, dr):
    """y0 where Δr changes sign from negative to positive, closest to the middle of the table."""
    s = np.sign(dr)
    idx = np.nonzero((s[:-1] <= 0) & (s[1:] > 0))[0]
    if idx.size == 0:
        raise ContactError("conicity: Δr(y) has no zero crossing from negative to positive")
    mid = 0.5 * (y[0] + y[-1])
    ym = [(y[k] - dr[k] * (y[k + 1] - y[k]) / (dr[k + 1] - dr[k])) if dr[k + 1] != dr[k] else y[k] for k in idx]
    return float(min(ym, key=lambda v: abs(v - mid)))


class _Integral:
    """S(y) = ∫_{y0}^{y} Δr dy for piecewise-linear Δr, exact (piecewise quadratic)."""

    def __init__(self, y, dr, y0):
        self.y, self.dr = y, dr
        d0 = np.interp(y0, y, dr)
        # insert y0 as a node
        k = np.searchsorted(y, y0)
        self.yn = np.insert(y, k, y0)
        self.dn = np.insert(dr, k, d0)
        self.k0 = k
        seg = 0.5 * (self.dn[:-1] + self.dn[1:]) * np.diff(self.yn)
        cum = np.concatenate([[0.0], np.cumsum(seg)])
        self.S = cum - cum[k]

    def __call__(self, yq):
        yq = np.asarray(yq, dtype=float)
        j = np.clip(np.searchsorted(self.yn, yq, side="right") - 1, 0, self.yn.size - 2)
        h = yq - self.yn[j]
        slope = (self.dn[j + 1] - self.dn[j]) / (self.yn[j + 1] - self.yn[j])
        return self.S[j] + self.dn[j] * h + 0.5 * slope * h * h

    def turning_point(self, C, side):
        """First y outward from y0 (side −1 left, +1 right) where S reaches C, or None."""
        S, yn, dn, k0 = self.S, self.yn, self.dn, self.k0
        rng = range(k0, yn.size - 1) if side > 0 else range(k0, 0, -1)
        for j in rng:
            a, b = (j, j + 1) if side > 0 else (j - 1, j)
            Sa, Sb = (S[a], S[b]) if side > 0 else (S[b], S[a])
            if Sb >= C > Sa or (Sb >= C and Sa == C):
                # solve S(y) = C inside [yn[a], yn[b]] (quadratic)
                h = yn[b] - yn[a]
                slope = (dn[b] - dn[a]) / h
                c0 = S[a] - C
                if abs(slope) < 1e-300:
                    t = -c0 / dn[a] if dn[a] != 0 else 0.0
                else:
                    disc = max(dn[a] ** 2 - 2 * slope * c0, 0.0)
                    roots = [(-dn[a] + sgn * np.sqrt(disc)) / slope for sgn in (1, -1)]
                    roots = [r for r in roots if -1e-12 * h <= r <= h * (1 + 1e-12)]
                    if not roots:
                        t = h * (C - S[a]) / (S[b] - S[a]) if S[b] != S[a] else 0.0
                    else:
                        t = min(roots) if side > 0 else max(roots)
                return float(yn[a] + t)
        return None


def _half_integral(F, ymin, ymax, C, n_t=4000):
    """I = ∫ dy/√(C − S) with y = ȳ − ŷ cos t (midpoint rule in t)."""
    ybar, yhat = 0.5 * (ymin + ymax), 0.5 * (ymax - ymin)
    t = (np.arange(n_t) + 0.5) * (np.pi / n_t)
    yq = ybar - yhat * np.cos(t)
    g = np.maximum(C - F(yq), 0.0)
    with np.errstate(divide="ignore"):
        integrand = yhat * np.sin(t) / np.sqrt(g)
    integrand = np.where(np.isfinite(integrand), integrand, 0.0)
    return float(np.sum(integrand) * (np.pi / n_t))


#: the amplitude at which the equivalent conicity is normally reported [m] (EN 15302, brief §2.3)
REFERENCE_AMPLITUDE = 3.0e-3


def table_conicity(table, amplitude: float = REFERENCE_AMPLITUDE) -> float:
    """tanγe at ``amplitude`` [m] (default ŷ = 3 mm) of a wheelset's contact table
    (:class:`contact.geometry.ContactTable`: Δr(y) of its touching points); NaN where the
    amplitude's turning points leave the table."""
    return float(equivalent_conicity(table.y, table.rolling_radius_difference(), [amplitude])[0])


def equivalent_conicity(y, dr, amplitudes) -> np.ndarray:
    """EN 15302 equivalent conicity tanγe at each amplitude ŷ (same length unit as ``y``, ``dr``).

    ``y`` lateral displacement and ``dr`` rolling-radius difference (any consistent length unit);
    returns NaN for an amplitude whose turning points lie outside the table.
    """
    y, dr = _prepare(y, dr)
    y0 = _zero_crossing(y, dr)
    F = _Integral(y, dr, y0)
    amps = np.atleast_1d(np.asarray(amplitudes, dtype=float))
    if np.any(~np.isfinite(amps)) or np.any(amps <= 0):
        raise ContactError("conicity: amplitudes must be positive and finite")
    Cmax = min(F.S[0], F.S[-1])

    def amplitude_of(C):
        a = F.turning_point(C, -1)
        b = F.turning_point(C, +1)
        if a is None or b is None:
            return None, None, None
        return 0.5 * (b - a), a, b

    out = np.full(amps.shape, np.nan)
    for k, target in enumerate(amps):
        lo, hi = 0.0, Cmax
        top = amplitude_of(hi)[0]
        if top is None or top < target:
            continue
        for _ in range(100):  # bisection on C: ŷ(C) is increasing
            mid = 0.5 * (lo + hi)
            amp, _, _ = amplitude_of(mid)
            if amp is None or amp > target:
                hi = mid
            else:
                lo = mid
            if hi - lo <= 1e-14 * max(Cmax, 1e-300):
                break
        C = 0.5 * (lo + hi)
        _, a, b = amplitude_of(C)
        I = _half_integral(F, a, b, C)
        out[k] = np.pi ** 2 / I ** 2 if I > 0 else np.nan
    return out


def tolerance_band(tan_gamma_e) -> np.ndarray:
    """EN 15302 Annex F tolerance ±min(0.05, 0.5·tanγe)."""
    t = np.asarray(tan_gamma_e, dtype=float)
    return np.minimum(0.05, 0.5 * t)
