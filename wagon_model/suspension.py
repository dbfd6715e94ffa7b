"""Force laws of the Y25 primary suspension, the side bearers and the centre pivot.

Two layers:

* ``*_nb`` functions — ``@kernel`` (:mod:`contact._kernel`: compiled, allocation-free) scalar
  laws ``force(deflection, velocity, p)`` that read a plain float64 parameter array ``p``
  (built by ``PrimarySuspension.to_array()`` etc.; index constants ``P_*``, ``SB_*``, ``CP_*``
  in :mod:`wagon_model.parameters`). They are meant to be
  called from the single numba ``ObjectGenericODE2`` user function of the Exudyn model.
* thin Python wrappers (same name without ``_nb``) that validate their input, accept arrays and
  parameter dataclasses, and raise :class:`~wagon_model.errors.ParameterError` naming the argument.

Sign convention (all laws): the returned value is the **element force with the sign of its cause** —
positive for positive deflection (compression, positive displacement) or positive relative
velocity, i.e. it *resists* the deflection / motion. The body whose motion makes the deflection
or velocity positive receives ``-F`` along that coordinate; the other body ``+F``.

Smoothness (for the implicit GeneralizedAlpha solver, exudyn-notes §B): every kink — spring
lift-off at zero deflection, inner-spring engagement, bump stops — is replaced by the C1 ramp
:func:`smooth_ramp_nb` of width ``w`` (exact outside ±w/2, maximum force error ``k·w/8`` at the
kink). Hence forces are C1 and stiffnesses continuous and piecewise linear. The lateral stiffness
step is a C1 cubic step. Friction is the C∞ regularised Coulomb law ``F = F_max·v/√(|v|²+ε²)``,
whose slope is bounded by ``F_max/ε``.
"""
from __future__ import annotations

import math

import numpy as np
from scipy.optimize import brentq

from contact._kernel import kernel

from .errors import ParameterError
from .parameters import (
    CENTRE_PIVOT_ARRAY_SIZE, CP_MU_R, CP_W_WIDTH, P_D_ENGAGE, P_D_STOP, P_K_BUMP, P_K_INNER,
    P_K_LAT_BUMP, P_K_LAT_INNER, P_K_LAT_OUTER, P_K_LONG_BUMP, P_LAT_CLEAR, P_K_OUTER, P_LENOIR_COEF, P_LENOIR_SHARE,
    P_LINK_LENGTH, P_LONG_CLEAR, P_SHEAR_FACTOR, P_V_WIDTH, P_W_KINK, P_W_LAT, PRIMARY_ARRAY_SIZE,
    SB_K, SB_K_BUMP, SB_MU, SB_PRELOAD_DEFL, SB_STOP, SB_V_WIDTH, SB_W_KINK, SIDE_BEARER_ARRAY_SIZE,
    CentrePivot, PrimarySuspension, SideBearer,
)

__all__ = [
    # numba kernels
    "smooth_ramp_nb", "smooth_ramp_slope_nb", "smooth_step_nb", "coulomb_2d_nb", "coulomb_3d_nb",
    "spring_set_vertical_force_nb", "spring_set_vertical_stiffness_nb", "lateral_stiffness_nb",
    "lateral_force_nb", "lateral_stop_force_nb", "lenoir_link_load_nb", "longitudinal_stiffness_nb", "longitudinal_force_nb",
    "lenoir_friction_force_nb", "primary_spring_set_force_nb", "side_bearer_normal_force_nb",
    "side_bearer_force_nb", "centre_pivot_moment_nb",
    # validated wrappers
    "spring_set_vertical_force", "spring_set_vertical_stiffness", "lateral_stiffness",
    "lateral_force", "lateral_stop_force", "longitudinal_stiffness", "longitudinal_force", "lenoir_friction_force",
    "primary_spring_set_force", "side_bearer_force", "centre_pivot_moment", "static_deflection",
]


# =============================================================================================
# smooth primitives
# =============================================================================================
@kernel
def smooth_ramp_nb(x, w):
    """C1 approximation of ``max(x, 0)``: 0 for x ≤ −w/2, x for x ≥ w/2, ``(x + w/2)²/(2w)`` between.

    Exact outside the band; value ``w/8`` at x = 0; slope continuous (linear 0 → 1 in the band).
    """
    h = 0.5 * w
    if x <= -h:
        return 0.0
    if x >= h:
        return x
    return (x + h) * (x + h) / (2.0 * w)


