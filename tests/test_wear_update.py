"""Profile update: smoothing, step control, normal removal and guard rails (brief §6)."""
import math

import numpy as np
import pytest

from railwear.contact.profiles import s1002
from railwear.wear.depth import ProfileGrid, wear_area
from railwear.wear.errors import WearError
from railwear.wear.update import (scale_to_step, smooth_depth, smoothing_window, surface_curvature, update_profiles,
                         worn_profile)


@pytest.fixture(scope="module")
def prof():
    return s1002()


@pytest.fixture(scope="module")
def grid(prof):
    return ProfileGrid.for_profile(prof)


def bump(y, centre, half_width, peak):
    """Smooth cos² bump [m]."""
    u = np.clip((y - centre) / half_width, -1, 1)
    return peak * np.cos(0.5 * math.pi * u) ** 2


def test_window_is_five_percent_of_the_band(grid):
    # brief §6: a 40 mm band -> 2 mm -> 19 nodes (Δs = 0.104 mm)
    d = np.where(np.abs(grid.y - 0.0) <= 0.020 - 1e-9, 1e-6, 0.0)
    assert smoothing_window(d, grid.y) == 19
    assert smoothing_window(d, grid.y, window=1e-3) == 11    # fixed 1 mm -> 9.6 -> 10 -> odd 11


def test_smoothing_preserves_wear_area(grid):
    rng = np.random.default_rng(3)
    d = bump(grid.y, -0.005, 0.02, 1e-5) + bump(grid.y, -0.037, 0.003, 2e-5)
    d = d * (1 + 0.5 * rng.random(grid.n))              # jagged raw depth
    s = smooth_depth(d, grid)
    assert wear_area(s, grid) == pytest.approx(wear_area(d, grid), rel=0.01)
    assert wear_area(s, grid) == pytest.approx(wear_area(d, grid), rel=1e-9)   # exactly, in fact
    assert np.abs(np.diff(s, 2)).max() < 0.2 * np.abs(np.diff(d, 2)).max()    # smoother
    both = smooth_depth(np.stack([d, 2 * d]), grid)
    np.testing.assert_allclose(both[1], 2 * both[0])


def test_smoothing_twice_rounds_the_edges_of_a_flange_band(grid):
    """A flange band with sharp edges (the edge of a contact patch that stays at one lateral
    position) smoothed once with a window of n nodes has kinks at the ends of its ramps: a second
    difference of peak/n at one node, i.e. a curvature change of peak/(n h²). Smoothed twice (the
    default) the ramp is rounded: peak/n², n times less. The area is the same either way."""
    d = np.zeros(grid.n)
    i = int(np.argmin(np.abs(grid.y - 0.010)))
    d[i - 12:i + 13] = 1e-5              # 2.6 mm wide, on the tread (nearly flat: dσ ≈ dy)
    n = smoothing_window(d, grid.y, window=0.7e-3)
    assert n == 7
    once = smooth_depth(d, grid, window=0.7e-3, passes=1)
    twice = smooth_depth(d, grid, window=0.7e-3)
    kink_once = np.abs(np.diff(once, 2)).max() / once.max()
    kink_twice = np.abs(np.diff(twice, 2)).max() / twice.max()
    assert kink_once == pytest.approx(1 / n, rel=0.2)
    assert kink_twice == pytest.approx(1 / n ** 2, rel=0.3)
    for s in (once, twice):
        assert wear_area(s, grid) == pytest.approx(wear_area(d, grid), rel=1e-9)
    with pytest.raises(WearError, match="passes"):
        smooth_depth(d, grid, passes=0)


def test_window_larger_than_profile_raises(grid):
    d = bump(grid.y, 0.0, 0.01, 1e-5)
    with pytest.raises(WearError, match="window"):
        smooth_depth(d, grid, window=0.2)
    with pytest.raises(WearError, match="window"):
        smooth_depth(d, grid, window_fraction=12.0)


def test_step_control_scales_to_delta_d():
    d = np.array([[0.0, 2e-6, 5e-6], [1e-6, 0.0, 0.0]])
    st = scale_to_step(d, 15730.0)
    assert st.depth.max() == pytest.approx(1e-5)          # Δd = 0.01 mm at the peak
    assert st.factor == pytest.approx(2.0)
    assert st.distance == pytest.approx(2 * 15730.0)
    np.testing.assert_allclose(st.depth[1, 0], 2e-6)
    with pytest.raises(WearError, match="delta_d"):
        scale_to_step(d, 15730.0, delta_d=-1e-5)
    with pytest.raises(WearError, match="depth"):
        scale_to_step(np.zeros(3), 1.0)
    with pytest.raises(WearError, match="depth"):
        scale_to_step(np.array([np.nan, 1e-6]), 1.0)


def test_worn_profile_removes_material_normal_to_surface(prof, grid):
    W = 1e-5
    d = np.full(grid.n, W) * (np.abs(grid.y + 0.015) < 0.035) + 0 * grid.y
    d = np.convolve(d, np.ones(41) / 41, mode="same")       # smooth edges
    new = worn_profile(prof, d, grid)
    # radial change = W / cos δ = W √(1 + dr'²): ≈ W on the tread, 2.9 W on the 70° flank
    for yq in (0.0, -0.0391):
        t = float(prof.slope_at(yq))
        drop = float(prof.dr_at(yq) - new.dr_at(yq))
        assert drop == pytest.approx(W * math.sqrt(1 + t * t), rel=0.01)
    assert float(prof.dr_at(-0.0391) - new.dr_at(-0.0391)) / W > 2.8
    # flange back fixed, grid outside the wear band unchanged
    keep = prof.y < -0.065
    np.testing.assert_array_equal(new.y[: keep.sum()], prof.y[keep])
    np.testing.assert_array_equal(new.dr[: keep.sum()], prof.dr[keep])
    assert new.y_range == pytest.approx(prof.y_range)
    far = np.abs(grid.y - 0.055) < 0.003
    np.testing.assert_allclose(new.dr_at(grid.y[far]), prof.dr_at(grid.y[far]), atol=1e-12)
    # removed cross-section ≈ wear area of the applied depth
    yy = np.linspace(-0.065, 0.06, 20001)
    removed = np.trapezoid(prof.dr_at(yy) - new.dr_at(yy), yy)
    assert removed == pytest.approx(wear_area(d, grid), rel=0.01)


