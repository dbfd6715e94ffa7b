"""S1002 / scaled S1002 / 60E1 geometry against the analytic definition and the reference files."""
import math

import numpy as np
import pytest
from scipy.optimize import brentq

from conftest import require_reference
from railwear.contact.errors import ProfileError
from railwear.contact.profile_io import read_simpack
from railwear.contact.profiles import (MM, parse_inclination, parse_wheel_name, rail_60e1, rail_by_name,
                              s1002, s1002_radius_offset_mm, s1002_scaled, wheel_by_name)


def test_s1002_section_values_domain_brief_13():
    # F(0), F(-55), F(-70), F(60) = 0, 28.000, 9.5193, -2.6357 mm (brief §13)
    F = s1002_radius_offset_mm([0.0, -55.0, -70.0, 60.0])
    np.testing.assert_allclose(F, [0.0, 28.0, 9.5193, -2.6357], atol=1e-4)


def test_s1002_flange_height_and_thickness():
    w = s1002()
    assert w.flange_height() == pytest.approx(0.028, abs=1e-6)
    # flange thickness: flange back (-70 mm) to the flange face 10 mm above the rolling circle
    face = brentq(lambda y: float(w.dr_at(y)) - 0.010, -0.045, -0.030)
    assert face - (-0.070) == pytest.approx(0.0325, abs=1e-5)


def test_s1002_sections_nearly_continuous():
    # the published coefficients are C0-continuous to <= 1.2e-4 mm (brief §1.1)
    from railwear.contact.profiles import S1002_BREAKS_MM
    for b in S1002_BREAKS_MM[1:-1]:
        lo, hi = s1002_radius_offset_mm([b - 1e-9, b + 1e-9])
        assert abs(lo - hi) < 1.3e-4


def test_s1002_matches_manchester_file():
    path = require_reference("profiles", "MBench_S1002_v3.prw")
    ref = read_simpack(path)
    dev = np.abs(s1002_radius_offset_mm(ref.y / MM) - ref.dr / MM)
    assert ref.y.size == 399
    assert dev.max() < 1e-3          # issue: within 1e-3 mm (measured 1.6e-6 mm)


@pytest.mark.parametrize("a", [0.94, 1.0, 1.03, 1.05, 0.90, 1.10])
def test_scaled_flange_height_is_28a(a):
    w = s1002_scaled(a)
    assert w.flange_height() == pytest.approx(0.028 * a, abs=1e-7)
    np.testing.assert_allclose(w.dr, a * s1002().dr, atol=1e-15)


def test_scaled_names():
    assert s1002_scaled(1.03).name == "S1002A103"
    assert s1002_scaled(0.94).name == "S1002A094"
    assert s1002().name == "S1002"
    assert parse_wheel_name("S1002A103") == pytest.approx(1.03)
    assert wheel_by_name("s1002a097").flange_height() == pytest.approx(0.028 * 0.97, abs=1e-7)


@pytest.mark.parametrize("a", [0.89, 1.11, float("nan"), -1.0])
def test_scaled_factor_out_of_range(a):
    with pytest.raises(ProfileError, match="outside"):
        s1002_scaled(a)


@pytest.mark.parametrize("name", ["S1002A120", "S1002X", "P8"])
def test_bad_wheel_names(name):
    with pytest.raises(ProfileError):
        wheel_by_name(name)


def test_resample_default_grid():
    w = s1002().resample()
    assert w.y.size == 1201
    assert w.y[0] == pytest.approx(-0.065) and w.y[-1] == pytest.approx(0.060)
    np.testing.assert_allclose(w.dr, s1002_radius_offset_mm(w.y / MM) * MM, atol=5e-7)
    with pytest.raises(ProfileError):
        s1002().resample(1201, -0.080, 0.060)


def test_60e1_head_width_72mm_upright():
    r = rail_60e1("inf")
    # width at the R13/flank tangency, 14.26 mm below the crown: 72.000 mm (brief §13)
    z = -14.2597 * MM
    ys = r.y[np.abs(r.z - z) < 0.02 * MM]
    assert ys.max() - ys.min() == pytest.approx(0.072, abs=0.005 * MM)


def test_60e1_inclined_matches_manchester_rail():
    path = require_reference("profiles", "MBench_UIC60_v3.prr")
    ref = read_simpack(path)
    r = rail_60e1("1/40", spacing=0.002 * MM)
    head = ref.z > -0.034                     # the head; the file's last points start the fillet
    pts = np.stack([r.y, r.z], 1)
    dist = np.array([np.min(np.hypot(pts[:, 0] - y, pts[:, 1] - z)) for y, z in
                     zip(ref.y[head], ref.z[head])])
    assert dist.max() < 0.01 * MM             # issue: within 0.01 mm (measured 0.0089 mm)


def test_rail_inclination_moves_crown_to_field_side():
    # trap T1: inward inclination moves the highest point R300·sinδ = 7.5 mm to the field side
    inc = rail_60e1("1/40", spacing=0.01 * MM)
    d = inc.inclination_rad
    # rotate back to upright: the head centre is the midpoint of the flanks at equal depth
    y = inc.y * math.cos(d) + inc.z * math.sin(d)
    z = -inc.y * math.sin(d) + inc.z * math.cos(d)
    depth = z.max() - 0.014
    gauge = y[np.argmax(z >= depth)]
    field = y[len(z) - 1 - np.argmax(z[::-1] >= depth)]
    centre = 0.5 * (gauge + field)
    assert 0.0 - centre == pytest.approx(0.3 * math.sin(d), abs=0.02 * MM)
    assert d == pytest.approx(math.atan(1 / 40))


@pytest.mark.parametrize("text,expected", [("1/40", 1 / 40), ("1:20", 1 / 20), ("inf", 0.0),
                                           ("1:inf", 0.0), (40, 1 / 40), (0.025, 0.025), ("1/30", 1 / 30)])
def test_parse_inclination(text, expected):
    assert math.tan(parse_inclination(text)) == pytest.approx(expected)


@pytest.mark.parametrize("text", ["1/x", "steep", -3, "1:-4", 2.0])
def test_bad_inclination(text):
    with pytest.raises(ProfileError):
        parse_inclination(text)


def test_any_inclination_builds_a_valid_rail():
    for inc in ("1/20", "1/30", "1/40", "inf", 0.03):
        r = rail_60e1(inc)
        assert r.z.max() == pytest.approx(0.0, abs=1e-12)
        assert np.all(np.diff(r.y) > 0)


def test_60e2_uses_60e1_geometry_and_says_so():
    r = rail_by_name("60E2")
    assert "60E1 geometry is used" in r.note
    np.testing.assert_allclose(r.z, rail_by_name("60E1").z)


@pytest.mark.parametrize("inclination", ["1/40", "1/30", "1/20"])
def test_inclined_60e1_spline_follows_its_points_at_the_gauge_corner(inclination):
    """At 1:20 the 60E1 gauge flank becomes vertical; near-vertical point pairs at the end of
    the visible envelope made the cubic spline overshoot by ~2 mm at the gauge corner (a fake
    rail bump that derailed the wagon). Between its points the spline stays within 0.01 mm
    (normal distance) of the polyline over the gauge-side 5 mm."""
    r = rail_60e1(inclination)
    y = np.linspace(r.y_range[0], r.y_range[0] + 5 * MM, 2001)
    poly = np.interp(y, r.y, r.z)
    slope = np.gradient(poly, y)
    normal = np.abs(r.z_at(y) - poly) / np.sqrt(1.0 + slope**2)
    assert normal.max() < 0.01 * MM
