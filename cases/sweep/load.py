"""Reading a sweep file: TOML → :class:`~cases.sweep.schema.Sweep`, validated before anything runs.

Beyond the schema, :func:`parse_sweep` checks that every parameter and override is a key of the
case file, that the design fits its parameters (:mod:`cases.sweep.designs`), that the base case
loads, and that every run's case does (no empty design, no repeated run, no value the case
schema rejects, no stretch off the run's line). Every problem is one :class:`SweepError` line
naming the sweep-file key.
"""
from __future__ import annotations

import difflib
import tomllib
from pathlib import Path
from typing import Any

from pydantic import BaseModel, ValidationError

from railwear.cases.sweep.designs import check_design, design_points
from railwear.cases.sweep.schema import (CHECK_FIELDS, TABLE_FIXED_COLUMNS, Parameter, Sweep, SweepError,
                                         SweepFile)
from railwear.cases.validation import first_error, read_toml_text
from railwear.errors import quote

__all__ = ["load_sweep", "parse_sweep"]


def load_sweep(path) -> Sweep:
    """Read and validate a sweep file (and its base case); one-line :class:`SweepError`
    (a broken base case raises its own :class:`~cases.config.ConfigError`)."""
    from railwear.cases.config import MAX_CASE_BYTES

    path = Path(path)
    text = read_toml_text(path, "sweep", SweepError, MAX_CASE_BYTES)
    return parse_sweep(text, source=str(path), base_dir=path.resolve().parent)


def parse_sweep(text: str, source: str = "<string>", base_dir=None) -> Sweep:
    """Validate the TOML text of a sweep; ``base_case`` resolves against ``base_dir`` (default cwd)."""
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise SweepError(source, "(syntax)", f"invalid TOML: {exc}") from None
    try:
        raw = SweepFile.model_validate(data)
    except ValidationError as exc:
        key, reason = first_error(exc, SweepFile)
        raise SweepError(source, key, reason) from None
    base_dir = Path(base_dir) if base_dir is not None else Path.cwd()
    name = raw.name or Path(source).stem
    if not name or source == "<string>" and raw.name is None:
        raise SweepError(source, "name", "required when the sweep is not read from a file")
    try:
        base = Path(raw.base_case).expanduser()
        base = (base if base.is_absolute() else base_dir / base).resolve()
        found = base.is_file()
    except (OSError, RuntimeError) as exc:   # a name too long, a symlink loop …
        raise SweepError(source, "base_case", f"cannot use the file name {quote(raw.base_case)}: "
                                              f"{getattr(exc, 'strerror', None) or exc}") from None
    if not found:
        raise SweepError(source, "base_case", f"case file not found: {quote(str(base), 200)}")
    params = []
    seen: dict[str, int] = {}
    for i, p in enumerate(raw.parameters):
        where = f"parameters[{i}]"
        reason = _check_case_key(p.path)
        if reason:
            raise SweepError(source, f"{where}.path", reason)
        for key, j in ((p.column, "name"), (p.path, "path")):
            if key in seen:
                raise SweepError(source, f"{where}.{j}", f"'{key}' is already used by parameters[{seen[key]}]")
        seen[p.column] = seen[p.path] = i
        if p.column in TABLE_FIXED_COLUMNS or p.column in raw.outputs.fields or p.column in CHECK_FIELDS:
            raise SweepError(source, f"{where}.name", f"column '{p.column}' clashes with a table column; "
                                                      f"set another name")
        params.append(Parameter(p.path, p.column, tuple(p.bounds) if p.bounds else None,
                                tuple(p.values) if p.values is not None else None, p.count, p.integer))
    overrides = _flatten(raw.overrides)
    for key in overrides:
        reason = _check_case_key(key)
        if reason:
            raise SweepError(source, f"overrides.{key}", reason)
        if key in seen:
            raise SweepError(source, f"overrides.{key}", f"also a parameter (parameters[{seen[key]}])")
    checks = raw.checks.model_dump() if raw.checks.stability else None
    outputs = tuple(raw.outputs.fields) + (CHECK_FIELDS if checks else ())
    sweep = Sweep(name=name, source=str(source), base_case=base, parameters=tuple(params), design=raw.design,
                  overrides=overrides, outputs=outputs, retries=raw.execution.retries,
                  folder=Path(raw.execution.folder or f"out/sweeps/{name}"), text=text, checks=checks)
    check_design(sweep)
    from railwear.cases.config import load_case

    base_case = load_case(base)  # a broken base case is reported now (ConfigError), not once per run
    _check_runs(sweep, base_case)
    return sweep


