"""Rigid wheelset–track contact geometry: placement, symmetry, multi-point contact, CONTACT A-2.2."""
import json
import math
import time

import numpy as np
import pytest

from conftest import require_reference
from railwear.contact.errors import ContactError
from railwear.contact.geometry import LEFT, RIGHT, WheelsetTrack, gauge_widening
from railwear.contact.profile_io import read_simpack
from railwear.contact.profiles import MM, rail_60e1, s1002, s1002_scaled


@pytest.fixture(scope="module")
def track():
    return WheelsetTrack(s1002(), rail_60e1("1/40"))


@pytest.fixture(scope="module")
def table(track):
    return track.table()


def test_rail_placement_matches_contact(track):
    # brief §1.2 / §13: right rail crown top at |Y| = 760.5 mm (CONTACT MBench: 760.53)
    assert track.rail_crown_track_y(LEFT) == pytest.approx(0.76053, abs=0.02 * MM)
    assert track.rail_crown_track_y(RIGHT) == pytest.approx(-0.76053, abs=0.02 * MM)


def test_gauge_widening_paper_eq1():
    np.testing.assert_allclose(gauge_widening([100.0, 200.0, -300.0, np.inf, 0.0]),
                               [0.020, 0.010, 0.02 / 3, 0.0, 0.0])
    wt = WheelsetTrack(s1002(), rail_60e1(), curve_radius=100.0)
    assert wt.gauge == pytest.approx(1.455)


def test_centred_wheelset_contact_field_side_of_datum(track):
    st = track.contact(0.0)
    for side in (LEFT, RIGHT):
        p = min(st.contacts[side], key=lambda q: q.gap)
        assert 2.0 * MM < p.wheel_y < 4.0 * MM   # brief §2.1: ≈ +3 mm
    assert st.roll == pytest.approx(0.0, abs=1e-12)
    assert st.rolling_radius_difference == pytest.approx(0.0, abs=1e-12)


def test_left_right_mirror_symmetry(track, table):
    y = table.y
    dr = table.rolling_radius_difference()
    np.testing.assert_allclose(dr, -dr[::-1], atol=1e-9)          # Δr(−y) = −Δr(y)
    np.testing.assert_allclose(table.roll, -table.roll[::-1], atol=1e-9)
    pl = table.primary("wheel_y")
    np.testing.assert_allclose(pl[:, LEFT], pl[::-1, RIGHT], atol=1e-6)
    assert np.all(dr[y > 0.2 * MM] > 0)                            # stable pair


def test_flange_root_and_flange_contact_onsets(table):
    # brief §2.1: flange-root contact from y ≈ 4.85 mm, true flange (s < −40 mm) at ≈ 7 mm
    wy = table.primary("wheel_y")[:, LEFT]
    y = table.y
    root = y[(y > 0) & (wy < -25 * MM)].min()
    flange = y[(y > 0) & (wy < -40 * MM)].min()
    assert root == pytest.approx(4.85 * MM, abs=0.15 * MM)
    assert 6.0 * MM < flange < 7.1 * MM
    dr_at_7 = table.interpolate("rolling_radius", 7.0 * MM)
    assert 17 * MM < table.rolling_radius_difference()[np.argmin(abs(y - 7 * MM))] < 21 * MM
    assert dr_at_7.shape == (2, 3)


def test_scaled_profile_flange_root_onset_earlier():
    t = WheelsetTrack(s1002_scaled(1.03), rail_60e1("1/40")).table(0.0, 8 * MM)
    wy = t.primary("wheel_y")[:, LEFT]
    root = t.y[wy < -25 * MM].min()
    assert root == pytest.approx(4.50 * MM, abs=0.15 * MM)    # brief §2.1: S1002A103 4.50 mm


def test_two_point_contact_reported(track):
    # at the flange-root onset the tread point stays within the 0.1 mm gap tolerance
    counts = [len(track.contact(y * MM).contacts[LEFT]) for y in np.arange(4.6, 5.1, 0.02)]
    assert max(counts) >= 2
    y2 = np.arange(4.6, 5.1, 0.02)[int(np.argmax(counts))]
    left = track.contact(y2 * MM).contacts[LEFT]
    assert len(left) >= 2
    assert left[0].wheel_y > left[-1].wheel_y                   # field side first
    assert min(p.gap for p in left) == pytest.approx(0.0, abs=1e-9)
    assert all(-1e-9 <= p.gap <= 0.1 * MM + 1e-9 for p in left)


def test_contact_properties_are_physical(table):
    A = table.primary("curvature_A")
    r = table.primary("rolling_radius")
    np.testing.assert_allclose(A, 0.5 * np.cos(table.primary("contact_angle")) / r)
    assert np.all(np.abs(table.primary("contact_angle")) < np.radians(72))
    assert np.all(table.n_contacts >= 1)


