"""The wear loop's step control with a stand-in for the dynamics (synthetic contact samples)."""
import numpy as np
import pytest

from railwear.contact.profiles import s1002
from railwear.wear.accumulate import WearSettings
from railwear.wear.errors import WearError
from railwear.wear.loop import LoopSettings, wear_loop
from railwear.wear.samples import synthetic_samples


def _simulate_factory(n=400, calls=None):
    samples = synthetic_samples(n, seed=4, speed=12.0, dt=1e-3)
    distance = float(np.sum(samples.speed * samples.dt))

    def simulate(profiles, leg):
        if calls is not None:
            calls.append(leg.direction)
        return samples, distance, None

    return simulate, distance


@pytest.fixture(scope="module")
def settings():
    return WearSettings(cells=(20, 20))


def test_steps_reach_the_mileage_exactly_with_bounded_depth(settings):
    simulate, distance = _simulate_factory()
    step = 2e-8
    first = wear_loop(simulate, [s1002()] * 8, LoopSettings(mileage=1e9, delta_d=step, max_iterations=1), settings)
    target = 3.5 * first.iterations[0].step_distance      # three full steps and a partial one
    res = wear_loop(simulate, [s1002()] * 8, LoopSettings(mileage=target, delta_d=step), settings)
    assert len(res.iterations) == 4
    assert res.mileage == pytest.approx(target, rel=1e-9)
    peaks = [it.depth.max() for it in res.iterations]
    assert max(peaks) <= step * (1 + 1e-9)                 # no step removes more than Δd
    assert all(p == pytest.approx(step) for p in peaks[:-1])  # all but the last are full steps
    assert peaks[-1] == pytest.approx(0.5 * step, rel=0.05)
    # wear accumulates: the final profile lies below the original by the summed depth
    assert np.all(res.iterations[-1].profiles_dr <= res.initial_dr + 1e-12)
    assert res.area.sum() > 0


def test_round_trip_alternates_direction(settings):
    calls = []
    simulate, distance = _simulate_factory(calls=calls)
    wear_loop(simulate, [s1002()] * 8, LoopSettings(mileage=1e9, delta_d=2e-8, round_trip=True,
                                                    max_iterations=4), settings)
    assert calls[:4] == ["forward", "reverse", "forward", "reverse"]


def test_bad_settings():
    with pytest.raises(WearError, match="mileage"):
        LoopSettings(mileage=-1.0)
    with pytest.raises(WearError, match="delta_d"):
        LoopSettings(mileage=1.0, delta_d=0.0)
    simulate, _ = _simulate_factory()
    with pytest.raises(WearError, match="8 wheel profiles"):
        wear_loop(simulate, [s1002()] * 4, LoopSettings(mileage=1.0))


def test_a_step_cut_short_builds_its_profiles_once_at_the_depth_applied(settings):
    """A large Δd whose step is cut short (here by a stop at a chosen mileage) is checked at the
    depth it applies, not at the full Δd: with a guard of 60 1/m, 0.4 mm of this wear is jagged
    (the curvature guard of worn_profile: it changes the surface curvature by about 107 1/m),
    0.1 mm of it (28 1/m) is not."""
    simulate, _ = _simulate_factory()
    dd, guard = 4e-4, 60.0
    with pytest.raises(WearError, match="jagged"):
        wear_loop(simulate, [s1002()] * 8, LoopSettings(mileage=1e12, delta_d=dd, max_iterations=1,
                                                        max_curvature_change=guard), settings)
    one = wear_loop(simulate, [s1002()] * 8, LoopSettings(mileage=1e12, delta_d=1e-4, max_iterations=1,
                                                          max_curvature_change=guard), settings)
    stop = one.iterations[0].step_distance
    res = wear_loop(simulate, [s1002()] * 8, LoopSettings(mileage=1e12, delta_d=dd, max_iterations=1,
                                                          stops=(stop,), max_curvature_change=guard), settings)
    assert res.mileage == pytest.approx(stop, rel=1e-12)
    assert res.iterations[0].depth.max() == pytest.approx(1e-4, rel=1e-9)
    np.testing.assert_allclose(res.iterations[0].profiles_dr, one.iterations[0].profiles_dr, rtol=0, atol=1e-15)


def test_the_update_that_ends_the_run_is_not_held_to_the_curvature_guard(settings):
    """The curvature guard protects the next dynamics pass; the update that reaches the run's
    mileage is not run again, so it is applied as the smoothed wear gives it (one pass per trip,
    the study's case), while the same layer before the end still stops the run."""
    simulate, _ = _simulate_factory()
    dd, guard = 4e-4, 60.0          # 0.4 mm of this wear changes the curvature by about 107 1/m
    probe = wear_loop(simulate, [s1002()] * 8, LoopSettings(mileage=1e12, delta_d=1e-4, max_iterations=1), settings)
    d_full = 4.0 * probe.iterations[0].step_distance          # the mileage of one 0.4 mm step
    with pytest.raises(WearError, match="jagged"):               # not the last: 2 steps
        wear_loop(simulate, [s1002()] * 8, LoopSettings(mileage=2.0 * d_full, delta_d=dd,
                                                        max_curvature_change=guard), settings)
    res = wear_loop(simulate, [s1002()] * 8, LoopSettings(mileage=0.999 * d_full, delta_d=dd,
                                                          max_curvature_change=guard), settings)
    assert len(res.iterations) == 1 and res.stop_reason == "mileage"
    assert res.iterations[0].depth.max() == pytest.approx(0.999 * dd, rel=1e-9)
    # the wear is the pass's, scaled to the mileage: 0.999 x 4 x the 0.1 mm step's area
    np.testing.assert_allclose(res.iterations[0].area, 3.996 * probe.iterations[0].area, rtol=1e-9)
