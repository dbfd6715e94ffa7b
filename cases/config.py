"""Case files: the TOML schema of one railwear run, validated (pydantic v2) and converted to SI.

A case file names the vehicle (load state, primary stiffness), the wheel and rail profiles, the
line and the stretch of it, the track, the contact and wear models, the solver and the output::

    case = load_case("railwear/examples/demo_short.toml")
    case.vehicle.k_outer        # N/m   (file: vehicle.k_outer_kN_per_m, kN/m)
    case.line.stretch           # (s0, s1) in m (file: line.stretch_km, km) or None
    case2 = case.with_overrides({"vehicle.k_outer_kN_per_m": 600, "wheel.a": 1.03})
    text = case.to_toml()       # echo for result files; parse_case(text) == case

Two layers:

* the **file schema** (:class:`CaseFile` and its ``*Section`` models): the keys and the units
  engineers write (km/h, kN/m, mm, km); every key is documented in its ``Field(description=...)``
  (unit, default, meaning); ``extra="forbid"`` and strict types everywhere (a string is never
  coerced to a number, ``nan``/``inf`` are rejected);
* the **run object** (:class:`Case` and its frozen dataclasses): SI attribute names without unit
  suffix (m, m/s, N/m, rad, s), consumed by the runner.

Every problem (TOML syntax, unknown key, wrong type, out-of-range value, bad enum, missing file)
raises :class:`ConfigError` before any simulation, and its text is ONE line
``<file>: <key.path>: <reason>`` (the CLI prefixes ``ConfigError: ``).

Long-term wear (issue 19): ``[traffic] legs`` (the traffic cycle: direction along the line file's
chainage and load state per leg), ``[wear] until = "reprofile"`` with ``[wear.limits]`` (EN 15313,
assumed values) and ``max_mileage_km``, ``step_control = "adaptive"``, ``[output] profiles_at_km``
and ``checkpoint``; ``case.traffic.legs`` is always set (from [traffic], ``round_trip`` or the one
leg of ``line.direction``).

Relative file paths in a case (``line.file``, ``wheel.file``, ``wheel.per_wheel.*``,
``rail.file``) resolve against the folder of the case file; ``output.folder`` resolves against the
current directory at run time (NOT the case file's folder).
"""
from __future__ import annotations

import dataclasses
import json
import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Annotated, Any, Literal

from pydantic import (BaseModel, ConfigDict, Field, ValidationError, ValidationInfo,
                      field_validator, model_validator)

from railwear.cases.validation import KeyedError, first_error, read_toml_text, unknown_reason
from railwear.errors import RailwearError, quote

__all__ = [
    "ConfigError",
    "Case",
    "VehicleCase",
    "WheelCase",
    "RailCase",
    "LineCase",
    "TrackCase",
    "ContactCase",
    "WearCase",
    "SolverCase",
    "OutputCase",
    "TrafficCase",
    "LimitsCase",
    "CaseFile",
    "load_case",
    "parse_case",
    "same_case",
    "K_TOTAL_KN_PER_M",
    "K_SUM_MAX_KN_PER_M",
    "WHEEL_POSITIONS",
]

#: k_outer + k_inner of the paper's design study [kN/m] (paper §4.1); default k_inner = this − k_outer
K_TOTAL_KN_PER_M = 1306.0
#: upper limit of k_outer + k_inner [kN/m]
K_SUM_MAX_KN_PER_M = 2000.0
#: largest case file read [bytes] (a case is a few kB; a bigger file is not a case file)
MAX_CASE_BYTES = 1 << 20
#: wheel names: wheelset 1…4 (1 = leading in the forward direction), L/R = left/right
WHEEL_POSITIONS = tuple(f"{i}{side}" for i in range(1, 5) for side in "LR")

_WHEEL_FILE_SUFFIXES = (".prw", ".csv")
_RAIL_FILE_SUFFIXES = (".prr", ".csv", ".txt", ".dat")
#: PrimarySuspension fields that are set from [vehicle] and may not be overridden in [vehicle.primary]
_PRIMARY_RESERVED = {"k_outer": "k_outer_kN_per_m", "k_inner": "k_inner_kN_per_m",
                     "k_total": "k_outer_kN_per_m / k_inner_kN_per_m"}
#: SgnssWagon fields set elsewhere in the case (not allowed in [vehicle.wagon])
_WAGON_RESERVED = {"load_state": "vehicle.load", "wheel_rail_friction": "contact.mu",
                   "back_to_back": "track.flange_back_mm"}
#: defaults of the long-term keys given as None in the file schema (so that they are refused when
#: they do not apply, and left out of the echo): cap of an until = "reprofile" run [km] [A] and
#: the adaptive step (wear.step_control) [A]
DEFAULT_MAX_MILEAGE_KM = 300000.0
DEFAULT_STEP_MAX_MM = 0.02
DEFAULT_STEP_GROWTH = 1.5
DEFAULT_STEP_CHANGE_TOLERANCE = 0.2
#: an override of wear.until / wear.step_control drops the keys that do not apply to the new value
#: (unless the same override sets them)
_DROPPED_BY = {("until", "reprofile"): ("mileage_km", "trips"), ("until", "mileage"): ("max_mileage_km",),
               ("step_control", "fixed"): ("step_max_mm", "step_growth", "step_change_tolerance",
                                           "step_change_measure")}
#: groups of keys of which at most one may be given; an override of one drops the others
_EXCLUSIVE = (("wheel", ("profile", "a", "file")), ("wear", ("mileage_km", "trips")))


# =============================================================================================
# errors
# =============================================================================================
class ConfigError(RailwearError, ValueError):
    """A case file (or an override) is unusable. ``str()`` is one line ``file: key.path: reason``.

    Attributes: ``file`` (str), ``key`` (dotted key path, or ``(file)`` / ``(syntax)``), ``reason``.
    """

    def __init__(self, file, key: str, reason: str):
        self.file, self.key = str(file), key
        self.reason = " ".join(str(reason).split()).replace(" ,", ",")  # always one line
        super().__init__(f"{self.file}: {self.key}: {self.reason}")


# =============================================================================================
# helpers for the validators
# =============================================================================================
def _base_dir(info: ValidationInfo) -> Path:
    ctx = info.context or {}
    base = ctx.get("base_dir")
    return Path(base) if base is not None else Path.cwd()


def _resolve_file(value: str, info: ValidationInfo, suffixes: tuple[str, ...] | None = None) -> str:
    """Absolute path of ``value`` (relative to the case file's folder); must be an existing file."""
    if not value.strip():
        raise ValueError("empty file name")
    try:
        path = Path(value).expanduser()
        if not path.is_absolute():
            path = _base_dir(info) / path
        path = Path(path.resolve())
        if suffixes is not None and path.suffix.lower() not in suffixes:
            raise ValueError(f"file must end in {' or '.join(suffixes)}, got {quote(value)}")
        if not path.is_file():
            raise ValueError(f"file not found: {quote(str(path), 200)}")
    except (OSError, RuntimeError) as exc:   # a name too long, a symlink loop, no home folder …
        raise ValueError(f"cannot use the file name {quote(value)}: "
                         f"{getattr(exc, 'strerror', None) or exc}") from None
    return str(path)


def _wheel_name(value: str) -> str:
    """Canonical wheel-profile name (validated by contact.profiles.parse_wheel_name)."""
    from railwear.contact.errors import ProfileError
    from railwear.contact.profiles import parse_wheel_name

    try:
        parse_wheel_name(value)
    except ProfileError as exc:
        raise ValueError(str(exc)) from None
    return value.strip().upper()


def _is_profile_file_name(value: str) -> bool:
    return Path(value).suffix.lower() in _WHEEL_FILE_SUFFIXES


_STRICT = ConfigDict(extra="forbid", strict=True, allow_inf_nan=False, frozen=True,
                     validate_default=False)