@kernel
def smooth_ramp_slope_nb(x, w):
    """Derivative of :func:`smooth_ramp_nb` (continuous, piecewise linear, 0 … 1)."""
    h = 0.5 * w
    if x <= -h:
        return 0.0
    if x >= h:
        return 1.0
    return (x + h) / w


@kernel
def smooth_step_nb(x, w):
    """C1 cubic step 0 → 1 over ``[−w/2, w/2]`` (``3t² − 2t³``, t = x/w + 1/2)."""
    t = x / w + 0.5
    if t <= 0.0:
        return 0.0
    if t >= 1.0:
        return 1.0
    return t * t * (3.0 - 2.0 * t)


@kernel
def smooth_step_slope_nb(x, w):
    """Derivative of :func:`smooth_step_nb` [1/m]."""
    t = x / w + 0.5
    if t <= 0.0 or t >= 1.0:
        return 0.0
    return 6.0 * t * (1.0 - t) / w


@kernel
def coulomb_2d_nb(v1, v2, f_max, v_eps):
    """Regularised 2-D Coulomb friction ``F = f_max · v / √(|v|² + v_eps²)`` (resisting sign).

    |F| < f_max always, → f_max for |v| ≫ v_eps (99 % at |v| = 7 v_eps); C∞; slope ≤ f_max/v_eps.
    Returns ``(F1, F2)``.
    """
    if f_max <= 0.0:
        return 0.0, 0.0
    c = f_max / math.sqrt(v1 * v1 + v2 * v2 + v_eps * v_eps)
    return c * v1, c * v2


@kernel
def coulomb_3d_nb(v1, v2, v3, f_max, v_eps):
    """3-D version of :func:`coulomb_2d_nb`; returns ``(F1, F2, F3)``."""
    if f_max <= 0.0:
        return 0.0, 0.0, 0.0
    c = f_max / math.sqrt(v1 * v1 + v2 * v2 + v3 * v3 + v_eps * v_eps)
    return c * v1, c * v2, c * v3


# =============================================================================================
# primary spring set
# =============================================================================================
@kernel
def spring_set_vertical_force_nb(dz, p):
    """Vertical force of one nested spring set [N] (≥ 0, compression positive).

    ``F = k_co·⟨dz⟩ + k_ci·⟨dz − Δ_e⟩ + k_bump·⟨dz − Δ_stop⟩`` with ⟨·⟩ the C1 ramp of width
    ``p[P_W_KINK]`` [P §2.2/Table 1; D Δ_e = 0.260 − 0.234 m, Δ_stop = first coil bind].
    ``dz`` [m] = outer-spring compression from its free length; the set lifts off (F = 0) for
    dz < 0 (springs sit loose in their cups — [A]). C1 in dz.
    """
    w = p[P_W_KINK]
    return (p[P_K_OUTER] * smooth_ramp_nb(dz, w)
            + p[P_K_INNER] * smooth_ramp_nb(dz - p[P_D_ENGAGE], w)
            + p[P_K_BUMP] * smooth_ramp_nb(dz - p[P_D_STOP], w))


@kernel
def spring_set_vertical_stiffness_nb(dz, p):
    """dF/d(dz) of :func:`spring_set_vertical_force_nb` [N/m] (continuous, for the Jacobian)."""
    w = p[P_W_KINK]
    return (p[P_K_OUTER] * smooth_ramp_slope_nb(dz, w)
            + p[P_K_INNER] * smooth_ramp_slope_nb(dz - p[P_D_ENGAGE], w)
            + p[P_K_BUMP] * smooth_ramp_slope_nb(dz - p[P_D_STOP], w))


@kernel
def lateral_stiffness_nb(dz, p):
    """Lateral stiffness of the spring set [N/m] as a smooth step of the outer deflection.

    ``k_y = k_lat,o + k_lat,i · step(dz − Δ_e)`` — 240 kN/m before, 480 kN/m after the inner
    spring engages [P §2.2 "step function", Table 1]; C1 cubic step of width ``p[P_W_LAT]`` [A].
    The outer spring's shear stiffness is kept when the set lifts off (dz < 0) [A].
    """
    return p[P_K_LAT_OUTER] + p[P_K_LAT_INNER] * smooth_step_nb(dz - p[P_D_ENGAGE], p[P_W_LAT])


