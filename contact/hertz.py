"""Hertz normal contact of two elastic bodies with an elliptic contact area (SI units).

Gap between the undeformed surfaces ``h(x, y) = A x^2 + B y^2`` with ``x`` the rolling direction
and ``y`` lateral in the contact plane; ``A, B`` are the *relative* curvatures (1/m), i.e. half
the sums of the principal curvatures of the two bodies (domain brief section 3.1).

Equations (Johnson, *Contact Mechanics*, section 4.2; domain brief section 3.1), with
``E* = E / (2 (1 - nu^2))`` for identical wheel and rail steel, ``A_min = min(A, B)``,
``e^2 = 1 - (minor / major)^2`` and complete elliptic integrals ``K(m), E(m)`` of parameter
``m = e^2``:

* shape:     ``A_max / A_min = [E(m)/(1 - m) - K(m)] / [K(m) - E(m)]``  (solved for m)
* size:      ``major^3 = 3 N [K(m) - E(m)] / (2 pi E* A_min m)``, ``minor = major sqrt(1 - m)``
* approach:  ``delta = 3 N K(m) / (2 pi major E*)``
* pressure:  ``p0 = 3 N / (2 pi a b)``

The major semi-axis lies along the direction of the *smaller* curvature; ``a`` is always the
semi-axis in the rolling direction (trap T8), so ``a > b`` when ``A < B``.

Three forms: :func:`hertz_patch` (validated, scipy elliptic integrals and Brent's method),
:func:`hertz_patch_nb` (numba scalar, AGM elliptic integrals + safeguarded bisection; for use from
compiled dynamics code; returns NaNs for invalid input, callers validate) and
:func:`hertz_patch_array` (validated, vectorised over arrays via the numba kernel).
"""
from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit
from scipy.optimize import brentq
from scipy.special import ellipe, ellipk

from railwear.contact.errors import ContactError

__all__ = ["HertzResult", "hertz_patch", "hertz_patch_nb", "hertz_patch_array", "ellipke_nb"]


class HertzResult(NamedTuple):
    """Hertz contact ellipse. All SI: ``a``, ``b`` (m; ``a`` along rolling), ``p0`` (Pa, peak
    pressure), ``approach`` (m, mutual approach of distant points), ``e2`` (= m = e^2, squared
    eccentricity of the ellipse)."""

    a: float
    b: float
    p0: float
    approach: float
    e2: float


def _check_positive_finite(name: str, value) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError) as exc:  # pragma: no cover - defensive
        raise ContactError(f"{name}: not a number ({value!r})") from exc
    if not math.isfinite(v):
        raise ContactError(f"{name}: must be finite, got {v}")
    if v <= 0.0:
        raise ContactError(f"{name}: must be > 0, got {v}")
    return v


def _check_inputs(A, B, normal_force, youngs_modulus, poisson):
    A = float(A)
    B = float(B)
    for name, v in (("A", A), ("B", B)):
        if not math.isfinite(v):
            raise ContactError(f"{name}: relative curvature must be finite, got {v}")
        if v <= 0.0:
            raise ContactError(
                f"{name}: relative curvature must be > 0 for Hertz contact (got {v} 1/m; "
                "conformal or concave contact is not Hertzian)")
    N = _check_positive_finite("normal_force", normal_force)
    E = _check_positive_finite("youngs_modulus", youngs_modulus)
    nu = float(poisson)
    if not (math.isfinite(nu) and -1.0 < nu < 0.5 + 1e-12):
        raise ContactError(f"poisson: must be in (-1, 0.5], got {nu}")
    return A, B, N, E, nu


def _shape_residual(m: float, ratio: float) -> float:
    k = ellipk(m)
    e = ellipe(m)
    return (e / (1.0 - m) - k) / (k - e) - ratio


