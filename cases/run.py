"""``railwear run``: a case file → wheel wear, with the worn profiles fed back (paper Fig. 7).

Thin orchestration: builds the wheel and rail profiles, the line (stretch, direction), the wagon
and the irregularities from a validated :class:`cases.config.Case`, runs
:func:`wear.loop.wear_loop` with :func:`wagon_model.simulate.simulate_stretch` as the dynamics,
and writes the HDF5 result (complete or marked failed), the summary and the figures.

Reverse running (the return trip of a shuttle that is not turned, paper §4.2): the stretch is run
backwards (:func:`wagon_model.route.build_route`) with the wagon leading with wheelset 4, its right
wheels on the left; its samples are mapped back to the physical wheels
(:func:`wear.samples.flip_reverse_pass`).

Traffic cycles (issue 19): a wear step runs every leg of ``case.traffic.legs`` (direction along the
line file's chainage, load state) with a wagon of the leg's load state, and the 8 profiles carry
over from leg to leg and step to step. After every step but the last the loop's state goes to a
checkpoint (:mod:`cases.checkpoint`) from which an interrupted run resumes; per step the result
has Sh, Sd, qR, the wear depth at the rolling circle and the flange point, and the equivalent
conicity of the four wheelsets (EN 15302 at ŷ = 3 mm, on the case's rail at 1:40 when it follows
the line, and the nominal gauge).
"""
from __future__ import annotations

import math
import time
from pathlib import Path

import numpy as np

from railwear.cases.line import load_line
from railwear.cases.results import WHEEL_NAMES, ResultSummary, write_result
from railwear.contact.profile_io import load_profile
from railwear.contact.profiles import rail_by_name, s1002_scaled, wheel_by_name
from railwear.wagon_model.route import build_route, stretch_problem


#: half-range [m] of the solved-roll contact table the equivalent conicity is read from (EN 15302,
#: ŷ = 3 mm: its turning points, with room for the zero crossing of a worn pair)
CONICITY_TABLE_Y_MAX = 12e-3

# ----------------------------------------------------------------------------------------------
# building blocks
# ----------------------------------------------------------------------------------------------

def wear_method(contact_method: str) -> tuple[str, str]:
    """``[contact] method`` -> (WearSettings.method, WearSettings.bound): 'fastrip' and 'fastsim'
    use the elliptic Hertz traction bound, 'fastsim-parabolic' is FASTSIM with Kalker's parabolic
    bound (the most accurate frictional power on the public CONTACT sweep, p90 5 % vs 24 % for
    FaStrip; see ContactSection.method)."""
    if contact_method == "fastsim-parabolic":
        return "fastsim", "parabolic"
    return contact_method, "elliptic"


def wheel_profiles(case) -> list:
    """The 8 initial wheel profiles (1L … 4R) of the case."""
    w = case.wheel
    base = load_profile(w.file, "wheel") if w.file is not None else s1002_scaled(w.a)
    out = [base] * 8
    for name, spec in (w.per_wheel or {}).items():
        i = WHEEL_NAMES.index(name)
        p = Path(str(spec))
        out[i] = load_profile(p, "wheel") if p.suffix.lower() in (".prw", ".csv", ".txt", ".dat") else wheel_by_name(str(spec))
    return out


def rail_profile(case, tan_inclination: float | None = None):
    """The case's rail: the measured file as it is, or the named profile at the case's
    inclination; for ``inclination = "line"`` at ``tan_inclination`` (default 1:40 [P §2.1])."""
    r = case.rail
    if r.file is not None:
        return load_profile(r.file, "rail")
    if r.inclination == "line":
        return rail_by_name(r.profile, 1.0 / 40.0 if tan_inclination is None else float(tan_inclination))
    return rail_by_name(r.profile, r.inclination)


def rail_source(case):
    """What :func:`wagon_model.simulate.simulate_stretch` takes as the rail: one profile, or for
    a named rail following the line's inclination a function tan δ → profile."""
    if case.rail.file is None and case.rail.inclination == "line":
        return lambda tan_d: rail_profile(case, tan_d)
    return rail_profile(case)


