"""Wear depth of a worn profile at two reference points of its new profile (issue 19).

* **rolling circle**: the point of the new profile at y = 0 (the nominal rolling circle, 70 mm
  from the flange back; EN 15313's reference for Sh), i.e. ``(0, dr_new(0))``;
* **flange**: the point of the new profile's flange face where EN 15313 measures Sd, 10 mm above
  the rolling circle (``(y_sd, dr_new(0) + 10 mm)``, :func:`wear.flange.flange_measures` of the
  new profile): for S1002 at y = −37.5 mm.

The depth at a point P of the new profile is the wear **normal to the new surface** there (the
convention of the wear depth everywhere in railwear, :mod:`wear.update`): the distance from P
along the inward normal ``−n``, ``n = (−dr', 1)/√(1 + dr'²)``, to the worn surface, i.e. the root
W ≥ 0 of ``dr_worn(y_P + W·dr'/√(1+dr'²)) = dr_P − W/√(1+dr'²)``. At the nearly flat rolling
circle this is the radial wear; at the flange point it is the thinning of the flange face, which
moves Sd (Sd changes by about W / sin δ for a face at δ ≈ 70°, i.e. ≈ 1.06·W).
"""
from __future__ import annotations

import math

import numpy as np
from scipy.optimize import brentq

from railwear.contact.profiles import WheelProfile
from railwear.wear.errors import WearError
from railwear.wear.flange import flange_measures

__all__ = ["DEPTH_POINTS", "reference_points", "normal_wear_depth", "reference_depths"]

#: names of the reference points, in this order everywhere (result files, figures)
DEPTH_POINTS = ("rolling_circle", "flange")
#: deepest wear searched for along the normal [m]
MAX_DEPTH = 0.03


def reference_points(new: WheelProfile) -> tuple[float, float]:
    """Lateral positions [m] of the reference points on the new profile: (0, y_sd)."""
    m = flange_measures(new)
    return 0.0, float(m.y_sd)


def normal_wear_depth(new: WheelProfile, worn: WheelProfile, y: float) -> float:
    """Wear [m] normal to the ``new`` profile's surface at its point of lateral position ``y``
    [m], measured to the ``worn`` profile (module docstring); 0 where the worn profile is not
    below the new one there, NaN where it is not found within :data:`MAX_DEPTH` or outside the
    worn profile."""
    for name, p in (("new", new), ("worn", worn)):
        if not isinstance(p, WheelProfile):
            raise WearError(name, f"must be a WheelProfile, not {type(p).__name__}")
    if not (isinstance(y, (int, float)) and math.isfinite(y)):
        raise WearError("y", f"must be a finite position in m, got {y!r}")
    t = float(new.slope_at(y))
    inv = 1.0 / math.sqrt(1.0 + t * t)
    dr_p = float(new.dr_at(y))
    lo, hi = worn.y_range

    def gap(w: float) -> float:
        yq = y + w * t * inv
        return float(worn.dr_at(min(max(yq, lo), hi))) - (dr_p - w * inv)

    g0 = gap(0.0)
    if not (lo <= y <= hi):
        return math.nan
    if g0 >= 0.0:
        return 0.0
    if gap(MAX_DEPTH) <= 0.0:
        return math.nan
    return float(brentq(gap, 0.0, MAX_DEPTH, xtol=1e-12))


def reference_points_of(profiles) -> list:
    """:func:`reference_points` of each profile, ``(0, NaN)`` where the flange point cannot be
    found (the depth there is then NaN)."""
    points = []
    for p in profiles:
        try:
            points.append(reference_points(p))
        except WearError:
            points.append((0.0, math.nan))
    return points


def reference_depths(new_profiles, worn_profiles, points=None) -> np.ndarray:
    """``(n_wheels, 2)`` wear depth [m] at the rolling circle and the flange point of each wheel
    (:data:`DEPTH_POINTS`); ``points`` (n_wheels, 2) lateral positions [m] from
    :func:`reference_points` of the new profiles (computed when not given). NaN where a depth is
    not measurable."""
    new_profiles, worn_profiles = list(new_profiles), list(worn_profiles)
    if len(new_profiles) != len(worn_profiles):
        raise WearError("profiles", f"{len(new_profiles)} new and {len(worn_profiles)} worn profiles")
    if points is None:
        points = reference_points_of(new_profiles)
    out = np.full((len(new_profiles), len(DEPTH_POINTS)), np.nan)
    for w, (new, worn) in enumerate(zip(new_profiles, worn_profiles)):
        for j, yp in enumerate(points[w]):
            if math.isfinite(yp):
                out[w, j] = normal_wear_depth(new, worn, float(yp))
    return out

