"""The sweep file: its TOML schema (pydantic v2, strict), :class:`SweepError`, and the validated
:class:`Sweep` with its :class:`RunSpec` runs (read by :func:`cases.sweep.load.load_sweep`).

A **sweep file** (TOML) names the base case, the parameters (dotted case-file key paths, in the
case file's units), the design, the summary fields to collect and the execution settings::

    base_case = "ruebeland_s1002.toml"            # relative to the sweep file
    name = "paper_12x6"                           # optional; default: the sweep file's stem

    [[parameters]]
    path = "wheel.a"                  # dotted key of the case file (file units)
    bounds = [0.94, 1.05]             # lower, upper (inclusive)
    count = 12                        # levels of a full grid (0.94, 0.95, …, 1.05)
    # name = "a"                      # table column; default: the last part of path
    # values = [0.94, 0.97, 1.0]      # explicit levels instead of bounds + count
    # integer = true                  # round to int (e.g. wear.trips)

    [[parameters]]
    path = "vehicle.k_outer_kN_per_m"
    bounds = [298.0, 798.0]
    count = 6

    [design]
    kind = "full-grid"                # "full-grid" | "uniform" | "lhs" | "list" | "adaptive"
    # count = 20                      # runs of a uniform design / Latin hypercube
    # seed = 0                        # seed of the uniform design (large n) / LHS
    # criterion = "ese"               # SMT LHS criterion of kind = "lhs"
    # points = [[1.0, 498.0], …]      # kind = "list": one row per run (else: zip of the values)

    [overrides]                       # optional: set in every run (file units)
    "line.stretch_km" = [0.0, 0.5]

    [outputs]
    fields = ["total_wear_area_mm2", "wear_area_mm2.1L", "mileage_km"]

    [checks]                          # optional: acceptance checks per run (column critical_speed_kmh)
    stability = true                  # EN 14363 deceleration method on each run's wagon and wheels
    # load = "tare"                   # load state of the checks (the paper: tare)
    # v_start_kmh = 110.0, v_end_kmh = 30.0, deceleration = 0.2, hold_m = 150.0, y0_mm = 7.0

    [execution]
    retries = 1                       # extra attempts after a crash (not after a model failure)
    folder = "out/sweeps/paper_12x6"  # relative to the CURRENT directory (like case output folders)

The runs of a :class:`Sweep` are made by :func:`cases.sweep.designs.expand`; run ``<sweep>_<id>``
writes ``<folder>/<sweep>_<id>.h5``, the sweep its tables (:meth:`Sweep.table_paths`).

An **adaptive** design (``kind = "adaptive"``, beyond the paper) does not list its runs: it starts
from a ``count``-point Latin hypercube and adds runs by Kriging rounds until the optimum of
``output`` moves by less than ``tolerance`` (:mod:`surrogate.adaptive` has the exact rule; the
rounds are run by :mod:`cases.sweep.adaptive`). Its parameters need ``bounds`` (no ``count``, no
``values``, not ``integer``)::

    [design]
    kind = "adaptive"
    count = 12                        # initial LHS, >= number of parameters + 2; default 12
    seed = 0                          # LHS, optimiser and infill candidates; default 0
    criterion = "ei"                  # "ei" (expected improvement) | "mse" (largest variance)
    batch = 1                         # runs added per round; default 1
    max_runs = 40                     # runs in all (failed runs count); default 40
    output = "total_wear_area_mm2"    # the column minimised, one of [outputs]; default total_wear_area_mm2
    # patience = 1                    # rounds in a row within the tolerance that stop; default 1
    # noise = "fitted"                # the Kriging smooths the runs' scatter; default "none" (interpolates)
    [design.tolerance]                # per parameter, file units; default 2 % of its range
    a = 0.002                         # by column name or path ("wheel.a" = 0.002), or a list
    k_outer_kN_per_m = 10.0           # in [[parameters]] order: tolerance = [0.002, 10.0]

``batch`` defaults to 1, not to the number of workers: the rounds, and so the runs and their ids,
depend on the sweep file only, so that a sweep resumed on another cluster recomputes the same
rounds. ``batch = N`` keeps N workers busy (the N points of a round are chosen together, each
believed at its prediction, :mod:`surrogate.infill`), usually at the price of more runs in all.
"""
from __future__ import annotations

