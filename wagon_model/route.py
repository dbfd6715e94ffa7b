"""The route the dynamics runs: the running-speed profile under line-speed limits, and a stretch
of a line as track samples and speed profiles in both directions.

A *line* here is a :class:`cases.line.Line` (read from a line file), or anything with its
``track`` (:class:`wagon_model.track.Track`), ``s_start`` / ``s_end`` [m], ``source`` (file name
or None) and ``stretch(s0, s1)`` (the sub-line with its ``track``, ``speed_s`` [m] and
``speed_v`` [m/s]).

Reverse running (the return trip of a shuttle that is not turned, paper §4.2): the stretch is run
backwards — chainage mirrored, curvature and superelevation negated, the rail inclination and the
speed profile reversed.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from railwear.wagon_model.errors import TrackError
from railwear.wagon_model.track import Track

__all__ = ["speed_profile", "Route", "build_route", "stretch_problem", "min_stretch_length",
           "STRETCH_END_TOLERANCE"]

#: a stretch may end this far past the end of the line [m] (a km value written to 3 decimals)
STRETCH_END_TOLERANCE = 0.5


def speed_profile(limit_s, limit_v, s_end, stops=(), v_stop=10.0 / 3.6, accel=0.3, decel=0.3,
                  ds=1.0):
    """Running speed under the line-speed steps: ``v(s) = min(limit, √(v_prev² + 2a·Δs), …)``.

    ``limit_v[i]`` [m/s] holds from ``limit_s[i]`` [m] to the next step or ``s_end`` [m].
    Forward pass with ``accel``, backward pass with ``decel`` [m/s²]; ``v ≤ v_stop`` [m/s] at every
    chainage in ``stops`` [m]. Nodes every ≤ ``ds`` m plus every limit change;
    at a limit change the node takes the lower of the two limits. Between nodes v² is linear, so the
    acceleration ``dv/dt = ½ d(v²)/ds`` never exceeds ``accel``/``decel``. Returns (s [m], v [m/s]).
    """
    limit_s = np.asarray(limit_s, float)
    limit_v = np.asarray(limit_v, float)
    s0 = float(limit_s[0])
    n = max(2, int(math.ceil((s_end - s0) / ds)) + 1)
    s = np.unique(np.concatenate((np.linspace(s0, s_end, n), limit_s, [p for p in stops if s0 < p < s_end])))
    i = np.clip(np.searchsorted(limit_s, s, side="right") - 1, 0, len(limit_v) - 1)
    lim = limit_v[i].copy()
    j = np.clip(np.searchsorted(limit_s, s, side="left") - 1, 0, len(limit_v) - 1)   # left neighbour
    at_b = np.isin(s, limit_s)
    lim[at_b] = np.minimum(lim[at_b], limit_v[j[at_b]])
    for p in stops:
        lim[np.abs(s - p) < 1e-9] = np.minimum(lim[np.abs(s - p) < 1e-9], v_stop)
    v2 = lim ** 2
    d = np.diff(s)
    for k in range(1, len(s)):
        v2[k] = min(v2[k], v2[k - 1] + 2.0 * accel * d[k - 1])
    for k in range(len(s) - 2, -1, -1):
        v2[k] = min(v2[k], v2[k + 1] + 2.0 * decel * d[k])
    return s, np.sqrt(v2)


def _straight_start(line, s0: float) -> float:
    """Largest chainage ≤ s0 (on the 1 m grid from the line start) from which the next 20 m are
    straight (the wagon starts on a straight; a stretch beginning in a curve gets a lead-in).
    One vectorised track query: |κ| < 1e-6 at the 21 grid points of each 20 m window."""
    n = int(math.floor((s0 + 1e-9 - line.s_start) / 1.0)) + 1
    if n <= 0:
        return float(line.s_start)
    grid = line.s_start + np.arange(n + 20, dtype=float)
    inside = grid <= line.s_end + 1e-9 * max(1.0, abs(line.s_end))
    ok = np.zeros(grid.size, bool)
    ok[inside] = np.abs(line.track.at(np.minimum(grid[inside], line.s_end)).curvature) < 1e-6
    bad = np.concatenate(([0], np.cumsum(~ok)))
    straight = (bad[21:21 + n] - bad[:n]) == 0        # window [j, j + 20] all straight
    hits = np.flatnonzero(straight)
    return float(grid[hits[-1]]) if hits.size else float(line.s_start)


def _straight_end(line, s1: float) -> float:
    """Smallest chainage ≥ s1 (on the 1 m grid from s1) up to which the 20 m before are straight:
    the start of a reverse pass (a stretch ending in a curve gets a lead-out, the reverse pass's
    lead-in, as :func:`_straight_start` gives the forward pass a lead-in). The line's end when no
    such chainage exists."""
    end = float(line.s_end)
    if s1 >= end - 1e-9:
        return end
    js = s1 + np.arange(int(math.floor(end - s1)) + 1, dtype=float)      # candidate ends
    grid = np.arange(s1 - 20.0, js[-1] + 0.5, 1.0)
    inside = grid >= line.s_start - 1e-9
    ok = np.zeros(grid.size, bool)
    ok[inside] = np.abs(line.track.at(np.clip(grid[inside], line.s_start, end)).curvature) < 1e-6
    bad = np.concatenate(([0], np.cumsum(~ok)))
    straight = (bad[21:21 + js.size] - bad[:js.size]) == 0     # window [j - 20, j] all straight
    hits = np.flatnonzero(straight)
    return float(js[hits[0]]) if hits.size else end


def min_stretch_length() -> float:
    """The shortest stretch the dynamics can run [m]: the car body starts 10 m in and stops 16 m
    before the end (:mod:`wagon_model.simulate`), plus 1 m."""
    from railwear.wagon_model.simulate import END_MARGIN, START_OFFSET

    return START_OFFSET + END_MARGIN + 1.0


def stretch_problem(line, s0: float, s1: float) -> str | None:
    """Why the stretch ``[s0, s1]`` [m] cannot be run on ``line`` (one line naming the line's
    length), or None. Refused: non-finite ends, ``s0 >= s1``, a start before the line's start, a
    stretch wholly or partly past its end (never clipped silently; up to
    :data:`STRETCH_END_TOLERANCE` is rounding) and one shorter than :func:`min_stretch_length`."""
    a, b = float(line.s_start), float(line.s_end)
    name = Path(line.source).name if line.source else "the line"
    length = (f"the line {name} is {(b - a) / 1e3:.3f} km long"
              + (f" ({a / 1e3:.3f} … {b / 1e3:.3f} km)" if a != 0.0 else ""))
    km = f"[{s0 / 1e3:g}, {s1 / 1e3:g}] km"
    if not (math.isfinite(s0) and math.isfinite(s1)):
        return f"stretch {km}: the ends must be finite numbers; {length}"
    if s0 >= s1:
        return f"stretch {km}: needs start < end; {length}"
    if s0 < a - 1e-9:
        return f"stretch {km} starts before the start of the line: {length}"
    if s0 >= b - 1e-9:
        return f"stretch {km} lies beyond the end of the line: {length}"
    if s1 > b + STRETCH_END_TOLERANCE:
        return f"stretch {km} ends past the end of the line (it is not clipped): {length}"
    if min(s1, b) - s0 < min_stretch_length():
        return (f"stretch {km} is shorter than the {min_stretch_length():.0f} m the wagon needs "
                f"on the track; {length}")
    return None


@dataclass
class Route:
    """The stretch as the dynamics runs it: track samples (:meth:`Track.sample` tables) and speed
    profiles (s [m], v [m/s]) for both directions; ``s0``, ``s1`` [m] the stretch asked for,
    ``lead_in`` [m] the straight run before ``s0`` (the forward samples start at ``s0 -
    lead_in``), ``lead_out`` [m] the run past ``s1`` to a straight that the reverse pass starts on
    (its first ``lead_out`` m lie beyond the stretch; its last ``lead_in`` m before it)."""

    forward: dict
    reverse: dict
    speed_forward: tuple
    speed_reverse: tuple
    s0: float
    s1: float
    lead_in: float
    lead_out: float = 0.0


def build_route(line, stretch, ds: float = 0.05) -> Route:
    """The track samples (every ``ds`` [m]) and speed profiles of ``stretch`` (s0, s1) [m] (None:
    the whole line), both directions. Raises :class:`~wagon_model.errors.TrackError` (field
    ``stretch``) for a stretch :func:`stretch_problem` refuses (an end within
    :data:`STRETCH_END_TOLERANCE` past the line end is the end)."""
    s0, s1 = stretch if stretch is not None else (line.s_start, line.s_end)
    reason = stretch_problem(line, s0, s1)
    if reason:
        raise TrackError(reason, "stretch")
    s0, s1 = max(s0, line.s_start), min(s1, line.s_end)
    start = _straight_start(line, s0)
    sub = line.stretch(start, s1)
    fwd = sub.track.sample(ds)
    sp = (np.asarray(sub.speed_s, float), np.asarray(sub.speed_v, float))
    # reverse: from a straight at or past s1 (the lead-out), mirror chainage, negate curvature
    # and superelevation
    end = _straight_end(line, s1)
    if end > s1 + 1e-9:
        sub_r = line.stretch(start, end)
        fwd_r = sub_r.track.sample(ds)
        sp_r = (np.asarray(sub_r.speed_s, float), np.asarray(sub_r.speed_v, float))
    else:
        end, fwd_r, sp_r = s1, fwd, sp
    s = fwd_r["s"]
    s_rev = (s[-1] - s[::-1]) + s[0]
    # the rail inclination runs backwards too (1:20 curves stay 1:20 on the return trip)
    incl = np.asarray(fwd_r["inclination"], float) * np.ones_like(s)
    rev_track = Track.from_samples(s_rev, -fwd_r["curvature"][::-1], -fwd_r["superelevation"][::-1],
                                   inclination=(s_rev, incl[::-1].copy()))
    rev = rev_track.sample(ds)
    sp_rev = ((sp_r[0][-1] - sp_r[0][::-1]) + sp_r[0][0], sp_r[1][::-1])
    return Route(fwd, rev, sp, sp_rev, s0, s1, s0 - start, end - s1)
