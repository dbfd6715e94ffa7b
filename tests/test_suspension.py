"""Y25 force laws: slopes, switch points, friction with stick, continuity, static deflections."""
from __future__ import annotations

import math

import numpy as np
import pytest
from numba import njit

from railwear.wagon_model.errors import ParameterError
from railwear.wagon_model.parameters import CentrePivot, PrimarySuspension, SgnssWagon, SideBearer
from railwear.wagon_model.suspension import (
    centre_pivot_moment, elastoplastic_response, lateral_force, lateral_stiffness, lateral_stop_force,
    lenoir_friction_force, lenoir_link_load, longitudinal_force, longitudinal_stiffness, outer_spring_force,
    primary_spring_set_force, primary_spring_set_force_nb, side_bearer_force, spring_set_vertical_force,
    spring_set_vertical_stiffness, static_deflection,
)

MM = 1e-3
K_OUTERS = [298e3, 498e3, 798e3]


def _slope(p, a, b, n=50):
    d = np.linspace(a, b, n)
    return np.polyfit(d, spring_set_vertical_force(d, p), 1)


def _kink(p, left, right):
    """Intersection of the straight lines fitted on both sides of a kink [m]."""
    (k1, c1), (k2, c2) = _slope(p, *left), _slope(p, *right)
    return (c2 - c1) / (k1 - k2)


@pytest.mark.parametrize("k_outer", K_OUTERS)
def test_vertical_slopes(k_outer):
    p = PrimarySuspension().with_k_outer(k_outer)
    assert _slope(p, 1 * MM, 25 * MM)[0] == pytest.approx(k_outer, rel=1e-9)          # outer only
    assert _slope(p, 27 * MM, 92 * MM)[0] == pytest.approx(1306e3, rel=1e-9)          # outer + inner
    assert _slope(p, 94 * MM, 110 * MM)[0] == pytest.approx(1306e3 + p.k_bump, rel=1e-9)  # stop
    # the analytic tangent stiffness used for the Jacobian matches
    assert spring_set_vertical_stiffness(10 * MM, p) == pytest.approx(k_outer)
    assert spring_set_vertical_stiffness(50 * MM, p) == pytest.approx(1306e3)


@pytest.mark.parametrize("k_outer", K_OUTERS)
def test_engagement_at_26mm_and_bump_stop_onset(k_outer):
    p = PrimarySuspension().with_k_outer(k_outer)
    assert _kink(p, (5 * MM, 25 * MM), (27 * MM, 90 * MM)) == pytest.approx(26 * MM, abs=1e-6)
    assert _kink(p, (30 * MM, 92 * MM), (93.5 * MM, 110 * MM)) == pytest.approx(92.6 * MM, abs=1e-6)
    # inner spring carries nothing before engagement (outside the regularisation band)
    d = np.linspace(0.3 * MM, 26 * MM - p.kink_width / 2, 200)
    np.testing.assert_allclose(spring_set_vertical_force(d, p), k_outer * d, rtol=1e-12)


def test_lift_off_nonnegative():
    p = PrimarySuspension()
    assert spring_set_vertical_force(-1 * MM, p) == 0.0
    d = np.linspace(-5 * MM, 5 * MM, 2001)
    assert np.all(spring_set_vertical_force(d, p) >= 0.0)


def test_vertical_continuity_dense():
    p = PrimarySuspension(k_outer=298e3)
    h = 1e-6
    d = np.arange(-3 * MM, 125 * MM, h)
    f = spring_set_vertical_force(d, p)
    k = spring_set_vertical_stiffness(d, p)
    k_max = p.k_outer + p.k_inner_resolved + p.k_bump
    assert np.max(np.abs(np.diff(f))) <= k_max * h * (1 + 1e-6)           # no force jumps
    # stiffness continuous: it changes at most by sum(k)/w per metre (C1 ramps)
    assert np.max(np.abs(np.diff(k))) <= k_max / p.kink_width * h * (1 + 1e-6)
    # and the tangent stiffness is the derivative of the force
    np.testing.assert_allclose(np.diff(f) / h, 0.5 * (k[1:] + k[:-1]), rtol=0, atol=1e-3 * k_max)