@kernel
def lateral_stop_force_nb(dy, p):
    """Lateral bump stop of the axlebox in its guide [N]: ``k_stop·(⟨dy − c⟩ − ⟨−dy − c⟩)``.

    Zero inside the free lateral clearance ``±c = ±p[P_LAT_CLEAR]``, slope ``k_stop =
    p[P_K_LAT_BUMP]`` beyond it, odd in ``dy``; C1 ramp of width ``p[P_W_KINK]`` at the onset
    [A, brief §7.1: the Y25 axlebox guide has a lateral clearance, then a stiff stop].
    """
    c = p[P_LAT_CLEAR]
    w = p[P_W_KINK]
    return p[P_K_LAT_BUMP] * (smooth_ramp_nb(dy - c, w) - smooth_ramp_nb(-dy - c, w))


@kernel
def lateral_force_nb(dy, dz, p):
    """Lateral force ``k_y(dz)·dy`` (spring shear) + the guide's lateral bump stop [N]; C1 in (dy, dz)."""
    return lateral_stiffness_nb(dz, p) * dy + lateral_stop_force_nb(dy, p)


@kernel
def lenoir_link_load_nb(dz, p):
    """Load carried by the Lenoir link: ``share · F_z(dz)`` [N] — [A, brief §7.2]."""
    return p[P_LENOIR_SHARE] * spring_set_vertical_force_nb(dz, p)


@kernel
def longitudinal_stiffness_nb(dz, p):
    """Longitudinal stiffness [N/m]: Lenoir pendulum ``Q_L(dz)/L_link`` + spring shear.

    Spring shear = ``shear_factor · k_y(dz)`` [A]; pendulum stiffness of a link of length L
    carrying Q_L [L: brief §7.2; P Fig 5b not available]. Continuous (C1) in dz.
    """
    return (lenoir_link_load_nb(dz, p) / p[P_LINK_LENGTH]
            + p[P_SHEAR_FACTOR] * lateral_stiffness_nb(dz, p))


@kernel
def longitudinal_force_nb(dx, dz, p):
    """Longitudinal force [N]: ``k_x(dz)·dx`` + symmetric bump stop beyond ±clearance [P; A values].

    Bump stop ``k_stop·(⟨dx − c⟩ − ⟨−dx − c⟩)`` with the C1 ramp of width ``p[P_W_KINK]``.
    """
    c = p[P_LONG_CLEAR]
    w = p[P_W_KINK]
    stop = p[P_K_LONG_BUMP] * (smooth_ramp_nb(dx - c, w) - smooth_ramp_nb(-dx - c, w))
    return longitudinal_stiffness_nb(dz, p) * dx + stop


@kernel
def lenoir_friction_force_nb(dz, vz, vy, p):
    """Lenoir-link dry friction on the axlebox guide, vertical and lateral [N].

    ``F_max = μ_L · tan α · Q_L(dz)`` (brief §7.2: the link presses the shoe with ``Q_L tan α``),
    acting against the relative velocity ``(vz, vy)`` [m/s] of axlebox vs frame via the
    regularised 2-D Coulomb law (width ``p[P_V_WIDTH]``). Load-proportional as in [P §2.2].
    Returns ``(Fz, Fy)`` with the sign of ``(vz, vy)``. C1 in dz, C∞ in velocity.
    """
    f_max = p[P_LENOIR_COEF] * spring_set_vertical_force_nb(dz, p)
    return coulomb_2d_nb(vz, vy, f_max, p[P_V_WIDTH])


@kernel
def primary_spring_set_force_nb(dx, dy, dz, vx, vy, vz, p):
    """Total force of one spring set incl. Lenoir friction: ``(Fx, Fy, Fz)`` [N].

    ``dx, dy`` relative longitudinal / lateral displacement, ``dz`` compression; ``v*`` their
    rates. Fz = spring + friction; Fy = shear spring + lateral guide stop + friction;
    Fx = pendulum/shear + stop.
    """
    fz_f, fy_f = lenoir_friction_force_nb(dz, vz, vy, p)
    fx = longitudinal_force_nb(dx, dz, p)
    fy = lateral_force_nb(dy, dz, p) + fy_f
    fz = spring_set_vertical_force_nb(dz, p) + fz_f
    return fx, fy, fz


