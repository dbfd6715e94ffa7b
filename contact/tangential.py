"""Tangential rolling contact on a Hertzian ellipse: FASTSIM and FaStrip (SI units).

Conventions (issue 3, domain brief sections 3-4, trap T7):

* rolling in +x (the leading edge is ``x = +a``), ``a`` along the rolling direction, ``b`` lateral;
* creepages ``creepage_x`` (xi), ``creepage_y`` (eta) are the wheel's rigid slip velocity relative to
  the rail divided by the rolling speed; ``spin`` (phi) in 1/m; rigid slip field
  ``w = (xi - phi y, eta + phi x)``;
* tractions ``px, py`` (Pa) and forces ``fx, fy`` (N), ``mz`` (N m, about the patch centre) are those
  acting on the wheel. This is CONTACT's convention (forces on body 1, creepage of body 1 relative
  to body 2), so a positive creepage gives a negative force and CONTACT results compare after unit
  conversion only (CPHI 1/mm -> 1/m: x 1000; MZ N mm -> N m: / 1000);
* local micro-slip ``slip_x, slip_y`` (dimensionless, slip velocity / rolling speed; zero in stick);
* ``dissipation = sum |q| |s| dA`` (N): frictional power divided by the rolling speed, >= 0.

Grid (fixed contract, the wear package depends on it): ``grid=(nx, ny)`` gives ny lateral strips of
equal width ``dy = 2b/ny`` with centres ``y_j = -b + (j + 1/2) dy``; strip j has half-length
``a_j = a sqrt(1 - y_j^2/b^2)`` and nx cells of length ``dx_j = 2 a_j / nx``; cell i = 0 is at the
leading edge, cell i spans ``x in [a_j - (i+1) dx_j, a_j - i dx_j]`` (centre ``a_j - (i+1/2) dx_j``).
Cell arrays are shaped (ny, nx).

FASTSIM (Kalker 1982; brief 4.1) with three flexibilities ``L1 = 8a/(3 C11 G)``,
``L2 = 8a/(3 C22 G)``, ``L3 = pi a sqrt(a/b)/(4 C23 G)`` (brief 3.3, CONTACT ``simpflex``), blended
towards the single flexibility with weight ``min(1, f/3)`` (f = creepage / characteristic creepage,
CONTACT's rule; no effect in the linear range, see ``_patch_setup``):
march from the leading edge, stick trial ``p* = p_prev - (xi/L1 - phi y/L3, eta/L2 + phi x/L3) dx``,
traction bound ``g = mu p_z`` with elliptic Hertz ``p_z = 3N/(2 pi a b) sqrt(1 - x^2/a^2 - y^2/b^2)``
(bound "elliptic", CONTACT B=2) or Kalker's parabolic ``p_z = 2N/(pi a b)(1 - x^2/a^2 - y^2/b^2)``
(bound "parabolic", B=3), sampled at the cell centres and scaled by one constant per patch so that
the discretised pressure integrates to N exactly (``sum p_z dA = N``; full sliding gives
``|F| = mu N``); slip: ``p = g p*/|p*|``, ``s = (L1 (p_x - p*_x), L2 (p_y - p*_y)) / dx``.

FaStrip (Sichani, Enblom & Berg, Wear 2016; CONTACT ``m_solvpt.f90: modif_fastrip``, M=5; brief 4.2):
the FASTSIM pass above, then per strip Kalker's strip theory with the scaled creepages
``xi' = -2(1-nu) G C11 xi/(pi^2 mu p0)``, ``eta' = -2(1-nu) G C22 eta/(pi^2 mu p0)``,
``phi' = -3 G sqrt(ab) C23 phi/(2 pi mu p0)`` (minus signs: our/CONTACT creepage convention),
slip length ``d_j = a/(1-nu) [sqrt(eta'^2 + (1-phi'^2)(xi' - phi' y_j/a)^2) + eta' phi'] / (1 - phi'^2)``,
evaluated in the equivalent form ``a/(1-nu) (eta'^2 + e^2)/(sqrt(disc) - eta' phi')`` that is regular
at ``|phi'| = 1`` and continues to ``|phi'| > 1`` (the whole strip slides if the discriminant
is negative, ``d_j <= 0``/infinite, or ``d_j >= a_j``, brief 4.2 step 4), adhesion
zone ``x > 2 d_j - a_j`` with the analytic tractions
``q_x = (mu p0/a) kappa [sqrt(a_j^2 - x^2) - sqrt((a_j - d_j)^2 - (x - d_j)^2)]``,
``q_y = (mu p0/a) [lambda sqrt(a_j^2 - x^2) - lambda' sqrt((a_j - d_j)^2 - (x - d_j)^2)]``, zero local
slip there (brief 4.2 step 8); the cells take the exact cell average of these
expressions (closed-form integrals) instead of the centre value in the leading cell and in the three
adhesion cells next to the slip boundary, because the no-slip traction is singular like 1/sqrt at the
trailing edge and centre sampling loses ~5 % of the linear-theory force at nx = 50.
Small-creepage limit: per strip the adhesion traction integrates to
``(mu p0/a)(pi/2)(2 a_j d_j - d_j^2)``; with ``d_j = a xi'/(1-nu)`` and ``sum_j a_j dy -> pi a b/2``
the O(d) term is ``G c^2 C11 xi`` (resp. C22, C23), i.e. Kalker's linear theory (brief 3.2).
Slip zone (the trailing ``2 d_j`` of a strip, or all of a strip that strip theory lets slide):
traction magnitude = the bound ``mu p_z``, direction and micro-slip from the FASTSIM pass (brief 4.2
step 7; CONTACT rev. 2707). The earlier version kept the FASTSIM pass's *stick* traction there,
so FaStrip lost up to 9.6 % of the linear force (issue 14).
A strip keeps the plain FASTSIM pass if its analytic strip-theory traction would exceed the traction
bound anywhere (checked exactly at the leading edge, see ``_strip_theory``; it can only fail for
|phi'| > 1). The discretised strip-theory tractions are also capped at the local traction bound.

Accuracy (public CONTACT sweep, 120 Hertzian cases, 50 x 50; ``tests/test_contact_reference_sweep.py``,
``benchmarks/bench_contact_mechanics.py``): FaStrip forces within a median 0.6 / p90 3.5 / max 7.8 %
of mu N of the exact half-space solution (CONTACT's FaStrip 0.5 / 3.5 / 7.4); frictional power at
|F| >= 0.5 mu N: FaStrip p90 24 % (CONTACT's FaStrip 26 %), FASTSIM with the parabolic bound p90 5 %
-- use ``method="fastsim", bound="parabolic"`` where the frictional power / wear matters.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numba
import numpy as np
from numba import njit, prange

from railwear.contact.errors import ContactError
from railwear.contact.kalker import _TABLE, _kalker_c123

__all__ = [
    "METHOD_FASTSIM", "METHOD_FASTRIP", "BOUND_ELLIPTIC", "BOUND_PARABOLIC",
    "PatchResult", "PatchesResult", "patch_cells_nb", "patch_totals_nb", "solve_patch",
    "solve_patches",
]

METHOD_FASTSIM = 0
METHOD_FASTRIP = 1
BOUND_ELLIPTIC = 0
BOUND_PARABOLIC = 1

_METHODS = {"fastsim": METHOD_FASTSIM, "fastrip": METHOD_FASTRIP}
_BOUNDS = {"elliptic": BOUND_ELLIPTIC, "parabolic": BOUND_PARABOLIC}
_BLEND_LENGTH = 1.0e-3  # m, length scale of the spin in the blending weight (CONTACT: mm)


# ---------------------------------------------------------------------------------------------
# compiled kernels
# ---------------------------------------------------------------------------------------------
@njit(cache=True)
def _strip_theory(a, nu, xi_p, eta_p, phi_p, y, aj):
    """Kalker strip theory for one strip (brief 4.2 steps 4-6): returns (d_j, kappa, lambda,
    lambda', no_adhesion); no_adhesion is True if the strip has no strip-theory adhesion zone:
    then d_j = +a_j if strip theory says the whole strip slides, d_j = -a_j if its traction
    would exceed the local traction bound (the strip then keeps the plain FASTSIM pass).

    The normalised slip length D = d_j (1 - nu)/a solves D^2 = e^2 + (eta' + phi' D)^2
    (e = xi' - phi' y_j/a), i.e. (1 - phi'^2) D^2 - 2 eta' phi' D - (eta'^2 + e^2) = 0, whose
    root D = [sqrt(disc) + eta' phi']/(1 - phi'^2), disc = eta'^2 + (1 - phi'^2) e^2, is
    evaluated in the rationalised form D = (eta'^2 + e^2)/(sqrt(disc) - eta' phi'). This form has
    no 0/0 at |phi'| = 1 and continues the same root to |phi'| > 1 (the smaller positive root
    when eta' phi' < 0): spin-dominated strips with opposing lateral creepage keep a leading
    adhesion zone. The whole strip slides only if disc < 0 (no real root), if the root is not
    positive (sqrt(disc) <= eta' phi', i.e. d_j < 0 or d_j infinite) or if d_j >= a_j.
    """
    ex = xi_p - phi_p * y / a
    disc = eta_p * eta_p + (1.0 - phi_p * phi_p) * ex * ex
    if disc < 0.0:
        return aj, 0.0, 0.0, 0.0, True
    den0 = math.sqrt(disc) - eta_p * phi_p
    num = eta_p * eta_p + ex * ex
    if num == 0.0:
        dd = 0.0
    elif den0 <= 0.0 or num >= den0 * 1e300:
        return aj, 0.0, 0.0, 0.0, True
    else:
        dd = num / den0 * a / (1.0 - nu)
    if dd >= aj:
        return aj, 0.0, 0.0, 0.0, True
    ey = eta_p + phi_p * dd / a
    den = math.sqrt(max(1e-40, ex * ex + ey * ey))
    kap = ex / den
    lam = ey / den
    # Traction-bound check of the analytic adhesion-zone traction (brief 4.2 step 6): the strip
    # theory is applied to a strip only if it nowhere exceeds the local traction bound. With
    # t = sqrt((a_j-d)^2 - (x-d)^2)/sqrt(a_j^2 - x^2) the ratio |q|/(mu p) squared is
    # (1-t)^2 + 2 lambda phi' t (1-t) + phi'^2 t^2, convex in t, equal to 1 at the slip boundary
    # (t = 0) and t grows monotonically to sqrt((a_j - d_j)/a_j) at the leading edge, so the
    # check at the leading edge is exact for the continuous strip (always met for |phi'| <= 1).
    # If it fails (only for |phi'| > 1) the strip keeps the plain FASTSIM pass. (CONTACT rev.
    # 2707 checks against mu p0 instead, the peak pressure's bound; measured: same accuracy on
    # the public sweep, but the dynamics creep law built from it made the short twist-check run
    # of tests/test_checks.py diverge, so the stricter local check is kept.)
    t = math.sqrt((aj - dd) / aj)
    r2 = (1.0 - t) * (1.0 - t) + 2.0 * lam * phi_p * t * (1.0 - t) + phi_p * phi_p * t * t
    if r2 > 1.0 + 1e-9:
        return -aj, 0.0, 0.0, 0.0, True
    return dd, kap, lam, lam - phi_p, False


@njit(cache=True)
def _sqrt_int(x, c, r):
    """Antiderivative of sqrt(r^2 - (x - c)^2) (zero outside |x - c| <= r, clipped)."""
    u = x - c
    if u >= r:
        return 0.25 * math.pi * r * r
    if u <= -r:
        return -0.25 * math.pi * r * r
    return 0.5 * (u * math.sqrt(r * r - u * u) + r * r * math.asin(u / r))


@njit(cache=True)
def _strip_sq(x, dxj, avg, aj, dd, ad):
    """(sq_cnt, sq_adh) of the strip-theory tractions for the cell centred at x: exact cell
    averages if ``avg`` (cells next to the slip boundary, where the no-slip traction is singular
    like 1/sqrt and the midpoint rule loses ~5 % of the force at nx = 50, and the leading cell),
    centre values elsewhere."""
    if avg:
        xl = x - 0.5 * dxj
        xh = x + 0.5 * dxj
        sq_cnt = (_sqrt_int(xh, 0.0, aj) - _sqrt_int(xl, 0.0, aj)) / dxj
        sq_adh = (_sqrt_int(xh, dd, ad) - _sqrt_int(xl, dd, ad)) / dxj
        return sq_cnt, sq_adh
    sq_cnt = math.sqrt(max(0.0, aj * aj - x * x))
    xd = x - dd
    sq_adh = math.sqrt(max(0.0, ad * ad - xd * xd))
    return sq_cnt, sq_adh


@njit(cache=True)
def _patch_setup(a, b, normal_force, creepage_x, creepage_y, spin, mu, shear_modulus, poisson,
                 method_code, bound_code, nx, ny, table):
    """Quantities shared by the cell and totals kernels: flexibilities L1, L2, L3 (brief §3.3),
    bound scale, strip-theory creepages ξ', η', φ' (brief §4.2 step 2), slip rates ξ/L1, η/L2,
    φ/L3, strip width, 1/a² and μ p0/a (Pa/m) of the strip-theory tractions.

    Bound normalisation (issue 14): the cell pressures are the centre values of the Hertz
    (or parabolic) pressure times a constant ``knorm`` chosen so that the discretised pressure
    integrates to N exactly, ``Σ p_z ΔA = N``: every strip is sampled at the same relative
    positions ``u_i = x_i/a_j``, so the midpoint sum along a strip is ``S_x(nx)`` times the exact
    strip integral, and across the strips the midpoint rule on ``r_j = 1 - y_j²/b²`` (elliptic:
    strip load ∝ r_j) resp. ``r_j^{3/2}`` (parabolic) is summed directly. Without it full sliding
    reached only ≈0.995 μN on 50 × 50 (the centre sampling of √ loses area at the strip ends);
    with it ``|F| → μN`` to rounding."""
    pi = math.pi
    G = shear_modulus
    nu = poisson
    aob = a / b
    c11, c22, c23 = _kalker_c123(aob, nu, table)
    L1 = 8.0 * a / (3.0 * c11 * G)
    L2 = 8.0 * a / (3.0 * c22 * G)
    L3 = pi * a * math.sqrt(aob) / (4.0 * c23 * G)
    # Blending of the three flexibilities towards the single "cross" flexibility
    # L = (xi^2 + eta^2 + (phi f4/f3)^2)/(xi^2/L1 + eta^2/L2 + (phi f4/f3)^2/L3), f3 = 8a/3,
    # f4 = pi a^2/4, with weight w = min(1, f/3), f = |creepage| / |characteristic creepage|
    # (characteristic creepages mu N/(G c^2 C11), mu N/(G c^2 C22), mu N/(G c^3 C23));
    # Vollebregt's blending as in CONTACT (m_hertz.f90: simpflex, open-source rev. 2707, which
    # builds f with the spin in 1/mm: _BLEND_LENGTH = 1 mm reproduces its weights). w -> 0 in the
    # linear range, so the linear theory limit is untouched. Measured on the public reference
    # sweep (120 cases): without blending FaStrip's worst force error was 13.7 % of mu N
    # (lateral creepage + spin), with it 7.8 %.
    cc = math.sqrt(a * b)
    kch = G * cc * cc / (mu * normal_force)
    ls = _BLEND_LENGTH
    num = creepage_x * creepage_x + creepage_y * creepage_y + (spin * ls) ** 2
    den = ((1.0 / (kch * c11)) ** 2 + (1.0 / (kch * c22)) ** 2
           + (ls / (kch * cc * c23)) ** 2)
    wgt = min(1.0, math.sqrt(num / den) / 3.0)
    if wgt > 0.0:
        sp4 = spin * (pi * a * a / 4.0) / (8.0 * a / 3.0)
        lnum = creepage_x * creepage_x + creepage_y * creepage_y + sp4 * sp4
        lden = creepage_x * creepage_x / L1 + creepage_y * creepage_y / L2 + sp4 * sp4 / L3
        lc = lnum / lden
        L1 = (1.0 - wgt) * L1 + wgt * lc
        L2 = (1.0 - wgt) * L2 + wgt * lc
        L3 = (1.0 - wgt) * L3 + wgt * lc
    p0 = 1.5 * normal_force / (pi * a * b)
    parabolic = bound_code == BOUND_PARABOLIC
    # midpoint sums of the normalised strip shape: elliptic sqrt(1 - u^2) (exact integral pi/2),
    # parabolic 1 - u^2 (exact 4/3), over u in [-1, 1] (du = 2/nx); across strips r_j resp.
    # r_j^1.5 over [-1, 1] (exact 4/3 resp. 3 pi/8)
    sx_sum = 0.0
    for i in range(nx):
        u = 1.0 - (i + 0.5) * 2.0 / nx
        w = 1.0 - u * u
        sx_sum += w if parabolic else math.sqrt(w)
    sx_sum *= 2.0 / nx
    sy_sum = 0.0
    for j in range(ny):
        v = -1.0 + (j + 0.5) * 2.0 / ny
        w = 1.0 - v * v
        sy_sum += w * math.sqrt(w) if parabolic else w
    sy_sum *= 2.0 / ny
    if parabolic:
        knorm = (4.0 / 3.0) / sx_sum * (3.0 * pi / 8.0) / sy_sum
        pscale = knorm * 2.0 * normal_force / (pi * a * b)
    else:
        knorm = (0.5 * pi) / sx_sum * (4.0 / 3.0) / sy_sum
        pscale = knorm * p0
    fastrip = method_code == METHOD_FASTRIP
    xi_p = 0.0
    eta_p = 0.0
    phi_p = 0.0
    if fastrip:
        kfac = 2.0 * (1.0 - nu) * G / (pi * pi * mu * p0)
        xi_p = -kfac * c11 * creepage_x
        eta_p = -kfac * c22 * creepage_y
        phi_p = -3.0 * G * math.sqrt(a * b) * c23 * spin / (2.0 * pi * mu * p0)
    return (L1, L2, L3, pscale, parabolic, fastrip, xi_p, eta_p, phi_p, creepage_x / L1,
            creepage_y / L2, spin / L3, 2.0 * b / ny, 1.0 / (a * a), mu * p0 / a)


@njit(cache=True)
def _shape(nx, parabolic):
    """Normalised pressure shape along a strip at the cell centres u_i = 1 - (i + 1/2) 2/nx:
    sqrt(1 - u^2) (elliptic) or 1 - u^2 (parabolic), shape (nx,)."""
    out = np.empty(nx)
    for i in range(nx):
        u = 1.0 - (i + 0.5) * 2.0 / nx
        w = 1.0 - u * u
        out[i] = w if parabolic else math.sqrt(w)
    return out


@njit(cache=True)
def _march_strip(a, nu, mu, y, r, aj, nx, fastrip, parabolic, pscale, shape, xi_p, eta_p,
                 phi_p, wx0, wy0, wsp, L1, L2, mup0a, lead, store, j, px, py, slip_x, slip_y,
                 pressure):
    """One strip, leading -> trailing edge (brief 4.1/4.2; module docstring). Returns the strip
    sums (Σq_x, Σq_y, Σ(x q_y - y q_x), Σ|q||s|) per unit cell area; fills row ``j`` of the cell
    arrays if ``store``.

    FASTSIM pass (brief 4.1): trial ``p* = p_prev - w dx``, ``p = μ p_z p*/|p*|`` if
    ``|p*| > μ p_z`` with micro-slip ``s = (L1 (p_x - p*_x), L2 (p_y - p*_y))/dx``, else ``p = p*``,
    ``s = 0``. FaStrip (brief 4.2): cells with centre in the strip-theory adhesion zone
    ``x > 2 d_j - a_j`` take the analytic strip-theory traction (zero slip); every cell of the
    strip-theory slip zone -- the trailing part, or the whole strip when strip theory says it
    slides -- takes the traction bound ``μ p_z`` in the direction of the FASTSIM pass, with the
    FASTSIM micro-slip (zero where that pass sticks; brief 4.2 steps 7-8, CONTACT rev. 2707).
    (This project's earlier FaStrip kept FASTSIM's *stick* traction in those cells: the strip-
    theory slip zone then carried less than the bound and FaStrip was 8 % below Kalker's linear
    force at 5 % of saturation, issue 14.) A strip whose strip-theory traction would exceed the
    bound keeps the plain FASTSIM pass."""
    dxj = 2.0 * aj / nx
    incx = (wx0 - wsp * y) * dxj
    inc_y0 = wy0 * dxj
    inc_ys = wsp * dxj
    l1dx = L1 / dxj
    l2dx = L2 / dxj
    xlim = aj
    dd = 0.0
    kap = 0.0
    lam = 0.0
    lamp = 0.0
    saturate = False
    if fastrip:
        dd, kap, lam, lamp, no_adh = _strip_theory(a, nu, xi_p, eta_p, phi_p, y, aj)
        if not no_adh:
            xlim = 2.0 * dd - aj
            saturate = True
        else:
            saturate = dd > 0.0       # strip theory: the whole strip slides
            dd = 0.0
    ad = aj - dd
    fsx = 0.0
    fsy = 0.0
    sfx = 0.0
    sfy = 0.0
    smz = 0.0
    sds = 0.0
    # p_z = pscale sqrt(r_j) sqrt(1 - u_i^2) (elliptic) or pscale r_j (1 - u_i^2) (parabolic),
    # u_i = x_i/a_j the same for every strip: shape[i] is precomputed per patch
    gs = mu * pscale * (r if parabolic else math.sqrt(r))
    for i in range(nx):
        x = aj - (i + 0.5) * dxj
        g = gs * shape[i]
        # FASTSIM pass (state fsx, fsy = FASTSIM traction of the previous cell)
        if i == 0:
            tx = -lead * incx
            ty = -lead * (inc_y0 + inc_ys * x)
        else:
            tx = fsx - incx
            ty = fsy - inc_y0 - inc_ys * x
        t2 = tx * tx + ty * ty
        ssx = 0.0
        ssy = 0.0
        if t2 > g * g:
            sc = g / math.sqrt(t2)
            fsx = tx * sc
            fsy = ty * sc
            ssx = l1dx * (fsx - tx)
            ssy = l2dx * (fsy - ty)
        else:
            fsx = tx
            fsy = ty
        if x > xlim:
            # strip-theory adhesion zone
            ssx = 0.0
            ssy = 0.0
            sq_cnt, sq_adh = _strip_sq(x, dxj, i == 0 or x - xlim < 3.0 * dxj, aj, dd, ad)
            qx = mup0a * kap * (sq_cnt - sq_adh)
            qy = mup0a * (lam * sq_cnt - lamp * sq_adh)
            t2 = qx * qx + qy * qy
            if t2 > g * g:
                sc = g / math.sqrt(t2)
                qx *= sc
                qy *= sc
        else:
            qx = fsx
            qy = fsy
            if saturate and ssx == 0.0 and ssy == 0.0:
                t2 = qx * qx + qy * qy
                if t2 > 0.0:
                    sc = g / math.sqrt(t2)
                    qx *= sc
                    qy *= sc
            if ssx != 0.0 or ssy != 0.0:
                sds += math.sqrt((qx * qx + qy * qy) * (ssx * ssx + ssy * ssy))
        sfx += qx
        sfy += qy
        smz += x * qy - y * qx
        if store:
            pressure[j, i] = g / mu
            px[j, i] = qx
            py[j, i] = qy
            slip_x[j, i] = ssx
            slip_y[j, i] = ssy
    return sfx, sfy, smz, sds


@njit(cache=True)
def patch_cells_nb(a, b, normal_force, creepage_x, creepage_y, spin, mu, shear_modulus, poisson,
                   method_code, bound_code, px, py, slip_x, slip_y, pressure, strip_y, strip_dx):
    """FASTSIM / FaStrip cell solution of one Hertzian patch (compiled; callable from njit code).

    Inputs SI (m, N, -, 1/m, -, Pa, -); ``method_code`` 0 = FASTSIM, 1 = FaStrip; ``bound_code``
    0 = elliptic, 1 = parabolic traction bound. Fills the preallocated float64 arrays
    ``px, py`` (Pa, traction on the wheel), ``slip_x, slip_y`` (-, zero in stick), ``pressure``
    (Pa, the pressure of the traction bound), shaped (ny, nx), and ``strip_y`` (m), ``strip_dx``
    (m), shaped (ny,). Returns ``(fx, fy, mz, dissipation)`` in N, N, N m, N. Grid layout and
    equations: module docstring. No input validation (use :func:`solve_patch` from Python).
    """
    return _patch_core(a, b, normal_force, creepage_x, creepage_y, spin, mu, shear_modulus,
                       poisson, method_code, bound_code, px, py, slip_x, slip_y, pressure,
                       strip_y, strip_dx, _TABLE)


@njit(cache=True)
def _patch_core(a, b, normal_force, creepage_x, creepage_y, spin, mu, shear_modulus, poisson,
                method_code, bound_code, px, py, slip_x, slip_y, pressure, strip_y, strip_dx,
                table):
    """Body of :func:`patch_cells_nb`; ``table`` is the Kalker table (passed explicitly so that
    parallel callers can be cached)."""
    ny, nx = px.shape
    (L1, L2, L3, pscale, parabolic, fastrip, xi_p, eta_p, phi_p, wx0, wy0, wsp, dy, inva2,
     mup0a) = _patch_setup(a, b, normal_force, creepage_x, creepage_y, spin, mu, shear_modulus,
                           poisson, method_code, bound_code, nx, ny, table)
    shape = _shape(nx, parabolic)
    fx = 0.0
    fy = 0.0
    mz = 0.0
    diss = 0.0
    for j in range(ny):
        y = -b + (j + 0.5) * dy
        r = 1.0 - (y / b) * (y / b)
        aj = a * math.sqrt(r)
        strip_y[j] = y
        strip_dx[j] = 2.0 * aj / nx
        sfx, sfy, smz, sds = _march_strip(a, poisson, mu, y, r, aj, nx, fastrip, parabolic,
                                          pscale, shape, xi_p, eta_p, phi_p, wx0, wy0, wsp, L1,
                                          L2, mup0a, 1.0, True, j, px, py, slip_x, slip_y,
                                          pressure)
        da = strip_dx[j] * dy
        fx += sfx * da
        fy += sfy * da
        mz += smz * da
        diss += sds * da
    return fx, fy, mz, diss


@njit(cache=True)
def _totals_core(a, b, normal_force, creepage_x, creepage_y, spin, mu, shear_modulus, poisson,
                 method_code, bound_code, nx, ny, table, lead=1.0):
    """Totals (fx, fy, mz, dissipation) of the same algorithm as :func:`_patch_core` on the same
    (nx, ny) grid, without cell arrays. ``lead`` is the length of the first FASTSIM march step in
    cells: 1.0 is CONTACT's implicit Euler step (the cell-array algorithm); 0.5 starts the march
    at the leading edge itself."""
    (L1, L2, L3, pscale, parabolic, fastrip, xi_p, eta_p, phi_p, wx0, wy0, wsp, dy, inva2,
     mup0a) = _patch_setup(a, b, normal_force, creepage_x, creepage_y, spin, mu, shear_modulus,
                           poisson, method_code, bound_code, nx, ny, table)
    shape = _shape(nx, parabolic)
    dummy = np.empty((1, 1))
    fx = 0.0
    fy = 0.0
    mz = 0.0
    diss = 0.0
    for j in range(ny):
        y = -b + (j + 0.5) * dy
        r = 1.0 - (y / b) * (y / b)
        aj = a * math.sqrt(r)
        sfx, sfy, smz, sds = _march_strip(a, poisson, mu, y, r, aj, nx, fastrip, parabolic,
                                          pscale, shape, xi_p, eta_p, phi_p, wx0, wy0, wsp, L1,
                                          L2, mup0a, lead, False, j, dummy, dummy, dummy, dummy,
                                          dummy)
        da = 2.0 * aj / nx * dy
        fx += sfx * da
        fy += sfy * da
        mz += smz * da
        diss += sds * da
    return fx, fy, mz, diss


@njit(cache=True)
def patch_totals_nb(a, b, normal_force, creepage_x, creepage_y, spin, mu, shear_modulus, poisson,
                    method_code, bound_code, px, py, slip_x, slip_y, pressure, strip_y, strip_dx,
                    strip_diss):
    """As :func:`patch_cells_nb`, and also fills ``strip_diss`` (ny,) with the per-strip
    dissipation ``sum_i |q||s| dx_j dy`` (N)."""
    return _patch_totals_core(a, b, normal_force, creepage_x, creepage_y, spin, mu,
                              shear_modulus, poisson, method_code, bound_code, px, py, slip_x,
                              slip_y, pressure, strip_y, strip_dx, strip_diss, _TABLE)


@njit(cache=True)
def _patch_totals_core(a, b, normal_force, creepage_x, creepage_y, spin, mu, shear_modulus,
                       poisson, method_code, bound_code, px, py, slip_x, slip_y, pressure,
                       strip_y, strip_dx, strip_diss, table):
    res = _patch_core(a, b, normal_force, creepage_x, creepage_y, spin, mu, shear_modulus,
                      poisson, method_code, bound_code, px, py, slip_x, slip_y, pressure,
                      strip_y, strip_dx, table)
    ny, nx = px.shape
    dy = 2.0 * b / ny
    for j in range(ny):
        s = 0.0
        for i in range(nx):
            sx = slip_x[j, i]
            sy = slip_y[j, i]
            if sx != 0.0 or sy != 0.0:
                qx = px[j, i]
                qy = py[j, i]
                s += math.sqrt((qx * qx + qy * qy) * (sx * sx + sy * sy))
        strip_diss[j] = s * strip_dx[j] * dy
    return res


@njit(cache=True, parallel=True)
def _solve_many(a, b, fn, cx, cy, sp, mu, G, nu, method_code, bound_code, nx, ny, want_strips,
                out, strip_y_out, strip_d_out, table, nthreads):
    m = a.shape[0]
    nblk = min(m, 4 * nthreads)
    if nblk < 1:
        return
    per = (m + nblk - 1) // nblk
    for blk in prange(nblk):
        px = np.empty((ny, nx))
        py = np.empty((ny, nx))
        sx = np.empty((ny, nx))
        sy = np.empty((ny, nx))
        pz = np.empty((ny, nx))
        syv = np.empty(ny)
        sdx = np.empty(ny)
        sdiss = np.empty(ny)
        i0 = blk * per
        i1 = min(m, i0 + per)
        for k in range(i0, i1):
            if want_strips:
                r = _patch_totals_core(a[k], b[k], fn[k], cx[k], cy[k], sp[k], mu[k], G[k], nu[k],
                                       method_code, bound_code, px, py, sx, sy, pz, syv, sdx,
                                       sdiss, table)
                for j in range(ny):
                    strip_y_out[k, j] = syv[j]
                    strip_d_out[k, j] = sdiss[j]
            else:
                r = _totals_core(a[k], b[k], fn[k], cx[k], cy[k], sp[k], mu[k], G[k], nu[k],
                                 method_code, bound_code, nx, ny, table, 1.0)
            out[0, k] = r[0]
            out[1, k] = r[1]
            out[2, k] = r[2]
            out[3, k] = r[3]


# ---------------------------------------------------------------------------------------------
# Python API
# ---------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class PatchResult:
    """Result of :func:`solve_patch` (SI). Totals ``fx, fy`` (N), ``mz`` (N m), ``dissipation`` (N);
    cell arrays (ny, nx): ``px, py`` (Pa), ``slip_x, slip_y`` (-), ``pressure`` (Pa), ``x`` (m, cell
    centres), ``in_slip`` (bool); strip arrays (ny,): ``y`` (m, strip centres), ``dx`` (m);
    ``dy`` (m)."""

    fx: float
    fy: float
    mz: float
    dissipation: float
    px: np.ndarray
    py: np.ndarray
    slip_x: np.ndarray
    slip_y: np.ndarray
    pressure: np.ndarray
    x: np.ndarray
    y: np.ndarray
    dx: np.ndarray
    dy: float
    in_slip: np.ndarray


@dataclass(frozen=True)
class PatchesResult:
    """Result of :func:`solve_patches`: arrays (M,) ``fx, fy`` (N), ``mz`` (N m), ``dissipation``
    (N); with ``strip_reductions=True`` also ``strip_y`` (M, ny, m) and ``strip_dissipation``
    (M, ny, N: per-strip sum of |q||s| dA), else None."""

    fx: np.ndarray
    fy: np.ndarray
    mz: np.ndarray
    dissipation: np.ndarray
    strip_y: np.ndarray | None = None
    strip_dissipation: np.ndarray | None = None


def _codes(method, bound, grid):
    if method not in _METHODS:
        raise ContactError(f"method: must be one of {sorted(_METHODS)}, got {method!r}")
    if bound not in _BOUNDS:
        raise ContactError(f"bound: must be one of {sorted(_BOUNDS)}, got {bound!r}")
    try:
        nx, ny = (int(v) for v in grid)
    except (TypeError, ValueError) as exc:
        raise ContactError(f"grid: must be a pair (nx, ny) of integers, got {grid!r}") from exc
    if nx < 1 or ny < 1 or nx * ny > 10_000_000:
        raise ContactError(f"grid: nx, ny must be >= 1 (and nx*ny <= 1e7), got {grid!r}")
    return _METHODS[method], _BOUNDS[bound], nx, ny


_POSITIVE = ("a", "b", "normal_force", "mu", "shear_modulus")


def _validate(values: dict) -> None:
    """values: name -> float64 array. Raise ContactError naming the first bad argument."""
    for name, v in values.items():
        bad = ~np.isfinite(v)
        if np.any(bad):
            raise ContactError(f"{name}: must be finite (got {v[bad].ravel()[0]})")
    for name in _POSITIVE:
        v = values[name]
        if np.any(v <= 0.0):
            raise ContactError(f"{name}: must be > 0 (got {v[v <= 0.0].ravel()[0]})")
    nu = values["poisson"]
    if np.any((nu < 0.0) | (nu >= 0.5)):
        raise ContactError("poisson: must be in [0, 0.5)")


_ARG_NAMES = ("a", "b", "normal_force", "creepage_x", "creepage_y", "spin", "mu", "shear_modulus",
              "poisson")
_CODES_CACHE: dict = {}


def _scalar_arg(name, v) -> float:
    """One scalar argument of :func:`solve_patch` as a float (cheap checks, no numpy for plain
    Python/numpy floats). Raises ContactError naming the argument."""
    if type(v) is not float:
        if np.ndim(v) != 0:
            raise ContactError(f"{name}: solve_patch takes scalars (use solve_patches for arrays)")
        try:
            v = float(v)
        except (TypeError, ValueError) as exc:
            raise ContactError(f"{name}: must be a real number, got {v!r}") from exc
    if not math.isfinite(v):
        raise ContactError(f"{name}: must be finite (got {v})")
    return v


def solve_patch(a, b, normal_force, creepage_x, creepage_y, spin, mu, shear_modulus, poisson,
                method="fastrip", grid=(50, 50), bound="elliptic") -> PatchResult:
    """Solve one Hertzian patch with FASTSIM or FaStrip (SI units, conventions: module docstring).

    ``a`` (rolling direction), ``b`` semi-axes (m); ``normal_force`` (N); creepages (-);
    ``spin`` (1/m); ``mu`` (-); ``shear_modulus`` (Pa); ``poisson`` (-);
    ``method`` in {"fastsim", "fastrip"}; ``grid=(nx, ny)``; ``bound`` in {"elliptic", "parabolic"}.
    Raises :class:`ContactError` naming the argument for non-positive a, b, normal_force, mu,
    shear_modulus, poisson outside [0, 0.5) or any non-finite value.

    Python-side cost per call ~15 us on top of the kernel (measured, benchmark part 0: plain-float
    validation, memoised method/bound/grid codes, the x grid filled in the kernel; issue 14: it
    was ~120 us with numpy validation, 0.35-1.2 ms per call in total).
    """
    key = (method, bound, grid if type(grid) is tuple else None)
    codes = _CODES_CACHE.get(key) if key[2] is not None else None
    if codes is None:
        codes = _codes(method, bound, grid)
        if key[2] is not None and len(_CODES_CACHE) < 64:
            _CODES_CACHE[key] = codes
    mcode, bcode, nx, ny = codes
    a = _scalar_arg("a", a)
    b = _scalar_arg("b", b)
    normal_force = _scalar_arg("normal_force", normal_force)
    creepage_x = _scalar_arg("creepage_x", creepage_x)
    creepage_y = _scalar_arg("creepage_y", creepage_y)
    spin = _scalar_arg("spin", spin)
    mu = _scalar_arg("mu", mu)
    shear_modulus = _scalar_arg("shear_modulus", shear_modulus)
    poisson = _scalar_arg("poisson", poisson)
    for name, v in (("a", a), ("b", b), ("normal_force", normal_force), ("mu", mu),
                    ("shear_modulus", shear_modulus)):
        if not v > 0.0:
            raise ContactError(f"{name}: must be > 0 (got {v})")
    if not 0.0 <= poisson < 0.5:
        raise ContactError("poisson: must be in [0, 0.5)")
    px = np.empty((ny, nx))
    py = np.empty((ny, nx))
    sx = np.empty((ny, nx))
    sy = np.empty((ny, nx))
    pz = np.empty((ny, nx))
    x = np.empty((ny, nx))
    strip_y = np.empty(ny)
    strip_dx = np.empty(ny)
    fx, fy, mz, diss = _solve_one(a, b, normal_force, creepage_x, creepage_y, spin, mu,
                                  shear_modulus, poisson, mcode, bcode, px, py, sx, sy, pz, x,
                                  strip_y, strip_dx)
    in_slip = (sx != 0.0) | (sy != 0.0)
    return PatchResult(fx, fy, mz, diss, px, py, sx, sy, pz, x, strip_y, strip_dx,
                       2.0 * b / ny, in_slip)


@njit(cache=True)
def _solve_one(a, b, normal_force, creepage_x, creepage_y, spin, mu, shear_modulus, poisson,
               method_code, bound_code, px, py, slip_x, slip_y, pressure, x, strip_y, strip_dx):
    """:func:`patch_cells_nb` plus the cell-centre x (m) array, for :func:`solve_patch`."""
    res = _patch_core(a, b, normal_force, creepage_x, creepage_y, spin, mu, shear_modulus,
                      poisson, method_code, bound_code, px, py, slip_x, slip_y, pressure,
                      strip_y, strip_dx, _TABLE)
    ny, nx = px.shape
    for j in range(ny):
        aj = 0.5 * nx * strip_dx[j]
        for i in range(nx):
            x[j, i] = aj - (i + 0.5) * strip_dx[j]
    return res


def solve_patches(a, b, normal_force, creepage_x, creepage_y, spin, mu, shear_modulus, poisson,
                  method="fastrip", grid=(50, 50), bound="elliptic", strip_reductions=False,
                  chunk_size=262_144) -> PatchesResult:
    """Solve M Hertzian patches (arguments broadcast to shape (M,), SI units, same meaning as in
    :func:`solve_patch`). Compiled (numba, cache=True), parallel over patches with per-thread
    scratch cells, so the working memory is O(threads * nx * ny) plus O(chunk_size) for the
    contiguous input copies; outputs are O(M) (O(M ny) with ``strip_reductions``).

    Returns :class:`PatchesResult` with totals fx, fy (N), mz (N m), dissipation (N) and, if
    ``strip_reductions``, the strip centres ``strip_y`` (M, ny) and per-strip dissipation
    (M, ny). Raises :class:`ContactError` naming the first invalid argument.
    """
    mcode, bcode, nx, ny = _codes(method, bound, grid)
    names = ("a", "b", "normal_force", "creepage_x", "creepage_y", "spin", "mu", "shear_modulus",
             "poisson")
    try:
        arrs = np.broadcast_arrays(*(np.asarray(v, dtype=np.float64) for v in
                                     (a, b, normal_force, creepage_x, creepage_y, spin, mu,
                                      shear_modulus, poisson)))
    except ValueError as exc:
        raise ContactError(f"arguments: shapes do not broadcast ({exc})") from exc
    shape = arrs[0].shape
    if len(shape) > 1:
        raise ContactError(f"arguments: must be scalars or 1-D arrays, got shape {shape}")
    m = int(np.prod(shape)) if shape else 1
    arrs = [v.reshape(m) for v in arrs]
    chunk_size = int(chunk_size)
    if chunk_size < 1:
        raise ContactError(f"chunk_size: must be >= 1, got {chunk_size}")
    out = np.empty((4, m))
    strip_y = np.empty((m, ny)) if strip_reductions else np.empty((0, ny))
    strip_d = np.empty((m, ny)) if strip_reductions else np.empty((0, ny))
    for s in range(0, m, chunk_size):
        e = min(m, s + chunk_size)
        part = [np.ascontiguousarray(v[s:e]) for v in arrs]
        _validate(dict(zip(names, part)))
        o = np.empty((4, e - s))
        if strip_reductions:
            sy_c = np.empty((e - s, ny))
            sd_c = np.empty((e - s, ny))
        else:
            sy_c = np.empty((0, ny))
            sd_c = np.empty((0, ny))
        _solve_many(*part, mcode, bcode, nx, ny, bool(strip_reductions), o, sy_c, sd_c, _TABLE,
                    numba.get_num_threads())
        out[:, s:e] = o
        if strip_reductions:
            strip_y[s:e] = sy_c
            strip_d[s:e] = sd_c
    return PatchesResult(out[0], out[1], out[2], out[3],
                         strip_y if strip_reductions else None,
                         strip_d if strip_reductions else None)
