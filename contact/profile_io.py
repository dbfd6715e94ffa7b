"""Profile files: SIMPACK ``.prw`` (wheel) / ``.prr`` (rail) and two-column CSV, both in mm.

SIMPACK text format (../shared/reference/profiles/README.md): ``header.begin/end`` with ``type``
(0 rail, 1 wheel), a ``spline.begin/end`` block of ``key = value`` processing options and a
``point.begin/end`` block of ``y z [weight]`` rows; ``!`` starts a comment. The reader applies the
options in SIMPACK's numbered order: shift.y/z (2), rotate (3), bounds (4, only when min < max),
mirror.y/z (5), inversion (6), and the unit factor units.len.f (7, user units per metre). SIMPACK
files have z pointing **down**: for a wheel z is the radius increase (= our ``dr``), for a rail the
depth below the top (= −our ``z``).

CSV (mm): two columns ``y, value`` — for a wheel ``dr`` (radius offset, positive = larger radius),
for a rail ``z`` (head height, up positive) — with ``y`` positive towards the field side. Lines
starting with ``#`` are comments; a first non-numeric line is taken as the header.

Every defect raises :class:`~contact.errors.ProfileError` naming the file, the line and the reason.
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from railwear._atomic import atomic_write
from railwear.contact.errors import ProfileError
from railwear.contact.profiles import MM, RailProfile, WheelProfile
from railwear.errors import quote

_SPLINE_DEFAULTS = {"shift.y": 0.0, "shift.z": 0.0, "rotate": 0.0, "bound.y.min": 1.0,
                    "bound.y.max": 0.0, "bound.z.min": 1.0, "bound.z.max": 0.0, "mirror.y": 0.0,
                    "mirror.z": 0.0, "inversion": 0.0, "units.len.f": 1000.0, "units.ang.f": 1.0}
MIN_POINTS = 10


def _number(text: str, path: str, lineno: int, what: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise ProfileError(f"non-numeric {what} {quote(text)}", path, lineno) from None
    if not math.isfinite(v):
        raise ProfileError(f"{what} is {quote(text)} (not finite)", path, lineno)
    return v


def _segments_intersect(y: np.ndarray, z: np.ndarray) -> tuple[int, int] | None:
    """First pair (i, j), i < j − 1, of polyline segments that cross, or None.

    A polyline whose y is strictly monotonic cannot cross itself (O(n) exit). Otherwise only the
    pairs whose y-intervals overlap are tested: the segments sorted by their lower y end, each one's
    candidates found by binary search (O(n log n + overlapping pairs); a measured profile that
    turns back in y at the flange has few of them).
    """
    n = y.size - 1
    with np.errstate(over="ignore", invalid="ignore"):
        d = np.diff(y)
    if n < 3 or np.all(d > 0) or np.all(d < 0):
        return None
    lo, hi = np.minimum(y[:-1], y[1:]), np.maximum(y[:-1], y[1:])
    order = np.argsort(lo, kind="stable")
    lo_sorted = lo[order]
    stop = np.searchsorted(lo_sorted, hi[order], side="right")   # candidates order[k+1 : stop[k]]
    count = np.maximum(stop - np.arange(n) - 1, 0)
    best = None
    k0 = 0
    while k0 < n:                      # bounded memory: ~2M candidate pairs per block
        k1 = k0 + 1
        acc = count[k0]
        while k1 < n and acc + count[k1] <= 2_000_000:
            acc += count[k1]
            k1 += 1
        ks = np.repeat(np.arange(k0, k1), count[k0:k1])
        if ks.size:
            offs = np.arange(ks.size) - np.repeat(np.cumsum(count[k0:k1]) - count[k0:k1], count[k0:k1])
            a, b = order[ks], order[ks + 1 + offs]
            i, j = np.minimum(a, b), np.maximum(a, b)
            keep = j > i + 1
            i, j = i[keep], j[keep]
            pi = np.stack([y[i], z[i]], 1)
            ri = np.stack([y[i + 1] - y[i], z[i + 1] - z[i]], 1)
            qj = np.stack([y[j], z[j]], 1)
            sj = np.stack([y[j + 1] - y[j], z[j + 1] - z[j]], 1)
            # garbage coordinates (1e300) overflow to inf/nan: no hit there, and no numpy warning
            # (the plausibility check refuses such a profile with its reason)
            with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
                denom = ri[:, 0] * sj[:, 1] - ri[:, 1] * sj[:, 0]
                qp = qj - pi
                t = (qp[:, 0] * sj[:, 1] - qp[:, 1] * sj[:, 0]) / denom
                u = (qp[:, 0] * ri[:, 1] - qp[:, 1] * ri[:, 0]) / denom
            hit = (denom != 0) & (t > 1e-12) & (t < 1 - 1e-12) & (u > 1e-12) & (u < 1 - 1e-12)
            if hit.any():
                pairs = sorted(zip(i[hit].tolist(), j[hit].tolist()))
                best = pairs[0] if best is None else min(best, pairs[0])
        k0 = k1
    return best


#: most points a profile file may hold (measured profiles have 10³–10⁴; resample finer ones)
MAX_POINTS = 20_000
#: largest profile file read [bytes] (20 000 points and a header are ~1 MB)
MAX_FILE_BYTES = 16 << 20


def _read_lines(path: str) -> list[str]:
    """The lines of a profile file (undecodable bytes replaced); one-line ProfileError for an
    unreadable or oversized file."""
    try:
        size = Path(path).stat().st_size
        if size > MAX_FILE_BYTES:
            raise ProfileError(f"{size} bytes, larger than the {MAX_FILE_BYTES >> 20} MiB a profile file may "
                               f"have (at most {MAX_POINTS} points)", path)
        return Path(path).read_text(errors="replace").splitlines()
    except OSError as exc:
        raise ProfileError(f"cannot read: {exc.strerror or exc}", path) from None
#: plausible extent of a profile [m]: (least, largest lateral width), largest height span
WHEEL_WIDTH = (0.040, 0.250)      # S1002: ~135 mm from flange back to field-side chamfer
WHEEL_HEIGHT_MAX = 0.060          # radius offset span: flange height (≤ ~36 mm) + tread fall
RAIL_WIDTH = (0.020, 0.250)       # 60E1 head: 72 mm
RAIL_HEIGHT_MAX = 0.200           # head only, or head and web (60E1 is 172 mm high)


def check_plausible(y: np.ndarray, z: np.ndarray, kind: str, path: str, lines: np.ndarray | None = None,
                    unit_hint: str = "") -> None:
    """Refuse a profile (SI: ``y``, ``z`` [m]) whose size no wheel or rail has: a unit mistake
    (mm read as m or the reverse) or a spike. ``unit_hint`` ends the unit message (how the file's
    unit is set)."""
    (w_lo, w_hi), h_max = (WHEEL_WIDTH, WHEEL_HEIGHT_MAX) if kind == "wheel" else (RAIL_WIDTH, RAIL_HEIGHT_MAX)
    with np.errstate(over="ignore", invalid="ignore"):      # 1e308 - (-1e308): inf, refused below
        width = float(y.max() - y.min())
        span = float(z.max() - z.min())
    if not w_lo <= width <= w_hi:
        guess = ("the data look like mm read as metres" if w_lo <= width / 1000 <= w_hi else
                 "the data look like metres read as mm" if w_lo <= width * 1000 <= w_hi else
                 "wrong unit or wrong columns?")
        raise ProfileError(f"the {kind} profile is {width / MM:.6g} mm wide, a {kind} is "
                           f"{w_lo / MM:g}–{w_hi / MM:g} mm: {guess}{unit_hint}", path)
    if span > h_max:
        k = int(np.argmax(np.abs(z - np.median(z))))
        where = int(lines[k]) if lines is not None else None
        raise ProfileError(f"the {kind} profile spans {span / MM:.6g} mm in height (at most {h_max / MM:g} mm "
                           f"for a {kind}): a spike or a unit mistake at y = {y[k] / MM:.6g} mm", path, where)


def _finish(y: np.ndarray, z: np.ndarray, lines: np.ndarray, path: str):
    """Validate transformed points (count, self-intersection, monotonic y); return ascending y."""
    if y.size < MIN_POINTS:
        raise ProfileError(f"only {y.size} profile points, at least {MIN_POINTS} are needed", path)
    if y.size > MAX_POINTS:
        raise ProfileError(f"{y.size} profile points, at most {MAX_POINTS} are read: resample the profile "
                           f"(e.g. every 0.05 mm)", path)
    cross = _segments_intersect(y, z)
    if cross is not None:
        i, j = cross
        raise ProfileError(f"profile is self-intersecting: segment from line {lines[i]} crosses "
                           f"segment from line {lines[j]}", path, int(lines[i]))
    d = np.diff(y)
    if np.all(d < 0):
        y, z, lines = y[::-1], z[::-1], lines[::-1]
        d = np.diff(y)
    if not np.all(d > 0):
        sign = 1.0 if np.sum(d > 0) >= np.sum(d < 0) else -1.0
        k = int(np.argmax(sign * d <= 0))
        raise ProfileError(f"y is not monotonic (after the file's own transformations) at "
                           f"y = {y[k + 1]:.6g}", path, int(lines[k + 1]))
    return y, z, lines


def read_simpack(path, kind: str | None = None) -> WheelProfile | RailProfile:
    """Read a SIMPACK ``.prw``/``.prr`` profile; ``kind`` 'wheel'/'rail' overrides header.type."""
    path = str(path)
    text = _read_lines(path)
    header: dict[str, float] = {}
    options = dict(_SPLINE_DEFAULTS)
    rows, row_lines = [], []
    block = None
    seen = set()
    for lineno, raw in enumerate(text, start=1):
        line = raw.split("!", 1)[0].strip()
        if not line:
            continue
        low = line.lower()
        if low in ("header.begin", "spline.begin", "point.begin"):
            if block is not None and not (block == "spline" and low == "point.begin"):
                raise ProfileError(f"{quote(line)} inside the {block} block", path, lineno)
            block = low.split(".")[0]
            seen.add(low)
            continue
        if low in ("header.end", "spline.end", "point.end"):
            expected = {"header.end": "header", "spline.end": "spline", "point.end": "point"}[low]
            if block != expected:
                raise ProfileError(f"{quote(line)} without a matching '{expected}.begin'", path, lineno)
            block = "spline" if low == "point.end" else None
            seen.add(low)
            continue
        if block == "point":
            cols = line.replace(",", " ").split()
            if len(cols) < 2:
                raise ProfileError(f"point row needs 2 columns (y z), found {len(cols)}", path, lineno)
            rows.append((_number(cols[0], path, lineno, "y"), _number(cols[1], path, lineno, "z")))
            row_lines.append(lineno)
        elif block in ("header", "spline"):
            if "=" not in line:
                raise ProfileError(f"expected 'key = value', found {quote(line)}", path, lineno)
            key, value = (p.strip() for p in line.split("=", 1))
            key = key.lower()
            if key in ("file", "comment", "units.len", "units.ang"):
                continue
            target = header if block == "header" else options
            target[key] = _number(value.strip("'\""), path, lineno, f"value of {quote(key, 40)}")
        else:
            raise ProfileError(f"unexpected text outside any block: {quote(line)}", path, lineno)
    for required in ("header.begin", "header.end", "spline.begin", "spline.end", "point.begin", "point.end"):
        if required not in seen:
            raise ProfileError(f"missing '{required}'", path)
    if kind is None:
        if "type" not in header:
            raise ProfileError("header has no 'type' (0 = rail, 1 = wheel)", path)
        kind = {0: "rail", 1: "wheel"}.get(int(header["type"]))
        if kind is None:
            raise ProfileError(f"header type = {header['type']:g}, expected 0 (rail) or 1 (wheel)", path)
    if kind not in ("wheel", "rail"):
        raise ProfileError(f"kind must be 'wheel' or 'rail', not {kind!r}")
    if not rows:
        raise ProfileError("no profile points between point.begin and point.end", path)
    pts = np.array(rows, dtype=float)
    lines = np.array(row_lines)
    y, z = pts[:, 0] + options["shift.y"], pts[:, 1] + options["shift.z"]
    ang = options["rotate"] / options["units.ang.f"]
    if ang != 0.0:
        c, s = math.cos(ang), math.sin(ang)
        y, z = c * y - s * z, s * y + c * z
    for axis, arr in (("y", y), ("z", z)):
        lo, hi = options[f"bound.{axis}.min"], options[f"bound.{axis}.max"]
        if lo < hi:
            keep = (arr >= lo) & (arr <= hi)
            y, z, lines = y[keep], z[keep], lines[keep]
    if options["mirror.y"]:
        y = -y
    if options["mirror.z"]:
        z = -z
    if options["inversion"]:
        y, z, lines = y[::-1], z[::-1], lines[::-1]
    f = options["units.len.f"]
    if not f > 0:
        raise ProfileError(f"units.len.f = {f:g} must be positive", path)
    y, z, lines = _finish(y, z, lines, path)
    y, z = y / f, z / f
    check_plausible(y, z, kind, path, lines, f" (units.len.f = {f:g} user units per metre; 1000 = mm)")
    name = Path(path).stem
    if kind == "wheel":
        return WheelProfile(y, z, name, path)
    return RailProfile(y, -z, name, 0.0, path, note="inclination as built into the file")


def read_csv(path, kind: str) -> WheelProfile | RailProfile:
    """Read a two-column CSV profile (mm): wheel ``y, dr`` or rail ``y, z`` (see module doc)."""
    path = str(path)
    if kind not in ("wheel", "rail"):
        raise ProfileError(f"kind must be 'wheel' or 'rail', not {kind!r}")
    text = _read_lines(path)
    rows, row_lines = [], []
    first = True
    for lineno, raw in enumerate(text, start=1):
        line = raw.split("#", 1)[0].strip()
        if not line:
            continue
        cols = [c for c in line.replace(";", ",").replace("\t", ",").replace(" ", ",").split(",") if c]
        if not cols:                       # separators only (",,,")
            raise ProfileError("row holds no values (separators only)", path, lineno)
        if first:
            first = False
            try:
                float(cols[0])
            except ValueError:
                continue  # header line
        if len(cols) < 2:
            raise ProfileError(f"row needs 2 columns (y, value), found {len(cols)}", path, lineno)
        rows.append((_number(cols[0], path, lineno, "y"), _number(cols[1], path, lineno, "value")))
        row_lines.append(lineno)
    if not rows:
        raise ProfileError("no profile points", path)
    pts = np.array(rows)
    y, z, lines = _finish(pts[:, 0], pts[:, 1], np.array(row_lines), path)
    check_plausible(y * MM, z * MM, kind, path, lines, " (CSV profiles are in mm)")
    if kind == "wheel":
        return WheelProfile(y * MM, z * MM, Path(path).stem, path)
    return RailProfile(y * MM, z * MM, Path(path).stem, 0.0, path, note="inclination as built into the file")


def load_profile(path, kind: str) -> WheelProfile | RailProfile:
    """Read a profile file by its extension: .prw/.prr (SIMPACK) or .csv/.txt/.dat (two columns)."""
    ext = Path(path).suffix.lower()
    try:
        found = Path(path).exists()
    except OSError as exc:                   # a name too long …
        raise ProfileError(f"cannot use the file name: {exc.strerror or exc}", str(path)) from None
    if not found:
        raise ProfileError("file not found", str(path))
    if ext in (".prw", ".prr"):
        prof = read_simpack(path)
        got = "wheel" if isinstance(prof, WheelProfile) else "rail"
        if got != kind:
            raise ProfileError(f"file holds a {got} profile, a {kind} profile was expected", str(path))
        return prof
    return read_csv(path, kind)


def _atomic_write(path, text: str):
    with atomic_write(path, "w") as fh:      # the package's one atomic writer (0644 files)
        fh.write(text)


def write_simpack(profile: WheelProfile | RailProfile, path, comment: str = "") -> None:
    """Write a SIMPACK profile (mm, z down, no mirroring/inversion), atomically."""
    wheel = isinstance(profile, WheelProfile)
    z_down = profile.dr if wheel else -profile.z
    lines = ["! SIMPACK Rail-Wheel Profile written by railwear (units: mm, z down)",
             "  header.begin", "    version = 1", f"    type = {1 if wheel else 0}", "  header.end",
             "  spline.begin", f"    comment = '{comment or profile.name}'",
             "    shift.y = 0", "    shift.z = 0", "    rotate = 0", "    mirror.y = 0",
             "    mirror.z = 0", "    inversion = 0", "    units.len.f = 1000", "    units.ang.f = 1",
             "    point.begin"]
    lines += [f"      {y / MM:+.9f} {z / MM:+.9f}" for y, z in zip(profile.y, z_down)]
    lines += ["    point.end", "  spline.end", ""]
    _atomic_write(path, "\n".join(lines))


def write_csv(profile: WheelProfile | RailProfile, path) -> None:
    """Write a two-column CSV (mm) as read by :func:`read_csv`, atomically."""
    wheel = isinstance(profile, WheelProfile)
    col = "dr_mm" if wheel else "z_mm"
    val = profile.dr if wheel else profile.z
    body = [f"# {profile.name}: {'wheel radius offset' if wheel else 'rail head height'}, "
            "y positive towards the field side", f"y_mm,{col}"]
    body += [f"{y / MM:.9f},{v / MM:.9f}" for y, v in zip(profile.y, val)]
    _atomic_write(path, "\n".join(body) + "\n")