def hertz_patch(A, B, normal_force, youngs_modulus, poisson) -> HertzResult:
    """Hertz ellipse for relative curvatures ``A`` (rolling direction) and ``B`` (lateral), 1/m.

    Parameters: ``normal_force`` N (> 0), ``youngs_modulus`` Pa, ``poisson`` (-), identical
    materials for both bodies (``E* = E / (2 (1 - nu^2))``). Returns :class:`HertzResult` (SI).
    Raises :class:`ContactError` for non-positive curvature (conformal/concave case), no load or
    non-finite input. Equations: module docstring (Johnson 1985, brief section 3.1).
    """
    A, B, N, E, nu = _check_inputs(A, B, normal_force, youngs_modulus, poisson)
    estar = E / (2.0 * (1.0 - nu * nu))
    amin, amax = min(A, B), max(A, B)
    ratio = amax / amin
    if ratio - 1.0 < 1e-12:
        m = 0.0
        major = (3.0 * N / (8.0 * estar * amin)) ** (1.0 / 3.0)  # circle: a^3 = 3 N R/(4 E*), R = 1/(2A)
        kk = 0.5 * math.pi
    else:
        # residual is monotone increasing in m on (0, 1); bracket in 1 - m on a log scale
        lo, hi = 1e-9, 1.0 - 1e-15
        if _shape_residual(hi, ratio) < 0.0:
            raise ContactError(f"A, B: curvature ratio {ratio:.3g} too large for a Hertz ellipse")
        if _shape_residual(lo, ratio) >= 0.0:
            m = lo  # nearly circular: ratio - 1 < ~4e-10
        else:
            m = brentq(_shape_residual, lo, hi, args=(ratio,), xtol=1e-16, rtol=1e-15, maxiter=200)
        kk = float(ellipk(m))
        ee = float(ellipe(m))
        major = (3.0 * N * (kk - ee) / (2.0 * math.pi * estar * amin * m)) ** (1.0 / 3.0)
    minor = major * math.sqrt(1.0 - m)
    approach = 3.0 * N * kk / (2.0 * math.pi * major * estar)
    if A <= B:
        a, b = major, minor
    else:
        a, b = minor, major
    p0 = 3.0 * N / (2.0 * math.pi * a * b)
    return HertzResult(a, b, p0, approach, m)


# ---------------------------------------------------------------------------------------------
# numba kernels
# ---------------------------------------------------------------------------------------------
@njit(cache=True)
def _agm_k_c2(m):
    """K(m) and S = sum 2^(n-1) c_n^2 of the AGM, so that E = K (1 - S) and K - E = K S
    without cancellation (Abramowitz & Stegun 17.6)."""
    a = 1.0
    g = math.sqrt(1.0 - m)
    c2sum = 0.5 * m
    pw = 0.5
    for _ in range(40):
        an = 0.5 * (a + g)
        c = 0.5 * (a - g)
        pw *= 2.0
        c2sum += pw * c * c
        g = math.sqrt(a * g)
        a = an
        if abs(c) < 1e-16 * a:
            break
    return math.pi / (2.0 * a), c2sum


@njit(cache=True)
def ellipke_nb(m):
    """Complete elliptic integrals (K(m), E(m)) of parameter m in [0, 1) by the arithmetic-geometric
    mean (Abramowitz & Stegun 17.6); machine precision in < 10 iterations."""
    kk, c2sum = _agm_k_c2(m)
    return kk, kk * (1.0 - c2sum)


@njit(cache=True)
def _shape_res_nb(m, ratio):
    # [E/(1-m) - K] / [K - E] = (m - S) / ((1 - m) S), S from the AGM (no cancellation)
    kk, s = _agm_k_c2(m)
    return (m - s) / ((1.0 - m) * s) - ratio


