"""Kalker's linear-theory creepage coefficients C11, C22, C23, C33 for elliptic contact.

Linear theory (Kalker 1990; domain brief section 3.2), ``c = sqrt(a b)``, forces on the body whose
creepage is given (CONTACT / Kalker sign convention)::

    Fx = -G c^2 C11 xi,   Fy = -G c^2 (C22 eta + c C23 phi),   Mz = -G c^3 (-C23 eta + C33 phi)

Source and interpolation (identical to CONTACT ``m_hertz.f90: linrol``, eve70a/CONTACT, Apache-2.0):

* C11, C22, C23: Kalker 1990 Table E.3 (a <= b block tabulated over g = a/b, a > b block over
  g = b/a, g = 0.1 ... 1.0 and nu = 0, 0.25, 0.5), linear interpolation in g, quadratic Lagrange
  interpolation of 1/C through nu = 0, 0.25, 0.5; Kalker's asymptotic expressions for g < 0.101.
  **Verified**: reproduces the brief's [D] table at nu = 0.28 (a/b = 0.2 ... 5) to 3 decimals and
  lies 1-4 % below CONTACT's discretised exact linear run (which reads 2-4 % high), see tests.
* C33: *not* in CONTACT. Values recalled from Kalker's table (brief section 3.2, tag [A]),
  same interpolation. **Partly verified**: against CONTACT's exact-run C33 row they agree within
  3-8 % for a/b <= 2 but are ~27 % low at a/b = 5 (0.57 vs 0.727); C33 for long narrow ellipses
  (a/b > 2) is uncertain. Outside the table: a/b < 0.1 uses the asymptote
  ``C33 ~ pi^2 / (16 (1 - nu) g)`` scaled to match the table at g = 0.1; b/a < 0.1 holds the
  g = 0.1 value (no reliable asymptote available) -- C33 only affects the spin moment Mz.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from railwear.contact._kernel import kernel
from railwear.contact.errors import ContactError

__all__ = ["kalker_coefficients", "kalker_coefficients_nb"]

# cij[icase, irow, inu, icoef]: icase 0: a <= b (g = a/b), 1: a > b (g = b/a); irow 0..9 -> g = 0.1..1.0;
# inu: nu = 0, 0.25, 0.5; icoef: C11, C22, C23, C33
_C11_AB = [(2.51, 3.31, 4.85), (2.59, 3.37, 4.81), (2.68, 3.44, 4.80), (2.78, 3.53, 4.82),
           (2.88, 3.62, 4.83), (2.98, 3.72, 4.91), (3.09, 3.81, 4.97), (3.19, 3.91, 5.05),
           (3.29, 4.01, 5.12), (3.40, 4.12, 5.20)]
_C22_AB = [(2.51, 2.52, 2.53), (2.59, 2.63, 2.66), (2.68, 2.75, 2.81), (2.78, 2.88, 2.98),
           (2.88, 3.01, 3.14), (2.98, 3.14, 3.31), (3.09, 3.28, 3.48), (3.19, 3.41, 3.65),
           (3.29, 3.54, 3.82), (3.40, 3.67, 3.98)]
_C23_AB = [(.334, .473, .731), (.483, .603, .809), (.607, .715, .889), (.720, .823, .977),
           (.827, .929, 1.07), (.930, 1.03, 1.18), (1.03, 1.14, 1.29), (1.13, 1.25, 1.40),
           (1.23, 1.36, 1.51), (1.33, 1.47, 1.63)]
_C33_AB = [(6.42, 8.28, 11.7), (3.46, 4.27, 5.66), (2.49, 2.96, 3.72), (2.02, 2.32, 2.77),
           (1.74, 1.93, 2.22), (1.56, 1.68, 1.86), (1.43, 1.50, 1.60), (1.34, 1.37, 1.42),
           (1.27, 1.27, 1.27), (1.21, 1.19, 1.16)]
_C11_BA = [(10.7, 11.7, 12.9), (6.96, 7.78, 8.82), (5.57, 6.34, 7.34), (4.84, 5.57, 6.57),
           (4.37, 5.10, 6.11), (4.06, 4.78, 5.80), (3.82, 4.54, 5.58), (3.65, 4.36, 5.42),
           (3.51, 4.22, 5.30), (3.40, 4.12, 5.20)]
_C22_BA = [(10.7, 12.8, 16.0), (6.96, 8.14, 9.79), (5.57, 6.40, 7.51), (4.84, 5.48, 6.31),
           (4.37, 4.90, 5.56), (4.06, 4.50, 5.04), (3.82, 4.21, 4.67), (3.65, 3.99, 4.39),
           (3.51, 3.81, 4.16), (3.40, 3.67, 3.98)]
_C23_BA = [(12.2, 14.6, 18.0), (5.72, 6.63, 7.89), (3.79, 4.32, 5.01), (2.88, 3.24, 3.70),
           (2.35, 2.62, 2.96), (2.01, 2.23, 2.50), (1.76, 1.95, 2.18), (1.58, 1.75, 1.94),
           (1.44, 1.59, 1.77), (1.33, 1.47, 1.63)]
_C33_BA = [(.795, .526, .228), (.828, .601, .341), (.868, .674, .446), (.912, .747, .549),
           (.958, .819, .650), (1.01, .892, .751), (1.05, .965, .852), (1.10, 1.04, .954),
           (1.16, 1.11, 1.06), (1.21, 1.19, 1.16)]

_TABLE = np.empty((2, 10, 3, 4))
for _k, (_ab, _ba) in enumerate(((_C11_AB, _C11_BA), (_C22_AB, _C22_BA), (_C23_AB, _C23_BA),
                                 (_C33_AB, _C33_BA))):
    _TABLE[0, :, :, _k] = np.array(_ab)
    _TABLE[1, :, :, _k] = np.array(_ba)
_TABLE.setflags(write=False)


@kernel
def _nu_interp(c0, c1, c2, nu):
    """Quadratic Lagrange interpolation of 1/C through nu = 0, 0.25, 0.5 (CONTACT linrol)."""
    inv = ((nu - 0.25) * (nu - 0.5) * 8.0 / c0 - (nu - 0.5) * nu * 16.0 / c1
           + nu * (nu - 0.25) * 8.0 / c2)
    return 1.0 / inv


@njit(cache=True)
def _table_value(table, icase, g, nu, icoef):
    irow = int(10.0 * g - 0.005)  # 1-based row of CONTACT; g in [0.101, 1]
    fac = 10.0 * g - irow
    lo = irow - 1
    hi = min(irow, 9)
    c = np.empty(3)
    for inu in range(3):
        c[inu] = fac * table[icase, hi, inu, icoef] + (1.0 - fac) * table[icase, lo, inu, icoef]
    return _nu_interp(c[0], c[1], c[2], nu)


@njit(cache=True)
def _kalker_kernel(aob, nu, table):
    """C11, C22, C23 (:func:`_kalker_c123`) and C33: table, or beyond g = 0.1 the 1/g asymptote
    matched to the table (a ≪ b) / the table's end value (a ≫ b)."""
    c11, c22, c23 = _kalker_c123(aob, nu, table)
    icase = 0 if aob <= 1.0 else 1
    g = aob if icase == 0 else 1.0 / aob
    if g < 0.101:
        if icase == 0:
            c33 = _table_value(table, 0, 0.101, nu, 3) * 0.101 / g
        else:
            c33 = _table_value(table, 1, 0.101, nu, 3)
    else:
        c33 = _table_value(table, icase, g, nu, 3)
    return c11, c22, c23, c33


