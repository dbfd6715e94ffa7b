"""The wheel–rail force element: all wheels of all wheelsets in one compiled call.

For every wheelset the kernel (numba) does, per right-hand-side evaluation:

1. projects the wheelset centre onto the track centre line (Newton on the arc length ``s``) and
   builds the track frame ``(t, n', u')`` there: tangent, lateral (left) and up, rotated by the
   track cant angle (superelevation, right rail higher for ``cant > 0``);
2. expresses the wheelset pose in that frame: lateral ``y``, height ``z``, roll (about ``t``) and
   yaw;
3. per wheel looks up the rigid contact table (:class:`contact.geometry.ContactTable`) at the
   wheel's own lateral position relative to its rail (lateral rail irregularity subtracted), and for
   every tabulated contact point (tread, flange root, flange) computes the elastic normal
   penetration from the wheelset's vertical/roll deviation from the rigid configuration, the
   tabulated gap and the vertical rail irregularity;
4. normal force: Hertz ``N = (δ/δ₁)^{3/2}`` with the table's curvatures (δ₁ = approach at 1 N,
   semi-axes ``a = a₁N^{1/3}``, ``b = b₁N^{1/3}``) plus the contact damping ``c_n·δ̇`` (paper
   Table 2: 10 kNs/m), never negative;
5. creepages from the rigid-body velocity of the wheel material point at the contact
   (ξ, η along the rolling and lateral contact-plane directions, spin ω·n, all divided by the
   forward speed), and the creep forces of :func:`contact.creep_law.creep_forces_nb` (a FaStrip
   table);
6. sums forces and moments per wheelset: global force and body-local torque, the generalized
   forces of an Exudyn ``NodeRigidBodyRotVecLG`` node (``exudyn-notes.md``).

The per-wheel results of the last call (normal force, creepages, semi-axes, contact positions,
contact angle, forces) are written to a record buffer for the wear model's contact samples.

Track arrays (uniform in ``s``): centre line x, y, heading, cant angle, curvature, and the rail
irregularities z_L, z_R, y_L, y_R (ERRI B176), see :func:`pack_track`.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from railwear.contact._kernel import kernel
from railwear.contact.creep_law import creep_forces_nb, creep_table
from railwear.contact.errors import ContactError
from railwear.contact.geometry import MAX_CONTACTS, ContactTable
from railwear.contact.hertz import hertz_patch_array
from railwear.wagon_model.vec3 import cross, dot, mtv, mv

# -- packed contact-table fields -----------------------------------------------------------------
F_VALID, F_GAP, F_LEVER, F_WHEEL_Y, F_RADIUS, F_DELTA, F_D1, F_A1, F_B1, F_RAIL_Y, F_WEIGHT, F_ID = range(12)
N_TAB_FIELDS = 12
#: ``F_ID`` numbers the physical contact points of a wheel along y (:func:`_track_slots`): a slot
#: whose id differs between two neighbouring nodes holds two different points there and must not
#: be interpolated between them (:func:`_table_lookup`)
# -- packed track fields ----------------------------------------------------------------------
T_X, T_Y, T_HEAD, T_CANT, T_KAPPA, T_ZL, T_ZR, T_YL, T_YR, T_INCL = range(10)
N_TRACK_FIELDS = 10
#: ``T_INCL`` is the position of the local rail inclination in the element's list of table
#: inclinations (0 … K−1, fractional on a ramp between two of them)
# -- parameter vector ----------------------------------------------------------------------------
P_MU, P_G, P_NU, P_DAMP, P_R0, P_B0, P_VMIN = range(7)
N_PAR = 7
# -- record per wheel and contact slot ------------------------------------------------------------
(R_VALID, R_N, R_XI, R_ETA, R_SPIN, R_A, R_B, R_WHEEL_Y, R_RAIL_Y, R_DELTA, R_FX, R_FY, R_SPEED,
 R_PEN, R_S, R_YREL, R_YAW, R_FLAT, R_FVERT, R_CLEAR) = range(20)
N_REC = 20
REC_NAMES = ("valid", "normal_force", "creepage_x", "creepage_y", "spin", "semi_axis_a",
             "semi_axis_b", "wheel_y", "rail_y", "contact_angle", "fx", "fy", "speed",
             "penetration", "s", "y_rel", "yaw_rel", "force_lateral_track", "force_vertical_track",
             "wheel_clearance")
#: ``wheel_clearance`` is per wheel (the same in its three slots): the smallest vertical clearance
#: [m] between the wheel and its rail over the tabulated contact points, negative while loaded (the
#: Hertz approach); max(0, clearance) is the wheel lift ΔZ of EN 14363

#: a loaded contact point this far towards the flange tip [m] (S1002 tip at -55 mm) means the wheel
#: is climbing the rail: the run stops with a DerailmentError [A]
FLANGE_CLIMB_Y = -50e-3

#: smallest lateral relative curvature used for Hertz [1/m]: conformal points (B ≤ 0, a worn
#: wheel hollow matching the rail) are clamped to an ellipse with R_lat ≤ 1 m [A]
B_MIN = 0.5


@dataclass(frozen=True)
class PackedTable:
    """A contact table as contiguous arrays for the kernel (SI)."""

    fields: np.ndarray   #: (n_y, 2, MAX_CONTACTS, N_TAB_FIELDS)
    rigid: np.ndarray    #: (n_y, 2): z0, roll0 of the rigid two-wheel contact
    y0: float
    dy: float


#: gap tolerance of contact tables for the dynamics [m]: well above the largest Hertz approach
#: (≈ 0.15 mm at 100 kN) so that a contact point enters or leaves the table only where it cannot
#: carry load, and the normal force stays continuous in y
DYNAMICS_GAP_TOLERANCE = 0.5e-3
#: prominence over which a contact point's normal force fades in/out [m]. Where a local minimum of
#: the gap is born or annihilates with the ridge beside it (the S1002/60E1 two-point tread
#: contact near y = 0 does this within ±0.3 mm), a point-wise contact would switch its load
#: abruptly; fading it as its prominence (ridge height above its gap) goes to zero keeps the force
#: continuous in y. Small against the depth difference of the two minima there (≈ 10 µm) so
#: the deeper point keeps its full weight [A]
PROMINENCE_FADE = 5e-6


def dynamics_table(wheel_left, rail, *, wheel_right=None, gauge=1.435, flange_back=1.360,
                   nominal_radius=0.46, y_max=30e-3, step=0.05e-3) -> ContactTable:
    """The contact table the dynamics uses for one wheelset (rigid, solved roll, gap tolerance
    :data:`DYNAMICS_GAP_TOLERANCE`). Each wheel reads its own side of the table at its lateral
    position relative to its own rail, which in a curve with gauge widening (up to 20 mm, paper
    Eq. 1) differs from the wheelset's by half the widening: hence ±30 mm."""
    from railwear.contact.geometry import WheelsetTrack
    wt = WheelsetTrack(wheel_left, rail, right_wheel=wheel_right, gauge=gauge, flange_back=flange_back,
                       nominal_radius=nominal_radius, gap_tolerance=DYNAMICS_GAP_TOLERANCE)
    return wt.table(-y_max, y_max, step)


