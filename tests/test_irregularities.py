"""ERRI B176 irregularities: one-sided PSDs, σ sanity values, reproducible synthesis."""
from __future__ import annotations

import numpy as np
import pytest
from numba import njit
from scipy.integrate import quad
from scipy.signal import welch

from railwear.wagon_model.errors import TrackError
from railwear.wagon_model.irregularities import (
    COMPONENTS, HALF_BASE, SANITY_SIGMA, TrackIrregularities, band_sigma, erri_psd,
    erri_psd_cycles, harmonic_sum_nb, sigma_check, synthesize,
)

TWO_PI = 2 * np.pi
DS = 0.25
S_LONG = np.arange(0.0, 30_000.0, DS)     # 30 km, 4 samples per shortest wavelength


@pytest.fixture(scope="module")
def low_track():
    return TrackIrregularities("low", seed=7)


@pytest.mark.parametrize("level", ["low", "high"])
@pytest.mark.parametrize("component", COMPONENTS)
def test_analytic_band_sigma_matches_brief(level, component):
    scale = 2 * HALF_BASE if component == "cross_level" else 1.0
    sig = band_sigma(component, level) * scale
    assert sig == pytest.approx(SANITY_SIGMA[level][component], rel=0.03)
    # independent check of the quadrature by scipy
    ref = np.sqrt(quad(lambda w: erri_psd(w, component, level), TWO_PI / 150, TWO_PI, limit=200)[0]) * scale
    assert sig == pytest.approx(ref, rel=1e-6)


def test_psd_one_sided_conventions():
    # the same variance whether integrated over Ω [rad/m] or over f [cycles/m]
    var_omega = quad(lambda w: erri_psd(w, "vertical"), TWO_PI / 150, TWO_PI, limit=200)[0]
    var_f = quad(lambda f: erri_psd_cycles(f, "vertical"), 1 / 150, 1.0, limit=200)[0]
    assert var_f == pytest.approx(var_omega, rel=1e-8)
    # the high level is rougher than the low one for every component
    w = np.geomspace(0.05, 6.0, 50)
    for c in COMPONENTS:
        assert np.all(erri_psd(w, c, "high") > erri_psd(w, c, "low"))
    # cross level and gauge vanish at Ω → 0 (high-pass factor); vertical/lateral do not
    assert erri_psd(0.0, "gauge") == 0.0 and erri_psd(0.0, "vertical") > 0.0


def test_line_sum_variance_equals_band_variance():
    for c in COMPONENTS:
        comp = synthesize(c, "low", seed=3)
        assert comp.sigma == pytest.approx(band_sigma(c, "low"), rel=1e-6)
        lam = TWO_PI / comp.omega
        assert lam.min() >= 1.0 and lam.max() <= 150.0


def test_realised_sigma_against_sanity_values(low_track):
    rep = sigma_check(low_track, S_LONG, tolerance=0.10)
    assert rep["vertical"]["sigma"] == pytest.approx(2.9e-3, rel=0.10)
    assert rep["lateral"]["sigma"] == pytest.approx(2.1e-3, rel=0.10)
    assert all(r["ok"] for r in rep.values()), rep


def test_high_level_sigma():
    rep = sigma_check(TrackIrregularities("high", seed=11), S_LONG)
    for c in ("vertical", "lateral"):
        assert rep[c]["sigma"] == pytest.approx(SANITY_SIGMA["high"][c], rel=0.10)


def test_welch_psd_is_one_sided_target(low_track):
    """A factor-2 (one/two-sided) bug would put the estimate at 0.5× or 2× the target."""
    z = low_track.vertical(S_LONG)
    f, pxx = welch(z, fs=1.0 / DS, nperseg=8192)      # one-sided, m²/(cycle/m)
    band = (f > 1 / 50) & (f < 1 / 5)
    ratio = np.mean(pxx[band]) / np.mean(erri_psd_cycles(f[band], "vertical"))
    assert ratio == pytest.approx(1.0, abs=0.2)