def test_lateral_stiffness_step():
    p = PrimarySuspension()
    assert lateral_stiffness(10 * MM, p) == pytest.approx(240e3)
    assert lateral_stiffness(40 * MM, p) == pytest.approx(480e3)
    assert lateral_stiffness(26 * MM, p) == pytest.approx(360e3)            # step centred at 26 mm
    h = 1e-6
    d = np.arange(20 * MM, 32 * MM, h)
    k = lateral_stiffness(d, p)
    assert np.all(np.diff(k) >= 0.0)
    assert np.max(np.abs(np.diff(k))) <= 1.5 * p.k_lat_inner / p.lateral_step_width * h * (1 + 1e-6)
    f = lateral_force(5 * MM, d, p)
    assert np.max(np.abs(np.diff(f))) <= 5 * MM * 1.5 * p.k_lat_inner / p.lateral_step_width * h * 1.01
    assert lateral_force(-2 * MM, 40 * MM, p) == pytest.approx(-480e3 * 2 * MM)


def test_lateral_stop_onset_slope_sign_continuity():
    """Axlebox guide lateral stop: zero inside ±clearance, slope k_lat_bump beyond it (exact
    outside the C1 band ±kink_width/2 around the onset), odd in dy, C1 across the onset."""
    assert PrimarySuspension().k_lat_bump == 0.0                       # off by default
    p = PrimarySuspension(k_lat_bump=5e6)
    c, k, w = p.lateral_clearance, p.k_lat_bump, p.kink_width
    assert c == pytest.approx(8 * MM) and k == pytest.approx(5e6)
    inside = np.linspace(-(c - w / 2), c - w / 2, 201)
    assert np.all(lateral_stop_force(inside, p) == 0.0)
    # beyond the band: F = k (dy - c), slope k, onset (line intercept) at the clearance
    d = np.linspace(c + w, c + 5 * MM, 50)
    kk, c0 = np.polyfit(d, lateral_stop_force(d, p), 1)
    assert kk == pytest.approx(k, rel=1e-9)
    assert -c0 / kk == pytest.approx(c, abs=1e-9)
    # odd (resists the displacement on both sides) and the total lateral force adds it to the shear
    for dy in (3 * MM, 9 * MM, 12 * MM):
        assert lateral_stop_force(-dy, p) == pytest.approx(-lateral_stop_force(dy, p))
        assert lateral_force(dy, 10 * MM, p) == pytest.approx(240e3 * dy + lateral_stop_force(dy, p))
    assert lateral_stop_force(10 * MM, p) > 0.0 > lateral_stop_force(-10 * MM, p)
    # continuity: force C0 with bounded increments, slope continuous (max jump k·h/w) across the band
    h = 1e-7
    dd = np.arange(c - 2 * w, c + 2 * w, h)
    f = lateral_stop_force(dd, p)
    assert np.max(np.abs(np.diff(f))) <= k * h * (1 + 1e-6)
    slope = np.diff(f) / h
    assert np.max(np.abs(np.diff(slope))) <= k * h / w * 1.01 + 1e-3
    assert lateral_stop_force(c, p) == pytest.approx(k * w / 8)          # ramp value at the kink
    # no stop when switched off
    off = PrimarySuspension(k_lat_bump=0.0)
    assert lateral_stop_force(20 * MM, off) == 0.0
    assert lateral_force(20 * MM, 10 * MM, off) == pytest.approx(240e3 * 20 * MM)


