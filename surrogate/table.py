"""Read and validate a results table (CSV) for the surrogate: a table of inputs and one output.

File format
-----------
Plain CSV with a header line. Lines whose first non-blank character is ``#`` and blank lines are
ignored (the paper's tables start with a ``#`` comment). Cells are numbers; an empty cell, ``nan``
or ``NaN`` is read as missing and rejected when that column is used.

Column names
------------
:func:`resolve_column` accepts, in this order:

1. the exact column name (``k_outer_kN_per_m``);
2. the same name ignoring case;
3. a *prefix* of exactly one column name (``k_outer`` → ``k_outer_kN_per_m``,
   ``wear_area`` → ``wear_area_mm2``). A prefix that starts several columns is an error that lists
   them (e.g. ``wear_area`` in the paper's Table 4, which has ``wear_area_sim_mm2`` and
   ``wear_area_ksm_mm2``).

Validation (:func:`training_arrays`) rejects, with a one-line :class:`SurrogateError` naming the
file, column and row: missing columns, missing/non-finite values, fewer samples than
``n_inputs + 2`` (a Kriging model with constant trend has ``d`` correlation lengths, a mean and a
variance to estimate) and duplicate input points (they make the correlation matrix singular).
"""
from __future__ import annotations

import csv
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from railwear.errors import quote

from .errors import SurrogateError


#: largest table file read [bytes]
MAX_TABLE_BYTES = 64 << 20
#: most samples a Kriging model is fitted to (it factorises an n × n matrix: 10 000 samples are
#: 800 MB and minutes per fit)
MAX_TRAINING_SAMPLES = 10_000


@dataclass(frozen=True)
class ResultsTable:
    """A numeric table read from a CSV file.

    Attributes
    ----------
    path : Path | None
        Source file (``None`` for tables built in memory).
    columns : tuple[str, ...]
        Column names in file order.
    data : ndarray, shape (n_rows, n_columns)
        Values; missing cells are NaN.
    lines : ndarray of int, shape (n_rows,)
        1-based line number of each row in the file (for error messages).
    """

    path: Path | None
    columns: tuple[str, ...]
    data: np.ndarray
    lines: np.ndarray

    @property
    def name(self) -> str:
        return str(self.path) if self.path is not None else "<table>"

    def column(self, name: str) -> np.ndarray:
        """Values of the column ``name`` (resolved by :func:`resolve_column`)."""
        return self.data[:, self.columns.index(resolve_column(name, self.columns, source=self.name))]

    @classmethod
    def from_arrays(cls, columns: dict[str, np.ndarray], name: str | None = None) -> "ResultsTable":
        """Build a table from ``{column: values}`` (rows numbered from 2, as under a header)."""
        names = tuple(columns)
        data = np.column_stack([np.asarray(v, dtype=float).ravel() for v in columns.values()])
        return cls(Path(name) if name else None, names, data, np.arange(2, data.shape[0] + 2))


def _parse_cell(cell: str, *, source: str, column: str, line: int) -> float:
    text = cell.strip()
    if text == "" or text.lower() in {"nan", "na", "null"}:
        return float("nan")
    try:
        return float(text)
    except ValueError:
        raise SurrogateError(
            f"{source}: column {quote(column, 40)}, row {line}: not a number: {quote(text)}") from None


def read_csv_rows(path: str | Path) -> tuple[list[str], list[list[str]], list[int]]:
    """The header, the rows (cells as text) and each row's 1-based line number of a CSV table
    (``#`` and blank lines skipped); :class:`SurrogateError` (one line naming the file and line)
    for a file that is too large, not UTF-8, binary, a folder, without a header, with an empty or
    repeated column name or a row whose cell count differs from the header's.

    Raises ``FileNotFoundError`` for a missing file (the CLI prints it in one line too).
    """
    path = Path(path)
    source = str(path)
    try:
        too_big = path.is_file() and path.stat().st_size > MAX_TABLE_BYTES
    except OSError as exc:                   # a name too long …
        raise SurrogateError(f"{source}: cannot use the file name: {exc.strerror or exc}") from None
    if too_big:
        raise SurrogateError(f"{source}: {path.stat().st_size} bytes, larger than the {MAX_TABLE_BYTES >> 20} MiB "
                             f"a table may have")
    try:
        with path.open(newline="", encoding="utf-8") as fh:
            raw = [(i + 1, line) for i, line in enumerate(fh)]
    except UnicodeDecodeError as exc:
        line = path.read_bytes()[:exc.start].count(b"\n") + 1
        raise SurrogateError(f"{source}: line {line}: not UTF-8 text (byte 0x{exc.object[exc.start]:02x} "
                             f"at offset {exc.start}): is it a CSV table?") from None
    except IsADirectoryError:
        raise SurrogateError(f"{source}: is a folder, not a CSV table") from None
    if any("\x00" in line for _, line in raw):
        bad = next(n for n, line in raw if "\x00" in line)
        raise SurrogateError(f"{source}: line {bad}: NUL bytes: a binary file, not a CSV table")
    body = [(n, line) for n, line in raw if line.strip() and not line.lstrip().startswith("#")]
    if not body:
        raise SurrogateError(f"{source}: no header line (file is empty or only comments)")
    rows = list(csv.reader([line for _, line in body]))
    header = [h.strip() for h in rows[0]]
    if any(h == "" for h in header):
        raise SurrogateError(f"{source}: line {body[0][0]}: empty column name in header")
    seen: set[str] = set()
    for h in header:
        if h in seen:
            raise SurrogateError(f"{source}: line {body[0][0]}: column {quote(h, 40)} appears twice")
        seen.add(h)
    for (line_no, _), row in zip(body[1:], rows[1:]):
        if len(row) != len(header):
            raise SurrogateError(
                f"{source}: row {line_no}: {len(row)} cells, header has {len(header)}")
    return header, rows[1:], [n for n, _ in body[1:]]