# =============================================================================================
# file schema
# =============================================================================================
class VehicleSection(BaseModel):
    """``[vehicle]``: Sgnss wagon on Y25 bogies — load state and primary springs (per spring set)."""

    model_config = _STRICT

    load: Literal["tare", "laden"] = Field(
        description="Load state of the wagon, 'tare' or 'laden'. REQUIRED, no default (brief T10: "
                    "make the load case explicit). → case.vehicle.load")
    k_outer_kN_per_m: float = Field(
        498.0, ge=100.0, le=1200.0,
        description="Vertical stiffness of the OUTER coil spring of one primary spring set "
                    "(16 sets per wagon) [kN/m], in [100, 1200]. Default 498 (paper Table 1). "
                    "→ case.vehicle.k_outer [N/m]")
    k_inner_kN_per_m: float | None = Field(
        None, ge=0.0,
        description="Vertical stiffness of the INNER coil spring of one spring set [kN/m], >= 0. "
                    "Default 1306 − k_outer (paper §4.1 design constraint k_co + k_ci = 1306 kN/m). "
                    "k_outer + k_inner must stay <= 2000. → case.vehicle.k_inner [N/m]")
    primary: dict[str, float] = Field(
        default_factory=dict,
        description="[vehicle.primary]: optional overrides of wagon_model.parameters.PrimarySuspension "
                    "fields (only its field names; values are numbers in SI: N/m, m, rad, m/s, -), "
                    "passed through to the model; k_outer/k_inner/k_total are set by the keys above. "
                    "Default: none. → case.vehicle.primary_overrides (dict)")
    side_bearer: dict[str, float] = Field(
        default_factory=dict,
        description="[vehicle.side_bearer]: optional overrides of wagon_model.parameters.SideBearer "
                    "fields (stiffness, preload, stop_travel, k_bump, mu, kink_width, stick_stiffness, "
                    "half_spacing; SI values). Default: none. → case.vehicle.side_bearer_overrides (dict)")
    centre_pivot: dict[str, float] = Field(
        default_factory=dict,
        description="[vehicle.centre_pivot]: optional overrides of wagon_model.parameters.CentrePivot "
                    "fields (mu, effective_radius [m], stick_stiffness [N m/rad]). Default: none. "
                    "→ case.vehicle.centre_pivot_overrides (dict)")
    wagon: dict[str, int | float] = Field(
        default_factory=dict,
        description="[vehicle.wagon]: optional overrides of scalar wagon_model.parameters.SgnssWagon "
                    "fields (e.g. pivot_distance [m], wheel_diameter [m], secondary_damping [N s/m], "
                    "n_spring_sets [-]; values in SI). Not here: load_state (vehicle.load), "
                    "wheel_rail_friction (contact.mu), back_to_back (track.flange_back_mm). "
                    "Default: none. → case.vehicle.wagon_overrides (dict)")

    @field_validator("primary")
    @classmethod
    def _primary_names(cls, value: dict[str, float]) -> dict[str, float]:
        from railwear.wagon_model.parameters import PrimarySuspension

        names = [f.name for f in dataclasses.fields(PrimarySuspension)]
        for key in value:
            if key in _PRIMARY_RESERVED:
                raise KeyedError(key, f"set it in [vehicle] as {_PRIMARY_RESERVED[key]}")
            if key not in names:
                raise KeyedError(key, unknown_reason(key, [n for n in names if n not in _PRIMARY_RESERVED],
                                                       "PrimarySuspension field"))
        return value

    @field_validator("side_bearer", "centre_pivot")
    @classmethod
    def _secondary_names(cls, value: dict[str, float], info: ValidationInfo) -> dict[str, float]:
        from railwear.wagon_model.parameters import CentrePivot, SideBearer

        klass = SideBearer if info.field_name == "side_bearer" else CentrePivot
        names = [f.name for f in dataclasses.fields(klass)]
        for key in value:
            if key not in names:
                raise KeyedError(key, unknown_reason(key, names, f"{klass.__name__} field"))
        return value

    @field_validator("wagon")
    @classmethod
    def _wagon_names(cls, value: dict[str, int | float]) -> dict[str, int | float]:
        allowed = _wagon_scalar_fields()
        for key in value:
            if key in _WAGON_RESERVED:
                raise KeyedError(key, f"set it as {_WAGON_RESERVED[key]}")
            if key not in allowed:
                raise KeyedError(key, unknown_reason(key, allowed, "SgnssWagon scalar field"))
        return value

    @model_validator(mode="after")
    def _check_springs(self) -> "VehicleSection":
        k_inner = self.k_inner_resolved
        total = self.k_outer_kN_per_m + k_inner
        if total > K_SUM_MAX_KN_PER_M:
            key = "k_inner_kN_per_m" if self.k_inner_kN_per_m is not None else "k_outer_kN_per_m"
            raise KeyedError(key, f"k_outer + k_inner must be <= {K_SUM_MAX_KN_PER_M:g} kN/m, got "
                                   f"{self.k_outer_kN_per_m:g} + {k_inner:g} = {total:g}")
        # let the model's own parameter checks run now, before any simulation
        from railwear.wagon_model.errors import ParameterError
        from railwear.wagon_model.parameters import CentrePivot, LoadState, PrimarySuspension, SgnssWagon, SideBearer

        try:
            primary = PrimarySuspension(k_outer=self.k_outer_kN_per_m * 1e3, k_inner=k_inner * 1e3,
                                        **self.primary)
        except ParameterError as exc:
            raise KeyedError(_parameter_key(exc, "primary", self.primary, "k_outer_kN_per_m"),
                              exc.reason) from None
        secondary = {}
        for name, klass in (("side_bearer", SideBearer), ("centre_pivot", CentrePivot)):
            given = getattr(self, name)
            try:
                secondary[name] = klass(**given)
            except ParameterError as exc:
                raise KeyedError(_parameter_key(exc, name, given, name), exc.reason) from None
        try:
            SgnssWagon(load_state=LoadState(self.load), primary=primary, **secondary, **self.wagon)
        except ParameterError as exc:
            raise KeyedError(_parameter_key(exc, "wagon", self.wagon, "wagon"), exc.reason) from None
        return self

    def wagon_problem(self, load: str) -> tuple[str, str] | None:
        """``(key, reason)`` if the wagon of these springs and overrides cannot be built with the
        load state ``load`` (a [traffic] leg's), else None."""
        from railwear.wagon_model.errors import ParameterError
        from railwear.wagon_model.parameters import CentrePivot, LoadState, PrimarySuspension, SgnssWagon, SideBearer

        try:
            SgnssWagon(load_state=LoadState(load),
                       primary=PrimarySuspension(k_outer=self.k_outer_kN_per_m * 1e3,
                                                 k_inner=self.k_inner_resolved * 1e3, **self.primary),
                       side_bearer=SideBearer(**self.side_bearer), centre_pivot=CentrePivot(**self.centre_pivot),
                       **self.wagon)
        except ParameterError as exc:
            return _parameter_key(exc, "wagon", self.wagon, "wagon"), exc.reason
        return None

    @property
    def k_inner_resolved(self) -> float:
        """k_inner [kN/m]: the given value or 1306 − k_outer."""
        if self.k_inner_kN_per_m is not None:
            return self.k_inner_kN_per_m
        return K_TOTAL_KN_PER_M - self.k_outer_kN_per_m


def _parameter_key(exc, table: str, given: dict, fallback: str) -> str:
    """Key path of a wagon_model ParameterError: the overridden field if it is one, else fallback."""
    name = (exc.field or "").rsplit(".", 1)[-1]
    if name in given:
        return f"{table}.{name}"
    if name == "k_inner":
        return "k_inner_kN_per_m"
    return fallback


def _wagon_scalar_fields() -> list[str]:
    from railwear.wagon_model.parameters import SgnssWagon

    out = []
    for f in dataclasses.fields(SgnssWagon):
        if f.name in _WAGON_RESERVED:
            continue
        if f.default is not dataclasses.MISSING and isinstance(f.default, (int, float)) \
                and not isinstance(f.default, bool):
            out.append(f.name)
    return out


