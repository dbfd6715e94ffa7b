"""Read a run's result file: :func:`open_result` → a typed :class:`Result` (for notebooks).

All arrays are SI (m, m², N, s, rad), loaded into memory (the file is closed on return). Wheel
order 1L, 1R, … 4R (``Result.wheels``). Iteration numbers: 0 is the initial profile, 1 … k the
profiles after each wear iteration. Example::

    import railwear
    r = railwear.open_result("out/demo_short.h5")
    ax.plot(r.y * 1e3, r.wear.total_depth[r.wheel_index("1L")] * 1e6)   # µm over mm
    if r.history is not None:                                           # a failed run
        ax.plot(r.history.s, r.history.y_over_q[:, 0])
    # long-term wear (issue 19): measures over mileage, limits, profiles at chosen mileages
    ax.plot(r.profiles.mileage_m / 1e3, r.profiles.sd[:, r.wheel_index("1L")] * 1e3)
    r.limits.first_limit, r.limits.first_mileage_m       # the first EN 15313 limit reached
    r.profiles_at[5000e3]                                # (8, n) dr at 5 000 km
    p, first = r.projected_limits()    # a run that ended short of the limits: its trend, projected

:meth:`Result.to_xarray` / :meth:`History.to_xarray` give labelled ``xarray.Dataset`` s when the
optional extra ``railwear[xarray]`` is installed.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from railwear import hdf5 as rh5
from railwear.hdf5 import ResultFileError

__all__ = ["open_result", "Result", "Metadata", "Profiles", "Wear", "History", "Limits", "ResultFileError"]


@dataclass(frozen=True)
class Metadata:
    """What the run was: case, status and provenance."""

    case_name: str
    case_toml: str          #: the case echo (TOML text), as run
    status: str             #: "complete" | "failed"
    reason: str             #: why it failed ("" when complete)
    created: str            #: UTC, ISO 8601
    railwear_version: str
    format_version: int
    seed: int               #: irregularity seed
    stretch_m: tuple        #: (s0, s1) [m]
    wall_time_s: float
    mileage_m: float        #: mileage the applied wear represents [m]
    n_iterations: int
    exudyn_version: str = ""
    numpy_version: str = ""
    #: dynamics passes that failed (derailed, solver) and ran again at half the step, one line each
    retried_passes: tuple = ()
    #: long-term wear (issue 19; defaults for older files): why the loop stopped ("mileage" |
    #: "limit" | "max_steps", "" for older files or a run failed before), the stop criterion
    #: ("mileage" | "reprofile"), the target or cap [m], the depth step control, the traffic
    #: cycle's legs, the steps taken from a checkpoint (0: not resumed)
    stop_reason: str = ""
    until: str = "mileage"
    mileage_target_m: float = float("nan")
    step_control: str = "fixed"
    legs: tuple = ()
    resumed_from_step: int = 0


@dataclass(frozen=True)
class Profiles:
    """Wheel profiles per iteration on the grid ``y`` (0 = initial, 1 … k after each iteration)."""

    y: np.ndarray           #: (n,) lateral coordinate on the wheel profile [m] (field side +)
    iteration: np.ndarray   #: (k+1,) 0 … k
    dr: np.ndarray          #: (k+1, 8, n) radius offset r(y) − r0 [m]
    flange: np.ndarray      #: (k+1, 8, 3) EN 15313 Sh, Sd, qR [m] (NaN where not measurable)
    #: (k+1,) mileage of each profile [m] (0 = new)
    mileage_m: np.ndarray = None
    #: (k+1, 8, 2) wear depth normal to the new profile at the rolling circle and at its Sd point
    #: [m] (:mod:`railwear.wear.measures`; 0 for the new profile, NaN for files before issue 19)
    depth_at: np.ndarray = None
    #: (k+1, 4) equivalent conicity of the wheelsets, EN 15302 at 3 mm [-] (NaN: not known)
    conicity: np.ndarray = None

    @property
    def sh(self) -> np.ndarray:
        """(k+1, 8) flange height Sh [m]."""
        return self.flange[..., 0]

    @property
    def sd(self) -> np.ndarray:
        """(k+1, 8) flange thickness Sd [m]."""
        return self.flange[..., 1]

    @property
    def qr(self) -> np.ndarray:
        """(k+1, 8) flange slope qR [m]."""
        return self.flange[..., 2]

    @property
    def rolling_circle_depth(self) -> np.ndarray:
        """(k+1, 8) wear depth at the rolling circle [m]."""
        return self.depth_at[..., 0]

    @property
    def flange_depth(self) -> np.ndarray:
        """(k+1, 8) wear depth at the flange (the new profile's Sd point) [m]."""
        return self.depth_at[..., 1]


@dataclass(frozen=True)
class Limits:
    """EN 15313 limits of the run (assumed values [A], ``source``) and when the wheels reached
    them, interpolated between the wear steps."""

    names: tuple            #: ("Sh_max", "Sd_min", "Sd_max", "qR_min")
    value_m: np.ndarray     #: (4,) the limit values [m]
    mileage_m: np.ndarray   #: (8, 4) mileage at which each wheel reached each limit [m] (NaN: not reached)
    stop_on: tuple          #: the limits that stop an until = "reprofile" run (and define the first)
    source: str
    first_limit: str        #: the first of stop_on reached ("" : none)
    first_wheel: str        #: its wheel ("" : none)
    first_mileage_m: float  #: its mileage [m] (NaN: none) -- the re-profiling mileage

    def mileage_of(self, limit: str) -> np.ndarray:
        """(8,) mileage [m] at which each wheel reached ``limit`` (NaN: not reached)."""
        if limit not in self.names:
            raise KeyError(f"limit {limit!r}: not one of {', '.join(self.names)}")
        return self.mileage_m[:, self.names.index(limit)]


@dataclass(frozen=True)
class Wear:
    """Applied wear per iteration (1 … k) and in total."""

    iteration: np.ndarray             #: (k,) 1 … k
    direction: tuple                  #: (k,) "forward" | "reverse"
    simulated_distance_m: np.ndarray  #: (k,) distance run in the dynamics [m]
    step_distance_m: np.ndarray       #: (k,) mileage each iteration's wear represents [m]
    mileage_m: np.ndarray             #: (k,) cumulative mileage [m]
    wall_time_s: np.ndarray           #: (k,)
    depth: np.ndarray                 #: (k, 8, n) wear depth [m]
    area: np.ndarray                  #: (k, 8) wear area [m²]
    load: tuple = ()                  #: (k,) the legs' load states, "+"-joined ("" for older files)
    delta_d_m: np.ndarray = None      #: (k,) peak depth applied per step [m] (NaN: older files)
    change: np.ndarray = None         #: (k,) the wear-rate distribution's change per step [-] (NaN at step 1)
    leg_distance_m: np.ndarray = None  #: (k, n_legs) distance run per leg [m]

    @property
    def total_depth(self) -> np.ndarray:
        """(8, n) summed wear depth [m] (zeros when no iteration completed)."""
        return self.depth.sum(axis=0)

    @property
    def total_area(self) -> np.ndarray:
        """(8,) summed wear area [m²]."""
        return self.area.sum(axis=0)


@dataclass(frozen=True)
class History:
    """The dynamics of a failed iteration up to the failure (wheel order as simulated: see
    ``wheel_order``)."""

    iteration: int          #: 0-based index of the failed wear iteration
    status: str
    message: str            #: the failure as the model reported it
    wheel_order: str
    mu: float
    time: np.ndarray        #: (m,) [s]
    s: np.ndarray           #: (m,) car body arc length [m]
    speed: np.ndarray       #: (m,) [m/s]
    drive_force: np.ndarray  #: (m,) [N]
    Y: np.ndarray           #: (m, 8) lateral wheel force, track frame [N]
    Q: np.ndarray           #: (m, 8) vertical wheel force [N]
    wheel_lift: np.ndarray  #: (m, 8) [m]
    wheelset_y: np.ndarray  #: (m, 4) lateral displacement relative to the track [m]
    wheelset_yaw: np.ndarray  #: (m, 4) yaw relative to the track [rad]
    #: (m, 8, 3, n_field) wheel–rail element record (``record_fields``); None for a run that
    #: recorded the contact samples only (the wear runs: Y, Q and wheel lift are kept)
    record: np.ndarray | None
    record_fields: tuple
    sleeper: np.ndarray | None = None   #: (m, 4, 3) discrete track: lateral, vertical [m], roll [rad]

    @property
    def y_over_q(self) -> np.ndarray:
        """(m, 8) derailment quotient Y/Q [-] (NaN where Q = 0)."""
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.where(self.Q != 0, self.Y / np.where(self.Q != 0, self.Q, 1.0), np.nan)

    def field(self, name: str) -> np.ndarray:
        """(m, 8, 3) one field of the element record, e.g. ``"wheel_y"``, ``"normal_force"``."""
        if self.record is None:
            raise KeyError(f"record field {name!r}: this run kept Y, Q and wheel lift only (no element record)")
        if name not in self.record_fields:
            raise KeyError(f"record field {name!r}: not one of {', '.join(self.record_fields)}")
        return self.record[..., self.record_fields.index(name)]

    def to_xarray(self):
        """The history as an ``xarray.Dataset`` over time (needs ``railwear[xarray]``)."""
        xr = _xarray()
        wheels = list(rh5.WHEEL_NAMES)
        data = {"s": ("time", self.s, {"units": "m"}), "speed": ("time", self.speed, {"units": "m/s"}),
                "drive_force": ("time", self.drive_force, {"units": "N"}),
                "Y": (("time", "wheel"), self.Y, {"units": "N"}), "Q": (("time", "wheel"), self.Q, {"units": "N"}),
                "wheel_lift": (("time", "wheel"), self.wheel_lift, {"units": "m"}),
                "wheelset_y": (("time", "wheelset"), self.wheelset_y, {"units": "m"}),
                "wheelset_yaw": (("time", "wheelset"), self.wheelset_yaw, {"units": "rad"})}
        coords = {"time": ("time", self.time, {"units": "s"}), "wheel": wheels, "wheelset": np.arange(1, 5)}
        if self.record is not None:
            data["record"] = (("time", "wheel", "slot", "record_field"), self.record)
            coords["record_field"] = list(self.record_fields)
        if self.sleeper is not None:
            data["sleeper"] = (("time", "wheelset", "sleeper_dof"), self.sleeper)
        return xr.Dataset(data, coords=coords,
                          attrs={"iteration": self.iteration, "status": self.status, "message": self.message,
                                 "wheel_order": self.wheel_order})


@dataclass(frozen=True)
class Result:
    """A run's result file, read by :func:`open_result`."""

    path: Path
    meta: Metadata
    wheels: tuple            #: ("1L", "1R", … "4R")
    profiles: Profiles | None     #: None when the run failed before its profiles were set up
    wear: Wear | None
    samples: object | None   #: :class:`railwear.wear.samples.ContactSamples` of the last iteration (thinned)
    samples_thin: int
    history: History | None  #: failed runs: the dynamics up to the failure
    limits: Limits | None = None  #: EN 15313 limits and their mileages (None: files before issue 19)
    #: the worn profiles at the [output] profiles_at_km reached: mileage [m] → (8, n) dr [m]
    profiles_at: dict = None

    @property
    def y(self) -> np.ndarray:
        """(n,) profile grid [m]."""
        return self.profiles.y if self.profiles is not None else np.zeros(0)

    @property
    def failed(self) -> bool:
        return self.meta.status != "complete"

    def profile_at(self, mileage_m: float) -> np.ndarray:
        """(8, n) radius offset [m] of the profiles at ``mileage_m`` [m]: an [output]
        profiles_at_km mileage, or any step mileage (within 1 m); KeyError otherwise."""
        if self.profiles is None:
            raise KeyError("the run has no profiles")
        for m, dr in (self.profiles_at or {}).items():
            if abs(m - mileage_m) <= 1.0:
                return dr
        j = np.nonzero(np.abs(self.profiles.mileage_m - mileage_m) <= 1.0)[0]
        if j.size:
            return self.profiles.dr[int(j[0])]
        raise KeyError(f"no profiles at {mileage_m / 1e3:g} km: profiles_at "
                       f"{', '.join(f'{m / 1e3:g}' for m in self.profiles_at) or 'none'} km, steps up to "
                       f"{self.profiles.mileage_m[-1] / 1e3:g} km")

    def projected_limits(self, window_fraction: float | None = None):
        """Project when each wheel reaches each EN 15313 limit [A] from the trend of the run's
        last ``window_fraction`` of mileage (default ``wear.limits.PROJECTION_WINDOW``, one
        half; :func:`railwear.wear.limits.project_limits`: a least-squares line per wheel and
        limit; an extrapolation, not a run to the limit).
        Returns ``(LimitProjection, LimitReached | None)``: the (8, 4) projected mileages [m]
        with their range, and the first of the run's ``stop_on`` limits projected (the wheel as
        an index into :attr:`wheels`). KeyError for a file without long-term measures."""
        from railwear.wear.limits import PROJECTION_WINDOW, first_limit, limits_from_values, project_limits

        if self.profiles is None or self.limits is None:
            raise KeyError("the run has no EN 15313 measures over mileage (a file before issue 19?)")
        lim = limits_from_values(self.limits.value_m)
        p = project_limits(self.profiles.mileage_m, self.profiles.flange, lim,
                           PROJECTION_WINDOW if window_fraction is None else window_fraction)
        return p, first_limit(p.mileage, stop_on=self.limits.stop_on)

    def wheel_index(self, name: str) -> int:
        try:
            return self.wheels.index(name)
        except ValueError:
            raise KeyError(f"wheel {name!r}: not one of {', '.join(self.wheels)}") from None

    def to_xarray(self):
        """Profiles, wear and flange measures as an ``xarray.Dataset`` with coordinates
        ``wheel``, ``y`` [m], ``iteration`` (0 … k; wear depth and area are 0 at iteration 0,
        where no wear has been applied) and ``mileage_m`` along ``iteration``. Needs the optional
        extra ``railwear[xarray]``."""
        xr = _xarray()
        attrs = {k: (list(v) if isinstance(v, tuple) else v) for k, v in vars(self.meta).items()}
        attrs["path"] = str(self.path)
        if self.profiles is None:
            return xr.Dataset(coords={"wheel": list(self.wheels)}, attrs=attrs)
        p, w = self.profiles, self.wear
        n = p.y.size
        depth = np.concatenate([np.zeros((1, len(self.wheels), n)), w.depth])
        area = np.concatenate([np.zeros((1, len(self.wheels))), w.area])
        mileage = np.concatenate([[0.0], w.mileage_m])
        direction = np.asarray(["", *w.direction], dtype=object)
        return xr.Dataset(
            {"dr": (("iteration", "wheel", "y"), p.dr, {"units": "m", "long_name": "radius offset r(y) - r0"}),
             "depth": (("iteration", "wheel", "y"), depth, {"units": "m", "long_name": "wear depth of the iteration"}),
             "area": (("iteration", "wheel"), area, {"units": "m2", "long_name": "wear area of the iteration"}),
             "Sh": (("iteration", "wheel"), p.sh, {"units": "m", "long_name": "flange height (EN 15313)"}),
             "Sd": (("iteration", "wheel"), p.sd, {"units": "m", "long_name": "flange thickness (EN 15313)"}),
             "qR": (("iteration", "wheel"), p.qr, {"units": "m", "long_name": "flange slope (EN 15313)"}),
             "depth_at": (("iteration", "wheel", "depth_point"), p.depth_at,
                          {"units": "m", "long_name": "wear depth at the rolling circle and the flange"}),
             "conicity": (("iteration", "wheelset"), p.conicity,
                          {"units": "1", "long_name": "equivalent conicity, EN 15302 at 3 mm"}),
             "direction": ("iteration", direction)},
            coords={"iteration": p.iteration, "wheel": list(self.wheels), "y": ("y", p.y, {"units": "m"}),
                    "mileage_m": ("iteration", mileage, {"units": "m"}),
                    "depth_point": ["rolling_circle", "flange"], "wheelset": np.arange(1, 5)},
            attrs=attrs)


def _xarray():
    try:
        import xarray
    except ImportError:
        raise ImportError("to_xarray() needs xarray: install the optional extra, "
                          "pip install 'railwear[xarray]'") from None
    return xarray


def open_result(path) -> Result:
    """Read a result file written by ``railwear run`` (or :func:`railwear.cases.run.run_case`).

    Raises :class:`FileNotFoundError` when the file is missing and
    :class:`~railwear.hdf5.ResultFileError` for a file that is not a railwear run file, that
    a newer railwear wrote (its ``format_version`` is above :data:`railwear.hdf5.FORMAT_VERSION`),
    or that is damaged (truncated, corrupted).
    """
    path = Path(path)
    with rh5.reading(path, kind="run") as f:     # a damaged file: one-line ResultFileError
        a = f.attrs
        meta = Metadata(
            case_name=str(a["case_name"]), case_toml=rh5.text(f["case_toml"]), status=str(a["status"]),
            reason=str(a.get("reason", "")), created=str(a["created"]),
            railwear_version=str(a["railwear_version"]), format_version=int(a["format_version"]),
            seed=int(a.get("seed", 0)), stretch_m=tuple(float(v) for v in np.atleast_1d(a.get("stretch_m", []))),
            wall_time_s=float(a.get("wall_time_s", 0.0)), mileage_m=float(a.get("mileage_m", 0.0)),
            n_iterations=int(a.get("n_iterations", 0)), exudyn_version=str(a.get("exudyn_version", "")),
            numpy_version=str(a.get("numpy_version", "")),
            retried_passes=tuple(rh5.strings(f["retried_passes"])) if "retried_passes" in f else (),
            stop_reason=str(a.get("stop_reason", "")), until=str(a.get("until", "mileage")),
            mileage_target_m=float(a.get("mileage_target_m", np.nan)),
            step_control=str(a.get("step_control", "fixed")),
            legs=tuple(rh5.strings(f["legs"])) if "legs" in f else (),
            resumed_from_step=int(a.get("resumed_from_step", 0)))
        wheels = tuple(rh5.strings(f["wheel"]))
        profiles = wear = limits = None
        profiles_at = {}
        if "y" in f:
            it = f["iterations"]
            k = it["iteration"].shape[0]
            nw = len(wheels)

            def opt(name, shape, fill=np.nan):
                return it[name][()] if name in it else np.full((k, *shape), fill)

            mileage = it["mileage_m"][()]
            con0 = f["initial/conicity"][()] if "conicity" in f["initial"] else np.full(4, np.nan)
            profiles = Profiles(
                y=f["y"][()], iteration=np.arange(k + 1),
                dr=np.concatenate([f["initial/dr"][()][None], it["dr"][()]]),
                flange=np.concatenate([f["initial/flange"][()][None], it["flange"][()]]),
                mileage_m=np.concatenate([[0.0], mileage]),
                depth_at=np.concatenate([np.zeros((1, nw, 2)), opt("depth_at", (nw, 2))]),
                conicity=np.concatenate([con0[None], opt("conicity", (4,))]))
            wear = Wear(iteration=it["iteration"][()], direction=tuple(rh5.strings(it["direction"])),
                        simulated_distance_m=it["simulated_distance_m"][()],
                        step_distance_m=it["step_distance_m"][()], mileage_m=mileage,
                        wall_time_s=it["wall_time_s"][()], depth=it["depth"][()], area=it["area"][()],
                        load=tuple(rh5.strings(it["load"])) if "load" in it else ("",) * k,
                        delta_d_m=opt("delta_d_m", ()), change=opt("change", ()),
                        leg_distance_m=(it["leg_distance_m"][()] if "leg_distance_m" in it
                                        else it["simulated_distance_m"][()][:, None]))
            if "limits" in f:
                g = f["limits"]
                limits = Limits(names=tuple(rh5.strings(f["limit"])), value_m=g["value_m"][()],
                                mileage_m=g["mileage_m"][()], stop_on=tuple(rh5.strings(g["stop_on"])),
                                source=str(g.attrs.get("source", "")), first_limit=str(g.attrs.get("first_limit", "")),
                                first_wheel=str(g.attrs.get("first_wheel", "")),
                                first_mileage_m=float(g.attrs.get("first_mileage_m", np.nan)))
            if "output_profiles" in f:
                for m, j in zip(f["output_profiles/mileage_m"][()], f["output_profiles/iteration"][()]):
                    profiles_at[round(float(m), 3)] = profiles.dr[int(j)]   # keys to the mm: r.profiles_at[2010.0] for 2.01 km
        samples, thin = None, 0
        if "samples" in f:
            from railwear.wear.samples import ContactSamples

            samples = ContactSamples.read_hdf5(f["samples"])
            thin = int(f["samples"].attrs.get("thin", 1))
        history = _read_history(f["history"]) if "history" in f else None
    return Result(path, meta, wheels, profiles, wear, samples, thin, history, limits, profiles_at)


def _read_history(g) -> History:
    a = g.attrs
    return History(iteration=int(a["iteration"]), status=str(a.get("status", "failed")),
                   message=str(a.get("message", "")), wheel_order=str(a.get("wheel_order", "")),
                   mu=float(a.get("mu", np.nan)), time=g["time"][()], s=g["s"][()], speed=g["speed"][()],
                   drive_force=g["drive_force"][()], Y=g["Y"][()], Q=g["Q"][()], wheel_lift=g["wheel_lift"][()],
                   wheelset_y=g["wheelset_y"][()], wheelset_yaw=g["wheelset_yaw"][()], record=g["record"][()] if "record" in g else None,
                   record_fields=tuple(rh5.strings(g["record_field"])) if "record_field" in g else (),
                   sleeper=g["sleeper"][()] if "sleeper" in g else None)
