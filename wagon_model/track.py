"""Track layout: straights, clothoid transitions and circular arcs along the arc length ``s``.

Conventions (architecture.md "Track coordinates"):

* ``s`` [m] arc length along the centreline; lateral offset positive to the **left** in the running
  direction; vertical up; **curvature κ [1/m] positive for left-hand curves** (radius signed
  the same way).
* ``superelevation`` u [m] is signed like the curvature: **u > 0 raises the right rail** above the
  left one, which is the normal (outer-rail) cant of a left-hand curve; a normally canted curve has
  ``u·κ ≥ 0`` and the cant deficiency is simply ``u_eq(κ, V) − u`` (see
  :func:`equilibrium_superelevation`). ``cant_angle = asin(u / cant_base)`` carries the same sign:
  positive tilts the track plane down towards the left. As a rotation about the running
  direction x (x forward, y left, z up, right-handed) the track roll is ``−cant_angle``.
* ``inclination`` = rail inclination as a slope tan δ (1:40 → 0.025), rails leaning inwards
  (brief T1); may vary along s (piecewise-linear table).
* ``gauge`` [m] = nominal gauge + widening ``c_w·|κ|`` with ``c_w = 0.02 m · 100 m`` [P Eq. 1];
  in transitions the widening follows |κ| linearly [A: the paper states it for arcs only].

Every segment has linear curvature and linear superelevation in its local coordinate
``t ∈ [0, L]`` (straight: κ = 0; arc: κ = 1/R; clothoid: κ ramps; superelevation ramps linearly),
so the heading is the exact quadratic ``ψ = ψ0 + κ0 t + (κ1 − κ0) t²/(2L)`` (ψ = ∫κ ds) and the
centreline ``(x, y) = ∫(cos ψ, sin ψ) ds`` is integrated by Gauss–Legendre quadrature on short
sub-intervals (error ≪ 1 µm).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from .errors import TrackError

__all__ = [
    "Segment", "straight", "arc", "clothoid", "Track", "TrackState",
    "gauge_widening", "ramp_twist", "equilibrium_superelevation",
    "NOMINAL_GAUGE", "GAUGE_WIDENING_COEFF", "CANT_BASE",
]

NOMINAL_GAUGE = 1.435          #: [m] standard gauge on straight track — [P §2.1]
GAUGE_WIDENING_COEFF = 2.0     #: c_w = 0.02 m · 100 m [m²], ΔG = c_w/R — [P Eq. 1]
CANT_BASE = 1.5                #: contact-point base for u ↔ cant angle [m] — [L: brief §2.2]

_GL_X, _GL_W = np.polynomial.legendre.leggauss(8)


@njit(cache=True)
def _centreline_nb(L, k0, k1, m, first, x0, y0, psi0, gl_x, gl_w, psi_start, kn_t, kn_x, kn_y):
    """Centreline integration along all segments (the loop of the former per-segment numpy
    code, same operations in the same order): segment i starts at heading ``psi_start[i]``
    (filled) and is cut into ``m[i]`` equal sub-intervals whose start knots (local t, x, y) go to
    ``kn_*[first[i] + j]``; ∫(cos ψ, sin ψ) dt per sub-interval by Gauss–Legendre (``gl_x``,
    ``gl_w`` on [−1, 1]) with the exact quadratic heading. Returns the end pose (x, y, ψ)."""
    x, y, psi = x0, y0, psi0
    ng = gl_x.size
    for i in range(L.size):
        Li = L[i]
        a, dk = k0[i], k1[i] - k0[i]
        psi_start[i] = psi
        mi = m[i]
        step = Li / mi
        accx = 0.0
        accy = 0.0
        for j in range(mi):
            ta = j * step
            tb = Li if j == mi - 1 else (j + 1) * step
            half = 0.5 * (tb - ta)
            mid = 0.5 * (ta + tb)
            cx = 0.0
            cy = 0.0
            for g in range(ng):
                tau = mid + half * gl_x[g]
                ps = psi + a * tau + dk * tau * tau / (2.0 * Li)
                cx += math.cos(ps) * gl_w[g]
                cy += math.sin(ps) * gl_w[g]
            k = first[i] + j
            kn_t[k] = ta
            kn_x[k] = x + accx
            kn_y[k] = y + accy
            accx += half * cx
            accy += half * cy
        x = x + accx
        y = y + accy
        psi = psi + a * Li + dk * Li * Li / (2.0 * Li)
    return x, y, psi


def _fin(name: str, x) -> float:
    try:
        v = float(x)
    except (TypeError, ValueError):
        raise TrackError(f"must be a real number, got {x!r}", name) from None
    if math.isnan(v):
        raise TrackError("must not be NaN", name)
    return v


def _curv_from_radius(name: str, r) -> float | None:
    if r is None:
        return None
    r = _fin(name, r)
    if r == 0.0:
        raise TrackError("radius must be non-zero (use math.inf for straight track)", name)
    return 0.0 if math.isinf(r) else 1.0 / r


@dataclass(frozen=True)
class Segment:
    """One layout element with linear curvature and superelevation over its ``length``.

    ``None`` values (only for ``kind == "clothoid"``) are filled from the neighbours when the
    :class:`Track` is built: a start value from the previous segment's end, an end value from
    the next segment's start.
    """

    kind: str
    length: float
    curvature_start: float | None
    curvature_end: float | None
    superelevation_start: float | None
    superelevation_end: float | None

    def __post_init__(self):
        if self.kind not in ("straight", "arc", "clothoid", "generic"):
            raise TrackError(f"unknown segment kind {self.kind!r}", "Segment.kind")
        L = _fin("Segment.length", self.length)
        if not (L > 0.0 and math.isfinite(L)):
            raise TrackError(f"must be a finite length > 0 m, got {L:g}", "Segment.length")
        object.__setattr__(self, "length", L)
        for n in ("curvature_start", "curvature_end", "superelevation_start", "superelevation_end"):
            v = getattr(self, n)
            if v is None:
                if self.kind != "clothoid":
                    raise TrackError("only a clothoid may take its value from a neighbour", f"Segment.{n}")
                continue
            v = _fin(f"Segment.{n}", v)
            if not math.isfinite(v):
                raise TrackError("must be finite", f"Segment.{n}")
            object.__setattr__(self, n, v)


def straight(length: float, superelevation: float = 0.0, superelevation_end: float | None = None) -> Segment:
    """Straight track (κ = 0) of ``length`` [m]; optional linear superelevation ramp [m]."""
    u1 = superelevation if superelevation_end is None else superelevation_end
    return Segment("straight", length, 0.0, 0.0, superelevation, u1)


def arc(length: float, radius: float, superelevation: float = 0.0) -> Segment:
    """Circular arc: signed ``radius`` [m] (> 0 left-hand), constant superelevation [m]."""
    k = _curv_from_radius("arc.radius", radius)
    return Segment("arc", length, k, k, superelevation, superelevation)


def clothoid(length: float, radius_start: float | None = None, radius_end: float | None = None,
             superelevation_start: float | None = None, superelevation_end: float | None = None) -> Segment:
    """Clothoid transition: curvature and superelevation ramp linearly over ``length`` [m].

    Signed radii [m] (``math.inf`` = straight); ``None`` = take from the neighbouring segment.
    """
    return Segment("clothoid", length, _curv_from_radius("clothoid.radius_start", radius_start),
                   _curv_from_radius("clothoid.radius_end", radius_end),
                   superelevation_start, superelevation_end)


def gauge_widening(curvature, coeff: float = GAUGE_WIDENING_COEFF):
    """Gauge widening ``ΔG = coeff·|κ|`` [m] — paper Eq. 1: 0.02 m at R = 100 m."""
    return coeff * np.abs(np.asarray(curvature, dtype=float))


def ramp_twist(delta_u: float, length: float) -> float:
    """Twist of a superelevation ramp ``g = Δu / L`` [m/m]; ×1000 gives ‰ (mm per m)."""
    L = _fin("length", length)
    if L <= 0.0:
        raise TrackError(f"must be > 0 m, got {L:g}", "length")
    return _fin("delta_u", delta_u) / L


def equilibrium_superelevation(curvature, speed, cant_base: float = CANT_BASE, g: float = 9.81):
    """Balanced superelevation ``u_eq = e·V²·κ/g`` [m] (signed like κ) — [L: brief §2.2]."""
    return cant_base * np.asarray(speed, float) ** 2 * np.asarray(curvature, float) / g


@dataclass(frozen=True)
class TrackState:
    """Track quantities at the queried ``s`` (arrays shaped like ``s``, floats for scalar s)."""

    s: np.ndarray
    curvature: np.ndarray        # [1/m], > 0 left-hand
    superelevation: np.ndarray   # [m], > 0 right rail higher
    cant_angle: np.ndarray       # [rad], asin(u / cant_base)
    gauge: np.ndarray            # [m]
    inclination: np.ndarray      # rail inclination tan δ [-]
    heading: np.ndarray          # [rad], ψ = ψ0 + ∫κ ds
    x: np.ndarray                # centreline [m]
    y: np.ndarray                # centreline [m]
    twist: np.ndarray            # du/ds [m/m] (×1000 → ‰)


class Track:
    """A track built from :class:`Segment` s with vectorised queries :meth:`at`.

    Parameters
    ----------
    segments : sequence of Segment (see :func:`straight`, :func:`arc`, :func:`clothoid`).
    inclination : rail inclination tan δ: a float (default 1/40 [P §2.1]) or a table
        ``(s_nodes, values)`` interpolated linearly along s (constant beyond the ends).
    nominal_gauge : gauge on straight track [m] — [P: 1.435 m].
    gauge_widening_coeff : c_w in ΔG = c_w |κ| [m²] — [P Eq. 1: 2.0 m²].
    cant_base : base for u → cant angle [m] — [L: 1.5 m].
    min_radius : smallest admissible |R| [m] — [A: 50 m; the line's tightest curves are ≈ 180 m].
    max_superelevation : largest admissible |u| [m] — [A: 0.2 m].
    superelevation_tolerance : allowed jump of u between consecutive segments [m] — [A: 1 µm].
    s_start, x0, y0, heading0 : chainage and pose of the start point [m, m, m, rad].
    """

    def __init__(self, segments, inclination=1.0 / 40.0, nominal_gauge: float = NOMINAL_GAUGE,
                 gauge_widening_coeff: float = GAUGE_WIDENING_COEFF, cant_base: float = CANT_BASE,
                 min_radius: float = 50.0, max_superelevation: float = 0.2,
                 superelevation_tolerance: float = 1e-6, s_start: float = 0.0, x0: float = 0.0,
                 y0: float = 0.0, heading0: float = 0.0):
        segs = list(segments)
        if not segs:
            raise TrackError("at least one segment is required", "segments")
        for i, sg in enumerate(segs):
            if not isinstance(sg, Segment):
                raise TrackError(f"must be a Segment, got {type(sg).__name__}", f"segments[{i}]")
        self._init_settings(inclination, nominal_gauge, gauge_widening_coeff, cant_base, min_radius,
                            max_superelevation, superelevation_tolerance, s_start, x0, y0, heading0)
        tol, inclination, s_start, x0, y0, heading0 = self._settings

        n = len(segs)
        k0 = [sg.curvature_start for sg in segs]
        k1 = [sg.curvature_end for sg in segs]
        u0 = [sg.superelevation_start for sg in segs]
        u1 = [sg.superelevation_end for sg in segs]
        for start, end, what in ((k0, k1, "curvature"), (u0, u1, "superelevation")):
            for i in range(n):
                if start[i] is None:
                    if i == 0 or end[i - 1] is None:
                        raise TrackError(f"{what} at the start cannot be taken from a neighbour",
                                         f"segments[{i}].{what}_start")
                    start[i] = end[i - 1]
            for i in range(n - 1, -1, -1):
                if end[i] is None:
                    if i == n - 1 or start[i + 1] is None:
                        raise TrackError(f"{what} at the end cannot be taken from a neighbour",
                                         f"segments[{i}].{what}_end")
                    end[i] = start[i + 1]
        self._segments = tuple(segs)
        self._setup(np.array([sg.length for sg in segs], float), np.array(k0, float), np.array(k1, float),
                    np.array(u0, float), np.array(u1, float), tol, inclination, s_start, x0, y0, heading0)

    def _init_settings(self, inclination=1.0 / 40.0, nominal_gauge: float = NOMINAL_GAUGE,
                       gauge_widening_coeff: float = GAUGE_WIDENING_COEFF, cant_base: float = CANT_BASE,
                       min_radius: float = 50.0, max_superelevation: float = 0.2,
                       superelevation_tolerance: float = 1e-6, s_start: float = 0.0, x0: float = 0.0,
                       y0: float = 0.0, heading0: float = 0.0):
        """Check and store the scalar settings (``__init__`` arguments after ``segments``)."""
        self.nominal_gauge = self._pos("nominal_gauge", nominal_gauge)
        self.gauge_widening_coeff = _fin("gauge_widening_coeff", gauge_widening_coeff)
        if self.gauge_widening_coeff < 0.0:
            raise TrackError("must be >= 0 m²", "gauge_widening_coeff")
        self.cant_base = self._pos("cant_base", cant_base)
        self.min_radius = self._pos("min_radius", min_radius)
        self.max_superelevation = self._pos("max_superelevation", max_superelevation)
        if self.max_superelevation >= self.cant_base:
            raise TrackError("must be smaller than cant_base", "max_superelevation")
        tol = _fin("superelevation_tolerance", superelevation_tolerance)
        pose = tuple(_fin(n, v) for n, v in
                     (("s_start", s_start), ("x0", x0), ("y0", y0), ("heading0", heading0)))
        self._settings = (tol, inclination) + pose

    def _setup(self, L, k0, k1, u0, u1, tol, inclination, s_start, x0, y0, heading0):
        """Check the segment arrays (vectorised; the first bad segment is reported as the
        per-segment loop did) and build the centreline."""
        kmax = 1.0 / self.min_radius
        bad = ((np.abs(k0) > kmax * (1 + 1e-12)) | (np.abs(k1) > kmax * (1 + 1e-12))
               | (np.abs(u0) > self.max_superelevation) | (np.abs(u1) > self.max_superelevation))
        bad[1:] |= np.abs(u0[1:] - u1[:-1]) > tol
        if bad.any():
            i = int(np.argmax(bad))
            for name, v in (("curvature_start", k0[i]), ("curvature_end", k1[i])):
                if abs(v) > kmax * (1 + 1e-12):
                    raise TrackError(f"|radius| {1 / abs(v):g} m is below min_radius {self.min_radius:g} m",
                                     f"segments[{i}].{name}")
            for name, v in (("superelevation_start", u0[i]), ("superelevation_end", u1[i])):
                if abs(v) > self.max_superelevation:
                    raise TrackError(f"|u| = {abs(v):g} m exceeds max_superelevation "
                                     f"{self.max_superelevation:g} m", f"segments[{i}].{name}")
            raise TrackError(f"superelevation jumps from {u1[i - 1]:g} m to {u0[i]:g} m "
                             "(insert a ramp/clothoid)", f"segments[{i}].superelevation_start")
        self._L = L
        self._s0 = s_start + np.concatenate(([0.0], np.cumsum(self._L)[:-1]))
        self._k0, self._k1 = k0, k1
        self._u0, self._u1 = u0, u1
        self.s_start = s_start
        self.s_end = float(s_start + self._L.sum())
        self._build_centreline(x0, y0, heading0)
        self._set_inclination(inclination)

    @property
    def segments(self) -> tuple:
        """The :class:`Segment` s of the track (with the neighbour values filled in for a track
        built :meth:`from_samples`, made on first use)."""
        if self._segments is None:
            self._segments = tuple(Segment("generic", L, a, b, c, d) for L, a, b, c, d in
                                   zip(self._L.tolist(), self._k0.tolist(), self._k1.tolist(),
                                       self._u0.tolist(), self._u1.tolist()))
        return self._segments

    # ---- construction helpers -----------------------------------------------------------
    @staticmethod
    def _pos(name, v) -> float:
        x = _fin(name, v)
        if not (x > 0.0 and math.isfinite(x)):
            raise TrackError(f"must be finite and > 0, got {x:g}", name)
        return x

    @classmethod
    def from_samples(cls, s, curvature, superelevation, **kwargs) -> "Track":
        """Track from a survey table: κ and u linear between the nodes ``s`` (route-file columns).

        Each interval becomes a generic segment (linear κ = clothoid piece); ``s[0]`` is the start.
        """
        s = np.asarray(s, float)
        k = np.asarray(curvature, float)
        u = np.asarray(superelevation, float)
        if s.ndim != 1 or s.size < 2:
            raise TrackError("needs at least two nodes", "s")
        if k.shape != s.shape or u.shape != s.shape:
            raise TrackError("curvature and superelevation must have the shape of s", "curvature")
        if not np.all(np.isfinite(s)) or np.any(np.diff(s) <= 0.0):
            raise TrackError("must be finite and strictly increasing", "s")
        if not (np.all(np.isfinite(k)) and np.all(np.isfinite(u))):
            raise TrackError("curvature and superelevation must be finite", "curvature")
        kwargs.setdefault("s_start", float(s[0]))
        # the nodes' intervals are generic segments, built as arrays (a survey table or the
        # mirrored sample of a line has 10^5 of them; Segment objects are made only on demand)
        self = cls.__new__(cls)
        self._init_settings(**kwargs)
        tol, incl, s_start, x0, y0, heading0 = self._settings
        self._segments = None
        self._setup(np.diff(s), k[:-1].copy(), k[1:].copy(), u[:-1].copy(), u[1:].copy(), tol, incl,
                    s_start, x0, y0, heading0)
        return self

    def _heading_local(self, i, t):
        """Heading at local coordinate t of segment(s) i (vectorised)."""
        return (self._psi0[i] + self._k0[i] * t
                + (self._k1[i] - self._k0[i]) * t * t / (2.0 * self._L[i]))

    def _integrate(self, i, ta, tb):
        """∫_{ta}^{tb} (cos ψ, sin ψ) dt within segment(s) i by 8-point Gauss–Legendre."""
        i, ta, tb = np.broadcast_arrays(np.asarray(i), np.asarray(ta, float), np.asarray(tb, float))
        half = 0.5 * (tb - ta)
        tau = (0.5 * (ta + tb))[..., None] + half[..., None] * _GL_X
        psi = self._heading_local(i[..., None], tau)
        dx = half * (np.cos(psi) @ _GL_W)
        dy = half * (np.sin(psi) @ _GL_W)
        return dx, dy

    def _build_centreline(self, x0, y0, psi0, ds_max=25.0, dpsi_max=0.1):
        """Knots of the centreline: each segment cut into ``m = max(1, ⌈L/ds_max⌉, ⌈Δψ/dpsi_max⌉)``
        sub-intervals, (x, y) at their starts (compiled loop, :func:`_centreline_nb`)."""
        L = self._L
        dpsi = L * np.maximum(np.abs(self._k0), np.abs(self._k1))
        m = np.maximum(1, np.maximum(np.ceil(L / ds_max), np.ceil(dpsi / dpsi_max))).astype(np.int64)
        first = np.concatenate(([0], np.cumsum(m)[:-1])).astype(np.int64)
        self._psi0 = np.empty(L.size)
        n_kn = int(m.sum())
        self._kn_t = np.empty(n_kn)
        self._kn_x = np.empty(n_kn)
        self._kn_y = np.empty(n_kn)
        end = _centreline_nb(L, self._k0, self._k1, m, first, float(x0), float(y0), float(psi0),
                             _GL_X, _GL_W, self._psi0, self._kn_t, self._kn_x, self._kn_y)
        self._kn_seg = np.repeat(np.arange(L.size), m)
        self._kn_s = self._s0[self._kn_seg] + self._kn_t
        self.end_pose = (float(end[0]), float(end[1]), float(end[2]))

    def _set_inclination(self, inclination):
        if isinstance(inclination, (tuple, list)) and len(inclination) == 2:
            s_n = np.asarray(inclination[0], float)
            v_n = np.asarray(inclination[1], float)
            if s_n.ndim != 1 or s_n.shape != v_n.shape or s_n.size < 1:
                raise TrackError("table must be (s_nodes, values) of equal 1-D shape", "inclination")
            if not np.all(np.isfinite(s_n)) or np.any(np.diff(s_n) <= 0.0):
                raise TrackError("s_nodes must be finite and strictly increasing", "inclination")
        else:
            v = _fin("inclination", inclination)
            s_n, v_n = np.array([self.s_start]), np.array([v])
        if not np.all(np.isfinite(v_n)) or np.any(v_n < 0.0) or np.any(v_n > 0.1):
            raise TrackError("rail inclination tan δ must lie in [0, 0.1] (1:40 = 0.025)", "inclination")
        self._incl_s, self._incl_v = s_n, v_n

    # ---- queries --------------------------------------------------------------------------
    @property
    def length(self) -> float:
        """Total length [m]."""
        return self.s_end - self.s_start

    def _locate(self, s):
        s = np.asarray(s, dtype=float)
        if not np.all(np.isfinite(s)):
            raise TrackError("must be finite", "s")
        eps = 1e-9 * max(1.0, abs(self.s_end))
        if np.any(s < self.s_start - eps) or np.any(s > self.s_end + eps):
            raise TrackError(f"outside the track [{self.s_start:g}, {self.s_end:g}] m", "s")
        s = np.clip(s, self.s_start, self.s_end)
        i = np.clip(np.searchsorted(self._s0, s, side="right") - 1, 0, len(self._L) - 1)
        t = s - self._s0[i]
        return s, i, t

    def curvature(self, s):
        """Curvature κ(s) [1/m] (linear within each segment)."""
        _, i, t = self._locate(s)
        return self._k0[i] + (self._k1[i] - self._k0[i]) * t / self._L[i]

    def superelevation(self, s):
        """Superelevation u(s) [m] (> 0: right rail higher)."""
        _, i, t = self._locate(s)
        return self._u0[i] + (self._u1[i] - self._u0[i]) * t / self._L[i]

    def at(self, s) -> TrackState:
        """All track quantities at ``s`` [m] (scalar or array); raises TrackError outside the track."""
        s_arr, i, t = self._locate(s)
        L = self._L[i]
        kappa = self._k0[i] + (self._k1[i] - self._k0[i]) * t / L
        u = self._u0[i] + (self._u1[i] - self._u0[i]) * t / L
        twist = (self._u1[i] - self._u0[i]) / L
        heading = self._heading_local(i, t)
        j = np.clip(np.searchsorted(self._kn_s, s_arr, side="right") - 1, 0, len(self._kn_s) - 1)
        seg_j = self._kn_seg[j]
        # a query exactly at a segment start may land on the previous segment's last knot
        j = np.where(seg_j > i, j - 1, j)
        j = np.where(seg_j < i, np.searchsorted(self._kn_s, self._s0[i], side="left"), j)
        dx, dy = self._integrate(i, self._kn_t[j], t)
        x = self._kn_x[j] + dx
        y = self._kn_y[j] + dy
        incl = np.interp(s_arr, self._incl_s, self._incl_v)
        gauge = self.nominal_gauge + self.gauge_widening_coeff * np.abs(kappa)
        cant = np.arcsin(u / self.cant_base)
        vals = dict(s=s_arr, curvature=kappa, superelevation=u, cant_angle=cant, gauge=gauge,
                    inclination=incl, heading=heading, x=x, y=y, twist=twist)
        if np.ndim(s_arr) == 0:
            vals = {k: float(v) for k, v in vals.items()}
        return TrackState(**vals)

    def twist_over_base(self, s, base: float):
        """Mean twist over a base ``(u(s + b/2) − u(s − b/2)) / b`` [m/m] (e.g. b = 2a+ = 1.8 m)."""
        b = self._pos("base", base)
        s = np.asarray(s, float)
        return (self.superelevation(s + 0.5 * b) - self.superelevation(s - 0.5 * b)) / b

    def sample(self, ds: float = 0.5) -> dict[str, np.ndarray]:
        """Uniform table of :meth:`at` fields (plus segment ends) for numba interpolation."""
        ds = self._pos("ds", ds)
        n = max(2, int(math.ceil(self.length / ds)) + 1)
        st = self.at(np.linspace(self.s_start, self.s_end, n))
        return {k: np.asarray(getattr(st, k)) for k in TrackState.__dataclass_fields__}