class WheelSection(BaseModel):
    """``[wheel]``: the wheel profile of all wheels (give at most one of profile, a, file)."""

    model_config = _STRICT

    profile: str | None = Field(
        None,
        description="Wheel profile name: 'S1002' or a scaled 'S1002Axxx' (xxx = 100·a, a in "
                    "[0.90, 1.10]), validated by contact.profiles.parse_wheel_name. Default 'S1002' "
                    "when none of profile / a / file is given. → case.wheel.profile, case.wheel.a")
    a: float | None = Field(
        None, ge=0.90, le=1.10,
        description="Profile factor a of the scaled S1002 family [-], in [0.90, 1.10] (1.0 = S1002); "
                    "alternative to profile. Default: from the profile name. → case.wheel.a")
    file: str | None = Field(
        None,
        description="Measured wheel profile file (.prw SIMPACK or two-column .csv, mm), relative to "
                    "the case file's folder; alternative to profile / a. Default: none. "
                    "→ case.wheel.file (absolute Path)")
    per_wheel: dict[str, str] = Field(
        default_factory=dict,
        description="[wheel.per_wheel]: optional per-wheel profiles, wheel name ('1L' … '4R'; "
                    "wheelset 1 leads in the forward direction, L/R = left/right) → profile name "
                    "('S1002A103') or profile file (.prw/.csv, relative to the case file). Wheels not "
                    "listed use the profile above. Default: none. → case.wheel.per_wheel "
                    "(name → canonical profile name or absolute file path)")

    @model_validator(mode="before")
    @classmethod
    def _default_profile(cls, data: Any) -> Any:
        if isinstance(data, dict) and all(data.get(k) is None for k in ("profile", "a", "file")):
            data = {**data, "profile": "S1002"}
        return data

    @field_validator("profile")
    @classmethod
    def _profile_name(cls, value: str | None) -> str | None:
        return None if value is None else _wheel_name(value)

    @field_validator("file")
    @classmethod
    def _file(cls, value: str | None, info: ValidationInfo) -> str | None:
        return None if value is None else _resolve_file(value, info, _WHEEL_FILE_SUFFIXES)

    @field_validator("per_wheel")
    @classmethod
    def _per_wheel(cls, value: dict[str, str], info: ValidationInfo) -> dict[str, str]:
        out = {}
        for wheel, spec in value.items():
            if wheel not in WHEEL_POSITIONS:
                raise KeyedError(wheel, unknown_reason(wheel, list(WHEEL_POSITIONS), "wheel name"))
            try:
                if _is_profile_file_name(spec):
                    out[wheel] = _resolve_file(spec, info, _WHEEL_FILE_SUFFIXES)
                else:
                    out[wheel] = _wheel_name(spec)
            except ValueError as exc:
                raise KeyedError(wheel, f"{exc} (give a profile name or a .prw/.csv file)") from None
        return out

    @model_validator(mode="after")
    def _one_source(self) -> "WheelSection":
        given = [k for k in ("profile", "a", "file") if getattr(self, k) is not None]
        if len(given) > 1:
            raise KeyedError(given[1], f"give only one of wheel.profile, wheel.a, wheel.file "
                                        f"(got {' and '.join(given)})")
        return self


class RailSection(BaseModel):
    """``[rail]``: the rail profile and its inclination."""

    model_config = _STRICT

    profile: Literal["60E1", "UIC60", "60E2"] = Field(
        "60E1",
        description="Rail profile name: '60E1', 'UIC60' (= 60E1) or '60E2' (60E1 head geometry is "
                    "used). Default '60E1'. → case.rail.profile")
    inclination: str = Field(
        "line",
        description="Rail inclination: 'line' (default: as the line file gives it along the line, "
                    "e.g. 1:40 and 1:20 segments; the tables of both are blended on the ramps) or "
                    "one value for the whole line as text: '1:40', '1/20' or 'inf' (vertical), "
                    "validated by contact.profiles.parse_inclination; not steeper than 1:10 (as the "
                    "line files). With a rail file, 'line' uses the file as measured everywhere. "
                    "→ case.rail.inclination (str), case.rail.inclination_rad [rad] (None for 'line')")
    file: str | None = Field(
        None,
        description="Measured rail profile file (.prr SIMPACK or two-column .csv/.txt/.dat, mm), "
                    "relative to the case file's folder; replaces the named profile. Default: none. "
                    "→ case.rail.file (absolute Path)")

    @field_validator("inclination")
    @classmethod
    def _inclination(cls, value: str) -> str:
        from railwear.contact.errors import ProfileError
        from railwear.contact.profiles import parse_inclination

        if isinstance(value, str) and value.strip().lower() == "line":
            return "line"
        try:
            angle = parse_inclination(value)
        except (ProfileError, ValueError) as exc:
            raise ValueError(str(exc)) from None
        if angle > math.atan(0.1) + 1e-12:
            raise ValueError(f"rail inclination '{value}' is steeper than 1:10")
        return value

    @field_validator("file")
    @classmethod
    def _file(cls, value: str | None, info: ValidationInfo) -> str | None:
        return None if value is None else _resolve_file(value, info, _RAIL_FILE_SUFFIXES)


class LineSection(BaseModel):
    """``[line]``: the line file and the stretch of it that is run."""

    model_config = _STRICT

    file: str = Field(
        description="Line file (line-file format, see railwear/examples/README.md), relative to the case "
                    "file's folder. REQUIRED. → case.line.file (absolute Path)")
    stretch_km: list[float] | None = Field(
        None, min_length=2, max_length=2,
        description="Stretch [s0, s1] of the line to run, chainage in km, 0 <= s0 < s1; it must lie on "
                    "the line (checked against the line file before the run, and by a sweep at load: "
                    "a stretch past the line's end is refused, not clipped). "
                    "Default: the whole line. → case.line.stretch (s0, s1) [m] or None")
    direction: Literal["forward", "reverse"] = Field(
        "forward",
        description="Running direction: 'forward' = increasing chainage, 'reverse' = from the end of "
                    "the stretch back to its start. Default 'forward'. → case.line.direction")
    v_stop_kmh: float = Field(
        10.0, gt=0.0, le=60.0,
        description="Speed kept at stop and reversal markers of the line [km/h], in (0, 60] "
                    "(the dynamics needs v > 0); passed to cases.line.load_line(v_stop_kmh=...). "
                    "Default 10. → case.line.v_stop [m/s]")

    @field_validator("file")
    @classmethod
    def _file(cls, value: str, info: ValidationInfo) -> str:
        return _resolve_file(value, info)

    @field_validator("stretch_km")
    @classmethod
    def _stretch(cls, value: list[float] | None) -> list[float] | None:
        if value is not None:
            s0, s1 = value
            if not 0.0 <= s0 < s1:
                raise ValueError(f"need 0 <= s0 < s1 [km], got [{s0:g}, {s1:g}]")
        return value


class TrackSection(BaseModel):
    """``[track]``: irregularity, track model and nominal gauge geometry."""

    model_config = _STRICT

    irregularity: Literal["none", "low", "high"] = Field(
        "low",
        description="Track irregularity level: 'none', 'low' or 'high' (wagon_model.irregularities). "
                    "Default 'low'. → case.track.irregularity")
    seed: int = Field(
        1, ge=0,
        description="Random seed of the irregularity realisation [-], int >= 0. Default 1. "
                    "→ case.track.seed")
    model: Literal["rigid", "discrete"] = Field(
        "discrete",
        description="Track model: 'discrete' (one 3-DOF sleeper on the ballast under each wheelset, "
                    "paper §2.2) or 'rigid' (rails fixed to the ground, as fast; worn profiles "
                    "chatter in flange contact there and need step retries). Default "
                    "'discrete'. → case.track.model")
    gauge_mm: float = Field(
        1435.0, ge=1400.0, le=1470.0,
        description="Nominal track gauge on straight track [mm], in [1400, 1470] (curves widen it by "
                    "paper Eq. 1). Default 1435. → case.track.gauge [m]")
    flange_back_mm: float = Field(
        1360.0, ge=1340.0, le=1380.0,
        description="Wheelset flange-back (back-to-back) spacing [mm], in [1340, 1380]. Default 1360 "
                    "(paper Table 2). → case.track.flange_back [m]")


