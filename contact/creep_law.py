"""Fast global creep-force law for the dynamics: a FaStrip-derived table (SI units).

Choice and justification. The wear model evaluates every recorded patch with FaStrip (50 x 50,
:func:`contact.tangential.solve_patches`); the dynamics needs the *same* forces at <= 1 us per
contact. Polach's closed-form method (with spin) is fast but departs from FaStrip by 10-20 % of
mu N for spin-dominated and narrow-ellipse cases (brief section 4.2), and a coarse-grid FaStrip
is too slow (~13 ns per cell) or, on < 100 cells, up to 10-20 % of mu N off the 50 x 50 result.
So the law is a table of the 50 x 50 FaStrip solution itself, in the dimensionless variables of
the problem, interpolated multilinearly:

* ``u = ln(a/b)`` on ``[ln 0.1, ln 10]`` (11 nodes; a/b outside is clamped to the range);
* scaled creepages ``s_x = G c^2 C11 xi/(mu N)``, ``s_y = G c^2 C22 eta/(mu N)``,
  ``s_p = G c^3 C23 phi/(mu N)`` (c = sqrt(ab); |s| = 1 means the linear-theory force reaches
  mu N), in spherical form: magnitude ``rho = |s|`` mapped to ``t = rho/(1 + rho)`` in [0, 1]
  (16 nodes; t = 1 is full sliding), direction angles ``alpha = atan2(s_y, s_x)`` (19 nodes on [-pi/2, pi/2]) and
  ``beta = atan2(s_p, hypot(s_x, s_y)) = (pi/2) v |v|`` (25 nodes on v in [-1, 1]: dense near
  beta = 0, because for narrow ellipses a small spin already changes the longitudinal force a
  lot -- spin slip phi*y across the width b is ~ C11 sqrt(b/a)/C23 times s_p). The spherical form
  keeps the creepage *direction* exact between nodes, which dominates the error near saturation;
* stored values ``fx/(mu N)``, ``fy/(mu N)``, ``mz/(mu N c)``; at the t = 0 nodes the linear
  slope ``d(F/(mu N))/d rho`` instead (computed at rho = 1e-6), and in the first t interval the
  force is ``t [Q0 (1 - w) + (F1/t1) w]``, ``w = t/t1``, so the linear-theory limit of FaStrip is
  reproduced exactly rather than by a chord.

For a Hertzian patch with the FaStrip model these scaled forces depend only on (a/b, nu, s_x,
s_y, s_p) (tractions scale with mu p0, flexibilities with a/G), so one table per Poisson ratio
covers all loads, sizes, moduli and friction coefficients. Point symmetry
``F(-s) = -F(s)`` halves the table (s_x >= 0 stored). Multilinear interpolation is a convex
combination of node values, so ``|F| <= mu N`` holds exactly wherever it holds at the nodes.
The table takes ~3-7 s to build (parallel numba), so it is built once per Poisson ratio and
stored on disk like the compiled code (:mod:`contact._numba_cache`):
``~/.cache/railwear/creep-table-<hash>.npz`` (``XDG_CACHE_HOME`` respected), the hash over the
table's inputs (Poisson ratio, grid, FaStrip grid) and the sources of all of ``contact/`` (a
changed FaStrip gives a new file name, hence a rebuilt table). The file is written to a temporary
name and renamed (concurrent workers never read half a file) and carries a SHA-256 of the table:
a damaged or foreign file is rebuilt, never trusted.

Issue 14 (FaStrip corrected: the strip-theory slip zone at the traction bound): the table follows
the corrected FaStrip; 33 instead of 25 spin-angle nodes, because FaStrip now steps by a few % of
mu N where the strip-theory check hands a strip with |phi'| > 1 back to the FASTSIM pass, and the
25-node table smeared that step to 5.4 % of mu N. Measured band (``tests/test_creep_law.py``, 648
contacts, a/b 0.2-5, s = 0.01-20): vs FaStrip 50 x 50 median 0.14 %, p90 0.9 %, max 4.6 % of mu N;
at F = 0.05-0.2 mu N within 0.3 % of mu N of FaStrip and 1.8-2.7 % above Vermeulen-Johnson (pure
xi/eta; the old table was 7-8 % below); linear slope = FaStrip's (stored at t = 0), i.e. Kalker's
C11, C22, C23 within 0.06 % (tests/test_fastrip_limits.py).

Conventions as :mod:`contact.tangential` (creepage of the wheel relative to the rail, forces on the
wheel, spin in 1/m, rolling in +x). Public: :func:`creep_forces` (validated, arrays),
:func:`creep_table` (the table for compiled callers), :func:`creep_forces_nb` (scalar, njit,
``creep_forces_nb(table, a, b, N, xi, eta, phi, mu, G, nu) -> (fx, fy, mz)``) and
:func:`creep_forces_batch_nb` (njit loop).
"""
from __future__ import annotations