# =============================================================================================
# side bearer and centre pivot
# =============================================================================================
@kernel
def side_bearer_normal_force_nb(dz, p):
    """Normal force of a side bearer [N] (≥ 0).

    ``N = k·⟨dz + δ_pre⟩ + k_stop·⟨dz − travel⟩`` — preloaded spring pair (δ_pre = preload/k)
    with bump stop; ``dz`` = compression from the installed state [m]. The friction plate is
    quasi-static (massless), so its contact force with the car body equals the spring force and
    drops to 0 when the body lifts off (dz < −δ_pre). C1.
    """
    w = p[SB_W_KINK]
    return (p[SB_K] * smooth_ramp_nb(dz + p[SB_PRELOAD_DEFL], w)
            + p[SB_K_BUMP] * smooth_ramp_nb(dz - p[SB_STOP], w))


@kernel
def side_bearer_force_nb(dz, vx, vy, p):
    """Side bearer: ``(N, Fx, Fy)`` — normal force and plate friction against ``(vx, vy)``.

    Friction limit ``μ_sb · N(dz)``, regularised 2-D Coulomb (width ``p[SB_V_WIDTH]``).
    """
    n = side_bearer_normal_force_nb(dz, p)
    fx, fy = coulomb_2d_nb(vx, vy, p[SB_MU] * n, p[SB_V_WIDTH])
    return n, fx, fy


@kernel
def centre_pivot_moment_nb(wx, wy, wz, q, p):
    """Friction moment of the spherical centre pivot ``(Mx, My, Mz)`` [N m].

    ``|M| ≤ μ_p · r_eff · Q`` against the relative angular velocity (rad/s) body vs frame;
    ``Q`` = vertical pivot force [N] (clamped at 0: lifted pivot, no moment). C∞ in ω, C0 in Q.
    """
    m_max = p[CP_MU_R] * max(q, 0.0)
    return coulomb_3d_nb(wx, wy, wz, m_max, p[CP_W_WIDTH])


# =============================================================================================
# validated Python wrappers
# =============================================================================================
def _param_array(params, cls, size: int, name: str = "params") -> np.ndarray:
    if isinstance(params, cls):
        return params.to_array()
    if isinstance(params, np.ndarray) and params.dtype == np.float64 and params.shape == (size,):
        if not np.all(np.isfinite(params)):
            raise ParameterError("contains non-finite values", name)
        return params
    raise ParameterError(f"must be a {cls.__name__} or a float64 array of shape ({size},), "
                         f"got {type(params).__name__}", name)


def _arr(name: str, x) -> np.ndarray:
    try:
        a = np.asarray(x, dtype=np.float64)
    except (TypeError, ValueError):
        raise ParameterError(f"must be numeric, got {x!r}", name) from None
    if not np.all(np.isfinite(a)):
        raise ParameterError("must be finite", name)
    return a


def _out(a):
    return float(a) if np.ndim(a) == 0 else a


def _map(fn, p, *args, nout: int = 1):
    """Broadcast the scalar kernel ``fn(*scalars, p)`` over array arguments."""
    bs = np.broadcast_arrays(*args)
    shape = bs[0].shape
    flat = [b.ravel() for b in bs]
    n = flat[0].size
    res = np.empty((nout, n))
    for i in range(n):
        r = fn(*[f[i] for f in flat], p)
        if nout == 1:
            res[0, i] = r
        else:
            res[:, i] = r
    outs = tuple(_out(r.reshape(shape)) for r in res)
    return outs[0] if nout == 1 else outs


def spring_set_vertical_force(dz, params: PrimarySuspension | np.ndarray):
    """Vertical force [N] of a spring set at compression ``dz`` [m]; see the ``_nb`` law."""
    p = _param_array(params, PrimarySuspension, PRIMARY_ARRAY_SIZE)
    return _map(spring_set_vertical_force_nb, p, _arr("dz", dz))


def spring_set_vertical_stiffness(dz, params: PrimarySuspension | np.ndarray):
    """Tangent vertical stiffness [N/m] of a spring set at compression ``dz`` [m]."""
    p = _param_array(params, PrimarySuspension, PRIMARY_ARRAY_SIZE)
    return _map(spring_set_vertical_stiffness_nb, p, _arr("dz", dz))


def lateral_stiffness(dz, params: PrimarySuspension | np.ndarray):
    """Lateral stiffness [N/m] of a spring set at compression ``dz`` [m]."""
    p = _param_array(params, PrimarySuspension, PRIMARY_ARRAY_SIZE)
    return _map(lateral_stiffness_nb, p, _arr("dz", dz))


