"""The time step along a line: a longer step where the track is straight or gently curved.

A pass runs at the base step ``h`` (5 ms) by default. With a schedule it runs at ``h_long``
(e.g. 10 ms) on the zones where the car body is far from any sharp curve, and at ``h``
elsewhere. A zone at ``h_long`` is a stretch of car-body chainage ``[s_a, s_b)`` with

    |κ(s')| ≤ 1 / R_min   for all s' in [s_a − margin, s_b + margin]

and ``s_b − s_a ≥ min_length``. The margin covers the wagon (the leading wheelset is ≈ 8 m
ahead of the car body, the trailing one as far behind) and a settling distance after a curve; the
minimum length keeps the number of solver restarts small (each zone boundary is one
:meth:`wagon_model.model.WagonModel.run`). Why it is accurate: the wear of a pass accrues in
the sharp curves (flange contact, large creepages), which keep the base step; on straight track
and in wide curves the wheelsets roll on the tread with small creepages, which the longer step
resolves (measured in the README's solver section).
"""
from __future__ import annotations

import math

import numpy as np

from railwear.wagon_model.errors import SimulationError

#: car-body distance from a sharp curve within which the base step is kept [m]
MARGIN = 30.0
#: shortest stretch run at the long step [m]
MIN_LENGTH = 100.0


def step_zones(s: np.ndarray, curvature: np.ndarray, s_from: float, s_to: float, step: float,
               long_step: float | None, min_radius: float, *, margin: float = MARGIN,
               min_length: float = MIN_LENGTH) -> list[tuple[float, float, float]]:
    """Zones ``(s_a, s_b, h)`` [m, m, s] covering ``[s_from, s_to]`` in order: ``h = long_step``
    where ``|curvature| ≤ 1/min_radius`` on ``[s_a − margin, s_b + margin]`` and the zone is at
    least ``min_length`` long, else ``h = step``. ``s``, ``curvature`` [1/m]: the track sample
    (increasing s). Without ``long_step`` (None) one zone at ``step``."""
    if not (s_to > s_from):
        raise SimulationError(f"step zones need s_to > s_from, got {s_from} … {s_to}", "stretch")
    if long_step is None or long_step == step:
        return [(float(s_from), float(s_to), float(step))]
    if not (math.isfinite(min_radius) and min_radius > 0):
        raise SimulationError(f"must be a finite radius > 0 m, got {min_radius!r}", "long_step_min_radius")
    s = np.asarray(s, dtype=float)
    sharp = np.abs(np.asarray(curvature, dtype=float)) > 1.0 / min_radius * (1 + 1e-9)
    # the sharp stretches, widened by the margin: a sample is sharp if the track within ± margin is
    ds = float(np.median(np.diff(s))) if s.size > 1 else 1.0
    w = int(math.ceil(margin / ds))
    if w > 0 and sharp.any():
        c = np.concatenate([[0], np.cumsum(sharp)])
        lo = np.clip(np.arange(s.size) - w, 0, s.size)
        hi = np.clip(np.arange(s.size) + w + 1, 0, s.size)
        sharp = (c[hi] - c[lo]) > 0
    # runs of "gentle" samples inside [s_from, s_to]
    zones: list[tuple[float, float, float]] = []
    inside = (s >= s_from) & (s <= s_to)
    gentle = ~sharp & inside
    edges = np.flatnonzero(np.diff(np.concatenate([[0], gentle.astype(np.int8), [0]])))
    cur = float(s_from)
    for a, b in zip(edges[::2], edges[1::2]):       # gentle samples a … b-1
        s_a, s_b = float(s[a]), float(s[b - 1])
        s_a = max(s_a, s_from)
        s_b = min(s_b, s_to)
        if s_b - s_a < min_length:
            continue
        if s_a > cur:
            zones.append((cur, s_a, float(step)))
        zones.append((s_a, s_b, float(long_step)))
        cur = s_b
    if cur < s_to:
        zones.append((cur, float(s_to), float(step)))
    return zones


def long_step_share(zones, speed_s, speed_v) -> float:
    """Share [-] of the running time spent in the long-step zones (time = ∫ ds / v)."""
    from railwear.wagon_model.simulate import travel_time

    total = sum(travel_time(speed_s, speed_v, a, b) for a, b, _ in zones)
    hl = max(h for _, _, h in zones)
    lng = sum(travel_time(speed_s, speed_v, a, b) for a, b, h in zones if h == hl)
    return lng / total if total > 0 and len({h for *_, h in zones}) > 1 else 0.0