import hashlib
import math
import os
import threading
from pathlib import Path

import numpy as np
from numba import njit

from railwear.contact._kernel import kernel
from railwear.contact.errors import ContactError
from railwear.contact.kalker import _TABLE, _kalker_c123, kalker_coefficients
from railwear.contact.tangential import solve_patches

__all__ = ["creep_forces", "creep_table", "creep_forces_nb", "creep_forces_batch_nb",
           "TABLE_GRID"]

N_AB = 11
N_T = 16      # nodes on t = rho/(1 + rho) in [0, 1]
N_ANG = 19    # nodes on alpha in [-pi/2, pi/2]
N_BETA = 33   # nodes on v, beta = (pi/2) v |v|, v in [-1, 1] (dense near beta = 0)
AB_MIN, AB_MAX = 0.1, 10.0
TABLE_GRID = (50, 50)  # FaStrip grid behind the table (the wear model's default)
_S_INF = 1.0e4         # scaled creepage magnitude used for the t = 1 (full sliding) nodes
_RHO_LIN = 1.0e-6      # magnitude used for the linear slope stored at the t = 0 nodes

_lock = threading.Lock()
_tables: dict[float, np.ndarray] = {}


def _build_table(poisson: float) -> np.ndarray:
    """table[iab, it, ialpha, iv, k] with k = 0: fx/(mu N), 1: fy/(mu N), 2: mz/(mu N c)."""
    u = np.linspace(math.log(AB_MIN), math.log(AB_MAX), N_AB)
    t = np.linspace(0.0, 1.0, N_T)
    ang = np.linspace(-0.5 * math.pi, 0.5 * math.pi, N_ANG)
    v = np.linspace(-1.0, 1.0, N_BETA)
    U, T, AL, V = np.meshgrid(u, t, ang, v, indexing="ij")
    BE = 0.5 * math.pi * V * np.abs(V)
    aob = np.exp(U).ravel()
    c = 1.0e-2  # any size: the scaled result is independent of it
    a = c * np.sqrt(aob)
    b = c / np.sqrt(aob)
    mu, n, g = 0.3, 1.0e5, 8.0e10
    c11, c22, c23, _ = kalker_coefficients(aob, poisson)
    tt = T.ravel()
    rho = np.where(tt >= 1.0, _S_INF, tt / np.maximum(1.0 - tt, 1e-300))
    rho = np.where(tt <= 0.0, _RHO_LIN, rho)  # t = 0 nodes hold the linear slope F/rho
    al = AL.ravel()
    be = BE.ravel()
    scale = mu * n / (g * c * c)
    xi = rho * np.cos(al) * np.cos(be) * scale / c11
    eta = rho * np.sin(al) * np.cos(be) * scale / c22
    phi = rho * np.sin(be) * scale / (c23 * c)
    r = solve_patches(a, b, n, xi, eta, phi, mu, g, poisson, method="fastrip", grid=TABLE_GRID)
    tab = np.empty(U.shape + (3,))
    tab[..., 0] = (r.fx / (mu * n)).reshape(U.shape)
    tab[..., 1] = (r.fy / (mu * n)).reshape(U.shape)
    tab[..., 2] = (r.mz / (mu * n * c)).reshape(U.shape)
    tab[:, 0] /= _RHO_LIN
    tab.setflags(write=False)
    return tab


CACHE_FORMAT = 1      #: version of the cache file layout (part of the hash)
CACHE_KEEP = 8        #: creep-table files of other source versions kept in the cache folder


def _table_key(poisson: float) -> str:
    """Hash of what the table depends on: its inputs and the sources of ``contact/``."""
    h = hashlib.sha256()
    h.update(repr((CACHE_FORMAT, poisson, N_AB, N_T, N_ANG, N_BETA, AB_MIN, AB_MAX, TABLE_GRID,
                   _S_INF, _RHO_LIN)).encode())
    for f in sorted(Path(__file__).resolve().parent.glob("*.py")):
        h.update(f.name.encode())
        h.update(f.read_bytes())
    return h.hexdigest()


def cache_path(poisson: float) -> Path:
    """The cache file of the table for ``poisson`` (see the module docstring)."""
    base = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache")
    return base / "railwear" / f"creep-table-{_table_key(round(float(poisson), 6))[:20]}.npz"


