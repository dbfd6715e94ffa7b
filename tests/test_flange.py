"""EN 15313 flange measures Sh, Sd, qR (brief §10.3, §1.1 table)."""
import math

import numpy as np
import pytest

from railwear.contact.profiles import s1002, s1002_scaled
from railwear.wear.depth import ProfileGrid
from railwear.wear.errors import WearError
from railwear.wear.flange import FlangeLimits, check_limits, flange_measures
from railwear.wear.update import worn_profile

TOL = 0.02e-3


def test_s1002_new():
    m = flange_measures(s1002())
    assert m.sh == pytest.approx(28.0e-3, abs=TOL)
    assert m.sd == pytest.approx(32.5e-3, abs=TOL)
    assert m.qr == pytest.approx(10.79e-3, abs=TOL)
    assert m.y_tip == pytest.approx(-55e-3, abs=1e-5)


@pytest.mark.parametrize("a, sh, sd, qr", [(1.03, 28.84, 32.67, 11.06), (0.94, 26.32, 32.16, 10.24),
                                          (1.05, 29.40, 32.79, 11.24)])
def test_scaled_profiles(a, sh, sd, qr):
    m = flange_measures(s1002_scaled(a))
    assert m.sh == pytest.approx(sh * 1e-3, abs=TOL)
    assert m.sd == pytest.approx(sd * 1e-3, abs=TOL)
    assert m.qr == pytest.approx(qr * 1e-3, abs=TOL)


def test_flange_face_wear_thins_the_flange():
    prof = s1002()
    grid = ProfileGrid.for_profile(prof)
    W = 5e-5                                    # 0.05 mm normal to the face around the Sd point
    u = np.clip((grid.y + 0.0375) / 0.006, -1, 1)
    d = W * np.cos(0.5 * math.pi * u) ** 2
    d = np.where(np.abs(grid.y + 0.0375) < 0.002, W, d)
    d = np.convolve(d, np.ones(9) / 9, mode="same")
    worn = worn_profile(prof, d, grid)
    m0, m1 = flange_measures(prof), flange_measures(worn)
    delta = math.atan(-float(prof.slope_at(m0.y_sd)))
    # a face offset W normal to a line at angle δ moves it W / sin δ horizontally
    assert m0.sd - m1.sd == pytest.approx(W / math.sin(delta), rel=0.03)
    assert m1.sh == pytest.approx(m0.sh, abs=1e-7)     # tip and tread untouched
    assert all(check_limits(m1).values())


def test_limits_are_configurable_assumptions():
    lim = FlangeLimits()
    assert "assum" in lim.assumption or "not read" in lim.assumption
    m = flange_measures(s1002_scaled(1.03))
    assert check_limits(m) == {"Sh": True, "Sd": True, "qR": True}
    assert check_limits(m, FlangeLimits(sd_max=0.032))["Sd"] is False
    with pytest.raises(WearError, match="sd_min"):
        FlangeLimits(sd_min=0.04)
    with pytest.raises(WearError, match="profile"):
        flange_measures("S1002")
