"""Issue 19, the pure parts of long-term wear: the adaptive depth step, the EN 15313 limit
crossings, the wear depth at the reference points, and the wear loop over traffic cycles with a
stand-in for the dynamics (synthetic contact samples)."""
import math

import numpy as np
import pytest

from railwear.contact.profiles import s1002
from railwear.wear.accumulate import WearSettings
from railwear.wear.errors import WearError
from railwear.wear.flange import FlangeLimits, flange_measures
from railwear.wear.limits import (LIMIT_NAMES, first_limit, limit_crossings, limit_margins, limits_reached,
                                  project_limits)
from railwear.wear.loop import Leg, LoopSettings, wear_loop
from railwear.wear.measures import normal_wear_depth, reference_depths, reference_points
from railwear.wear.samples import synthetic_samples
from railwear.wear.step_control import StepControl, next_depth_step, step_change, wear_rate_change
from railwear.wear.update import worn_profile

# ---------------------------------------------------------------------------------------------
# the adaptive step rule (wear.step_control)
# ---------------------------------------------------------------------------------------------
C = StepControl(delta_d_max=5e-5, growth=1.5, tolerance=0.2)
D0 = 1e-5


def test_step_holds_until_a_change_is_known_then_grows_while_it_shrinks():
    assert next_depth_step(D0, math.nan, math.nan, C, D0) == D0                 # step 1: no change yet
    assert next_depth_step(D0, 0.1, math.nan, C, D0) == pytest.approx(1.5e-5)   # step 2: c <= tol
    assert next_depth_step(1.5e-5, 0.08, 0.1, C, D0) == pytest.approx(2.25e-5)  # shrinking: grow
    assert next_depth_step(2.25e-5, 0.12, 0.08, C, D0) == pytest.approx(2.25e-5)  # grew: hold
    assert next_depth_step(4e-5, 0.01, 0.02, C, D0) == pytest.approx(5e-5)      # bounded by delta_d_max


def test_step_shrinks_back_but_not_below_the_first():
    assert next_depth_step(3e-5, 0.5, 0.1, C, D0) == pytest.approx(2e-5)
    assert next_depth_step(1.2e-5, 0.5, 0.1, C, D0) == pytest.approx(D0)


def test_step_stays_within_bounds_for_any_sequence():
    rng = np.random.default_rng(3)
    d, prev = D0, math.nan
    for _ in range(300):
        c = float(rng.uniform(0, 0.4))
        d = next_depth_step(d, c, prev, C, D0)
        prev = c
        assert D0 <= d <= C.delta_d_max * (1 + 1e-12)


def test_rate_change_is_the_relative_l1_change():
    r = np.array([[1.0, 3.0], [0.0, 4.0]])
    assert wear_rate_change(r, r) == 0.0
    assert wear_rate_change(r, r * 1.1) == pytest.approx(0.1)
    assert wear_rate_change(r, np.zeros_like(r)) == pytest.approx(1.0)
    assert math.isnan(wear_rate_change(np.zeros(3), np.ones(3)))
    with pytest.raises(WearError, match="rate"):
        wear_rate_change(np.ones(3), np.ones(4))


def test_the_largest_wheel_measure_sees_one_wheel_whose_wear_moves():
    # 8 wheels with the same steady wear band, except wheel 0 whose band moves by its width
    y = np.linspace(-0.06, 0.06, 1201)
    band = lambda c: np.exp(-((y - c) / 2e-3) ** 2)
    prev = np.stack([band(-0.035)] + [band(0.0)] * 7)
    rate = np.stack([band(-0.033)] + [band(0.0)] * 7)        # moved by half its width
    c_all, c_max = step_change(rate, prev), step_change(rate, prev, "largest_wheel")
    assert c_all == pytest.approx(wear_rate_change(rate, prev))
    assert c_max == pytest.approx(wear_rate_change(rate[0], prev[0])) and c_max > 0.5
    assert c_all == pytest.approx(c_max / 8, rel=1e-6)        # diluted by the 7 steady wheels
    # the all-wheel rule grows the step past this change, the largest-wheel rule shrinks it
    assert c_all < 0.2 < c_max
    assert next_depth_step(1e-5, c_all, math.nan, StepControl(), 1e-5) == pytest.approx(1.5e-5)
    ctl = StepControl(measure="largest_wheel")
    assert next_depth_step(2e-5, c_max, math.nan, ctl, 1e-5) == pytest.approx(2e-5 / 1.5)
    # a wheel without wear is left out; no wear at all is NaN
    rate0 = rate.copy()
    rate0[3] = 0.0
    assert step_change(rate0, prev, "largest_wheel") == pytest.approx(c_max)
    assert math.isnan(step_change(np.zeros_like(rate), prev, "largest_wheel"))
    with pytest.raises(WearError, match="measure"):
        step_change(rate, prev, "mean")
    with pytest.raises(WearError, match="measure"):
        StepControl(measure="largest")


