"""The one HDF5 convention of railwear's files: runs, sweep tables and check results.

Every file written by railwear has these root attributes:

* ``format = "railwear"`` — marks the file as ours (a reader refuses files without it);
* ``format_version`` (int, :data:`FORMAT_VERSION`) — a reader refuses files newer than it reads;
* ``kind`` — ``"run"`` | ``"sweep"`` | ``"check"`` | ``"checkpoint"`` (a run's resumable state, :mod:`cases.checkpoint`);
* ``created`` — UTC time, ISO 8601 (``2025-01-31T12:00:00+00:00``);
* ``railwear_version`` — the version of the package that wrote it.

Coordinates are HDF5 dimension scales (``h5py`` ``make_scale``/``dims[i].attach_scale``), so
readers such as xarray/netCDF tools see named, labelled axes: ``wheel`` (8 strings, 1L … 4R),
``y`` (profile grid [m]), ``iteration``, ``time`` [s], … Units are the ``unit`` attribute of a
dataset (SI). Structured metadata are groups of attributes and datasets (:func:`write_mapping`),
never JSON strings. Lists of names are string datasets, never comma-joined attributes.

Version history: 1 — first versioned layout (this module).
"""
from __future__ import annotations

import contextlib
import datetime as _dt
import math
from pathlib import Path

import h5py
import numpy as np

from railwear.errors import RailwearError

FORMAT = "railwear"
#: the layout version this railwear writes and the newest it reads
FORMAT_VERSION = 1
KINDS = ("run", "sweep", "check", "checkpoint")
WHEEL_NAMES = ("1L", "1R", "2L", "2R", "3L", "3R", "4L", "4R")
STR = h5py.string_dtype()


class ResultFileError(RailwearError, ValueError):
    """A file is not a railwear file, is of another kind, or is newer than this railwear reads
    (bad input: exit status 2).

    ``file``, ``field`` and ``reason`` are attributes; the message is ``file: reason``.
    """

    def __init__(self, file, reason: str, field: str | None = None):
        self.file = str(file)
        self.field = field
        self.reason = reason
        super().__init__(f"{file}: {reason}")


def railwear_version() -> str:
    try:
        from importlib.metadata import version

        return version("railwear")
    except Exception:  # pragma: no cover - running from a source tree without install
        return "0+unknown"


def utc_now() -> str:
    """Now, UTC, ISO 8601 to the second."""
    return _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds")


def create(path, kind: str) -> h5py.File:
    """Open ``path`` for writing (truncating) with the root attributes of the convention.

    Use on the temporary path of :func:`railwear.cases.atomic.atomic_output`; returns the open
    :class:`h5py.File` (a context manager)."""
    if kind not in KINDS:
        raise ValueError(f"kind: must be one of {KINDS}, got {kind!r}")
    f = h5py.File(path, "w", track_order=True)
    f.attrs["format"] = FORMAT
    f.attrs["format_version"] = np.int64(FORMAT_VERSION)
    f.attrs["kind"] = kind
    f.attrs["created"] = utc_now()
    f.attrs["railwear_version"] = railwear_version()
    return f


def _short(exc: BaseException, limit: int = 160) -> str:
    """``Class: first line of the message``, at most ``limit`` characters."""
    text = " ".join(str(exc).split()) if str(exc) else ""
    text = f"{type(exc).__name__}: {text}" if text else type(exc).__name__
    return text if len(text) <= limit else text[:limit - 1] + "…"


def _why_not_hdf5(exc: OSError) -> str:
    """A one-line reason for h5py's (long, multi-part) open error."""
    msg = str(exc)
    if "signature not found" in msg:
        return "not an HDF5 file"
    if "truncated file" in msg:
        return "truncated (shorter than its HDF5 header says: an incomplete copy or download?)"
    return "damaged: not readable as HDF5"


def open_file(path, kind: str | tuple | None = None) -> h5py.File:
    """Open a railwear file for reading after checking the convention.

    Raises :class:`FileNotFoundError` (no such file) or :class:`ResultFileError`: a folder, not
    HDF5 (text, truncated, damaged header), no ``format`` attribute (a foreign or pre-versioned
    file), a newer ``format_version`` than :data:`FORMAT_VERSION`, or another ``kind`` than asked
    for. Every message is one line. Read the contents inside :func:`reading` so that damage
    further in is reported the same way."""
    path = Path(path)
    if path.is_dir():
        raise ResultFileError(path, "is a folder, not a railwear result file")
    if not path.exists():
        raise FileNotFoundError(f"{path}: no such result file")
    try:
        f = h5py.File(path, "r")
    except OSError as exc:
        raise ResultFileError(path, f"not a railwear result file: {_why_not_hdf5(exc)}") from None
    try:
        check(f, path, kind)
    except ResultFileError:
        f.close()
        raise
    except BaseException as exc:
        f.close()
        if isinstance(exc, (KeyboardInterrupt, SystemExit)):
            raise
        raise ResultFileError(path, f"damaged: its root attributes cannot be read ({_short(exc)})") from None
    return f


