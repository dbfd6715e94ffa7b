"""The dynamics' contact-table lookup between nodes: every point it returns is a point of the wheel.

Between two table nodes the kernel interpolates each slot linearly. That is only meaningful while
a slot holds the same physical contact point at both nodes; where the contact search's three
slots are all taken and one point ends while another starts (S1002A094 on 60E1 1:20 at
y = 6.60 → 6.65 mm: a tread-side point at wheel y = -16.6 mm, 6°, gives way to the flange at
-38.6 mm, 69°), blending them made a fictitious contact at, e.g., wheel y = -32.6 mm with 52°
(the profile is at 29° there) that carried the full wheel load and drove the wagon off the rail
in the R 185 m 1:20 curve.
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from railwear.contact.geometry import MAX_CONTACTS
from railwear.contact.profiles import MM, rail_60e1, s1002_scaled
from railwear.wagon_model.contact_tables import (F_D1, F_DELTA, F_GAP, F_ID, F_VALID, F_WEIGHT, F_WHEEL_Y, N_TAB_FIELDS,
                                                 _table_lookup, _track_slots, dynamics_table, pack_table)

#: largest difference [deg] between a looked-up contact angle and the wheel profile's own slope
#: angle atan(-dr'(wheel_y)) at the looked-up wheel y: the linear interpolation of one point
#: between nodes 0.05 mm apart (its contact angle changes by at most ~5° there, near the flange
#: root); a blend of two different points is off by tens of degrees
ANGLE_TOL_DEG = 5.0


@pytest.mark.parametrize("a, inclination", [(0.94, "1/20"), (1.00, "1/20"), (1.03, "1/20"), (1.05, "1/20"),
                                          (0.94, "1/40"), (1.00, "1/40")])
def test_looked_up_points_lie_on_the_wheel_profile(a, inclination):
    """δ(y) of every loaded slot equals atan(−dr′) of the profile at its wheel y, within 5°,
    over the flange-contact region y = 4 … 9 mm (both wheels, sampled every 5 µm)."""
    wheel = s1002_scaled(a)
    table = dynamics_table(wheel, rail_60e1(inclination), y_max=12 * MM)
    pk = pack_table(table)
    vals = np.empty((2 * MAX_CONTACTS, N_TAB_FIELDS))
    zr = np.empty(2)
    worst = 0.0
    where = None
    for side, sign in ((0, 1.0), (1, -1.0)):
        for y in sign * np.arange(4.0, 9.0, 0.005) * MM:
            assert _table_lookup(pk.fields, pk.rigid, pk.y0, pk.dy, side, y, vals, zr)
            for q in range(2 * MAX_CONTACTS):
                if vals[q, F_VALID] < 0.5 or vals[q, F_WEIGHT] <= 0.0:
                    continue
                wy = vals[q, F_WHEEL_Y]
                profile_deg = math.degrees(math.atan(-float(wheel.slope_at(wy))))
                err = abs(math.degrees(vals[q, F_DELTA]) - profile_deg)
                if err > worst:
                    worst, where = err, (side, y / MM, wy / MM, math.degrees(vals[q, F_DELTA]), profile_deg)
    assert worst <= ANGLE_TOL_DEG, (f"looked-up contact angle {where[3]:.1f}° at wheel y = {where[2]:.2f} mm "
                                    f"(side {where[0]}, y = {where[1]:.3f} mm) but the profile has {where[4]:.1f}° there")


def test_a_new_point_does_not_inherit_an_ended_points_slot_while_one_is_empty():
    """Two points at node 0; at node 1 the first moves by 0.1 mm, the second ends and a new one
    appears 20 mm away: it goes to the slot that was empty, the ended point's slot is empty."""
    nan = np.nan
    wy = np.array([[5.0e-3, -16.0e-3, nan],
                   [4.9e-3, nan, -38.0e-3]])
    perm, ident = _track_slots(wy)
    s_tread = int(np.nonzero(perm[0] == 0)[0][0])
    s_second = int(np.nonzero(perm[0] == 1)[0][0])
    assert perm[1, s_tread] == 0 and ident[1, s_tread] == ident[0, s_tread]      # continued
    assert perm[1, s_second] == -1                                                  # ended, left empty
    s_new = int(np.nonzero(perm[1] == 2)[0][0])
    assert ident[0, s_new] == -1 and ident[1, s_new] not in ident[0]               # a new point, fresh slot


