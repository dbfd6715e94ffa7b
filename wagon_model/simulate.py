"""Run the wagon over a stretch of line with given wheel profiles: the one function the wear loop
calls (docs/architecture.md: wear/ knows nothing of Exudyn internals).

The contact tables are built for the current profiles of the eight wheels (one table per
wheelset, its left and right wheel may differ), the Exudyn model is assembled and run from the
start of the stretch to its end, and the contact samples are returned in the hand-over format.
"""
from __future__ import annotations

import dataclasses
import hashlib
import logging
import threading
from collections import OrderedDict
from dataclasses import dataclass

import numpy as np

from railwear.wagon_model.errors import DerailmentError, SimulationError
from railwear.wagon_model.model import LIFT_LIMIT, RunResult, WagonModel
from railwear.wagon_model.parameters import SgnssWagon
from railwear.wagon_model.contact_tables import dynamics_table, fit_problem
from railwear.wagon_model.step_schedule import step_zones

_log = logging.getLogger("railwear.wagon_model")

#: the car-body centre starts this far into the stretch (the trailing wheelset is 8 m behind it)
START_OFFSET = 10.0
#: and the run ends this far before the end of the track sample
END_MARGIN = 16.0


@dataclass
class StretchRun:
    """Output of :func:`simulate_stretch`."""

    samples: dict          #: contact samples (wagon_model.model.RunResult.contact_samples)
    distance: float        #: distance travelled by the car body [m]
    result: RunResult      #: the full run (wheelset motion, Y, Q, ...)
    step: float = 0.0      #: the time step of the run [s] (smaller than asked after a retry)
    #: the failed runs before it: (step [s], failure message) each
    retried: tuple = ()
    #: every part the pass ran, in order: (car body s from [m], s to [m], step [s]); a part ends
    #: at a step-zone boundary (``long_step``), at a failure, or at the end of a retry
    parts: tuple = ()


#: contact tables kept for reuse (:func:`contact_table`): 8 wheelsets' worth at two rail
#: inclinations, twice (a sweep worker's next run starts from the same new profiles)
TABLE_CACHE_SIZE = 32
_table_cache: OrderedDict = OrderedDict()
_table_lock = threading.Lock()


def _profile_bytes(h, p) -> None:
    h.update(type(p).__name__.encode())
    h.update(np.ascontiguousarray(p.y, float).tobytes())
    h.update(np.ascontiguousarray(p.dr if hasattr(p, "dr") else p.z, float).tobytes())
    h.update(repr(float(getattr(p, "inclination_rad", 0.0))).encode())


def table_key(wheel_left, rail, wheel_right=None, **options) -> str:
    """Content hash of what a contact table depends on: the profiles' points (not their names or
    objects), the rail inclination and the table options (gauge, flange_back, …)."""
    h = hashlib.sha256()
    for p in (wheel_left, wheel_left if wheel_right is None else wheel_right, rail):
        _profile_bytes(h, p)
    h.update(repr(sorted((k, None if v is None else float(v)) for k, v in options.items())).encode())
    return h.hexdigest()


def contact_table(wheel_left, rail, *, wheel_right=None, **options):
    """:func:`wagon_model.contact_tables.dynamics_table`, reused for profiles whose points did not
    change (content-keyed, the last :data:`TABLE_CACHE_SIZE` tables): the four wheelsets of new
    wheels share one table, and a wheel that did not wear keeps its table between iterations.
    The returned table is shared: treat it as read-only."""
    key = table_key(wheel_left, rail, wheel_right, **options)
    with _table_lock:
        tab = _table_cache.get(key)
        if tab is not None:
            _table_cache.move_to_end(key)
            return tab
    tab = dynamics_table(wheel_left, rail, wheel_right=wheel_right, **options)
    with _table_lock:
        _table_cache[key] = tab
        while len(_table_cache) > TABLE_CACHE_SIZE:
            _table_cache.popitem(last=False)
    return tab


def travel_time(speed_s, speed_v, s0: float, s1: float) -> float:
    """Time [s] to run from ``s0`` to ``s1`` [m] on the speed profile (trapezoidal ∫ ds/v)."""
    s = np.linspace(s0, s1, max(int((s1 - s0) / 0.5) + 2, 2))
    v = np.interp(s, speed_s, speed_v)
    return float(np.trapezoid(1.0 / v, s))


def plateau_values(x: np.ndarray) -> np.ndarray:
    """The distinct values of a piecewise-linear sample on its flat stretches (and its extremes),
    increasing: the rail inclinations of a line with ramps between them."""
    x = np.round(np.asarray(x, float), 9)
    flat = np.zeros(x.size, bool)
    if x.size > 1:
        same = np.diff(x) == 0.0
        flat[:-1] |= same
        flat[1:] |= same
    return np.unique(np.concatenate([x[flat], [x.min(), x.max()]]))


def _eight(wheels) -> list:
    if not isinstance(wheels, (list, tuple)):
        wheels = [wheels] * 8
    if len(wheels) != 8:
        raise SimulationError(f"{len(wheels)} wheel profiles given, 8 needed (1L … 4R)", "wheels")
    return list(wheels)


