"""The study report of a sweep (``railwear report``): the results table, its failed runs, and the
comparison of the study's output with a reference table (e.g. the paper's Table 3).

Pure functions (arrays or tables in, arrays or plain dicts out); the command line is
:mod:`railwear.cases.commands._report_impl`, the comparison figure :mod:`railwear.cases.plots_report`.

* :func:`read_study_table` — a sweep's ``<sweep>_results.csv`` (text cells: run_id, case, status,
  reason, result_file …) or its numbers-only ``<sweep>_surrogate.csv``, as :class:`StudyTable`;
* :func:`parameter_columns` — the sweep's parameter columns, told from the table's layout;
* :func:`match_points` — which reference points the study has a run at (relative tolerance);
* :func:`comparison_metrics`, :func:`monotone_rise`, :func:`argmin_per_level` — the numbers of
  the comparison;
* :func:`wall_time_stats`, :func:`markdown_table`.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from railwear.errors import RailwearError, quote

__all__ = ["ReportError", "StudyTable", "read_study_table", "parameter_columns", "match_points",
           "comparison_metrics", "monotone_rise", "sibling_results", "argmin_per_level", "group_levels",
           "wall_time_stats", "markdown_table", "COMPLETE", "MATCH_RTOL"]

#: the status of a run whose outputs are used
COMPLETE = "complete"
#: relative tolerance of "the study has a run at this reference point" (per input)
MATCH_RTOL = 1e-6

_SURROGATE_SUFFIX = "_surrogate.csv"
_RESULTS_SUFFIX = "_results.csv"


class ReportError(RailwearError, ValueError):
    """Bad input to ``railwear report`` (table, column, reference): one line naming the file and
    the column or row; exit status 2."""

    def __init__(self, message: str) -> None:
        super().__init__(" ".join(str(message).split()))


def _number(text: str) -> float | None:
    """A cell as a float: NaN for an empty / nan / na / null cell, None if not a number."""
    t = text.strip()
    if t == "" or t.lower() in {"nan", "na", "null"}:
        return float("nan")
    try:
        return float(t)
    except ValueError:
        return None


@dataclass(frozen=True)
class StudyTable:
    """A sweep's results table as read: every row, its cells as text.

    ``columns`` in file order; ``cells[i][j]`` the text of row ``i``, column ``j``; ``lines[i]``
    the row's 1-based line number in the file (for messages)."""

    path: Path
    columns: tuple[str, ...]
    cells: tuple[tuple[str, ...], ...]
    lines: tuple[int, ...]
    #: the files of a joined table (:func:`join_study_tables`), each row's file, rows replaced
    sources: tuple[Path, ...] = ()
    row_sources: tuple[int, ...] = ()
    replaced: tuple[str, ...] = ()

    @property
    def name(self) -> str:
        return " + ".join(str(p) for p in self.sources) if len(self.sources) > 1 else str(self.path)

    def where(self, i: int) -> str:
        """Row ``i`` for a message: ``row N`` (its line), with its file in a joined table."""
        if len(self.sources) > 1:
            return f"{self.sources[self.row_sources[i]]}, row {self.lines[i]}"
        return f"row {self.lines[i]}"

    @property
    def n_rows(self) -> int:
        return len(self.cells)

    def text(self, column: str) -> list[str]:
        j = self.columns.index(column)
        return [row[j] for row in self.cells]

    def first_non_number(self, column: str) -> tuple[int, str] | None:
        """``(line, cell, row index)`` of the first cell of ``column`` that is not a number (empty
        cells are missing values, not errors), None if every cell is."""
        for i, cell in enumerate(self.text(column)):
            if _number(cell) is None:
                return self.lines[i], cell, i
        return None

    def is_numeric(self, column: str) -> bool:
        return self.first_non_number(column) is None

    def numbers(self, column: str) -> np.ndarray:
        """The column as floats (NaN for missing cells); :class:`ReportError` naming the row if a
        cell is not a number."""
        bad = self.first_non_number(column)
        if bad is not None:
            where = (f"{self.name}: column {quote(column, 40)}, row {bad[0]}" if len(self.sources) < 2 else
                     f"{self.sources[self.row_sources[bad[2]]]}: column {quote(column, 40)}, row {bad[0]}")
            raise ReportError(f"{where}: not a number: {quote(bad[1])}")
        return np.array([_number(c) for c in self.text(column)], dtype=float)

    @property
    def has_status(self) -> bool:
        return "status" in self.columns

    def complete(self) -> np.ndarray:
        """Boolean mask of the rows whose status is "complete" (every row without a status
        column: a ``_surrogate.csv`` holds complete runs only)."""
        if not self.has_status:
            return np.ones(self.n_rows, dtype=bool)
        return np.array([s.strip() == COMPLETE for s in self.text("status")], dtype=bool)

    def run_ids(self) -> list[str]:
        """The run_id of every row, or ``row N`` (its line) without a run_id column."""
        if "run_id" in self.columns:
            return [s.strip() for s in self.text("run_id")]
        return [f"row {n}" for n in self.lines]

    def cell(self, i: int, column: str, default: str = "") -> str:
        return self.cells[i][self.columns.index(column)] if column in self.columns else default