def test_longitudinal_stiffness_pendulum_plus_shear():
    p = PrimarySuspension()
    for dz in (10 * MM, 50 * MM):
        q_link = p.lenoir_outer_share * outer_spring_force(dz, p)
        assert lenoir_link_load(dz, p) == pytest.approx(q_link, rel=1e-12)
        expected = q_link / p.lenoir_link_length + lateral_stiffness(dz, p)
        assert longitudinal_stiffness(dz, p) == pytest.approx(expected, rel=1e-12)
    d = np.linspace(0.0, 90 * MM, 500)
    assert np.all(np.diff(longitudinal_stiffness(d, p)) > 0.0)             # stiffer with load
    # bump stop beyond the clearance, odd symmetry
    dz = 30 * MM
    kx = longitudinal_stiffness(dz, p)
    c = p.longitudinal_clearance
    x = np.linspace(c + 0.3 * MM, c + 3 * MM, 20)
    assert np.polyfit(x, longitudinal_force(x, dz, p), 1)[0] == pytest.approx(kx + p.k_long_bump, rel=1e-9)
    x = np.linspace(0.0, c - 0.3 * MM, 20)
    assert np.polyfit(x, longitudinal_force(x, dz, p), 1)[0] == pytest.approx(kx, rel=1e-9)
    x = np.linspace(-12 * MM, 12 * MM, 241)
    np.testing.assert_allclose(longitudinal_force(-x, dz, p), -longitudinal_force(x, dz, p), atol=1e-9)
    h = 1e-6
    x = np.arange(-10 * MM, 10 * MM, h)
    assert np.max(np.abs(np.diff(longitudinal_force(x, dz, p)))) <= (kx + p.k_long_bump) * h * (1 + 1e-6)


def test_k_outer_loads_the_lenoir_link_with_k_total_fixed():
    """The study input k_outer (k_co + k_ci = 1306 kN/m fixed) changes the link load, hence the
    friction limit and the pendulum stiffness, in the laden static state (brief §7.2: ≈ 16 kN at
    298 and ≈ 36 kN at 798 kN/m, 2.2×); a fixed share of the spring-set force would not."""
    loads, kx, fmax = [], [], []
    for k in (298e3, 798e3):
        w = SgnssWagon(load_state="laden").with_k_outer(k)
        p = w.primary
        d = static_deflection(w.spring_set_static_load, p)
        assert spring_set_vertical_force(d, p) == pytest.approx(w.spring_set_static_load, rel=1e-9)
        loads.append(lenoir_link_load(d, p))
        kx.append(longitudinal_stiffness(d, p))
        # breakout of the Lenoir shoe = μ_L tan α Q_L
        fz = lenoir_friction_force(d, 1.0, d, 0.0, p)[1]          # far lateral travel: slipping
        fmax.append(abs(fz))
    assert loads[0] / 1e3 == pytest.approx(16.2, abs=0.5)
    assert loads[1] / 1e3 == pytest.approx(35.9, abs=0.5)
    assert loads[1] / loads[0] == pytest.approx(2.2, abs=0.1)
    p = PrimarySuspension()
    assert fmax[1] / fmax[0] == pytest.approx(loads[1] / loads[0], rel=1e-9)
    assert fmax[0] == pytest.approx(p.lenoir_mu * math.tan(p.lenoir_angle) * loads[0], rel=1e-9)
    # pendulum term Q_L/L: the longitudinal (yaw) stiffness rises with k_outer
    pend = [q / p.lenoir_link_length for q in loads]
    assert kx[1] - kx[0] == pytest.approx(pend[1] - pend[0], rel=1e-6)
    assert kx[1] > 1.2 * kx[0]


def test_lenoir_stick_breakout_at_mu_n():
    """Below breakout the shoe is the stick spring ``k_stick·x`` (no dissipation); it breaks out
    at μ_L tan α Q_L and then slides at that force; the limit follows the link load."""
    p = PrimarySuspension()
    k = p.lenoir_stick_stiffness
    for dz in (17.7 * MM, 50.7 * MM):
        f_max = p.lenoir_mu * math.tan(p.lenoir_angle) * outer_spring_force(dz, p)
        y = np.linspace(0.0, 4 * f_max / k, 401)                          # lateral travel from the slider
        fz, fy, zv, zl = lenoir_friction_force(dz, y, dz, 0.0, p)
        stick = k * y <= f_max
        np.testing.assert_allclose(fy[stick], k * y[stick], rtol=1e-12)   # the stick spring
        np.testing.assert_array_equal(zl[stick], 0.0)                     # slider does not move
        np.testing.assert_allclose(fy[~stick], f_max, rtol=1e-12)          # breakout at μN
        np.testing.assert_allclose(zl[~stick], y[~stick] - f_max / k, rtol=1e-12)
        np.testing.assert_array_equal(fz, 0.0)
    # no load, no friction: the slider follows
    assert lenoir_friction_force(-5 * MM, 1 * MM, 0.0, 0.0, p) == (0.0, 0.0, -5 * MM, 1 * MM)