#: a point that moved further than ``SLOT_MATCH`` [m] on the wheel between two table nodes still
#: continues its slot if it moved less than ``SLOT_MATCH_FAR`` and the linear interpolation between
#: the two is a point of the wheel: the mean of the two contact angles within ``SLOT_ANGLE_TOL``
#: [rad] of the profile's slope angle atan(-dr') at the mean wheel y (a contact point running
#: fast across the flange-root hollow; a jump from the tread to the flange fails by ~30°)
SLOT_MATCH, SLOT_MATCH_FAR, SLOT_ANGLE_TOL = 2e-3, 5e-3, math.radians(3.0)


def _track_slots(wheel_y: np.ndarray, gap: np.ndarray | None = None, delta: np.ndarray | None = None,
                 wheel=None) -> tuple[np.ndarray, np.ndarray]:
    """Slot permutation per y node so that each slot follows one physical contact point.

    ``wheel_y`` (n_y, MAX_CONTACTS) [m] with NaN for unused slots. A point continues the slot
    whose previous position is nearest (greedy): within :data:`SLOT_MATCH`, or, given the contact
    angles ``delta`` [rad] (same shape) and the ``wheel`` profile, within :data:`SLOT_MATCH_FAR`
    if the interpolated point lies on the wheel (|½(δ₀+δ₁) − atan(−dr′(½(y₀+y₁)))| ≤
    :data:`SLOT_ANGLE_TOL`). A new point takes a slot that was empty at the previous node, and only
    when there is none (all slots were occupied and one of those points ended here) the slot of an
    ended point, the one with the largest gap [m] at the previous node (``gap``, same shape: the
    least loaded; new points are placed in increasing gap, so the least loaded new point shares
    that slot; slot order without ``gap``).
    Returns ``(perm, ident)``, both (n_y, MAX_CONTACTS): ``perm`` indices into the original slots
    (-1 = empty), ``ident`` the number of the physical point in each slot (-1 = empty); a slot
    keeps its ident exactly while it follows one point."""
    n, m = wheel_y.shape
    perm = -np.ones((n, m), dtype=int)
    ident = -np.ones((n, m), dtype=int)
    prev = np.full(m, np.nan)
    prev_delta = np.full(m, np.nan)
    prev_gap = np.zeros(m)
    prev_id = -np.ones(m, dtype=int)
    next_id = 0
    far = delta is not None and wheel is not None

    def continues(s, k, j):
        d = abs(wheel_y[k, j] - prev[s])
        if d < SLOT_MATCH:
            return True
        if not far or d >= SLOT_MATCH_FAR:
            return False
        y_mid = 0.5 * (wheel_y[k, j] + prev[s])
        on_wheel = math.atan(-float(wheel.slope_at(y_mid)))
        return abs(0.5 * (delta[k, j] + prev_delta[s]) - on_wheel) <= SLOT_ANGLE_TOL

    for k in range(n):
        pts = [j for j in range(m) if np.isfinite(wheel_y[k, j])]
        free = list(range(m))
        cur = np.full(m, np.nan)
        # greedy nearest matching
        pairs = sorted(((abs(wheel_y[k, j] - prev[s]), j, s) for j in pts for s in range(m)
                        if np.isfinite(prev[s]) and continues(s, k, j)))
        used_j = set()
        for _, j, s in pairs:
            if j in used_j or s not in free:
                continue
            perm[k, s] = j
            ident[k, s] = prev_id[s]
            cur[s] = wheel_y[k, j]
            used_j.add(j)
            free.remove(s)
        # new points: slots empty at the previous node first, then those of ended points by
        # decreasing gap (stable sort keeps the slot order among equals)
        free.sort(key=lambda s: (bool(np.isfinite(prev[s])), -prev_gap[s]))
        new = [j for j in pts if j not in used_j]
        if gap is not None:      # the most loaded (smallest gap) new points take the empty slots
            new.sort(key=lambda j: gap[k, j])
        for j in new:
            s = free.pop(0)
            perm[k, s] = j
            ident[k, s] = next_id
            next_id += 1
            cur[s] = wheel_y[k, j]
        prev = cur
        prev_id = ident[k].copy()
        prev_delta = np.array([delta[k, perm[k, s]] if (delta is not None and perm[k, s] >= 0) else np.nan
                               for s in range(m)])
        if gap is not None:
            prev_gap = np.array([gap[k, perm[k, s]] if perm[k, s] >= 0 else 0.0 for s in range(m)])
    return perm, ident


