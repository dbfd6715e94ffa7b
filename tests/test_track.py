"""Track layout: curvature/superelevation ramps, heading and centreline, gauge widening, twist."""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import cumulative_trapezoid

from railwear.wagon_model.errors import TrackError
from railwear.wagon_model.track import (
    Track, arc, clothoid, equilibrium_superelevation, gauge_widening, ramp_twist, straight,
)


def _curve(sign=1.0, R=250.0, u=0.08):
    """Straight – clothoid – arc – clothoid – straight (sign +1: left-hand curve)."""
    return Track([straight(40.0), clothoid(60.0, superelevation_end=sign * u),
                  arc(150.0, sign * R, sign * u), clothoid(60.0), straight(40.0)])


def test_clothoid_curvature_and_superelevation_linear():
    tr = _curve(R=250.0, u=0.08)
    s = np.linspace(40.0, 100.0, 301)
    st = tr.at(s)
    fit = np.polyfit(s, st.curvature, 1)
    assert fit[0] == pytest.approx((1 / 250.0) / 60.0, rel=1e-12)
    assert np.max(np.abs(np.polyval(fit, s) - st.curvature)) < 1e-14
    assert tr.curvature(40.0) == pytest.approx(0.0, abs=1e-15)
    assert tr.curvature(100.0) == pytest.approx(1 / 250.0)
    np.testing.assert_allclose(st.superelevation, 0.08 * (s - 40.0) / 60.0, atol=1e-15)
    # exit clothoid ramps back to zero, arc is constant
    assert tr.at(175.0).curvature == pytest.approx(1 / 250.0)
    assert tr.at(320.0).curvature == pytest.approx(0.0, abs=1e-15)
    assert tr.at(320.0).superelevation == pytest.approx(0.0, abs=1e-15)


@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_heading_is_integral_of_curvature_and_xy_of_heading(sign):
    tr = _curve(sign)
    s = np.linspace(0.0, tr.s_end, 35001)
    st = tr.at(s)
    psi = cumulative_trapezoid(st.curvature, s, initial=0.0)
    assert np.max(np.abs(st.heading - psi)) < 1e-8
    x = cumulative_trapezoid(np.cos(st.heading), s, initial=0.0)
    y = cumulative_trapezoid(np.sin(st.heading), s, initial=0.0)
    assert np.max(np.abs(st.x - x)) < 1e-5 and np.max(np.abs(st.y - y)) < 1e-5
    # total heading change = ∫κ ds = κ·(L_arc + L_transitions/2)
    assert st.heading[-1] == pytest.approx(sign * (150.0 + 60.0) / 250.0, rel=1e-12)
    assert np.sign(st.y[-1]) == sign          # left-hand curve turns to +y


@pytest.mark.parametrize("R", [100.0, -100.0, 300.0])
def test_quarter_circle_closed_form(R):
    tr = Track([arc(math.pi / 2 * abs(R), R)])
    end = tr.at(tr.s_end)
    assert end.heading == pytest.approx(math.copysign(math.pi / 2, R), abs=1e-12)
    assert end.x == pytest.approx(abs(R), abs=1e-9)
    assert end.y == pytest.approx(R, abs=1e-9)
    mid = tr.at(tr.s_end / 2)        # on the circle about (0, R)
    assert math.hypot(mid.x, mid.y - R) == pytest.approx(abs(R), abs=1e-9)


def test_symmetric_curve_totalling_90_degrees():
    # κ·(L_arc + L_cl) = π/2 with clothoids 50 m, R = 200 m
    R, Lc = 200.0, 50.0
    La = R * math.pi / 2 - Lc
    tr = Track([straight(30.0), clothoid(Lc, math.inf, R), arc(La, R), clothoid(Lc, R, math.inf), straight(30.0)])
    x, y, psi = tr.end_pose
    assert psi == pytest.approx(math.pi / 2, abs=1e-12)
    # mirror symmetry about the bisector of the tangents y = 0 and x = x_end: equal tangent legs
    assert x == pytest.approx(y, abs=1e-9)
    # classical clothoid set-out: leg = (R + p)·tan(45°) + m + straight, with the shift
    # p = Lc²/(24R) − Lc⁴/(2688R³) and the abscissa m = Lc/2 − Lc³/(240R²)
    p = Lc ** 2 / (24 * R) - Lc ** 4 / (2688 * R ** 3)
    m = Lc / 2 - Lc ** 3 / (240 * R ** 2)
    assert x == pytest.approx((R + p) + m + 30.0, abs=1e-3)
    s = np.linspace(0, tr.s_end, 40001)
    st = tr.at(s)
    xr = cumulative_trapezoid(np.cos(st.heading), s, initial=0.0)[-1]
    yr = cumulative_trapezoid(np.sin(st.heading), s, initial=0.0)[-1]
    assert x == pytest.approx(xr, abs=1e-5) and y == pytest.approx(yr, abs=1e-5)
    assert tr.at(tr.s_end).x == pytest.approx(x, abs=1e-12)