import difflib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field, field_validator, model_validator

from railwear.cases.validation import KeyedError
from railwear.errors import RailwearError

__all__ = ["SweepError", "SweepFile", "ParameterSection", "DesignSection", "OutputsSection", "ChecksSection",
           "ExecutionSection", "Parameter", "RunSpec", "Sweep", "SUMMARY_FIELDS", "CHECK_FIELDS",
           "TABLE_FIXED_COLUMNS", "ADAPTIVE_KEYS", "ADAPTIVE_DEFAULTS"]

#: numeric ResultSummary fields that can be collected (wear_area_mm2 also as wear_area_mm2.<wheel>;
#: reprofile_km: the first EN 15313 limit of the wheels, limit_km.<limit>: the mileage at which the
#: first wheel reached that limit, NaN when not reached; projected_km: a run that reached none, the
#: first limit projected from its trend, an extrapolation)
SUMMARY_FIELDS = ("total_wear_area_mm2", "mileage_km", "wall_time_s", "n_iterations", "wear_area_mm2",
                  "reprofile_km", "limit_km", "projected_km")
#: the sub-fields of the tables among SUMMARY_FIELDS (wheels; the limits of wear.limits.LIMIT_NAMES)
SUMMARY_SUBFIELDS = {"wear_area_mm2": ("1L", "1R", "2L", "2R", "3L", "3R", "4L", "4R"),
                     "limit_km": ("Sh_max", "Sd_min", "Sd_max", "qR_min")}
#: output columns filled by the ``[checks]`` of a sweep (not ResultSummary fields)
CHECK_FIELDS = ("critical_speed_kmh",)
#: non-input / non-output columns of the results table
TABLE_FIXED_COLUMNS = ("run_id", "case", "status", "reason", "wall_time_s", "result_file")


# =============================================================================================
# errors
# =============================================================================================
class SweepError(RailwearError, ValueError):
    """A sweep file is unusable. ``str()`` is one line ``file: key.path: reason``."""

    def __init__(self, file, key: str, reason: str):
        self.file, self.key = str(file), key
        self.reason = " ".join(str(reason).split())
        super().__init__(f"{self.file}: {self.key}: {self.reason}")


# =============================================================================================
# file schema
# =============================================================================================
_STRICT = ConfigDict(extra="forbid", strict=True, allow_inf_nan=False, frozen=True)
Scalar = bool | int | float | str


class ParameterSection(BaseModel):
    """One ``[[parameters]]`` entry: a case key varied by the design."""

    model_config = _STRICT

    path: str = Field(description="Dotted key path of the case file, in its units "
                                  "(e.g. 'wheel.a', 'vehicle.k_outer_kN_per_m'). REQUIRED.")
    name: str | None = Field(None, description="Column name in the results table; default the last "
                                               "part of path ('a', 'k_outer_kN_per_m').")
    bounds: list[float] | None = Field(None, description="[lower, upper], lower < upper (inclusive). "
                                                         "Needed by uniform / lhs.")
    values: list[Scalar] | None = Field(None, description="Explicit levels (full-grid) or run values "
                                                          "(list design, zipped).")
    count: int | None = Field(None, ge=2, description="Levels of a full grid between the bounds, >= 2.")
    integer: bool = Field(False, description="Round design values to integers (int case keys).")

    @field_validator("path")
    @classmethod
    def _path(cls, value: str) -> str:
        if not value or not all(value.split(".")) or value != value.strip():
            raise ValueError(f"bad dotted key path {value!r}")
        return value

    @field_validator("bounds")
    @classmethod
    def _bounds(cls, value):
        if value is None:
            return value
        if len(value) != 2:
            raise ValueError(f"must be [lower, upper], got {len(value)} numbers")
        if not value[0] < value[1]:
            raise ValueError(f"lower {value[0]:g} must be < upper {value[1]:g}")
        return value

    @field_validator("values")
    @classmethod
    def _values(cls, value):
        if value is not None and len(value) < 1:
            raise ValueError("empty list of values")
        return value

    @model_validator(mode="after")
    def _levels(self) -> "ParameterSection":
        if self.values is not None and (self.bounds is not None or self.count is not None):
            key = "bounds" if self.bounds is not None else "count"
            raise KeyedError(key, "give either values or bounds (+ count), not both")
        if self.values is None and self.bounds is None:
            raise KeyedError("bounds", "give bounds = [lower, upper] or values = [...]")
        return self

    @property
    def column(self) -> str:
        return self.name or self.path.rsplit(".", 1)[-1]


