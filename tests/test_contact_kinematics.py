"""Kinematics of the wheel–rail force element at a yawed wheelset in flange contact.

Two facts of steady rolling that do not depend on the creep law:

* the wheel material point at the true contact point has no velocity along the contact normal
  (the wheel surface is tangent to the rail there and rotates within itself), so the contact
  damping ``c_n·δ̇`` must not act on a wheelset that rolls steadily with a constant yaw angle;
* the lateral creepage at a contact point of contact angle δ is η = −(r/r₀)·ψ/cos δ for a
  wheelset rolling at Ω = V/r₀ with yaw ψ and no lateral velocity: the yaw term −ψ·cos δ plus
  the downward motion of the wheel material ahead of the axle, whose lateral component in the
  contact plane is −ψ·tan δ·sin δ (the flange contact point of a wheel with positive angle of
  attack leads the axle by r·tan δ·tan ψ). At δ = 70° that is −2.9ψ; a contact point placed
  behind the axle instead gives +2.2ψ, the opposite sign.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from railwear.contact.creep_law import creep_table
from railwear.contact.geometry import MAX_CONTACTS
from railwear.contact.profiles import MM, rail_60e1, s1002
from railwear.wagon_model.contact_tables import (F_VALID, F_WHEEL_Y, N_TAB_FIELDS, _table_lookup, dynamics_table,
                                                 pack_table)
from railwear.wagon_model.track_arrays import N_TRACK_FIELDS, pack_track
from railwear.wagon_model.wheel_rail import (N_REC, P_DAMP, R_DELTA, R_ETA, R_N, R_VALID, R_WHEEL_Y, SCRATCH_ROWS,
                                             SCRATCH_Z, parameters, wheelset_forces)

R0 = 0.46           #: nominal rolling radius [m]
SPEED = 10.0        #: forward speed [m/s]


@pytest.fixture(scope="module")
def packed():
    return pack_table(dynamics_table(s1002(), rail_60e1("1/40"), y_max=24 * MM))


def _straight_track():
    s = np.linspace(-50.0, 50.0, 1001)
    z = np.zeros_like(s)
    return pack_track(dict(s=s, x=s, y=z, heading=z, cant_angle=z, curvature=z))


def _forces(pk, y, yaw, damping, approach=0.1 * MM):
    """Record of one rolling wheelset at lateral ``y`` [m] and ``yaw`` [rad], pressed
    ``approach`` [m] below the table's rigid height with its rigid roll."""
    trk, s0, ds = _straight_track()
    vals = np.zeros((SCRATCH_ROWS, N_TAB_FIELDS))
    zr = np.zeros(SCRATCH_Z)
    _table_lookup(pk.fields, pk.rigid, pk.y0, pk.dy, 0, y, vals, zr)
    z, roll = zr[0] - approach, zr[1]
    cy, sy, cr, sr = math.cos(yaw), math.sin(yaw), math.cos(roll), math.sin(roll)
    Rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1.0]])
    Rx = np.array([[1.0, 0, 0], [0, cr, -sr], [0, sr, cr]])
    R = np.ascontiguousarray(Rz @ Rx)
    par = parameters(nominal_radius=R0)
    par[P_DAMP] = damping
    rec = np.zeros((2, MAX_CONTACTS, N_REC))
    f = np.zeros(9)
    _, status = wheelset_forces(np.array([0.0, y, z]), R, np.array([SPEED, 0.0, 0.0]),
                                np.array([0.0, SPEED / R0, 0.0]), 0.0, trk, s0, ds,
                                pk.fields[None], pk.rigid[None], pk.y0, pk.dy, par, creep_table(0.28),
                                f, rec, np.zeros(N_TRACK_FIELDS), vals, zr, np.zeros(6))
    assert status == 0
    return rec


def _flange_point(rec):
    """(normal force, contact angle, lateral creepage, rolling radius) of the left wheel's
    steepest loaded point."""
    pts = [(rec[0, q, R_DELTA], rec[0, q, R_N], rec[0, q, R_ETA], rec[0, q, R_WHEEL_Y])
           for q in range(MAX_CONTACTS) if rec[0, q, R_VALID] > 0 and rec[0, q, R_N] > 0]
    delta, n, eta, wheel_y = max(pts)
    return n, delta, eta, R0 + float(s1002().dr_at(wheel_y))


#: lateral positions [m]: the flange at 61° (first flange contact is near 6.5 mm on 60E1 1:40),
#: and the wheel risen onto the flank at 45°
FLANGE_Y = [7 * MM, 10 * MM]


@pytest.mark.parametrize("y", FLANGE_Y)
@pytest.mark.parametrize("yaw", [4e-3, -4e-3, 10e-3])
def test_steady_rolling_with_yaw_is_not_damped_at_the_flange(packed, y, yaw):
    """The normal force of the flange point is the same with and without contact damping
    (10 kNs/m) within 0.2 %: the contact point's normal velocity is zero. A point placed on the
    wrong side of the axle moves into the rail at 2·V·ψ·sin δ (0.19 m/s at ψ = 10 mrad): 1.9 kN."""
    n_d, delta, _, _ = _flange_point(_forces(packed, y, yaw, 10e3))
    n_0, _, _, _ = _flange_point(_forces(packed, y, yaw, 0.0))
    assert delta > math.radians(40), "the test needs the flange in contact"
    assert n_d == pytest.approx(n_0, rel=2e-3)


