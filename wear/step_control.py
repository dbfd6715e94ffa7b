"""Adaptive wear-depth step of the long-term wear loop (issue 19; beyond the paper).

The loop applies the wear of one traffic cycle scaled so that its peak depth is the step Δd
(:func:`wear.update.scale_to_step`): the wear rate is assumed constant within a step, and the
step's accuracy depends on how much the *shape* of the wear-rate distribution changes from one
step to the next. A new profile runs in quickly (the contact bands move), a profile in its
quasi-steady wear shape wears with an almost constant distribution: there a larger Δd loses
nothing. The rule (all quantities per cycle, ``k`` = step number, 1-based):

* wear-rate distribution of step k (smoothed applied depth per metre of mileage, all 8 wheels and
  profile nodes): ``r_k(y) = W_k(y) / D_k`` [m/m];
* the profile's change per step, the relative L1 change of that distribution

      c_k = Σ |r_k − r_{k−1}| / Σ |r_k|            (k ≥ 2; undefined for k = 1)

  summed over all wheels and nodes (``measure = "all_wheels"``, the default), or per wheel w with
  the largest taken (``measure = "largest_wheel"``): c_k = max_w Σ_y |r_k,w − r_{k−1},w| / Σ_y |r_k,w|.
  The sum dilutes the one wheel whose flange wear moves: on the issue 19 proxy (fixed 0.01 mm
  steps) the all-wheel c was 0.10–0.19 at 88–235 km while the leading wheel 1L's own was
  0.17–0.37 (the other wheels 0.02–0.15), and the adaptive run's steps of 0.02 mm there set it
  on a path of its own;

* the next step, with the first step Δd_0, growth factor g > 1, ceiling Δd_max and tolerance
  c_tol:

      Δd_{k+1} = min(g · Δd_k, Δd_max)   if c_k ≤ c_tol and c_k ≤ c_{k−1}   (change shrinking: grow)
      Δd_{k+1} = max(Δd_k / g, Δd_0)     if c_k > c_tol                      (too fast: shrink back)
      Δd_{k+1} = Δd_k                    otherwise (and for k = 1)            (hold)

  (for k = 2, ``c_{k−1}`` is taken as +∞: growth needs only c_2 ≤ c_tol).

Growing the step makes each step's change larger too, so the rule stops growing by itself once
the distribution no longer settles faster than the step grows; ``c_tol`` caps the change per
step absolutely. Δd stays within [Δd_0, Δd_max]. The defaults (g = 1.5, Δd_max = 0.02 mm,
c_tol = 0.2) are **assumptions [A]**, checked on a proxy only. The issue's accuracy check
(2 000 km of the line, final profiles within 0.02 mm, mileage to a given depth within 2 % of
the fixed 0.01 mm step) has not been run. The proxy is 120 km of Rübeland km 0–1.5, laden S1002.
With Δd_max = 0.02 mm it gives 16 steps for the fixed step's 26, profiles within 0.010 mm and
the mileage to 0.1 / 0.2 mm within 1.1 % on every wheel. With 0.05 mm one wheel reaches 0.2 mm
4.2 % early, so the ceiling is 0.02 mm. The fixed step stays the case default
(``[wear] step_control``).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from railwear.wear.errors import WearError

__all__ = ["StepControl", "wear_rate_change", "step_change", "next_depth_step", "DEFAULT_GROWTH",
           "DEFAULT_DELTA_D_MAX", "DEFAULT_CHANGE_TOLERANCE", "MEASURES"]

DEFAULT_GROWTH = 1.5              #: g, factor per step [-] [A]
DEFAULT_DELTA_D_MAX = 2.0e-5      #: Δd_max = 0.02 mm [A] (module doc)
DEFAULT_CHANGE_TOLERANCE = 0.2    #: c_tol [-] [A]
#: how c_k is taken over the wheels (module doc)
MEASURES = ("all_wheels", "largest_wheel")


@dataclass(frozen=True)
class StepControl:
    """The adaptive step's parameters (SI): ``delta_d_max`` [m], ``growth`` g [-] (> 1),
    ``tolerance`` c_tol [-] (> 0), ``measure`` of c_k over the wheels (:data:`MEASURES`). The
    first step is the loop's ``delta_d``."""

    delta_d_max: float = DEFAULT_DELTA_D_MAX
    growth: float = DEFAULT_GROWTH
    tolerance: float = DEFAULT_CHANGE_TOLERANCE
    measure: str = "all_wheels"

    def __post_init__(self):
        if self.measure not in MEASURES:
            raise WearError("measure", f"must be one of {', '.join(MEASURES)}, got {self.measure!r}")
        for name, lo in (("delta_d_max", 0.0), ("growth", 1.0), ("tolerance", 0.0)):
            v = getattr(self, name)
            if isinstance(v, bool) or not (isinstance(v, (int, float)) and math.isfinite(v) and v > lo):
                raise WearError(name, f"must be a finite number > {lo:g}, got {v!r}")