class DesignSection(BaseModel):
    """``[design]``: how the parameters are combined into runs (``adaptive``: see the module doc)."""

    model_config = _STRICT

    kind: Literal["full-grid", "uniform", "lhs", "list", "adaptive"] = Field(
        "full-grid", description="full-grid | uniform | lhs | list | adaptive; default full-grid.")
    count: int | None = Field(None, ge=2, description="Number of runs of a uniform / lhs design, >= 2; "
                                                      "adaptive: size of the initial LHS (default 12).")
    seed: int = Field(0, ge=0, description="Seed of the uniform design (large sizes), the LHS and the "
                                           "adaptive rounds; default 0.")
    criterion: str | None = Field(
        None, description="lhs: SMT LHS criterion (center, maximin, centermaximin, correlation, ese; "
                          "default 'ese'); adaptive: infill criterion (ei, mse; default 'ei').")
    points: list[list[Scalar]] | None = Field(
        None, description="kind = 'list': one row of parameter values per run (parameter order).")
    batch: int | None = Field(None, ge=1, description="adaptive: runs proposed per round, >= 1; default 1 "
                                                      "(the rounds do not depend on the cluster's size).")
    tolerance: list[float] | dict[str, float] | None = Field(
        None, description="adaptive: stop when the optimum moves by less than this per parameter "
                          "(file units): a list in [[parameters]] order, or a table by column name or "
                          "path; default 2 % of each parameter's range.")
    max_runs: int | None = Field(None, ge=2, description="adaptive: most runs in all (failed ones count), "
                                                         ">= count; default 40.")
    patience: int | None = Field(None, ge=1, description="adaptive: consecutive rounds within the tolerance "
                                                         "that stop; default 1.")
    output: str | None = Field(None, description="adaptive: the output column minimised; default "
                                                 "'total_wear_area_mm2'.")
    noise: Literal["none", "fitted"] | None = Field(
        None, description="adaptive: the Kriging interpolates the runs ('none', default, the paper) or "
                          "fits their noise variance and smooths them ('fitted'; EI then improves on "
                          "the smallest fitted value).")

    @field_validator("tolerance", mode="before")
    @classmethod
    def _tolerance(cls, value):
        """A list or a table of positive finite numbers (checked here, so that an error names the
        element, not a member of the union)."""
        import math

        if value is None:
            return value
        if isinstance(value, list):
            items = list(enumerate(value))
        elif isinstance(value, dict):
            items = list(value.items())
        else:
            raise ValueError(f"must be an array (in [[parameters]] order) or a table (by parameter), "
                             f"got {value!r}")
        for key, v in items:
            if isinstance(v, bool) or not isinstance(v, (int, float)):
                raise KeyedError((key,), f"must be a number, got {v!r}")
            if not math.isfinite(v) or v <= 0:
                raise KeyedError((key,), f"must be a positive number, got {v!r}")
        return value

    @model_validator(mode="after")
    def _criterion(self) -> "DesignSection":
        allowed = {"lhs": LHS_CRITERIA, "adaptive": INFILL_CRITERIA}.get(self.kind)
        if self.criterion is not None:
            if allowed is None:
                raise KeyedError("criterion", f"not used by a {self.kind} design")
            if self.criterion not in allowed:
                raise KeyedError("criterion", f"a {self.kind} design's criterion must be one of "
                                              f"{', '.join(allowed)}, got {self.criterion!r}")
        if self.kind != "adaptive":
            for key in ADAPTIVE_KEYS:
                if getattr(self, key) is not None:
                    raise KeyedError(key, f"only used by kind = 'adaptive' (kind is '{self.kind}')")
        return self

    @property
    def lhs_criterion(self) -> str:
        """SMT LHS criterion of an lhs design (and of an adaptive design's initial LHS: 'ese')."""
        return self.criterion if self.kind == "lhs" and self.criterion else "ese"


