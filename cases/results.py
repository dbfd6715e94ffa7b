"""Result files of ``railwear run``: one HDF5 file per run, never half-written.

The file follows the convention of :mod:`railwear.hdf5` (root attributes ``format``,
``format_version``, ``kind = "run"``, ``created`` (UTC), ``railwear_version``; coordinates as
dimension scales). Layout (format_version 1, SI, units as ``unit`` attributes)::

    /                    attrs: status ("complete" | "failed"), reason, case_name, seed,
                         wall_time_s, mileage_m, stretch_m (s0, s1), n_iterations,
                         exudyn_version, numpy_version
    case_toml            the case echo (string)
    wheel      (8,)      scale: 1L 1R … 4R
    flange_measure (3,)  scale: Sh Sd qR
    y          (n,)      scale: profile grid [m]
    initial/dr      (wheel, y)  [m]     initial/flange (wheel, flange_measure) [m]
    iterations/iteration (k,)   scale: 1 … k
    iterations/depth, dr (iteration, wheel, y) [m]; area (iteration, wheel) [m²];
               flange (iteration, wheel, flange_measure) [m]; direction (iteration) str;
               simulated_distance_m, step_distance_m, mileage_m, wall_time_s (iteration)
    summary/wear_area_m2 (wheel) [m²], depth (wheel, y) total [m], final_dr (wheel, y) [m]

    long-term wear (issue 19; absent in files of earlier versions):
    /                    attrs: stop_reason ("mileage" | "limit" | "max_steps"), until
                         ("mileage" | "reprofile"), mileage_target_m (target or cap),
                         step_control, resumed_from_step (0: not resumed)
    legs (leg)           scale: the traffic cycle's legs ("reverse laden", …)
    depth_point (2,)     scale: rolling_circle flange (wear.measures)
    wheelset (4,)        scale: 1 … 4
    limit (4,)           scale: Sh_max Sd_min Sd_max qR_min (wear.limits)
    initial/conicity (wheelset) [-]
    iterations/load (iteration) str; delta_d_m (iteration) [m] the peak depth applied;
               change (iteration) [-] the wear-rate distribution's change (NaN at step 1);
               leg_distance_m (iteration, legs) [m]; depth_at (iteration, wheel, depth_point) [m]
               wear depth normal to the new profile at the rolling circle and the Sd point;
               conicity (iteration, wheelset) [-] EN 15302 at 3 mm
    limits/value_m (limit) [m]; mileage_m (wheel, limit) [m] when each wheel reached each
               limit, interpolated between steps (NaN: not reached); stop_on (str); attrs
               source, first_mileage_m (NaN: none), first_wheel, first_limit ("" : none)
    output_profiles/mileage_m, iteration (one entry per [output] profiles_at_km mileage reached):
               the mileage [m] and the iteration whose profiles (iterations/dr) they are
    samples/             the contact samples of the last iteration (of its last traffic leg), thinned (wear.samples
                         layout; time (sample) is a scale, wheel and samples/patch attached)
    history/             failed runs only: the dynamics of the failed iteration up to the
                         failure — time (scale) [s], s [m], speed [m/s], drive_force [N],
                         Y, Q [N] and wheel_lift [m] (time, wheel), wheelset_y [m] and
                         wheelset_yaw [rad] (time, wheelset), record (time, wheel, slot,
                         record_field) with the wheel–rail element's record (wagon_model
                         REC_NAMES); attrs status, message, iteration (0-based), mu

``y`` … ``summary`` are absent when the run failed before its profiles were set up, ``summary``
when no iteration completed. The file is written under a temporary name in the target folder and
renamed when complete (:func:`cases.atomic.atomic_output`), so an interrupted run leaves no partial
result. Read it with :func:`railwear.open_result`.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import h5py
import numpy as np

from railwear import hdf5 as rh5
from railwear.cases.atomic import atomic_output
from railwear.hdf5 import WHEEL_NAMES

FLANGE_MEASURES = ("Sh", "Sd", "qR")


def _versions() -> dict:
    import exudyn
    import numpy

    return {"exudyn_version": exudyn.__version__, "numpy_version": numpy.__version__}


def write_result(path, *, case_name: str, case_toml: str, status: str, reason: str = "", loop=None,
                 stretch=(0.0, 0.0), seed: int = 0, wall_time: float = 0.0, thin: int = 10,
                 history=None, samples_thinned: bool = False, retried=(), longterm: dict | None = None) -> Path:
    """Write the result file atomically; ``loop`` is a :class:`wear.loop.LoopResult` (complete or
    the partial one of a failed run) or None; ``history`` the :class:`wagon_model.model.RunResult`
    of a failed iteration up to the failure (``err.result``) or None; ``retried`` one line per
    dynamics pass that failed and was run again at half the step (``retried_passes``);
    ``longterm`` the run's ``until``, ``mileage_target_m``, ``step_control`` and
    ``profiles_at_m`` (the mileages asked for)."""
    path = Path(path)
    with atomic_output(path) as tmp:
        with rh5.create(tmp, "run") as f:
            f.attrs.update(_versions())
            f.attrs["status"] = status
            f.attrs["reason"] = reason
            f.attrs["case_name"] = case_name
            f.attrs["seed"] = int(seed)
            f.attrs["wall_time_s"] = float(wall_time)
            f.attrs["stretch_m"] = np.asarray(stretch, dtype=float)
            f.attrs["mileage_m"] = float(loop.mileage) if loop is not None else 0.0
            f.attrs["n_iterations"] = len(loop.iterations) if loop is not None else 0
            f.create_dataset("case_toml", data=case_toml, dtype=rh5.STR)
            f.create_dataset("retried_passes", data=np.array(list(retried), dtype=object), dtype=rh5.STR)
            wheel = rh5.scale(f, "wheel", WHEEL_NAMES)
            fm = rh5.scale(f, "flange_measure", FLANGE_MEASURES)
            lt = longterm or {}
            f.attrs["until"] = str(lt.get("until", "mileage"))
            f.attrs["mileage_target_m"] = float(lt.get("mileage_target_m", np.nan))
            f.attrs["step_control"] = str(lt.get("step_control", "fixed"))
            f.attrs["stop_reason"] = str(getattr(loop, "stop_reason", "") or "") if loop is not None else ""
            f.attrs["resumed_from_step"] = int(getattr(loop, "resumed_from", 0)) if loop is not None else 0
            if loop is not None:
                _write_loop(f, loop, wheel, fm, thin, samples_thinned)
                _write_longterm(f, loop, wheel, lt.get("profiles_at_m", ()))
            if history is not None:
                _write_history(f.create_group("history"), history, wheel,
                               len(loop.iterations) if loop is not None else 0)
    return path


def _write_loop(f, loop, wheel, fm, thin: int, samples_thinned: bool = False) -> None:
    y = rh5.scale(f, "y", loop.y, unit="m")
    g = f.create_group("initial")
    rh5.dataset(g, "dr", loop.initial_dr, (wheel, y), unit="m", compress=True)
    rh5.dataset(g, "flange", loop.initial_flange, (wheel, fm), unit="m")
    its = loop.iterations
    k, n = len(its), loop.y.size
    gi = f.create_group("iterations")
    it = rh5.scale(gi, "iteration", np.arange(1, k + 1, dtype=np.int64))

    def stack(name, shape):
        return np.stack([getattr(i, name) for i in its]) if its else np.zeros((0, *shape))

    rh5.dataset(gi, "depth", stack("depth", (8, n)), (it, wheel, y), unit="m", compress=True)
    rh5.dataset(gi, "dr", stack("profiles_dr", (8, n)), (it, wheel, y), unit="m", compress=True)
    rh5.dataset(gi, "area", stack("area", (8,)), (it, wheel), unit="m2")
    rh5.dataset(gi, "flange", stack("flange", (8, 3)), (it, wheel, fm), unit="m")
    d = gi.create_dataset("direction", data=np.asarray([i.direction for i in its], dtype=object), dtype=rh5.STR)
    rh5.attach(d, it)
    for name, attr in (("simulated_distance_m", "simulated_distance"), ("step_distance_m", "step_distance"),
                       ("mileage_m", "mileage"), ("wall_time_s", "wall_time")):
        rh5.dataset(gi, name, np.asarray([getattr(i, attr) for i in its], dtype=float), (it,),
                    unit="s" if name.endswith("_s") else "m")
    if its:
        s = f.create_group("summary")
        rh5.dataset(s, "wear_area_m2", loop.area, (wheel,), unit="m2")
        rh5.dataset(s, "depth", loop.total_depth, (wheel, y), unit="m", compress=True)
        rh5.dataset(s, "final_dr", its[-1].profiles_dr, (wheel, y), unit="m", compress=True)
    if loop.last_samples is not None:
        # ``samples_thinned``: the caller thinned them already (by ``thin``; the runner does, to keep
        # its memory flat)
        smp = loop.last_samples if (thin <= 1 or samples_thinned) else _thinned(loop.last_samples, thin)
        gs = f.create_group("samples")
        smp.write_hdf5(gs)
        gs.attrs["thin"] = int(max(thin, 1))
        gs.attrs["iteration"] = k
        _attach_sample_scales(gs, wheel)


def _write_longterm(f, loop, wheel, profiles_at=()) -> None:
    """The long-term datasets of the layout (module doc): legs, measures per step, limits."""
    from railwear.wear.limits import LIMIT_NAMES, first_limit
    from railwear.wear.measures import DEPTH_POINTS

    its = loop.iterations
    gi, gin = f["iterations"], f["initial"]
    it = gi["iteration"]
    k = len(its)
    legs = rh5.scale(f, "legs", [leg.label for leg in loop.legs] or ["forward"])
    dp = rh5.scale(f, "depth_point", DEPTH_POINTS)
    ws = rh5.scale(f, "wheelset", np.arange(1, 5, dtype=np.int64))
    lim = rh5.scale(f, "limit", LIMIT_NAMES)
    rh5.dataset(gin, "conicity", np.asarray(loop.initial_conicity, float), (ws,), unit="1")
    d = gi.create_dataset("load", data=np.asarray([i.load for i in its], dtype=object), dtype=rh5.STR)
    rh5.attach(d, it)
    rh5.dataset(gi, "delta_d_m", np.asarray([i.delta_d for i in its], float), (it,), unit="m")
    rh5.dataset(gi, "change", np.asarray([i.change for i in its], float), (it,), unit="1")
    n_legs = legs.shape[0]

    def stack(name, shape):
        rows = [np.asarray(getattr(i, name), float) for i in its]
        return np.stack(rows) if rows and all(r.shape == shape for r in rows) else np.full((k, *shape), np.nan)

    rh5.dataset(gi, "leg_distance_m", stack("leg_distance", (n_legs,)), (it, legs), unit="m")
    rh5.dataset(gi, "depth_at", stack("depth_at", (8, 2)), (it, wheel, dp), unit="m")
    rh5.dataset(gi, "conicity", stack("conicity", (4,)), (it, ws), unit="1")
    g = f.create_group("limits")
    L = loop.limits
    rh5.dataset(g, "value_m", np.array([L.sh_max, L.sd_min, L.sd_max, L.qr_min]), (lim,), unit="m")
    cross = loop.limit_crossings()
    rh5.dataset(g, "mileage_m", cross, (wheel, lim), unit="m",
                method="linear interpolation between the step mileages around the crossing")
    g.create_dataset("stop_on", data=np.asarray(list(loop.stop_on), dtype=object), dtype=rh5.STR)
    g.attrs["source"] = str(L.assumption)
    first = first_limit(cross, loop.stop_on)
    g.attrs["first_mileage_m"] = first.mileage if first else np.nan
    g.attrs["first_wheel"] = WHEEL_NAMES[first.wheel] if first else ""
    g.attrs["first_limit"] = first.limit if first else ""
    mileage = np.array([i.mileage for i in its])
    at, at_it = [], []
    for m in profiles_at:
        j = np.nonzero(np.abs(mileage - m) <= 1e-6 * max(m, 1.0))[0]
        if j.size:
            at.append(float(m))
            at_it.append(int(j[0]) + 1)
    go = f.create_group("output_profiles")
    go.create_dataset("mileage_m", data=np.asarray(at, float)).attrs["unit"] = "m"
    go.create_dataset("iteration", data=np.asarray(at_it, dtype=np.int64))


def _attach_sample_scales(gs, wheel) -> None:
    """Dimension scales on the contact samples: time (when recorded), wheel, patch slot."""
    n_patch = gs["valid"].shape[2]
    patch = rh5.scale(gs, "patch", np.arange(n_patch, dtype=np.int64))
    t = None
    if "time" in gs:
        gs["time"].make_scale("time")
        t = gs["time"]
    for name, ds in gs.items():
        if name in ("time", "patch") or not isinstance(ds, h5py.Dataset):
            continue
        rh5.attach(ds, t, wheel if ds.ndim >= 2 else None, patch if ds.ndim >= 3 else None)


def _write_history(g, run, wheel, iteration: int) -> None:
    """The failed iteration's dynamics up to the failure (a wagon_model RunResult)."""
    from railwear.wagon_model.wheel_rail import REC_NAMES

    g.attrs["status"] = str(getattr(run, "status", "failed"))
    g.attrs["message"] = str(getattr(run, "message", ""))
    g.attrs["iteration"] = int(iteration)
    g.attrs["mu"] = float(getattr(run, "mu", np.nan))
    g.attrs["wall_time_s"] = float(getattr(run, "wall_time", 0.0))
    g.attrs["wheel_order"] = ("as simulated, leading wheelset first (for a reverse-running iteration "
                              "the simulated 1L is the physical 4R and lateral signs flip)")
    t = rh5.scale(g, "time", run.time, unit="s")
    ws = rh5.scale(g, "wheelset", np.arange(1, 5, dtype=np.int64))
    full = getattr(run, "record", None) is not None     # record="samples" runs keep Y, Q, lift only
    rh5.dataset(g, "s", run.s, (t,), unit="m")
    rh5.dataset(g, "speed", run.speed, (t,), unit="m/s")
    rh5.dataset(g, "drive_force", run.drive_force, (t,), unit="N")
    rh5.dataset(g, "Y", run.Y, (t, wheel), unit="N", compress=True)
    rh5.dataset(g, "Q", run.Q, (t, wheel), unit="N", compress=True)
    rh5.dataset(g, "wheel_lift", run.wheel_lift, (t, wheel), unit="m", compress=True)
    rh5.dataset(g, "wheelset_y", run.wheelset_y, (t, ws), unit="m", compress=True)
    rh5.dataset(g, "wheelset_yaw", run.wheelset_yaw, (t, ws), unit="rad", compress=True)
    if full:
        slot = rh5.scale(g, "slot", np.arange(np.shape(run.record)[2], dtype=np.int64))
        rf = rh5.scale(g, "record_field", REC_NAMES)
        rh5.dataset(g, "record", run.record, (t, wheel, slot, rf), unit="SI (per record_field)", compress=True)
    if getattr(run, "sleeper", None) is not None:
        dof = rh5.scale(g, "sleeper_dof", ("lateral", "vertical", "roll"))
        rh5.dataset(g, "sleeper", run.sleeper, (t, ws, dof), unit="m, m, rad", compress=True)