def lateral_force(dy, dz, params: PrimarySuspension | np.ndarray):
    """Lateral force [N] (spring shear + guide stop) at lateral displacement ``dy`` and compression ``dz`` [m]."""
    p = _param_array(params, PrimarySuspension, PRIMARY_ARRAY_SIZE)
    return _map(lateral_force_nb, p, _arr("dy", dy), _arr("dz", dz))


def lateral_stop_force(dy, params: PrimarySuspension | np.ndarray):
    """Lateral bump-stop force [N] of the axlebox guide at lateral displacement ``dy`` [m]."""
    p = _param_array(params, PrimarySuspension, PRIMARY_ARRAY_SIZE)
    return _map(lateral_stop_force_nb, p, _arr("dy", dy))


def longitudinal_stiffness(dz, params: PrimarySuspension | np.ndarray):
    """Longitudinal stiffness [N/m] (Lenoir pendulum + spring shear) at compression ``dz`` [m]."""
    p = _param_array(params, PrimarySuspension, PRIMARY_ARRAY_SIZE)
    return _map(longitudinal_stiffness_nb, p, _arr("dz", dz))


def longitudinal_force(dx, dz, params: PrimarySuspension | np.ndarray):
    """Longitudinal force [N] incl. bump stop at displacement ``dx`` and compression ``dz`` [m]."""
    p = _param_array(params, PrimarySuspension, PRIMARY_ARRAY_SIZE)
    return _map(longitudinal_force_nb, p, _arr("dx", dx), _arr("dz", dz))


def lenoir_friction_force(dz, vz, vy, params: PrimarySuspension | np.ndarray):
    """Lenoir friction ``(Fz, Fy)`` [N] at compression ``dz`` [m] and velocities ``vz, vy`` [m/s]."""
    p = _param_array(params, PrimarySuspension, PRIMARY_ARRAY_SIZE)
    return _map(lenoir_friction_force_nb, p, _arr("dz", dz), _arr("vz", vz), _arr("vy", vy), nout=2)


def primary_spring_set_force(dx, dy, dz, vx, vy, vz, params: PrimarySuspension | np.ndarray):
    """Total spring-set force ``(Fx, Fy, Fz)`` [N] incl. Lenoir friction."""
    p = _param_array(params, PrimarySuspension, PRIMARY_ARRAY_SIZE)
    return _map(primary_spring_set_force_nb, p, _arr("dx", dx), _arr("dy", dy), _arr("dz", dz),
                _arr("vx", vx), _arr("vy", vy), _arr("vz", vz), nout=3)


def side_bearer_force(dz, vx, vy, params: SideBearer | np.ndarray):
    """Side bearer ``(N, Fx, Fy)`` [N] at compression ``dz`` [m] and plate velocity ``vx, vy`` [m/s]."""
    p = _param_array(params, SideBearer, SIDE_BEARER_ARRAY_SIZE)
    return _map(side_bearer_force_nb, p, _arr("dz", dz), _arr("vx", vx), _arr("vy", vy), nout=3)


def centre_pivot_moment(wx, wy, wz, q, params: CentrePivot | np.ndarray):
    """Centre-pivot friction moment ``(Mx, My, Mz)`` [N m] for relative ω [rad/s] and load ``q`` [N]."""
    p = _param_array(params, CentrePivot, CENTRE_PIVOT_ARRAY_SIZE)
    qa = _arr("q", q)
    if np.any(qa < 0.0):
        raise ParameterError("pivot load must be >= 0 N (compression)", "q")
    return _map(centre_pivot_moment_nb, p, _arr("wx", wx), _arr("wy", wy), _arr("wz", wz), qa, nout=3)


def static_deflection(load: float, params: PrimarySuspension | np.ndarray) -> float:
    """Compression [m] at which one spring set carries the static ``load`` [N] (inverse of F_z).

    Solved with Brent's method on the monotone C1 law; ``load`` must be > 0.
    """
    p = _param_array(params, PrimarySuspension, PRIMARY_ARRAY_SIZE)
    f = float(_arr("load", load))
    if f <= 0.0:
        raise ParameterError(f"must be > 0 N, got {f:g}", "load")
    hi = p[P_D_STOP] + 1.0
    if spring_set_vertical_force_nb(hi, p) < f:
        raise ParameterError(f"load {f:g} N exceeds the spring set's range", "load")
    return brentq(lambda d: spring_set_vertical_force_nb(d, p) - f, 0.0, hi, xtol=1e-12, rtol=1e-12)