#: the [design] keys of kind = "adaptive" only
ADAPTIVE_KEYS = ("batch", "tolerance", "max_runs", "patience", "output", "noise")
#: defaults of an adaptive design
ADAPTIVE_DEFAULTS = {"count": 12, "criterion": "ei", "batch": 1, "max_runs": 40, "patience": 1,
                     "output": "total_wear_area_mm2", "tolerance_fraction": 0.02, "noise": "none"}
#: the criteria of surrogate.design.LHS_CRITERIA and surrogate.infill.CRITERIA (not imported here:
#: loading a sweep file need not load scipy; tests/test_adaptive.py checks they agree)
LHS_CRITERIA = ("center", "maximin", "centermaximin", "correlation", "ese")
INFILL_CRITERIA = ("ei", "mse")


class OutputsSection(BaseModel):
    """``[outputs]``: the run-summary fields collected into the table."""

    model_config = _STRICT

    fields: list[str] = Field(
        default_factory=lambda: ["total_wear_area_mm2", "mileage_km"],
        description="ResultSummary fields: total_wear_area_mm2, mileage_km, wall_time_s, n_iterations, "
                    "wear_area_mm2 (all 8 wheels) or wear_area_mm2.<wheel> (1L … 4R), reprofile_km "
                    "(the first EN 15313 limit of stop_on), limit_km (all four) or limit_km.<limit> "
                    "(Sh_max, Sd_min, Sd_max, qR_min: the mileage the first wheel reached it), "
                    "projected_km (a run that reached no limit: the first one projected from the "
                    "trend of its last half of mileage, an extrapolation).")

    @field_validator("fields")
    @classmethod
    def _fields(cls, value: list[str]) -> list[str]:
        out: list[str] = []
        for i, name in enumerate(value):
            base, _, sub = name.partition(".")
            if base in CHECK_FIELDS:
                raise KeyedError((i,), f"'{name}' is not a run-summary field: it is added by "
                                          f"[checks] stability = true")
            if base not in SUMMARY_FIELDS:
                close = difflib.get_close_matches(base, SUMMARY_FIELDS, n=1)
                hint = f"did you mean '{close[0]}'? " if close else ""
                raise KeyedError((i,), f"unknown summary field '{name}' ({hint}allowed: "
                                          f"{', '.join(SUMMARY_FIELDS)}, wear_area_mm2.<wheel>, limit_km.<limit>)")
            if sub and sub not in SUMMARY_SUBFIELDS.get(base, ()):
                if base not in SUMMARY_SUBFIELDS:
                    raise KeyedError((i,), f"'{name}': only {' and '.join(SUMMARY_SUBFIELDS)} have sub-fields")
                raise KeyedError((i,), f"'{name}': the sub-fields of {base} are "
                                          f"{', '.join(SUMMARY_SUBFIELDS[base])}")
            expanded = ([f"{name}.{w}" for w in SUMMARY_SUBFIELDS[name]] if name in SUMMARY_SUBFIELDS
                        else [name])
            for e in expanded:
                if e in out:
                    raise KeyedError((i,), f"field '{e}' is listed twice")
                out.append(e)
        if not out:
            raise ValueError("no output fields")
        return out


class ChecksSection(BaseModel):
    """``[checks]``: acceptance checks run for every design point after its wear run."""

    model_config = _STRICT

    stability: bool = Field(False, description="Run the running-stability deceleration method "
                                               "(cases.checks.run_stability) per run; adds the output "
                                               "column critical_speed_kmh. Default false.")
    load: Literal["tare", "laden"] = Field("tare", description="Load state of the checks; default "
                                                               "'tare' (the paper's checks).")
    v_start_kmh: float = Field(110.0, gt=0.0, le=300.0, description="Start speed [km/h]; default 110.")
    v_end_kmh: float = Field(30.0, gt=0.0, description="End speed [km/h], below v_start_kmh; default 30.")
    deceleration: float = Field(0.2, gt=0.0, le=5.0, description="Deceleration [m/s²]; default 0.2.")
    hold_m: float = Field(150.0, ge=0.0, description="Distance run at v_start first [m]; default 150.")
    y0_mm: float = Field(7.0, ge=0.0, le=10.0, description="Initial lateral offset [mm]; default 7 "
                         "(3 mm starts no limit cycle on the bistable empty wagon).")
    restart_step_kmh: float = Field(10.0, gt=0.0, le=50.0, description="A check that derails while hunting "
                                    "starts again this much below the lower of its start speed and "
                                    "the speed of failure [km/h]; default 10.")
    max_restarts: int = Field(2, ge=0, le=10, description="Restarts of a check that derails; default 2 "
                              "(0: a derailment fails the run).")

    @model_validator(mode="after")
    def _speeds(self) -> "ChecksSection":
        if self.v_end_kmh >= self.v_start_kmh:
            raise KeyedError("v_end_kmh", f"must be below v_start_kmh = {self.v_start_kmh:g}, "
                                           f"got {self.v_end_kmh:g}")
        return self

    def stability_kwargs(self) -> dict:
        """Keyword arguments of :func:`cases.checks.run_stability` (SI where it wants SI)."""
        return {"v_start_kmh": self.v_start_kmh, "v_end_kmh": self.v_end_kmh,
                "deceleration": self.deceleration, "hold": self.hold_m, "y0": self.y0_mm * 1e-3,
                "restart_step_kmh": self.restart_step_kmh, "max_restarts": self.max_restarts}