#: a point touching at a node has an interpolated gap below this [m] up to the next node (0.05 mm
#: away) while it keeps touching (the rigid pose is interpolated linearly too); a touching point
#: faded out leaves the nearest remaining one 0.25 mm or more away (S1002A105 1:20, y = 6.05 mm)
TOUCH_GAP = 50e-6
#: the same physical point on the wheel at two neighbouring nodes moves less than this [m]
SAME_POINT = 3e-3


@pytest.mark.parametrize("a, inclination", [(0.94, "1/20"), (1.00, "1/20"), (1.05, "1/20"), (0.94, "1/40")])
def test_a_point_touching_at_both_nodes_carries_full_weight_between(a, inclination):
    """Where a point touches (gap ≤ 10 µm) at two neighbouring nodes and moves < 3 mm on the
    wheel, the looked-up points with a gap ≤ 0.05 mm carry the full weight (Σ w ≥ 0.99) at every
    y between (±4 … 9 mm, every 5 µm): the touching point never fades out, e.g. S1002A105 1:20 at
    y = 6.05 → 6.10 mm, where the flange-root point runs 2.3 mm across the hollow, -32.9 →
    -35.2 mm, 33° → 45°, and must continue its slot."""
    table = dynamics_table(s1002_scaled(a), rail_60e1(inclination), y_max=12 * MM)
    pk = pack_table(table)
    vals = np.empty((2 * MAX_CONTACTS, N_TAB_FIELDS))
    zr = np.empty(2)
    checked = 0
    for side, sign in ((0, 1.0), (1, -1.0)):
        for y in sign * np.arange(4.0, 9.0, 0.005) * MM:
            k = int(np.floor((y - table.y[0]) / table.step))
            wy0, wy1 = table.wheel_y[k, side], table.wheel_y[k + 1, side]
            g0, g1 = table.gap[k, side], table.gap[k + 1, side]
            touching = [(i, j) for i in range(MAX_CONTACTS) for j in range(MAX_CONTACTS)
                        if g0[i] <= 10e-6 and g1[j] <= 10e-6 and abs(wy0[i] - wy1[j]) < SAME_POINT]
            if not touching:
                continue       # the touching point jumps here (tread → flange): not this test's case
            checked += 1
            _table_lookup(pk.fields, pk.rigid, pk.y0, pk.dy, side, y, vals, zr)
            w = sum(vals[q, F_WEIGHT] for q in range(2 * MAX_CONTACTS)
                    if vals[q, F_VALID] > 0.5 and vals[q, F_GAP] <= TOUCH_GAP)
            assert w >= 0.99, f"side {side}, y = {y / MM:.3f} mm: the touching points carry weight {w:.2f}"
    assert checked > 1000


#: clearance errors of the wheel–rail kernel against the exact rigid geometry [m]: median and
#: 95th percentile over the poses of test_kernel_clearance_at_any_pose_matches_the_exact_geometry
CLEARANCE_MEDIAN_TOL, CLEARANCE_P95_TOL = 2e-6, 10e-6