@pytest.mark.parametrize("kw, field", [({"growth": 1.0}, "growth"), ({"delta_d_max": 0.0}, "delta_d_max"),
                                       ({"tolerance": -0.1}, "tolerance"), ({"growth": float("nan")}, "growth")])
def test_bad_step_control(kw, field):
    with pytest.raises(WearError, match=field):
        StepControl(**kw)


# ---------------------------------------------------------------------------------------------
# EN 15313 limit crossings (wear.limits)
# ---------------------------------------------------------------------------------------------
def _history(sd_mm, sh_mm=None, qr_mm=None):
    k = len(sd_mm)
    f = np.zeros((k, 1, 3))
    f[:, 0, 0] = np.asarray(sh_mm if sh_mm is not None else [28.0] * k) * 1e-3
    f[:, 0, 1] = np.asarray(sd_mm) * 1e-3
    f[:, 0, 2] = np.asarray(qr_mm if qr_mm is not None else [10.8] * k) * 1e-3
    return f


def test_crossing_is_interpolated_between_the_two_steps_around_it():
    lim = FlangeLimits(sd_min=0.0324)
    M = np.array([0.0, 100.0, 250.0, 400.0])
    c = limit_crossings(M, _history([32.5, 32.45, 32.35, 32.2]), lim)
    j = LIMIT_NAMES.index("Sd_min")
    # between 100 m (32.45, margin 0.05) and 250 m (32.35, margin -0.05): halfway
    assert c[0, j] == pytest.approx(175.0)
    assert 100.0 < c[0, j] < 250.0
    assert np.isnan(c[0, LIMIT_NAMES.index("Sh_max")])
    first = first_limit(c)
    assert first.limit == "Sd_min" and first.wheel == 0 and first.mileage == pytest.approx(175.0)
    assert first_limit(c, stop_on=("Sh_max",)) is None


def test_crossing_skips_unmeasurable_steps_and_a_new_profile_out_of_limits():
    lim = FlangeLimits(sd_min=0.0324)
    M = np.array([0.0, 100.0, 200.0, 300.0])
    c = limit_crossings(M, _history([32.5, np.nan, 32.45, 32.3]), lim)
    assert c[0, 1] == pytest.approx(200.0 + 0.05 / 0.15 * 100.0)
    c = limit_crossings(M[:2], _history([33.2, 33.3]), FlangeLimits())    # Sd above 33 mm when new
    assert c[0, LIMIT_NAMES.index("Sd_max")] == 0.0


def test_margins_and_reached_follow_the_limit_senses():
    lim = FlangeLimits()
    f = np.array([36.5, 21.0, 6.0]) * 1e-3        # every limit passed
    assert np.all(limit_margins(f, lim)[[0, 1, 3]] < 0) and limit_margins(f, lim)[2] > 0
    assert limits_reached(f, lim).tolist() == [True, True, False, True]
    assert limits_reached(f, lim, stop_on=("Sd_max",)).tolist() == [False] * 4
    new = np.array([28.0, 32.5, 10.79]) * 1e-3
    assert not limits_reached(new, lim).any()
    with pytest.raises(WearError, match="stop_on"):
        limits_reached(new, lim, stop_on=("Sd",))


J_QR = LIMIT_NAMES.index("qR_min")


