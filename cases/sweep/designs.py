"""The runs of a sweep: its design's rows of parameter values, and the run ids, names and overrides.

Designs (:mod:`surrogate.design`): ``full-grid`` is the full-factorial product of each parameter's
levels (``values``, or ``count`` levels from lower to upper bound), first parameter varying
slowest; ``uniform`` (good-lattice-point uniform design) and ``lhs`` (SMT Latin hypercube) place
``design.count`` runs inside the ``bounds`` with ``design.seed``; ``list`` runs ``design.points``
(checked inside the bounds when given) or, without points, the parameters' ``values`` zipped;
``adaptive`` lists only its initial LHS here (the runs added by its rounds are made by
:func:`make_run` in :mod:`cases.sweep.adaptive`; :func:`adaptive_settings` resolves its options).
Grid values are rounded to 12 significant digits (``0.95``, not ``0.9500000000000001``).

Run *i* has id ``001``… (zero padded, at least 3 digits; an adaptive design pads to the digits of
``max_runs``), case name ``<sweep>_<id>`` and the overrides of the sweep plus its design values.
"""
from __future__ import annotations

import numpy as np

from railwear.cases.sweep.schema import RunSpec, Sweep, SweepError

__all__ = ["check_design", "design_points", "expand", "make_run", "run_id_width", "adaptive_settings"]


def _clean(value, integer: bool = False):
    """Plain Python value: ints stay ints, floats rounded to 12 significant digits."""
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        if integer:
            return int(round(float(value)))
        v = float(f"{float(value):.12g}")
        return v
    return value


def check_design(sweep: Sweep) -> None:
    """Refuse a design that does not fit its parameters (a missing count or bounds, a key the kind
    does not use, a list point of the wrong length or outside the bounds): :class:`SweepError`."""
    d, src = sweep.design, sweep.source
    params = sweep.parameters
    if d.kind == "adaptive":
        _check_adaptive(sweep)
    elif d.kind == "full-grid":
        for i, p in enumerate(params):
            if p.values is None and p.count is None:
                raise SweepError(src, f"parameters[{i}].count", "a full grid needs count (levels between "
                                                                "the bounds) or values")
    elif d.kind in ("uniform", "lhs"):
        if d.count is None:
            raise SweepError(src, "design.count", f"a {d.kind} design needs count (number of runs)")
        for i, p in enumerate(params):
            if p.bounds is None:
                raise SweepError(src, f"parameters[{i}].bounds", f"a {d.kind} design needs bounds")
            if p.count is not None:
                raise SweepError(src, f"parameters[{i}].count", f"not used by a {d.kind} design "
                                                                f"(set design.count)")
    else:  # list
        if d.points is not None:
            for j, row in enumerate(d.points):
                if len(row) != len(params):
                    raise SweepError(src, f"design.points[{j}]", f"{len(row)} values for {len(params)} "
                                                                 f"parameters")
                for i, (v, p) in enumerate(zip(row, params)):
                    if p.bounds is not None and isinstance(v, (int, float)) and not isinstance(v, bool) \
                            and not (p.bounds[0] <= v <= p.bounds[1]):
                        raise SweepError(src, f"design.points[{j}][{i}]", f"{v:g} outside the bounds "
                                         f"[{p.bounds[0]:g}, {p.bounds[1]:g}] of {p.path}")
        else:
            lengths = {len(p.values) for p in params if p.values is not None}
            missing = [i for i, p in enumerate(params) if p.values is None]
            if missing:
                raise SweepError(src, f"parameters[{missing[0]}].values",
                                 "a list design needs design.points or values for every parameter")
            if len(lengths) > 1:
                raise SweepError(src, "parameters", f"a list design zips the values: all parameters need "
                                                    f"the same number of values, got {sorted(lengths)}")
    if d.kind != "list" and d.points is not None:
        raise SweepError(src, "design.points", f"only used by kind = 'list' (kind is '{d.kind}')")
    if d.kind not in ("uniform", "lhs", "adaptive") and d.count is not None:
        raise SweepError(src, "design.count", f"not used by a {d.kind} design")


def _check_adaptive(sweep: Sweep) -> None:
    src, params = sweep.source, sweep.parameters
    for i, p in enumerate(params):
        if p.bounds is None:
            raise SweepError(src, f"parameters[{i}].bounds", "an adaptive design needs bounds (its runs "
                                                             "can lie anywhere inside them)")
        if p.count is not None:
            raise SweepError(src, f"parameters[{i}].count", "not used by an adaptive design (set "
                                                            "design.count, the initial LHS size)")
        if p.integer:
            raise SweepError(src, f"parameters[{i}].integer", "an adaptive design needs continuous "
                                                              "parameters (Kriging over real values)")
    adaptive_settings(sweep)