@pytest.mark.parametrize("a, inclination", [(1.00, "1/40"), (1.05, "1/20"), (0.94, "1/20")])
def test_kernel_clearance_at_any_pose_matches_the_exact_geometry(a, inclination):
    """The left wheel's clearance that the wheel–rail kernel records (``wheel_clearance``: the
    smallest over its tabulated points) equals the exact one (the compiled contact search's
    smallest vertical wheel–rail distance at that pose) for y = 4 … 9 mm every 12.5 µm, roll
    φ = −4 … 6 mrad and heights from 0.1 mm into the rail to 0.2 mm above it: median ≤ 2 µm,
    95th percentile ≤ 10 µm where either is below 0.3 mm (measured: 0.5–0.6 and 3.1–6.1 µm).

    The tables before, at the roll solved for two-wheel contact with the lateral lever as the
    roll coefficient, were off by 1.5–3.5 mm (median) on these poses, and by 12–101 µm (median)
    and 0.54–0.55 mm (95th percentile) even within ±0.5 mrad of their own rigid roll: at the
    flange their height and roll change by millimetres and milliradians between two nodes
    0.05 mm apart, and a roll dφ also moves the wheel sideways by r·dφ, up the rail's 70° slope.
    Without the second-order roll terms: 3–4 and 38–40 µm."""
    from railwear.contact.creep_law import creep_table
    from railwear.contact.geometry import WheelsetTrack, _min_gap
    from railwear.wagon_model.contact_tables import DYNAMICS_GAP_TOLERANCE
    from railwear.wagon_model.track_arrays import N_TRACK_FIELDS, pack_track
    from railwear.wagon_model.wheel_rail import N_REC, R_CLEAR, SCRATCH_ROWS, SCRATCH_Z, parameters, wheelset_forces

    wheel, rail = s1002_scaled(a), rail_60e1(inclination)
    pk = pack_table(dynamics_table(wheel, rail, y_max=12 * MM))
    left = WheelsetTrack(wheel, rail, gap_tolerance=DYNAMICS_GAP_TOLERANCE)._kernel_args()[0]
    s_track = np.linspace(-50.0, 50.0, 1001)
    flat = np.zeros_like(s_track)
    trk, s0, ds = pack_track(dict(s=s_track, x=s_track, y=flat, heading=flat, cant_angle=flat, curvature=flat))
    par, ct = parameters(), creep_table(0.28)
    vals = np.empty((SCRATCH_ROWS, N_TAB_FIELDS))
    zr, rec, f = np.empty(SCRATCH_Z), np.zeros((2, MAX_CONTACTS, N_REC)), np.zeros(9)
    buf, ts = np.zeros(N_TRACK_FIELDS), np.zeros(6)
    errors = []
    for y in np.arange(4.0, 9.0, 0.0125) * MM:
        for phi in np.arange(-4.0, 6.1, 2.0) * 1e-3:
            c, s = math.cos(phi), math.sin(phi)
            R = np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])
            touch = -_min_gap(left, y, 0.0, c, s)[0]            # the height at which it touches
            for dz in (-0.1 * MM, 0.0, 0.2 * MM):
                wheelset_forces(np.array([0.0, y, touch + dz]), R, np.array([10.0, 0.0, 0.0]),
                                np.array([0.0, 10.0 / 0.46, 0.0]), 0.0, trk, s0, ds, pk.fields[None],
                                pk.rigid[None], pk.y0, pk.dy, par, ct, f, rec, buf, vals, zr, ts)
                clearance = rec[0, 0, R_CLEAR]
                if min(dz, clearance) < 0.3 * MM:
                    errors.append(abs(clearance - dz))
    errors = np.array(errors)
    assert errors.size > 5000
    assert np.median(errors) <= CLEARANCE_MEDIAN_TOL, f"median {np.median(errors) * 1e6:.1f} µm"
    assert np.percentile(errors, 95) <= CLEARANCE_P95_TOL, f"95th percentile {np.percentile(errors, 95) * 1e6:.1f} µm"


def test_the_dynamics_refuses_a_table_at_the_solved_roll():
    """pack_table needs the zero-roll table (dynamics_table); a table at the roll solved for
    two-wheel contact (dynamics_table(roll=None), the conicity's) is refused, naming both."""
    table = dynamics_table(s1002_scaled(1.0), rail_60e1("1/40"), y_max=8 * MM, roll=None)
    with pytest.raises(ValueError, match=r"roll 0.0 rad \(dynamics_table\), this one has"):
        pack_table(table)
    zero = dynamics_table(s1002_scaled(1.0), rail_60e1("1/40"), y_max=8 * MM)
    pk = pack_table(zero)
    # each wheel's own touching height: at y = 0 both wheels touch (symmetric), at y = 5 mm the
    # left wheel runs on a larger radius and its touching height is the higher one
    k0, k5 = int(round((0.0 - pk.y0) / pk.dy)), int(round((5 * MM - pk.y0) / pk.dy))
    assert pk.rigid[k0, 0] == pytest.approx(pk.rigid[k0, 1], abs=1e-9)
    assert pk.rigid[k5, 0] > pk.rigid[k5, 1]


