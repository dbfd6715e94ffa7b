"""The empty wagon's EN 14363 running behaviour against the paper's numbers (§5.2, Table 5; brief
§10.2): independent checks of the whole dynamics model, not calibrations, except the S1002
critical speed, which is the one calibration reference (issue 13)."""
from __future__ import annotations

from pathlib import Path

import pytest

from railwear.cases.checks import read_hdf5, restart_speed_kmh, run_stability, run_track_shift, write_hdf5
from railwear.cases.config import load_case

EXAMPLES = Path(__file__).resolve().parents[1] / "railwear" / "examples"
#: paper: S1002 tare ΣY_rms at 110 km/h [kN]; S1002 critical speed [km/h]
PAPER_SUM_Y_110_KN = 8.42
PAPER_CRITICAL_SPEED_KMH = 91.0


@pytest.fixture(scope="module")
def s1002_tare():
    return load_case(EXAMPLES / "check_s1002.toml")


def test_track_shift_at_110_kmh_within_twice_the_paper(s1002_tare):
    """ΣY band-passed f0 ± 2 Hz, sliding 100 m rms, ERRI 'low' seed 1: within a factor 2 of the
    paper's 8.42 kN (measured 14.3 kN; 27.9 kN without the band-pass), and the hunting frequency
    f0 lies where the deceleration run finds it (2.7–3.5 Hz)."""
    r = run_track_shift(s1002_tare, speeds_kmh=(110.0,))
    v = r.values["track_shift_rms_kN"]["110"]
    assert PAPER_SUM_Y_110_KN / 2 < v < 2 * PAPER_SUM_Y_110_KN, v
    assert 2.5 < r.values["instability_frequency_hz"]["110"] < 3.8
    assert r.values["track_shift_rms_unfiltered_kN"]["110"] > v


def test_critical_speed_in_the_issue_range(s1002_tare):
    """Deceleration method, S1002 tare on 60E1 1:40: 75–110 km/h (paper 91 km/h; measured 86.1)."""
    r = run_stability(s1002_tare)
    vc = r.values["critical_speed_kmh"]
    assert vc is not None and 75.0 <= vc <= 110.0, vc
    assert abs(vc - PAPER_CRITICAL_SPEED_KMH) < 10.0


def test_restart_speed_of_a_derailed_deceleration_run():
    """The next start is 10 km/h below the lower of the start speed and the speed of failure,
    and there is none when too little speed range would be left above v_end."""
    assert restart_speed_kmh(110.0, 110.0, 30.0, 10.0) == 100.0
    assert restart_speed_kmh(110.0, 95.0, 30.0, 10.0) == 85.0        # failed while decelerating
    assert restart_speed_kmh(50.0, 50.0, 30.0, 10.0) is None          # 40 km/h: ≤ v_end + step
    assert restart_speed_kmh(110.0, None, 30.0, 10.0) is None


def test_a_stability_check_that_derails_starts_again_lower(s1002_tare, tmp_path):
    """A wheel-lift limit of 0.5 mm makes every start derail within 0.02 s (the 7 mm offset puts
    the leading wheelset on its flange): the check starts again at 100 and 90 km/h, lists the
    two failed starts, then fails with no critical speed; with max_restarts = 0 it fails at once."""
    case = s1002_tare.with_overrides({"solver.lift_limit_mm": 0.5})
    kw = {"v_start_kmh": 110.0, "v_end_kmh": 60.0, "deceleration": 2.0, "hold": 20.0}
    r = run_stability(case, **kw)
    v = r.values
    assert v["status"] == "failed" and v["critical_speed_kmh"] is None
    assert [x["v_start_kmh"] for x in v["restarts"]] == [110.0, 100.0] and v["v_start_kmh"] == 90.0
    assert all("DerailmentError" in x["message"] for x in v["restarts"])
    assert any("restarted 2×" in n for n in r.notes)
    write_hdf5(tmp_path / "check.h5", case, [r])                       # the restarts in the check file
    back = read_hdf5(tmp_path / "check.h5")["stability"]["values"]["restarts"]
    assert [x["v_start_kmh"] for x in back] == [110.0, 100.0]
    r0 = run_stability(case, max_restarts=0, **kw)
    assert r0.values["restarts"] == [] and r0.values["v_start_kmh"] == 110.0
    with pytest.raises(ValueError, match="max_restarts"):
        run_stability(case, max_restarts=-1, **kw)