def test_projection_of_a_linear_trend_is_its_crossing():
    # qR falls 1.1 mm per 1000 km from 10.8 mm: it reaches 6.5 mm at (10.8 - 6.5) / 1.1e-3 km
    M = np.linspace(0.0, 1.0e6, 21)
    p = project_limits(M, _history([32.5] * 21, qr_mm=10.8 - 1.1e-6 * M), FlangeLimits())
    exact = (10.8 - 6.5) / 1.1e-6
    assert p.mileage[0, J_QR] == pytest.approx(exact, rel=1e-9)
    assert p.low[0, J_QR] == pytest.approx(exact, rel=1e-9) and p.high[0, J_QR] == pytest.approx(exact, rel=1e-9)
    assert p.window == pytest.approx((0.5e6, 1.0e6)) and not p.reached.any()
    # Sh and Sd do not move: no projection, and qR is the first limit projected
    assert np.isnan(p.mileage[0, [0, 1, 2]]).all()
    first = first_limit(p.mileage)
    assert first.limit == "qR_min" and first.mileage == pytest.approx(exact, rel=1e-9)


def test_projection_leaves_out_the_run_in():
    # a new profile runs in (qR falls 0.3 mm in the first 200 km), then wears at a steady rate
    M = np.linspace(0.0, 1.0e6, 41)
    qr = 10.8 - 0.3 * (1 - np.exp(-M / 5e4)) - 0.8e-6 * M
    steady = (10.8 - 0.3 - 6.5) / 0.8e-6
    p = project_limits(M, _history([32.5] * 41, qr_mm=qr), FlangeLimits(), window_fraction=0.5)
    assert p.mileage[0, J_QR] == pytest.approx(steady, rel=1e-3)
    # the whole run as the window: the run-in's fast fall makes the projection early
    whole = project_limits(M, _history([32.5] * 41, qr_mm=qr), FlangeLimits(), window_fraction=1.0)
    assert whole.mileage[0, J_QR] < 0.95 * steady            # 9 % early


def test_projection_range_holds_the_trend_of_a_noisy_measure():
    rng = np.random.default_rng(3)
    M = np.linspace(0.0, 2.0e6, 101)
    qr = 10.8 - 1.1e-6 * M + rng.normal(0.0, 0.01, M.size)      # ±0.01 mm scatter per step
    p = project_limits(M, _history([32.5] * 101, qr_mm=qr), FlangeLimits())
    exact = (10.8 - 6.5) / 1.1e-6
    assert p.low[0, J_QR] <= exact <= p.high[0, J_QR]
    assert p.mileage[0, J_QR] == pytest.approx(exact, rel=0.03)


def test_projection_of_a_measure_moving_away_or_reached():
    M = np.linspace(0.0, 1.0e5, 11)
    away = project_limits(M, _history([32.5] * 11, qr_mm=10.8 + 1e-6 * M), FlangeLimits())
    assert np.isnan(away.mileage).all() and first_limit(away.mileage) is None
    lim = FlangeLimits(sd_min=0.0324)
    sd = [32.5, 32.45, 32.35, 32.2]
    reached = project_limits(M[:4], _history(sd), lim)
    j = LIMIT_NAMES.index("Sd_min")
    assert reached.reached[0, j] and reached.mileage[0, j] == pytest.approx(limit_crossings(M[:4], _history(sd), lim)[0, j])
    few = project_limits(M[:3], _history([32.5, 32.48, 32.46]), lim)         # 2 steps in the window
    assert np.isnan(few.mileage[0, j])


