"""The co-simulation wear loop (paper Fig. 7, §3.2).

Per iteration: run the dynamics over the stretch with the current profiles of the eight wheels
(through one callable, so this module knows nothing of Exudyn) → FaStrip + USFD on the recorded
samples (:func:`wear.accumulate.accumulate_wear`) → wear depth per wheel → smoothing and step
control (the peak depth of a step is Δd = 0.01 mm by default; the step represents the mileage
``k·D_sim``) → profile update → repeat until the mileage target. When the remaining mileage is
shorter than a full step, the last step applies exactly the remaining mileage.

Round trip (paper §4.2: the wagon is not turned at the end stations): with ``round_trip`` the
iterations alternate the running direction; the callable receives the direction and returns
samples for the physical wheels.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from railwear.wear.accumulate import WearSettings, accumulate_wear
from railwear.wear.errors import WearError
from railwear.wear.flange import flange_measures
from railwear.wear.samples import ContactSamples
from railwear.wear.update import update_profiles


@dataclass(frozen=True)
class LoopSettings:
    """Settings of the wear loop (SI): ``mileage`` target [m], ``delta_d`` depth step [m],
    ``window_fraction`` smoothing window as a fraction of the wear band, ``round_trip``,
    ``max_iterations``."""

    mileage: float
    delta_d: float = 1e-5
    window_fraction: float = 0.05
    round_trip: bool = False
    max_iterations: int = 500

    def __post_init__(self):
        for name, lo in (("mileage", 0.0), ("delta_d", 0.0), ("window_fraction", 0.0)):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > lo):
                raise WearError(name, f"must be a finite number > {lo:g}, got {v!r}")
        if not (isinstance(self.max_iterations, int) and self.max_iterations >= 1):
            raise WearError("max_iterations", f"must be an int >= 1, got {self.max_iterations!r}")


@dataclass
class Iteration:
    """One wear-loop iteration (SI)."""

    direction: str
    simulated_distance: float      #: m run in the dynamics
    step_distance: float           #: m of mileage this iteration's wear represents
    mileage: float                 #: m, cumulative after this iteration
    depth: np.ndarray              #: (8, n) applied wear depth [m]
    area: np.ndarray               #: (8,) applied wear area [m²]
    profiles_dr: np.ndarray        #: (8, n) radius offset of the updated profiles on the grid [m]
    flange: np.ndarray             #: (8, 3) Sh, Sd, qR of the updated profiles [m]
    wall_time: float


@dataclass
class LoopResult:
    y: np.ndarray                       #: (n,) profile grid [m]
    initial_dr: np.ndarray              #: (8, n) [m]
    initial_flange: np.ndarray          #: (8, 3) [m]
    iterations: list = field(default_factory=list)
    profiles: tuple = ()
    last_samples: ContactSamples | None = None
    last_run: object = None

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


def _measures(profiles):
    out = np.zeros((len(profiles), 3))
    for w, p in enumerate(profiles):
        try:
            m = flange_measures(p)
            out[w] = m.sh, m.sd, m.qr
        except WearError:
            out[w] = np.nan
    return out


def wear_loop(simulate, profiles, settings: LoopSettings, wear_settings: WearSettings | None = None,
              on_iteration=None) -> LoopResult:
    """Alternate dynamics and wear until ``settings.mileage``.

    ``simulate(profiles, direction) -> (samples: ContactSamples | dict, distance [m], run)`` runs the
    dynamics with the 8 current profiles ("forward" or "reverse") and returns samples of the
    physical wheels 1L … 4R. ``profiles``: 8 initial :class:`contact.profiles.WheelProfile`.
    ``on_iteration(LoopResult)`` is called after each iteration (progress, checkpoints).
    An exception raised inside the loop carries the partial :class:`LoopResult` as ``.loop``.
    """
    ws = wear_settings or WearSettings()
    profiles = tuple(profiles)
    if len(profiles) != 8:
        raise WearError("profiles", f"8 wheel profiles needed, got {len(profiles)}")
    n, y0, y1 = ws.grid
    grid_y = np.linspace(y0, y1, n)
    res = LoopResult(grid_y, np.stack([p.dr_at(grid_y) for p in profiles]), _measures(profiles))
    res.profiles = profiles
    mileage = 0.0
    try:
        for k in range(settings.max_iterations):
            if mileage >= settings.mileage * (1 - 1e-9):
                break
            t0 = time.perf_counter()
            direction = "reverse" if (settings.round_trip and k % 2 == 1) else "forward"
            samples, distance, run = simulate(profiles, direction)
            if not isinstance(samples, ContactSamples):
                samples = ContactSamples.from_mapping(samples)
            if not (distance > 0):
                raise WearError("distance", f"the dynamics ran {distance!r} m")
            wr = accumulate_wear(samples, profiles, ws)
            remaining = settings.mileage - mileage
            if float(np.max(wr.depth)) <= 0.0:
                raise WearError("depth", "the run produced no wear at all (no contact samples in slip?)")
            upd = update_profiles(profiles, wr.depth, wr.grids, distance, settings.delta_d,
                                  window_fraction=settings.window_fraction)
            if upd.step_distance > remaining:
                # the last step: apply exactly the remaining mileage
                upd = update_profiles(profiles, wr.depth, wr.grids, distance,
                                      settings.delta_d * remaining / upd.step_distance,
                                      window_fraction=settings.window_fraction)
            profiles = tuple(upd.profiles)
            mileage += upd.step_distance
            res.iterations.append(Iteration(direction, distance, upd.step_distance, mileage, upd.depth, upd.area,
                                            np.stack([p.dr_at(grid_y) for p in profiles]), _measures(profiles),
                                            time.perf_counter() - t0))
            res.profiles = profiles
            res.last_samples = samples
            res.last_run = run
            if on_iteration is not None:
                on_iteration(res)
            # drop this pass's samples before the next pass (the caller keeps what it needs in
            # res.last_samples): otherwise two passes' samples are alive at once (issue 15)
            samples = run = wr = upd = None
    except Exception as exc:
        # the partial result (the completed iterations) goes with the error: a failed run
        # keeps what it had done (cases.run writes it)
        try:
            exc.loop = res
        except AttributeError:  # pragma: no cover - an exception type without attributes
            pass
        raise
    return res
