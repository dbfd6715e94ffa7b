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

_SPLINE_DEFAULTS = {"shift.y": 0.0, "shift.z": 0.0, "rotate": 0.0, "bound.y.min": 1.0,
                    "bound.y.max": 0.0, "bound.z.min": 1.0, "bound.z.max": 0.0, "mirror.y": 0.0,
                    "mirror.z": 0.0, "inversion": 0.0, "units.len.f": 1000.0, "units.ang.f": 1.0}
MIN_POINTS = 10


def _number(text: str, path: str, lineno: int, what: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise ProfileError(f"non-numeric {what} '{text}'", path, lineno) from None
    if not math.isfinite(v):
        raise ProfileError(f"{what} is {text} (not finite)", path, lineno)
    return v


def _segments_intersect(y: np.ndarray, z: np.ndarray) -> tuple[int, int] | None:
    """First pair (i, j) of non-adjacent polyline segments that cross, or None (O(n²), vectorised)."""
    n = y.size - 1
    if n < 3:
        return None
    p = np.stack([y[:-1], z[:-1]], 1)
    r = np.stack([np.diff(y), np.diff(z)], 1)
    # bounding-box prefilter in chunks to bound memory
    for i0 in range(0, n, 512):
        pi, ri = p[i0:i0 + 512, None, :], r[i0:i0 + 512, None, :]
        qj, sj = p[None, :, :], r[None, :, :]
        denom = ri[..., 0] * sj[..., 1] - ri[..., 1] * sj[..., 0]
        qp = qj - pi
        with np.errstate(divide="ignore", invalid="ignore"):
            t = (qp[..., 0] * sj[..., 1] - qp[..., 1] * sj[..., 0]) / denom
            u = (qp[..., 0] * ri[..., 1] - qp[..., 1] * ri[..., 0]) / denom
        ii = np.arange(i0, min(i0 + 512, n))[:, None]
        jj = np.arange(n)[None, :]
        hit = (denom != 0) & (t > 1e-12) & (t < 1 - 1e-12) & (u > 1e-12) & (u < 1 - 1e-12) & (jj > ii + 1)
        if hit.any():
            a, b = np.argwhere(hit)[0]
            return int(a + i0), int(b)
    return None


def _finish(y: np.ndarray, z: np.ndarray, lines: np.ndarray, path: str):
    """Validate transformed points (count, self-intersection, monotonic y); return ascending y."""
    if y.size < MIN_POINTS:
        raise ProfileError(f"only {y.size} profile points, at least {MIN_POINTS} are needed", path)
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
    return y, z


def read_simpack(path, kind: str | None = None) -> WheelProfile | RailProfile:
    """Read a SIMPACK ``.prw``/``.prr`` profile; ``kind`` 'wheel'/'rail' overrides header.type."""
    path = str(path)
    try:
        text = Path(path).read_text(errors="replace").splitlines()
    except OSError as exc:
        raise ProfileError(f"cannot read: {exc.strerror or exc}", path) from None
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
                raise ProfileError(f"'{line}' inside the {block} block", path, lineno)
            block = low.split(".")[0]
            seen.add(low)
            continue
        if low in ("header.end", "spline.end", "point.end"):
            expected = {"header.end": "header", "spline.end": "spline", "point.end": "point"}[low]
            if block != expected:
                raise ProfileError(f"'{line}' without a matching '{expected}.begin'", path, lineno)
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
                raise ProfileError(f"expected 'key = value', found '{line}'", path, lineno)
            key, value = (p.strip() for p in line.split("=", 1))
            key = key.lower()
            if key in ("file", "comment", "units.len", "units.ang"):
                continue
            target = header if block == "header" else options
            target[key] = _number(value.strip("'\""), path, lineno, f"value of '{key}'")
        else:
            raise ProfileError(f"unexpected text outside any block: '{line}'", path, lineno)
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
    y, z = _finish(y, z, lines, path)
    y, z = y / f, z / f
    name = Path(path).stem
    if kind == "wheel":
        return WheelProfile(y, z, name, path)
    return RailProfile(y, -z, name, 0.0, path, note="inclination as built into the file")


def read_csv(path, kind: str) -> WheelProfile | RailProfile:
    """Read a two-column CSV profile (mm): wheel ``y, dr`` or rail ``y, z`` (see module doc)."""
    path = str(path)
    if kind not in ("wheel", "rail"):
        raise ProfileError(f"kind must be 'wheel' or 'rail', not {kind!r}")
    try:
        text = Path(path).read_text(errors="replace").splitlines()
    except OSError as exc:
        raise ProfileError(f"cannot read: {exc.strerror or exc}", path) from None
    rows, row_lines = [], []
    first = True
    for lineno, raw in enumerate(text, start=1):
        line = raw.split("#", 1)[0].strip()
        if not line:
            continue
        cols = [c for c in line.replace(";", ",").replace("\t", ",").replace(" ", ",").split(",") if c]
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
    y, z = _finish(pts[:, 0], pts[:, 1], np.array(row_lines), path)
    if kind == "wheel":
        return WheelProfile(y * MM, z * MM, Path(path).stem, path)
    return RailProfile(y * MM, z * MM, Path(path).stem, 0.0, path, note="inclination as built into the file")


def load_profile(path, kind: str) -> WheelProfile | RailProfile:
    """Read a profile file by its extension: .prw/.prr (SIMPACK) or .csv/.txt/.dat (two columns)."""
    ext = Path(path).suffix.lower()
    if not Path(path).exists():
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
