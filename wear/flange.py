"""EN 15313 wheel-profile parameters Sh, Sd, qR of any wheel profile (paper §4.5, brief §10.3).

Reference points: the nominal rolling circle (the tread datum, 70 mm from the flange back, y = 0
in profile coordinates) and the flange point 10 mm above it.

* ``Sh`` flange height: radial distance from the rolling circle to the flange tip,
  ``max dr - dr(0)``;
* ``Sd`` flange thickness: horizontal distance from the flange back (fixed, y = -70 mm: the
  inner face is not worn) to the flange face at ``dr = dr(0) + 10 mm``;
* ``qR`` flange slope quota: horizontal distance between the Sd point and the flange-face point
  2 mm below the tip (``dr = dr_tip - 2 mm``).

New S1002: 28.00 / 32.50 / 10.79 mm; S1002A103: 28.84 / 32.67 / 11.06 mm (brief §1.1).

In-service limits for 840 < D <= 1000 mm wheels (920 mm here) are **assumptions [A]**
(commonly quoted EN 15313 values; the paper's Fig. 15 was not readable): Sh <= 36 mm,
22 <= Sd <= 33 mm, qR >= 6.5 mm -- all fields of :class:`FlangeLimits`.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq

from railwear.contact.profiles import WheelProfile
from railwear.wear.errors import WearError

__all__ = ["FlangeMeasures", "FlangeLimits", "flange_measures", "check_limits"]

FLANGE_BACK_Y = -0.070     #: m, flange back (inner face) in profile coordinates [EN 13715]
SD_HEIGHT = 0.010          #: m, Sd measured 10 mm above the rolling circle [EN 15313]
QR_DROP = 0.002            #: m, qR point 2 mm below the flange tip [EN 15313]


@dataclass(frozen=True)
class FlangeMeasures:
    """Sh, Sd, qR [m] and the points used: ``y_tip`` [m], ``y_sd`` [m], ``y_qr`` [m]."""

    sh: float
    sd: float
    qr: float
    y_tip: float
    y_sd: float
    y_qr: float

    def as_mm(self) -> dict:
        return {"Sh": self.sh * 1e3, "Sd": self.sd * 1e3, "qR": self.qr * 1e3}


@dataclass(frozen=True)
class FlangeLimits:
    """EN 15313 limits [m] for 920 mm wheels -- **assumed values [A]**, configurable."""

    sh_max: float = 0.036
    sd_min: float = 0.022
    sd_max: float = 0.033
    qr_min: float = 0.0065
    assumption: str = ("EN 15313 limits for 840 < D <= 1000 mm as commonly quoted (not read from "
                       "the standard or the paper's Fig. 15)")

    def __post_init__(self):
        for name in ("sh_max", "sd_min", "sd_max", "qr_min"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise WearError(name, f"must be a positive length in m, got {v!r}")
        if self.sd_min >= self.sd_max:
            raise WearError("sd_min", "must be < sd_max")


def _crossing(f, y0: float, y1: float, step: float) -> float:
    """First root of f between y0 and y1 (scanning from y0 towards y1)."""
    n = max(2, int(math.ceil(abs(y1 - y0) / step)) + 1)
    ys = np.linspace(y0, y1, n)
    vals = f(ys)
    sgn = np.sign(vals)
    idx = np.nonzero(sgn[:-1] * sgn[1:] <= 0)[0]
    if idx.size == 0:
        raise WearError("profile", "flange face does not cross the reference height")
    i = int(idx[0])
    if vals[i] == 0:
        return float(ys[i])
    return float(brentq(lambda x: float(f(np.array(x))), ys[i], ys[i + 1], xtol=1e-10))


def flange_measures(profile: WheelProfile, flange_back_y: float = FLANGE_BACK_Y) -> FlangeMeasures:
    """Sh, Sd and qR [m] of ``profile`` (EN 15313 definitions, module docstring).

    The profile must contain the flange tip and the datum y = 0; the flange back is the fixed
    inner-face position ``flange_back_y`` [m] (-70 mm)."""
    if not isinstance(profile, WheelProfile):
        raise WearError("profile", f"must be a WheelProfile, not {type(profile).__name__}")
    lo, hi = profile.y_range
    if not (lo < -0.045 and hi > 0.0):
        raise WearError("profile", f"must cover the flange (y < -45 mm) and the datum y = 0, "
                                   f"covers [{lo * 1e3:.2f}, {hi * 1e3:.2f}] mm")
    # flange tip: maximum of dr on the flange side, refined on a fine scan
    ys = np.linspace(lo, 0.0, int(math.ceil((0.0 - lo) / 1e-5)) + 1)
    drs = profile.dr_at(ys)
    i = int(np.argmax(drs))
    a, b = ys[max(i - 1, 0)], ys[min(i + 1, ys.size - 1)]
    yf = np.linspace(a, b, 201)
    j = int(np.argmax(profile.dr_at(yf)))
    y_tip = float(yf[j])
    dr_tip = float(profile.dr_at(y_tip))
    dr0 = float(profile.dr_at(0.0))
    sh = dr_tip - dr0
    if sh <= SD_HEIGHT + QR_DROP:
        raise WearError("profile", f"flange height {sh * 1e3:.2f} mm is too small for Sd/qR")
    target_sd = dr0 + SD_HEIGHT
    y_sd = _crossing(lambda y: profile.dr_at(y) - target_sd, y_tip, 0.0, 1e-5)
    target_qr = dr_tip - QR_DROP
    y_qr = _crossing(lambda y: profile.dr_at(y) - target_qr, y_tip, y_sd, 1e-6)
    return FlangeMeasures(sh, y_sd - flange_back_y, y_sd - y_qr, y_tip, y_sd, y_qr)


def check_limits(measures: FlangeMeasures, limits: FlangeLimits | None = None) -> dict:
    """Which limits are respected: ``{"Sh": bool, "Sd": bool, "qR": bool}`` (limits [A])."""
    lim = limits or FlangeLimits()
    return {"Sh": measures.sh <= lim.sh_max,
            "Sd": lim.sd_min <= measures.sd <= lim.sd_max,
            "qR": measures.qr >= lim.qr_min}