class ContactSection(BaseModel):
    """``[contact]``: wheel–rail friction and the tangential contact model."""

    model_config = _STRICT

    mu: float = Field(
        0.35, gt=0.0, le=1.0,
        description="Wheel–rail friction coefficient [-], in (0, 1]. Default 0.35 (paper). "
                    "→ case.contact.mu")
    fastrip_grid: list[Annotated[int, Field(ge=5, le=200)]] = Field(
        default_factory=lambda: [50, 50], min_length=2, max_length=2,
        description="Discretisation [nx, ny] of the contact patch for FaStrip/FASTSIM (strips × "
                    "elements), ints in [5, 200]. Default [50, 50]. → case.contact.grid (nx, ny)")
    creep_law: Literal["fastrip-table"] = Field(
        "fastrip-table",
        description="Creep-force law in the dynamics: 'fastrip-table' (precomputed FaStrip table; the "
                    "only value for now). Default 'fastrip-table'. → case.contact.creep_law")
    method: Literal["fastrip", "fastsim", "fastsim-parabolic"] = Field(
        "fastrip",
        description="Tangential-contact method of the wear post-processing (local traction × "
                    "micro-slip per cell): 'fastrip' (FaStrip, elliptic bound; the paper's), "
                    "'fastsim' (FASTSIM, elliptic bound) or 'fastsim-parabolic' (FASTSIM with "
                    "Kalker's parabolic bound). Frictional power per patch vs CONTACT's exact "
                    "solution (public sweep, |F| >= 0.5 mu N, median/p90/max): fastrip "
                    "1.4/24/46 %, fastsim 1.4/24/46 %, fastsim-parabolic 2.3/5.3/29 %; forces "
                    "(% of mu N): 0.6/3.5/7.8, 1.2/5.1/9.0, 0.4/4.0/7.5. 'fastsim-parabolic' gives "
                    "the most accurate frictional power (what USFD turns into wear); the default "
                    "'fastrip' is the paper's method, kept for comparability with its study. The "
                    "dynamics always use the FaStrip creep law. Default 'fastrip'. → case.contact.method")


#: the EN 15313 limit checks (wear.limits.LIMIT_NAMES; not imported: loading a case need not load numba)
LIMIT_NAMES = ("Sh_max", "Sd_min", "Sd_max", "qR_min")


class LimitsSection(BaseModel):
    """``[wear.limits]``: EN 15313 wheel-profile limits for the 920 mm wheel of the Sgnss wagon.

    **Assumed values [A]**: the in-service limits for 840 < D <= 1000 mm as commonly quoted
    (domain brief §10.3; not read from EN 15313 itself, and the paper's Fig. 15, which lists the
    limits it used, was not readable). Check them against the standard before relying on a
    re-profiling mileage."""

    model_config = _STRICT

    sh_max_mm: float = Field(
        36.0, gt=0.0, le=100.0,
        description="Largest flange height Sh [mm] (EN 15313, 840 < D <= 1000 mm) [A], in (0, 100]. "
                    "New S1002: 28.0. Default 36. → case.wear.limits.sh_max [m]")
    sd_min_mm: float = Field(
        22.0, gt=0.0, le=100.0,
        description="Smallest flange thickness Sd [mm] (EN 15313, 840 < D <= 1000 mm) [A], in (0, 100], "
                    "< sd_max_mm. New S1002: 32.5. Default 22. → case.wear.limits.sd_min [m]")
    sd_max_mm: float = Field(
        33.0, gt=0.0, le=100.0,
        description="Largest flange thickness Sd [mm] (EN 15313) [A], in (0, 100]; tread wear moves "
                    "the Sd point down the flange and thickens it. Default 33. → case.wear.limits.sd_max [m]")
    qr_min_mm: float = Field(
        6.5, gt=0.0, le=100.0,
        description="Smallest flange slope quota qR [mm] (EN 15313) [A], in (0, 100]. New S1002: "
                    "10.79. Default 6.5. → case.wear.limits.qr_min [m]")
    stop_on: list[Literal["Sh_max", "Sd_min", "Sd_max", "qR_min"]] = Field(
        default_factory=lambda: list(LIMIT_NAMES), min_length=1, max_length=4,
        description="The limits that stop an until = 'reprofile' run (all are reported): names of "
                    "Sh_max, Sd_min, Sd_max, qR_min, each at most once. Default all four. "
                    "→ case.wear.limits.stop_on (tuple)")

    @field_validator("stop_on")
    @classmethod
    def _unique(cls, value: list[str]) -> list[str]:
        for i, name in enumerate(value):
            if name in value[:i]:
                raise KeyedError((i,), f"'{name}' is listed twice")
        return value

    @model_validator(mode="after")
    def _order(self) -> "LimitsSection":
        if self.sd_min_mm >= self.sd_max_mm:
            raise KeyedError("sd_min_mm", f"must be < sd_max_mm = {self.sd_max_mm:g}, got {self.sd_min_mm:g}")
        return self