def _check_runs(sweep: Sweep, base_case) -> None:
    """Refuse, before anything runs (also at ``--dry-run``): an empty design, a run that repeats
    another (it would simulate the same case twice and write duplicate rows), and a run whose
    values the case schema rejects (a string for a number, a value outside a field's range); for an
    adaptive design also the corners of its box (its later runs may lie anywhere in it)."""
    from railwear.cases.config import ConfigError

    rows = design_points(sweep)
    src = sweep.source
    if not rows:
        raise SweepError(src, "design", "the design has no runs (empty points or values)")
    seen: dict[tuple, int] = {}
    names = [p.path for p in sweep.parameters]
    for j, row in enumerate(rows):
        key = tuple((type(v).__name__ if isinstance(v, str) else "num", v) for v in row)
        if key in seen:
            shown = ", ".join(f"{n} = {v!r}" for n, v in zip(names, row))
            raise SweepError(src, "design", f"run {j + 1} repeats run {seen[key] + 1} ({shown}): "
                                            f"remove the duplicate point or value")
        seen[key] = j
    lines: dict = {}
    named = [(f"run {j + 1}", j, row) for j, row in enumerate(rows)]
    if sweep.design.kind == "adaptive":   # its later runs can lie anywhere in the box: try its corners
        import itertools

        for corner in itertools.product(*[p.bounds for p in sweep.parameters]):
            shown = ", ".join(f"{p.column} = {v:g}" for p, v in zip(sweep.parameters, corner))
            named.append((f"the corner ({shown}) of the adaptive design's box", 0, corner))
    for what, j, row in named:
        overrides = {**sweep.overrides, **{p.path: v for p, v in zip(sweep.parameters, row)}}
        try:
            case = base_case.with_overrides(overrides)
        except ConfigError as exc:
            raise SweepError(src, _param_key(sweep, exc.key, j), f"{what}: {exc.reason}") from None
        if case.line.stretch is not None:      # the stretch must lie on the run's line
            reason = _stretch_reason(case, lines)
            if reason:
                raise SweepError(src, _param_key(sweep, "line.stretch_km", j), f"{what}: {reason}")


def _stretch_reason(case, lines: dict) -> str | None:
    """:func:`wagon_model.route.stretch_problem` of the case's stretch on its line (lines loaded once per
    file and stop speed, kept in ``lines``); a line file that does not load is left to the run."""
    from railwear.cases.line import LineError, load_line
    from railwear.wagon_model.route import stretch_problem

    key = (str(case.line.file), case.line.v_stop)
    if key not in lines:
        try:
            lines[key] = load_line(case.line.file, v_stop_kmh=case.line.v_stop * 3.6)
        except LineError:
            lines[key] = None
    line = lines[key]
    return None if line is None else stretch_problem(line, *case.line.stretch)


def _param_key(sweep: Sweep, case_key: str, run: int) -> str:
    """The sweep-file key that set the case key ``case_key`` in run ``run`` (0-based)."""
    for i, p in enumerate(sweep.parameters):
        if case_key == p.path or case_key.startswith(p.path + "."):
            if sweep.design.points is not None:
                return f"design.points[{run}][{i}]"
            return f"parameters[{i}].{'values' if p.values is not None else 'bounds'}"
    for k in sweep.overrides:
        if case_key == k or case_key.startswith(k + "."):
            return f"overrides.{k}"
    return f"(case {case_key})"


def _flatten(table: dict, prefix: str = "") -> dict:
    out = {}
    for k, v in table.items():
        key = f"{prefix}{k}"
        if isinstance(v, dict):
            out.update(_flatten(v, key + "."))
        else:
            out[key] = v
    return out


def _check_case_key(path: str) -> str:
    """'' if ``path`` is a key of the case-file schema, else the reason."""
    import typing

    from railwear.cases.config import CaseFile

    model: Any = CaseFile
    keys = path.split(".")
    for i, k in enumerate(keys):
        fields = model.model_fields
        if k not in fields:
            close = difflib.get_close_matches(k, list(fields), n=1)
            hint = f" (did you mean '{close[0]}'?)" if close else ""
            return (f"'{path}' is not a case key: no '{k}' in "
                    f"{'the case file' if i == 0 else '.'.join(keys[:i])}{hint}; "
                    f"allowed: {', '.join(fields)}")
        ann = fields[k].annotation
        rest = keys[i + 1:]
        if isinstance(ann, type) and issubclass(ann, BaseModel):
            if not rest:
                return f"'{path}' is a table; give one of its keys ({', '.join(ann.model_fields)})"
            model = ann
            continue
        is_dict = typing.get_origin(ann) is dict or ann is dict
        if rest and not (is_dict and len(rest) == 1):
            return f"'{path}': '{'.'.join(keys[:i + 1])}' is not a table"
        return ""
    return ""