def pack_table(table: ContactTable, youngs_modulus: float = 210e9, poisson: float = 0.28) -> PackedTable:
    """Pack a :class:`ContactTable` with per-point Hertz constants (approach and semi-axes at 1 N).

    Slots are re-ordered so that each follows one physical contact point along y (tread, flange
    root, flange), which keeps the interpolation between table nodes meaningful; ``F_ID`` holds
    the point's number (:func:`_track_slots`)."""
    n = table.y.size
    f = np.zeros((n, 2, MAX_CONTACTS, N_TAB_FIELDS))
    valid = np.isfinite(table.wheel_y)
    A = np.where(valid, table.curvature_A, 1.0)
    B = np.where(valid, np.maximum(table.curvature_B, B_MIN), 1.0)
    a1, b1, _, d1 = hertz_patch_array(A, B, 1.0, youngs_modulus, poisson)
    f[..., F_VALID] = valid
    f[..., F_GAP] = np.where(valid, table.gap, 0.0)
    f[..., F_LEVER] = np.where(valid, table.track_y - table.y[:, None, None], 0.0)
    f[..., F_WHEEL_Y] = np.where(valid, table.wheel_y, 0.0)
    f[..., F_RADIUS] = np.where(valid, table.rolling_radius, 0.0)
    f[..., F_DELTA] = np.where(valid, table.contact_angle, 0.0)
    f[..., F_D1] = d1
    f[..., F_A1] = a1
    f[..., F_B1] = b1
    f[..., F_RAIL_Y] = np.where(valid, table.rail_y, 0.0)
    x = np.clip(np.where(valid, table.prominence, 0.0) / PROMINENCE_FADE, 0.0, 1.0)
    f[..., F_WEIGHT] = x * x * (3.0 - 2.0 * x)
    out = np.zeros_like(f)
    for side in range(2):
        wheel = table.wheels[side] if len(table.wheels) == 2 else None
        perm, ident = _track_slots(table.wheel_y[:, side, :], table.gap[:, side, :],
                                   table.contact_angle[:, side, :], wheel)
        for s in range(MAX_CONTACTS):
            j = perm[:, s]
            has = j >= 0
            out[has, side, s] = f[np.nonzero(has)[0], side, j[has]]
            out[has, side, s, F_ID] = ident[has, s]
    rigid = np.stack([table.z, table.roll], axis=1)
    return PackedTable(np.ascontiguousarray(out), np.ascontiguousarray(rigid), float(table.y[0]), float(table.step))


#: irregularities are faded in over this distance from the start of the track sample [m], so
#: that a run starts from the static equilibrium on the nominal track
IRREGULARITY_FADE_IN = 30.0


def pack_track(sample: dict, irregularities=None, table_gauge: float | None = None,
               fade_in: float = IRREGULARITY_FADE_IN, fade_start: float | None = None,
               inclinations=None) -> tuple[np.ndarray, float, float]:
    """Track arrays for the kernel from :meth:`wagon_model.track.Track.sample` (uniform s).

    The contact tables are built for one gauge (``table_gauge``); a wider gauge along the track
    (curve widening, paper Eq. 1) moves each rail outwards by half the difference, handled like
    a lateral rail irregularity of each wheel's own contact (an approximation for widening of a
    few mm).

    ``inclinations``: the increasing rail inclinations tan δ of the element's tables (K ≥ 2) when
    the inclination varies along the track; the track's ``inclination`` becomes the fractional
    table position ``T_INCL`` (it must lie within the tables' range, ±1e-6)."""
    s = np.asarray(sample["s"], dtype=float)
    if s.size < 2 or np.any(np.diff(s) <= 0):
        raise ContactError("track sample must have increasing s")
    ds = float(s[1] - s[0])
    if not np.allclose(np.diff(s), ds, rtol=1e-6, atol=1e-9):
        raise ContactError("track sample must be uniform in s")
    trk = np.zeros((s.size, N_TRACK_FIELDS))
    trk[:, T_X] = sample["x"]
    trk[:, T_Y] = sample["y"]
    trk[:, T_HEAD] = sample["heading"]
    trk[:, T_CANT] = sample["cant_angle"]
    trk[:, T_KAPPA] = sample["curvature"]
    if irregularities is not None:
        r = irregularities.rails(s)
        s_f = s[0] if fade_start is None else fade_start
        x = np.clip((s - s_f) / fade_in, 0.0, 1.0) if fade_in > 0 else np.ones_like(s)
        w = x * x * (3.0 - 2.0 * x)
        trk[:, T_ZL], trk[:, T_ZR] = w * r.z_left, w * r.z_right
        trk[:, T_YL], trk[:, T_YR] = w * r.y_left, w * r.y_right
    if inclinations is not None and len(inclinations) > 1:
        incl = np.asarray(inclinations, dtype=float)
        tan_d = np.asarray(sample["inclination"], dtype=float) * np.ones_like(s)
        if np.any(np.diff(incl) <= 0):
            raise ContactError("table inclinations must increase")
        if tan_d.min() < incl[0] - 1e-6 or tan_d.max() > incl[-1] + 1e-6:
            raise ContactError(f"rail inclination along the track (tan δ {tan_d.min():.4f} … {tan_d.max():.4f}) "
                               f"outside the contact tables' ({incl[0]:.4f} … {incl[-1]:.4f})")
        trk[:, T_INCL] = np.interp(tan_d, incl, np.arange(incl.size, dtype=float))
    if table_gauge is not None and "gauge" in sample:
        widening = np.asarray(sample["gauge"], dtype=float) - table_gauge
        trk[:, T_YL] += 0.5 * widening
        trk[:, T_YR] -= 0.5 * widening
    return np.ascontiguousarray(trk), float(s[0]), ds


def parameters(mu=0.35, shear_modulus=82e9, poisson=0.28, contact_damping=10e3, nominal_radius=0.46,
               datum_offset=0.75, v_min=0.5) -> np.ndarray:
    """Parameter vector of the kernel (SI): μ, G, ν, contact damping, r0, datum offset, v_min."""
    p = np.zeros(N_PAR)
    p[P_MU], p[P_G], p[P_NU], p[P_DAMP] = mu, shear_modulus, poisson, contact_damping
    p[P_R0], p[P_B0], p[P_VMIN] = nominal_radius, datum_offset, v_min
    return p