def _shape() -> tuple:
    return (N_AB, N_T, N_ANG, N_BETA, 3)


def _load_cached(path: Path, key: str) -> np.ndarray | None:
    """The table in ``path`` if the file is complete and its own (key, shape, SHA-256, finite),
    else None."""
    try:
        with np.load(path, allow_pickle=False) as z:
            if str(z["key"]) != key:
                return None
            tab = np.array(z["table"], dtype=np.float64)
            digest = str(z["sha256"])
    except Exception:   # missing, truncated, not a zip, a field missing: rebuild
        return None
    if tab.shape != _shape() or not np.all(np.isfinite(tab)):
        return None
    if hashlib.sha256(np.ascontiguousarray(tab).tobytes()).hexdigest() != digest:
        return None
    tab.setflags(write=False)
    return tab


def _store(path: Path, key: str, tab: np.ndarray) -> None:
    """Write the table atomically (temporary file in the same folder, then ``os.replace``);
    an unwritable cache folder is not an error (the table is simply rebuilt next time)."""
    from railwear._atomic import atomic_write

    try:   # the package's atomic writer: a temp file left by a killed process is cleaned up later
        with atomic_write(path, "wb") as fh:
            np.savez(fh, key=np.array(key), table=tab,
                     sha256=np.array(hashlib.sha256(np.ascontiguousarray(tab).tobytes()).hexdigest()))
    except OSError:
        return
    try:   # prune the files of other source versions, keep the newest few
        others = sorted((p for p in path.parent.glob("creep-table-*.npz") if p != path),
                        key=lambda p: p.stat().st_mtime, reverse=True)
        for p in others[CACHE_KEEP:]:
            p.unlink(missing_ok=True)
    except OSError:
        pass


def creep_table(poisson: float) -> np.ndarray:
    """The FaStrip creep-force table for Poisson ratio ``poisson``: from memory, else from the
    disk cache (:func:`cache_path`), else built and cached (thread-safe). Pass it to
    :func:`creep_forces_nb` from compiled code."""
    nu = float(poisson)
    if not (math.isfinite(nu) and 0.0 <= nu < 0.5):
        raise ContactError(f"poisson: must be in [0, 0.5), got {poisson}")
    key = round(nu, 6)
    with _lock:
        tab = _tables.get(key)
        if tab is None:
            path, hkey = cache_path(key), _table_key(key)
            tab = _load_cached(path, hkey)
            if tab is None:
                tab = _build_table(key)
                _store(path, hkey, tab)
            _tables[key] = tab
    return tab


@kernel
def _axis(v, lo, hi, n):
    """Index and weight of v on a uniform axis [lo, hi] with n nodes (clamped)."""
    f = (v - lo) / (hi - lo) * (n - 1)
    if f <= 0.0:
        return 0, 0.0
    if f >= n - 1:
        return n - 2, 1.0
    i = int(f)
    if i > n - 2:
        i = n - 2
    return i, f - i