def wagon(case, load: str | None = None):
    """The case's :class:`wagon_model.parameters.SgnssWagon`, with the load state ``load`` (a
    traffic leg's) or ``case.vehicle.load``."""
    from dataclasses import fields

    from railwear.wagon_model.parameters import CentrePivot, DiscreteTrack, PrimarySuspension, SgnssWagon, SideBearer

    prim = PrimarySuspension(k_outer=case.vehicle.k_outer, k_total=case.vehicle.k_outer + case.vehicle.k_inner,
                             **(case.vehicle.primary_overrides or {}))
    allowed = {f.name for f in fields(SgnssWagon)}
    extra = {k: v for k, v in (case.vehicle.wagon_overrides or {}).items() if k in allowed}
    if case.track.model == "discrete":      # one 3-DOF sleeper under each wheelset (paper §2.2)
        extra.setdefault("track", DiscreteTrack())
    sb = SideBearer(**(case.vehicle.side_bearer_overrides or {}))
    cp = CentrePivot(**(case.vehicle.centre_pivot_overrides or {}))
    return SgnssWagon(load or case.vehicle.load, primary=prim, side_bearer=sb, centre_pivot=cp,
                      wheel_rail_friction=case.contact.mu, **extra)


def conicity_rail(case):
    """The rail of the conicity over mileage: the case's rail, at 1:40 [P §2.1] when it follows
    the line."""
    return rail_profile(case, 1.0 / 40.0)


def loop_settings(case, mileage: float):
    """The :class:`wear.loop.LoopSettings` of a case whose cycle target (or cap) is ``mileage`` [m]."""
    from railwear.wear.flange import FlangeLimits
    from railwear.wear.loop import Leg, LoopSettings
    from railwear.wear.step_control import StepControl

    we = case.wear
    lim = we.limits
    control = (StepControl(delta_d_max=we.step_max, growth=we.step_growth, tolerance=we.step_change_tolerance,
                           measure=we.step_change_measure)
               if we.step_control == "adaptive" else None)
    return LoopSettings(mileage=mileage, delta_d=we.step, window_fraction=we.smoothing_fraction,
                        smoothing_passes=we.smoothing_passes,
                        legs=tuple(Leg(d, load) for d, load in case.traffic.legs), max_iterations=we.max_steps,
                        step_control=control,
                        limits=FlangeLimits(sh_max=lim.sh_max, sd_min=lim.sd_min, sd_max=lim.sd_max,
                                            qr_min=lim.qr_min),
                        stop_at_limit=we.until == "reprofile", stop_on=tuple(lim.stop_on),
                        stops=tuple(m for m in case.output.profiles_at if m < mileage))


# ----------------------------------------------------------------------------------------------
class PassProgress:
    """Progress of the wear loop's dynamics passes: ``update(s)`` (from the model's post-step
    hook) advances a tqdm ``bar`` (None: no bar) in km of the current pass, at most every
    ``every`` [m], and calls ``callback(iteration, direction, km, km_total)`` at the same moments.
    The description shows the iteration (and the expected number once a wear step is known), the
    postfix the mileage so far."""

    def __init__(self, name: str, mileage: float, bar=None, callback=None, every: float = 10.0,
                 open_ended: bool = False):
        """``open_ended``: the run stops at a limit, ``mileage`` is only its cap (no expected
        number of iterations is shown)."""
        self.name, self.mileage, self.bar, self.callback, self.every = name, mileage, bar, callback, every
        self.open_ended = open_ended
        self.iteration, self.expected, self.direction = 0, None, "forward"
        self.done = 0.0                     # mileage after the last finished iteration [m]
        self.s_first, self.length, self._last = 0.0, 1.0, -math.inf

    def start_pass(self, iteration: int, direction: str, s_first: float, s_last: float, leg: str = "") -> None:
        """A pass starts: ``direction`` of the leg, ``leg`` the text shown for it (default the
        direction; a cycle of several legs: e.g. "reverse laden 1/2")."""
        self.iteration, self.direction = iteration, direction
        self.s_first, self.length, self._last = s_first, max(s_last - s_first, 1e-9), -math.inf
        if self.bar is not None:
            it = f"it {iteration}" + (f"/{self.expected}" if self.expected else "")
            self.bar.reset(total=round(self.length / 1e3, 3))
            self.bar.set_description_str(f"{self.name} {it} {leg or direction}", refresh=False)
            self.bar.set_postfix_str(self._mileage_text(self.done), refresh=False)
            self.bar.refresh()
        self.update(s_first)

    def update(self, s: float) -> None:
        d = min(max(s - self.s_first, 0.0), self.length)
        if d - self._last < self.every and d < self.length:
            return
        self._last = d
        if self.bar is not None:
            self.bar.n = round(d / 1e3, 3)
            self.bar.refresh()
        if self.callback is not None:
            self.callback(self.iteration, self.direction, float(d / 1e3), float(self.length / 1e3))

    def end_iteration(self, mileage: float, step_distance: float) -> None:
        """After an iteration: the mileage reached and the expected number of iterations."""
        self.done = mileage
        remaining = max(self.mileage - mileage, 0.0)
        if not self.open_ended:
            self.expected = self.iteration + (math.ceil(remaining / step_distance - 1e-9) if step_distance > 0 else 0)
        if self.bar is not None:
            self.bar.set_postfix_str(self._mileage_text(mileage))

    def _mileage_text(self, mileage: float) -> str:
        if self.open_ended:
            return f"mileage {mileage / 1e3:.2f} km (to the first limit)"
        return f"mileage {mileage / 1e3:.2f}/{self.mileage / 1e3:.2f} km"