def read_study_table(path) -> StudyTable:
    """Read a sweep results table (``*_results.csv``, or ``*_surrogate.csv``); :class:`ReportError`
    / :class:`~railwear.surrogate.SurrogateError` (one line) for a missing or malformed file or a
    table without rows."""
    from railwear.surrogate.table import read_csv_rows

    path = Path(path)
    if not path.exists():
        raise ReportError(f"{path}: no such file")
    header, rows, lines = read_csv_rows(path)
    if not rows:
        raise ReportError(f"{path}: no runs (the table has a header only)")
    return StudyTable(path, tuple(header), tuple(tuple(r) for r in rows), tuple(lines))


def join_study_tables(tables) -> StudyTable:
    """One table of a study run in parts (several sweeps, a rerun of some points): the rows of
    ``tables`` in order, which must have the same columns in the same order (:class:`ReportError`
    naming the file and the first column that differs).

    A design point (equal parameter values, :func:`match_points`) that is in several tables keeps
    one row: that of the last table where it is complete, else its last row. So a point that
    failed in one sweep and was run again in another is taken from the rerun, and a rerun that
    failed does not hide an earlier complete run. The replaced rows are listed in ``replaced``."""
    tables = list(tables)
    if len(tables) == 1:
        return tables[0]
    first = tables[0]
    for t in tables[1:]:
        if t.columns != first.columns:
            j = next((j for j, (a, b) in enumerate(zip(t.columns, first.columns)) if a != b),
                     min(len(t.columns), len(first.columns)))
            mine = quote(t.columns[j], 40) if j < len(t.columns) else "(none)"
            theirs = quote(first.columns[j], 40) if j < len(first.columns) else "(none)"
            raise ReportError(f"{t.name}: its columns differ from those of {first.name}: column "
                              f"{j + 1} is {mine}, not {theirs}; join only tables of the same sweep file shape")
    cells, lines, src, ids = [], [], [], []
    for k, t in enumerate(tables):
        ok = t.complete()
        for i in range(t.n_rows):
            cells.append(t.cells[i]), lines.append(t.lines[i]), src.append(k)
            ids.append((f"{t.path.name}: {t.run_ids()[i]}", bool(ok[i])))
    joined = StudyTable(first.path, first.columns, tuple(cells), tuple(lines),
                        tuple(t.path for t in tables), tuple(src))
    params = [c for c in (_parameters_of(first.columns) or []) if joined.is_numeric(c)]
    if not params:
        return joined
    X = np.column_stack([joined.numbers(c) for c in params])
    keep = np.ones(len(cells), dtype=bool)
    for i in range(len(cells)):
        same = np.flatnonzero(np.all(np.abs(X - X[i]) <= MATCH_RTOL * np.maximum(np.abs(X), np.abs(X[i])),
                                     axis=1))
        best = max(same, key=lambda j: (ids[j][1], j))      # complete first, then the latest
        keep[i] = best == i
    rows = np.flatnonzero(keep)
    return StudyTable(first.path, first.columns, tuple(cells[i] for i in rows), tuple(lines[i] for i in rows),
                      tuple(t.path for t in tables), tuple(src[i] for i in rows),
                      tuple(ids[i][0] for i in np.flatnonzero(~keep)))


