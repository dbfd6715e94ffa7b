"""The co-simulation wear loop (paper Fig. 7, §3.2), over traffic cycles and to a stop criterion.

One **step** (iteration) runs one traffic **cycle**: the dynamics of each of its legs with the
current profiles of the eight wheels (through one callable, so this module knows nothing of
Exudyn) → FaStrip + USFD on the recorded samples of each leg
(:func:`wear.accumulate.accumulate_wear`) → the wear depth of the cycle, summed over its legs →
smoothing and step control (the peak depth of a step is Δd, 0.01 mm by default; the step
represents ``k·D_cycle``, D_cycle the distance of the cycle's legs) → profile update → repeat.
Scaling the whole cycle keeps the traffic mix of the cycle (e.g. laden out, empty back, equal
distances); the legs' wear is assumed linear in distance within a step like any one pass.

Legs (:class:`Leg`): a direction ("forward" / "reverse" along the line's chainage) and a label
the caller uses (the load state); ``simulate(profiles, leg)`` returns the samples of the
physical wheels 1L … 4R (it reverses the wheelset order for a reverse leg). ``round_trip`` is the
cycle (forward, reverse) of one load.

Stops, after each step: the mileage target ``mileage`` (a last, shorter step applies exactly the
remaining mileage), with ``stop_at_limit`` the first EN 15313 limit of ``stop_on`` reached by any
wheel (:mod:`wear.limits`; ``mileage`` is then the cap), or ``max_iterations`` steps
(``LoopResult.stop_reason``: "mileage" | "limit" | "max_steps"). A step also ends exactly at each
mileage of ``stops`` (the profiles asked for at chosen mileages).

The depth step is fixed (``step_control = None``) or adaptive (:mod:`wear.step_control`).
A loop can continue from the state of an earlier one (``resume``, e.g. a checkpoint): the same
steps follow as without the interruption.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from railwear.wear.accumulate import WearSettings, accumulate_wear
from railwear.wear.errors import WearError
from railwear.wear.flange import FlangeLimits, flange_measures
from railwear.wear.limits import (LIMIT_NAMES, PROJECTION_WINDOW, first_limit, limit_crossings, limits_reached,
                                  project_limits)
from railwear.wear.measures import reference_depths, reference_points_of
from railwear.wear.samples import ContactSamples
from railwear.wear.step_control import StepControl, next_depth_step, step_change
from railwear.wear.update import DEFAULT_MAX_CURVATURE_CHANGE, DEFAULT_SMOOTHING_PASSES, update_profiles

__all__ = ["Leg", "LoopSettings", "Iteration", "LoopResult", "LoopState", "wear_loop", "STOP_REASONS"]

#: why a loop ended
STOP_REASONS = ("mileage", "limit", "max_steps")


@dataclass(frozen=True)
class Leg:
    """One leg of a traffic cycle: ``direction`` "forward" | "reverse" (along the line's chainage)
    and ``load`` (a label for the caller: "tare" | "laden", or "")."""

    direction: str
    load: str = ""

    def __post_init__(self):
        if self.direction not in ("forward", "reverse"):
            raise WearError("direction", f"must be 'forward' or 'reverse', got {self.direction!r}")

    @property
    def label(self) -> str:
        return f"{self.direction} {self.load}".strip()


@dataclass(frozen=True)
class LoopSettings:
    """Settings of the wear loop (SI): ``mileage`` target (or, with ``stop_at_limit``, cap) [m],
    ``delta_d`` depth step (the first one when adaptive) [m], ``window_fraction`` smoothing window
    as a fraction of the wear band, ``round_trip`` (the cycle forward + reverse), ``legs`` (the
    cycle: :class:`Leg` or direction strings; default one forward leg, or the round trip),
    ``max_iterations`` (steps), ``step_control`` (None: fixed Δd; a
    :class:`wear.step_control.StepControl`: adaptive), ``limits`` (EN 15313, default
    :class:`wear.flange.FlangeLimits`), ``stop_at_limit``, ``stop_on`` (names of
    :data:`wear.limits.LIMIT_NAMES`), ``stops`` (mileages [m] a step ends at),
    ``max_curvature_change`` [1/m] the jagged-profile guard of :func:`wear.update.worn_profile`,
    ``smoothing_passes`` the moving-average passes (:func:`wear.update.smooth_depth`)."""

    mileage: float
    delta_d: float = 1e-5
    window_fraction: float = 0.05
    round_trip: bool = False
    max_iterations: int = 500
    legs: tuple = ()
    step_control: StepControl | None = None
    limits: FlangeLimits | None = None
    stop_at_limit: bool = False
    stop_on: tuple = LIMIT_NAMES
    stops: tuple = ()
    max_curvature_change: float = DEFAULT_MAX_CURVATURE_CHANGE
    smoothing_passes: int = DEFAULT_SMOOTHING_PASSES

    def __post_init__(self):
        for name, lo in (("mileage", 0.0), ("delta_d", 0.0), ("window_fraction", 0.0),
                         ("max_curvature_change", 0.0)):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > lo):
                raise WearError(name, f"must be a finite number > {lo:g}, got {v!r}")
        if not (isinstance(self.smoothing_passes, int) and not isinstance(self.smoothing_passes, bool)
                and self.smoothing_passes >= 1):
            raise WearError("smoothing_passes", f"must be an int >= 1, got {self.smoothing_passes!r}")
        if not (isinstance(self.max_iterations, int) and self.max_iterations >= 1):
            raise WearError("max_iterations", f"must be an int >= 1, got {self.max_iterations!r}")
        legs = tuple(leg if isinstance(leg, Leg) else Leg(str(leg)) for leg in self.legs)
        if legs and self.round_trip:
            raise WearError("legs", "give either legs or round_trip")
        if not legs:
            legs = (Leg("forward"), Leg("reverse")) if self.round_trip else (Leg("forward"),)
        object.__setattr__(self, "legs", legs)
        if self.step_control is not None and not isinstance(self.step_control, StepControl):
            raise WearError("step_control", f"must be a StepControl or None, not {type(self.step_control).__name__}")
        if self.limits is None:
            object.__setattr__(self, "limits", FlangeLimits())
        elif not isinstance(self.limits, FlangeLimits):
            raise WearError("limits", f"must be a FlangeLimits, not {type(self.limits).__name__}")
        bad = [n for n in self.stop_on if n not in LIMIT_NAMES]
        if bad or not self.stop_on:
            raise WearError("stop_on", f"must name limits of {', '.join(LIMIT_NAMES)}, got {self.stop_on!r}")
        stops = tuple(sorted(float(s) for s in self.stops))
        if any(not (math.isfinite(s) and s > 0) for s in stops):
            raise WearError("stops", f"must be mileages > 0 m, got {self.stops!r}")
        object.__setattr__(self, "stops", stops)


@dataclass
class Iteration:
    """One wear-loop step: one traffic cycle (SI)."""

    direction: str                 #: the legs' directions, "+"-joined ("forward", "reverse+forward")
    simulated_distance: float      #: m run in the dynamics (all legs)
    step_distance: float           #: m of mileage this step's wear represents
    mileage: float                 #: m, cumulative after this step
    depth: np.ndarray              #: (8, n) applied wear depth [m]
    area: np.ndarray               #: (8,) applied wear area [m²]
    profiles_dr: np.ndarray        #: (8, n) radius offset of the updated profiles on the grid [m]
    flange: np.ndarray             #: (8, 3) Sh, Sd, qR of the updated profiles [m]
    wall_time: float
    load: str = ""                 #: the legs' loads, "+"-joined
    leg_distance: np.ndarray = field(default_factory=lambda: np.zeros(0))  #: (n_legs,) m per leg
    delta_d: float = math.nan      #: peak depth applied [m] (Δd, or less for a last/shortened step)
    change: float = math.nan       #: c_k, the wear-rate distribution's relative change [-] (NaN: step 1)
    depth_at: np.ndarray = field(default_factory=lambda: np.full((8, 2), np.nan))  #: (8, 2) [m] at DEPTH_POINTS
    conicity: np.ndarray = field(default_factory=lambda: np.full(4, np.nan))       #: (4,) EN 15302 [-]


@dataclass
class LoopState:
    """What the next step needs besides the profiles: the next depth step ``delta_d`` [m], the
    last step's wear-rate distribution ``rate`` (8, n) [m/m] or None, its change ``change`` [-]."""

    delta_d: float
    rate: np.ndarray | None = None
    change: float = math.nan


@dataclass
class LoopResult:
    y: np.ndarray                       #: (n,) profile grid [m]
    initial_dr: np.ndarray              #: (8, n) [m]
    initial_flange: np.ndarray          #: (8, 3) [m]
    iterations: list = field(default_factory=list)
    profiles: tuple = ()
    last_samples: ContactSamples | None = None
    last_run: object = None
    initial_conicity: np.ndarray = field(default_factory=lambda: np.full(4, np.nan))  #: (4,) [-]
    legs: tuple = ()                    #: the cycle's :class:`Leg` s
    limits: FlangeLimits | None = None
    stop_on: tuple = LIMIT_NAMES
    stop_reason: str = ""               #: "" while running, then one of STOP_REASONS
    state: LoopState | None = None
    resumed_from: int = 0               #: steps taken from a resumed state

    @property
    def mileage(self) -> float:
        return self.iterations[-1].mileage if self.iterations else 0.0

    @property
    def total_depth(self) -> np.ndarray:
        """(8, n) summed wear depth [m]."""
        return np.sum([it.depth for it in self.iterations], axis=0)

    @property
    def area(self) -> np.ndarray:
        """(8,) summed wear area [m²]."""
        return np.sum([it.area for it in self.iterations], axis=0)

    @property
    def mileages(self) -> np.ndarray:
        """(k+1,) mileage [m] of the new profile (0) and after each step."""
        return np.array([0.0] + [it.mileage for it in self.iterations])

    @property
    def flange_history(self) -> np.ndarray:
        """(k+1, 8, 3) Sh, Sd, qR [m], new and after each step."""
        return np.stack([self.initial_flange] + [it.flange for it in self.iterations])

    def limit_crossings(self) -> np.ndarray:
        """(8, 4) mileage [m] at which each wheel reaches each limit (NaN: not reached),
        interpolated between steps (:func:`wear.limits.limit_crossings`)."""
        return limit_crossings(self.mileages, self.flange_history, self.limits)

    def projected_limits(self, window_fraction: float = PROJECTION_WINDOW):
        """The limits projected from the trend of the last ``window_fraction`` of the mileage
        (:func:`wear.limits.project_limits`, an extrapolation) and the first of ``stop_on``
        among them: ``(LimitProjection, LimitReached | None)``."""
        p = project_limits(self.mileages, self.flange_history, self.limits, window_fraction)
        return p, first_limit(p.mileage, self.stop_on)


def _measures(profiles):
    out = np.zeros((len(profiles), 3))
    for w, p in enumerate(profiles):
        try:
            m = flange_measures(p)
            out[w] = m.sh, m.sd, m.qr
        except WearError:
            out[w] = np.nan
    return out


def _conicity(conicity, profiles) -> np.ndarray:
    if conicity is None:
        return np.full(4, np.nan)
    return np.asarray(conicity(profiles), dtype=float).reshape(4)


def wear_loop(simulate, profiles, settings: LoopSettings, wear_settings: WearSettings | None = None,
              on_iteration=None, conicity=None, resume=None) -> LoopResult:
    """Run wear steps (module doc) from the 8 new ``profiles`` until a stop.

    ``simulate(profiles, leg) -> (samples: ContactSamples | dict, distance [m], run)`` runs the
    dynamics of one :class:`Leg` with the 8 current profiles and returns samples of the physical
    wheels 1L … 4R. ``profiles``: 8 new :class:`contact.profiles.WheelProfile` (the reference of
    the wear depths). ``on_iteration(LoopResult)`` is called after each step (progress,
    checkpoints; ``stop_reason`` is set when it is the last one). ``conicity(profiles) -> (4,)``:
    the equivalent conicity of the four wheelsets (optional, NaN without). ``resume``: a
    ``(iterations, current profiles, LoopState)`` triple of an earlier loop with the same
    settings, to continue it. An exception raised inside the loop carries the partial
    :class:`LoopResult` as ``.loop``.
    """
    ws = wear_settings or WearSettings()
    profiles = tuple(profiles)
    if len(profiles) != 8:
        raise WearError("profiles", f"8 wheel profiles needed, got {len(profiles)}")
    n, y0, y1 = ws.grid
    grid_y = np.linspace(y0, y1, n)
    new = profiles
    res = LoopResult(grid_y, np.stack([p.dr_at(grid_y) for p in profiles]), _measures(profiles),
                     legs=settings.legs, limits=settings.limits, stop_on=tuple(settings.stop_on))
    points = reference_points_of(new)
    state = LoopState(settings.delta_d)
    if resume is not None:
        iterations, current, state = resume
        current = tuple(current)
        if len(current) != 8 or not isinstance(state, LoopState):
            raise WearError("resume", "needs (iterations, 8 profiles, LoopState)")
        res.iterations = list(iterations)
        res.resumed_from = len(res.iterations)
        profiles = current
    res.profiles = profiles
    res.state = state
    mileage = res.mileage
    target = settings.mileage
    control = settings.step_control
    try:
        res.initial_conicity = _conicity(conicity, new)
        for k in range(len(res.iterations), settings.max_iterations):
            if mileage >= target * (1 - 1e-9):
                res.stop_reason = res.stop_reason or "mileage"
                break
            t0 = time.perf_counter()
            depth, grids, dist, samples = None, None, [], None
            for i_leg, leg in enumerate(settings.legs):
                samples, distance, run = simulate(profiles, leg)
                if not isinstance(samples, ContactSamples):
                    samples = ContactSamples.from_mapping(samples)
                if not (distance > 0):
                    raise WearError("distance", f"the dynamics of the {leg.label} leg ran {distance!r} m")
                wr = accumulate_wear(samples, profiles, ws)
                depth = wr.depth.copy() if depth is None else depth + wr.depth
                grids = wr.grids
                dist.append(float(distance))
                if i_leg < len(settings.legs) - 1:
                    samples = run = None        # one pass's samples alive at a time (issue 15)
                wr = None
            cycle = float(sum(dist))
            if float(np.max(depth)) <= 0.0:
                raise WearError("depth", "the run produced no wear at all (no contact samples in slip?)")
            # the step ends at the target, or at the next chosen mileage, if that comes first
            end = target
            for s in settings.stops:
                if s > mileage * (1 + 1e-12) + 1e-6:
                    end = min(end, s)
                    break
            delta_d = state.delta_d
            # a step that reaches the target ends the run: its update is not run again, so it is
            # applied as the smoothed wear gives it (update_profiles ends_run; a one-pass trip's
            # 0.04 mm layer at the flange tip may exceed the curvature guard that suits 0.01 mm steps)
            upd = update_profiles(profiles, depth, grids, cycle, delta_d, window_fraction=settings.window_fraction,
                                  max_distance=end - mileage, ends_run=end >= target * (1 - 1e-12),
                                  max_curvature_change=settings.max_curvature_change,
                                  smoothing_passes=settings.smoothing_passes)
            rate = upd.depth / upd.step_distance
            change = (step_change(rate, state.rate, "all_wheels" if control is None else control.measure)
                      if state.rate is not None else math.nan)
            nxt = delta_d if control is None else next_depth_step(delta_d, change, state.change, control,
                                                                   settings.delta_d)
            profiles = tuple(upd.profiles)
            mileage += upd.step_distance
            flange = _measures(profiles)
            depth_at = reference_depths(new, profiles, points)
            con = _conicity(conicity, profiles)
            res.iterations.append(Iteration(
                "+".join(leg.direction for leg in settings.legs), cycle, upd.step_distance, mileage,
                upd.depth, upd.area, np.stack([p.dr_at(grid_y) for p in profiles]), flange,
                time.perf_counter() - t0, load="+".join(leg.load for leg in settings.legs),
                leg_distance=np.asarray(dist), delta_d=float(np.max(upd.depth)), change=change,
                depth_at=depth_at, conicity=con))
            state = LoopState(nxt, rate, change)
            res.profiles, res.state = profiles, state
            res.last_samples = samples
            res.last_run = run
            # a step that reaches a limit and the mileage cap at once stopped at the limit
            if settings.stop_at_limit and limits_reached(flange, settings.limits, settings.stop_on).any():
                res.stop_reason = "limit"
            elif mileage >= target * (1 - 1e-9):
                res.stop_reason = "mileage"
            elif k + 1 >= settings.max_iterations:
                res.stop_reason = "max_steps"
            if on_iteration is not None:
                on_iteration(res)
            # drop this pass's samples before the next pass (the caller keeps what it needs in
            # res.last_samples): otherwise two passes' samples are alive at once (issue 15)
            samples = run = upd = depth = None
            if res.stop_reason:
                break
        else:
            res.stop_reason = res.stop_reason or "max_steps"
    except Exception as exc:
        # the partial result (the completed steps) goes with the error: a failed run keeps what
        # it had done (cases.run writes it)
        try:
            exc.loop = res
        except AttributeError:  # pragma: no cover - an exception type without attributes
            pass
        raise
    return res