def _thin_copy(samples, thin: int):
    """Every ``thin``-th sample as a compact copy (what :func:`cases.results.write_result` writes
    with ``thin``: ``dt`` × thin), so the full samples of an iteration can be freed."""
    from dataclasses import fields

    from railwear.wear.samples import ContactSamples

    kw = {}
    for fl in fields(samples):
        v = getattr(samples, fl.name)
        kw[fl.name] = None if v is None else np.array(v[::thin])
    kw["dt"] = kw["dt"] * thin
    return ContactSamples(**kw)


def _keep_range(keep: np.ndarray):
    """``keep`` (bool) as a slice if its True entries are one contiguous run, else ``keep``."""
    idx = np.flatnonzero(keep)
    if idx.size == 0:
        return slice(0, 0)
    if idx[-1] - idx[0] + 1 == idx.size:
        return slice(int(idx[0]), int(idx[-1]) + 1)
    return keep


def run_case(case, out_dir=None, stretch=None, quiet: bool = False, fail_after=None,
             progress=None, workers: int = 1, stretch_key: str = "stretch", resume: bool = True) -> ResultSummary:
    """Run a case; returns the summary. Writes ``<out>/<case>.h5`` (complete or failed) and, if
    enabled, the figures.

    Before anything is created or simulated, the inputs are checked (line file, the stretch
    against the line's length, profiles, wagon) and the output folder for writability: bad input
    raises a :class:`railwear.errors.RailwearError` (one line; ``ConfigError`` at
    ``stretch_key`` for a bad ``stretch``, at ``line.stretch_km`` for the case's own) and no
    folder is made. Ctrl-C (KeyboardInterrupt) ends the run without a result file.

    ``stretch`` (s0, s1) [m] overrides the case's stretch; ``fail_after``
    (tests) raises inside the loop after that many iterations to exercise the failure path;
    ``progress(iteration, direction, km, km_total)`` is called as each dynamics pass advances
    (every 10 m; the bar, unless ``quiet``, shows the same). ``workers`` > 1 splits each dynamics
    pass into that many chunks run on forked worker processes (:mod:`wagon_model.chunks`: each
    chunk starts 100 m early, on straight track where there is one, and that lead-in is
    discarded). ``resume``: continue from the run's checkpoint (:mod:`cases.checkpoint`) when
    there is one of this case, stretch and ``workers`` (else the run starts from the beginning);
    False starts afresh."""
    import logging

    from railwear.cases.checkpoint import checkpoint_path, read_checkpoint, remove_checkpoint, write_checkpoint
    from railwear.contact.conicity import table_conicity
    from railwear.contact.creep_law import creep_table
    from railwear.contact.errors import ContactError, ProfileError
    from railwear.wagon_model.chunks import select_rows
    from railwear.wagon_model.errors import WagonModelError
    from railwear.wagon_model.irregularities import TrackIrregularities
    from railwear.wagon_model.simulate import contact_table, simulate_stretch
    from railwear.wear.accumulate import WearSettings
    from railwear.wear.depth import WearModel
    from railwear.wear.errors import WearError
    from railwear.wear.loop import wear_loop
    from railwear.wear.samples import flip_reverse_pass

    from railwear._atomic import check_writable
    from railwear.cases.config import ConfigError
    from railwear.errors import OutputError, RailwearError, UserInputError

    log = logging.getLogger("railwear.run")

    t_start = time.perf_counter()
    out = Path(out_dir) if out_dir is not None else Path(case.output.folder)
    result_file = out / f"{case.name}.h5"
    # the inputs first: nothing is created for a case that is then refused
    line = load_line(case.line.file, v_stop_kmh=case.line.v_stop * 3.6)
    span = stretch if stretch is not None else case.line.stretch
    if span is not None:
        reason = stretch_problem(line, *span)
        if reason:
            raise ConfigError(case.source, stretch_key if stretch is not None else "line.stretch_km", reason)
    route = build_route(line, span)
    stretch_len = route.s1 - route.s0
    profiles0 = wheel_profiles(case)
    rail = rail_source(case)
    wagons = {load: wagon(case, load) for load in [case.vehicle.load, *(lg[1] for lg in case.traffic.legs)]}
    wg = wagons[case.vehicle.load]
    rail_c = conicity_rail(case)
    irr = None if case.track.irregularity == "none" else TrackIrregularities(case.track.irregularity, case.track.seed)
    # then the outputs, before the (long) simulation: a result that cannot be written is refused now
    check_writable(result_file, what="output file")
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise OutputError(f"output folder {out}: {exc.strerror or exc}") from None
    creep_table(wg.poisson_ratio)
    n_legs = len(case.traffic.legs)
    if case.wear.until == "reprofile":
        mileage = case.wear.max_mileage
    elif case.wear.mileage is not None:
        mileage = case.wear.mileage
    else:
        mileage = (case.wear.trips or 1) * n_legs * stretch_len
    settings = loop_settings(case, mileage)
    law = "usfd" if case.wear.law.startswith("usfd") else "archard"
    model = WearModel(law=law)
    if case.wear.law == "usfd-continuous":
        from railwear.wear.laws import UsfdParams
        model = WearModel(law="usfd", usfd=UsfdParams(variant="continuous"))
    wmethod, wbound = wear_method(case.contact.method)
    wsettings = WearSettings(model=model, method=wmethod, bound=wbound,
                             cells=tuple(case.contact.grid), sampling=case.wear.sampling,
                             sampling_tolerance=case.wear.sampling_tolerance,
                             sampling_y_tolerance=case.wear.sampling_y_tolerance,
                             sampling_spacing=case.wear.sampling_spacing)
    bar = None
    if not quiet:
        from tqdm import tqdm
        bar = tqdm(total=round(stretch_len / 1e3, 3), unit="km", desc=f"{case.name}", dynamic_ncols=True,
                   bar_format="{desc}: {percentage:3.0f}%|{bar}| km {n:.2f}/{total:.2f} "
                              "[{elapsed}<{remaining}]{postfix}")
    pp = PassProgress(case.name, mileage, bar, progress, open_ended=case.wear.until == "reprofile")
    state = {"iteration": 0, "thinned": None, "retried": [], "leg": 0, "wall_before": 0.0}
    thin = case.output.thin_samples
    cp_path = checkpoint_path(out, case.name)
    resumed = None
    if resume and case.output.checkpoint:
        resumed, why = read_checkpoint(cp_path, case, span, workers)
        if resumed is not None and len(resumed.iterations) >= case.wear.max_steps:
            # the checkpoint a max_steps stop kept: starting afresh would overwrite it
            raise UserInputError(f"{cp_path}: the checkpoint has {len(resumed.iterations)} steps "
                                 f"({resumed.iterations[-1].mileage / 1e3:.1f} km), the case's max_steps is "
                                 f"{case.wear.max_steps}: raise wear.max_steps to go on, or --no-resume to start afresh")
        if resumed is not None and resumed.iterations[-1].mileage >= mileage * (1 - 1e-9):
            why = (f"its {len(resumed.iterations)} steps ({resumed.iterations[-1].mileage / 1e3:.1f} km) reach the "
                   f"case's target ({mileage / 1e3:.1f} km) already")
            resumed = None
        if resumed is not None:
            state["iteration"] = len(resumed.iterations)
            state["retried"] = list(resumed.retried)
            state["wall_before"] = resumed.wall_time_s
            pp.done = resumed.iterations[-1].mileage
            log.info("resuming %s from its checkpoint: step %d, %.1f km", case.name, len(resumed.iterations),
                     pp.done / 1e3)
        elif cp_path.exists():
            log.warning("not resuming %s: %s; starting from the beginning", case.name, why)

    def conicity(profiles):
        out_c = np.full(4, np.nan)
        for i in range(4):
            try:
                # EN 15302: the rolling-radius difference of the wheelset at its solved roll, over
                # ±12 mm (the 3 mm amplitude's turning points; a solved-roll table costs 6× a
                # zero-roll one per node)
                tab = contact_table(profiles[2 * i], rail_c, wheel_right=profiles[2 * i + 1], gauge=case.track.gauge,
                                    flange_back=case.track.flange_back, nominal_radius=wg.wheel_radius, roll=None,
                                    y_max=CONICITY_TABLE_Y_MAX)
                out_c[i] = table_conicity(tab)
            except (RailwearError, ValueError):     # a worn pair without a table or a turning point
                pass
        return out_c

    def simulate(profiles, leg):
        direction = leg.direction
        fwd = direction == "forward"
        wg_leg = wagons[leg.load or case.vehicle.load]
        i_leg = state["leg"] % n_legs
        state["leg"] += 1
        track = route.forward if fwd else route.reverse
        speed = route.speed_forward if fwd else route.speed_reverse
        sim_profiles = list(profiles) if fwd else list(profiles)[::-1]
        # the pass as the bar shows it: the requested stretch (the lead-in counts as 0 km)
        s_first = track["s"][0] + (route.lead_in if fwd else route.lead_out)
        s_last = track["s"][-1] - (0.0 if fwd else route.lead_in)
        pp.start_pass(state["iteration"] + 1, direction, s_first, s_last,
                      leg=(f"{leg.label} {i_leg + 1}/{n_legs}" if n_legs > 1 else direction))

        def on_step(t, s):
            pp.update(s)

        kw = dict(irregularities=irr, mu=case.contact.mu, step=case.solver.step,
                  spectral_radius=case.solver.spectral_radius, step_halvings=case.solver.step_halvings,
                  long_step=case.solver.long_step, long_step_min_radius=case.solver.long_step_min_radius,
                  lift_limit=case.solver.lift_limit,
                  sample_every=case.output.sample_every, gauge=case.track.gauge,
                  flange_back=case.track.flange_back, progress=on_step, record="samples")
        if workers > 1:
            from railwear.wagon_model.chunks import simulate_stretch_chunked

            runr = simulate_stretch_chunked(sim_profiles, rail, track, speed, wg_leg, workers=workers, **kw)
        else:
            runr = simulate_stretch(sim_profiles, rail, track, speed, wg_leg, **kw)
        pp.update(s_last)
        for h, message, s_from, s_to, h_used in runr.retried:
            # "forward" as before for a one-leg cycle; a cycle's legs by direction and load
            what = leg.label if n_legs > 1 else direction
            state["retried"].append(f"iteration {state['iteration'] + 1} {what}: {message} at "
                                    f"{h * 1e3:g} ms; s = {s_from:.0f}–{s_to:.0f} m ran again at {h_used * 1e3:g} ms")
        samples = runr.samples
        del runr            # the run's record: only the samples are kept (views of its fields)
        # the lead-in before the requested stretch does not count (one contiguous range of
        # samples: a slice, so no copy)
        # (a reverse pass also drops its lead-in past the stretch's end)
        keep = (samples["s"] >= (track["s"][0] + route.lead_in) if fwd else
                (samples["s"] <= track["s"][-1] - route.lead_in) & (samples["s"] >= track["s"][0] + route.lead_out))
        sel = _keep_range(keep)
        samples = select_rows(samples, sel, keep.size)
        distance = float(np.sum(samples["speed"] * samples["dt"]))
        if not fwd:
            samples = flip_reverse_pass(samples)
        return samples, distance, None

    def on_iteration(res):
        state["iteration"] += 1
        it = res.iterations[-1]
        pp.end_iteration(res.mileage, it.step_distance)
        # keep only the thinned samples the result file takes: the full ones of this iteration
        # are freed before the next pass (memory flat in the number of iterations)
        if res.last_samples is not None and thin > 1:
            res.last_samples = state["thinned"] = _thin_copy(res.last_samples, thin)
        if case.output.checkpoint and res.stop_reason in ("", "max_steps"):
            # the state after this step (not after the last one: the result file follows), so
            # that an interrupted run resumes here; a run stopped by max_steps keeps its
            # checkpoint, to go on with a higher max_steps
            try:
                write_checkpoint(cp_path, case_name=case.name, case_toml=case.to_toml(), stretch=span,
                                 workers=workers, loop=res, retried=state["retried"],
                                 wall_time_s=state["wall_before"] + time.perf_counter() - t_start)
            except OSError as exc:      # a full disk: the run goes on without a checkpoint
                log.warning("cannot write the checkpoint %s (%s): an interruption now loses the steps "
                            "since the last one", cp_path, exc.strerror or exc)
        if fail_after is not None and state["iteration"] >= fail_after:
            raise WearError("test", f"injected failure after iteration {state['iteration']}")

    status, reason, loop, history = "complete", "", None, None
    try:
        loop = wear_loop(simulate, profiles0, settings, wsettings, on_iteration=on_iteration, conicity=conicity,
                         resume=None if resumed is None else resumed.resume())
    except (WagonModelError, WearError, ContactError, ProfileError) as exc:   # the physics failed: a failed result
        status, reason = "failed", f"{type(exc).__name__}: {exc}"
        loop = getattr(exc, "loop", None)
        history = getattr(exc, "result", None)     # the dynamics up to the failure
    finally:
        if bar is not None:
            bar.close()
    wall = state["wall_before"] + time.perf_counter() - t_start
    longterm = {"until": case.wear.until, "mileage_target_m": float(mileage),
                "legs": [f"{d} {load}" for d, load in case.traffic.legs],
                "profiles_at_m": [float(m) for m in case.output.profiles_at],
                "step_control": case.wear.step_control}
    try:
        write_result(result_file, case_name=case.name, case_toml=case.to_toml(), status=status, reason=reason,
                     loop=loop, stretch=(route.s0, route.s1), seed=case.track.seed, wall_time=wall,
                     thin=thin, samples_thinned=loop is not None and loop.last_samples is state["thinned"],
                     history=history, retried=state["retried"], longterm=longterm)
    except OSError as exc:      # the folder went away or filled up during the run
        raise OutputError(f"output file {result_file}: cannot write the {status} run's result: "
                          f"{exc.strerror or ' '.join(str(exc).split())}") from None
    if status == "complete" and loop.stop_reason != "max_steps":
        remove_checkpoint(cp_path)
    areas = {}
    total = 0.0
    if loop is not None and loop.iterations:
        a = loop.area * 1e6
        areas = {n: float(v) for n, v in zip(WHEEL_NAMES, a)}
        total = float(a.sum())
    summary = ResultSummary(status, reason, case.name, total, areas, (loop.mileage if loop else 0.0) / 1e3, wall,
                            str(result_file), len(loop.iterations) if loop else 0,
                            retried_passes=list(state["retried"]))
    summary.add_longterm(loop, until=case.wear.until, cap_km=mileage / 1e3)
    if summary.stop_reason == "max_steps" and status == "complete":
        log.warning("%s stopped after max_steps = %d wear steps at %.1f km, before its %s", case.name,
                    case.wear.max_steps, summary.mileage_km,
                    "first limit" if case.wear.until == "reprofile" else f"mileage of {mileage / 1e3:.1f} km")
    if case.output.figures and loop is not None and loop.iterations:
        summary.figures = plot_result(result_file, out, line=line)
    return summary