@njit(cache=True)
def hertz_patch_nb(A, B, normal_force, youngs_modulus, poisson):
    """Scalar compiled Hertz solution: returns (a, b, p0, approach) in SI, same equations as
    :func:`hertz_patch`. Invalid input (A, B, N <= 0 or non-finite) gives NaNs: the caller
    (compiled dynamics code) must check ``a == a``; Python callers use :func:`hertz_patch`."""
    nan = np.nan
    if not (A > 0.0 and B > 0.0 and normal_force > 0.0 and youngs_modulus > 0.0):
        return nan, nan, nan, nan
    if not (math.isfinite(A) and math.isfinite(B) and math.isfinite(normal_force)):
        return nan, nan, nan, nan
    estar = youngs_modulus / (2.0 * (1.0 - poisson * poisson))
    amin = min(A, B)
    ratio = max(A, B) / amin
    if ratio - 1.0 < 1e-12:
        m = 0.0
        major = (3.0 * normal_force / (8.0 * estar * amin)) ** (1.0 / 3.0)
        kk = 0.5 * math.pi
    else:
        # root in t = -log(1 - m) (residual monotone increasing in t). Start from Greenwood's
        # approximation minor/major ~ ratio^(-2/3), bracket, then Illinois regula falsi.
        t0 = max(-2.0 * math.log(ratio ** (-2.0 / 3.0)), 1e-12)
        tlo = 0.5 * t0
        flo = _shape_res_nb(-math.expm1(-tlo), ratio)
        while flo > 0.0 and tlo > 1e-14:
            tlo *= 0.25
            flo = _shape_res_nb(-math.expm1(-tlo), ratio)
        thi = 1.6 * t0 + 1e-12
        fhi = _shape_res_nb(-math.expm1(-thi), ratio)
        while fhi < 0.0 and thi < 37.0:
            thi = min(2.0 * thi, 37.0)
            fhi = _shape_res_nb(-math.expm1(-thi), ratio)
        side = 0
        tm = 0.5 * (tlo + thi)
        for _ in range(100):
            if flo >= 0.0:
                tm = tlo
                break
            if fhi <= 0.0:
                tm = thi
                break
            tm = (tlo * fhi - thi * flo) / (fhi - flo)
            fm = _shape_res_nb(-math.expm1(-tm), ratio)
            if fm == 0.0 or (thi - tlo) < 1e-15 * thi:
                break
            if fm > 0.0:
                thi = tm
                fhi = fm
                if side == 1:
                    flo *= 0.5
                side = 1
            else:
                tlo = tm
                flo = fm
                if side == -1:
                    fhi *= 0.5
                side = -1
            if abs(fm) < 1e-15 * ratio:
                break
        m = -math.expm1(-tm)
        kk, s = _agm_k_c2(m)
        major = (3.0 * normal_force * kk * s / (2.0 * math.pi * estar * amin * m)) ** (1.0 / 3.0)
    minor = major * math.sqrt(1.0 - m)
    approach = 3.0 * normal_force * kk / (2.0 * math.pi * major * estar)
    if A <= B:
        a = major
        b = minor
    else:
        a = minor
        b = major
    p0 = 3.0 * normal_force / (2.0 * math.pi * a * b)
    return a, b, p0, approach


@njit(cache=True)
def _hertz_array_kernel(A, B, N, E, nu, out):
    for i in range(A.shape[0]):
        a, b, p0, d = hertz_patch_nb(A[i], B[i], N[i], E[i], nu[i])
        out[0, i] = a
        out[1, i] = b
        out[2, i] = p0
        out[3, i] = d


def hertz_patch_array(A, B, normal_force, youngs_modulus, poisson):
    """Vectorised Hertz solution on broadcast arrays (SI). Returns ``(a, b, p0, approach)`` arrays
    of the broadcast shape. Raises :class:`ContactError` naming the argument for any invalid
    element (non-positive curvature or load, non-finite values)."""
    arrs = np.broadcast_arrays(*(np.asarray(v, dtype=np.float64) for v in
                                 (A, B, normal_force, youngs_modulus, poisson)))
    names = ("A", "B", "normal_force", "youngs_modulus", "poisson")
    for name, v in zip(names, arrs):
        if not np.all(np.isfinite(v)):
            raise ContactError(f"{name}: contains non-finite values")
    for name, v in zip(names[:4], arrs[:4]):
        if np.any(v <= 0.0):
            raise ContactError(f"{name}: must be > 0 everywhere (min {v.min()})")
    if np.any((arrs[4] <= -1.0) | (arrs[4] > 0.5)):
        raise ContactError("poisson: must be in (-1, 0.5]")
    shape = arrs[0].shape
    flat = [np.ascontiguousarray(v.ravel()) for v in arrs]
    out = np.empty((4, flat[0].size))
    _hertz_array_kernel(*flat, out)
    return tuple(out[k].reshape(shape) for k in range(4))