def wear_rate_change(rate, previous) -> float:
    """``c = Σ|r − r_prev| / Σ|r|`` of two wear-rate distributions ``rate``, ``previous`` of the
    same shape (e.g. (8, n) [m/m]); NaN when ``rate`` is all zero."""
    r = np.asarray(rate, dtype=float)
    p = np.asarray(previous, dtype=float)
    if r.shape != p.shape:
        raise WearError("rate", f"shapes differ: {r.shape} and {p.shape}")
    if not (np.all(np.isfinite(r)) and np.all(np.isfinite(p))):
        raise WearError("rate", "must be finite")
    norm = float(np.sum(np.abs(r)))
    if norm <= 0.0:
        return math.nan
    return float(np.sum(np.abs(r - p)) / norm)


def step_change(rate, previous, measure: str = "all_wheels") -> float:
    """c_k of two wear-rate distributions (n_wheels, n) [m/m] by ``measure`` (module doc): the
    relative L1 change over all wheels, or the largest wheel's own (wheels without wear in
    ``rate`` left out); NaN when there is no wear at all."""
    if measure not in MEASURES:
        raise WearError("measure", f"must be one of {', '.join(MEASURES)}, got {measure!r}")
    if measure == "all_wheels":
        return wear_rate_change(rate, previous)
    r = np.asarray(rate, dtype=float)
    p = np.asarray(previous, dtype=float)
    if r.ndim != 2:
        raise WearError("rate", f"must be (n_wheels, n) for measure 'largest_wheel', got shape {r.shape}")
    per = [wear_rate_change(r[w], p[w] if p.ndim == 2 else p) for w in range(r.shape[0])]
    per = [c for c in per if math.isfinite(c)]
    return max(per) if per else math.nan


def next_depth_step(delta_d: float, change: float, previous_change: float, control: StepControl,
                    delta_d0: float) -> float:
    """Δd_{k+1} [m] from Δd_k = ``delta_d``, c_k = ``change`` and c_{k−1} = ``previous_change``
    (NaN: not defined yet, i.e. k = 1 for ``change``, k = 2 for ``previous_change``) by the rule
    of the module docstring; ``delta_d0`` [m] is the first (and smallest) step."""
    if not isinstance(control, StepControl):
        raise WearError("control", f"must be a StepControl, not {type(control).__name__}")
    for name, v in (("delta_d", delta_d), ("delta_d0", delta_d0)):
        if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
            raise WearError(name, f"must be a depth > 0 m, got {v!r}")
    lo, hi = float(delta_d0), max(float(delta_d0), control.delta_d_max)
    if change is None or not math.isfinite(change):
        return min(max(float(delta_d), lo), hi)
    prev = math.inf if previous_change is None or not math.isfinite(previous_change) else previous_change
    if change > control.tolerance:
        return min(max(delta_d / control.growth, lo), hi)
    if change <= prev:
        return min(delta_d * control.growth, hi)
    return min(max(float(delta_d), lo), hi)
