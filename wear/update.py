"""Profile update of the wear loop: smoothing, step control and the worn profile (brief §6).

Order used here (documented choice): the simulated depth is first **smoothed** (moving average,
window 5 % of the wear band, odd number of nodes, area conserving, applied twice: see
:func:`smooth_depth`), then **scaled** so that its
peak over all wheels equals the depth step Δd (0.01 mm, paper §3.2) -- smoothing first keeps a
single noisy node from setting the step. The scale factor ``k = Δd / max W`` also scales the
distance: the step represents ``k · D_sim`` of running (wear assumed linear in distance within a
step). Material is then removed **normal to the surface** and the result resampled on the node
grid (1201 nodes over -65 ... +60 mm); the part of the original profile outside the grid (the
flange back, -70 ... -65 mm) is kept unchanged, so the flange back stays fixed.

Guard rails (:class:`WearError`, field "depth"): negative/non-finite depth, a step deeper than
``max_step_depth``, a worn surface that folds over (lateral coordinate no longer increasing:
self-intersecting) and a jagged result (a change of the surface curvature above
``max_curvature_change``).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.interpolate import CubicSpline

from railwear.contact.profiles import DEFAULT_WHEEL_GRID, WheelProfile
from railwear.wear.depth import ProfileGrid, _arr
from railwear.wear.errors import WearError

__all__ = ["DEFAULT_DELTA_D", "StepScale", "ProfileUpdate", "scale_to_step", "smoothing_window",
           "smooth_depth", "surface_curvature", "worn_profile", "update_profiles"]

DEFAULT_DELTA_D = 1.0e-5          #: m, wear-depth step Δd = 0.01 mm [P §3.2]
DEFAULT_WINDOW_FRACTION = 0.05    #: moving-average window / wear-band width [P §3.2]
DEFAULT_SMOOTHING_PASSES = 2      #: moving-average passes (1: the paper's single one) [A, issue 19]
DEFAULT_MAX_CURVATURE_CHANGE = 500.0  #: 1/m, jagged-profile guard (a 2 mm radius) [A]


@dataclass(frozen=True)
class StepScale:
    """Result of :func:`scale_to_step`: ``factor`` k, scaled ``depth`` [m], ``distance`` of the
    step [m] (k x simulated distance)."""

    factor: float
    depth: np.ndarray
    distance: float


def scale_to_step(depth, distance: float, delta_d: float = DEFAULT_DELTA_D) -> StepScale:
    """Scale ``depth`` (n,) or (n_wheels, n) [m], accumulated over ``distance`` [m] of running, so
    that its peak equals ``delta_d`` [m] (default 0.01 mm). Returns the factor, scaled depth and the
    mileage the step represents."""
    if not (isinstance(delta_d, (int, float)) and math.isfinite(delta_d) and delta_d > 0):
        raise WearError("delta_d", f"depth step must be > 0 m, got {delta_d!r}")
    if not (isinstance(distance, (int, float)) and math.isfinite(distance) and distance > 0):
        raise WearError("distance", f"simulated distance must be > 0 m, got {distance!r}")
    d = _arr("depth", depth)
    if np.any(d < 0):
        raise WearError("depth", "wear depth must be >= 0")
    peak = float(d.max()) if d.size else 0.0
    if peak <= 0.0:
        raise WearError("depth", "no wear (peak depth 0): the step length is undefined")
    k = delta_d / peak
    return StepScale(k, d * k, k * float(distance))


def _band_width(d: np.ndarray, y: np.ndarray, threshold: float) -> float:
    peak = d.max()
    if peak <= 0:
        return 0.0
    idx = np.nonzero(d > threshold * peak)[0]
    h = y[1] - y[0]
    return float(y[idx[-1]] - y[idx[0]] + h)


def smoothing_window(depth, y, window_fraction: float = DEFAULT_WINDOW_FRACTION,
                     window: float | None = None, band_threshold: float = 0.01) -> int:
    """Odd number of nodes of the moving average: ``window`` [m] if given, else
    ``window_fraction`` x width of the wear band (nodes whose depth exceeds ``band_threshold`` x
    the peak). Raises :class:`WearError` ("window") if it exceeds the profile grid."""
    y = _arr("y", y, 1)
    d = _arr("depth", depth, 1)
    h = float(y[1] - y[0])
    if window is not None:
        if not (isinstance(window, (int, float)) and math.isfinite(window) and window >= 0):
            raise WearError("window", f"must be a length >= 0 m, got {window!r}")
        width = float(window)
    else:
        if not (isinstance(window_fraction, (int, float)) and math.isfinite(window_fraction)
                and 0 <= window_fraction):
            raise WearError("window_fraction", f"must be >= 0, got {window_fraction!r}")
        width = window_fraction * _band_width(d, y, band_threshold)
    nodes = int(round(width / h))
    if nodes % 2 == 0:
        nodes += 1
    if nodes > y.size:
        raise WearError("window", f"smoothing window of {nodes} nodes ({width * 1e3:.2f} mm) is "
                                  f"larger than the profile grid ({y.size} nodes, "
                                  f"{(y[-1] - y[0]) * 1e3:.2f} mm)")
    return max(nodes, 1)


def smooth_depth(depth, grid: ProfileGrid, window_fraction: float = DEFAULT_WINDOW_FRACTION,
                 window: float | None = None, band_threshold: float = 0.01,
                 passes: int = DEFAULT_SMOOTHING_PASSES) -> np.ndarray:
    """Moving-average smoothing of the wear depth (n,) or (n_wheels, n) [m] on ``grid``.

    The window (odd, in nodes) is ``window_fraction`` (5 %) of each wheel's wear band, or the
    fixed length ``window`` [m]. The average is taken of the removed area per node ``W dσ`` and
    divided back by ``dσ``, so the wear area ∫ W dσ is conserved (exactly, unless the window
    reaches the grid ends).

    ``passes`` times, with the same window (default 2: a triangular kernel; 1 is the paper's
    single moving average, §3.2). Why twice: a wear band with sharp edges (a flange contact that
    stays at one lateral position) smoothed once keeps kinks at the ends of its ramps (a second
    difference of peak/n, n the window in nodes; twice: peak/n²), and 34 such steps roughened a
    worn flange root into several contact points a few µm apart; in the issue 19 proxy that wheel
    lost contact over 22 % of a curve and derailed at 231 km, while the same steps smoothed twice
    ran it without a retry."""
    if not isinstance(grid, ProfileGrid):
        raise WearError("grid", f"must be a ProfileGrid, not {type(grid).__name__}")
    if not (isinstance(passes, int) and not isinstance(passes, bool) and passes >= 1):
        raise WearError("passes", f"must be an int >= 1, got {passes!r}")
    d = _arr("depth", depth)
    if d.shape[-1] != grid.n or d.ndim not in (1, 2):
        raise WearError("depth", f"must be (n,) or (n_wheels, n) with n = {grid.n}, got {d.shape}")
    if np.any(d < 0):
        raise WearError("depth", "wear depth must be >= 0")
    rows = d.reshape(-1, grid.n)
    out = np.empty_like(rows)
    for r, row in enumerate(rows):
        nodes = smoothing_window(row, grid.y, window_fraction, window, band_threshold)
        if nodes <= 1 or row.max() <= 0:
            out[r] = row
            continue
        area = row * grid.dsigma
        box = np.full(nodes, 1.0 / nodes)
        for _ in range(passes):
            area = np.convolve(area, box, mode="same")
        out[r] = area / grid.dsigma
    return out.reshape(d.shape)


def surface_curvature(dr, h: float) -> np.ndarray:
    """Curvature κ = r''/(1 + r'²)^(3/2) [1/m] of the profile curve ``dr`` (n,) [m] sampled every
    ``h`` [m], at the n - 2 inner nodes (central differences). It is the curvature of the surface
    in the profile plane, the one the Hertz contact takes (brief §3), not the second derivative
    of the height: on the flange face (slope 2.75) the two differ by a factor of 25."""
    d1 = (dr[2:] - dr[:-2]) / (2.0 * h)
    d2 = (dr[2:] - 2.0 * dr[1:-1] + dr[:-2]) / (h * h)
    return d2 / (1.0 + d1 * d1) ** 1.5


def worn_profile(profile: WheelProfile, depth, grid: ProfileGrid | None = None, *,
                 name: str | None = None, max_step_depth: float = 0.5e-3,
                 max_curvature_change: float = DEFAULT_MAX_CURVATURE_CHANGE) -> WheelProfile:
    """Remove the wear ``depth`` (n,) [m, normal to the surface, on ``grid``] from ``profile``.

    Each node (y, dr) moves by ``-W n`` with the outward normal ``n = (-dr', 1)/√(1+dr'²)``, i.e.
    ``(Δy, Δdr) = W (dr', -1)/√(1+dr'²) = W (-sin δ, -cos δ)`` with δ = atan(-dr'); the moved
    points are interpolated (cubic) back onto the grid nodes; the original points outside the
    grid (flange back) are kept. Raises :class:`WearError` ("depth") if the depth is negative,
    non-finite or deeper than ``max_step_depth`` [m], if the worn surface folds over
    (self-intersecting) or if the wear changes the surface curvature (:func:`surface_curvature`)
    anywhere by more than ``max_curvature_change`` [1/m] (jagged: a radius of 2 mm by default)."""
    if not isinstance(profile, WheelProfile):
        raise WearError("profile", f"must be a WheelProfile, not {type(profile).__name__}")
    grid = grid or ProfileGrid.for_profile(profile, *DEFAULT_WHEEL_GRID)
    W = _arr("depth", depth, 1)
    if W.shape[0] != grid.n:
        raise WearError("depth", f"must have {grid.n} nodes (the grid), got {W.shape[0]}")
    if np.any(W < 0):
        i = int(np.argmax(W < 0))
        raise WearError("depth", f"negative wear depth {W[i]:.3g} m at y = {grid.y[i] * 1e3:.3f} mm")
    if W.max() > max_step_depth:
        raise WearError("depth", f"peak {W.max() * 1e3:.4f} mm exceeds the {max_step_depth * 1e3:.3f} mm "
                                 "allowed in one update step (reduce delta_d)")
    y = grid.y
    h = float(y[1] - y[0])
    dr = profile.dr_at(y)
    t = profile.slope_at(y)
    inv = 1.0 / np.sqrt(1.0 + t * t)
    y_new = y + W * t * inv
    dr_new = dr - W * inv
    dy = np.diff(y_new)
    if np.any(dy <= 0.0):
        i = int(np.argmax(dy <= 0.0))
        raise WearError("depth", f"the worn surface folds over (self-intersecting) near "
                                 f"y = {y[i] * 1e3:.3f} mm: the depth varies too fast for the local "
                                 "surface curvature")
    dr_grid = CubicSpline(y_new, dr_new, bc_type="natural", extrapolate=True)(y)
    curv = np.abs(surface_curvature(dr_grid, h) - surface_curvature(dr, h))
    if curv.size and curv.max() > max_curvature_change:
        i = int(np.argmax(curv)) + 1
        raise WearError("depth", f"the worn profile is jagged near y = {y[i] * 1e3:.3f} mm "
                                 f"(curvature change {curv.max():.3g} 1/m > {max_curvature_change:g}); "
                                 "smooth the depth or reduce delta_d")
    y_lo, y_hi = float(y[0]), float(y[-1])
    keep_lo = profile.y < y_lo - 1e-9
    keep_hi = profile.y > y_hi + 1e-9
    y_all = np.concatenate([profile.y[keep_lo], y, profile.y[keep_hi]])
    dr_all = np.concatenate([profile.dr[keep_lo], dr_grid, profile.dr[keep_hi]])
    return WheelProfile(y_all, dr_all, name or profile.name, profile.source)


@dataclass(frozen=True, eq=False)
class ProfileUpdate:
    """One wear-loop update: the new ``profiles`` (one per wheel), the applied ``depth``
    (n_wheels, n) [m], the ``step_distance`` it represents [m], the scale ``factor`` and the
    applied wear ``area`` per wheel [m²]."""

    profiles: tuple
    depth: np.ndarray
    step_distance: float
    factor: float
    area: np.ndarray


def update_profiles(profiles, depth, grids, distance: float, delta_d: float = DEFAULT_DELTA_D,
                    window_fraction: float = DEFAULT_WINDOW_FRACTION, window: float | None = None,
                    max_distance: float | None = None, ends_run: bool = False,
                    smoothing_passes: int = DEFAULT_SMOOTHING_PASSES, **worn_kw) -> ProfileUpdate:
    """Smooth, scale to the depth step and apply the wear to each wheel.

    ``profiles`` one :class:`WheelProfile` per wheel, ``depth`` (n_wheels, n) [m] simulated over
    ``distance`` [m], ``grids`` their :class:`ProfileGrid` objects (e.g. ``WearResult.grids``).
    ``max_distance`` [m]: the longest mileage the step may represent (the rest of the run); a step
    of peak ``delta_d`` that would represent more is shortened to it, peak
    ``delta_d · max_distance / D_step`` (the worn profiles are built once, for the step applied).
    ``ends_run``: ``max_distance`` is the rest of the run, so a step cut to it is the run's last;
    its profiles are not run again and are not held to the curvature guard (which protects the
    next dynamics pass's contact geometry). ``smoothing_passes`` as :func:`smooth_depth`
    ``passes``; ``worn_kw`` go to :func:`worn_profile`."""
    profiles = list(profiles)
    grids = list(grids)
    d = _arr("depth", depth, 2)
    if not (len(profiles) == len(grids) == d.shape[0]):
        raise WearError("profiles", f"need one profile and grid per depth row ({d.shape[0]}), got "
                                    f"{len(profiles)} profiles and {len(grids)} grids")
    sm = np.stack([smooth_depth(d[w], grids[w], window_fraction, window, passes=smoothing_passes)
                   for w in range(d.shape[0])])
    step = scale_to_step(sm, distance, delta_d)
    if max_distance is not None:
        if not (isinstance(max_distance, (int, float)) and math.isfinite(max_distance) and max_distance > 0):
            raise WearError("max_distance", f"must be a distance > 0 m, got {max_distance!r}")
        if step.distance >= max_distance * (1 - 1e-12):
            if step.distance > max_distance:
                step = scale_to_step(sm, distance, delta_d * max_distance / step.distance)
            if ends_run:
                worn_kw = {**worn_kw, "max_curvature_change": math.inf}
    new = tuple(worn_profile(p, step.depth[w], grids[w], **worn_kw) for w, p in enumerate(profiles))
    area = np.array([step.depth[w] @ grids[w].dsigma for w in range(d.shape[0])])
    return ProfileUpdate(new, step.depth, step.distance, step.factor, area)
