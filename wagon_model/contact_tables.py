"""The contact tables as the dynamics kernel reads them: rigid contact geometry per lateral
position (:class:`contact.geometry.ContactTable`), packed into contiguous arrays with per-point
Hertz constants, each slot following one physical contact point along y, and the compiled
lookup between table nodes (:func:`_table_lookup`) that the wheel–rail kernel
(:mod:`wagon_model.wheel_rail`) calls per wheel.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from railwear.contact._kernel import kernel
from railwear.contact.geometry import MAX_CONTACTS, ContactTable
from railwear.contact.hertz import hertz_patch_array

# -- packed contact-table fields -----------------------------------------------------------------
F_VALID, F_GAP, F_LEVER, F_WHEEL_Y, F_RADIUS, F_DELTA, F_D1, F_A1, F_B1, F_RAIL_Y, F_WEIGHT, F_ID = range(12)
N_TAB_FIELDS = 12
#: ``F_ID`` numbers the physical contact points of a wheel along y (:func:`_track_slots`): a slot
#: whose id differs between two neighbouring nodes holds two different points there and must not
#: be interpolated between them (:func:`_table_lookup`)

#: smallest lateral relative curvature used for Hertz [1/m]: conformal points (B ≤ 0, a worn
#: wheel hollow matching the rail) are clamped to an ellipse with R_lat ≤ 1 m [A]
B_MIN = 0.5


@dataclass(frozen=True)
class PackedTable:
    """A contact table as contiguous arrays for the kernel (SI)."""

    fields: np.ndarray   #: (n_y, 2, MAX_CONTACTS, N_TAB_FIELDS)
    #: (n_y, 2): per wheel, the wheelset-centre height [m] at which that wheel touches its rail
    #: at zero roll (the table's :data:`DYNAMICS_ROLL`); its points' ``F_GAP`` are relative to it
    rigid: np.ndarray
    y0: float
    dy: float


#: the roll [rad] (relative to the track plane) at which the dynamics' contact tables are built.
#: Each wheel then has its own rigid-contact height h(y), whose slope is the contact's tan δ
#: (≤ 2.8 at the flange). A table at the roll solved for two-wheel contact has one height and
#: roll for both wheels, and they are nearly singular at the flange: a rigid wheelset can follow
#: a lateral step dy there only by rolling about the other wheel, and the flange's roll
#: coefficient l − r·tan δ (0.71 − 0.46·2.75 = −0.55 m) is close to the other wheel's tread's
#: (−0.71 m), so dφ/dy reaches 15–65 rad/m (S1002 new / worn 421 km on 60E1 1:40: z +2.4 mm,
#: roll +3.2 mrad between two nodes 0.05 mm apart). Interpolating that pose between nodes made clearances wrong by up to
#: 2 mm and the contact forces non-conservative (the clearance's slope in y 95 there, the
#: flange's tan δ 2.75): the worn wheel gained energy and bounced off the rail [A]
DYNAMICS_ROLL = 0.0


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
                   nominal_radius=0.46, y_max=30e-3, step=0.05e-3, roll=DYNAMICS_ROLL) -> ContactTable:
    """The contact table the dynamics uses for one wheelset (rigid, at the roll
    :data:`DYNAMICS_ROLL`, gap tolerance :data:`DYNAMICS_GAP_TOLERANCE`); ``roll=None`` solves
    the roll for two-wheel contact instead (the equivalent conicity, EN 15302). Each wheel reads
    its own side of the table at its lateral position relative to its own rail, which in a curve
    with gauge widening (up to 20 mm, paper Eq. 1) differs from the wheelset's by half the
    widening: hence ±30 mm."""
    from railwear.contact.geometry import WheelsetTrack
    wt = WheelsetTrack(wheel_left, rail, right_wheel=wheel_right, gauge=gauge, flange_back=flange_back,
                       nominal_radius=nominal_radius, gap_tolerance=DYNAMICS_GAP_TOLERANCE)
    return wt.table(-y_max, y_max, step, roll=roll)


#: a wheelset whose lowest position in the track is higher than this above its tread running [m]
#: rides on its flanges wherever it is: it does not fit the gauge [A: S1002 at 1.425 m: 0.3 mm, at
#: 1.420 m: 4.3–6.6 mm for a = 0.94–1.05; tread wear only lowers it]
FIT_RISE = 2e-3


def fit_problem(table) -> str:
    """Why a wheelset does not fit its track, or "" if it does: a gauge narrower than the
    flange spacing leaves no lateral position in which the wheels roll on their treads, and the
    centre of the wheelset then rides at least :data:`FIT_RISE` above the nominal radius
    everywhere in the table (on both flanges when centred: S1002 on 1.400 m, 18 mm up). That is a
    derailed wheelset, not a run."""
    rise = float(np.nanmin(table.z)) - table.nominal_radius
    if rise <= FIT_RISE:
        return ""
    c = int(np.argmin(np.abs(table.y)))
    on = table.primary("wheel_y")[c] * 1e3
    return (f"the wheels cannot run on their treads on a {table.gauge * 1e3:.1f} mm gauge (flange back "
            f"{table.flange_back * 1e3:.1f} mm): the gauge is narrower than the flange spacing; centred, "
            f"the wheelset rides {(table.z[c] - table.nominal_radius) * 1e3:.1f} mm high, in contact "
            f"{on[0]:.1f} / {on[1]:.1f} mm from the tape circles")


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
    the point's number (:func:`_track_slots`).

    The table must be built at the roll :data:`DYNAMICS_ROLL` (:func:`dynamics_table`). Per
    wheel, ``rigid`` holds the height at which it touches and ``F_GAP`` its points' gaps above
    that; ``F_LEVER`` is each point's roll coefficient ``L = l − s·tan δ·(r − r₀)`` [m]
    (s = +1 left, −1 right; l its lateral lever, r its rolling radius): the kernel reads a wheel
    at ``y + r₀·sin φ`` (and a second-order term), where a roll φ has moved the wheel's points at
    the nominal radius r₀, and the clearance of a point is ``F_GAP + (z − h) + L·φ`` (and
    r₀·(1 − cos φ), :func:`wagon_model.wheel_rail.wheelset_forces`): the lift l·φ, less the rise
    of the rail under the point's remaining lateral shift (r − r₀)·φ."""
    if table.roll.size and not np.all(table.roll == DYNAMICS_ROLL):
        raise ValueError(f"the dynamics needs a contact table at the roll {DYNAMICS_ROLL} rad "
                         f"(dynamics_table), this one has {float(np.min(table.roll)):.3g}…"
                         f"{float(np.max(table.roll)):.3g} rad")
    n = table.y.size
    f = np.zeros((n, 2, MAX_CONTACTS, N_TAB_FIELDS))
    valid = np.isfinite(table.wheel_y)
    A = np.where(valid, table.curvature_A, 1.0)
    B = np.where(valid, np.maximum(table.curvature_B, B_MIN), 1.0)
    a1, b1, _, d1 = hertz_patch_array(A, B, 1.0, youngs_modulus, poisson)
    # per wheel: its own touching height and the gaps above it (at a fixed roll only the lower
    # wheel touches at the table's common height)
    g_min = np.nanmin(np.where(valid, table.gap, np.inf), axis=2)          # (n, 2)
    sgn = np.array([1.0, -1.0])[None, :, None]
    lever = table.track_y - table.y[:, None, None]
    roll_coef = lever - sgn * np.tan(table.contact_angle) * (table.rolling_radius - table.nominal_radius)
    f[..., F_VALID] = valid
    f[..., F_GAP] = np.where(valid, table.gap - g_min[..., None], 0.0)
    f[..., F_LEVER] = np.where(valid, roll_coef, 0.0)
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
    rigid = table.z[:, None] - g_min
    return PackedTable(np.ascontiguousarray(out), np.ascontiguousarray(rigid), float(table.y[0]), float(table.step))