def plot_result(result_file, out_dir, line=None) -> list[str]:
    """Figures of a result file: wear depth of the 8 wheels (paper Fig. 10), original vs worn
    profile of the most worn wheel (Fig. 14), the EN 15313 measures, wear depths and conicity
    over mileage (``<stem>_measures.png``, files with them), the profiles at the chosen mileages
    (Fig. 14b, ``<stem>_profiles_at.png``, when ``[output] profiles_at_km`` were reached), and the
    line (Fig. 3) when ``line`` is given. A foreign, newer or damaged file is a one-line
    :class:`railwear.hdf5.ResultFileError`."""
    from railwear import hdf5 as rh5
    from railwear.contact.profiles import WheelProfile
    from railwear.wear.limits import limits_from_values
    from railwear.wear.report import plot_measures, plot_profiles, plot_profiles_at, plot_wear_depth

    out_dir = Path(out_dir)
    stem = Path(result_file).stem
    files = []
    # reading, and checking what was read, inside reading(): damage is blamed on the file
    with rh5.reading(result_file, kind="run") as f:
        if "summary" not in f or "depth" not in f["summary"]:
            return files
        y = f["y"][()]
        depth = f["summary/depth"][()]
        dr0 = f["initial/dr"][()]
        dr1 = f["summary/final_dr"][()]
        mileage = float(f.attrs["mileage_m"]) / 1e3
        name = str(f.attrs["case_name"])
        if depth.shape != (len(WHEEL_NAMES), y.size) or dr0.shape != depth.shape or dr1.shape != depth.shape:
            raise ValueError(f"summary/depth {depth.shape}, initial/dr {dr0.shape}, summary/final_dr "
                             f"{dr1.shape}: expected (8, {y.size})")
        if not (np.all(np.isfinite(depth)) and np.isfinite(mileage)):
            raise ValueError("summary/depth or mileage_m is not finite")
        w = int(np.argmax(depth.max(axis=1)))
        original = WheelProfile(y, dr0[w], "original")
        worn = WheelProfile(y, dr1[w], f"worn {WHEEL_NAMES[w]}")
        longterm = None
        if "limits" in f:       # files of issue 19 on
            it = f["iterations"]
            mileage_k = np.concatenate([[0.0], it["mileage_m"][()]])
            flange = np.concatenate([f["initial/flange"][()][None], it["flange"][()]])
            depth_at = np.concatenate([np.zeros((1, *it["depth_at"].shape[1:])), it["depth_at"][()]])
            con = np.concatenate([f["initial/conicity"][()][None], it["conicity"][()]])
            limits = limits_from_values(f["limits/value_m"][()])
            stop_on = tuple(rh5.strings(f["limits/stop_on"]))
            at_m = f["output_profiles/mileage_m"][()]
            at_it = f["output_profiles/iteration"][()]
            dr_k, depth_k = it["dr"], it["depth"]
            worn_at = {float(m): dr_k[int(j) - 1] for m, j in zip(at_m, at_it)}
            depth_at_m = {float(m): depth_k[:int(j)].sum(axis=0) for m, j in zip(at_m, at_it)}
            longterm = (mileage_k, flange, depth_at, con, limits, worn_at, depth_at_m)
    p = out_dir / f"{stem}_wear_depth.png"
    plot_wear_depth(y, depth, p, title=f"{name}: wear depth after {mileage:.2f} km")
    files.append(str(p))
    p = out_dir / f"{stem}_profiles.png"
    plot_profiles(original, worn, p, title=f"{name}: wheel {WHEEL_NAMES[w]} after {mileage:.2f} km")
    files.append(str(p))
    if longterm is not None:
        mileage_k, flange, depth_at, con, limits, worn_at, depth_at_m = longterm
        p = out_dir / f"{stem}_measures.png"
        plot_measures(mileage_k, flange, depth_at, con, limits, p,
                      title=f"{name}: EN 15313 measures over {mileage:.1f} km (limits [A])", project=True,
                      stop_on=stop_on)
        files.append(str(p))
        if worn_at:
            p = out_dir / f"{stem}_profiles_at.png"
            plot_profiles_at(y, dr0, worn_at, depth_at_m, p, title=f"{name}: profiles at "
                             + ", ".join(f"{m / 1e3:g}" for m in worn_at) + " km (mean of the 8 wheels)")
            files.append(str(p))
    if line is not None:
        from railwear.cases.line import plot_line
        p = out_dir / f"{stem}_line.png"
        plot_line(line, p)
        files.append(str(p))
    return files