def test_different_wheels_left_right():
    worn = s1002_scaled(0.95)
    t = WheelsetTrack(s1002(), rail_60e1(), right_wheel=worn).table(-3 * MM, 3 * MM)
    dr = t.rolling_radius_difference()
    assert not np.allclose(dr, -dr[::-1], atol=1e-6)


def test_table_building_time_one_profile_pair():
    wt = WheelsetTrack(s1002_scaled(1.02), rail_60e1("1/40"))
    wt.table(0, 1 * MM)  # compile
    t0 = time.perf_counter()
    tb = wt.table()
    elapsed = time.perf_counter() - t0
    assert tb.y.size == 601 and tb.step == pytest.approx(0.05 * MM)
    assert elapsed < 3.0   # issue goal ≤ 1 s on one core (benchmarks/bench_geometry.py); CI slack


@pytest.mark.parametrize("kwargs", [dict(gauge=1.0), dict(gauge=float("nan")), dict(flange_back=2.0)])
def test_bad_setup(kwargs):
    with pytest.raises(ContactError):
        WheelsetTrack(s1002(), rail_60e1(), **kwargs)


def test_no_contact_beyond_rail(track):
    with pytest.raises(ContactError, match="no rigid contact"):
        track.contact(200 * MM)
    with pytest.raises(ContactError, match="finite"):
        track.contact(float("nan"))
    with pytest.raises(ContactError, match="outside the table range"):
        track.table(-5 * MM, 5 * MM).interpolate("roll", 6 * MM)


def _jumps(table):
    wy = table.primary("wheel_y")
    jump = np.any(np.abs(np.diff(wy, axis=0)) > 1.0 * MM, axis=1)
    return 0.5 * (table.y[:-1] + table.y[1:])[jump]


@pytest.mark.parametrize("side,key", [(LEFT, "mbench_a22_left"), (RIGHT, "mbench_a22_right")])
def test_manchester_a22_contact_positions(side, key):
    """CONTACT's MBench A-2.2 (elastic, 10 kN): positions within 0.5 mm away from the contact jumps,
    rolling radii within 0.05 mm on the tread (|δ| < 0.3 rad). On the flange (slopes up to 2.7)
    the elastic contact of CONTACT sits 0.02–0.08 mm from the rigid point, i.e. up to 0.15 mm in
    radius; there the radius is checked as consistent with the position (0.5 mm × slope)."""
    ref = json.loads(require_reference("contact", "from_ref_out.json").read_text())[key]["cases"]
    base = require_reference("profiles")
    wt = WheelsetTrack(read_simpack(base / "MBench_S1002_v3.prw"), read_simpack(base / "MBench_UIC60_v3.prr"))
    jumps = _jumps(wt.table(-11 * MM, 11 * MM, 0.02 * MM))
    checked = 0
    for case in ref:
        y = -case["Y_WS"] * MM            # CONTACT: y to the right; ours: to the left
        if np.min(np.abs(jumps - y)) < 0.5 * MM:
            continue
        p_ref = case["patches"][0]
        s_ref = (-p_ref["YCP_W"] if side == LEFT else p_ref["YCP_W"]) * MM
        st = wt.contact(y)
        p = min(st.contacts[side], key=lambda q: q.gap)
        assert st.roll == pytest.approx(case["ROLL_WS"], abs=0.02 * abs(case["ROLL_WS"]) + 1e-5)
        assert p.wheel_y == pytest.approx(s_ref, abs=0.5 * MM)
        r_ref = wt.r0 + float(wt.wheels[side].dr_at(s_ref))
        tol_r = 0.05 * MM if abs(p.contact_angle) < 0.3 else 0.2 * MM
        assert p.rolling_radius == pytest.approx(r_ref, abs=tol_r)
        assert abs(p.contact_angle_track) == pytest.approx(abs(p_ref["DELTCP_TR"]), abs=0.02)
        # the yawed wheel's contact point lead, relative to the wheel's centre plane: CONTACT's
        # XCP(TR) less the yaw's shift of the wheel, -y·sin ψ (x is common to both frames; its
        # (y right, z down) is ours turned by π about x, so our yaw is -YAW_WS). The flange
        # point of the right wheel at 8 mm, 19 mrad leads by 12.9 mm
        yaw = -case["YAW_WS"]
        lead_ref = (p_ref["XCP_TR"] + p_ref["YCP_TR"] * math.sin(case["YAW_WS"])) * MM
        q = min(wt.contact(y, yaw=yaw).contacts[side], key=lambda q: q.gap)
        assert q.x_shift == pytest.approx(lead_ref, rel=0.1, abs=0.3 * MM)
        checked += 1
    assert checked >= 14