@kernel
def _node_gap(fields, rigid, kk, side, q, y_node, y, h):
    """Gap [m] of node ``kk``'s point in slot ``q`` above the height ``h`` (instead of the node's
    own ``rigid[kk, side]``) at lateral position ``y``, to first order: the point's clearance
    at (y, z, φ) is ``gap + (z − h) + L·φ`` with ``gap = gap_n + (h − h_n) − s·tan δ·(y − y_n)``
    (s = +1 left, −1 right): a lateral step moves the wheel point over the rail's slope tan δ,
    and the flange closes as the wheel moves towards its rail [A]."""
    sgn = 1.0 if side == 0 else -1.0
    return (fields[kk, side, q, F_GAP] + (h - rigid[kk, side])
            - sgn * math.tan(fields[kk, side, q, F_DELTA]) * (y - y_node))


#: the fraction of a table interval over which a point that takes over another's slot fades in
#: (centred: it takes the weight from t = (1 − HANDOVER)/2 to (1 + HANDOVER)/2) [A: the new flange
#: point's true gap closes late in its interval, S1002A094 / 60E1 1:20 at y = 6.60 → 6.65 mm:
#: 97 µm at 6.60, 33 µm at 6.625, 2 µm at 6.6375 mm]
HANDOVER = 0.5