@pytest.mark.parametrize("y", FLANGE_Y)
@pytest.mark.parametrize("yaw", [4e-3, -4e-3, 10e-3])
def test_lateral_creepage_at_the_flange_is_psi_over_cos_delta(packed, y, yaw):
    """η at the flange point is −(r/r₀)·ψ/cos δ within 1 % (the table's roll of a few mrad is
    the difference), the classical flange creepage."""
    _, delta, eta, r = _flange_point(_forces(packed, y, yaw, 10e3))
    expected = -(r / R0) * yaw / math.cos(delta)
    assert eta == pytest.approx(expected, rel=0.01)


def _circle_track(radius=190.0, length=1150.0):
    """A full circle (almost): every point has a far-away twin across it, so a track projection
    started from a wrong arc length can end on the wrong side."""
    s = np.arange(0.0, length + 1e-9, 0.05)
    th = s / radius
    z = np.zeros_like(s)
    return pack_track(dict(s=s, x=radius * np.sin(th), y=radius * (1 - np.cos(th)), heading=th, cant_angle=z,
                           curvature=np.full_like(s, 1.0 / radius)))


def test_a_diverged_iterate_does_not_move_the_next_force_evaluation(packed):
    """The contact forces of a state do not depend on the force calls before it: a Newton
    iterate far off the track (1e16 m, as a diverging solver step produces) between two calls
    at the same state leaves the second call's forces equal to the first's. The projection
    onto the track starts from the committed arc length (``s_guess``), never from the last
    call's. Before, the last call's arc length was the start, and a retried step after a
    diverged one was projected onto the wrong part of the line: Newton then failed at every
    step size down to 1e-8 s (Rübeland km 5.7, 'SolveDynamic terminated')."""
    from railwear.wagon_model.wheel_rail import ContactBuffers, ContactData, all_wheelsets

    trk, s0, ds = _circle_track()
    radius, s_ws = 190.0, 300.0
    th = s_ws / radius
    vals = np.zeros((2 * MAX_CONTACTS, N_TAB_FIELDS))
    zr = np.zeros(2)
    _table_lookup(packed.fields, packed.rigid, packed.y0, packed.dy, 0, 0.0, vals, zr)
    qref = np.array([radius * math.sin(th), radius * (1 - math.cos(th)), zr[0] - 0.1 * MM, 0.0, 0.0, th])
    q = np.zeros(6)
    qt = np.array([SPEED * math.cos(th), SPEED * math.sin(th), 0.0, 0.0, SPEED / R0, 0.0])
    fields, rigid = packed.fields[None, None], packed.rigid[None, None]
    par = parameters(nominal_radius=R0)
    ct = creep_table(0.28)
    z3 = np.zeros(3)

    def call(qq, s_guess, s_state):
        f = np.zeros(6)
        rec = np.zeros((1, 2, MAX_CONTACTS, N_REC))
        data = ContactData(qref, trk, s0, ds, fields, rigid, packed.y0, packed.dy, par, ct)
        all_wheelsets(qq, qt, data, ContactBuffers(s_guess, s_state, f, rec, np.zeros(1, dtype=np.int64), z3), z3, z3)
        return f

    garbage = np.array([1e16, -1e16, 1e16, 0.0, 0.0, 0.0])
    # the committed guess: unchanged by the diverged call
    guess, out = np.array([s_ws]), np.zeros(1)
    f_before = call(q, guess, out)
    call(garbage, guess, out)
    np.testing.assert_array_equal(call(q, guess, out), f_before)
    assert out[0] == pytest.approx(s_ws, abs=1e-6)
    # premise: the same sequence with the last call's arc length as the start goes wrong here
    shared = np.array([s_ws])
    call(garbage, shared, shared)
    f_shared = call(q, shared, shared)
    assert not np.allclose(f_shared, f_before, rtol=1e-3), "the test no longer exercises a wrong projection"