def test_guard_rails(prof, grid):
    with pytest.raises(WearError, match="depth.*negative"):
        worn_profile(prof, -bump(grid.y, 0.0, 0.01, 1e-5), grid)
    with pytest.raises(WearError, match="depth"):
        worn_profile(prof, np.full(grid.n, np.nan), grid)
    spike = np.zeros(grid.n)
    spike[600] = 1e-5                                        # one jagged node
    with pytest.raises(WearError, match="depth.*jagged"):
        worn_profile(prof, spike, grid)
    step = np.where(grid.y > -0.0391, 3e-4, 0.0)             # abrupt 0.3 mm step on the flank
    with pytest.raises(WearError, match="depth.*self-intersecting"):
        worn_profile(prof, step, grid, max_step_depth=1e-3)
    with pytest.raises(WearError, match="depth"):
        worn_profile(prof, bump(grid.y, 0.0, 0.01, 1e-3), grid)   # 1 mm in one step
    with pytest.raises(WearError, match="depth"):
        worn_profile(prof, np.zeros(5), grid)


@pytest.mark.parametrize("y_c", [0.0, -0.0393])         # the tread; the flange face (slope 2.75)
def test_jagged_guard_measures_the_surface_curvature_not_the_height(prof, grid, y_c):
    """A smooth layer W = W0 exp(-σ²/2s²) (σ arc length, W0 = 20 µm, s = 1 mm) changes the
    surface curvature by W0/s² = 20 1/m at its centre, on the tread as on the flange face. The
    guard measures that curvature (within 10 %): it trips at 0.8 × 20 1/m and passes at 1.25 ×.
    The height's second derivative, the guard's former measure, is 24 times larger on the flange
    face (481 1/m): it refused a 0.3 mm-worn flange root at 229 km in the issue 19 proxy run."""
    y, h = grid.y, float(grid.y[1] - grid.y[0])
    stretch = math.hypot(1.0, float(prof.slope_at(y_c)))
    W0, s = 2e-5, 1e-3
    W = W0 * np.exp(-((y - y_c) * stretch) ** 2 / (2 * s * s))
    expected = W0 / s ** 2
    new = worn_profile(prof, W, grid, max_curvature_change=1.25 * expected)
    dk = np.abs(surface_curvature(new.dr_at(y), h) - surface_curvature(prof.dr_at(y), h)).max()
    assert dk == pytest.approx(expected, rel=0.10)
    with pytest.raises(WearError, match="depth.*jagged"):
        worn_profile(prof, W, grid, max_curvature_change=0.8 * expected)
    old = np.abs(np.diff(new.dr_at(y) - prof.dr_at(y), 2)).max() / h ** 2
    assert old / dk == pytest.approx(stretch ** 3, rel=0.15)        # (1 + r′²)^(3/2)


def test_update_profiles_end_to_end(prof, grid):
    rng = np.random.default_rng(0)
    d = np.stack([bump(grid.y, 0.002 * w, 0.015, 1e-6 * (1 + w)) * (1 + 0.2 * rng.random(grid.n))
                  for w in range(8)])
    up = update_profiles([prof] * 8, d, [grid] * 8, distance=15730.0)
    assert up.depth.max() == pytest.approx(1e-5)
    assert up.step_distance == pytest.approx(up.factor * 15730.0)
    assert len(up.profiles) == 8
    np.testing.assert_allclose(up.area, up.factor * wear_area(smooth_depth(d, grid), grid), rtol=1e-9)
    assert float(prof.dr_at(0.0) - up.profiles[7].dr_at(0.014)) > 0


def test_update_profiles_cuts_a_step_to_the_mileage_left(prof, grid):
    """max_distance shortens a step that would represent more mileage: the applied depth scales
    with the mileage (wear linear in distance within a step), the area with it."""
    y = grid.y
    d = np.where(np.abs(y + 0.0) < 0.02, 1e-9 * (1.0 - (y / 0.02) ** 2), 0.0)
    full = update_profiles([prof] * 8, np.tile(d, (8, 1)), [grid] * 8, distance=100.0, delta_d=1e-5)
    cut = update_profiles([prof] * 8, np.tile(d, (8, 1)), [grid] * 8, distance=100.0, delta_d=1e-5,
                          max_distance=0.3 * full.step_distance)
    assert cut.step_distance == pytest.approx(0.3 * full.step_distance, rel=1e-12)
    assert cut.depth.max() == pytest.approx(0.3e-5, rel=1e-12)
    np.testing.assert_allclose(cut.area, 0.3 * full.area, rtol=1e-12)
    same = update_profiles([prof] * 8, np.tile(d, (8, 1)), [grid] * 8, distance=100.0, delta_d=1e-5,
                           max_distance=2.0 * full.step_distance)
    assert same.step_distance == full.step_distance
    with pytest.raises(WearError, match="max_distance"):
        update_profiles([prof] * 8, np.tile(d, (8, 1)), [grid] * 8, distance=100.0, max_distance=0.0)