def _cycle_energy(k, f_max, amp, freq, dim=1, n_cycles=3, step=1e-3):
    """Energy dissipated in the last of ``n_cycles`` harmonic cycles (∮F·dx, trapezoid) [J]."""
    t = np.arange(0.0, n_cycles / freq + 0.5 * step, step)
    x = amp * np.sin(2 * np.pi * freq * t)
    X = x if dim == 1 else np.stack([x * 0.6, -x * 0.8] + ([np.zeros_like(x)] if dim == 3 else []), axis=1)
    F, _ = elastoplastic_response(X, k, f_max, slider=np.zeros(dim))
    F = F.reshape(len(t), -1)
    X = X.reshape(len(t), -1)
    last = t >= (n_cycles - 1) / freq - 1e-12
    Fl, Xl = F[last], X[last]
    return float(np.sum(0.5 * (Fl[1:] + Fl[:-1]) * np.diff(Xl, axis=0)))


@pytest.mark.parametrize("amp_mm", [0.5, 2.0, 10.0])
@pytest.mark.parametrize("freq", [0.5, 5.0])
def test_friction_energy_per_cycle(amp_mm, freq):
    """Energy per cycle of the elasto-plastic element, ``4·F_max·(A − F_max/k_stick)`` within 2 %
    (rate independent), for the Lenoir shoe (laden), a side-bearer plate and the pivot."""
    amp = amp_mm * MM
    p, sb, cp = PrimarySuspension(), SideBearer(), CentrePivot()
    f_lenoir = p.lenoir_mu * math.tan(p.lenoir_angle) * outer_spring_force(50.7 * MM, p)
    cases = [(p.lenoir_stick_stiffness, f_lenoir, amp, 2),
             (sb.stick_stiffness, sb.mu * sb.preload, amp, 2),
             (cp.stick_stiffness, cp.mu * cp.effective_radius * 40e3, amp, 3)]   # amp read as rad
    for k, f_max, a, dim in cases:
        f_max = min(f_max, 0.5 * k * a)                   # stay above breakout at small amplitudes
        expected = 4 * f_max * (a - f_max / k)
        assert _cycle_energy(k, f_max, a, freq, dim) == pytest.approx(expected, rel=0.02)


def test_friction_below_breakout_is_an_undissipating_spring():
    k, f_max, amp = 5e6, 3e3, 0.4e-3                        # k·A = 2 kN < 3 kN
    t = np.linspace(0.0, 2.0, 4001)
    x = amp * np.sin(2 * np.pi * 2.0 * t)
    F, z = elastoplastic_response(x, k, f_max, slider=0.0)
    np.testing.assert_allclose(F, k * x, rtol=1e-12, atol=1e-9)
    assert np.all(z == 0.0)
    assert abs(np.sum(0.5 * (F[1:] + F[:-1]) * np.diff(x))) < 1e-9


def test_friction_2d_direction_follows_the_slip():
    """In 2-D slip the friction force is anti-parallel to the sliding direction (radial return),
    the slider moves along the force (associated flow), and |F| = F_max."""
    k, f_max = 5e6, 3e3
    s = np.linspace(0.0, 10 * MM, 1001)
    d1 = np.array([0.6, -0.8])
    leg1 = s[:, None] * d1
    d2 = np.array([-0.28, 0.96])
    leg2 = leg1[-1] + s[1:, None] * d2                      # a turn, then a long second leg
    F, z = elastoplastic_response(np.vstack([leg1, leg2]), k, f_max)
    np.testing.assert_allclose(np.linalg.norm(F[900:1000], axis=1), f_max, rtol=1e-12)
    np.testing.assert_allclose(F[999] / f_max, d1, atol=1e-9)
    np.testing.assert_allclose(F[-1] / f_max, d2, atol=1e-3)       # turned with the slip
    dz = np.diff(z[-50:], axis=0)
    cosang = np.sum(dz * F[-49:], axis=1) / (np.linalg.norm(dz, axis=1) * np.linalg.norm(F[-49:], axis=1))
    assert np.all(cosang > 1 - 1e-6)
    with pytest.raises(ParameterError) as ei:
        elastoplastic_response(leg1, -1.0, f_max)
    assert ei.value.field == "k_stick"
    with pytest.raises(ParameterError) as ei:
        elastoplastic_response(np.zeros((3, 4)), k, f_max)
    assert ei.value.field == "x"


