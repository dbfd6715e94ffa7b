"""Contact samples: the hand-over from the dynamics to the wear model (docs/architecture.md).

One record per time sample, wheel (8: 1L, 1R, ... 4L, 4R from the leading wheelset) and patch
(up to 3 per wheel), arrays shaped ``(n_samples, n_wheels, n_patch_max)`` plus a validity mask.
SI units: N, -, 1/m, m, rad, m/s, s. Entries where ``valid`` is False are ignored (they may hold
NaN, as the contact geometry leaves unused slots).

Lateral sign convention of a patch: creepage_y, spin and the patch's lateral axis follow the
track's lateral axis (left positive, architecture "Track coordinates"), so on a left wheel the
patch +y points to the field side, on a right wheel to the flange (:mod:`wear.depth`).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, fields

import numpy as np

from railwear.wear.errors import WearError

__all__ = ["ContactSamples", "WHEEL_NAMES", "wheel_sides", "synthetic_samples"]

#: units written as HDF5 attributes
UNITS = dict(normal_force="N", creepage_x="-", creepage_y="-", spin="1/m", a="m", b="m",
             wheel_y="m", rail_y="m", contact_angle="rad", mu="-", speed="m/s", dt="s", time="s",
             s="m", valid="bool")

WHEEL_NAMES = ("1L", "1R", "2L", "2R", "3L", "3R", "4L", "4R")

#: per-patch fields (n_samples, n_wheels, n_patch_max)
PATCH_FIELDS = ("normal_force", "creepage_x", "creepage_y", "spin", "a", "b", "wheel_y", "rail_y",
                "contact_angle", "mu")
#: per-sample fields (n_samples,)
SAMPLE_FIELDS = ("speed", "dt", "time", "s")


def wheel_sides(n_wheels: int) -> np.ndarray:
    """Side sign per wheel index: +1 for left wheels (even index: 1L, 2L, ...), -1 for right."""
    return np.where(np.arange(n_wheels) % 2 == 0, 1, -1).astype(np.int64)


@dataclass(frozen=True, eq=False)
class ContactSamples:
    """Recorded contact patches (validated on construction; raises :class:`WearError` naming the
    field).

    Per patch, shape (n_samples, n_wheels, n_patch_max): ``normal_force`` [N] (> 0),
    ``creepage_x``, ``creepage_y`` [-], ``spin`` [1/m], ``a`` (rolling direction), ``b`` Hertz
    semi-axes [m] (> 0), ``wheel_y`` contact position on the wheel profile [m] (field side +),
    ``rail_y`` on the rail profile [m], ``contact_angle`` [rad] (|δ| < 90°), ``mu`` [-] (> 0;
    a scalar or anything broadcastable is accepted), ``valid`` (bool).
    Per sample, shape (n_samples,): ``speed`` [m/s] (>= 0), ``dt`` time step [s] (>= 0);
    optional ``time`` [s] and track position ``s`` [m].
    """

    normal_force: np.ndarray
    creepage_x: np.ndarray
    creepage_y: np.ndarray
    spin: np.ndarray
    a: np.ndarray
    b: np.ndarray
    wheel_y: np.ndarray
    rail_y: np.ndarray
    contact_angle: np.ndarray
    mu: np.ndarray
    speed: np.ndarray
    dt: np.ndarray
    valid: np.ndarray
    time: np.ndarray | None = None
    s: np.ndarray | None = None

    def __post_init__(self):
        try:
            valid = np.asarray(self.valid)
        except Exception as exc:  # pragma: no cover - defensive
            raise WearError("valid", f"must be a boolean array ({exc})") from None
        if valid.ndim != 3:
            raise WearError("valid", f"must be shaped (n_samples, n_wheels, n_patch_max), got {valid.shape}")
        if valid.dtype != bool:
            if not np.all((valid == 0) | (valid == 1)):
                raise WearError("valid", "must be boolean (0/1)")
            valid = valid.astype(bool)
        shape = valid.shape
        if shape[1] < 1 or shape[2] < 1:
            raise WearError("valid", f"needs at least one wheel and one patch slot, got {shape}")
        object.__setattr__(self, "valid", valid)
        for name in PATCH_FIELDS:
            try:
                arr = np.asarray(getattr(self, name), dtype=np.float64)
            except (TypeError, ValueError) as exc:
                raise WearError(name, f"must be numeric ({exc})") from None
            if arr.shape != shape:
                try:
                    arr = np.broadcast_to(arr, shape)
                except ValueError:
                    raise WearError(name, f"shape {arr.shape} does not match valid {shape}") from None
            vals = arr[valid]
            if vals.size and not np.all(np.isfinite(vals)):
                k = np.argwhere(valid & ~np.isfinite(arr))[0]
                raise WearError(name, f"non-finite value (NaN/inf) in a valid entry at "
                                      f"[sample {k[0]}, wheel {k[1]}, patch {k[2]}]")
            object.__setattr__(self, name, arr)
        for name in ("normal_force", "a", "b", "mu"):
            vals = getattr(self, name)[valid]
            if vals.size and np.any(vals <= 0.0):
                raise WearError(name, f"must be > 0 in valid entries (min {vals.min():g})")
        ca = self.contact_angle[valid]
        if ca.size and np.any(np.abs(ca) >= 0.5 * math.pi):
            raise WearError("contact_angle", "|δ| must be < 90° (π/2 rad)")
        for name in SAMPLE_FIELDS:
            v = getattr(self, name)
            if v is None:
                continue
            try:
                arr = np.asarray(v, dtype=np.float64)
            except (TypeError, ValueError) as exc:
                raise WearError(name, f"must be numeric ({exc})") from None
            if arr.ndim == 0:
                arr = np.full(shape[0], float(arr))
            if name == "speed" and arr.shape == shape:
                # per-patch speed (as recorded by the wheel-rail element): checked where valid
                vals = arr[valid]
                if vals.size and not np.all(np.isfinite(vals)):
                    raise WearError(name, "non-finite value (NaN/inf) in a valid entry")
                object.__setattr__(self, name, arr)
                continue
            if arr.shape != (shape[0],):
                raise WearError(name, f"must be shaped (n_samples,) = ({shape[0]},)"
                                      + (f" or {shape}" if name == "speed" else "")
                                      + f", got {arr.shape}")
            if not np.all(np.isfinite(arr)):
                raise WearError(name, f"non-finite value (NaN/inf) at sample {int(np.argmax(~np.isfinite(arr)))}")
            object.__setattr__(self, name, arr)
        if np.any(self.speed[valid] < 0.0 if self.speed.ndim == 3 else self.speed < 0.0):
            raise WearError("speed", "must be >= 0 m/s")
        if np.any(self.dt < 0.0):
            raise WearError("dt", "time steps must be >= 0 s")

    # -- sizes and helpers ------------------------------------------------------------------
    @property
    def n_samples(self) -> int:
        return int(self.valid.shape[0])

    @property
    def n_wheels(self) -> int:
        return int(self.valid.shape[1])

    @property
    def n_patch_max(self) -> int:
        return int(self.valid.shape[2])

    @property
    def n_patches(self) -> int:
        """Number of valid patch records."""
        return int(np.count_nonzero(self.valid))

    def patch_speed(self, isamp, iwheel, ipatch) -> np.ndarray:
        """Speed [m/s] of the given valid records (per-sample or per-patch storage)."""
        if self.speed.ndim == 3:
            return self.speed[isamp, iwheel, ipatch]
        return self.speed[isamp]

    @property
    def distance(self) -> float:
        """Distance run [m]: Σ v Δt (per-patch speeds: the mean over the sample's valid
        records)."""
        if self.speed.ndim == 1:
            return float(np.dot(self.speed, self.dt))
        cnt = self.valid.sum(axis=(1, 2))
        tot = np.where(self.valid, self.speed, 0.0).sum(axis=(1, 2))
        v = np.divide(tot, cnt, out=np.zeros_like(tot), where=cnt > 0)
        return float(np.dot(v, self.dt))

    @classmethod
    def from_mapping(cls, data) -> "ContactSamples":
        """Build from a dict-like of arrays (e.g. an HDF5 group or the wheel-rail record),
        accepting the aliases ``semi_axis_a``/``semi_axis_b`` for ``a``/``b``; unknown keys
        are ignored."""
        alias = {"semi_axis_a": "a", "semi_axis_b": "b"}
        names = {f.name for f in fields(cls)}
        kw = {}
        for key in data.keys():
            name = alias.get(key, key)
            if name in names:
                v = data[key]
                kw[name] = v[()] if hasattr(v, "shape") and not isinstance(v, np.ndarray) else v
        for f in fields(cls):
            if f.name not in kw and f.name not in ("time", "s"):
                raise WearError(f.name, "missing")
        return cls(**kw)

    def subset(self, start: int, stop: int) -> "ContactSamples":
        """Samples ``start:stop`` (views, no copy)."""
        kw = {f.name: (getattr(self, f.name)[start:stop] if getattr(self, f.name) is not None else None)
              for f in fields(self)}
        return ContactSamples(**kw)

    # -- HDF5 (one group of arrays, architecture "Contact samples") --------------------------
    def write_hdf5(self, group) -> None:
        """Write the samples as datasets of an open h5py ``group`` (units as attributes).
        Atomicity is the caller's job (write the file under a temporary name, then rename)."""
        for f in fields(self):
            v = getattr(self, f.name)
            if v is None:
                continue
            ds = group.create_dataset(f.name, data=np.ascontiguousarray(v),
                                      compression="gzip" if np.ndim(v) == 3 else None)
            ds.attrs["unit"] = UNITS[f.name]
        group.attrs["format"] = "railwear.contact_samples/1"

    @staticmethod
    def read_hdf5(group) -> "ContactSamples":
        """Read samples written by :meth:`write_hdf5` (validated; raises :class:`WearError`
        naming a missing or invalid field)."""
        kw = {}
        for f in fields(ContactSamples):
            if f.name in group:
                kw[f.name] = group[f.name][()]
            elif f.name in ("time", "s"):
                kw[f.name] = None
            else:
                raise WearError(f.name, f"missing in HDF5 group {getattr(group, 'name', '?')}")
        return ContactSamples(**kw)