# ----------------------------------------------------------------------------------------------
@kernel
def rotation_into(R, v0, v1, v2):
    """Rotation matrix of the rotation vector (v0, v1, v2) (Rodrigues) into the (3, 3) array R."""
    th = math.sqrt(v0 * v0 + v1 * v1 + v2 * v2)
    if th < 1e-12:
        R[0, 0], R[0, 1], R[0, 2] = 1.0, -v2, v1
        R[1, 0], R[1, 1], R[1, 2] = v2, 1.0, -v0
        R[2, 0], R[2, 1], R[2, 2] = -v1, v0, 1.0
        return
    k0, k1, k2 = v0 / th, v1 / th, v2 / th
    c, s = math.cos(th), math.sin(th)
    C = 1.0 - c
    R[0, 0] = c + k0 * k0 * C
    R[0, 1] = k0 * k1 * C - k2 * s
    R[0, 2] = k0 * k2 * C + k1 * s
    R[1, 0] = k1 * k0 * C + k2 * s
    R[1, 1] = c + k1 * k1 * C
    R[1, 2] = k1 * k2 * C - k0 * s
    R[2, 0] = k2 * k0 * C - k1 * s
    R[2, 1] = k2 * k1 * C + k0 * s
    R[2, 2] = c + k2 * k2 * C


@njit(cache=True)
def rotation_matrix(v0, v1, v2):
    """Rotation matrix of the rotation vector (v0, v1, v2) (Rodrigues), a new (3, 3) array."""
    R = np.empty((3, 3))
    rotation_into(R, v0, v1, v2)
    return R


@kernel
def _track_at(trk, s0, ds, s, out):
    """Linear interpolation of the track fields at ``s`` into ``out`` (clamped at the ends)."""
    u = (s - s0) / ds
    n = trk.shape[0]
    k = int(math.floor(u))
    if k < 0:
        k, t = 0, 0.0
    elif k >= n - 1:
        k, t = n - 2, 1.0
    else:
        t = u - k
    for j in range(trk.shape[1]):
        out[j] = trk[k, j] * (1.0 - t) + trk[k + 1, j] * t


@kernel
def project_on_track(trk, s0, ds, px, py, s_guess, buf):
    """Arc length of the centre-line point nearest to (px, py) by Newton from ``s_guess``."""
    s = s_guess
    for _ in range(20):
        _track_at(trk, s0, ds, s, buf)
        ch, sh = math.cos(buf[T_HEAD]), math.sin(buf[T_HEAD])
        e = (px - buf[T_X]) * ch + (py - buf[T_Y]) * sh
        # d/ds of the tangential distance is 1 - κ·(lateral offset)
        lat = -(px - buf[T_X]) * sh + (py - buf[T_Y]) * ch
        den = 1.0 - buf[T_KAPPA] * lat
        step = e / den if den > 0.1 else e
        s += step
        if abs(step) < 1e-10:
            break
    _track_at(trk, s0, ds, s, buf)
    return s


@kernel
def _table_lookup(fields, rigid, y0, dy, side, y, vals, zr):
    """Interpolated slot values of one wheel at lateral ``y``: linear between the nodes where
    the slot holds the same point (same ``F_ID``) at both; where it exists at one node only, that
    node's geometry with the weight ramped linearly to zero across the interval; where it holds two
    different points, each with its own node's geometry, the ending one fading out over the first
    half of the interval in entry ``q``, the starting one in over the second half in entry
    ``q + n_slots`` (``vals`` has 2·n_slots rows; the second row is invalid unless so used).
    Returns False when ``y`` is outside the table."""
    n = fields.shape[0]
    u = (y - y0) / dy
    k = int(math.floor(u))
    inside = True
    if k < 0:
        k, t, inside = 0, 0.0, False
    elif k >= n - 1:
        k, t, inside = n - 2, 1.0, False
    else:
        t = u - k
    zr[0] = rigid[k, 0] * (1 - t) + rigid[k + 1, 0] * t
    zr[1] = rigid[k, 1] * (1 - t) + rigid[k + 1, 1] * t
    for q in range(fields.shape[2]):
        v0 = fields[k, side, q, F_VALID] > 0.5
        v1 = fields[k + 1, side, q, F_VALID] > 0.5
        m2 = fields.shape[2] + q          # the slot's second entry (used by a shared slot only)
        vals[m2, F_VALID] = 0.0
        if v0 and v1 and fields[k, side, q, F_ID] != fields[k + 1, side, q, F_ID]:
            # two different points share the slot (one ends at node k, the next starts at k+1,
            # no free slot): never blend their geometry (a fictitious point between, e.g., a
            # tread point at 6° and a flange point at 69°); each keeps its own node's geometry,
            # the first fades out over the first half of the interval (1 - 2t, entry q), the
            # second in over the second half (2t - 1, entry q + MAX_CONTACTS). Why halves: such
            # a slot is shared only at a tread-to-flange jump with more candidate points than
            # slots (S1002A094 / 60E1 1:20, y = 6.60 → 6.65 mm), where the new flange point's
            # true gap closes late in the interval (97 µm at 6.60, 33 µm at 6.625, 2 µm at
            # 6.6375 mm); full-interval ramps gave the flanging wheel Y/Q 0.79 in the R 185 m
            # curve against 0.50 of a 4× finer table, the halves 0.48
            for j in range(fields.shape[3]):
                vals[q, j] = fields[k, side, q, j]
                vals[m2, j] = fields[k + 1, side, q, j]
            vals[q, F_WEIGHT] *= max(0.0, 1.0 - 2.0 * t)
            vals[m2, F_WEIGHT] *= max(0.0, 2.0 * t - 1.0)
        elif v0 and v1:
            for j in range(fields.shape[3]):
                vals[q, j] = fields[k, side, q, j] * (1 - t) + fields[k + 1, side, q, j] * t
        elif v0 or v1:
            # the point exists at one node only: its geometry from that node, its weight ramped
            # to zero across the interval (it enters/leaves the table)
            kk = k if v0 else k + 1
            for j in range(fields.shape[3]):
                vals[q, j] = fields[kk, side, q, j]
            vals[q, F_WEIGHT] *= (1 - t) if v0 else t
        else:
            vals[q, F_VALID] = 0.0
    return inside


