"""Wear laws: USFD (paper Eq. 3) and the Archard wear map."""
import numpy as np
import pytest

from railwear.wear.errors import WearError
from railwear.wear.laws import (ArchardParams, UsfdParams, archard_coefficient, archard_k_nb, archard_wear,
                       usfd_rate_nb, usfd_wear_rate, wear_index_N_per_mm2)


def test_usfd_reference_values():
    # brief §13: I = 5 / 50 / 100 N/mm² -> 26.5 / 55.0 / 1411.3 µg/(m·mm²)
    k = usfd_wear_rate(np.array([5.0, 50.0, 100.0]))
    np.testing.assert_allclose(k, [26.5, 55.0, 1411.3], atol=1e-9)
    assert usfd_wear_rate(5.0) == pytest.approx(26.5)


def test_usfd_regimes_as_published():
    # mild up to 10.4 (continuous at 10.4: 5.3*10.4 = 55.12 just below), severe 10.4 ... 77.2
    assert usfd_wear_rate(10.39) == pytest.approx(5.3 * 10.39)
    assert usfd_wear_rate(10.4) == 55.0
    assert usfd_wear_rate(77.2) == 55.0
    # catastrophic line as published: discontinuous, -0.02 at 77.2 -> clipped to 0 (never negative)
    assert usfd_wear_rate(77.21) == pytest.approx(max(0.0, 61.9 * 77.21 - 4778.7), abs=1e-9)
    assert usfd_wear_rate(77.2001) == 0.0
    assert usfd_wear_rate(78.09) == pytest.approx(61.9 * 78.09 - 4778.7)


def test_usfd_continuous_variant():
    assert usfd_wear_rate(77.21, variant="continuous") == 55.0
    assert usfd_wear_rate(78.0, variant="continuous") == 55.0
    assert usfd_wear_rate(100.0, variant="continuous") == pytest.approx(1411.3)
    I = np.linspace(0, 200, 4001)
    k = usfd_wear_rate(I, variant="continuous")
    assert np.all(np.diff(k) >= -1e-12)      # monotonic, no gap


def test_usfd_never_negative_and_compiled_matches():
    I = np.linspace(0.0, 300.0, 30001)
    for variant in ("published", "continuous"):
        prm = UsfdParams(variant=variant).as_array()
        k = usfd_wear_rate(I, variant=variant)
        assert np.all(k >= 0.0)
        knb = np.array([usfd_rate_nb(v, prm) for v in I[::37]])
        np.testing.assert_array_equal(knb, k[::37])


def test_usfd_bad_input_names_field():
    with pytest.raises(WearError, match="I_w_N_per_mm2"):
        usfd_wear_rate(-1.0)
    with pytest.raises(WearError, match="I_w_N_per_mm2"):
        usfd_wear_rate([1.0, np.nan])
    with pytest.raises(WearError, match="variant"):
        usfd_wear_rate(1.0, variant="smooth")
    with pytest.raises(WearError, match="t_mild_max"):
        UsfdParams(t_mild_max=80.0)


def test_wear_index_units():
    # |q| = 500 MPa in x/y, |s| = 0.01 -> 5 N/mm²; stick (s = 0) -> 0
    I = wear_index_N_per_mm2([300e6, 0.0], [400e6, 1e9], [0.006, 0.0], [0.008, 0.0])
    np.testing.assert_allclose(I, [5.0, 0.0])


def test_archard_map_and_depth():
    p = ArchardParams()
    H = p.hardness
    assert archard_coefficient(0.1, 1e9) == p.k_low
    assert archard_coefficient(0.5, 1e9) == p.k_mid
    assert archard_coefficient(1.0, 1e9) == p.k_high
    assert archard_coefficient(0.5, 0.9 * H) == p.k_seizure
    prm = p.as_array()
    for v, pr in ((0.1, 1e9), (0.5, 1e9), (1.0, 1e9), (0.5, 0.9 * H)):
        assert archard_k_nb(v, pr, prm) == archard_coefficient(v, pr)
    # dz = k p |s| dx / H ; |s| = 0.05, V = 10 m/s -> v_s = 0.5 m/s (k_mid)
    dz = archard_wear(1e9, 0.03, 0.04, 1e-4, 10.0)
    assert dz == pytest.approx(p.k_mid * 1e9 * 0.05 * 1e-4 / H)
    assert archard_wear(1e9, 0.0, 0.0, 1e-4, 10.0) == 0.0     # stick: no sliding, no wear
    custom = ArchardParams(k_mid=1e-3, hardness=3e9)
    assert archard_wear(1e9, 0.05, 0.0, 1e-4, 10.0, custom) == pytest.approx(1e-3 * 1e9 * 0.05 * 1e-4 / 3e9)
    with pytest.raises(WearError, match="hardness"):
        ArchardParams(hardness=0.0)
    with pytest.raises(WearError, match="speed"):
        archard_wear(1e9, 0.01, 0.0, 1e-4, -1.0)