@kernel
def _handover(t):
    """Weight (0…1) of the point that takes over a slot at the fraction ``t`` of the interval:
    the smoothstep 3x² − 2x³ of x = (t − (1 − HANDOVER)/2) / HANDOVER, clipped to [0, 1]; the
    ending point keeps 1 minus it."""
    x = min(1.0, max(0.0, (t - 0.5 * (1.0 - HANDOVER)) / HANDOVER))
    return x * x * (3.0 - 2.0 * x)


@kernel
def _table_lookup(fields, rigid, y0, dy, side, y, vals, zr):
    """Interpolated slot values of one wheel at lateral ``y``: linear between the nodes where
    the slot holds the same point (same ``F_ID``) at both; where it exists at one node only, that
    node's geometry with the weight ramped linearly to zero across the interval; where it holds two
    different points, each with its own node's geometry, the ending one in entry ``q`` with weight
    1 − S(t), the starting one in entry ``q + n_slots`` with S(t) (:func:`_handover`; ``vals`` has
    2·n_slots rows; the second row is invalid unless so used).
    ``zr`` receives the wheel's touching height h(y) [m], interpolated, and the table's roll 0.

    The clearance of every entry is ``F_GAP + (z − zr[0]) + F_LEVER·φ`` at the wheelset
    height z and roll φ (:func:`pack_table`). A point in the table at one node only (or one of
    two points sharing a slot) keeps its own node's height: its ``F_GAP`` is re-referred to
    ``zr[0]`` (:func:`_node_gap`), so it does not penetrate where the wheel's height changes
    between the nodes (by up to 0.14 mm at the tread-to-flange step).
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
    y_k = y0 + k * dy
    h = rigid[k, side] * (1 - t) + rigid[k + 1, side] * t
    zr[0] = h
    zr[1] = 0.0
    for q in range(fields.shape[2]):
        v0 = fields[k, side, q, F_VALID] > 0.5
        v1 = fields[k + 1, side, q, F_VALID] > 0.5
        m2 = fields.shape[2] + q          # the slot's second entry (used by a shared slot only)
        vals[m2, F_VALID] = 0.0
        if v0 and v1 and fields[k, side, q, F_ID] != fields[k + 1, side, q, F_ID]:
            # two different points share the slot (one ends at node k, the next starts at k+1,
            # no free slot): never blend their geometry (a fictitious point between, e.g., a
            # tread point at 6° and a flange point at 69°); each keeps its own node's geometry,
            # and their weights are a partition of unity, the ending one 1 − S(t), the starting
            # one S(t) (entry q + MAX_CONTACTS), S a smoothstep over the middle half of the
            # interval (:func:`_handover`). The weights must sum to one: where all of a wheel's
            # slots change points in one interval (the 290 km wheel 1L on 60E1 1:40 at
            # y = 6.55 → 6.60 mm, three tread points give way to three flange points) fading
            # the ending point out over the first half and the new one in over the second left
            # the wheel with no weight at all at mid-interval; it sank 8 mm into its rail there
            # and held Exudyn's adaptive step near zero (tests/test_table_slots.py). In the
            # R 185 m 1:20 curves (S1002A094 laden) the leading wheels' largest 2 m-mean Y/Q
            # is 0.548 / 0.554, against 0.588 / 0.551 of a 4× finer table
            for j in range(fields.shape[3]):
                vals[q, j] = fields[k, side, q, j]
                vals[m2, j] = fields[k + 1, side, q, j]
            vals[q, F_GAP] = _node_gap(fields, rigid, k, side, q, y_k, y, h)
            vals[m2, F_GAP] = _node_gap(fields, rigid, k + 1, side, q, y_k + dy, y, h)
            w_new = _handover(t)
            vals[q, F_WEIGHT] *= 1.0 - w_new
            vals[m2, F_WEIGHT] *= w_new
        elif v0 and v1:
            for j in range(fields.shape[3]):
                vals[q, j] = fields[k, side, q, j] * (1 - t) + fields[k + 1, side, q, j] * t
        elif v0 or v1:
            # the point exists at one node only: its geometry and height from that node, its
            # weight ramped to zero across the interval (it enters/leaves the table)
            kk = k if v0 else k + 1
            for j in range(fields.shape[3]):
                vals[q, j] = fields[kk, side, q, j]
            vals[q, F_GAP] = _node_gap(fields, rigid, kk, side, q, y_k + (kk - k) * dy, y, h)
            vals[q, F_WEIGHT] *= (1 - t) if v0 else t
        else:
            vals[q, F_VALID] = 0.0
    return inside
