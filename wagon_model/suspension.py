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
step is a C1 cubic step.

Friction with stick (docs/architecture.md "Friction with stick"): the Lenoir shoe, the side-bearer
plates and the centre pivot are a spring ``k_stick`` in series with a Coulomb slider
(elasto-plastic element, :func:`elastoplastic_2d_nb`). The slider position ``z`` is a state of
the model: within a time step it is frozen at its committed value, so the force is a function of
the displacement only — ``k_stick·(x − z)`` while it sticks (``|k_stick·(x − z)| ≤ F_max``), the
radial return ``F_max·(x − z)/|x − z|`` once it slips — and after each converged step the model
commits the returned slider position (``z ← x − F/k_stick``, the same per-step hook as the spin
reset). Below breakout the element is a spring and dissipates nothing; above, a harmonic
displacement of amplitude A dissipates ``4·F_max·(A − F_max/k_stick)`` per cycle, independent of
the frequency (rate-independent dry friction). A velocity-regularised law would instead be a
viscous damper below its width and never the stick stiffness that holds the bogie.
"""
from __future__ import annotations

import math

import numpy as np
from scipy.optimize import brentq

from numba import njit

from railwear.contact._kernel import kernel

from .errors import ParameterError
from .parameters import (
    CENTRE_PIVOT_ARRAY_SIZE, CP_K_STICK, CP_MU_R, P_C_SHOE, P_D_ENGAGE, P_D_STOP, P_K_BUMP, P_K_INNER,
    P_K_LAT_BUMP, P_K_LAT_INNER, P_K_LAT_OUTER, P_K_LONG_BUMP, P_K_STICK, P_LAT_CLEAR, P_K_OUTER, P_LENOIR_COEF,
    P_LENOIR_SHARE, P_LINK_LENGTH, P_LONG_CLEAR, P_SHEAR_FACTOR, P_W_KINK, P_W_LAT, PRIMARY_ARRAY_SIZE,
    SB_K, SB_K_BUMP, SB_K_STICK, SB_MU, SB_PRELOAD_DEFL, SB_STOP, SB_W_KINK, SIDE_BEARER_ARRAY_SIZE,
    CentrePivot, PrimarySuspension, SideBearer,
)

__all__ = [
    # numba kernels
    "smooth_ramp_nb", "smooth_ramp_slope_nb", "smooth_step_nb", "elastoplastic_2d_nb", "elastoplastic_3d_nb",
    "spring_set_vertical_force_nb", "spring_set_vertical_stiffness_nb", "lateral_stiffness_nb",
    "lateral_force_nb", "lateral_stop_force_nb", "outer_spring_force_nb", "lenoir_link_load_nb",
    "longitudinal_stiffness_nb", "longitudinal_force_nb",
    "lenoir_friction_force_nb", "primary_spring_set_force_nb", "side_bearer_normal_force_nb",
    "side_bearer_force_nb", "centre_pivot_moment_nb",
    # validated wrappers
    "spring_set_vertical_force", "spring_set_vertical_stiffness", "lateral_stiffness",
    "lateral_force", "lateral_stop_force", "outer_spring_force", "lenoir_link_load", "longitudinal_stiffness",
    "longitudinal_force", "lenoir_friction_force", "primary_spring_set_force", "side_bearer_force",
    "centre_pivot_moment", "elastoplastic_response", "static_deflection",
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
def elastoplastic_2d_nb(x1, x2, z1, z2, k_stick, f_max):
    """Spring ``k_stick`` in series with a 2-D Coulomb slider, by return mapping.

    ``x`` [m] is the element's displacement, ``z`` [m] the committed slider position (same
    coordinates). Trial force ``F* = k_stick·(x − z)``; stick if ``|F*| ≤ f_max`` (``F = F*``),
    else slip with the radial return ``F = f_max·F*/|F*|`` — the friction force follows the
    direction of the slip — and the slider moves to ``z' = x − F/k_stick``. ``f_max ≤ 0`` (no
    normal load): no force, the slider follows ``x``. Returns ``(F1, F2, z1', z2')`` [N, m];
    ``F`` has the sign of its cause (``x − z``).
    """
    if f_max <= 0.0:
        return 0.0, 0.0, x1, x2
    f1 = k_stick * (x1 - z1)
    f2 = k_stick * (x2 - z2)
    fn = math.sqrt(f1 * f1 + f2 * f2)
    if fn <= f_max:
        return f1, f2, z1, z2
    c = f_max / fn
    f1 *= c
    f2 *= c
    return f1, f2, x1 - f1 / k_stick, x2 - f2 / k_stick


@kernel
def elastoplastic_3d_nb(x1, x2, x3, z1, z2, z3, k_stick, f_max):
    """3-D version of :func:`elastoplastic_2d_nb`; returns ``(F1, F2, F3, z1', z2', z3')``."""
    if f_max <= 0.0:
        return 0.0, 0.0, 0.0, x1, x2, x3
    f1 = k_stick * (x1 - z1)
    f2 = k_stick * (x2 - z2)
    f3 = k_stick * (x3 - z3)
    fn = math.sqrt(f1 * f1 + f2 * f2 + f3 * f3)
    if fn <= f_max:
        return f1, f2, f3, z1, z2, z3
    c = f_max / fn
    f1 *= c
    f2 *= c
    f3 *= c
    return f1, f2, f3, x1 - f1 / k_stick, x2 - f2 / k_stick, x3 - f3 / k_stick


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
def outer_spring_force_nb(dz, p):
    """Force of the OUTER spring of a set [N]: ``k_co·⟨dz⟩ + k_bump·⟨dz − Δ_stop⟩``.

    The bump stop beyond coil bind is counted on the outer spring's load path (its holder is
    where the Lenoir link bears) [A]. C1 in dz [m].
    """
    w = p[P_W_KINK]
    return p[P_K_OUTER] * smooth_ramp_nb(dz, w) + p[P_K_BUMP] * smooth_ramp_nb(dz - p[P_D_STOP], w)


@kernel
def lenoir_link_load_nb(dz, p):
    """Load carried by the Lenoir link: ``Q_L = share · F_outer(dz)`` [N] (brief §7.2; the
    parameter's docstring gives the load path and its sources)."""
    return p[P_LENOIR_SHARE] * outer_spring_force_nb(dz, p)


@kernel
def longitudinal_stiffness_nb(dz, p):
    """Longitudinal stiffness [N/m]: Lenoir pendulum ``Q_L(dz)/L_link`` + spring shear.

    Spring shear = ``shear_factor · k_y(dz)`` [A]; pendulum stiffness of a link of length L
    carrying the outer spring's load Q_L [L: brief §7.2; P §2.2 "pendulum stiffness of the Lenoir
    link and the horizontal stiffness of the nested spring", its Fig 5b (not available) as a
    function of the vertical deflection]. With k_co + k_ci fixed, a stiffer outer spring loads the
    link more and stiffens the wheelset guidance. Continuous (C1) in dz.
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
def lenoir_friction_force_nb(dz, dy, z_v, z_l, p):
    """Lenoir-shoe dry friction with stick on the axlebox guide, vertical and lateral [N].

    Friction limit ``F_max = μ_L · tan α · Q_L(dz)`` (brief §7.2: the link presses the shoe on the
    wear plate with ``Q_L tan α``; Q_L the outer spring's load); elasto-plastic 2-D element
    (:func:`elastoplastic_2d_nb`, stiffness ``p[P_K_STICK]``) on the displacement ``(dz, dy)`` [m]
    (vertical compression, lateral) with the committed slider ``(z_v, z_l)`` [m]. Returns
    ``(Fz, Fy, z_v', z_l')`` with the sign of the displacement from the slider.
    """
    f_max = p[P_LENOIR_COEF] * outer_spring_force_nb(dz, p)
    return elastoplastic_2d_nb(dz, dy, z_v, z_l, p[P_K_STICK], f_max)


@kernel
def primary_spring_set_force_nb(dx, dy, dz, vy, vz, z_v, z_l, p):
    """Total force of one spring set incl. Lenoir friction: ``(Fx, Fy, Fz, z_v', z_l')`` [N, m].

    ``dx, dy`` relative longitudinal / lateral displacement, ``dz`` compression [m]; ``vy, vz``
    their lateral / compression rates [m/s]; ``z_v, z_l`` the committed Lenoir slider (vertical in
    compression units, lateral). Fz = spring + friction + shoe dashpot; Fy = shear spring +
    lateral guide stop + friction + shoe dashpot (``c_shoe·v``, in parallel with the Lenoir
    element); Fx = pendulum/shear + stop.
    """
    fz_f, fy_f, zv, zl = lenoir_friction_force_nb(dz, dy, z_v, z_l, p)
    c = p[P_C_SHOE]
    fx = longitudinal_force_nb(dx, dz, p)
    fy = lateral_force_nb(dy, dz, p) + fy_f + c * vy
    fz = spring_set_vertical_force_nb(dz, p) + fz_f + c * vz
    return fx, fy, fz, zv, zl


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
def side_bearer_force_nb(dz, dx, dy, z_x, z_y, p):
    """Side bearer: ``(N, Fx, Fy, z_x', z_y')`` — normal force and plate friction with stick.

    Friction limit ``μ_sb · N(dz)``; elasto-plastic 2-D element (stiffness ``p[SB_K_STICK]``) on
    the horizontal displacement ``(dx, dy)`` [m] of the car-body pad over the plate, committed
    slider ``(z_x, z_y)`` [m].
    """
    n = side_bearer_normal_force_nb(dz, p)
    fx, fy, zx, zy = elastoplastic_2d_nb(dx, dy, z_x, z_y, p[SB_K_STICK], p[SB_MU] * n)
    return n, fx, fy, zx, zy


@kernel
def centre_pivot_moment_nb(r1, r2, r3, z1, z2, z3, q, p):
    """Friction moment of the spherical centre pivot with stick: ``(Mx, My, Mz, z1', z2', z3')``.

    ``|M| ≤ μ_p · r_eff · Q``; elasto-plastic 3-D element (rotational stiffness ``p[CP_K_STICK]``
    [N m/rad]) on the relative rotation ``r`` [rad] of the body vs the frame (frame axes) with
    the committed slider ``z``; ``Q`` = vertical pivot force [N] (clamped at 0: lifted pivot,
    no moment).
    """
    return elastoplastic_3d_nb(r1, r2, r3, z1, z2, z3, p[CP_K_STICK], p[CP_MU_R] * max(q, 0.0))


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


def outer_spring_force(dz, params: PrimarySuspension | np.ndarray):
    """Force [N] of the outer spring (incl. the bump stop) at compression ``dz`` [m]."""
    p = _param_array(params, PrimarySuspension, PRIMARY_ARRAY_SIZE)
    return _map(outer_spring_force_nb, p, _arr("dz", dz))


def lenoir_link_load(dz, params: PrimarySuspension | np.ndarray):
    """Lenoir link load Q_L [N] (share of the outer spring's force) at compression ``dz`` [m]."""
    p = _param_array(params, PrimarySuspension, PRIMARY_ARRAY_SIZE)
    return _map(lenoir_link_load_nb, p, _arr("dz", dz))


def lenoir_friction_force(dz, dy, slider_v, slider_l, params: PrimarySuspension | np.ndarray):
    """Lenoir friction ``(Fz, Fy, slider_v', slider_l')`` [N, m] at compression ``dz`` and lateral
    displacement ``dy`` [m] with the committed slider ``(slider_v, slider_l)`` [m]."""
    p = _param_array(params, PrimarySuspension, PRIMARY_ARRAY_SIZE)
    return _map(lenoir_friction_force_nb, p, _arr("dz", dz), _arr("dy", dy), _arr("slider_v", slider_v),
                _arr("slider_l", slider_l), nout=4)


def primary_spring_set_force(dx, dy, dz, vy, vz, slider_v, slider_l, params: PrimarySuspension | np.ndarray):
    """Total spring-set force ``(Fx, Fy, Fz)`` [N] incl. Lenoir friction and shoe dashpot, and the
    returned slider ``(slider_v', slider_l')`` [m]; displacements [m], rates ``vy, vz`` [m/s]."""
    p = _param_array(params, PrimarySuspension, PRIMARY_ARRAY_SIZE)
    return _map(primary_spring_set_force_nb, p, _arr("dx", dx), _arr("dy", dy), _arr("dz", dz),
                _arr("vy", vy), _arr("vz", vz), _arr("slider_v", slider_v), _arr("slider_l", slider_l), nout=5)


def side_bearer_force(dz, dx, dy, slider_x, slider_y, params: SideBearer | np.ndarray):
    """Side bearer ``(N, Fx, Fy, slider_x', slider_y')`` [N, m] at compression ``dz`` [m], pad
    displacement ``dx, dy`` [m] and committed slider ``slider_x, slider_y`` [m]."""
    p = _param_array(params, SideBearer, SIDE_BEARER_ARRAY_SIZE)
    return _map(side_bearer_force_nb, p, _arr("dz", dz), _arr("dx", dx), _arr("dy", dy),
                _arr("slider_x", slider_x), _arr("slider_y", slider_y), nout=5)


def centre_pivot_moment(rx, ry, rz, slider_x, slider_y, slider_z, q, params: CentrePivot | np.ndarray):
    """Centre-pivot friction ``(Mx, My, Mz, slider')`` [N m, rad] for the relative rotation
    ``r`` [rad], committed slider [rad] and pivot load ``q`` [N] (≥ 0)."""
    p = _param_array(params, CentrePivot, CENTRE_PIVOT_ARRAY_SIZE)
    qa = _arr("q", q)
    if np.any(qa < 0.0):
        raise ParameterError("pivot load must be >= 0 N (compression)", "q")
    return _map(centre_pivot_moment_nb, p, _arr("rx", rx), _arr("ry", ry), _arr("rz", rz),
                _arr("slider_x", slider_x), _arr("slider_y", slider_y), _arr("slider_z", slider_z), qa, nout=6)


def elastoplastic_response(x, k_stick: float, f_max: float, slider=None) -> tuple[np.ndarray, np.ndarray]:
    """Force history of a spring ``k_stick`` [N/m] in series with a Coulomb slider of limit
    ``f_max`` [N] driven along the displacement path ``x`` [m], shape (n,) or (n, 2) or (n, 3),
    committing the slider after every point (as the model does after every step).

    Returns ``(force, slider)`` with the shape of ``x``. ``slider`` is the initial slider position
    (default: the first point, i.e. no initial force). Equation: :func:`elastoplastic_2d_nb`.
    """
    xa = _arr("x", x)
    if xa.ndim == 1:
        xa = xa[:, None]
    if xa.ndim != 2 or xa.shape[1] not in (1, 2, 3) or xa.shape[0] < 1:
        raise ParameterError(f"must have shape (n,), (n, 2) or (n, 3), got {np.shape(x)}", "x")
    k = float(_arr("k_stick", k_stick))
    if k <= 0.0:
        raise ParameterError(f"must be > 0 N/m, got {k:g}", "k_stick")
    fm = float(_arr("f_max", f_max))
    if fm < 0.0:
        raise ParameterError(f"must be >= 0 N, got {fm:g}", "f_max")
    n, d = xa.shape
    z = np.zeros(3)
    z[:d] = xa[0] if slider is None else _arr("slider", slider).reshape(-1)[:d]
    X = np.zeros((n, 3))
    X[:, :d] = xa
    F, Z = _elastoplastic_path(X, z, k, fm)
    shape = np.shape(x)
    return F[:, :d].reshape(shape), Z[:, :d].reshape(shape)


@njit(cache=True)
def _elastoplastic_path(X, z, k, f_max):
    F = np.empty_like(X)
    Z = np.empty_like(X)
    z1, z2, z3 = z[0], z[1], z[2]
    for i in range(X.shape[0]):
        f1, f2, f3, z1, z2, z3 = elastoplastic_3d_nb(X[i, 0], X[i, 1], X[i, 2], z1, z2, z3, k, f_max)
        F[i, 0], F[i, 1], F[i, 2] = f1, f2, f3
        Z[i, 0], Z[i, 1], Z[i, 2] = z1, z2, z3
    return F, Z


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