def test_wheel_forces_match_contact_mbench_a22():
    """The dynamics kernel against CONTACT (exact Kalker theory) on the Manchester benchmark
    A-2.2: MBench S1002 on UIC60 1:40, each wheel pressed to CONTACT's normal force (≈ 10 kN),
    at its lateral displacement 0–10 mm with yaw 0–24 mrad, CONTACT's roll and pitch rate,
    μ = 0.3, V = 2 m/s. The vertical force of every wheel is within 2.5 %, the track-frame
    lateral force within 3 % + 200 N and the longitudinal within 8 % + 300 N of CONTACT's
    (measured over 35 cases: ≤ 2.0 % vertical, ≤ 0.39 and ≤ 0.34 of the lateral and longitudinal
    bands), except within 0.5 mm of a contact-point jump of the zero-roll table at the wheel's shifted
    position, where the rigid table's point and CONTACT's elastic patches differ. The 2.0 % is
    the flange onset (right wheel, y = 6.5 mm, roll 4.4 mrad; 1.3–1.5 % at 7–7.5 mm): the table
    reads the flange point where the roll moved the nominal rolling circle, 0.1 mm short of
    where it moved the flange, and its contact angle is 0.4° steep (67.6° against the exact
    search's 67.2° at that pose). The solved-roll tables before skipped that case as near their
    jump. This covers the flange contact point's lead and creepages (the yaw terms) and the
    creep law in the wheelset's frame."""
    import json

    from conftest import require_reference
    from railwear.contact.profile_io import read_simpack
    from railwear.wagon_model.wheel_rail import R_FLAT, R_FX, R_FVERT

    ref = json.loads(require_reference("contact", "from_ref_out.json").read_text())
    base = require_reference("profiles")
    pk = pack_table(dynamics_table(read_simpack(base / "MBench_S1002_v3.prw"),
                                   read_simpack(base / "MBench_UIC60_v3.prr"), y_max=20 * MM))
    trk, s0, ds = _straight_track()
    par = parameters(mu=0.3, nominal_radius=R0)
    par[P_DAMP] = 0.0
    ct = creep_table(0.28)
    speed = 2.0
    vals = np.zeros((SCRATCH_ROWS, N_TAB_FIELDS))
    zr = np.zeros(SCRATCH_Z)

    def wheel_record(side, y, yaw, roll, z, pitch_rate):
        R = np.ascontiguousarray(np.array([[math.cos(yaw), -math.sin(yaw), 0], [math.sin(yaw), math.cos(yaw), 0],
                                           [0, 0, 1.0]]) @
                                 np.array([[1.0, 0, 0], [0, math.cos(roll), -math.sin(roll)],
                                           [0, math.sin(roll), math.cos(roll)]]))
        rec = np.zeros((2, MAX_CONTACTS, N_REC))
        wheelset_forces(np.array([0.0, y, z]), R, np.array([speed, 0.0, 0.0]), np.array([0.0, pitch_rate, 0.0]),
                        0.0, trk, s0, ds, pk.fields[None], pk.rigid[None], pk.y0, pk.dy, par, ct, np.zeros(9), rec,
                        np.zeros(N_TRACK_FIELDS), vals, zr, np.zeros(6))
        return rec[side]

    # contact-point jumps of the rigid table (tread -> flange, the two-point tread contact)
    jumps = []
    for side in (0, 1):
        wy = np.where(pk.fields[:, side, :, F_VALID] > 0.5, pk.fields[:, side, :, F_WHEEL_Y], np.nan)
        main = np.array([np.nanmax(r) if side == 1 else np.nanmin(r) for r in wy])
        y_nodes = pk.y0 + pk.dy * np.arange(main.size)
        jumps.append(y_nodes[1:][np.abs(np.diff(main)) > 1 * MM])
    checked = 0
    for key, side in (("mbench_a22_left", 0), ("mbench_a22_right", 1)):
        for case in ref[key]["cases"]:
            # CONTACT's (y right, z down) is ours turned by π about x: y, yaw and the pitch rate flip
            y, yaw, pitch_rate = -case["Y_WS"] * MM, -case["YAW_WS"], -case["VPITCH_WS"]
            # where the wheel reads the zero-roll table: shifted by CONTACT's roll
            sgn, roll = (1.0, -1.0)[side], case["ROLL_WS"]
            y_look = y + R0 * math.sin(roll) - sgn * 0.75 * (1 - math.cos(roll))
            if jumps[side].size and np.min(np.abs(jumps[side] - y_look)) < 0.5 * MM:
                continue
            fn = sum(p["FN"] for p in case["patches"])
            _table_lookup(pk.fields, pk.rigid, pk.y0, pk.dy, side, y, vals, zr)
            # at CONTACT's roll (its rigid two-wheel contact; the same sign in both frames), with
            # a height bracket wide enough for the wheel's lift by it (0.75 m lever)
            lo, hi = zr[0] - 0.75 * abs(roll) - 3e-3, zr[0] + 0.75 * abs(roll) + 3e-3
            for _ in range(60):      # the wheel's height for CONTACT's normal force
                z = 0.5 * (lo + hi)
                n = wheel_record(side, y, yaw, roll, z, pitch_rate)[:, R_N].sum()
                lo, hi = (lo, z) if n < fn else (z, hi)
            rec = wheel_record(side, y, yaw, roll, 0.5 * (lo + hi), pitch_rate)
            f_lat, f_x, f_up = rec[:, R_FLAT].sum(), rec[:, R_FX].sum(), rec[:, R_FVERT].sum()
            # forces on the wheel: ours lateral (left) = CONTACT's FY_TR on the rail (right)
            assert f_up == pytest.approx(case["FZ_TR"], rel=0.025), (key, case["case"], y, case["ROLL_WS"])
            assert abs(f_lat - case["FY_TR"]) <= 0.03 * abs(case["FY_TR"]) + 200.0, (key, case["case"], f_lat)
            assert abs(f_x + case["FX_TR"]) <= 0.08 * abs(case["FX_TR"]) + 300.0, (key, case["case"], f_x)
            checked += 1
    assert checked >= 34