def adaptive_settings(sweep: Sweep) -> dict:
    """The options of an adaptive design with the defaults filled in: keyword arguments of
    :func:`surrogate.adaptive.adaptive_minimum` (``n_initial``, ``criterion``, ``batch``,
    ``tolerance`` per parameter in parameter order [file units], ``max_runs``, ``seed``,
    ``patience``) plus ``output`` and ``noise`` (the Kriging's); a bad option is a
    :class:`SweepError` naming its key."""
    from railwear.cases.sweep.schema import ADAPTIVE_DEFAULTS as DEF

    d, src, params = sweep.design, sweep.source, sweep.parameters
    n_initial = d.count if d.count is not None else DEF["count"]
    if n_initial < len(params) + 2:
        raise SweepError(src, "design.count", f"an adaptive design starts from at least {len(params) + 2} "
                                              f"runs (number of parameters + 2, for the Kriging fit), "
                                              f"got {n_initial}")
    max_runs = d.max_runs if d.max_runs is not None else DEF["max_runs"]
    if max_runs < n_initial:
        raise SweepError(src, "design.max_runs", f"must be >= the initial LHS size design.count = "
                                                 f"{n_initial}, got {max_runs}")
    output = d.output if d.output is not None else DEF["output"]
    if output not in sweep.outputs:
        what = f"'{output}'" if d.output is not None else f"the default '{output}'"
        raise SweepError(src, "design.output", f"{what} is not an output column of the sweep "
                                               f"(outputs: {', '.join(sweep.outputs)})")
    ranges = [p.bounds[1] - p.bounds[0] for p in params]
    tol = [DEF["tolerance_fraction"] * r for r in ranges]
    if isinstance(d.tolerance, list):
        if len(d.tolerance) != len(params):
            raise SweepError(src, "design.tolerance", f"{len(d.tolerance)} values for {len(params)} "
                                                      f"parameters (a list follows [[parameters]])")
        for i, v in enumerate(d.tolerance):
            if not v > 0:
                raise SweepError(src, f"design.tolerance[{i}]", f"must be > 0, got {v:g}")
        tol = [float(v) for v in d.tolerance]
    elif isinstance(d.tolerance, dict):
        given: dict[int, str] = {}
        for key, v in d.tolerance.items():
            i = next((j for j, p in enumerate(params) if key in (p.column, p.path)), None)
            if i is None:
                names = ", ".join(n for p in params for n in (p.column, p.path))
                raise SweepError(src, f"design.tolerance.{key}", f"not a parameter (give a column or "
                                                                 f"path: {names})")
            if i in given:
                raise SweepError(src, f"design.tolerance.{key}", f"parameters[{i}] already has a "
                                                                 f"tolerance ('{given[i]}')")
            if not v > 0:
                raise SweepError(src, f"design.tolerance.{key}", f"must be > 0, got {v:g}")
            given[i] = key
            tol[i] = float(v)
    return {"n_initial": n_initial, "criterion": d.criterion or DEF["criterion"],
            "batch": d.batch if d.batch is not None else DEF["batch"], "tolerance": tuple(tol),
            "max_runs": max_runs, "seed": d.seed,
            "patience": d.patience if d.patience is not None else DEF["patience"], "output": output,
            "noise": d.noise if d.noise is not None else DEF["noise"]}


def design_points(sweep: Sweep) -> list[tuple]:
    """The design's rows of parameter values (parameter order), as plain Python values."""
    from railwear.surrogate import design as sd
    from railwear.surrogate.errors import SurrogateError

    d, params = sweep.design, sweep.parameters
    try:
        if d.kind == "full-grid":
            levels = [list(p.values) if p.values is not None
                      else list(np.linspace(p.bounds[0], p.bounds[1], p.count)) for p in params]
            sizes = [len(lv) for lv in levels]
            if all(n >= 2 for n in sizes):
                idx = sd.full_grid([[0, n - 1] for n in sizes], sizes).round().astype(int)
            else:  # a parameter with a single level: product by hand (same order)
                idx = np.array(np.meshgrid(*[np.arange(n) for n in sizes], indexing="ij")).reshape(len(sizes), -1).T
            rows = [tuple(levels[j][k] for j, k in enumerate(r)) for r in idx]
        elif d.kind == "uniform":
            rows = [tuple(r) for r in sd.uniform_design([p.bounds for p in params], d.count, seed=d.seed)]
        elif d.kind == "lhs":
            rows = [tuple(r) for r in sd.latin_hypercube([p.bounds for p in params], d.count, seed=d.seed,
                                                         criterion=d.lhs_criterion)]
        elif d.kind == "adaptive":  # the initial LHS (as surrogate.adaptive.adaptive_minimum draws it)
            n = adaptive_settings(sweep)["n_initial"]
            rows = [tuple(r) for r in sd.latin_hypercube([p.bounds for p in params], n, seed=d.seed,
                                                         criterion=d.lhs_criterion)]
        else:
            if d.points is not None:
                rows = [tuple(r) for r in d.points]
            else:
                rows = list(zip(*[p.values for p in params]))
    except SurrogateError as exc:
        raise SweepError(sweep.source, "design", str(exc)) from None
    return [tuple(_clean(v, p.integer) for v, p in zip(r, params)) for r in rows]


def run_id_width(sweep: Sweep, n_runs: int) -> int:
    """Digits of the run ids: at least 3, enough for ``n_runs`` (an adaptive design: ``max_runs``)."""
    if sweep.design.kind == "adaptive":
        n_runs = max(n_runs, adaptive_settings(sweep)["max_runs"])
    return max(3, len(str(n_runs)))


def make_run(sweep: Sweep, index: int, row, width: int) -> RunSpec:
    """Run ``index`` (0-based) with the parameter values ``row`` (parameter order, cleaned as the
    designs' values): id ``index + 1`` padded to ``width``, name ``<sweep>_<id>``, overrides."""
    row = tuple(_clean(v, p.integer) for v, p in zip(row, sweep.parameters))
    rid = f"{index + 1:0{width}d}"
    values = {p.column: v for p, v in zip(sweep.parameters, row)}
    overrides = {**sweep.overrides, **{p.path: v for p, v in zip(sweep.parameters, row)}}
    return RunSpec(index, rid, f"{sweep.name}_{rid}", values, overrides)


def expand(sweep: Sweep) -> list[RunSpec]:
    """The runs of the sweep, in design order: id, case name ``<sweep>_<id>``, values, overrides
    (an adaptive design: its initial LHS runs)."""
    rows = design_points(sweep)
    width = run_id_width(sweep, len(rows))
    return [make_run(sweep, i, row, width) for i, row in enumerate(rows)]