@kernel
def wheelset_forces(p, R, v, w_loc, s_guess, trk, s0, ds, fields, rigid, ty0, tdy, par, ct, f_out, rec,
                    buf, vals, zr, ts):
    """Contact forces of one wheelset (both wheels), see the module docstring.

    ``p`` (3,) position, ``R`` (3, 3) rotation matrix, ``v`` (3,) velocity, ``w_loc`` (3,) local
    angular velocity. Writes the global force (3,) and the body-local torque (3,) into
    ``f_out[0:6]`` and per wheel and slot the record ``rec[2, MAX_CONTACTS, N_REC]``. The table
    is the wheelset's own (its left and right wheel profiles may differ, e.g. worn). ``buf``,
    ``vals``, ``zr`` are scratch arrays (N_TRACK_FIELDS,), (2·MAX_CONTACTS, N_TAB_FIELDS), (2,).
    ``fields``/``rigid`` hold one table per rail inclination (K, …), chosen by ``T_INCL``.
    ``ts`` (6,): the state of the sleeper under the wheelset (discrete track: lateral and
    vertical displacement [m] and roll [rad] in the canted track frame, then their rates; zeros
    for a rigid track); the rails move with it, and the force and roll moment on it (the rails'
    reaction, about the track centre line at rail level) go to ``f_out[6:9]``.
    Returns the arc length ``s`` and a status (0 ok, 1 outside the table range).
    """
    s = project_on_track(trk, s0, ds, p[0], p[1], s_guess, buf)
    ch, sh = math.cos(buf[T_HEAD]), math.sin(buf[T_HEAD])
    # cant > 0: right rail higher, i.e. a right-handed roll of -cant about the tangent
    th = -buf[T_CANT]
    ct_, st_ = math.cos(th), math.sin(th)
    t0, t1, t2 = ch, sh, 0.0
    nl0, nl1, nl2 = -ct_ * sh, ct_ * ch, st_             # lateral (left), canted
    up0, up1, up2 = st_ * sh, -st_ * ch, ct_             # up, canted
    d0, d1, d2 = p[0] - buf[T_X], p[1] - buf[T_Y], p[2]
    # position relative to the rails, which move with the sleeper
    y_rel = dot(d0, d1, d2, nl0, nl1, nl2) - ts[0]
    z_rel = dot(d0, d1, d2, up0, up1, up2) - ts[1]
    ax0, ax1, ax2 = R[0, 1], R[1, 1], R[2, 1]           # axle direction (local y)
    a_t = dot(ax0, ax1, ax2, t0, t1, t2)
    a_n = dot(ax0, ax1, ax2, nl0, nl1, nl2)
    a_u = dot(ax0, ax1, ax2, up0, up1, up2)
    roll = math.asin(max(-1.0, min(1.0, a_u))) - ts[2]
    yaw = math.atan2(-a_t, a_n)
    tan_yaw = math.tan(yaw)
    # wheel "up" perpendicular to the axle (no spin)
    uw0, uw1, uw2 = up0 - a_u * ax0, up1 - a_u * ax1, up2 - a_u * ax2
    nrm = math.sqrt(uw0 * uw0 + uw1 * uw1 + uw2 * uw2)
    uw0, uw1, uw2 = uw0 / nrm, uw1 / nrm, uw2 / nrm
    w0, w1, w2 = mv(R, w_loc[0], w_loc[1], w_loc[2])
    V = dot(v[0], v[1], v[2], t0, t1, t2)
    Vn = max(abs(V), par[P_VMIN])
    mu, G, nu, cdamp, b0 = par[P_MU], par[P_G], par[P_NU], par[P_DAMP], par[P_B0]
    F0 = F1 = F2 = 0.0
    M0 = M1 = M2 = 0.0
    T0 = T1 = T2 = 0.0     # on the sleeper: lateral, vertical force, roll moment
    status = 0
    vt, zt = vals, zr            # the looked-up slot values
    # rail inclination: table k, or on a ramp between two inclinations the forces of tables k
    # and k+1 blended with weights 1 - w, w (the points of the nearer one are recorded)
    n_tab = fields.shape[0]
    u_incl = buf[T_INCL]
    k_tab = min(max(int(math.floor(u_incl)), 0), n_tab - 1)
    w_tab = u_incl - k_tab if k_tab + 1 < n_tab else 0.0
    n_blend = 2 if w_tab > 1e-12 else 1
    for side in range(2):
        sgn = 1.0 if side == 0 else -1.0
        y_irr = buf[T_YL] if side == 0 else buf[T_YR]
        z_irr = buf[T_ZL] if side == 0 else buf[T_ZR]
        yw = y_rel - y_irr
        clearance = np.inf
        for q in range(MAX_CONTACTS):
            for j in range(N_REC):
                rec[side, q, j] = 0.0
        for it in range(n_blend):
            kt = k_tab + it
            wt = 1.0 if n_blend == 1 else (1.0 - w_tab if it == 0 else w_tab)
            dominant = n_blend == 1 or (it == 0) == (w_tab < 0.5)     # its points are recorded
            if not _table_lookup(fields[kt], rigid[kt], ty0, tdy, side, yw, vt, zt):
                status = 1
            for e in range(vt.shape[0]):
                if vt[e, F_VALID] < 0.5 or vt[e, F_WEIGHT] <= 0.0:
                    continue
                # entry e belongs to slot q; of a slot shared by two points the heavier is recorded
                q = e % MAX_CONTACTS
                o = e + MAX_CONTACTS if e < MAX_CONTACTS else e - MAX_CONTACTS
                own = vt[o, F_VALID] < 0.5 or (vt[e, F_WEIGHT] > vt[o, F_WEIGHT] if e < MAX_CONTACTS
                                                else vt[e, F_WEIGHT] >= vt[o, F_WEIGHT])
                lever = vt[e, F_LEVER]
                delta_t = vt[e, F_DELTA] + sgn * zt[1]
                cd, sd = math.cos(delta_t), math.sin(delta_t)
                dz = (z_rel - zt[0]) + (roll - zt[1]) * lever
                if dominant:
                    clearance = min(clearance, dz + vt[e, F_GAP] - z_irr)
                pen = (-dz - vt[e, F_GAP] + z_irr) * cd
                if pen <= 0.0:
                    continue
                # contact frame: normal into the wheel, lateral in the contact plane
                nc0, nc1, nc2 = cd * up0 - sgn * sd * nl0, cd * up1 - sgn * sd * nl1, cd * up2 - sgn * sd * nl2
                lc0, lc1, lc2 = cd * nl0 + sgn * sd * up0, cd * nl1 + sgn * sd * up1, cd * nl2 + sgn * sd * up2
                r_c = vt[e, F_RADIUS]
                # a yawed wheel touches its rail where the wheel's outward normal (cos δ along
                # the radius at wheel angle θ, sin δ along the axle) has no component along the
                # track tangent: sin θ = ±tan δ·tan ψ, so the point lies x = ±r·tan δ·tan ψ ahead
                # of the axle (left wheel +): the flange of a wheel with a positive angle of
                # attack touches ahead (test_contact_point_lead_of_a_yawed_wheel)
                x_sh = sgn * r_c * math.tan(delta_t) * tan_yaw
                Yw = sgn * (b0 + vt[e, F_WHEEL_Y])
                rr0 = Yw * ax0 - r_c * uw0 + x_sh * t0
                rr1 = Yw * ax1 - r_c * uw1 + x_sh * t1
                rr2 = Yw * ax2 - r_c * uw2 + x_sh * t2
                c0, c1, c2 = cross(w0, w1, w2, rr0, rr1, rr2)
                # slip velocity: wheel point minus rail point (sleeper translation and roll)
                vr_n, vr_u = ts[3], ts[4] + ts[5] * Yw
                vp0 = v[0] + c0 - vr_n * nl0 - vr_u * up0
                vp1 = v[1] + c1 - vr_n * nl1 - vr_u * up1
                vp2 = v[2] + c2 - vr_n * nl2 - vr_u * up2
                pen_dot = -dot(vp0, vp1, vp2, nc0, nc1, nc2)
                n_el = (pen / vt[e, F_D1]) ** 1.5
                N = vt[e, F_WEIGHT] * (n_el + cdamp * pen_dot)
                if N <= 0.0:
                    continue
                scale = n_el ** (1.0 / 3.0)
                a = max(vt[e, F_A1] * scale, 1e-6)
                b = max(vt[e, F_B1] * scale, 1e-6)
                xi = dot(vp0, vp1, vp2, t0, t1, t2) / Vn
                eta = dot(vp0, vp1, vp2, lc0, lc1, lc2) / Vn
                phi = dot(w0, w1, w2, nc0, nc1, nc2) / Vn
                fx, fy, mz = creep_forces_nb(ct, a, b, N, xi, eta, phi, mu, G, nu)
                Fc0 = fx * t0 + fy * lc0 + N * nc0
                Fc1 = fx * t1 + fy * lc1 + N * nc1
                Fc2 = fx * t2 + fy * lc2 + N * nc2
                f_lat = dot(Fc0, Fc1, Fc2, nl0, nl1, nl2)
                f_up = dot(Fc0, Fc1, Fc2, up0, up1, up2)
                F0 += wt * Fc0
                F1 += wt * Fc1
                F2 += wt * Fc2
                T0 -= wt * f_lat
                T1 -= wt * f_up
                T2 -= wt * Yw * f_up
                m0, m1, m2 = cross(rr0, rr1, rr2, Fc0, Fc1, Fc2)
                M0 += wt * (m0 + mz * nc0)
                M1 += wt * (m1 + mz * nc1)
                M2 += wt * (m2 + mz * nc2)
                if not (dominant and own):
                    continue
                rec[side, q, R_VALID] = 1.0
                rec[side, q, R_N] = N
                rec[side, q, R_XI] = xi
                rec[side, q, R_ETA] = eta
                rec[side, q, R_SPIN] = phi
                rec[side, q, R_A] = a
                rec[side, q, R_B] = b
                rec[side, q, R_WHEEL_Y] = vt[e, F_WHEEL_Y]
                rec[side, q, R_RAIL_Y] = vt[e, F_RAIL_Y]
                rec[side, q, R_DELTA] = vt[e, F_DELTA]
                rec[side, q, R_FX] = fx
                rec[side, q, R_FY] = fy
                rec[side, q, R_SPEED] = V
                rec[side, q, R_PEN] = pen
                rec[side, q, R_S] = s
                rec[side, q, R_YREL] = y_rel
                rec[side, q, R_YAW] = yaw
                rec[side, q, R_FLAT] = f_lat
                rec[side, q, R_FVERT] = f_up
        for q in range(MAX_CONTACTS):
            rec[side, q, R_CLEAR] = clearance
    Ml0, Ml1, Ml2 = mtv(R, M0, M1, M2)
    f_out[0], f_out[1], f_out[2] = F0, F1, F2
    f_out[3], f_out[4], f_out[5] = Ml0, Ml1, Ml2
    f_out[6], f_out[7], f_out[8] = T0, T1, T2
    return s, status