#: a wheel between two table nodes needs at most this many times the vertical approach it needs at
#: the nearer node to carry 100 kN: a point that takes over a slot has up to half the weight at
#: mid-interval (2^(2/3) = 1.59 alone) [measured 1.48–1.75 over the three tables below]
SUPPORT_RATIO_TOL = 2.0
DATA = Path(__file__).resolve().parent / "data"


def _approach(pk, side, ys, load):
    """Vertical approach [m] under which one wheel's looked-up points carry ``load`` [N] at each
    lateral y (roll 0): Σ w·((dz − gap)·cos δ / d1)^1.5·cos δ = load, by bisection."""
    n = 2 * MAX_CONTACTS
    vals, zr = np.empty((n, N_TAB_FIELDS)), np.empty(2)
    g, w, cd, d1 = (np.zeros((ys.size, n)) for _ in range(4))
    d1 += 1.0
    for i, y in enumerate(ys):
        _table_lookup(pk.fields, pk.rigid, pk.y0, pk.dy, side, y, vals, zr)
        ok = (vals[:, F_VALID] > 0.5) & (vals[:, F_WEIGHT] > 0.0)
        g[i, ok], w[i, ok], cd[i, ok], d1[i, ok] = (vals[ok, F_GAP], vals[ok, F_WEIGHT], np.cos(vals[ok, F_DELTA]),
                                                    vals[ok, F_D1])
    lo, hi = np.full(ys.size, -1e-3), np.full(ys.size, 20e-3)
    for _ in range(50):
        dz = 0.5 * (lo + hi)
        F = np.sum(w * (np.maximum((dz[:, None] - g) * cd, 0.0) / d1) ** 1.5 * cd, axis=1)
        lo, hi = np.where(F < load, dz, lo), np.where(F < load, hi, dz)
    return 0.5 * (lo + hi)


@pytest.mark.parametrize("case", ["290 km", "S1002A094 1:20", "S1002 1:40"])
def test_a_wheel_keeps_its_support_between_table_nodes(case):
    """Under 100 kN a wheel sinks into its rail by at most 2× the approach at the nearer table
    node, at every y = ±4 … 9 mm (2.5 µm apart: tread to flange, where points change), both wheels. The case that failed: the 290 km
    laden wheelset 1 (tests/data, S1002 after 55 wear steps) on 60E1 1:40, where at y = 6.55 →
    6.60 mm all three of the left wheel's slots change points (tread → flange). Fading the ending
    points out over the first half of the interval and the new ones in over the second left no
    weight at mid-interval: the wheel sank 8 mm into the rail at y = 6.575 mm in the R 420 m
    curve and held Exudyn's adaptive step near zero (the issue 19 long runs stalled there)."""
    from railwear.contact.profile_io import load_profile

    if case == "290 km":
        left, right = (load_profile(DATA / f"s1002_laden_290km_{w}.prw", "wheel") for w in ("1L", "1R"))
        rail = rail_60e1("1/40")
    else:
        left, right = s1002_scaled(0.94 if "A094" in case else 1.0), None
        rail = rail_60e1(case.split()[-1].replace(":", "/"))
    table = dynamics_table(left, rail, wheel_right=right, y_max=12 * MM)
    pk = pack_table(table)
    for side, sign in ((0, 1.0), (1, -1.0)):
        ys = sign * np.arange(4.0, 9.0, 0.0025) * MM
        between = _approach(pk, side, ys, 100e3)
        nearest = table.y[np.rint((ys - table.y[0]) / table.step).astype(int)]
        at_node = _approach(pk, side, nearest, 100e3)
        ratio = between / np.maximum(at_node, 1e-6)
        i = int(np.argmax(ratio))
        assert ratio[i] <= SUPPORT_RATIO_TOL, (f"side {side}, y = {ys[i] / MM:.4f} mm: approach "
                                               f"{between[i] * 1e6:.0f} µm against {at_node[i] * 1e6:.0f} µm at the node")
