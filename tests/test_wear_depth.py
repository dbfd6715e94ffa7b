"""Patch -> wear depth: Eq. 2-6 and the mapping onto the profile (domain brief §5.2, trap T9)."""
import math

import numpy as np
import pytest

from railwear.contact.profiles import s1002
from railwear.contact.tangential import solve_patch
from railwear.wear.depth import (ProfileGrid, WearModel, cell_mass_rate, cell_wear_depth,
                        circumferential_depth, map_strips_to_profile, patch_profile_depth,
                        strip_wear_depth, wear_area)
from railwear.wear.errors import WearError
from railwear.wear.laws import UsfdParams

MU = 0.3
G, NU = 82e9, 0.28


def hertz_cells(a, b, N, nx, ny):
    """Grid of contact.tangential (strips of equal width, nx cells per strip) with the elliptic
    Hertz pressure at the cell centres."""
    dy = 2 * b / ny
    y = -b + (np.arange(ny) + 0.5) * dy
    aj = a * np.sqrt(1 - (y / b) ** 2)
    dx = 2 * aj / nx
    x = aj[:, None] - (np.arange(nx)[None, :] + 0.5) * dx[:, None]
    p0 = 1.5 * N / (math.pi * a * b)
    p = p0 * np.sqrt(np.clip(1 - x ** 2 / a ** 2 - (y[:, None] / b) ** 2, 0, None))
    return y, dy, dx, p, p0


def usfd_full_slip_mass_rate(a, b, p0, mu, s, prm=UsfdParams()):
    """Hand integration of K_w(μ p s) over the Hertz ellipse [kg per metre rolled]:
    ∫∫ K dA = 2πab ∫_0^1 K(c u) u du with c = μ p0 s, u = √(1 - r²), piecewise-linear K."""
    c = mu * p0 * s * 1e-6
    u1 = min(1.0, prm.t_mild_max / c)
    u2 = min(1.0, prm.t_severe_max / c)
    integral = prm.mild_slope * c * u1 ** 3 / 3 + prm.severe * (u2 ** 2 - u1 ** 2) / 2
    u0 = max(u2, prm.cat_offset / (prm.cat_slope * c))       # catastrophic line clipped at 0
    if u0 < 1.0:
        integral += prm.cat_slope * c * (1 - u0 ** 3) / 3 - prm.cat_offset * (1 - u0 ** 2) / 2
    area_mm2 = 2 * math.pi * a * b * 1e6
    return area_mm2 * integral * 1e-9          # µg/m -> kg/m


def test_depth_test_vector():
    # brief §13: K_w = 55 (severe regime), Δx = 0.1 mm -> 7.0e-7 mm per cell passage
    px = np.array([[300e6]])                   # I = 300 N/mm² · 0.1 = 30 N/mm² -> severe
    d = cell_wear_depth(px, 0 * px, np.array([[0.1]]), 0 * px, 0 * px, np.array([1e-4]))
    assert d[0, 0] * 1e3 == pytest.approx(7.0e-7, rel=1e-3)
    assert d[0, 0] * 1e3 == pytest.approx(55 * 1e-4 / 7850, rel=1e-12)


@pytest.mark.parametrize("s", [0.01, 0.1, 0.3])      # mild / severe / all three regimes
def test_full_slip_patch_matches_hand_integration(s):
    a, b, N = 6e-3, 4e-3, 50e3
    y, dy, dx, p, p0 = hertz_cells(a, b, N, 50, 50)
    q = MU * p                                 # full slip: |q| = μ p everywhere
    cd = cell_wear_depth(q, 0 * q, np.full_like(q, s), 0 * q, p, dx)
    mass = cell_mass_rate(cd, dx, dy)
    assert mass == pytest.approx(usfd_full_slip_mass_rate(a, b, p0, MU, s), rel=0.01)


def test_full_slip_fastrip_patch_matches_hand_integration():
    # large creepage: FaStrip slides everywhere, |q| = μ p and the micro-slip -> the creepage
    a, b, N, xi = 6e-3, 4e-3, 50e3, 0.3
    r = solve_patch(a, b, N, xi, 0.0, 0.0, MU, G, NU)
    assert r.in_slip.all()
    cd = cell_wear_depth(r.px, r.py, r.slip_x, r.slip_y, r.pressure, r.dx)
    mass = cell_mass_rate(cd, r.dx, r.dy)
    p0 = 1.5 * N / (math.pi * a * b)
    assert mass == pytest.approx(usfd_full_slip_mass_rate(a, b, p0, MU, xi), rel=0.01)


def test_zero_creepage_gives_zero_wear():
    r = solve_patch(6e-3, 4e-3, 50e3, 0.0, 0.0, 0.0, MU, G, NU)
    cd = cell_wear_depth(r.px, r.py, r.slip_x, r.slip_y, r.pressure, r.dx)
    assert np.all(cd == 0.0)


def test_stick_only_patch_gives_zero_wear():
    # traction everywhere below the bound, micro-slip zero: no wear (trap T9: not rigid creepage)
    y, dy, dx, p, p0 = hertz_cells(6e-3, 4e-3, 50e3, 50, 50)
    q = 0.5 * MU * p
    zero = np.zeros_like(q)
    for model in (WearModel(), WearModel(law="archard")):
        cd = cell_wear_depth(q, q, zero, zero, p, dx, 10.0, model)
        assert np.all(cd == 0.0)
    # FaStrip: the cells it reports in stick contribute nothing
    r = solve_patch(6e-3, 4e-3, 50e3, 2e-4, 1e-4, 0.0, MU, G, NU)
    cd = cell_wear_depth(r.px, r.py, r.slip_x, r.slip_y, r.pressure, r.dx)
    assert np.all(cd[~r.in_slip] == 0.0) and np.any(cd[r.in_slip] > 0)