def test_measures_figure_says_the_projection_only_for_a_run_short_of_the_limits():
    from railwear.wear.report import plot_measures

    M = np.linspace(0.0, 1.0e6, 21)

    def texts(fig):
        return [t.get_text() for a in fig.axes for t in a.texts]

    fig = plot_measures(M, _history([32.5] * 21, qr_mm=10.8 - 1.1e-6 * M), limits=FlangeLimits(), project=True)
    (text,) = texts(fig)
    assert "qR_min on wheel0 at ≈ 3909 km (3909–3909 km)" in text     # (10.8 - 6.5) mm / 1.1 mm per 1000 km and "extrapolated, not run" in text
    assert fig.axes[2].texts and not fig.axes[0].texts       # in the qR panel
    reached = plot_measures(M, _history([32.5] * 21, qr_mm=10.8 - 5e-6 * M), limits=FlangeLimits(), project=True)
    assert texts(reached) == []                               # qR reached 6.5 mm at 860 km: no projection
    assert texts(plot_measures(M, _history([32.5] * 21, qr_mm=10.8 - 1.1e-6 * M), limits=FlangeLimits())) == []


@pytest.mark.parametrize("kw, field", [({"window_fraction": 0.0}, "window_fraction"),
                                       ({"window_fraction": 1.5}, "window_fraction"),
                                       ({"min_steps": 2}, "min_steps")])
def test_bad_projection_settings(kw, field):
    with pytest.raises(WearError, match=field):
        project_limits(np.linspace(0, 1e5, 11), _history([32.5] * 11), FlangeLimits(), **kw)


# ---------------------------------------------------------------------------------------------
# wear depth at the rolling circle and the flange point (wear.measures)
# ---------------------------------------------------------------------------------------------
def test_normal_depth_of_a_uniform_layer():
    from railwear.wear.depth import ProfileGrid

    new = s1002()
    grid = ProfileGrid.for_profile(new, 1201, -0.065, 0.060)
    worn = worn_profile(new, np.full(grid.n, 2e-5), grid)            # 0.02 mm everywhere, normal
    y_rc, y_sd = reference_points(new)
    assert y_rc == 0.0 and y_sd == pytest.approx(-0.0375, abs=2e-4)   # Sd 32.5 mm from the back
    assert normal_wear_depth(new, worn, y_rc) == pytest.approx(2e-5, rel=2e-3)
    assert normal_wear_depth(new, worn, y_sd) == pytest.approx(2e-5, rel=2e-3)
    assert normal_wear_depth(new, new, y_sd) == 0.0
    d = reference_depths([new, new], [worn, new])
    np.testing.assert_allclose(d, [[2e-5, 2e-5], [0.0, 0.0]], rtol=2e-3, atol=1e-12)
    # a uniform layer thins the flange, less than by its depth: the rolling circle (Sd's height
    # reference) wears down too and the Sd point moves down the flange face
    assert 0.0 < flange_measures(new).sd - flange_measures(worn).sd < 2e-5


# ---------------------------------------------------------------------------------------------
# the loop over traffic cycles (synthetic samples: the wear rate does not depend on the profile)
# ---------------------------------------------------------------------------------------------
def _simulate(calls=None):
    smp = {"forward": synthetic_samples(300, seed=4, speed=12.0, dt=1e-3),
           "reverse": synthetic_samples(300, seed=7, speed=12.0, dt=1e-3)}

    def simulate(profiles, leg):
        if calls is not None:
            calls.append(leg.label)
        s = smp[leg.direction]
        return s, float(np.sum(s.speed * s.dt)), None

    return simulate


WS = WearSettings(cells=(12, 12))


def test_a_cycle_runs_every_leg_once_per_step_and_keeps_their_mix():
    calls = []
    legs = (Leg("reverse", "laden"), Leg("forward", "tare"))
    res = wear_loop(_simulate(calls), [s1002()] * 8, LoopSettings(mileage=1e9, delta_d=2e-8, legs=legs,
                                                                  max_iterations=3), WS)
    assert calls == ["reverse laden", "forward tare"] * 3
    it = res.iterations[0]
    assert it.direction == "reverse+forward" and it.load == "laden+tare"
    assert it.leg_distance.shape == (2,) and it.simulated_distance == pytest.approx(it.leg_distance.sum())
    assert res.stop_reason == "max_steps"
    # the step's wear is the legs' summed wear scaled to the peak: one scale for both legs
    one = wear_loop(_simulate(), [s1002()] * 8, LoopSettings(mileage=1e9, delta_d=2e-8, legs=legs[:1],
                                                             max_iterations=1), WS)
    assert one.iterations[0].delta_d == pytest.approx(2e-8)
    assert it.step_distance > 0 and it.delta_d == pytest.approx(2e-8)