class ExecutionSection(BaseModel):
    """``[execution]``: retries and the result folder."""

    model_config = _STRICT

    retries: int = Field(1, ge=0, description="Extra attempts of a run that crashed (not of a model "
                                              "failure); default 1.")
    folder: str | None = Field(None, description="Sweep folder (result files and table), relative to the "
                                                 "current directory; default out/sweeps/<name>.")


class SweepFile(BaseModel):
    """The whole sweep file."""

    model_config = _STRICT

    base_case: str = Field(description="Case file (TOML), relative to the sweep file. REQUIRED.")
    name: str | None = Field(None, description="Sweep name (run names <name>_<id>); default the file stem.")
    description: str = Field("", description="Free text.")
    parameters: list[ParameterSection] = Field(min_length=1, description="[[parameters]], at least one.")
    design: DesignSection = Field(default_factory=DesignSection)
    overrides: dict[str, Any] = Field(default_factory=dict,
                                      description="Case keys set in every run (dotted, file units).")
    outputs: OutputsSection = Field(default_factory=OutputsSection)
    checks: ChecksSection = Field(default_factory=ChecksSection)
    execution: ExecutionSection = Field(default_factory=ExecutionSection)

    @field_validator("name")
    @classmethod
    def _name(cls, value):
        if value is not None and (not value or not all(c.isalnum() or c in "_-." for c in value)):
            raise ValueError(f"name {value!r}: use letters, digits, '_', '-', '.' only")
        return value


# =============================================================================================
# run objects
# =============================================================================================
@dataclass(frozen=True)
class Parameter:
    path: str
    column: str
    bounds: tuple[float, float] | None
    values: tuple | None
    count: int | None
    integer: bool


@dataclass(frozen=True)
class RunSpec:
    """One run of a sweep: id, case name, the design values (by column) and all overrides."""

    index: int
    run_id: str
    name: str
    values: dict            #: column → value (the inputs of the table)
    overrides: dict         #: dotted case key → value (fixed overrides + design values)


@dataclass(frozen=True)
class Sweep:
    """A validated sweep file. Build with :func:`load_sweep` / :func:`parse_sweep`."""

    name: str
    source: str
    base_case: Path                 #: absolute path of the base case file
    parameters: tuple[Parameter, ...]
    design: DesignSection
    overrides: dict                 #: flattened dotted overrides applied to every run
    outputs: tuple[str, ...]        #: output columns (summary fields, wear_area_mm2.<wheel>)
    retries: int
    folder: Path                    #: as given (relative to the cwd at run time)
    text: str = field(default="", repr=False, compare=False)
    checks: dict | None = None      #: ``[checks]`` as plain data when a check is on, else None

    @property
    def columns(self) -> list[str]:
        return [p.column for p in self.parameters]

    def folder_abs(self) -> Path:
        return Path(self.folder).expanduser().resolve()

    def table_paths(self) -> tuple[Path, Path, Path]:
        f = self.folder_abs()
        return f / f"{self.name}_results.csv", f / f"{self.name}_results.h5", f / f"{self.name}_surrogate.csv"

    def adaptive_path(self) -> Path:
        """``<folder>/<sweep>_adaptive.json``: the rounds of an adaptive design."""
        return self.folder_abs() / f"{self.name}_adaptive.json"