def test_gauge_widening_paper_eq1():
    tr = Track([straight(10.0), arc(50.0, 100.0), clothoid(40.0), arc(50.0, -200.0), clothoid(20.0, -200.0, math.inf, 0.0, 0.0)])
    assert tr.at(5.0).gauge == pytest.approx(1.435, abs=1e-12)
    assert tr.at(30.0).gauge - 1.435 == pytest.approx(0.020, abs=1e-12)      # 20 mm at R = 100 m
    assert tr.at(120.0).gauge - 1.435 == pytest.approx(0.010, abs=1e-12)     # 10 mm at R = 200 m
    assert gauge_widening(1 / 300.0) == pytest.approx(2.0 / 300.0)
    # along the transition the widening follows |κ| (κ changes sign in this S-transition)
    s = np.linspace(60.0, 100.0, 81)
    st = tr.at(s)
    np.testing.assert_allclose(st.gauge, 1.435 + 2.0 * np.abs(st.curvature), atol=1e-15)


def test_superelevation_sign_cant_angle_and_equilibrium():
    tr = _curve(+1.0, R=250.0, u=0.08)
    st = tr.at(175.0)
    assert st.superelevation == pytest.approx(0.08) and st.curvature > 0
    assert st.cant_angle == pytest.approx(math.asin(0.08 / 1.5))
    ueq = equilibrium_superelevation(st.curvature, 50 / 3.6)
    assert ueq == pytest.approx(1.5 * (50 / 3.6) ** 2 / (9.81 * 250.0))
    assert equilibrium_superelevation(-1 / 250.0, 50 / 3.6) == pytest.approx(-ueq)


def test_ramp_twist_permille():
    # EN 14363 test track: +45 → −45 mm over 30 m gives g0 = 3 ‰ (paper §5.1)
    tr = Track([straight(10.0, 0.045), straight(30.0, 0.045, -0.045), straight(10.0, -0.045)])
    assert abs(tr.at(25.0).twist) * 1000 == pytest.approx(3.0, rel=1e-12)
    assert ramp_twist(0.09, 30.0) * 1000 == pytest.approx(3.0)
    assert tr.twist_over_base(25.0, 1.8) * 1000 == pytest.approx(-3.0, rel=1e-9)
    assert tr.at(5.0).twist == 0.0
    tr2 = _curve(u=0.09)      # 90 mm over a 60 m clothoid → 1.5 ‰
    assert tr2.at(70.0).twist * 1000 == pytest.approx(90.0 / 60.0)


def test_variable_rail_inclination():
    tr = Track([straight(200.0)], inclination=([50.0, 150.0], [1 / 40, 1 / 20]))
    st = tr.at(np.array([0.0, 50.0, 100.0, 150.0, 200.0]))
    np.testing.assert_allclose(st.inclination, [0.025, 0.025, 0.0375, 0.05, 0.05])
    assert Track([straight(10.0)]).at(3.0).inclination == 0.025


def test_from_samples_matches_segments():
    ref = _curve()
    s = np.array([0.0, 40.0, 100.0, 250.0, 310.0, 350.0])
    k = ref.curvature(s)
    u = ref.superelevation(s)
    tr = Track.from_samples(s, k, u)
    q = np.linspace(0, 350.0, 701)
    a, b = ref.at(q), tr.at(q)
    for f in ("curvature", "superelevation", "heading", "x", "y", "gauge"):
        np.testing.assert_allclose(getattr(a, f), getattr(b, f), atol=1e-9)


def test_vectorised_shapes():
    tr = _curve()
    st = tr.at(np.full((3, 4), 100.0))
    assert st.x.shape == (3, 4) and st.gauge.shape == (3, 4)
    assert isinstance(tr.at(10.0).heading, float)
    tab = tr.sample(1.0)
    assert tab["s"][0] == 0.0 and tab["s"][-1] == pytest.approx(tr.s_end) and tab["x"].size == tab["s"].size


@pytest.mark.parametrize("build, field", [
    (lambda: Track([straight(10.0), arc(50.0, 300.0, 0.05)]), "segments[1].superelevation_start"),
    (lambda: Track([clothoid(50.0), arc(50.0, 300.0)]), "segments[0].curvature_start"),
    (lambda: Track([arc(50.0, 300.0), clothoid(50.0)]), "segments[1].curvature_end"),
    (lambda: Track([arc(50.0, 20.0)]), "segments[0].curvature_start"),
    (lambda: Track([arc(50.0, 300.0, 0.5)]), "segments[0].superelevation_start"),
    (lambda: Track([straight(10.0)], inclination=-0.025), "inclination"),
    (lambda: Track([]), "segments"),
    (lambda: Track(["straight"]), "segments[0]"),
    (lambda: arc(50.0, 0.0), "arc.radius"),
    (lambda: straight(-1.0), "Segment.length"),
])
def test_layout_errors_name_field(build, field):
    with pytest.raises(TrackError) as ei:
        build()
    assert ei.value.field == field