#: what reading a damaged file raises (h5py: OSError for a failing filter or checksum, KeyError
#: for a missing object, ValueError/TypeError/IndexError for a wrong shape or type, MemoryError
#: for a corrupt size; a railwear check on the data read, e.g. a profile that is not monotonic)
_READ_ERRORS = (OSError, KeyError, ValueError, TypeError, IndexError, RuntimeError, MemoryError,
                RailwearError)


@contextlib.contextmanager
def reading(path, kind: str | tuple | None = None):
    """Open ``path`` (:func:`open_file`) and yield the file; any error while reading it is a
    one-line :class:`ResultFileError` ("damaged railwear file …"). Keep only reading (and
    checking what was read) in the block: other errors would be blamed on the file."""
    f = open_file(path, kind)
    try:
        with f:
            yield f
    except ResultFileError:
        raise
    except _READ_ERRORS as exc:
        what = kind if isinstance(kind, str) else "result"
        raise ResultFileError(path, f"damaged railwear {what} file: {_short(exc)}") from None


def check(f: h5py.File, path, kind: str | tuple | None = None) -> None:
    """The checks of :func:`open_file` on an open file."""
    fmt = f.attrs.get("format")
    if fmt is None:
        raise ResultFileError(path, "not a railwear result file: no format attribute", "format")
    if _str(fmt) != FORMAT:
        raise ResultFileError(path, f"not a railwear result file: format is {_str(fmt)!r}, not {FORMAT!r}",
                              "format")
    ver = f.attrs.get("format_version")
    try:
        ver = int(ver)
    except (TypeError, ValueError):
        raise ResultFileError(path, f"format_version: must be an integer, got {ver!r}", "format_version") from None
    if ver > FORMAT_VERSION:
        by = _str(f.attrs.get("railwear_version", "?"))
        raise ResultFileError(path, f"written by railwear {by} with format {ver}; this railwear "
                                    f"({railwear_version()}) reads format <= {FORMAT_VERSION}; upgrade railwear",
                              "format_version")
    if ver < 1:
        raise ResultFileError(path, f"format_version {ver} is not a railwear format (1 … {FORMAT_VERSION})",
                              "format_version")
    if kind is not None:
        kinds = (kind,) if isinstance(kind, str) else tuple(kind)
        got = _str(f.attrs.get("kind", "?"))
        if got not in kinds:
            raise ResultFileError(path, f"kind: a railwear {got!r} file, expected {' or '.join(kinds)}", "kind")


# ----------------------------------------------------------------------------------------------
# dimension scales
# ----------------------------------------------------------------------------------------------
def scale(group, name: str, data, unit: str | None = None, label: str | None = None) -> h5py.Dataset:
    """A 1-D dataset ``group/name`` made a dimension scale called ``label`` (default ``name``);
    strings are stored as UTF-8 string datasets."""
    data = np.asarray(data)
    if data.dtype.kind in "USO":
        ds = group.create_dataset(name, data=np.asarray([str(v) for v in data.tolist()], dtype=object), dtype=STR)
    else:
        ds = group.create_dataset(name, data=data)
    if unit is not None:
        ds.attrs["unit"] = unit
    ds.make_scale(label or name)
    return ds


def dataset(group, name: str, data, dims=(), unit: str | None = None, compress: bool = False, **attrs):
    """A dataset with its dimension scales attached: ``dims`` lists one scale (an
    :class:`h5py.Dataset` made a scale) or None per leading axis."""
    data = np.asarray(data)
    kw = {}
    if compress and data.size > 0 and data.ndim >= 2:
        kw = {"compression": "gzip", "shuffle": True}
    ds = group.create_dataset(name, data=data, **kw)
    if unit is not None:
        ds.attrs["unit"] = unit
    for k, v in attrs.items():
        ds.attrs[k] = v
    attach(ds, *dims)
    return ds