class WearSection(BaseModel):
    """``[wear]``: wear law, profile update and the mileage represented."""

    model_config = _STRICT

    law: Literal["usfd", "usfd-continuous", "archard"] = Field(
        "usfd",
        description="Wear law: 'usfd' (USFD T-gamma bands), 'usfd-continuous' or 'archard'. "
                    "Default 'usfd'. → case.wear.law")
    step_mm: float = Field(
        0.01, gt=0.0, le=0.1,
        description="Maximum wear depth per profile-update step [mm], in (0, 0.1]. Default 0.01. "
                    "→ case.wear.step [m]")
    smoothing_fraction: float = Field(
        0.05, gt=0.0, le=0.5,
        description="Width of the wear-depth moving-average window as a fraction of the width of "
                    "the step's wear band [-] (paper §3.2), in (0, 0.5]. Default 0.05. "
                    "→ case.wear.smoothing_fraction")
    smoothing_passes: int = Field(
        2, ge=1, le=10,
        description="How many times the moving average is applied, int in [1, 10]. Default 2 (a "
                    "triangular kernel: one pass leaves kinks at the edges of a sharp flange band, "
                    "which roughen the worn flange root over many steps); 1 is the paper's. "
                    "→ case.wear.smoothing_passes")
    mileage_km: float | None = Field(
        None, gt=0.0,
        description="Total running distance the wear represents [km], > 0. Give at most one of "
                    "mileage_km / trips. Default: one trip over the stretch. → case.wear.mileage [m] "
                    "or None")
    trips: int | None = Field(
        None, ge=1,
        description="Number of trips (traffic cycles) over the stretch [-], int >= 1 (mileage = trips × "
                    "stretch length × the cycle's legs: × 2 with round_trip). Give at most one of "
                    "mileage_km / trips. Default: None "
                    "(= one trip when mileage_km is not given either). → case.wear.trips or None")
    round_trip: bool = Field(
        False,
        description="If true, a trip is out and back: the stretch is run in its direction and then "
                    "back in the opposite one with the wheelset order reversed (the wagon is not "
                    "turned, paper §4.2), both with vehicle.load: the cycle of two legs of "
                    "[traffic] (refused together with [traffic]). Default false. "
                    "→ case.traffic.legs")
    sampling: Literal["all", "adaptive"] = Field(
        "adaptive",
        description="Which recorded contact patches the wear post-processing solves: 'all' (every "
                    "one) or 'adaptive' (consecutive patches of a wheel whose state stays within "
                    "the sampling tolerances share one FaStrip solution, each keeping its own "
                    "contact position and distance; wear areas within 0.4 % of 'all' per wheel on "
                    "the demo and a 5 km stretch at about half the cost). Default 'adaptive'. "
                    "→ case.wear.sampling")
    sampling_tolerance: float = Field(
        0.1, ge=0.0, le=0.5,
        description="Relative tolerance of the adaptive sampling on normal force, semi-axes, "
                    "creepages, speed, friction and cos(contact angle) [-], in [0, 0.5]. Default "
                    "0.1. → case.wear.sampling_tolerance")
    sampling_y_tolerance_mm: float = Field(
        1.0, ge=0.0, le=10.0,
        description="Tolerance of the adaptive sampling on the contact position on the wheel [mm], "
                    "in [0, 10]. Default 1. → case.wear.sampling_y_tolerance [m]")
    sampling_spacing_m: float = Field(
        1.0, gt=0.0, le=100.0,
        description="Longest track distance that shares one patch solution in the adaptive "
                    "sampling [m], in (0, 100]. Default 1. → case.wear.sampling_spacing [m]")

    until: Literal["mileage", "reprofile"] = Field(
        "mileage",
        description="When the run stops: 'mileage' (at mileage_km, or after trips cycles; default) "
                    "or 'reprofile' (at the first EN 15313 limit of [wear.limits] stop_on reached "
                    "by any wheel, at most max_mileage_km; mileage_km and trips are refused then). "
                    "Either way the result gives, per wheel and limit, the mileage at which it was "
                    "reached (interpolated linearly between the step mileages around it). "
                    "→ case.wear.until")
    max_mileage_km: float | None = Field(
        None, gt=0.0, le=5.0e6,
        description="Cap of an until = 'reprofile' run [km], in (0, 5e6]: the run stops there if no "
                    "limit is reached before. Only with until = 'reprofile'. Default 300000 [A] "
                    "(above any re-profiling interval). → case.wear.max_mileage [m]")
    max_steps: int = Field(
        2000, ge=1, le=100000,
        description="Most wear steps (cycles) of a run [-], in [1, 100000]; a run that reaches it "
                    "before its mileage or limit stops with stop_reason 'max_steps' (said in the "
                    "summary). Default 2000. → case.wear.max_steps")
    step_control: Literal["fixed", "adaptive"] = Field(
        "fixed",
        description="Depth step of the profile updates: 'fixed' (every step is step_mm; default) or "
                    "'adaptive' (starts at step_mm and grows by step_growth per step up to "
                    "step_max_mm while the wear-rate distribution's change per step shrinks, back "
                    "towards step_mm when it exceeds step_change_tolerance; wear.step_control has "
                    "the rule). On km 0-1.5 of the Rübeland line to 2 000 km (README, long-term wear) "
                    "the adaptive step (ceiling 0.02 mm) saved 7 % of the steps, all while the "
                    "profile ran in; its qR stayed within 0.07 mm of the fixed run's, and its "
                    "mileage to a given depth within 3.5 %, as far as a 1 % smaller fixed step "
                    "departed. → case.wear.step_control")
    step_max_mm: float | None = Field(
        None, gt=0.0, le=0.5,
        description="Largest adaptive depth step [mm], in (0, 0.5], >= step_mm. Only with "
                    "step_control = 'adaptive'. Default 0.02 [A] (wear.step_control), or step_mm if that is larger. → case.wear.step_max [m]")
    step_growth: float | None = Field(
        None, gt=1.0, le=4.0,
        description="Growth factor of the adaptive step per step [-], in (1, 4]. Only with "
                    "step_control = 'adaptive'. Default 1.5 [A]. → case.wear.step_growth")
    step_change_tolerance: float | None = Field(
        None, gt=0.0, le=2.0,
        description="Relative change of the wear-rate distribution per step above which the "
                    "adaptive step shrinks back [-], in (0, 2]. Only with step_control = "
                    "'adaptive'. Default 0.2 [A]. → case.wear.step_change_tolerance")
    step_change_measure: Literal["all_wheels", "largest_wheel"] | None = Field(
        None,
        description="How the adaptive step's change per step is taken over the 8 wheels: "
                    "'all_wheels' (summed over all wheels; default) or 'largest_wheel' (each "
                    "wheel's own, the largest: a leading flange whose wear moves holds the step "
                    "even where the other wheels' wear is steady). Only with step_control = "
                    "'adaptive'. → case.wear.step_change_measure")
    limits: LimitsSection = Field(
        default_factory=LimitsSection,
        description="[wear.limits]: the EN 15313 limits (920 mm wheel, assumed values [A]) and "
                    "which of them stop an until = 'reprofile' run. Default: the defaults of its "
                    "keys. → case.wear.limits (LimitsCase, SI)")

    @model_validator(mode="after")
    def _one_mileage(self) -> "WearSection":
        if self.mileage_km is not None and self.trips is not None:
            raise KeyedError("trips", "give at most one of wear.mileage_km and wear.trips")
        if self.until == "reprofile":
            for key in ("mileage_km", "trips"):
                if getattr(self, key) is not None:
                    raise KeyedError(key, "with until = 'reprofile' the run stops at the first EN 15313 "
                                          "limit; cap it with max_mileage_km instead")
        elif self.max_mileage_km is not None:
            raise KeyedError("max_mileage_km", "only used with until = 'reprofile' (until is 'mileage': "
                                               "give mileage_km or trips)")
        if self.step_control == "fixed":
            for key in ("step_max_mm", "step_growth", "step_change_tolerance", "step_change_measure"):
                if getattr(self, key) is not None:
                    raise KeyedError(key, "only used with step_control = 'adaptive'")
        elif self.step_max_mm is not None and self.step_max_mm < self.step_mm:
            raise KeyedError("step_max_mm", f"must be >= step_mm = {self.step_mm:g}, got {self.step_max_mm:g}")
        return self


class SolverSection(BaseModel):
    """``[solver]``: the implicit time integrator of the dynamics."""

    model_config = _STRICT

    step_s: float = Field(
        0.005, ge=1e-4, le=1e-2,
        description="Time step of the implicit (generalized-alpha) integrator [s], in [1e-4, 1e-2]. "
                    "Default 0.005. → case.solver.step [s]")
    spectral_radius: float = Field(
        0.7, ge=0.5, le=1.0,
        description="Spectral radius at infinity of the generalized-alpha integrator [-], in [0.5, 1] "
                    "(1 = no numerical damping: the unresolved flange impacts then grow; the tare wagon "
                    "derails on the R 150 m S-curve at 1.0 at every step down to 1.25 ms, and at 0.9 at "
                    "5 ms). Default 0.7. → case.solver.spectral_radius")
    step_halvings: int = Field(
        1, ge=0, le=3, strict=True,
        description="How often a dynamics pass that derails or whose solver fails is run again from "
                    "its start at half the step, before the failure stands, in [0, 3]. A failure "
                    "that is gone at half the step was the integrator's (unresolved flange impacts); "
                    "each retry is logged as a warning. Default 1. → case.solver.step_halvings")
    lift_limit_mm: float = Field(
        28.0, gt=0.0, le=100.0,
        description="Wheel lift off the rail [mm] that stops a dynamics pass as a derailment (and "
                    "starts the half-step retry), in (0, 100]. Default 28 (the S1002 flange height). "
                    "→ case.solver.lift_limit [m]")
    long_step_s: float | None = Field(
        None, gt=0.0, le=0.02,
        description="A longer time step [s] for the straight and gently curved zones of the line "
                    "(|R| >= long_step_min_radius_m within 30 m of the car body, zones >= 100 m; "
                    "wagon_model.step_schedule), in (0, 0.02]; step_s stays the step elsewhere. "
                    "Default none (step_s everywhere). → case.solver.long_step [s] or None")
    long_step_min_radius_m: float = Field(
        400.0, gt=0.0,
        description="Smallest curve radius [m] run at long_step_s. Default 400. "
                    "→ case.solver.long_step_min_radius [m]")

    @model_validator(mode="after")
    def _long_step_not_shorter(self):
        if self.long_step_s is not None and self.long_step_s < self.step_s:
            raise KeyedError("long_step_s", f"must be >= step_s ({self.step_s:g} s), got {self.long_step_s:g} s")
        return self