def test_steps_end_at_the_chosen_mileages_and_the_target():
    sim = _simulate()
    first = wear_loop(sim, [s1002()] * 8, LoopSettings(mileage=1e9, delta_d=2e-8, max_iterations=1), WS)
    step = first.iterations[0].step_distance
    stops = (1.5 * step, 2.2 * step)
    res = wear_loop(sim, [s1002()] * 8, LoopSettings(mileage=3.0 * step, delta_d=2e-8, stops=stops), WS)
    m = [it.mileage for it in res.iterations]
    assert m == pytest.approx([step, 1.5 * step, 2.2 * step, 3.0 * step])
    assert res.stop_reason == "mileage"


def test_adaptive_step_grows_on_a_steady_wear_distribution_and_gives_the_same_wear(tmp_path):
    """With samples that do not change, the wear-rate distribution is steady (c = 0 up to the
    profile's effect on the mapping), so the step grows to its maximum; and the wear after a
    given mileage is that of the fixed step."""
    sim = _simulate()
    d0 = 2e-8
    ctl = StepControl(delta_d_max=8 * d0, growth=2.0, tolerance=0.2)
    fixed = wear_loop(sim, [s1002()] * 8, LoopSettings(mileage=1e9, delta_d=d0, max_iterations=8), WS)
    target = fixed.mileage
    ad = wear_loop(sim, [s1002()] * 8, LoopSettings(mileage=target, delta_d=d0, step_control=ctl), WS)
    peaks = [it.delta_d for it in ad.iterations]
    assert peaks[:4] == pytest.approx([d0, d0, 2 * d0, 4 * d0])
    assert max(peaks) <= 8 * d0 * (1 + 1e-9) and len(ad.iterations) < len(fixed.iterations)
    assert math.isnan(ad.iterations[0].change) and ad.iterations[2].change < 0.05
    assert ad.mileage == pytest.approx(target)
    np.testing.assert_allclose(ad.iterations[-1].profiles_dr, fixed.iterations[-1].profiles_dr, atol=1e-10)
    # the fixed run reached no limit: the run summary reports the one projected from its trend
    from railwear.cases.results import ResultSummary

    assert not np.isfinite(fixed.limit_crossings()).any()
    p, first = fixed.projected_limits()
    np.testing.assert_array_equal(p.mileage, project_limits(fixed.mileages, fixed.flange_history, fixed.limits).mileage)
    assert first is not None and first.mileage > fixed.mileage
    summary = ResultSummary(status="complete", reason="", case_name="c", total_wear_area_mm2=0.0, wear_area_mm2={},
                            mileage_km=fixed.mileage / 1e3, wall_time_s=1.0, result_file="c.h5", n_iterations=8)
    summary.add_longterm(fixed, until="reprofile")
    assert summary.projected_km == pytest.approx(first.mileage / 1e3) and summary.projected_limit == first.limit
    text = "\n".join(summary.lines())
    assert "none of the stop_on EN 15313 limits reached" in text and "an extrapolation" in text
    assert summary.as_dict()["projected_km"] == pytest.approx(first.mileage / 1e3)
    # the summary of the result file (railwear show, a resumed sweep) gives the same projection
    from railwear.cases.results import read_summary, write_result

    path = write_result(tmp_path / "c.h5", case_name="c", case_toml="", status="complete", loop=fixed,
                        longterm={"until": "reprofile", "mileage_target_m": 1e9})
    from_file = read_summary(path)
    assert from_file.projected_km == pytest.approx(summary.projected_km, rel=1e-12)
    assert (from_file.projected_limit, from_file.projected_wheel) == (summary.projected_limit, summary.projected_wheel)
    # each wheel's own distribution is steady too: the largest-wheel measure grows the same way
    ctl_w = StepControl(delta_d_max=8 * d0, growth=2.0, tolerance=0.2, measure="largest_wheel")
    adw = wear_loop(sim, [s1002()] * 8, LoopSettings(mileage=target, delta_d=d0, step_control=ctl_w), WS)
    assert [it.delta_d for it in adw.iterations] == pytest.approx(peaks)
    assert all(a.change <= b.change + 1e-12 for a, b in zip(ad.iterations[1:], adw.iterations[1:]))