def test_query_outside_track():
    tr = _curve()
    with pytest.raises(TrackError) as ei:
        tr.at([0.0, tr.s_end + 1.0])
    assert ei.value.field == "s"
    with pytest.raises(TrackError):
        tr.at(float("nan"))


# ---- the compiled centreline against the former per-segment numpy integration (issue 15) ------
def _old_centreline(tr, x0, y0, psi0, ds_max=25.0, dpsi_max=0.1):
    """The centreline integration as it was before issue 15 (Python loop over the segments,
    numpy per segment); returns (psi0 per segment, knot s, t, x, y, end pose)."""
    from railwear.wagon_model.track import _GL_W, _GL_X

    L, k0, k1 = tr._L, tr._k0, tr._k1
    psi_start = np.empty(L.size)

    def heading(i, t):
        return psi_start[i] + k0[i] * t + (k1[i] - k0[i]) * t * t / (2.0 * L[i])

    kn_s, kn_t, kn_x, kn_y = [], [], [], []
    x, y, psi = x0, y0, psi0
    for i in range(L.size):
        psi_start[i] = psi
        dpsi = L[i] * max(abs(k0[i]), abs(k1[i]))
        m = max(1, int(math.ceil(L[i] / ds_max)), int(math.ceil(dpsi / dpsi_max)))
        t = np.linspace(0.0, L[i], m + 1)
        half = 0.5 * (t[1:] - t[:-1])
        tau = (0.5 * (t[:-1] + t[1:]))[:, None] + half[:, None] * _GL_X
        ps = heading(i, tau)
        dx, dy = half * (np.cos(ps) @ _GL_W), half * (np.sin(ps) @ _GL_W)
        xs = x + np.concatenate(([0.0], np.cumsum(dx)))
        ys = y + np.concatenate(([0.0], np.cumsum(dy)))
        kn_s.append(tr._s0[i] + t[:-1]); kn_t.append(t[:-1]); kn_x.append(xs[:-1]); kn_y.append(ys[:-1])
        x, y, psi = xs[-1], ys[-1], float(heading(i, L[i]))
    return psi_start, *(np.concatenate(v) for v in (kn_s, kn_t, kn_x, kn_y)), (x, y, psi)


def _ruebeland():
    import railwear
    from railwear.cases.line import load_line

    return load_line(Path(railwear.__file__).parent / "examples" / "ruebeland.csv")


def test_centreline_identical_to_former_integration_on_the_ruebeland_line():
    """Compiled centreline = the former loop within 1e-9 m on the 15.7 km curvy line, on its
    mirrored 2 m sample (7 900 generic segments, as the reverse run builds it at 0.05 m) and on a stretch
    that starts in a curve at a rotated pose."""
    line = _ruebeland()
    tr = line.track
    sub = line.stretch(6123.4, 9876.5).track
    tab = tr.sample(2.0)
    rev = Track.from_samples(tab["s"][-1] - tab["s"][::-1] + tab["s"][0], -tab["curvature"][::-1],
                             -tab["superelevation"][::-1], x0=12.5, y0=-7.0, heading0=2.0)
    for t in (tr, sub, rev):
        psi0, kn_s, kn_t, kn_x, kn_y, end = _old_centreline(t, t.at(t.s_start).x, t.at(t.s_start).y,
                                                            t._psi0[0])
        assert t._kn_x.size == kn_x.size
        np.testing.assert_allclose(t._psi0, psi0, rtol=0, atol=1e-12)
        np.testing.assert_array_equal(t._kn_s, kn_s)
        np.testing.assert_array_equal(t._kn_t, kn_t)
        np.testing.assert_allclose(t._kn_x, kn_x, rtol=0, atol=1e-9)
        np.testing.assert_allclose(t._kn_y, kn_y, rtol=0, atol=1e-9)
        np.testing.assert_allclose(t.end_pose, end, rtol=0, atol=1e-9)
    assert tr.length > 15_000.0 and rev.segments[0].kind == "generic" and len(rev.segments) == tab["s"].size - 1
    # at its nodes the from_samples track is the mirrored layout it was sampled from
    s_rev = tab["s"][-1] - tab["s"][::-1] + tab["s"][0]
    np.testing.assert_allclose(rev.at(s_rev).curvature, -tab["curvature"][::-1], atol=1e-12)
    np.testing.assert_allclose(rev.at(s_rev).superelevation, -tab["superelevation"][::-1], atol=1e-12)


def test_from_samples_rejects_bad_nodes_with_one_line_errors():
    s = np.array([0.0, 10.0, 20.0])
    with pytest.raises(TrackError, match="finite"):
        Track.from_samples(s, np.array([0.0, np.nan, 0.0]), np.zeros(3))
    with pytest.raises(TrackError, match="min_radius"):
        Track.from_samples(s, np.array([0.0, 1 / 20.0, 0.0]), np.zeros(3))
    with pytest.raises(TrackError, match=r"segments\[1\]\.superelevation_start|exceeds"):
        Track.from_samples(s, np.zeros(3), np.array([0.0, 0.0, 0.5]))
