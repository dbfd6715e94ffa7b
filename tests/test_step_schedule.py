"""The step schedule (``[solver] long_step_s``, :mod:`wagon_model.step_schedule`): a longer time
step on straight and gently curved track, the base step in and near the sharp curves."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from railwear.cases.config import load_case
from railwear.cases.line import load_line
from railwear.cases.run import rail_source, wagon, wheel_profiles
from railwear.errors import RailwearError
from railwear.wagon_model.errors import SimulationError
from railwear.wagon_model.route import build_route
from railwear.wagon_model.simulate import simulate_stretch
from railwear.wagon_model.step_schedule import MARGIN, step_zones

EXAMPLES = Path(__file__).resolve().parents[1] / "railwear" / "examples"


def _track(pieces, ds=0.5):
    """(s, curvature) of consecutive constant-curvature pieces [(length m, radius m or None)]."""
    s, k, s0 = [], [], 0.0
    for length, radius in pieces:
        x = np.arange(s0, s0 + length, ds)
        s.append(x)
        k.append(np.full(x.size, 0.0 if radius is None else 1.0 / radius))
        s0 += length
    return np.concatenate(s), np.concatenate(k)


def test_the_sharp_curve_and_its_margin_keep_the_base_step():
    s, k = _track([(500, None), (200, -200.0), (500, None)])
    zones = step_zones(s, k, 10.0, 1190.0, 0.005, 0.01, 400.0)
    assert [h for *_, h in zones] == [0.01, 0.005, 0.01]
    (a0, b0, _), (a1, b1, _), (a2, b2, _) = zones
    # contiguous, covering the stretch
    assert a0 == 10.0 and b0 == a1 and b1 == a2 and b2 == 1190.0
    # the curve (500-700 m) and MARGIN either side at the base step, to the sample spacing
    assert b0 == pytest.approx(500.0 - MARGIN, abs=1.0) and b1 == pytest.approx(700.0 + MARGIN, abs=1.0)


def test_a_wide_curve_runs_at_the_long_step_and_short_gaps_do_not():
    s, k = _track([(300, None), (300, 600.0), (300, None)])
    assert [h for *_, h in step_zones(s, k, 5.0, 895.0, 0.005, 0.01, 400.0)] == [0.01]
    # 120 m of straight between two sharp curves: less than MIN_LENGTH once the margins are off
    s, k = _track([(200, 250.0), (120, None), (200, -250.0)])
    assert [h for *_, h in step_zones(s, k, 5.0, 515.0, 0.005, 0.01, 400.0)] == [0.005]


def test_without_a_long_step_one_zone_and_bad_radius_is_refused():
    s, k = _track([(300, None)])
    assert step_zones(s, k, 5.0, 295.0, 0.005, None, 400.0) == [(5.0, 295.0, 0.005)]
    with pytest.raises(SimulationError, match="long_step_min_radius"):
        step_zones(s, k, 5.0, 295.0, 0.005, 0.01, 0.0)


@pytest.mark.parametrize("solver, reason", [
    ("long_step_s = 0.004", "long_step_s: must be >= step_s"),
    ("long_step_s = 0.05", "long_step_s"),
    ("long_step_s = 0.01\nlong_step_min_radius_m = -1", "long_step_min_radius_m"),
])
def test_bad_step_schedule_is_a_one_line_error(tmp_path, solver, reason):
    p = tmp_path / "c.toml"
    p.write_text(f'[vehicle]\nload = "laden"\n[line]\nfile = "{(EXAMPLES / "curve_r300.csv").as_posix()}"\n'
                 f'[solver]\n{solver}\n')
    with pytest.raises(RailwearError, match=reason) as info:
        load_case(p)
    assert "\n" not in str(info.value)


def test_a_scheduled_pass_runs_the_straight_at_the_long_step_and_matches_the_base_step(tmp_path):
    """curve_r300.csv: straight 100 m, clothoid 80 m, R 300 m arc; laden, rigid track, 51 km/h.
    With long_step 10 ms and R_min 400 m the pass runs at 10 ms to ≈ 130 m (the clothoid
    reaches R 400 m at 160 m, less the margin) and at 5 ms from there; in the arc the leading
    wheelset's guiding force then agrees with the 5 ms pass."""
    p = tmp_path / "c.toml"
    p.write_text(f'[vehicle]\nload = "laden"\n[line]\nfile = "{(EXAMPLES / "curve_r300.csv").as_posix()}"\n'
                 '[track]\nirregularity = "none"\nmodel = "rigid"\n')
    case = load_case(p)
    line = load_line(case.line.file, v_stop_kmh=case.line.v_stop * 3.6)
    route = build_route(line, (0.0, 260.0))

    def run(long_step):
        return simulate_stretch(wheel_profiles(case), rail_source(case), route.forward, route.speed_forward,
                                wagon(case), mu=case.contact.mu, step=0.005, long_step=long_step,
                                long_step_min_radius=400.0, gauge=case.track.gauge,
                                flange_back=case.track.flange_back, record="samples")

    base, sched = run(None), run(0.01)
    assert [h for *_, h in base.parts] == [0.005]
    assert [h for *_, h in sched.parts] == [0.01, 0.005]
    assert sched.parts[0][1] == pytest.approx(160.0 - MARGIN, abs=1.0)
    assert sched.parts[1][0] == sched.parts[0][1] and not sched.retried
    # the samples run on across the switch, in order, at the same spacing
    s = sched.result.s
    assert np.all(np.diff(s) > 0) and np.diff(s).max() < 2.5 * np.median(np.diff(s))

    def guiding(r):          # ws 1 lateral force sum over the last 40 m (in the arc) [N]
        m = r.result.s > r.result.s[-1] - 40.0
        y = np.sum(r.result.wheel_forces[m, 0:2, 0], axis=1)
        return float(np.mean(y))

    assert abs(guiding(base)) > 5e3          # the premise: flange-guided in the arc
    assert guiding(sched) == pytest.approx(guiding(base), rel=0.02)