@kernel
def _kalker_c123(aob, nu, table):
    """C11, C22, C23 only (no allocation) -- the hot path of FASTSIM/FaStrip."""
    if aob <= 1.0:
        g = aob
        icase = 0
    else:
        g = 1.0 / aob
        icase = 1
    pi = math.pi
    if g < 0.101:
        if icase == 0:
            c11 = pi * pi / 4.0 / (1.0 - nu)
            c22 = pi * pi / 4.0
            c23 = pi * math.sqrt(g) / 3.0 / (1.0 - nu) * (1.0 + nu * (math.log(16.0 / g) - 5.0))
        else:
            al = math.log(16.0 / (g * g))
            c11 = 2.0 * pi / (al - 2.0 * nu) / g * (1.0 + (3.0 - math.log(4.0)) / (al - 2.0 * nu))
            c22 = 2.0 * pi / g * (1.0 + (1.0 - nu) * (3.0 - math.log(4.0))
                                  / ((1.0 - nu) * al + 2.0 * nu)) / ((1.0 - nu) * al + 2.0 * nu)
            c23 = 2.0 * pi / 3.0 / g ** 1.5 / ((1.0 - nu) * al - 2.0 + 4.0 * nu)
        return c11, c22, c23
    irow = int(10.0 * g - 0.005)
    fac = 10.0 * g - irow
    lo = irow - 1
    hi = min(irow, 9)
    out0 = 0.0
    out1 = 0.0
    out2 = 0.0
    for icoef in range(3):
        c0 = fac * table[icase, hi, 0, icoef] + (1.0 - fac) * table[icase, lo, 0, icoef]
        c1 = fac * table[icase, hi, 1, icoef] + (1.0 - fac) * table[icase, lo, 1, icoef]
        c2 = fac * table[icase, hi, 2, icoef] + (1.0 - fac) * table[icase, lo, 2, icoef]
        v = _nu_interp(c0, c1, c2, nu)
        if icoef == 0:
            out0 = v
        elif icoef == 1:
            out1 = v
        else:
            out2 = v
    return out0, out1, out2


@njit(cache=True)
def kalker_coefficients_nb(a_over_b, poisson):
    """Compiled scalar form of :func:`kalker_coefficients`: returns (C11, C22, C23, C33).
    No validation (a_over_b > 0, 0 <= poisson <= 0.5 assumed)."""
    return _kalker_kernel(a_over_b, poisson, _TABLE)


def kalker_coefficients(a_over_b, poisson):
    """Kalker's creepage coefficients (C11, C22, C23, C33), dimensionless, for ellipse shape
    ``a_over_b`` (a along rolling direction) and Poisson's ratio ``poisson`` in [0, 0.5].

    Scalars give floats, arrays give arrays (broadcast). Table/interpolation: module docstring.
    Raises :class:`ContactError` for a_over_b <= 0, non-finite input or poisson outside [0, 0.5].
    """
    g = np.asarray(a_over_b, dtype=np.float64)
    nu = np.asarray(poisson, dtype=np.float64)
    if not np.all(np.isfinite(g)):
        raise ContactError("a_over_b: must be finite")
    if np.any(g <= 0.0):
        raise ContactError(f"a_over_b: must be > 0, got min {g.min()}")
    if not np.all(np.isfinite(nu)) or np.any((nu < 0.0) | (nu > 0.5)):
        raise ContactError("poisson: must be in [0, 0.5] (range of Kalker's table)")
    g, nu = np.broadcast_arrays(g, nu)
    if g.ndim == 0:
        return tuple(float(v) for v in _kalker_kernel(float(g), float(nu), _TABLE))
    out = np.empty((4,) + g.shape)
    for idx in np.ndindex(g.shape):
        vals = _kalker_kernel(float(g[idx]), float(nu[idx]), _TABLE)
        for k in range(4):
            out[(k,) + idx] = vals[k]
    return tuple(out[k] for k in range(4))