def test_wear_index_integral_equals_fastrip_dissipation():
    # Σ |q||s| dA over the cells (Eq. 2) is FaStrip's frictional power / V
    r = solve_patch(6e-3, 4e-3, 50e3, 1e-3, -5e-4, 0.8, MU, G, NU)
    I = np.hypot(r.px, r.py) * np.hypot(r.slip_x, r.slip_y)
    diss = np.sum(I * r.dx[:, None] * r.dy)
    assert diss == pytest.approx(r.dissipation, rel=1e-9)


def test_circumferential_average_eq6():
    d = np.array([1e-9, 2e-9])
    w = circumferential_depth(d, 10.0, 1e-3)
    np.testing.assert_allclose(w, d * 10.0 * 1e-3 / (2 * math.pi * 0.46))
    with pytest.raises(WearError, match="dt"):
        circumferential_depth(d, 10.0, -1.0)


@pytest.fixture(scope="module")
def grid():
    return ProfileGrid.for_profile(s1002())


def test_profile_grid(grid):
    assert grid.n == 1201
    assert grid.y[0] == pytest.approx(-0.065) and grid.y[-1] == pytest.approx(0.060)
    # arc length on the straight field-side section (slope 1/15) and on the whole grid
    k = np.nonzero(grid.y > 0.035)[0][1:-1]
    np.testing.assert_allclose(grid.dsigma[k], (grid.y[1] - grid.y[0]) * math.sqrt(1 + 1 / 225),
                               rtol=1e-9)
    assert grid.sigma_edges[-1] > 0.125


def test_mapping_conserves_area_and_is_normal_to_surface(grid):
    # narrow patch on the 70° flange flank: the removed area equals Σ δ_j dy (normal depth x arc
    # length) while its lateral extent shrinks by cos δ (a radial reading would be off by 2.9)
    ny = 40
    b = 0.4e-3
    dy = 2 * b / ny
    sy = -b + (np.arange(ny) + 0.5) * dy
    sd = np.full(ny, 1e-9)
    yc = -39.1e-3
    delta = math.atan(-float(s1002().slope_at(yc)))
    assert math.degrees(delta) == pytest.approx(70.0, abs=0.1)
    for mapping in ("arc", "tangent"):
        depth, lost = map_strips_to_profile(sy, dy, sd, yc, delta, 1, grid, mapping)
        assert lost == 0.0
        assert wear_area(depth, grid) == pytest.approx(sd.sum() * dy, rel=2e-3)
        lateral = np.sum(depth * np.diff(grid.y_edges))
        assert lateral == pytest.approx(math.cos(delta) * sd.sum() * dy, rel=2e-3)


def test_arc_and_tangent_mapping_agree_on_straight_section(grid):
    r = solve_patch(6e-3, 4e-3, 40e3, 1e-3, 5e-4, 1.0, MU, G, NU)
    yc = 45e-3                                  # section A: straight, 1:15
    delta = math.atan(1 / 15)
    out = [patch_profile_depth(r, grid, yc, delta, 1, 10.0, 1e-3, mapping=m)[0] for m in ("arc", "tangent")]
    np.testing.assert_allclose(out[0], out[1], rtol=1e-6, atol=1e-9 * out[0].max())


def test_mirrored_wheel_gives_mirrored_depth(grid):
    # the same physical patch on a right wheel: lateral creepage and spin change sign in the
    # track frame, the patch axis points to the flange -> identical depth in profile coordinates
    yc = 3e-3
    left = solve_patch(6e-3, 4e-3, 40e3, 1e-3, 8e-4, 2.0, MU, G, NU)
    right = solve_patch(6e-3, 4e-3, 40e3, 1e-3, -8e-4, -2.0, MU, G, NU)
    dl = patch_profile_depth(left, grid, yc, 0.03, 1, 10.0, 1e-3)[0]
    dr = patch_profile_depth(right, grid, yc, 0.03, -1, 10.0, 1e-3)[0]
    assert dl.max() > 0
    np.testing.assert_allclose(dr, dl, rtol=1e-9, atol=1e-12 * dl.max())
    # the same creepages on the mirrored wheel: depth reflected about the contact point
    yc = grid.y[np.argmin(np.abs(grid.y - 45e-3))]
    d1 = patch_profile_depth(left, grid, yc, math.atan(1 / 15), 1, 10.0, 1e-3, mapping="tangent")[0]
    d2 = patch_profile_depth(left, grid, yc, math.atan(1 / 15), -1, 10.0, 1e-3, mapping="tangent")[0]
    k0 = int(np.argmin(np.abs(grid.y - yc)))
    i = np.arange(-60, 61)
    assert np.max(np.abs(d1[k0 + i] - d1[k0 - i])) > 0.05 * d1.max()   # asymmetric (spin)
    np.testing.assert_allclose(d2[k0 + i], d1[k0 - i], rtol=1e-9, atol=1e-12 * d1.max())


def test_bad_inputs_name_the_field(grid):
    q = np.ones((2, 3))
    with pytest.raises(WearError, match="slip_x"):
        cell_wear_depth(q, q, q * np.nan, q, q, np.ones(2))
    with pytest.raises(WearError, match="strip_dx"):
        cell_wear_depth(q, q, q, q, q, np.ones(3))
    with pytest.raises(WearError, match="side"):
        map_strips_to_profile(np.zeros(2), 1e-4, np.zeros(2), 0.0, 0.0, 0, grid)
    with pytest.raises(WearError, match="contact_angle"):
        map_strips_to_profile(np.zeros(2), 1e-4, np.zeros(2), 0.0, 2.0, 1, grid)
    with pytest.raises(WearError, match="cell_depth"):
        strip_wear_depth(-q)