@kernel
def creep_forces_nb(table, a, b, normal_force, creepage_x, creepage_y, spin, mu, shear_modulus,
                    poisson):
    """Scalar compiled creep-force law: (fx, fy, mz) in N, N, N m acting on the wheel.

    ``table`` from :func:`creep_table` (same ``poisson``); other arguments SI as in
    :func:`creep_forces`. No validation (compiled callers pass valid contacts; a zero normal
    force gives zero forces)."""
    if normal_force <= 0.0:
        return 0.0, 0.0, 0.0
    aob = a / b
    c = math.sqrt(a * b)
    c11, c22, c23 = _kalker_c123(aob, poisson, _TABLE)
    mun = mu * normal_force
    k = shear_modulus * c * c / mun
    sx = k * c11 * creepage_x
    sy = k * c22 * creepage_y
    sp = k * c * c23 * spin
    sign = 1.0
    if sx < 0.0:
        sign = -1.0
        sx = -sx
        sy = -sy
        sp = -sp
    hp = 0.5 * math.pi
    sxy = math.sqrt(sx * sx + sy * sy)
    rho = math.sqrt(sxy * sxy + sp * sp)
    if rho == 0.0:
        return 0.0, 0.0, 0.0
    t = rho / (1.0 + rho)
    alpha = math.atan2(sy, sx)
    beta = math.atan2(sp, sxy)
    vb = math.sqrt(abs(beta) / hp)
    if beta < 0.0:
        vb = -vb
    u = math.log(aob)
    i0, w0 = _axis(u, math.log(0.1), math.log(10.0), table.shape[0])
    i1, w1 = _axis(t, 0.0, 1.0, table.shape[1])
    i2, w2 = _axis(alpha, -hp, hp, table.shape[2])
    i3, w3 = _axis(vb, -1.0, 1.0, table.shape[3])
    first = i1 == 0
    f0 = 0.0
    f1 = 0.0
    f2 = 0.0
    for d0 in range(2):
        v0 = w0 if d0 == 1 else 1.0 - w0
        if v0 == 0.0:
            continue
        for d1 in range(2):
            if first:
                # first interval: F = t [Q0 (1 - w) + (F1/t1) w], w = t/t1, with the stored
                # linear slope Q0 (dF/drho at 0) -> exact linear theory limit
                v1 = v0 * (w1 * w1 if d1 == 1 else t * (1.0 - w1))
            else:
                v1 = v0 * (w1 if d1 == 1 else 1.0 - w1)
            if v1 == 0.0:
                continue
            for d2 in range(2):
                v2 = v1 * (w2 if d2 == 1 else 1.0 - w2)
                if v2 == 0.0:
                    continue
                for d3 in range(2):
                    v3 = v2 * (w3 if d3 == 1 else 1.0 - w3)
                    if v3 == 0.0:
                        continue
                    f0 += v3 * table[i0 + d0, i1 + d1, i2 + d2, i3 + d3, 0]
                    f1 += v3 * table[i0 + d0, i1 + d1, i2 + d2, i3 + d3, 1]
                    f2 += v3 * table[i0 + d0, i1 + d1, i2 + d2, i3 + d3, 2]
    return sign * f0 * mun, sign * f1 * mun, sign * f2 * mun * c


@njit(cache=True)
def creep_forces_batch_nb(table, a, b, normal_force, creepage_x, creepage_y, spin, mu,
                          shear_modulus, poisson, out):
    """Batch form: 1-D arrays in, ``out`` (3, M) filled with fx, fy (N), mz (N m)."""
    for k in range(a.shape[0]):
        r = creep_forces_nb(table, a[k], b[k], normal_force[k], creepage_x[k], creepage_y[k],
                            spin[k], mu[k], shear_modulus[k], poisson)
        out[0, k] = r[0]
        out[1, k] = r[1]
        out[2, k] = r[2]


def creep_forces(a, b, normal_force, creepage_x, creepage_y, spin, mu, shear_modulus, poisson):
    """Creep forces (fx, fy, mz) on the wheel from the FaStrip table (module docstring).

    ``a`` (rolling direction), ``b`` semi-axes (m), ``normal_force`` (N), creepages (-), ``spin``
    (1/m), ``mu`` (-), ``shear_modulus`` (Pa), ``poisson`` (scalar, -). Arguments broadcast;
    returns arrays (floats for scalar input) in N, N, N m. Agrees with
    ``solve_patch(method="fastrip", grid=(50, 50))`` within 5 % of mu N for a/b in [0.2, 5]
    (tests). Raises :class:`ContactError` naming the argument for invalid input.
    """
    nu = np.asarray(poisson, dtype=np.float64)
    if nu.ndim != 0:
        raise ContactError("poisson: must be a scalar for creep_forces (one table per ratio)")
    names = ("a", "b", "normal_force", "creepage_x", "creepage_y", "spin", "mu", "shear_modulus")
    try:
        arrs = np.broadcast_arrays(*(np.asarray(v, dtype=np.float64) for v in
                                     (a, b, normal_force, creepage_x, creepage_y, spin, mu,
                                      shear_modulus)))
    except ValueError as exc:
        raise ContactError(f"arguments: shapes do not broadcast ({exc})") from exc
    for name, v in zip(names, arrs):
        if not np.all(np.isfinite(v)):
            raise ContactError(f"{name}: must be finite")
    for name in ("a", "b", "normal_force", "mu", "shear_modulus"):
        v = arrs[names.index(name)]
        if np.any(v <= 0.0):
            raise ContactError(f"{name}: must be > 0 (got {v[v <= 0.0].ravel()[0]})")
    table = creep_table(float(nu))
    shape = arrs[0].shape
    flat = [np.ascontiguousarray(v.ravel()) for v in arrs]
    out = np.empty((3, flat[0].size))
    creep_forces_batch_nb(table, *flat, float(nu), out)
    if shape == ():
        return float(out[0, 0]), float(out[1, 0]), float(out[2, 0])
    return tuple(out[k].reshape(shape) for k in range(3))