def _between(columns, first: str, last: str) -> list[str] | None:
    if first in columns and last in columns and columns.index(first) < columns.index(last):
        return list(columns[columns.index(first) + 1:columns.index(last)])
    return None


def sibling_results(path) -> Path | None:
    """``<sweep>_results.csv`` beside a ``<sweep>_surrogate.csv`` if it exists, else None."""
    path = Path(path)
    if not path.name.endswith(_SURROGATE_SUFFIX):
        return None
    sib = path.with_name(path.name[:-len(_SURROGATE_SUFFIX)] + _RESULTS_SUFFIX)
    return sib if sib.is_file() else None


def _parameters_of(columns) -> list[str] | None:
    return _between(columns, "case", "status") or _between(columns, "run_id", "status")


def parameter_columns(table: StudyTable) -> tuple[list[str] | None, str]:
    """The sweep's parameter columns and how they were told, or ``(None, why not)``.

    A results table has ``run_id, case, <parameters>, status, …``; a ``<sweep>_surrogate.csv``
    (numbers only) takes them from ``<sweep>_results.csv`` beside it when that exists. Only
    numeric parameter columns are returned (a text parameter, e.g. a profile name, cannot be a
    Kriging input)."""
    params = _parameters_of(table.columns)
    how = "the columns between 'case' and 'status'"
    why = "it has no 'case' ... 'status' columns"
    if params is None and table.path.name.endswith(_SURROGATE_SUFFIX):
        sib = sibling_results(table.path)
        why += f" and no {table.path.name[:-len(_SURROGATE_SUFFIX)]}{_RESULTS_SUFFIX} beside it"
        if sib is not None:
            try:
                from railwear.surrogate.table import read_csv_rows

                sib_params = _parameters_of(read_csv_rows(sib)[0])
            except (RailwearError, OSError):
                sib_params = None
            if sib_params is not None:
                params = [c for c in sib_params if c in table.columns]
                how = f"the parameter columns of {sib.name}"
    if params is None:
        return None, why
    numeric = [c for c in params if table.is_numeric(c)]
    if not numeric:
        return None, f"its parameter columns ({', '.join(params) or 'none'}) are not numeric"
    text = [c for c in params if c not in numeric]
    if text:
        how += f"; text parameter column(s) {', '.join(text)} left out"
    return numeric, how


# ------------------------------------------------------------------------------- comparison
def match_points(X, P, rtol: float = MATCH_RTOL) -> np.ndarray:
    """For each point ``P[m]`` (m, d), the index of the row of ``X`` (n, d) equal to it within
    ``rtol`` relative in every input (|x − p| ≤ rtol·max(|x|, |p|)), −1 where none; the first
    match if several."""
    X = np.atleast_2d(np.asarray(X, dtype=float))
    P = np.atleast_2d(np.asarray(P, dtype=float))
    out = np.full(P.shape[0], -1, dtype=int)
    if X.size == 0:
        return out
    for m, p in enumerate(P):
        close = np.all(np.abs(X - p) <= rtol * np.maximum(np.abs(X), np.abs(p)), axis=1)
        hit = np.flatnonzero(close)
        if hit.size:
            out[m] = int(hit[0])
    return out


def _finite_or_none(v) -> float | None:
    v = float(v)
    return v if np.isfinite(v) else None


def comparison_metrics(study, reference) -> dict:
    """Agreement of ``study`` and ``reference`` values (n,) at the same points [output units].

    ``difference = study − reference``; ``ratio = study/reference`` (NaN where the reference is
    0). Returns n, mean/min/max ratio (over finite ratios), Pearson correlation (None for fewer
    than 2 points or a constant side), mean, RMS and max |difference|; NaN results are None."""
    s = np.asarray(study, dtype=float).ravel()
    r = np.asarray(reference, dtype=float).ravel()
    if s.shape != r.shape:
        raise ValueError(f"comparison_metrics: {s.size} study values, {r.size} reference values")
    diff = s - r
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.where(r != 0, s / r, np.nan)
    ok = np.isfinite(ratio)
    pearson = None
    if s.size >= 2 and np.ptp(s) > 0 and np.ptp(r) > 0:
        pearson = _finite_or_none(np.corrcoef(s, r)[0, 1])
    return {
        "n": int(s.size),
        "mean_ratio": _finite_or_none(np.mean(ratio[ok])) if ok.any() else None,
        "min_ratio": _finite_or_none(np.min(ratio[ok])) if ok.any() else None,
        "max_ratio": _finite_or_none(np.max(ratio[ok])) if ok.any() else None,
        "pearson": pearson,
        "mean_difference": _finite_or_none(np.mean(diff)) if s.size else None,
        "rms_difference": _finite_or_none(np.sqrt(np.mean(diff**2))) if s.size else None,
        "max_abs_difference": _finite_or_none(np.max(np.abs(diff))) if s.size else None,
    }