@kernel
def node_pose(q, qt, qref, i, p, v, wl, R):
    """Position p, velocity v, local angular velocity wl and rotation matrix R of node i
    (6-coordinate blocks of q, q̇ plus reference)."""
    o = 6 * i
    for j in range(3):
        p[j] = qref[o + j] + q[o + j]
        v[j] = qt[o + j]
        wl[j] = qt[o + 3 + j]
    rotation_into(R, qref[o + 3] + q[o + 3], qref[o + 4] + q[o + 4], qref[o + 5] + q[o + 5])


@njit(cache=True)
def all_wheelsets(q, qt, qref, s_guess, s_state, trk, s0, ds, fields, rigid, ty0, tdy, par, ct, f, rec,
                  status, tq, tqt, ft):
    """Forces on ``n_ws`` wheelset nodes; ``q``/``qt``/``f`` are the concatenated 6-coordinate
    blocks of the nodes (``qref`` their reference coordinates). ``s_guess`` (n_ws) the arc lengths
    [m] of the last converged step, where the projection onto the track starts; ``s_state``
    (n_ws) receives this call's. The guess is read only, so that a force evaluation depends on
    the state alone: a diverged Newton iterate (positions of 1e16 m) must not leave its arc
    length behind as the start of the retried, smaller step (the model commits ``s_state``
    into ``s_guess`` after each converged step). ``fields[i]``/``rigid[i]`` the
    packed contact table of wheelset i (all on the same y grid); ``rec`` (n_ws, 2, 3, N_REC).
    ``tq``/``tqt`` (3 n_ws): the sleepers' (lateral, vertical, roll) coordinates and rates (zeros
    for a rigid track); ``ft`` (3 n_ws) receives the forces on them."""
    n_ws = s_guess.size
    p = np.empty(3)
    v = np.empty(3)
    wl = np.empty(3)
    fo = np.empty(9)
    ts = np.empty(6)
    buf = np.empty(N_TRACK_FIELDS)
    vals = np.empty((2 * MAX_CONTACTS, N_TAB_FIELDS))
    zr = np.empty(2)
    R = np.empty((3, 3))
    for i in range(n_ws):
        o = 6 * i
        node_pose(q, qt, qref, i, p, v, wl, R)
        for j in range(3):
            ts[j] = tq[3 * i + j]
            ts[3 + j] = tqt[3 * i + j]
        s, st = wheelset_forces(p, R, v, wl, s_guess[i], trk, s0, ds, fields[i], rigid[i], ty0, tdy,
                                par, ct, fo, rec[i], buf, vals, zr, ts)
        s_state[i] = s
        status[i] = st
        for j in range(6):
            f[o + j] = fo[j]
        for j in range(3):
            ft[3 * i + j] = fo[6 + j]