class OutputSection(BaseModel):
    """``[output]``: where and what to write."""

    model_config = _STRICT

    folder: str = Field(
        "out",
        description="Result folder. A relative folder is relative to the CURRENT DIRECTORY at run "
                    "time, NOT to the case file's folder. Default 'out'. → case.output.folder (Path, "
                    "as given)")
    sample_every_m: float = Field(
        0.1, gt=0.0, le=5.0,
        description="Distance between recorded contact samples along the track [m], in (0, 5]. "
                    "Default 0.1. → case.output.sample_every [m]")
    thin_samples: int = Field(
        10, ge=1,
        description="Keep every n-th contact sample of the last iteration in the result file [-], "
                    "int >= 1. Default 10. → case.output.thin_samples")
    figures: bool = Field(
        True, description="Write the figures (PNG) beside the result file. Default true. "
                          "→ case.output.figures")
    profiles_at_km: list[float] = Field(
        default_factory=list, max_length=50,
        description="Mileages [km] at which the worn profiles are kept and drawn (the paper's Fig. 14b: "
                    "[5000, 10000]), each > 0, increasing: a wear step ends exactly there (a mileage "
                    "the run does not reach is left out). Default: none. → case.output.profiles_at [m]")
    checkpoint: bool = Field(
        True, description="Keep the run's state after every wear step but the last in "
                          "<folder>/<case>.checkpoint.h5 (atomically), so that an interrupted run "
                          "resumes from it (railwear run resumes by default, --no-resume starts "
                          "afresh); removed when the run is complete. Default true. "
                          "→ case.output.checkpoint")

    @field_validator("profiles_at_km")
    @classmethod
    def _increasing(cls, value: list[float]) -> list[float]:
        for i, v in enumerate(value):
            if not v > 0.0:
                raise KeyedError((i,), f"must be a mileage > 0 km, got {v:g}")
            if i and v <= value[i - 1]:
                raise KeyedError((i,), f"must increase: {v:g} follows {value[i - 1]:g}")
        return value

    @field_validator("folder")
    @classmethod
    def _folder(cls, value: str) -> str:
        if not value.strip():
            raise ValueError("empty folder name")
        return value


class LegSection(BaseModel):
    """One leg of a traffic cycle in ``[traffic] legs``."""

    model_config = _STRICT

    direction: Literal["forward", "reverse"] = Field(
        description="Running direction of the leg along the line file's chainage: 'forward' = "
                    "increasing chainage (ruebeland.csv: Blankenburg → Rübeland), 'reverse' = back "
                    "(Rübeland → Blankenburg), with the wheelset order reversed (the wagon is not "
                    "turned). REQUIRED. → case.traffic.legs[i][0]")
    load: Literal["tare", "laden"] = Field(
        description="Load state of the wagon on this leg, 'tare' or 'laden' (the leg's wagon is built "
                    "with it; vehicle.load is the load of the checks). REQUIRED. → case.traffic.legs[i][1]")


class TrafficSection(BaseModel):
    """``[traffic]``: the traffic cycle, a sequence of legs over the stretch (issue 19)."""

    model_config = _STRICT

    legs: list[LegSection] = Field(
        min_length=1, max_length=8,
        description="The legs of one cycle, in order, e.g. the limestone traffic of the Rübeland line "
                    "[{direction = 'reverse', load = 'laden'}, {direction = 'forward', load = 'tare'}] "
                    "(laden from the quarries at Rübeland down to Blankenburg, empty back). 1 … 8 "
                    "legs. One wear step runs the whole cycle: its wear, summed over the legs, is "
                    "scaled to the depth step, so the cycle's mix of legs is kept. The same 8 profiles "
                    "(1L … 4R) wear on every leg. Not with wear.round_trip; line.direction stays "
                    "'forward'. REQUIRED in [traffic]. → case.traffic.legs")


class CaseFile(BaseModel):
    """A whole case file (tables ``[vehicle]`` and ``[line]`` are required, the rest optional)."""

    model_config = _STRICT

    vehicle: VehicleSection = Field(description="[vehicle] table (required: vehicle.load)")
    wheel: WheelSection = Field(default_factory=WheelSection, description="[wheel] table")
    rail: RailSection = Field(default_factory=RailSection, description="[rail] table")
    line: LineSection = Field(description="[line] table (required: line.file)")
    track: TrackSection = Field(default_factory=TrackSection, description="[track] table")
    contact: ContactSection = Field(default_factory=ContactSection, description="[contact] table")
    wear: WearSection = Field(default_factory=WearSection, description="[wear] table")
    solver: SolverSection = Field(default_factory=SolverSection, description="[solver] table")
    output: OutputSection = Field(default_factory=OutputSection, description="[output] table")
    traffic: TrafficSection | None = Field(None, description="[traffic] table (optional): the legs of a "
                                                             "traffic cycle")

    @model_validator(mode="after")
    def _traffic(self) -> "CaseFile":
        if self.traffic is None:
            return self
        if self.wear.round_trip:
            raise KeyedError("wear.round_trip", "give either wear.round_trip or [traffic] legs, not both "
                                                "(a round trip is the legs forward and reverse)")
        if self.line.direction != "forward":
            raise KeyedError("line.direction", "with [traffic] legs each leg gives its direction along the "
                                               "line file's chainage: leave line.direction at 'forward'")
        for i, leg in enumerate(self.traffic.legs):
            if leg.load != self.vehicle.load:
                problem = self.vehicle.wagon_problem(leg.load)
                if problem is not None:
                    raise KeyedError(("traffic", "legs", i, "load"),
                                     f"the wagon cannot be built {leg.load}: vehicle.{problem[0]}: {problem[1]}")
        return self


# =============================================================================================
# run object (SI)
# =============================================================================================
@dataclass(frozen=True)
class VehicleCase:
    """Vehicle of the run (SI)."""

    load: str                                   #: 'tare' | 'laden'
    k_outer: float                              #: outer spring stiffness per spring set [N/m]
    k_inner: float                              #: inner spring stiffness per spring set [N/m]
    primary_overrides: dict = field(default_factory=dict, hash=False)  #: PrimarySuspension field → SI value
    wagon_overrides: dict = field(default_factory=dict, hash=False)    #: SgnssWagon field → SI value
    side_bearer_overrides: dict = field(default_factory=dict, hash=False)   #: SideBearer field → SI value
    centre_pivot_overrides: dict = field(default_factory=dict, hash=False)  #: CentrePivot field → SI value


@dataclass(frozen=True)
class WheelCase:
    """Wheel profile(s). Runner rule: ``file`` if set, else ``s1002_scaled(a)``; then ``per_wheel``."""

    profile: str | None     #: canonical name ('S1002', 'S1002A103'); None for a file or a non-integer 100·a
    a: float | None         #: profile factor [-] (from the name when a name is given); None for a file
    file: Path | None       #: absolute path of the wheel profile file, or None
    per_wheel: dict = field(default_factory=dict, hash=False)  #: '1L'…'4R' → profile name or absolute file path


@dataclass(frozen=True)
class RailCase:
    """Rail profile (SI)."""

    profile: str            #: '60E1' | 'UIC60' | '60E2'
    inclination: str        #: as written, e.g. '1:40', or 'line' (follow the line file)
    inclination_rad: float | None  #: inclination angle [rad]; None for 'line'
    file: Path | None       #: absolute path of a measured rail profile, or None


@dataclass(frozen=True)
class LineCase:
    """Line and stretch (SI)."""

    file: Path                                  #: absolute path of the line file
    stretch: tuple[float, float] | None         #: (s0, s1) chainage [m], or None = whole line
    direction: str                              #: 'forward' | 'reverse'
    v_stop: float = 10.0 / 3.6                  #: speed at stop / reversal markers [m/s]


@dataclass(frozen=True)
class TrackCase:
    """Track (SI)."""

    irregularity: str       #: 'none' | 'low' | 'high'
    seed: int               #: irregularity seed
    model: str              #: 'rigid' | 'discrete'
    gauge: float            #: nominal gauge [m]
    flange_back: float      #: wheelset flange-back spacing [m]


@dataclass(frozen=True)
class ContactCase:
    """Contact model (SI)."""

    mu: float                   #: friction coefficient [-]
    grid: tuple[int, int]       #: FaStrip/FASTSIM discretisation (nx, ny)
    creep_law: str              #: 'fastrip-table'
    method: str                 #: 'fastrip' | 'fastsim' | 'fastsim-parabolic'