def test_combined_spring_set_force_and_numba_callable():
    p = PrimarySuspension()
    fx, fy, fz, zv, zl = primary_spring_set_force(1 * MM, 2 * MM, 40 * MM, 0.0, 0.0, 40 * MM, 2 * MM, p)
    assert fz == pytest.approx(spring_set_vertical_force(40 * MM, p))
    assert fy == pytest.approx(lateral_force(2 * MM, 40 * MM, p))
    assert fx == pytest.approx(longitudinal_force(1 * MM, 40 * MM, p))
    assert (zv, zl) == (40 * MM, 2 * MM)
    # the shoe dashpot c·v adds in parallel, vertically and laterally, and only there
    fx2, fy2, fz2, _, _ = primary_spring_set_force(1 * MM, 2 * MM, 40 * MM, 0.02, -0.05, 40 * MM, 2 * MM, p)
    assert fy2 - fy == pytest.approx(p.shoe_damping * 0.02, rel=1e-9)
    assert fz2 - fz == pytest.approx(p.shoe_damping * -0.05, rel=1e-9)
    assert fx2 == fx

    @njit
    def user_kernel(q, p):          # what the Exudyn user function will do
        out = np.zeros(3)
        for i in range(q.shape[0]):
            fx, fy, fz, _, _ = primary_spring_set_force_nb(q[i, 0], q[i, 1], q[i, 2], q[i, 3], q[i, 4],
                                                           q[i, 5], q[i, 6], p)
            out[0] += fx
            out[1] += fy
            out[2] += fz
        return out

    q = np.array([[1 * MM, 2 * MM, 40 * MM, 0.01, -0.02, 40.1 * MM, 1.9 * MM]] * 16)
    out = user_kernel(q, p.to_array())
    ref = primary_spring_set_force(*q[0], p)[:3]
    np.testing.assert_allclose(out, 16 * np.array(ref), rtol=1e-12)


@pytest.mark.parametrize("load_state, expected_mm", [("tare", 17.7), ("laden", 50.7)])
def test_static_deflection_table2_masses(load_state, expected_mm):
    w = SgnssWagon(load_state=load_state)
    d = static_deflection(w.spring_set_static_load, w.primary)
    assert d / MM == pytest.approx(expected_mm, abs=0.2)
    if load_state == "tare":
        assert d < w.primary.engagement_deflection        # outer spring alone (paper)


def test_soft_outer_spring_engages_inner_even_in_tare():
    w = SgnssWagon(load_state="tare").with_k_outer(298e3)
    load = w.spring_set_static_load
    assert load / 298e3 > 26 * MM                           # outer alone would need 29.6 mm
    d = static_deflection(load, w.primary)
    assert d / MM == pytest.approx(26.8, abs=0.2)
    assert d > w.primary.engagement_deflection
    assert spring_set_vertical_force(d, w.primary) - 298e3 * d > 0.0   # inner spring carries load
    assert lateral_stiffness(d, w.primary) > 240e3


