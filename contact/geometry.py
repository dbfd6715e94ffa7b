"""Rigid wheelset–track contact geometry: contact points, rolling radii, contact angles, curvatures.

Track cross-section frame (docs/architecture.md): lateral ``Y`` positive to the left in the running
direction, ``Z`` up, origin on the track centre line in the top-of-rail plane. A wheelset with
lateral displacement ``y`` (of its centre) and roll ``phi`` (positive lifts the left wheel) carries
two wheel profiles whose rolling-circle points sit at ``Y = ±(flange_back/2 + 70 mm)``. Each rail
head is placed as in EN 13848-1 / CONTACT: its highest point in the plane ``Z = 0`` and its gauge
face, 14 mm below that plane, at ``Y = ±gauge/2``.

The contact search is robust, not a local Newton: for every sampled wheel point (0.05 mm apart by
default) the vertical distance to the rail below is evaluated, and every local minimum within
``gap_tolerance`` (0.1 mm) of the smallest one is a contact point — tread and flange root or flange
when both are that close (multi-point contact). Roll is solved by a bracketing root search so that
both wheels touch (rigid contact), unless given. The kernels are compiled with numba.

Wheel/side indices: 0 = left, 1 = right. Per wheel up to ``MAX_CONTACTS`` = 3 points, ordered from
the field side towards the flange (slot 0 is the tread-most point).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from numba import njit

from railwear.contact.errors import ContactError
from railwear.contact.profiles import MM, RailProfile, WheelProfile

MAX_CONTACTS = 3
LEFT, RIGHT = 0, 1
NOMINAL_GAUGE = 1.435          #: m, measured 14 mm below the top of rail [EN 13848-1]
GAUGE_HEIGHT = 0.014           #: m below the top of rail at which the gauge is measured
FLANGE_BACK_SPACING = 1.360    #: m, back-to-back distance of the flanges [paper Table 2]
NOMINAL_RADIUS = 0.460         #: m, nominal rolling radius (920 mm wheels) [paper Table 2]
DATUM_FROM_FLANGE_BACK = 0.070 #: m, rolling-circle point from the flange back [EN 13715]


def gauge_widening(radius) -> np.ndarray:
    """Curve gauge widening of paper Eq. (1) [m]: ``ΔS_w = (100 m / R)·0.02 m`` (0 on straight track).

    ``radius`` [m], sign ignored; ``inf`` or 0 mean straight track.
    """
    r = np.abs(np.asarray(radius, dtype=float))
    with np.errstate(divide="ignore"):
        w = np.where((r > 0) & np.isfinite(r), 0.02 * 100.0 / np.where(r > 0, r, 1.0), 0.0)
    return w


# ----------------------------------------------------------------------------------------------
# compiled kernels
# ----------------------------------------------------------------------------------------------
class WheelOnRail(NamedTuple):
    """One side for the compiled search: the wheel's points in the wheelset frame (lateral ``yw``,
    vertical ``zw`` [m]) and the rail head heights ``rail_z`` [m] on a uniform grid from
    ``rail_y0`` at spacing ``rail_h`` [m] (track frame)."""
    yw: np.ndarray
    zw: np.ndarray
    rail_z: np.ndarray
    rail_y0: float
    rail_h: float


class SearchOptions(NamedTuple):
    """Wheel sampling step ``h_s`` [m], gap tolerance [m], prominence fade [m], largest roll [rad]."""
    h_s: float
    gap_tol: float
    prominence: float
    phi_max: float


class SweepOut(NamedTuple):
    """Results of :func:`_contact_sweep` per lateral displacement k (filled in place): roll [rad],
    height z [m], number of points per side, and per side and point the fractional wheel-sample
    index, gap [m], track lateral position Y [m] and prominence [m]."""
    roll: np.ndarray
    z: np.ndarray
    n: np.ndarray
    idx: np.ndarray
    gap: np.ndarray
    Y: np.ndarray
    prom: np.ndarray


@njit(cache=True)
def _min_gap(w, y_ws, z_ws, c, s):
    """Smallest vertical wheel–rail distance over the wheel points and its index (-1: none)."""
    yw, zw, rail_z, rail_y0, rail_h = w
    best = np.inf
    ibest = -1
    nr = rail_z.size
    for i in range(yw.size):
        Y = y_ws + yw[i] * c - zw[i] * s
        u = (Y - rail_y0) / rail_h
        k = int(math.floor(u))
        if k < 0 or k >= nr - 1:
            continue
        t = u - k
        d = z_ws + yw[i] * s + zw[i] * c - (rail_z[k] * (1.0 - t) + rail_z[k + 1] * t)
        if d < best:
            best = d
            ibest = i
    return best, ibest


@njit(cache=True)
def _gaps(w, y_ws, z_ws, c, s, out_d, out_Y):
    """Vertical distance of every wheel point to the rail (``out_d``, inf off the rail) and its
    track lateral position (``out_Y``) [m]."""
    yw, zw, rail_z, rail_y0, rail_h = w
    nr = rail_z.size
    for i in range(yw.size):
        Y = y_ws + yw[i] * c - zw[i] * s
        out_Y[i] = Y
        u = (Y - rail_y0) / rail_h
        k = int(math.floor(u))
        if k < 0 or k >= nr - 1:
            out_d[i] = np.inf
            continue
        t = u - k
        out_d[i] = z_ws + yw[i] * s + zw[i] * c - (rail_z[k] * (1.0 - t) + rail_z[k + 1] * t)


@njit(cache=True)
def _roll_residual(phi, left, right, y_ws):
    c = math.cos(phi)
    s = math.sin(phi)
    mL, iL = _min_gap(left, y_ws, 0.0, c, s)
    mR, iR = _min_gap(right, y_ws, 0.0, c, s)
    return mL - mR, mL, iL, iR


@njit(cache=True)
def _solve_roll(left, right, y_ws, phi_max):
    """Roll angle [rad] that lets both wheels touch: min gap left = min gap right (Illinois)."""
    a = -phi_max
    b = phi_max
    fa, _, iLa, iRa = _roll_residual(a, left, right, y_ws)
    fb, _, iLb, iRb = _roll_residual(b, left, right, y_ws)
    if iLa < 0 or iRa < 0 or iLb < 0 or iRb < 0 or fa * fb > 0.0:
        return np.nan
    side = 0
    for _ in range(200):
        c = (a * fb - b * fa) / (fb - fa) if fb != fa else 0.5 * (a + b)
        if not (min(a, b) < c < max(a, b)):
            c = 0.5 * (a + b)
        fc, _, _, _ = _roll_residual(c, left, right, y_ws)
        if fc == 0.0 or abs(b - a) < 1e-13:
            return c
        if fc * fb < 0.0:
            a, fa = b, fb
            b, fb = c, fc
            side = 0
        else:
            b, fb = c, fc
            if side == 1:
                fa *= 0.5
            side = 1
        if abs(b - a) < 1e-13:
            break
    return b


@njit(cache=True)
def _find_contacts(d, h_s, gap_tol, prominence, max_contacts, out_idx, out_gap, out_prom):
    """Local minima of the gap ``d`` (uniform wheel sampling ``h_s``) that are contact points.

    Writes fractional sample indices (parabolic refinement), gaps and prominences (height of the
    lowest ridge to another contact point above this one's gap; 1 m when alone), ordered by
    index (ascending wheel y, i.e. flange first); returns the count.
    """
    n = d.size
    dmin = np.inf
    for i in range(n):
        if d[i] < dmin:
            dmin = d[i]
    if not np.isfinite(dmin):
        return 0
    # candidates: local minima within the gap tolerance
    cand = np.empty(n, dtype=np.int64)
    nc = 0
    for i in range(n):
        if d[i] - dmin > gap_tol or not np.isfinite(d[i]):
            continue
        left_ok = i == 0 or d[i] <= d[i - 1]
        right_ok = i == n - 1 or d[i] < d[i + 1]
        if left_ok and right_ok:
            cand[nc] = i
            nc += 1
    # sort candidates by gap (selection sort; few candidates)
    order = cand[:nc].copy()
    for a in range(nc):
        m = a
        for b in range(a + 1, nc):
            if d[order[b]] < d[order[m]]:
                m = b
        order[a], order[m] = order[m], order[a]
    kept = np.empty(max_contacts, dtype=np.int64)
    nk = 0
    for a in range(nc):
        i = order[a]
        distinct = True
        for q in range(nk):
            j = kept[q]
            lo, hi = (i, j) if i < j else (j, i)
            ridge = -np.inf
            for k in range(lo, hi + 1):
                if d[k] > ridge:
                    ridge = d[k]
            if ridge < d[i] + prominence:
                distinct = False
                break
        if distinct:
            kept[nk] = i
            nk += 1
            if nk == max_contacts:
                break
    # order by position and refine
    for a in range(nk):
        for b in range(a + 1, nk):
            if kept[b] < kept[a]:
                kept[a], kept[b] = kept[b], kept[a]
    for q in range(nk):
        i = kept[q]
        prom = 1.0
        for r in range(nk):
            if r == q:
                continue
            j = kept[r]
            lo, hi = (i, j) if i < j else (j, i)
            ridge = -np.inf
            for k in range(lo, hi + 1):
                if d[k] > ridge:
                    ridge = d[k]
            prom = min(prom, ridge - d[i])
        out_prom[q] = prom
        off = 0.0
        dc = d[i]
        if 0 < i < n - 1 and np.isfinite(d[i - 1]) and np.isfinite(d[i + 1]):
            den = d[i - 1] - 2.0 * d[i] + d[i + 1]
            if den > 0.0:
                off = 0.5 * (d[i - 1] - d[i + 1]) / den
                off = min(0.5, max(-0.5, off))
                dc = d[i] - 0.25 * (d[i - 1] - d[i + 1]) * off
        out_idx[q] = i + off
        out_gap[q] = dc
    return nk


@njit(cache=True)
def _contact_sweep(y_values, roll_given, left, right, opts, out):
    """Contact search for many lateral displacements ``y_values`` [m] (roll given, or solved
    where NaN): ``left``/``right`` :class:`WheelOnRail`, ``opts`` :class:`SearchOptions`, the
    results into ``out`` (:class:`SweepOut`), in place."""
    h_s, gap_tol, prominence, phi_max = opts
    out_roll, out_z, out_n, out_idx, out_gap, out_Y, out_prom = out
    nL = left.yw.size
    nR = right.yw.size
    dL = np.empty(nL)
    YL = np.empty(nL)
    dR = np.empty(nR)
    YR = np.empty(nR)
    idx = np.empty(MAX_CONTACTS)
    gap = np.empty(MAX_CONTACTS)
    prom = np.empty(MAX_CONTACTS)
    for k in range(y_values.size):
        y_ws = y_values[k]
        phi = roll_given[k]
        if np.isnan(phi):
            phi = _solve_roll(left, right, y_ws, phi_max)
        out_roll[k] = phi
        if np.isnan(phi):
            out_n[k, 0] = 0
            out_n[k, 1] = 0
            out_z[k] = np.nan
            continue
        c = math.cos(phi)
        s = math.sin(phi)
        mL, iL = _min_gap(left, y_ws, 0.0, c, s)
        mR, iR = _min_gap(right, y_ws, 0.0, c, s)
        z_ws = -min(mL, mR)
        out_z[k] = z_ws
        for side in range(2):
            if side == 0:
                _gaps(left, y_ws, z_ws, c, s, dL, YL)
                n = _find_contacts(dL, h_s, gap_tol, prominence, MAX_CONTACTS, idx, gap, prom)
                Yarr = YL
            else:
                _gaps(right, y_ws, z_ws, c, s, dR, YR)
                n = _find_contacts(dR, h_s, gap_tol, prominence, MAX_CONTACTS, idx, gap, prom)
                Yarr = YR
            out_n[k, side] = n
            for q in range(n):
                out_idx[k, side, q] = idx[q]
                out_gap[k, side, q] = gap[q]
                out_prom[k, side, q] = prom[q]
                i0 = int(math.floor(idx[q]))
                t = idx[q] - i0
                i1 = min(i0 + 1, Yarr.size - 1)
                out_Y[k, side, q] = Yarr[i0] * (1.0 - t) + Yarr[i1] * t


# ----------------------------------------------------------------------------------------------
# set-up and results
# ----------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class ContactPoint:
    """One rigid contact point of a wheel (SI units)."""

    wheel_y: float            #: m, lateral position on the wheel profile (field side +)
    rail_y: float             #: m, lateral position on the rail profile (field side +)
    track_y: float            #: m, lateral position in the track frame (left +)
    rolling_radius: float     #: m, r0 + dr(wheel_y)
    contact_angle: float      #: rad, tangent-plane angle in the wheelset frame, atan(-dr'), + on tread/flange
    contact_angle_track: float  #: rad, the same in the track frame (left wheel: δ + φ, right: δ − φ)
    wheel_curvature: float    #: 1/m, lateral curvature of the wheel surface, convex towards the rail +
    rail_curvature: float     #: 1/m, lateral curvature of the rail head, convex +
    curvature_A: float        #: 1/m, relative curvature in rolling direction ½(cos δ / r)
    curvature_B: float        #: 1/m, relative curvature laterally ½(κ_wheel + κ_rail)
    gap: float                #: m, vertical gap (0 for the touching point, ≤ gap_tolerance else)
    x_shift: float            #: m, longitudinal contact-point lead from yaw, r·tan(δ_track)·tan(ψ)·side (left side +1)


@dataclass(frozen=True)
class ContactState:
    """Contact geometry of the wheelset at one lateral displacement."""

    y: float                  #: m, lateral displacement of the wheelset centre (left +)
    yaw: float                #: rad
    roll: float               #: rad (positive lifts the left wheel)
    z: float                  #: m, height of the wheelset centre above the top-of-rail plane
    contacts: tuple           #: (left points, right points), each a tuple of ContactPoint

    @property
    def rolling_radius_difference(self) -> float:
        """Δr = r_left − r_right of the touching (smallest-gap) points [m]."""
        return _primary(self.contacts[LEFT]).rolling_radius - _primary(self.contacts[RIGHT]).rolling_radius


def _primary(points):
    if not points:
        raise ContactError("no contact point on one wheel")
    return min(points, key=lambda p: p.gap)


class WheelsetTrack:
    """A wheelset with two wheel profiles on a track with two rail profiles.

    Parameters (SI): ``gauge`` [m] (nominal 1.435, plus :func:`gauge_widening` of ``curve_radius``
    if given), ``flange_back`` spacing [m] (1.360), ``nominal_radius`` r0 [m] (0.46),
    ``wheel_spacing`` sampling of the wheel for the search [m] (0.05 mm), ``gap_tolerance`` [m] for
    multi-point contact (0.1 mm). ``right_wheel``/``right_rail`` default to the left ones (profiles
    are stored field side +, so the same object serves both sides).
    """

    def __init__(self, wheel: WheelProfile, rail: RailProfile, *, right_wheel: WheelProfile | None = None,
                 right_rail: RailProfile | None = None, gauge: float = NOMINAL_GAUGE,
                 curve_radius: float | None = None, flange_back: float = FLANGE_BACK_SPACING,
                 nominal_radius: float = NOMINAL_RADIUS, gauge_height: float = GAUGE_HEIGHT,
                 wheel_spacing: float = 0.05 * MM, rail_spacing: float = 0.01 * MM,
                 gap_tolerance: float = 0.1 * MM, prominence: float = 1e-6, max_roll: float = 0.06):
        for name, val, lo, hi in [("gauge", gauge, 1.30, 1.60), ("flange_back", flange_back, 1.25, 1.45),
                                  ("nominal_radius", nominal_radius, 0.2, 0.7),
                                  ("gauge_height", gauge_height, 0.0, 0.03),
                                  ("wheel_spacing", wheel_spacing, 1e-6, 1e-3),
                                  ("rail_spacing", rail_spacing, 1e-7, 1e-3),
                                  ("gap_tolerance", gap_tolerance, 0.0, 5e-3)]:
            if not (isinstance(val, (int, float)) and math.isfinite(val) and lo <= val <= hi):
                raise ContactError(f"{name} = {val!r} is outside [{lo:g}, {hi:g}] m")
        self.wheels = (wheel, right_wheel or wheel)
        self.rails = (rail, right_rail or rail)
        for w in self.wheels:
            if not isinstance(w, WheelProfile):
                raise ContactError(f"wheel must be a WheelProfile, not {type(w).__name__}")
        for r in self.rails:
            if not isinstance(r, RailProfile):
                raise ContactError(f"rail must be a RailProfile, not {type(r).__name__}")
        self.gauge = float(gauge) + (float(gauge_widening(curve_radius)) if curve_radius else 0.0)
        self.flange_back = float(flange_back)
        self.r0 = float(nominal_radius)
        self.datum_offset = self.flange_back / 2 + DATUM_FROM_FLANGE_BACK
        self.gap_tolerance = float(gap_tolerance)
        self.prominence = float(prominence)
        self.max_roll = float(max_roll)
        self.h_s = float(wheel_spacing)
        # wheel samples in the wheelset frame
        self._wheel = []
        for side, w in enumerate(self.wheels):
            lo, hi = w.y_range
            n = int(math.floor((hi - lo) / self.h_s)) + 1
            s = lo + self.h_s * np.arange(n)
            dr = w.dr_at(s)
            sign = 1.0 if side == LEFT else -1.0
            yw = sign * (self.datum_offset + s)
            zw = -(self.r0 + dr)
            self._wheel.append((np.ascontiguousarray(yw), np.ascontiguousarray(zw), s))
        # rails on a uniform track-Y grid
        self._rail = []
        self.rail_offsets = []
        for side, r in enumerate(self.rails):
            lo, hi = r.y_range
            n = int(math.floor((hi - lo) / rail_spacing)) + 1
            yr = lo + rail_spacing * np.arange(n)
            zr = r.z_at(yr)
            zr = zr - zr.max()                       # highest point in the top-of-rail plane
            yg = _gauge_point(yr, zr, gauge_height, r.name)
            if side == LEFT:
                off = self.gauge / 2 - yg            # Y = off + y_r
                Y = off + yr
                zgrid = zr
            else:
                off = yg - self.gauge / 2            # Y = off - y_r
                Y = (off - yr)[::-1]
                zgrid = zr[::-1]
            self.rail_offsets.append(float(off))
            self._rail.append((np.ascontiguousarray(zgrid), float(Y[0]), float(rail_spacing)))

    # -- coordinate helpers -------------------------------------------------------------------
    def rail_local_y(self, side: int, track_y):
        off = self.rail_offsets[side]
        return (np.asarray(track_y) - off) if side == LEFT else (off - np.asarray(track_y))

    def rail_crown_track_y(self, side: int) -> float:
        """Track-frame Y [m] of the highest point of the placed rail."""
        zgrid, y0, h = self._rail[side]
        return y0 + h * int(np.argmax(zgrid))

    # -- search ---------------------------------------------------------------------------------
    def _kernel_args(self):
        """The two sides as the compiled search takes them: (left, right) :class:`WheelOnRail`."""
        (ywL, zwL, _), (ywR, zwR, _) = self._wheel
        (rzL, ry0L, rhL), (rzR, ry0R, rhR) = self._rail
        return (WheelOnRail(ywL, zwL, rzL, float(ry0L), float(rhL)),
                WheelOnRail(ywR, zwR, rzR, float(ry0R), float(rhR)))

    def sweep(self, y_values, roll=None):
        """Raw compiled sweep over lateral displacements ``y_values`` [m] (roll solved if None)."""
        y_values = np.ascontiguousarray(np.atleast_1d(np.asarray(y_values, dtype=float)))
        if not np.all(np.isfinite(y_values)):
            raise ContactError("lateral displacement y must be finite")
        n = y_values.size
        roll_arr = np.full(n, np.nan) if roll is None else np.broadcast_to(
            np.asarray(roll, dtype=float), (n,)).copy()
        out_roll = np.empty(n)
        out_z = np.empty(n)
        out_n = np.zeros((n, 2), dtype=np.int64)
        out_idx = np.full((n, 2, MAX_CONTACTS), np.nan)
        out_gap = np.full((n, 2, MAX_CONTACTS), np.nan)
        out_Y = np.full((n, 2, MAX_CONTACTS), np.nan)
        out_prom = np.full((n, 2, MAX_CONTACTS), np.nan)
        opts = SearchOptions(float(self.h_s), float(self.gap_tolerance), float(self.prominence),
                             float(self.max_roll))
        _contact_sweep(y_values, roll_arr, *self._kernel_args(), opts,
                       SweepOut(out_roll, out_z, out_n, out_idx, out_gap, out_Y, out_prom))
        self._last_prominence = out_prom
        return y_values, out_roll, out_z, out_n, out_idx, out_gap, out_Y

    def _point_properties(self, side, idx, Y, roll):
        """Vectorised contact properties from fractional wheel-sample indices (NaN where unused)."""
        s_grid = self._wheel[side][2]
        w = self.wheels[side]
        valid = np.isfinite(idx)
        i_safe = np.where(valid, idx, 0.0)
        s = s_grid[0] + self.h_s * i_safe
        dr = w.dr_at(s)
        slope = w.slope_at(s)
        delta = np.arctan(-slope)
        kw = -w.curvature_at(s)
        yr = self.rail_local_y(side, Y)
        yr_safe = np.where(valid, yr, 0.0)
        kr = self.rails[side].curvature_at(np.clip(yr_safe, *self.rails[side].y_range))
        r = self.r0 + dr
        sign = 1.0 if side == LEFT else -1.0
        props = dict(wheel_y=s, rail_y=yr, rolling_radius=r, contact_angle=delta,
                     contact_angle_track=delta + sign * roll, wheel_curvature=kw, rail_curvature=kr,
                     curvature_A=0.5 * np.cos(delta) / r, curvature_B=0.5 * (kw + kr))
        return {k: np.where(valid, v, np.nan) for k, v in props.items()}

    def contact(self, y: float, yaw: float = 0.0, roll: float | None = None) -> ContactState:
        """Contact points of both wheels for lateral displacement ``y`` [m], ``yaw`` [rad] and
        ``roll`` [rad] (solved for rigid two-wheel contact when None)."""
        for name, v in (("y", y), ("yaw", yaw)):
            if not (isinstance(v, (int, float, np.floating)) and math.isfinite(v)):
                raise ContactError(f"{name} = {v!r} must be a finite number")
        if abs(yaw) > 0.1:
            raise ContactError(f"yaw = {yaw!r} rad is outside ±0.1 rad")
        yv, rolls, zs, ns, idx, gaps, Ys = self.sweep([y], None if roll is None else [roll])
        if not np.isfinite(rolls[0]) or ns[0, 0] == 0 or ns[0, 1] == 0:
            raise ContactError(f"no rigid contact found at y = {y / MM:.3f} mm "
                               "(wheelset beyond the rail heads or roll out of range)")
        wheels = []
        for side in (LEFT, RIGHT):
            p = self._point_properties(side, idx[0, side], Ys[0, side], rolls[0])
            sign = 1.0 if side == LEFT else -1.0
            pts = []
            for q in range(int(ns[0, side]) - 1, -1, -1):   # field side first
                x_shift = sign * p["rolling_radius"][q] * math.tan(p["contact_angle_track"][q]) * math.tan(yaw)
                pts.append(ContactPoint(float(p["wheel_y"][q]), float(p["rail_y"][q]), float(Ys[0, side, q]),
                                        float(p["rolling_radius"][q]), float(p["contact_angle"][q]),
                                        float(p["contact_angle_track"][q]), float(p["wheel_curvature"][q]),
                                        float(p["rail_curvature"][q]), float(p["curvature_A"][q]),
                                        float(p["curvature_B"][q]), float(gaps[0, side, q]), x_shift))
            wheels.append(tuple(pts))
        return ContactState(float(y), float(yaw), float(rolls[0]), float(zs[0]), tuple(wheels))

    def table(self, y_min: float = -15 * MM, y_max: float = 15 * MM, step: float = 0.05 * MM,
              roll: float | None = None) -> "ContactTable":
        """Precompute the contact geometry over [y_min, y_max] at ``step`` [m]: rigid, with the
        roll solved so that both wheels touch, or at the given ``roll`` [rad] for every y (then
        only the lower wheel touches; the other's gaps are its clearance)."""
        if not (step > 0 and y_max > y_min):
            raise ContactError(f"table range [{y_min}, {y_max}] / step {step} is invalid")
        if roll is not None and not (isinstance(roll, (int, float)) and math.isfinite(roll)):
            raise ContactError(f"roll = {roll!r} must be a finite number [rad] or None")
        n = int(round((y_max - y_min) / step)) + 1
        y = y_min + step * np.arange(n)
        yv, rolls, zs, ns, idx, gaps, Ys = self.sweep(y, roll)
        if np.any(~np.isfinite(rolls)) or np.any(ns == 0):
            bad = y[np.argmax(~np.isfinite(rolls) | np.any(ns == 0, axis=1))]
            raise ContactError(f"no rigid contact at y = {bad / MM:.2f} mm: the table range exceeds "
                               "what the wheel and rail profiles cover")
        fields = {}
        for side in (LEFT, RIGHT):
            # reorder slots field side first (descending wheel index)
            order = np.argsort(-np.where(np.isfinite(idx[:, side]), idx[:, side], -np.inf), axis=1)
            idx_s = np.take_along_axis(idx[:, side], order, 1)
            Y_s = np.take_along_axis(Ys[:, side], order, 1)
            gap_s = np.take_along_axis(gaps[:, side], order, 1)
            prom_s = np.take_along_axis(self._last_prominence[:, side], order, 1)
            props = self._point_properties(side, idx_s, Y_s, rolls[:, None])
            props["track_y"] = Y_s
            props["gap"] = gap_s
            props["prominence"] = np.where(np.isfinite(idx_s), prom_s, np.nan)
            for k, v in props.items():
                fields.setdefault(k, np.full((n, 2, MAX_CONTACTS), np.nan))[:, side] = v
        return ContactTable(y=y, roll=rolls, z=zs, n_contacts=ns, **fields,
                            wheel_names=tuple(w.name for w in self.wheels),
                            rail_names=tuple(r.name for r in self.rails), gauge=self.gauge,
                            flange_back=self.flange_back, nominal_radius=self.r0, wheels=tuple(self.wheels))


def _gauge_point(yr: np.ndarray, zr: np.ndarray, depth: float, name: str) -> float:
    """Rail-local y of the gauge face ``depth`` below the top (first crossing from the gauge side)."""
    target = -depth
    above = np.nonzero(zr >= target)[0]
    if above.size == 0 or above[0] == 0:
        raise ContactError(f"rail '{name}' does not reach {depth / MM:.1f} mm below its top on the "
                           "gauge side: the profile is too short to place the gauge")
    k = above[0]
    t = (target - zr[k - 1]) / (zr[k] - zr[k - 1])
    return float(yr[k - 1] + t * (yr[k] - yr[k - 1]))


@dataclass(frozen=True, eq=False)
class ContactTable:
    """Contact geometry precomputed over lateral displacement (rigid contact; roll solved, or
    fixed: :meth:`WheelsetTrack.table`).

    Arrays are shaped ``(n_y,)`` or ``(n_y, 2, MAX_CONTACTS)`` (side 0 = left, 1 = right; slot 0
    the field-side-most point, NaN where a slot is unused); SI units as in :class:`ContactPoint`.
    """

    y: np.ndarray
    roll: np.ndarray
    z: np.ndarray
    n_contacts: np.ndarray
    wheel_y: np.ndarray
    rail_y: np.ndarray
    track_y: np.ndarray
    rolling_radius: np.ndarray
    contact_angle: np.ndarray
    contact_angle_track: np.ndarray
    wheel_curvature: np.ndarray
    rail_curvature: np.ndarray
    curvature_A: np.ndarray
    curvature_B: np.ndarray
    gap: np.ndarray
    prominence: np.ndarray    #: m, ridge height to the neighbouring contact point above this gap (1 m: alone)
    wheel_names: tuple = ()
    rail_names: tuple = ()
    gauge: float = NOMINAL_GAUGE
    flange_back: float = FLANGE_BACK_SPACING
    nominal_radius: float = NOMINAL_RADIUS
    #: the (left, right) :class:`WheelProfile` the table was built from (empty if not known): lets
    #: a consumer check that a point interpolated between two nodes lies on the wheel
    wheels: tuple = ()

    @property
    def step(self) -> float:
        return float(self.y[1] - self.y[0])

    def primary_slot(self) -> np.ndarray:
        """Per y and side, the slot of the touching (smallest-gap) point, shape (n_y, 2)."""
        g = np.where(np.isfinite(self.gap), self.gap, np.inf)
        return np.argmin(g, axis=2)

    def primary(self, name: str) -> np.ndarray:
        """Quantity ``name`` at the touching point of each wheel, shape (n_y, 2)."""
        arr = getattr(self, name)
        return np.take_along_axis(arr, self.primary_slot()[:, :, None], 2)[:, :, 0]

    def rolling_radius_difference(self) -> np.ndarray:
        """Δr(y) = r_left − r_right of the touching points [m] (positive for y > 0 when stable)."""
        r = self.primary("rolling_radius")
        return r[:, LEFT] - r[:, RIGHT]

    def contact_angle_difference(self) -> np.ndarray:
        """tan δ_left − tan δ_right of the touching points (wheelset frame) [-]."""
        d = self.primary("contact_angle")
        return np.tan(d[:, LEFT]) - np.tan(d[:, RIGHT])

    def roll_coefficient(self) -> np.ndarray:
        """dφ/dy [rad/m] by central differences (the roll-angle coefficient of the wheelset)."""
        return np.gradient(self.roll, self.y)

    def contact_angle_parameter(self) -> np.ndarray:
        """ε(y) = e/2·(tan δ_L − tan δ_R)/Δr with e = 2·(flange_back/2 + 70 mm) (Wickens) [-]."""
        dr = self.rolling_radius_difference()
        b0 = self.flange_back / 2 + DATUM_FROM_FLANGE_BACK
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.where(np.abs(dr) > 1e-9, b0 * self.contact_angle_difference() / dr, np.nan)

    def interpolate(self, name: str, y) -> np.ndarray:
        """Linear interpolation of ``name`` at ``y`` [m], slot by slot; where a slot's validity
        differs between the two neighbouring nodes the nearer node is used (contact jumps)."""
        arr = getattr(self, name)
        y = np.asarray(y, dtype=float)
        if np.any((y < self.y[0]) | (y > self.y[-1])):
            raise ContactError(f"y outside the table range [{self.y[0] / MM:.2f}, {self.y[-1] / MM:.2f}] mm")
        u = (y - self.y[0]) / self.step
        k = np.clip(np.floor(u).astype(int), 0, self.y.size - 2)
        t = (u - k)
        if arr.ndim == 1:
            return arr[k] * (1 - t) + arr[k + 1] * t
        t = t.reshape(t.shape + (1,) * (arr.ndim - 1))
        a0, a1 = arr[k], arr[k + 1]
        lin = a0 * (1 - t) + a1 * t
        near = np.where(t < 0.5, a0, a1)
        return np.where(np.isfinite(a0) & np.isfinite(a1), lin, near)