@dataclass(frozen=True)
class WearCase:
    """Wear model (SI)."""

    law: str                    #: 'usfd' | 'usfd-continuous' | 'archard'
    step: float                 #: max wear depth per update step [m]
    smoothing_fraction: float   #: smoothing window / width of the step's wear band [-]
    smoothing_passes: int       #: moving-average passes
    mileage: float | None       #: total distance [m], or None (then trips, or one trip)
    trips: int | None           #: number of trips, or None
    round_trip: bool            #: a trip is out and back
    sampling: str = "adaptive"  #: 'all' | 'adaptive' (patches solved by the wear model)
    sampling_tolerance: float = 0.1     #: relative tolerance of the adaptive sampling [-]
    sampling_y_tolerance: float = 1e-3  #: contact-position tolerance [m]
    sampling_spacing: float = 1.0       #: longest distance sharing one patch solution [m]
    until: str = "mileage"              #: 'mileage' | 'reprofile'
    max_mileage: float | None = None    #: cap of an until = 'reprofile' run [m] (None otherwise)
    max_steps: int = 2000               #: most wear steps [-]
    step_control: str = "fixed"         #: 'fixed' | 'adaptive'
    step_max: float = DEFAULT_STEP_MAX_MM * 1e-3            #: largest adaptive step [m]
    step_growth: float = DEFAULT_STEP_GROWTH                #: adaptive growth factor [-]
    step_change_tolerance: float = DEFAULT_STEP_CHANGE_TOLERANCE  #: adaptive tolerance [-]
    step_change_measure: str = "all_wheels"  #: 'all_wheels' | 'largest_wheel' (wear.step_control)
    limits: "LimitsCase" = field(default_factory=lambda: LimitsCase())  #: the EN 15313 limits (SI)


@dataclass(frozen=True)
class LimitsCase:
    """EN 15313 limits of the 920 mm wheel, **assumed values [A]** (:class:`LimitsSection`), SI."""

    sh_max: float = 0.036       #: [m]
    sd_min: float = 0.022       #: [m]
    sd_max: float = 0.033       #: [m]
    qr_min: float = 0.0065      #: [m]
    stop_on: tuple = LIMIT_NAMES  #: the limits that stop an until = 'reprofile' run


@dataclass(frozen=True)
class TrafficCase:
    """The traffic cycle: ``legs`` ((direction, load), …) along the line file's chainage. Always
    set: from [traffic], from wear.round_trip ((line.direction, load), (the other, load)), or the
    one leg (line.direction, vehicle.load)."""

    legs: tuple
    from_table: bool = False    #: given in [traffic] (else derived)


@dataclass(frozen=True)
class SolverCase:
    """Time integrator (SI)."""

    step: float                 #: time step [s]
    spectral_radius: float      #: generalized-alpha rho_inf [-]
    step_halvings: int = 1      #: re-runs of a failed pass at half the step [-]
    lift_limit: float = 28e-3           #: wheel lift that stops a pass as a derailment [m]
    long_step: float | None = None      #: step of the gentle zones [s], or None
    long_step_min_radius: float = 400.0  #: smallest radius run at long_step [m]


@dataclass(frozen=True)
class OutputCase:
    """Output (SI)."""

    folder: Path                #: result folder, as given (relative to the cwd at run time)
    sample_every: float         #: contact-sample spacing along the track [m]
    thin_samples: int           #: keep every n-th sample of the last iteration
    figures: bool               #: write figures
    profiles_at: tuple = ()     #: mileages [m] at which the worn profiles are kept and drawn
    checkpoint: bool = True     #: keep a checkpoint after every wear step but the last


@dataclass(frozen=True)
class Case:
    """One validated run, SI units. Build with :func:`load_case` / :func:`parse_case`.

    ``name`` is the case file's stem, ``source`` its path string. ``raw`` is the validated file
    schema (:class:`CaseFile`, file units, absolute paths) used by :meth:`with_overrides` and
    :meth:`to_toml`; it is not part of equality.
    """

    name: str
    source: str
    vehicle: VehicleCase
    wheel: WheelCase
    rail: RailCase
    line: LineCase
    track: TrackCase
    contact: ContactCase
    wear: WearCase
    solver: SolverCase
    output: OutputCase
    traffic: TrafficCase
    raw: CaseFile = field(repr=False, compare=False, hash=False)
    base_dir: str = field(default="", repr=False, compare=False)

    # ---- construction ------------------------------------------------------------------
    @classmethod
    def _from_raw(cls, raw: CaseFile, source: str, base_dir: Path) -> "Case":
        from railwear.contact.profiles import parse_inclination, parse_wheel_name

        v, w, r, ln = raw.vehicle, raw.wheel, raw.rail, raw.line
        t, c, we, so, o = raw.track, raw.contact, raw.wear, raw.solver, raw.output
        if w.file is not None:
            profile, a = None, None
        elif w.profile is not None:
            profile, a = w.profile, parse_wheel_name(w.profile)
        else:
            a = float(w.a)
            pct = round(a * 100.0)
            profile = (("S1002" if pct == 100 else f"S1002A{pct:03d}")
                       if abs(a * 100.0 - pct) < 1e-9 else None)
        return cls(
            name=Path(source).stem,
            source=str(source),
            vehicle=VehicleCase(load=v.load, k_outer=v.k_outer_kN_per_m * 1e3,
                                k_inner=v.k_inner_resolved * 1e3,
                                primary_overrides=dict(v.primary), wagon_overrides=dict(v.wagon),
                                side_bearer_overrides=dict(v.side_bearer),
                                centre_pivot_overrides=dict(v.centre_pivot)),
            wheel=WheelCase(profile=profile, a=a, file=Path(w.file) if w.file else None,
                            per_wheel=dict(w.per_wheel)),
            rail=RailCase(profile=r.profile, inclination=r.inclination,
                          inclination_rad=(None if r.inclination == "line"
                                           else float(parse_inclination(r.inclination))),
                          file=Path(r.file) if r.file else None),
            line=LineCase(file=Path(ln.file),
                          stretch=(None if ln.stretch_km is None
                                   else (ln.stretch_km[0] * 1e3, ln.stretch_km[1] * 1e3)),
                          direction=ln.direction, v_stop=ln.v_stop_kmh / 3.6),
            track=TrackCase(irregularity=t.irregularity, seed=t.seed, model=t.model,
                            gauge=t.gauge_mm * 1e-3, flange_back=t.flange_back_mm * 1e-3),
            contact=ContactCase(mu=c.mu, grid=(c.fastrip_grid[0], c.fastrip_grid[1]),
                                creep_law=c.creep_law, method=c.method),
            wear=WearCase(law=we.law, step=we.step_mm * 1e-3, smoothing_fraction=we.smoothing_fraction,
                          smoothing_passes=we.smoothing_passes,
                          mileage=None if we.mileage_km is None else we.mileage_km * 1e3,
                          trips=we.trips, round_trip=we.round_trip, sampling=we.sampling,
                          sampling_tolerance=we.sampling_tolerance,
                          sampling_y_tolerance=we.sampling_y_tolerance_mm * 1e-3,
                          sampling_spacing=we.sampling_spacing_m, until=we.until,
                          max_mileage=(None if we.until != "reprofile" else
                                       (we.max_mileage_km or DEFAULT_MAX_MILEAGE_KM) * 1e3),
                          max_steps=we.max_steps, step_control=we.step_control,
                          step_max=(we.step_max_mm or max(DEFAULT_STEP_MAX_MM, we.step_mm)) * 1e-3,
                          step_growth=we.step_growth or DEFAULT_STEP_GROWTH,
                          step_change_tolerance=we.step_change_tolerance or DEFAULT_STEP_CHANGE_TOLERANCE,
                          step_change_measure=we.step_change_measure or "all_wheels",
                          limits=LimitsCase(sh_max=we.limits.sh_max_mm / 1e3, sd_min=we.limits.sd_min_mm / 1e3,
                                            sd_max=we.limits.sd_max_mm / 1e3, qr_min=we.limits.qr_min_mm / 1e3,
                                            stop_on=tuple(we.limits.stop_on))),
            solver=SolverCase(step=so.step_s, spectral_radius=so.spectral_radius, step_halvings=so.step_halvings,
                              long_step=so.long_step_s, long_step_min_radius=so.long_step_min_radius_m,
                              lift_limit=so.lift_limit_mm * 1e-3),
            output=OutputCase(folder=Path(o.folder), sample_every=o.sample_every_m,
                              thin_samples=o.thin_samples, figures=o.figures,
                              profiles_at=tuple(round(km * 1e3, 3) for km in o.profiles_at_km), checkpoint=o.checkpoint),
            traffic=_traffic_case(raw),
            raw=raw,
            base_dir=str(base_dir),
        )

    # ---- sweeps ------------------------------------------------------------------------
    def with_overrides(self, dotted: dict) -> "Case":
        """Copy with keys set by dotted FILE key path, re-validated (the sweep runner uses this).

        ``{"vehicle.k_outer_kN_per_m": 600, "wheel.a": 1.03, "wear.trips": 3}`` — paths and units
        are those of the case file. A value ``None`` removes the key (back to its default). Setting
        one of the exclusive keys wheel.profile / wheel.a / wheel.file (or wear.mileage_km /
        wear.trips) drops the others of its group; wear.until = "reprofile" drops mileage_km and
        trips, "mileage" drops max_mileage_km, wear.step_control = "fixed" drops the adaptive
        step's keys (unless the same override sets them). Relative paths resolve against the case file's
        folder. Raises :class:`ConfigError` (key path of the override, "(override)" in the reason).
        """
        data = _dump(self.raw)
        for path, value in dotted.items():
            keys = str(path).split(".")
            if not all(keys):
                raise ConfigError(self.source, str(path), "bad key path (override)")
            node = data
            for i, k in enumerate(keys[:-1]):
                nxt = node.get(k)
                if nxt is None:
                    nxt = node[k] = {}
                if not isinstance(nxt, dict):
                    raise ConfigError(self.source, str(path),
                                      f"{'.'.join(keys[:i + 1])} is not a table (override)")
                node = nxt
            leaf = keys[-1]
            for table, group in _EXCLUSIVE:
                if len(keys) == 2 and keys[0] == table and leaf in group and value is not None:
                    for other in group:
                        if other != leaf:
                            node.pop(other, None)
            if len(keys) == 2 and keys[0] == "wear" and (leaf, value) in _DROPPED_BY:
                for other in _DROPPED_BY[(leaf, value)]:
                    if f"wear.{other}" not in dotted:
                        node.pop(other, None)
            if value is None:
                node.pop(leaf, None)
            else:
                node[leaf] = list(value) if isinstance(value, tuple) else value
        return _validate(data, self.source, Path(self.base_dir or Path.cwd()),
                         overridden={str(p) for p in dotted})

    # ---- echo --------------------------------------------------------------------------
    def to_toml(self) -> str:
        """The case as TOML (file keys and units, every value incl. defaults, absolute paths).

        ``parse_case(case.to_toml(), source=case.source) == case``.
        """
        data = _dump(self.raw)
        lines = [f"# railwear case '{self.name}' (from {self.source}); file units, absolute paths",
                 "# output.folder is relative to the current directory at run time"]
        for table in CaseFile.model_fields:
            if table in data:           # an optional table not given ([traffic]) is not echoed
                _emit_table(lines, table, data[table])
        return "\n".join(lines) + "\n"