def test_side_bearer():
    sb = SideBearer()
    n, fx, fy, _, _ = side_bearer_force(0.0, 0.0, 0.0, 0.0, 0.0, sb)
    assert n == pytest.approx(sb.preload) and fx == 0.0 and fy == 0.0
    d = np.linspace(1 * MM, 9 * MM, 20)
    assert np.polyfit(d, side_bearer_force(d, 0.0, 0.0, 0.0, 0.0, sb)[0], 1)[0] == pytest.approx(sb.stiffness)
    d = np.linspace(11 * MM, 15 * MM, 20)
    assert np.polyfit(d, side_bearer_force(d, 0.0, 0.0, 0.0, 0.0, sb)[0], 1)[0] == pytest.approx(sb.stiffness + sb.k_bump)
    lift = -sb.preload / sb.stiffness - sb.kink_width
    assert side_bearer_force(lift, 1.0, 1.0, 0.0, 0.0, sb)[:3] == (0.0, 0.0, 0.0)   # lifted: no friction
    # stick spring below μN, breakout at μN in the direction of the slip
    n, fx, fy, zx, zy = side_bearer_force(2 * MM, 1 * MM, 0.0, 0.0, 0.0, sb)
    assert sb.stick_stiffness * 1 * MM < sb.mu * n
    assert fx == pytest.approx(sb.stick_stiffness * 1 * MM) and fy == 0.0 and (zx, zy) == (0.0, 0.0)
    n, fx, fy, zx, zy = side_bearer_force(2 * MM, -0.6, 0.8, 0.0, 0.0, sb)
    assert math.hypot(fx, fy) == pytest.approx(sb.mu * n, rel=1e-12) and fx < 0 < fy
    assert fx / fy == pytest.approx(-0.6 / 0.8)
    assert math.hypot(-0.6 - zx, 0.8 - zy) == pytest.approx(sb.mu * n / sb.stick_stiffness)
    h = 1e-6
    d = np.arange(-20 * MM, 15 * MM, h)
    nn = side_bearer_force(d, 0.0, 0.0, 0.0, 0.0, sb)[0]
    assert np.all(nn >= 0.0)
    assert np.max(np.abs(np.diff(nn))) <= (sb.stiffness + sb.k_bump) * h * (1 + 1e-6)


def test_centre_pivot_moment():
    cp = CentrePivot()
    q = 100e3
    m_max = cp.mu * cp.effective_radius * q
    r_break = m_max / cp.stick_stiffness
    m = centre_pivot_moment(0.0, 0.0, 0.5 * r_break, 0.0, 0.0, 0.0, q, cp)
    assert m[2] == pytest.approx(0.5 * m_max, rel=1e-12) and m[0] == m[1] == 0.0 and m[5] == 0.0   # stick
    m = centre_pivot_moment(0.0, 0.0, 0.1, 0.0, 0.0, 0.0, q, cp)
    assert m[2] == pytest.approx(m_max, rel=1e-12) and m[5] == pytest.approx(0.1 - r_break)          # slip
    m = centre_pivot_moment(0.0, 0.0, -0.1, 0.0, 0.0, 0.0, q, cp)
    assert m[2] < 0.0
    m = centre_pivot_moment(0.2, -0.2, 0.1, 0.0, 0.0, 0.0, q, cp)
    assert np.linalg.norm(m[:3]) == pytest.approx(m_max, rel=1e-12)
    assert centre_pivot_moment(0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, cp)[:3] == (0.0, 0.0, 0.0)
    assert centre_pivot_moment(0, 0, 1.0, 0, 0, 0, 2 * q, cp)[2] == pytest.approx(2 * m_max)
    with pytest.raises(ParameterError) as ei:
        centre_pivot_moment(0.0, 0.0, 1.0, 0.0, 0.0, 0.0, -1.0, cp)
    assert ei.value.field == "q"


def test_wrapper_validation():
    p = PrimarySuspension()
    with pytest.raises(ParameterError) as ei:
        spring_set_vertical_force(float("nan"), p)
    assert ei.value.field == "dz"
    with pytest.raises(ParameterError) as ei:
        spring_set_vertical_force(0.01, SideBearer())
    assert ei.value.field == "params"
    with pytest.raises(ParameterError) as ei:
        spring_set_vertical_force(0.01, np.zeros(3))
    assert ei.value.field == "params"
    with pytest.raises(ParameterError) as ei:
        static_deflection(-10.0, p)
    assert ei.value.field == "load"
    # arrays accepted directly, shapes preserved
    out = spring_set_vertical_force(np.full((2, 3), 0.01), p.to_array())
    assert out.shape == (2, 3)