def group_levels(x, rtol: float = MATCH_RTOL) -> tuple[np.ndarray, np.ndarray]:
    """Levels of the values ``x`` (n,): ``(levels, label)`` with ``levels`` sorted and
    ``x[i] ≈ levels[label[i]]`` (values within ``rtol`` relative of their neighbour are one
    level)."""
    x = np.asarray(x, dtype=float).ravel()
    order = np.argsort(x, kind="stable")
    label = np.empty(x.size, dtype=int)
    levels: list[float] = []
    for i in order:
        if levels and abs(x[i] - levels[-1]) <= rtol * max(abs(x[i]), abs(levels[-1])):
            label[i] = len(levels) - 1
        else:
            levels.append(float(x[i]))
            label[i] = len(levels) - 1
    return np.array(levels), label


def monotone_rise(group, along, values) -> dict:
    """Whether ``values`` rise strictly with ``along`` for every level of ``group`` (e.g. the wear
    with k_outer for every profile factor a); all (n,). Levels with fewer than 2 points are not
    counted. Returns ``{"n_rising", "n_levels", "all", "levels": [{"level", "rising"}]}``."""
    levels, label = group_levels(group)
    along = np.asarray(along, dtype=float).ravel()
    values = np.asarray(values, dtype=float).ravel()
    rows = []
    for k, lev in enumerate(levels):
        idx = np.flatnonzero(label == k)
        if idx.size < 2:
            continue
        v = values[idx[np.argsort(along[idx], kind="stable")]]
        rows.append({"level": float(lev), "rising": bool(np.all(np.diff(v) > 0))})
    n_rising = sum(r["rising"] for r in rows)
    return {"n_rising": int(n_rising), "n_levels": len(rows),
            "all": bool(rows) and n_rising == len(rows), "levels": rows}


def argmin_per_level(group, vary, values) -> list[dict]:
    """For each level of ``group`` (e.g. k_outer), the ``vary`` value (e.g. a) where ``values`` is
    least among the points of that level, and that least value; ``[{"level", "argmin",
    "min"}]`` sorted by level."""
    levels, label = group_levels(group)
    vary = np.asarray(vary, dtype=float).ravel()
    values = np.asarray(values, dtype=float).ravel()
    out = []
    for k, lev in enumerate(levels):
        idx = np.flatnonzero(label == k)
        i = idx[int(np.argmin(values[idx]))]
        out.append({"level": float(lev), "argmin": float(vary[i]), "min": float(values[i])})
    return out


# ------------------------------------------------------------------------------- other numbers
def wall_time_stats(t) -> dict | None:
    """Wall times of the runs [s] (n,), NaN for missing: the sum (work, not the elapsed time of a
    parallel sweep), mean, min, max over the known ones; None if none is known."""
    t = np.asarray(t, dtype=float).ravel()
    ok = np.isfinite(t)
    if not ok.any():
        return None
    return {"total": float(t[ok].sum()), "mean": float(t[ok].mean()), "min": float(t[ok].min()),
            "max": float(t[ok].max()), "n": int(ok.sum())}


def _md_cell(v) -> str:
    if v is None:
        return "–"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, float):
        return "–" if not np.isfinite(v) else f"{v:.6g}"
    return str(v).replace("|", "\\|").replace("\n", " ")


def markdown_table(header, rows) -> list[str]:
    """A Markdown table (lines) of ``rows`` (sequences of cells) under ``header``; floats as
    ``%.6g``, None as a dash."""
    lines = ["| " + " | ".join(_md_cell(h) for h in header) + " |",
             "|" + "|".join("---" for _ in header) + "|"]
    lines += ["| " + " | ".join(_md_cell(c) for c in row) + " |" for row in rows]
    return lines