@kernel
def local_rotation_into(R, j, eps, out):
    """R·exp(eps·ẽ_j) into ``out`` (not R itself): the rotation R followed by a small rotation
    about its local axis j."""
    c, s = math.cos(eps), math.sin(eps)
    a, b = (j + 1) % 3, (j + 2) % 3
    for r in range(3):      # columns a, b of R·E with E the rotation by eps about axis j
        out[r, j] = R[r, j]
        out[r, a] = c * R[r, a] + s * R[r, b]
        out[r, b] = -s * R[r, a] + c * R[r, b]


@kernel
def rotation_vector(R):
    """Rotation vector of the rotation matrix R (inverse of :func:`rotation_matrix`, |v| ≤ π)."""
    c = 0.5 * (R[0, 0] + R[1, 1] + R[2, 2] - 1.0)
    c = max(-1.0, min(1.0, c))
    th = math.acos(c)
    if th < 1e-8:
        return 0.5 * (R[2, 1] - R[1, 2]), 0.5 * (R[0, 2] - R[2, 0]), 0.5 * (R[1, 0] - R[0, 1])
    if th < math.pi - 1e-4:
        f = th / (2.0 * math.sin(th))
        return f * (R[2, 1] - R[1, 2]), f * (R[0, 2] - R[2, 0]), f * (R[1, 0] - R[0, 1])
    # near π: axis from the symmetric part, signs from the largest component
    k0 = math.sqrt(max(0.0, 0.5 * (R[0, 0] + 1.0)))
    k1 = math.sqrt(max(0.0, 0.5 * (R[1, 1] + 1.0)))
    k2 = math.sqrt(max(0.0, 0.5 * (R[2, 2] + 1.0)))
    if k0 >= k1 and k0 >= k2:
        k1 = math.copysign(k1, R[0, 1] + R[1, 0])
        k2 = math.copysign(k2, R[0, 2] + R[2, 0])
    elif k1 >= k2:
        k0 = math.copysign(k0, R[0, 1] + R[1, 0])
        k2 = math.copysign(k2, R[1, 2] + R[2, 1])
    else:
        k0 = math.copysign(k0, R[0, 2] + R[2, 0])
        k1 = math.copysign(k1, R[1, 2] + R[2, 1])
    n = math.sqrt(k0 * k0 + k1 * k1 + k2 * k2)
    return th * k0 / n, th * k1 / n, th * k2 / n


@njit(cache=True)
def remove_spin(q, qt, offsets, qref):
    """Turn each wheelset back about its axle by its spin angle, in place.

    The wheelset and its contact are axisymmetric, so the spin angle is not physics; but the
    Jacobian of a ``NodeRigidBodyRotVecLG`` node is taken in its body axes, which turn by V/r0·h
    (0.15 rad at 50 km/h, h = 5 ms) per step with the spin. A Jacobian that the modified Newton
    method reuses over later steps is then wrong by that angle and Newton converges linearly.
    With R = Rz(ψ)·Rx(φ)·Ry(θ) (yaw, roll, spin), the node's rotation becomes Rz(ψ)·Rx(φ) and its
    local angular velocity ω' = Ry(θ)·ω (the same global angular velocity). ``offsets``: index of
    each wheelset node's first coordinate in q, q̇; ``qref``: the nodes' reference coordinates
    (6 per node, in the order of ``offsets``). Returns the largest spin angle removed [rad]."""
    big = 0.0
    R = np.empty((3, 3))
    Rn = np.empty((3, 3))
    for i in range(offsets.size):
        o = offsets[i]
        r0, r1, r2 = qref[6 * i + 3], qref[6 * i + 4], qref[6 * i + 5]
        rotation_into(R, r0 + q[o + 3], r1 + q[o + 4], r2 + q[o + 5])
        th = math.atan2(-R[2, 0], R[2, 2])
        big = max(big, abs(th))
        c, s = math.cos(th), math.sin(th)
        for a in range(3):
            # R·Ry(−θ): columns x' = c·x + s·z, y' = y, z' = −s·x + c·z
            Rn[a, 0] = c * R[a, 0] + s * R[a, 2]
            Rn[a, 1] = R[a, 1]
            Rn[a, 2] = -s * R[a, 0] + c * R[a, 2]
        v0, v1, v2 = rotation_vector(Rn)
        q[o + 3], q[o + 4], q[o + 5] = v0 - r0, v1 - r1, v2 - r2
        w0, w2 = qt[o + 3], qt[o + 5]
        qt[o + 3] = c * w0 + s * w2
        qt[o + 5] = -s * w0 + c * w2
    return big