def synthetic_samples(n_samples: int, n_wheels: int = 8, n_patch_max: int = 3, *, seed: int = 0,
                      speed: float = 12.0, dt: float = 1.0e-3, mu: float = 0.3,
                      flange_fraction: float = 0.3, third_fraction: float = 0.05) -> ContactSamples:
    """Plausible random contact samples for tests and benchmarks (not a dynamics result).

    Slot 0 (always valid) is a tread contact: N 20-60 kN, a 4-8 mm, b 3-6 mm, creepages
    |ξ|, |η| <= 2e-3, spin <= 0.5 1/m, wheel_y -10 ... +10 mm, δ 0-5°. Slot 1 is a flange contact
    (valid with probability ``flange_fraction``, on left wheels towards a right curve and vice
    versa is not modelled): N 5-30 kN, a 6-12 mm, b 1.5-3 mm, η 2-6e-3, spin 5-20 1/m signed by
    the side, wheel_y -38 ... -36 mm, δ 60-70°. Slot 2 (``third_fraction``) a flange-root contact
    at wheel_y -28 ... -24 mm, δ 20-35°.
    """
    if not (isinstance(n_samples, (int, np.integer)) and n_samples >= 1):
        raise WearError("n_samples", f"must be an integer >= 1, got {n_samples!r}")
    if n_patch_max < 1:
        raise WearError("n_patch_max", "must be >= 1")
    rng = np.random.default_rng(seed)
    shape = (int(n_samples), int(n_wheels), int(n_patch_max))
    u = lambda lo, hi: rng.uniform(lo, hi, shape)  # noqa: E731
    side = wheel_sides(n_wheels)[None, :, None].astype(float)
    N = u(20e3, 60e3)
    cx = u(-2e-3, 2e-3)
    cy = u(-2e-3, 2e-3)
    sp = u(-0.5, 0.5)
    a = u(4e-3, 8e-3)
    b = u(3e-3, 6e-3)
    wy = u(-10e-3, 10e-3)
    ca = u(0.0, math.radians(5.0))
    valid = np.zeros(shape, bool)
    valid[:, :, 0] = True
    if n_patch_max >= 2:
        p = 1
        N[:, :, p] = rng.uniform(5e3, 30e3, shape[:2])
        a[:, :, p] = rng.uniform(6e-3, 12e-3, shape[:2])
        b[:, :, p] = rng.uniform(1.5e-3, 3e-3, shape[:2])
        cy[:, :, p] = side[:, :, 0] * rng.uniform(2e-3, 6e-3, shape[:2])
        sp[:, :, p] = side[:, :, 0] * rng.uniform(5.0, 20.0, shape[:2])
        wy[:, :, p] = rng.uniform(-38e-3, -36e-3, shape[:2])
        ca[:, :, p] = rng.uniform(math.radians(60), math.radians(70), shape[:2])
        valid[:, :, p] = rng.random(shape[:2]) < flange_fraction
    if n_patch_max >= 3:
        p = 2
        wy[:, :, p] = rng.uniform(-28e-3, -24e-3, shape[:2])
        ca[:, :, p] = rng.uniform(math.radians(20), math.radians(35), shape[:2])
        sp[:, :, p] = side[:, :, 0] * rng.uniform(1.0, 5.0, shape[:2])
        valid[:, :, p] = rng.random(shape[:2]) < third_fraction
    n = shape[0]
    return ContactSamples(normal_force=N, creepage_x=cx, creepage_y=cy, spin=sp, a=a, b=b,
                          wheel_y=wy, rail_y=-wy, contact_angle=ca, mu=np.full(shape, mu),
                          speed=np.full(n, speed), dt=np.full(n, dt), valid=valid,
                          time=dt * np.arange(n), s=speed * dt * np.arange(n))