def stretch_tables(wheels, rail, track_sample: dict, wagon: SgnssWagon, *, gauge: float = 1.435,
                   flange_back: float = 1.360):
    """The contact tables of the four wheelsets for a track sample, through :func:`contact_table`
    (so a second call for the same profiles costs nothing): ``(inclinations, tables)``, with
    ``rail`` one profile (inclinations None, one table per wheelset) or a function tan δ →
    profile (one table per rail inclination of the track's plateaus, per wheelset). Called
    before forking chunk workers, it builds the tables once for all of them."""
    wheels = _eight(wheels)
    s = np.asarray(track_sample["s"], dtype=float)
    # rail: one profile, or a function tan δ -> profile at the inclinations along the track
    if callable(rail):
        incl = plateau_values(np.asarray(track_sample["inclination"], float) * np.ones_like(s))
        rails = [rail(float(t)) for t in incl]
    else:
        incl, rails = None, [rail]
    tables = [[contact_table(wheels[2 * i], r, wheel_right=wheels[2 * i + 1], gauge=gauge,
                             flange_back=flange_back, nominal_radius=wagon.wheel_radius) for r in rails]
              for i in range(4)]
    for i, per_rail in enumerate(tables):
        for tab in per_rail:
            reason = fit_problem(tab)
            if reason:
                raise SimulationError(f"wheelset {i + 1}: {reason}", "gauge")
    if len(rails) == 1:
        incl, tables = None, [t[0] for t in tables]
    return incl, tables