def _traffic_case(raw: CaseFile) -> TrafficCase:
    if raw.traffic is not None:
        return TrafficCase(tuple((leg.direction, leg.load) for leg in raw.traffic.legs), from_table=True)
    d, load = raw.line.direction, raw.vehicle.load
    if raw.wear.round_trip:
        return TrafficCase(((d, load), ("reverse" if d == "forward" else "forward", load)))
    return TrafficCase(((d, load),))


# =============================================================================================
# loading / validation
# =============================================================================================
def load_case(path) -> Case:
    """Read and validate a TOML case file; raises :class:`ConfigError` (one line)."""
    path = Path(path)
    text = read_toml_text(path, "case", ConfigError, MAX_CASE_BYTES)
    return parse_case(text, source=str(path), base_dir=path.resolve().parent)


def same_case(stored_toml: str, case: Case) -> bool:
    """Whether the case echo ``stored_toml`` (a result file's ``case_toml``) describes ``case``:
    the same text, or the same values once read with this railwear's schema (an echo written
    before a key was added to the schema reads that key's default, so a result of an unchanged
    case is not taken for stale). The names are not compared (a sweep renames its runs)."""
    if stored_toml == case.to_toml():
        return True
    try:
        stored = parse_case(stored_toml, source=case.source, base_dir=case.base_dir or None)
    except (ConfigError, ValueError, TypeError):
        return False
    return dataclasses.replace(stored, name=case.name, source=case.source) == case


#: what a checkpoint's case may differ in and still resume: where the run stops and what it
#: writes, none of the physics of a step already taken (cases.checkpoint)
RESUME_FREE_KEYS = {"wear": ("mileage", "trips", "until", "max_mileage", "max_steps", "limits"),
                    "output": ("figures", "thin_samples", "profiles_at")}


def resumable_case(stored_toml: str, case: Case) -> bool:
    """Whether a checkpoint written for the case echo ``stored_toml`` may resume ``case``:
    :func:`same_case` up to :data:`RESUME_FREE_KEYS` (a longer target, a higher max_steps or
    another limit does not discard the steps already taken)."""
    if same_case(stored_toml, case):
        return True
    try:
        stored = parse_case(stored_toml, source=case.source, base_dir=case.base_dir or None)
    except (ConfigError, ValueError, TypeError):
        return False
    free = {sec: dataclasses.replace(getattr(stored, sec), **{k: getattr(getattr(case, sec), k) for k in keys})
            for sec, keys in RESUME_FREE_KEYS.items()}
    return dataclasses.replace(stored, name=case.name, source=case.source, **free) == case


def parse_case(text: str, source: str = "<string>", base_dir=None) -> Case:
    """Validate the TOML ``text`` of a case; relative paths resolve against ``base_dir`` (default:
    the current directory). ``source`` names the case in errors and gives ``case.name``."""
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(source, "(syntax)", f"invalid TOML: {exc}") from None
    base = Path(base_dir).resolve() if base_dir is not None else Path.cwd()
    return _validate(data, source, base)


def _validate(data: dict, source: str, base_dir: Path, overridden: set[str] = frozenset()) -> Case:
    try:
        raw = CaseFile.model_validate(data, context={"base_dir": base_dir})
    except ValidationError as exc:
        key, reason = first_error(exc, CaseFile)
        if overridden and any(key == p or key.startswith(p + ".") or key.startswith(p + "[")
                              or p.startswith(key + ".")
                              for p in overridden):
            reason += " (override)"
        raise ConfigError(source, key, reason) from None
    return Case._from_raw(raw, source, base_dir)


# =============================================================================================
# TOML writing (small: the schema only has scalars, arrays of scalars and nested tables)
# =============================================================================================
def _dump(raw: CaseFile) -> dict:
    """Plain nested dict of the validated schema, ``None`` values dropped."""
    def clean(obj):
        if isinstance(obj, dict):
            return {k: clean(v) for k, v in obj.items() if v is not None}
        if isinstance(obj, (list, tuple)):
            return [clean(v) for v in obj]
        return obj
    return clean(raw.model_dump(mode="python"))


def _toml_key(key: str) -> str:
    if key and all(ch.isascii() and (ch.isalnum() or ch in "_-") for ch in key):
        return key
    return json.dumps(key, ensure_ascii=False)


def _toml_value(value) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if not math.isfinite(value):
            raise ValueError(f"cannot write non-finite float {value!r}")
        text = repr(value)
        return text if any(ch in text for ch in ".en") else text + ".0"
    if isinstance(value, str):
        return json.dumps(value, ensure_ascii=False)
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    if isinstance(value, dict):         # an inline table (the legs of [traffic])
        return "{" + ", ".join(f"{_toml_key(k)} = {_toml_value(v)}" for k, v in value.items()) + "}"
    raise TypeError(f"cannot write {type(value).__name__} to TOML")


def _emit_table(lines: list[str], name: str, table: dict) -> None:
    scalars = {k: v for k, v in table.items() if not isinstance(v, dict)}
    subs = {k: v for k, v in table.items() if isinstance(v, dict)}
    lines.append("")
    lines.append(f"[{name}]")
    for k, v in scalars.items():
        lines.append(f"{_toml_key(k)} = {_toml_value(v)}")
    for k, v in subs.items():
        if v:
            _emit_table(lines, f"{name}.{_toml_key(k)}", v)