#: :func:`step_check` results
STEP_OK, STEP_NONFINITE, STEP_OUT_OF_TABLE, STEP_CLIMBING, STEP_LIFT = range(5)


@njit(cache=True)
def step_check(f, status, rec, lift_limit):
    """Checks of the converged step, in order: non-finite contact forces, a wheelset outside its
    contact table (``status``), a loaded contact (N > 1 kN) nearer the flange tip than
    ``FLANGE_CLIMB_Y`` (climbing), a wheel lifted more than ``lift_limit`` [m]. Returns
    (code, wheelset, side) with the codes ``STEP_*``."""
    for j in range(f.size):
        if not math.isfinite(f[j]):
            return STEP_NONFINITE, j // 6, 0
    for i in range(status.size):
        if status[i] != 0:
            return STEP_OUT_OF_TABLE, i, 0
    for i in range(rec.shape[0]):
        for side in range(2):
            for q in range(rec.shape[2]):
                if rec[i, side, q, R_VALID] > 0 and rec[i, side, q, R_WHEEL_Y] < FLANGE_CLIMB_Y \
                        and rec[i, side, q, R_N] > 1e3:
                    return STEP_CLIMBING, i, side
    for i in range(rec.shape[0]):
        for side in range(2):
            if rec[i, side, 0, R_CLEAR] > lift_limit:
                return STEP_LIFT, i, side
    return STEP_OK, 0, 0


#: finite-difference steps: position [m], rotation [rad], velocity [m/s], angular velocity [rad/s]
FD_EPS = (1e-8, 1e-8, 1e-6, 1e-6)


@njit(cache=True)
def all_wheelsets_jacobian(q, qt, qref, s_guess, trk, s0, ds, fields, rigid, ty0, tdy, par, ct,
                           f_ode2, f_ode2_t, J, tq, tqt):
    """Exudyn's ``jacobianUserFunction`` of :func:`all_wheelsets` by finite differences:
    ``J = −fODE2·∂f/∂q − fODE2_t·∂f/∂q̇``, 6×6 blocks per wheelset (the forces of a wheelset depend
    on its own node only). Rotation columns are derivatives with respect to *local* rotation
    increments, as Exudyn's Lie-group nodes expect (exudyn-notes.md pitfall 3). If J is
    (9 n_ws)², the coordinates are [wheelsets (6 each), sleepers (3 each)] and the sleeper rows
    and columns are filled too (discrete track); a (6 n_ws)² J is the rigid track."""
    n_ws = s_guess.size
    discrete = J.shape[0] == 9 * n_ws
    for a in range(J.shape[0]):
        for b in range(J.shape[1]):
            J[a, b] = 0.0
    p = np.empty(3)
    v = np.empty(3)
    wl = np.empty(3)
    f0 = np.empty(9)
    f1 = np.empty(9)
    ts = np.empty(6)
    tt = np.empty(6)
    rec = np.empty((2, MAX_CONTACTS, N_REC))
    buf = np.empty(N_TRACK_FIELDS)
    vals = np.empty((2 * MAX_CONTACTS, N_TAB_FIELDS))
    zr = np.empty(2)
    pp = np.empty(3)
    vv = np.empty(3)
    ww = np.empty(3)
    R = np.empty((3, 3))
    Rd = np.empty((3, 3))
    ot = 6 * n_ws
    nd = 18 if discrete else 12
    nr = 9 if discrete else 6
    for i in range(n_ws):
        o = 6 * i
        node_pose(q, qt, qref, i, p, v, wl, R)
        for j in range(3):
            ts[j] = tq[3 * i + j]
            ts[3 + j] = tqt[3 * i + j]
        sg = s_guess[i]
        wheelset_forces(p, R, v, wl, sg, trk, s0, ds, fields[i], rigid[i], ty0, tdy, par, ct, f0, rec,
                        buf, vals, zr, ts)
        for d in range(nd):
            for j in range(3):
                pp[j], vv[j], ww[j] = p[j], v[j], wl[j]
            for j in range(6):
                tt[j] = ts[j]
            RR = R
            if d < 3:
                eps = FD_EPS[0]
                pp[d] += eps
            elif d < 6:
                eps = FD_EPS[1]
                local_rotation_into(R, d - 3, eps, Rd)
                RR = Rd
            elif d < 9:
                eps = FD_EPS[2]
                vv[d - 6] += eps
            elif d < 12:
                eps = FD_EPS[3]
                ww[d - 9] += eps
            elif d < 15:
                eps = FD_EPS[0] if d < 14 else FD_EPS[1]     # sleeper y, z [m], roll [rad]
                tt[d - 12] += eps
            else:
                eps = FD_EPS[2] if d < 17 else FD_EPS[3]     # their rates
                tt[d - 12] += eps
            wheelset_forces(pp, RR, vv, ww, sg, trk, s0, ds, fields[i], rigid[i], ty0, tdy, par, ct, f1, rec,
                            buf, vals, zr, tt)
            if d < 12:
                fac = f_ode2 if d < 6 else f_ode2_t
                col = o + (d % 6)
            else:
                fac = f_ode2 if d < 15 else f_ode2_t
                col = ot + 3 * i + (d - 12) % 3
            for r in range(nr):
                row = o + r if r < 6 else ot + 3 * i + r - 6
                J[row, col] -= fac * (f1[r] - f0[r]) / eps