def _thinned(samples, thin: int):
    from dataclasses import fields

    from railwear.wear.samples import ContactSamples

    kw = {fl.name: (getattr(samples, fl.name)[::thin] if getattr(samples, fl.name) is not None else None)
          for fl in fields(samples)}
    kw["dt"] = kw["dt"] * thin
    return ContactSamples(**kw)


@dataclass
class ResultSummary:
    status: str
    reason: str
    case_name: str
    total_wear_area_mm2: float
    wear_area_mm2: dict
    mileage_km: float
    wall_time_s: float
    result_file: str
    n_iterations: int
    figures: list = field(default_factory=list)
    #: dynamics passes run again at half the step after a failure (Metadata.retried_passes)
    retried_passes: list = field(default_factory=list)
    #: long-term wear (issue 19): why the loop stopped, the stop criterion, the first EN 15313
    #: limit of the wheels (mileage [km], NaN when none was reached; limit name; wheel), the
    #: mileage each limit was reached by the first wheel [km] (NaN: not reached), the cap [km]
    stop_reason: str = ""
    until: str = "mileage"
    reprofile_km: float = math.nan
    first_limit: str = ""
    first_limit_wheel: str = ""
    limit_km: dict = field(default_factory=dict)
    cap_km: float = math.nan
    #: a run that reached no limit: the first one projected from its trend (wear.limits.project_limits;
    #: an extrapolation): mileage [km] (NaN: none), limit, wheel
    projected_km: float = math.nan
    projected_limit: str = ""
    projected_wheel: str = ""

    def add_longterm(self, loop, until: str = "mileage", cap_km: float = math.nan) -> None:
        """Fill the long-term fields from a :class:`wear.loop.LoopResult` (None: nothing)."""
        from railwear.wear.limits import LIMIT_NAMES, first_limit

        self.until, self.cap_km = until, float(cap_km)
        if loop is None:
            return
        self.stop_reason = loop.stop_reason or ""
        cross = loop.limit_crossings()
        first = first_limit(cross, loop.stop_on)
        self._set_limits(cross, first, LIMIT_NAMES)
        if first is None:           # project_limits gives none with fewer than 4 steps in its window
            self._set_projection(loop.projected_limits()[1])

    def _set_projection(self, proj) -> None:
        if proj is not None:
            self.projected_km = proj.mileage / 1e3
            self.projected_limit, self.projected_wheel = proj.limit, WHEEL_NAMES[proj.wheel]

    def _set_limits(self, cross, first, names) -> None:
        with np.errstate(all="ignore"):
            self.limit_km = {n: (float(np.nanmin(cross[:, j])) / 1e3 if np.isfinite(cross[:, j]).any() else math.nan)
                             for j, n in enumerate(names)}
        if first is not None:
            self.reprofile_km = first.mileage / 1e3
            self.first_limit, self.first_limit_wheel = first.limit, WHEEL_NAMES[first.wheel]

    def as_dict(self) -> dict:
        def num(v):
            return None if v is None or not math.isfinite(v) else float(v)

        return {"status": self.status, "reason": self.reason, "case": self.case_name,
                "total_wear_area_mm2": self.total_wear_area_mm2, "wear_area_mm2": self.wear_area_mm2,
                "mileage_km": self.mileage_km, "wall_time_s": self.wall_time_s,
                "result_file": self.result_file, "iterations": self.n_iterations, "figures": self.figures,
                "retried_passes": self.retried_passes, "stop_reason": self.stop_reason, "until": self.until,
                "reprofile_km": num(self.reprofile_km), "first_limit": self.first_limit or None,
                "first_limit_wheel": self.first_limit_wheel or None,
                "limit_km": {k: num(v) for k, v in self.limit_km.items()},
                "projected_km": num(self.projected_km), "projected_limit": self.projected_limit or None,
                "projected_wheel": self.projected_wheel or None}

    def lines(self) -> list[str]:
        out = [f"case {self.case_name}: {self.status}" + (f" ({self.reason})" if self.reason else ""),
               f"  mileage {self.mileage_km:.3f} km in {self.n_iterations} wear iteration(s), "
               f"wall time {self.wall_time_s:.1f} s"
               + {"limit": ", stopped at the first EN 15313 limit",
                  "max_steps": ", STOPPED at max_steps (before its target)"}.get(self.stop_reason, "")]
        if self.wear_area_mm2:
            out.append("  wear area [mm²]  " + "  ".join(f"{k} {v:.4f}" for k, v in self.wear_area_mm2.items()))
            out.append(f"  total wear area {self.total_wear_area_mm2:.4f} mm² (8 wheels)")
        if math.isfinite(self.reprofile_km):
            out.append(f"  first EN 15313 limit [A]: {self.first_limit} on wheel {self.first_limit_wheel} at "
                       f"{self.reprofile_km:.1f} km (interpolated between wear steps)")
        elif self.until == "reprofile" and self.status == "complete":
            out.append(f"  none of the stop_on EN 15313 limits reached within {self.mileage_km:.1f} km")
        if math.isfinite(self.projected_km):
            out.append(f"  projected from the trend of the last half of the mileage (an extrapolation): "
                       f"{self.projected_limit} on wheel {self.projected_wheel} at about {self.projected_km:.0f} km")
        reached = {k: v for k, v in self.limit_km.items() if math.isfinite(v)}
        if len(reached) > 1 or (reached and not math.isfinite(self.reprofile_km)):
            out.append("  limits reached [km]  " + "  ".join(f"{k} {v:.1f}" for k, v in reached.items()))
        for line in self.retried_passes:
            out.append(f"  retried at half the step: {line}")
        out.append(f"  result: {self.result_file}")
        for fig in self.figures:
            out.append(f"  figure: {fig}")
        return out