def read_table(path: str | Path) -> ResultsTable:
    """Read a CSV results table; raise :class:`SurrogateError` for malformed files.

    Raises ``FileNotFoundError`` for a missing file (the CLI prints it in one line too).
    """
    path = Path(path)
    source = str(path)
    header, rows, line_nos = read_csv_rows(path)
    data = [[_parse_cell(c, source=source, column=h, line=line_no) for c, h in zip(row, header)]
            for line_no, row in zip(line_nos, rows)]
    arr = np.array(data, dtype=float).reshape(len(data), len(header))
    return ResultsTable(path, tuple(header), arr, np.array(line_nos, dtype=int))


def resolve_column(name: str, columns: tuple[str, ...] | list[str], *, source: str = "<table>",
                   role: str = "column") -> str:
    """Return the column of ``columns`` that ``name`` designates (exact, case-insensitive, prefix).

    Raises :class:`SurrogateError` if no column or more than one column matches.
    """
    key = name.strip()
    if not key:
        raise SurrogateError(f"{source}: empty {role} name")
    if key in columns:
        return key
    lower = [c for c in columns if c.lower() == key.lower()]
    if len(lower) == 1:
        return lower[0]
    pref = [c for c in columns if c.lower().startswith(key.lower())]
    if len(pref) == 1:
        return pref[0]
    available = ", ".join(columns)
    if len(available) > 200:
        available = f"{available[:200]}… ({len(columns)} columns)"
    if len(pref) > 1:
        raise SurrogateError(f"{source}: {role} {quote(key, 40)} is ambiguous: matches columns "
                             f"{', '.join(pref)}; give the full name")
    raise SurrogateError(f"{source}: missing {role} {quote(key, 40)} (columns: {available})")


def _check_finite(table: ResultsTable, names: list[str], arr: np.ndarray) -> None:
    for j, col in enumerate(names):
        bad = np.flatnonzero(~np.isfinite(arr[:, j]))
        if bad.size:
            i = bad[0]
            what = "missing value (NaN)" if np.isnan(arr[i, j]) else f"non-finite value {arr[i, j]}"
            more = f" (and {bad.size - 1} more rows)" if bad.size > 1 else ""
            raise SurrogateError(
                f"{table.name}: column '{col}', row {table.lines[i]}: {what}{more}")


def training_arrays(table: ResultsTable, inputs: list[str] | tuple[str, ...], output: str,
                    ) -> tuple[np.ndarray, np.ndarray, list[str], str]:
    """Training inputs ``X`` (n, d), output ``y`` (n,) and the resolved column names.

    Validates: columns exist (and inputs are distinct and differ from the output), no missing or
    non-finite values, ``n >= d + 2`` samples, no duplicate input points.
    """
    if not inputs:
        raise SurrogateError(f"{table.name}: no input columns given")
    in_names = [resolve_column(c, table.columns, source=table.name, role="input column")
                for c in inputs]
    out_name = resolve_column(output, table.columns, source=table.name, role="output column")
    if len(set(in_names)) != len(in_names):
        raise SurrogateError(f"{table.name}: input columns repeat: {', '.join(in_names)}")
    if out_name in in_names:
        raise SurrogateError(f"{table.name}: column '{out_name}' is both an input and the output")
    idx = [table.columns.index(c) for c in in_names]
    X = table.data[:, idx]
    y = table.data[:, table.columns.index(out_name)]
    _check_finite(table, in_names + [out_name], np.column_stack([X, y]))
    n, d = X.shape
    if n > MAX_TRAINING_SAMPLES:
        raise SurrogateError(f"{table.name}: {n} samples, more than the {MAX_TRAINING_SAMPLES} a Kriging model "
                             f"is fitted to (it factorises an n × n matrix): thin the table")
    if n < d + 2:
        raise SurrogateError(f"{table.name}: {n} samples, need at least {d + 2} "
                             f"(number of inputs + 2) to fit a Kriging model")
    order = np.lexsort(X.T[::-1])
    Xs = X[order]
    same = np.flatnonzero(np.all(Xs[1:] == Xs[:-1], axis=1))
    if same.size:
        i, k = sorted((order[same[0]], order[same[0] + 1]))
        point = ", ".join(f"{c}={v:g}" for c, v in zip(in_names, X[i]))
        raise SurrogateError(f"{table.name}: row {table.lines[k]}: duplicate input point "
                             f"({point}) already in row {table.lines[i]}")
    return X.copy(), y.copy(), in_names, out_name


def point_arrays(table: ResultsTable, inputs: list[str] | tuple[str, ...],
                 observed: str | None = None) -> tuple[np.ndarray, list[str], np.ndarray | None]:
    """Points to predict at: ``X`` (m, d), resolved input names, optional observed values (m,).

    ``inputs`` are the training input names; each is resolved against this table's columns the
    same way (exact, case-insensitive, unique prefix).
    """
    in_names = [resolve_column(c, table.columns, source=table.name, role="input column")
                for c in inputs]
    X = table.data[:, [table.columns.index(c) for c in in_names]]
    _check_finite(table, in_names, X)
    if X.shape[0] == 0:
        raise SurrogateError(f"{table.name}: no points (table has a header only)")
    obs = None
    if observed is not None:
        obs_name = resolve_column(observed, table.columns, source=table.name,
                                  role="observed column")
        obs = table.data[:, table.columns.index(obs_name)]
        _check_finite(table, [obs_name], obs[:, None])
    return X.copy(), in_names, obs