def attach(ds: h5py.Dataset, *scales) -> None:
    """Attach ``scales[i]`` to axis i of ``ds`` (None skips an axis); the axis gets the scale's
    name as its label."""
    for i, sc in enumerate(scales):
        if sc is None or i >= ds.ndim:
            continue
        if ds.shape[i] != sc.shape[0]:
            raise ValueError(f"{ds.name}: axis {i} has {ds.shape[i]} entries, scale {sc.name} {sc.shape[0]}")
        ds.dims[i].attach_scale(sc)
        ds.dims[i].label = _str(sc.attrs.get("NAME", b"")) or sc.name.rsplit("/", 1)[-1]


def dim_names(ds: h5py.Dataset) -> tuple[str, ...]:
    """The labels of the axes of ``ds`` ("dim_i" where none is set)."""
    return tuple(ds.dims[i].label or f"dim_{i}" for i in range(ds.ndim))


def strings(ds) -> list[str]:
    """A string dataset (or attribute value) as a list of str."""
    v = ds[()] if hasattr(ds, "shape") and hasattr(ds, "dtype") and not isinstance(ds, np.ndarray) else ds
    return [_str(x) for x in np.atleast_1d(v).tolist()]


def text(ds) -> str:
    """A scalar string dataset as str."""
    return _str(ds[()])


def _str(v) -> str:
    return v.decode("utf-8") if isinstance(v, bytes) else str(v)


# ----------------------------------------------------------------------------------------------
# structured metadata: a mapping as a group (scalars → attributes, arrays → datasets,
# mappings → sub-groups); None is stored as the attribute value "None" in ``none_keys``
# ----------------------------------------------------------------------------------------------
def write_mapping(group, mapping: dict) -> None:
    """Write a (nested) dict of numbers, strings, bools, None and lists (of values, or of dicts:
    one sub-group per item) into ``group``."""
    nones = []
    for key, v in mapping.items():
        key = str(key)
        if isinstance(v, dict):
            write_mapping(group.create_group(key), v)
        elif isinstance(v, (list, tuple)) and v and all(isinstance(x, dict) for x in v):
            sub = group.create_group(key)          # a list of records: sub-groups "0", "1", …
            sub.attrs["list_of_mappings"] = np.bool_(True)
            for i, x in enumerate(v):
                write_mapping(sub.create_group(str(i)), x)
        elif v is None:
            nones.append(key)
        elif isinstance(v, (bool, np.bool_)):
            group.attrs[key] = np.bool_(v)
        elif isinstance(v, (int, float, np.integer, np.floating, str)):
            group.attrs[key] = v
        else:
            arr = _list_array(v)
            if arr.dtype.kind in "USO":
                group.create_dataset(key, data=arr, dtype=STR)
            else:
                group.create_dataset(key, data=arr)
    if nones:
        group.attrs["none_keys"] = np.asarray(nones, dtype=object).astype(STR)


def _list_array(v) -> np.ndarray:
    seq = list(v) if not isinstance(v, np.ndarray) else v
    if isinstance(seq, np.ndarray):
        return seq
    if seq and all(isinstance(x, str) for x in seq):
        return np.asarray(seq, dtype=object)
    if all(x is None or isinstance(x, (int, float, bool, np.integer, np.floating, np.bool_)) for x in seq):
        return np.asarray([math.nan if x is None else x for x in seq],
                          dtype=bool if seq and all(isinstance(x, (bool, np.bool_)) for x in seq) else float)
    try:
        return np.asarray(seq, dtype=float)
    except (TypeError, ValueError):
        return np.asarray([str(x) for x in seq], dtype=object)


def read_mapping(group) -> dict:
    """The dict written by :func:`write_mapping` (arrays as numpy arrays, strings as lists, a list
    of dicts as a list of dicts)."""
    if group.attrs.get("list_of_mappings", False):
        return [read_mapping(group[str(i)]) for i in range(len(group))]
    out = {}
    nones = set(strings(group.attrs["none_keys"])) if "none_keys" in group.attrs else set()
    for k, v in group.attrs.items():
        if k == "none_keys":
            continue
        out[k] = _scalar(v)
    for k in nones:
        out[k] = None
    for k, v in group.items():
        if isinstance(v, h5py.Group):
            out[k] = read_mapping(v)
        elif v.dtype.kind == "O" or h5py.check_string_dtype(v.dtype) is not None:
            out[k] = strings(v)
        else:
            out[k] = v[()]
    return out


def _scalar(v):
    if isinstance(v, bytes):
        return v.decode("utf-8")
    if isinstance(v, np.bool_):
        return bool(v)
    if isinstance(v, np.integer):
        return int(v)
    if isinstance(v, np.floating):
        return float(v)
    if isinstance(v, np.ndarray):
        return v
    return v