def read_summary(path) -> ResultSummary:
    """Summary of an existing result file (``railwear show``); refuses foreign, newer and damaged
    files (:class:`railwear.hdf5.ResultFileError`, one line)."""
    path = Path(path)
    with rh5.reading(path, kind="run") as f:   # damage anywhere in the file: one line
        areas = {}
        total = 0.0
        n_it = int(f.attrs.get("n_iterations", 0))
        if "summary" in f and "wear_area_m2" in f["summary"]:
            a = f["summary/wear_area_m2"][()] * 1e6
            areas = {n: float(v) for n, v in zip(rh5.strings(f["wheel"]), a)}
            total = float(a.sum())
        retried = rh5.strings(f["retried_passes"]) if "retried_passes" in f else []
        s = ResultSummary(str(f.attrs.get("status", "?")), str(f.attrs.get("reason", "")),
                          str(f.attrs.get("case_name", "?")), total, areas,
                          float(f.attrs.get("mileage_m", 0.0)) / 1e3, float(f.attrs.get("wall_time_s", 0.0)),
                          str(path), n_it, retried_passes=list(retried),
                          stop_reason=str(f.attrs.get("stop_reason", "")), until=str(f.attrs.get("until", "mileage")),
                          cap_km=float(f.attrs.get("mileage_target_m", np.nan)) / 1e3)
        if "limits" in f:
            from railwear.wear.limits import LimitReached

            g = f["limits"]
            names = rh5.strings(f["limit"])
            fl = str(g.attrs.get("first_limit", ""))
            first = (LimitReached(float(g.attrs["first_mileage_m"]), list(WHEEL_NAMES).index(str(g.attrs["first_wheel"])), fl)
                     if fl else None)
            s._set_limits(g["mileage_m"][()], first, names)
            if first is None:
                s._set_projection(_projection_from_file(f))
        return s


def _projection_from_file(f):
    """The first of the run's stop_on limits projected from the file's flange history
    (:func:`wear.limits.project_limits`, as ``Result.projected_limits``); None: none."""
    from railwear.wear.limits import first_limit, limits_from_values, project_limits

    it = f["iterations"]
    if "flange" not in it or "initial" not in f or "flange" not in f["initial"]:
        return None
    lim = limits_from_values(f["limits/value_m"][()])
    mileage = np.concatenate([[0.0], it["mileage_m"][()]])
    flange = np.concatenate([f["initial/flange"][()][None], it["flange"][()]])
    p = project_limits(mileage, flange, lim)
    return first_limit(p.mileage, tuple(rh5.strings(f["limits/stop_on"])))
