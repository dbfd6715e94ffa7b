"""Wear depth and wear area per wheel from recorded contact samples (batched, compiled).

For every valid patch record: FaStrip (or FASTSIM) cell solution with
``contact.tangential.patch_cells_nb`` into per-block scratch buffers, the wear law per cell and the
strip sum (:func:`wear.depth.strip_wear_nb`, Eq. 2-5), the circumferential factor
``v Δt / (2π R)`` (Eq. 6) and the conservative mapping onto the wheel's profile node grid
(:func:`wear.depth.deposit_strips_nb`). Nothing of size (patches x cells) is ever stored: the
samples are processed in chunks of ``chunk_patches`` valid records, so the memory is O(chunk)
plus O(blocks x wheels x nodes). Blocks of a chunk run in parallel with numba threads (one thread
is the serial case); the partition depends only on the chunk size, so results do not depend on
the thread count.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import NamedTuple

import numba
import numpy as np
from numba import njit, prange

from railwear.contact.profiles import DEFAULT_WHEEL_GRID, WheelProfile
from railwear.contact.tangential import (BOUND_ELLIPTIC, BOUND_PARABOLIC, METHOD_FASTRIP, METHOD_FASTSIM,
                                patch_cells_nb)
from railwear.wear.depth import (MAPPING_ARC, NOMINAL_RADIUS, ProfileGrid, WearModel, _interp_nb,
                        _mapping_code, deposit_strips_nb, strip_wear_nb)
from railwear.wear.errors import WearError
from railwear.wear.samples import WHEEL_NAMES, ContactSamples, adaptive_records, all_records, wheel_sides

__all__ = ["WearSettings", "WearResult", "accumulate_wear"]

_METHODS = {"fastrip": METHOD_FASTRIP, "fastsim": METHOD_FASTSIM}
_BOUNDS = {"elliptic": BOUND_ELLIPTIC, "parabolic": BOUND_PARABOLIC}


@dataclass(frozen=True)
class WearSettings:
    """Settings of the wear computation (SI).

    ``model`` wear law and density; ``method`` "fastrip"/"fastsim"; ``cells=(nx, ny)`` per patch
    (paper: 50 x 50); ``bound`` "elliptic"/"parabolic"; ``shear_modulus`` [Pa] and ``poisson`` of
    wheel/rail steel (E = 210 GPa, ν = 0.28 -> G = 82 GPa); ``nominal_radius`` R of Eq. 6 [m];
    ``mapping`` "arc"/"tangent" (:mod:`wear.depth`); profile ``grid`` (n, y_min, y_max);
    ``chunk_patches`` valid records per compiled call; ``lateral_axis``: direction of the
    patch's lateral axis (and of creepage_y, spin) in the samples -- "track" (default: the
    track's lateral axis, left positive, so +y is the field side on left wheels and the flange
    side on right wheels) or "field" (field side positive on every wheel).

    ``sampling``: which patches are solved -- "all" (every valid record) or "adaptive"
    (:func:`wear.samples.adaptive_records`, the default): consecutive records of a wheel and
    patch slot whose state stays within ``sampling_tolerance`` (relative, on N, a, b, creepages,
    v, μ, cos δ), ``sampling_y_tolerance`` [m] (contact position on the wheel) and
    ``sampling_spacing`` [m] (distance) of the group's first record share one patch solution
    (the middle record's); each record still gets its wear at its own contact position, strip
    width and distance. Groups also end at chunk boundaries (every ``chunk_patches`` records).
    Defaults 0.1 / 1 mm / 1 m: wear areas within 0.4 % of "all" per wheel on the demo and the
    5 km stretch (benchmarks/bench_wear.py), about half the patch solutions.
    """

    model: WearModel = field(default_factory=WearModel)
    method: str = "fastrip"
    cells: tuple = (50, 50)
    bound: str = "elliptic"
    shear_modulus: float = 82.0e9
    poisson: float = 0.28
    nominal_radius: float = NOMINAL_RADIUS
    mapping: str = "arc"
    grid: tuple = DEFAULT_WHEEL_GRID
    chunk_patches: int = 65536
    lateral_axis: str = "track"
    sampling: str = "adaptive"
    sampling_tolerance: float = 0.1
    sampling_y_tolerance: float = 1.0e-3
    sampling_spacing: float = 1.0

    def __post_init__(self):
        if self.sampling not in ("all", "adaptive"):
            raise WearError("sampling", f"must be 'all' or 'adaptive', got {self.sampling!r}")
        for name, lo, hi in (("sampling_tolerance", 0.0, 0.5), ("sampling_y_tolerance", 0.0, 0.01),
                             ("sampling_spacing", 1e-9, 100.0)):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)
                    and lo <= v <= hi):
                raise WearError(name, f"must be in [{lo:g}, {hi:g}], got {v!r}")
        if self.lateral_axis not in ("track", "field"):
            raise WearError("lateral_axis", f"must be 'track' or 'field', got {self.lateral_axis!r}")
        if not isinstance(self.model, WearModel):
            raise WearError("model", "must be a WearModel")
        if self.method not in _METHODS:
            raise WearError("method", f"must be one of {sorted(_METHODS)}, got {self.method!r}")
        if self.bound not in _BOUNDS:
            raise WearError("bound", f"must be one of {sorted(_BOUNDS)}, got {self.bound!r}")
        try:
            nx, ny = (int(v) for v in self.cells)
        except (TypeError, ValueError):
            raise WearError("cells", f"must be a pair (nx, ny), got {self.cells!r}") from None
        if not (1 <= nx <= 1000 and 1 <= ny <= 1000):
            raise WearError("cells", f"nx, ny must be in 1 ... 1000, got {self.cells!r}")
        for name, lo, hi in (("shear_modulus", 1e9, 1e12), ("poisson", 0.0, 0.4999),
                             ("nominal_radius", 0.05, 2.0)):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and lo <= v <= hi):
                raise WearError(name, f"must be in [{lo:g}, {hi:g}], got {v!r}")
        _mapping_code(self.mapping)
        if not (isinstance(self.chunk_patches, int) and self.chunk_patches >= 1):
            raise WearError("chunk_patches", f"must be an integer >= 1, got {self.chunk_patches!r}")


@dataclass(frozen=True, eq=False)
class WearResult:
    """Wear of the wheels over the simulated samples (SI).

    ``y`` (n,) profile node positions [m]; ``depth`` (n_wheels, n) wear depth normal to the
    surface [m]; ``area`` (n_wheels,) removed cross-section ∫W dσ [m²]; ``mass`` (n_wheels,)
    removed mass summed over the cells [kg]; ``lost_area`` (n_wheels,) area that fell outside the
    node grid [m²]; ``distance`` Σ v Δt [m]; ``n_patches`` valid records used; ``grids`` the
    :class:`ProfileGrid` per wheel; ``wheel_names``; ``n_evaluated`` patch solutions computed
    (= ``n_patches`` with ``sampling = "all"``).
    """

    y: np.ndarray
    depth: np.ndarray
    area: np.ndarray
    mass: np.ndarray
    lost_area: np.ndarray
    distance: float
    n_patches: int
    grids: tuple
    wheel_names: tuple
    n_evaluated: int = 0

    @property
    def area_mm2(self) -> np.ndarray:
        return self.area * 1e6

    @property
    def total_area_mm2(self) -> float:
        return float(self.area.sum() * 1e6)


@njit(cache=True)
def _patch_cells(a, b, N, cx, cy, sp, mu, G, nu, method_code, bound_code, px, py, sx, sy, pz,
                 syv, sdx):
    """patch_cells_nb with the method/bound codes as literal constants at each call site, so the
    compiler can specialise the cell loop (measured ~1.5x faster than passing them through)."""
    if method_code == METHOD_FASTRIP:
        if bound_code == BOUND_ELLIPTIC:
            return patch_cells_nb(a, b, N, cx, cy, sp, mu, G, nu, METHOD_FASTRIP, BOUND_ELLIPTIC,
                                  px, py, sx, sy, pz, syv, sdx)
        return patch_cells_nb(a, b, N, cx, cy, sp, mu, G, nu, METHOD_FASTRIP, BOUND_PARABOLIC,
                              px, py, sx, sy, pz, syv, sdx)
    if bound_code == BOUND_ELLIPTIC:
        return patch_cells_nb(a, b, N, cx, cy, sp, mu, G, nu, METHOD_FASTSIM, BOUND_ELLIPTIC,
                              px, py, sx, sy, pz, syv, sdx)
    return patch_cells_nb(a, b, N, cx, cy, sp, mu, G, nu, METHOD_FASTSIM, BOUND_PARABOLIC,
                          px, py, sx, sy, pz, syv, sdx)


class PatchNodes(NamedTuple):
    """The records whose patch is solved (1-D, one entry per node): normal force [N], creepages
    ξ, η [-], spin [1/m], semi-axes a, b [m], μ, rolling speed [m/s], wheel index, and
    ``offsets`` (m + 1) into the members."""
    N: np.ndarray
    cx: np.ndarray
    cy: np.ndarray
    sp: np.ndarray
    a: np.ndarray
    b: np.ndarray
    mu: np.ndarray
    v: np.ndarray
    wheel: np.ndarray
    offsets: np.ndarray


class Members(NamedTuple):
    """The records that take a node's wear (1-D): semi-axis b [m], contact position on the wheel
    [m], contact angle [rad], distance v·Δt [m], weight."""
    b: np.ndarray
    wheel_y: np.ndarray
    angle: np.ndarray
    dist: np.ndarray
    weight: np.ndarray


class PatchLaw(NamedTuple):
    """How a patch is solved and worn: G [Pa], ν, tangential method and bound codes, the patch
    grid nx × ny, wear-law code and parameters, density [kg/m³], nominal radius [m]."""
    G: float
    nu: float
    method_code: int
    bound_code: int
    nx: int
    ny: int
    law_code: int
    prm: np.ndarray
    density: float
    radius: float


class DepthGrid(NamedTuple):
    """Where wear is deposited: the wheels' sides, the mapping code, the lateral grid edges [m]
    and per wheel the arc-length edges [m]."""
    sides: np.ndarray
    mapping_code: int
    y_edges: np.ndarray
    sig_edges: np.ndarray


class Accumulators(NamedTuple):
    """Per block (first axis, one per parallel block): depth (nblk, n_wheels, n) [m·m/m],
    mass (nblk, n_wheels) [kg], lost area (nblk, n_wheels) [m²]."""
    depth: np.ndarray
    mass: np.ndarray
    lost: np.ndarray


@njit(cache=True, parallel=True)
def _wear_kernel(nodes, members, law, grid, acc):
    """Accumulate node depth, mass and lost area (:class:`Accumulators`) for the m solved
    records ``nodes`` (:class:`PatchNodes`). Each member ``offsets[g]:offsets[g+1]`` of node g
    (:class:`Members`: semi-axis, contact position, angle, distance v Δt, weight) receives its
    weight × the node's wear per metre: strip j's worn area rate δ_j Δy (node) spread over the
    member's own strip j (width 2 b/ny) at its own position, Eq. 6 with its own distance.
    Blocks are contiguous ranges of nodes, one scratch set each."""
    N, cx, cy, sp, a, b, mu, v, wheel, offsets = nodes
    m_b, m_wy, m_ca, m_dist, m_f = members
    G, nu, method_code, bound_code, nx, ny, law_code, prm, density, radius = law
    sides, mapping_code, y_edges, sig_edges = grid
    depth_acc, mass_acc, lost_acc = acc
    nblk = mass_acc.shape[0]
    m = N.shape[0]
    per = (m + nblk - 1) // nblk
    two_pi_r = 2.0 * math.pi * radius
    for blk in prange(nblk):
        px = np.empty((ny, nx))
        py = np.empty((ny, nx))
        sx = np.empty((ny, nx))
        sy = np.empty((ny, nx))
        pz = np.empty((ny, nx))
        syv = np.empty(ny)
        sdx = np.empty(ny)
        sdep = np.empty(ny)
        smem = np.empty(ny)
        ymem = np.empty(ny)
        i0 = blk * per
        i1 = min(m, i0 + per)
        for k in range(i0, i1):
            _patch_cells(a[k], b[k], N[k], cx[k], cy[k], sp[k], mu[k], G, nu, method_code,
                         bound_code, px, py, sx, sy, pz, syv, sdx)
            dyv = 2.0 * b[k] / ny
            mass = strip_wear_nb(px, py, sx, sy, pz, sdx, dyv, v[k], law_code, prm, density, sdep)
            w = wheel[k]
            side = sides[w]
            for q in range(offsets[k], offsets[k + 1]):
                step = m_dist[q] * m_f[q]
                mass_acc[blk, w] += mass * step
                if mass == 0.0 or step == 0.0:
                    continue
                if m_b[q] == b[k]:
                    dym = dyv
                    fac = step / two_pi_r
                    for j in range(ny):
                        smem[j] = sdep[j] * fac
                        ymem[j] = syv[j]
                else:
                    dym = 2.0 * m_b[q] / ny
                    fac = step / two_pi_r * dyv / dym
                    for j in range(ny):
                        smem[j] = sdep[j] * fac
                        ymem[j] = -m_b[q] + (j + 0.5) * dym
                if mapping_code == MAPPING_ARC:
                    centre = _interp_nb(m_wy[q], y_edges, sig_edges[w])
                    lost = deposit_strips_nb(ymem, dym, smem, centre, 1.0, side, sig_edges[w],
                                             depth_acc[blk, w])
                else:
                    lost = deposit_strips_nb(ymem, dym, smem, m_wy[q], math.cos(m_ca[q]), side,
                                             y_edges, depth_acc[blk, w])
                lost_acc[blk, w] += lost


def _grids(profiles, n_wheels, grid) -> tuple:
    if isinstance(profiles, WheelProfile):
        profiles = [profiles] * n_wheels
    try:
        profiles = list(profiles)
    except TypeError:
        raise WearError("profiles", "must be a WheelProfile or a sequence of one per wheel") from None
    if len(profiles) != n_wheels:
        raise WearError("profiles", f"needs one profile per wheel ({n_wheels}), got {len(profiles)}")
    cache = {}
    out = []
    for p in profiles:
        if not isinstance(p, WheelProfile):
            raise WearError("profiles", f"must be WheelProfile objects, got {type(p).__name__}")
        if id(p) not in cache:
            cache[id(p)] = ProfileGrid.for_profile(p, *grid)
        out.append(cache[id(p)])
    return tuple(out)


def accumulate_wear(samples: ContactSamples, profiles, settings: WearSettings | None = None,
                    threads: int | None = None) -> WearResult:
    """Wear depth per profile node, wear area and mass per wheel from contact ``samples``.

    ``profiles``: the current wheel profile (one :class:`WheelProfile` for all wheels, or one per
    wheel, index order 1L, 1R, 2L, ...); wheel sides: even index left (+1), odd right (-1).
    ``threads``: numba threads for this call (default: numba's setting). Depth is the
    circumferential average over the run (Eq. 6) normal to the surface, on the grid of
    ``settings.grid``.
    """
    if not isinstance(samples, ContactSamples):
        raise WearError("samples", f"must be ContactSamples, not {type(samples).__name__}")
    st = settings or WearSettings()
    nw = samples.n_wheels
    grids = _grids(profiles, nw, st.grid)
    n = grids[0].n
    y_edges = np.ascontiguousarray(grids[0].y_edges)
    sig_edges = np.ascontiguousarray(np.stack([g.sigma_edges for g in grids]))
    sides = wheel_sides(nw) if st.lateral_axis == "track" else np.ones(nw, dtype=np.int64)
    nx, ny = (int(c) for c in st.cells)
    depth = np.zeros((nw, n))
    mass = np.zeros(nw)
    lost = np.zeros(nw)
    prm = np.ascontiguousarray(st.model.params_array)
    law = PatchLaw(float(st.shear_modulus), float(st.poisson), _METHODS[st.method], _BOUNDS[st.bound], nx, ny,
                   st.model.law_code, prm, float(st.model.density), float(st.nominal_radius))
    grid = DepthGrid(sides, _mapping_code(st.mapping), y_edges, sig_edges)
    old_threads = numba.get_num_threads()
    if threads is not None:
        if not (isinstance(threads, int) and 1 <= threads <= numba.config.NUMBA_NUM_THREADS):
            raise WearError("threads", f"must be in 1 ... {numba.config.NUMBA_NUM_THREADS}, got {threads!r}")
        numba.set_num_threads(threads)
    try:
        per_sample = max(1, nw * samples.n_patch_max)
        step = max(1, st.chunk_patches // per_sample)
        n_used = 0
        n_eval = 0
        for s0 in range(0, samples.n_samples, step):
            s1 = min(samples.n_samples, s0 + step)
            n_used += int(np.count_nonzero(samples.valid[s0:s1]))
            sub = samples.subset(s0, s1)
            if st.sampling == "all":
                rs, rw, rp, offsets, mem_s, mem_f = all_records(sub.valid)
            else:
                rs, rw, rp, offsets, mem_s, mem_f = adaptive_records(
                    sub, st.sampling_tolerance, st.sampling_y_tolerance, st.sampling_spacing)
            m = rs.size
            if m == 0:
                continue
            n_eval += m
            c = np.ascontiguousarray

            def take(name):
                return c(getattr(sub, name)[rs, rw, rp])

            mem_w = np.repeat(rw, np.diff(offsets))
            mem_p = np.repeat(rp, np.diff(offsets))

            def mem(name):
                return c(getattr(sub, name)[mem_s, mem_w, mem_p])

            m_dist = c(sub.patch_speed(mem_s, mem_w, mem_p) * sub.dt[mem_s])
            nblk = max(1, min(64, m // 256))
            d_acc = np.zeros((nblk, nw, n))
            m_acc = np.zeros((nblk, nw))
            l_acc = np.zeros((nblk, nw))
            nodes = PatchNodes(take("normal_force"), take("creepage_x"), take("creepage_y"), take("spin"),
                               take("a"), take("b"), take("mu"), c(sub.patch_speed(rs, rw, rp)),
                               c(rw.astype(np.int64)), c(offsets))
            members = Members(mem("b"), mem("wheel_y"), mem("contact_angle"), m_dist, c(mem_f))
            _wear_kernel(nodes, members, law, grid, Accumulators(d_acc, m_acc, l_acc))
            depth += d_acc.sum(axis=0)
            mass += m_acc.sum(axis=0)
            lost += l_acc.sum(axis=0)
    finally:
        numba.set_num_threads(old_threads)
    area = np.array([depth[w] @ grids[w].dsigma for w in range(nw)])
    names = WHEEL_NAMES if nw == len(WHEEL_NAMES) else tuple(f"wheel{i}" for i in range(nw))
    depth.setflags(write=False)
    return WearResult(grids[0].y, depth, area, mass, lost, samples.distance, n_used, grids, names,
                      n_eval)