def test_same_seed_identical_different_seed_different():
    s = np.linspace(0.0, 2000.0, 4001)
    a = TrackIrregularities("low", seed=42)
    b = TrackIrregularities("low", seed=42)
    c = TrackIrregularities("low", seed=43)
    for comp in COMPONENTS:
        za, zb, zc = a.components[comp](s), b.components[comp](s), c.components[comp](s)
        assert np.array_equal(za, zb)
        assert np.max(np.abs(za - zc)) > 0.5 * np.std(za)
    # the components of one track are independent realisations
    r = np.corrcoef(a.vertical(S_LONG[:40000]), a.lateral(S_LONG[:40000]))[0, 1]
    assert abs(r) < 0.2


def test_rail_combination(low_track):
    s = np.linspace(0.0, 500.0, 1001)
    r = low_track.rails(s)
    np.testing.assert_allclose(0.5 * (r.z_left + r.z_right), low_track.vertical(s), atol=1e-15)
    np.testing.assert_allclose(r.z_right - r.z_left, low_track.cross_level_height(s), atol=1e-15)
    np.testing.assert_allclose(r.y_left - r.y_right, low_track.gauge(s), atol=1e-15)
    np.testing.assert_allclose(0.5 * (r.y_left + r.y_right), low_track.lateral(s), atol=1e-15)


def test_rails_are_kept_for_the_same_positions_and_recomputed_for_others():
    track = TrackIrregularities("low", seed=4)
    s = np.linspace(0.0, 200.0, 801)
    first = track.rails(s)
    assert track.rails(s.copy()) is first                      # the same positions: kept
    with pytest.raises(ValueError):
        first.z_left[0] = 1.0                                   # read-only, so no caller can spoil it
    other = track.rails(s + 0.1)
    assert other is not first and not np.array_equal(other.z_left, first.z_left)
    fresh = TrackIrregularities("low", seed=4).rails(s)
    for name in ("z_left", "z_right", "y_left", "y_right"):
        assert np.array_equal(getattr(first, name), getattr(fresh, name))
    track.rails(s + 0.2)                                        # a third array: the oldest goes
    assert track.rails(s) is not first


def test_slope_and_numba_kernel(low_track):
    comp = low_track.vertical
    s = np.array([12.3, 456.7, 8901.2])            # non-uniform → direct evaluation
    h = 1e-4
    np.testing.assert_allclose(comp.slope(s), (comp(s + h) - comp(s - h)) / (2 * h), rtol=1e-5, atol=1e-9)

    @njit
    def kernel(x, om, a, ph):
        return harmonic_sum_nb(x, om, a, ph)

    assert kernel(456.7, comp.omega, comp.amplitude, comp.phase) == pytest.approx(comp(456.7), abs=1e-15)
    grid = np.arange(0.0, 300.0, 0.5)             # uniform → recurrence path, same values
    direct = np.array([comp(float(x)) for x in grid[::37]])
    np.testing.assert_allclose(comp(grid)[::37], direct, atol=1e-13)


def test_custom_band():
    comp = synthesize("lateral", "low", seed=1, wavelength_min=3.0, wavelength_max=70.0, n_lines=200)
    lam = TWO_PI / comp.omega
    assert lam.min() >= 3.0 and lam.max() <= 70.0
    assert comp.sigma == pytest.approx(band_sigma("lateral", "low", 3.0, 70.0), rel=1e-6)


@pytest.mark.parametrize("call, field", [
    (lambda: synthesize("vertical", "medium"), "level"),
    (lambda: synthesize("twist", "low"), "component"),
    (lambda: synthesize("vertical", "low", seed=-1), "seed"),
    (lambda: synthesize("vertical", "low", seed=1.5), "seed"),
    (lambda: synthesize("vertical", "low", wavelength_min=10.0, wavelength_max=5.0), "wavelength_max"),
    (lambda: synthesize("vertical", "low", wavelength_min=0.0), "wavelength_min"),
    (lambda: synthesize("vertical", "low", n_lines=3), "n_lines"),
    (lambda: erri_psd(-1.0, "vertical"), "omega"),
    (lambda: sigma_check("not a track", np.arange(1000.0)), "irregularities"),
])
def test_errors_name_field(call, field):
    with pytest.raises(TrackError) as ei:
        call()
    assert ei.value.field == field