def simulate_stretch(wheels, rail, track_sample: dict, speed, wagon: SgnssWagon, *, irregularities=None,
                     mu: float | None = None, step: float = 5e-3, spectral_radius: float = 0.7,
                     step_halvings: int = 1, sample_every: float = 0.1,
                     long_step: float | None = None, long_step_min_radius: float = 400.0,
                     lift_limit: float = LIFT_LIMIT,
                     gauge: float = 1.435, flange_back: float = 1.360, progress=None,
                     record: str = "all") -> StretchRun:
    """Run the wagon over the whole track sample.

    ``wheels``: 8 :class:`contact.profiles.WheelProfile` (1L, 1R, …, 4R, wheelset 1 leading) or one
    for all; ``rail``: a :class:`contact.profiles.RailProfile`, or a function tan δ → profile: then
    one contact table per rail inclination of the track's plateaus (blended on the ramps between
    them, :class:`wagon_model.model.WagonModel` ``inclinations``); ``track_sample`` from
    :meth:`wagon_model.track.Track.sample`; ``speed``: ``(s [m], v [m/s])`` arrays or a constant
    [m/s]; ``sample_every`` [m] the target distance between contact samples; ``progress(t, s)``
    is called after every step; ``record`` as :meth:`wagon_model.model.WagonModel.run` ("samples":
    only what the wear step needs). The contact tables come from :func:`contact_table` (reused for
    unchanged profiles). The track is elastic if ``wagon.track`` is a
    :class:`wagon_model.parameters.DiscreteTrack`. ``step`` [s] and ``spectral_radius`` [-] are the
    generalized-alpha integrator's; ``lift_limit`` [m] the wheel lift that stops the pass as a
    derailment (:class:`wagon_model.model.WagonModel`). With ``long_step`` [s] the pass runs at that step on the
    straight and gently curved zones (``|R| ≥ long_step_min_radius`` [m] with a margin,
    :func:`wagon_model.step_schedule.step_zones`) and at ``step`` elsewhere; each zone boundary
    continues the run at the other step.

    A run that fails (a :class:`~wagon_model.errors.DerailmentError` or a solver failure) is run
    again at half the step from a state kept 100–200 m before the failure (``CHECKPOINT_EVERY``)
    to ``RETRY_PAST`` m past it, then at the full step again; a failure there too halves the step
    again, up to ``step_halvings`` times: the step-size check of any time integration, applied
    where it is needed. A failure that is gone at half the step was the integrator's (flange
    impacts of worn profiles that 5 ms does not resolve: issue 13). ``StretchRun.retried`` lists
    each retry as (failed step [s], failure, s from [m], s to [m], step used [s]), logged as a
    warning, and ``StretchRun.step`` is the smallest step used. A failure at the smallest step
    stands: it is raised with the samples up to it, the message naming the steps tried.
    """
    if isinstance(step_halvings, bool) or not isinstance(step_halvings, (int, np.integer)) or step_halvings < 0:
        raise SimulationError(f"step_halvings must be an integer ≥ 0, got {step_halvings!r}", "step_halvings")
    wheels = _eight(wheels)
    s = np.asarray(track_sample["s"], dtype=float)
    incl, tables = stretch_tables(wheels, rail, track_sample, wagon, gauge=gauge, flange_back=flange_back)
    if np.isscalar(speed):
        speed = (np.array([s[0], s[-1]]), np.array([float(speed)] * 2))
    sp_s, sp_v = (np.asarray(a, dtype=float) for a in speed)
    s_start = s[0] + START_OFFSET
    s_end = s[-1] - END_MARGIN
    if s_end <= s_start + 1.0:
        raise SimulationError(f"stretch of {s[-1] - s[0]:.1f} m is too short for the wagon "
                              f"(needs > {START_OFFSET + END_MARGIN + 1:.0f} m)", "stretch")
    duration = travel_time(sp_s, sp_v, s_start, s_end)
    v_mean = (s_end - s_start) / duration
    if long_step is not None and not (isinstance(long_step, (int, float)) and 0 < long_step <= 0.05):
        raise SimulationError(f"must be a step in (0, 0.05] s, got {long_step!r}", "long_step")
    zones = step_zones(s, track_sample["curvature"], s_start, s_end, float(step), long_step, long_step_min_radius)
    model = WagonModel(wagon, tables, track_sample, (sp_s, sp_v), irregularities=irregularities,
                       s_start=s_start, mu=mu, step=zones[0][2], spectral_radius=spectral_radius,
                       inclinations=incl, lift_limit=lift_limit)
    h_min = float(step) / 2 ** step_halvings
    # every part of a retried pass writes into the first part's sample buffers (WagonModel.run
    # continue_from), so the pass holds its samples once: `last` is the record so far and
    # `k_next` the sample the next part starts at
    last, k_next, retried, wall, parts = None, 0, [], 0.0, []
    target = zones[0][1]
    try:
        while True:
            s_now = float(model.s_drive[0])
            # the travel time is an upper bound (the speed controller may run slightly fast or
            # slow): the run stops when the car body reaches the target
            budget = 1.2 * travel_time(sp_s, sp_v, s_now, max(target, s_now + 1.0)) + 5.0
            n_every = max(1, int(round(sample_every / (v_mean * model.step))))
            h_part = model.step
            try:
                last = model.run(budget, sample_every=n_every, progress=progress, stop_at_s=target,
                                 record=record, checkpoint_every=CHECKPOINT_EVERY,
                                 continue_from=None if last is None else (last, k_next))
                k_next = last.time.size
                wall += last.wall_time
                parts.append((s_now, float(model.s_drive[0]), h_part))
            except SimulationError as exc:
                res = exc.result
                if res is not None:
                    wall += res.wall_time
                    parts.append((s_now, float(res.s[-1]) if res.s.size else s_now, h_part))
                if (not _retriable(exc) or model.step / 2 < h_min * (1 - 1e-9) or res is None
                        or res.checkpoint is None or len(retried) >= MAX_RETRIES):
                    if retried:
                        earlier = "; ".join(f"at {r[0] * 1e3:g} ms: {r[1]}" for r in retried)
                        exc.reason = f"{exc.reason} at a step of {model.step * 1e3:g} ms ({earlier})"
                        exc.args = (f"{exc.field}: {exc.reason}" if exc.field else exc.reason,)
                    if res is not None:
                        exc.result = dataclasses.replace(res, wall_time=wall)
                    raise
                cp_state, k_next = res.checkpoint
                s_fail = float(res.s[-1]) if res.s.size else s_now
                last = res
                h = model.step
                model.restore_state(cp_state)
                model.step = h / 2
                target = min(s_fail + RETRY_PAST, s_end)
                retried.append((h, str(exc), float(cp_state["s_drive"][0]), target, model.step))
                _log.warning("%s at a step of %g ms; running s = %.0f–%.0f m again at %g ms", exc, h * 1e3,
                             retried[-1][2], target, model.step * 1e3)
                continue
            if target >= s_end:
                break
            # past a failure, or at a zone boundary: the step and the end of the zone the car is in
            model.step, target = _zone_at(zones, float(model.s_drive[0]))
    finally:
        model.close()     # else the model (and its tables) would never be freed (WagonModel.close)
    result = dataclasses.replace(last, wall_time=wall, checkpoint=None)
    return StretchRun(result.contact_samples(), float(result.s[-1] - result.s[0]) if result.s.size else 0.0,
                      result, step=min(r[4] for r in retried) if retried else float(step), retried=tuple(retried),
                      parts=tuple(parts))


#: a run keeps a restart state every this many metres [m]; a failure restarts from the older of
#: the last two, 100–200 m before it
CHECKPOINT_EVERY = 100.0
#: and the stretch from there to this far past the failure [m] runs at half the step
RETRY_PAST = 50.0
#: at most this many retries per pass
MAX_RETRIES = 50


def _zone_at(zones, s_now: float) -> tuple[float, float]:
    """(step [s], zone end [m]) of the zone holding car-body chainage ``s_now`` [m]."""
    for a, b, h in zones:
        if s_now < b:
            return h, b
    return zones[-1][2], zones[-1][1]


def _retriable(exc: SimulationError) -> bool:
    """A failure that a smaller step may remove: a derailment, or the solver's Newton failure
    (not bad input, a saved state that does not fit, or the end of the track)."""
    return isinstance(exc, DerailmentError) or exc.field == "solver"