def test_stop_at_the_first_limit_and_the_crossing_lies_between_its_steps():
    sim = _simulate()
    new = flange_measures(s1002())
    wear_probe = wear_loop(sim, [s1002()] * 8, LoopSettings(mileage=1e9, delta_d=2e-6, max_iterations=1), WS)
    sh1 = np.nanmax(wear_probe.iterations[0].flange[:, 0])        # Sh grows as the tread wears
    lim = FlangeLimits(sh_max=new.sh + 2.5 * (sh1 - new.sh))
    res = wear_loop(sim, [s1002()] * 8, LoopSettings(mileage=1e9, delta_d=2e-6, limits=lim, stop_at_limit=True,
                                                     stop_on=("Sh_max",)), WS)
    assert res.stop_reason == "limit" and len(res.iterations) == 3
    c = res.limit_crossings()
    first = first_limit(c, ("Sh_max",))
    M = res.mileages
    assert M[-2] < first.mileage <= M[-1]
    # a step that reaches the limit and the mileage cap at once stopped at the limit
    capped = wear_loop(sim, [s1002()] * 8, LoopSettings(mileage=M[-1], delta_d=2e-6, limits=lim, stop_at_limit=True,
                                                        stop_on=("Sh_max",)), WS)
    assert len(capped.iterations) == 3 and capped.mileage == pytest.approx(M[-1]) and capped.stop_reason == "limit"


def test_resumed_loop_gives_the_same_steps():
    sim = _simulate()
    ctl = StepControl(delta_d_max=8e-8, growth=1.5, tolerance=0.2)
    st = LoopSettings(mileage=1e9, delta_d=2e-8, step_control=ctl, max_iterations=5,
                      legs=(Leg("forward"), Leg("reverse")))
    whole = wear_loop(sim, [s1002()] * 8, st, WS)
    seen = []

    def stop_after_two(res):
        seen.append((list(res.iterations), res.profiles, res.state))
        if len(res.iterations) == 2:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        wear_loop(sim, [s1002()] * 8, st, WS, on_iteration=stop_after_two)
    its, profiles, state = seen[-1]
    rest = wear_loop(sim, [s1002()] * 8, st, WS, resume=(its, profiles, state))
    assert rest.resumed_from == 2 and len(rest.iterations) == 5
    for a, b in zip(whole.iterations, rest.iterations):
        assert a.mileage == b.mileage and a.delta_d == b.delta_d
        np.testing.assert_array_equal(a.profiles_dr, b.profiles_dr)


def test_bad_loop_settings():
    with pytest.raises(WearError, match="legs"):
        LoopSettings(mileage=1.0, legs=("forward",), round_trip=True)
    with pytest.raises(WearError, match="direction"):
        Leg("backwards")
    with pytest.raises(WearError, match="stop_on"):
        LoopSettings(mileage=1.0, stop_on=("Sd",))
    with pytest.raises(WearError, match="stops"):
        LoopSettings(mileage=1.0, stops=(-5.0,))


def test_summary_lists_a_limit_reached_that_is_not_in_stop_on():
    """stop_on = qR_min only, Sd_max reached: the summary says none of stop_on was reached and
    still names the one limit that was."""
    from railwear.cases.results import ResultSummary

    s = ResultSummary(status="complete", reason="", case_name="c", total_wear_area_mm2=0.0, wear_area_mm2={},
                      mileage_km=500.0, wall_time_s=1.0, result_file="c.h5", n_iterations=8, until="reprofile",
                      limit_km={"Sh_max": math.nan, "Sd_min": math.nan, "Sd_max": 312.5, "qR_min": math.nan})
    text = "\n".join(s.lines())
    assert "none of the stop_on EN 15313 limits reached within 500.0 km" in text
    assert "limits reached [km]  Sd_max 312.5" in text
