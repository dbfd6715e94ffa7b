"""One pass on several cores (wagon_model.chunks): chunk plan, sample merge, forked workers."""
from __future__ import annotations

import numpy as np
import pytest

from railwear.wagon_model.chunks import (Chunk, fork_available, keep_samples, merge_samples, plan_chunks,
                                         run_chunks)
from railwear.wagon_model.errors import DerailmentError, SimulationError


def _line(n=8001, ds=1.0):
    s = np.arange(n) * ds
    kappa = np.zeros(n)
    kappa[(s > 1850) & (s < 2150)] = 1 / 300.0     # a curve across the even split at 2005 m
    kappa[(s > 5000) & (s < 5200)] = -1 / 500.0
    return s, kappa


def test_plan_covers_the_stretch_and_moves_boundaries_to_straight_track():
    s, kappa = _line()
    ch = plan_chunks(s, kappa, 10.0, 7990.0, 4, lead_in=100.0)
    assert len(ch) == 4 and ch[0].keep_from == 10.0 and ch[-1].keep_to == 7990.0
    for a, b in zip(ch[:-1], ch[1:]):
        assert a.keep_to == b.keep_from                       # no gap, no overlap
        assert b.run_from == pytest.approx(b.keep_from - 100.0)
        # the boundary and the whole lead-in lie on straight track
        lead = (s >= b.run_from) & (s <= b.keep_from)
        assert np.all(kappa[lead] == 0.0)
    # the split at 2005 m (inside the curve) moved out of it, within the reach
    assert not (1850 < ch[1].keep_from < 2250) and abs(ch[1].keep_from - 2005.0) <= 300.0
    # a curve longer than the reach keeps the even split (the lead-in then starts in the curve)
    kappa[(s > 1500) & (s < 2600)] = 1 / 300.0
    assert plan_chunks(s, kappa, 10.0, 7990.0, 4, lead_in=100.0)[1].keep_from == pytest.approx(2005.0)


def test_plan_makes_fewer_chunks_on_short_stretches_and_checks_input():
    s, kappa = _line(1001)
    assert len(plan_chunks(s, kappa, 0.0, 300.0, 8, lead_in=100.0)) == 1
    with pytest.raises(SimulationError, match="workers"):
        plan_chunks(s, kappa, 0.0, 300.0, 0)
    with pytest.raises(SimulationError, match="empty stretch"):
        plan_chunks(s, kappa, 300.0, 300.0, 2)


def _samples(s0, s1, t0=0.0):
    s = np.arange(s0, s1, 0.5)
    n = s.size
    return {"s": s, "time": t0 + np.arange(n) * 0.05, "dt": np.full(n, 0.05), "speed": np.full(n, 10.0),
            "normal_force": np.ones((n, 8, 3)), "valid": np.ones((n, 8, 3), bool)}


def test_keep_and_merge():
    c1, c2 = Chunk(0.0, 0.0, 100.0), Chunk(0.0, 100.0, 200.0)
    p1 = keep_samples(_samples(0.0, 150.0), c1, last=False)
    p2 = keep_samples(_samples(0.0, 200.0, t0=7.0), c2, last=True)
    assert p1["s"].max() < 100.0 and p2["s"].min() >= 100.0
    m = merge_samples([p1, p2])
    assert m["s"].size == p1["s"].size + p2["s"].size and np.all(np.diff(m["s"]) > 0)
    assert m["normal_force"].shape == (m["s"].size, 8, 3)
    assert np.all(np.diff(m["time"]) > 0)                       # one continuous clock
    np.testing.assert_allclose(np.diff(m["time"]), 0.05)


def _job(i, report):
    report(10.0 * (i + 1))
    if i == 2:
        raise DerailmentError("left the rails", "wheelset 1")
    return i * i


def test_run_chunks_serial_and_forked_agree_and_raise():
    ok = lambda i, report: (report(5.0), i * i)[1]                       # noqa: E731
    seen = []
    assert run_chunks(ok, 4, 1, progress=seen.append) == [0, 1, 4, 9]
    assert seen[-1] == 20.0
    if fork_available():
        assert run_chunks(ok, 4, 2) == [0, 1, 4, 9]
    for workers in (1, 2):
        with pytest.raises(DerailmentError, match="left the rails") as err:
            run_chunks(_job, 4, workers)
        assert err.value.field == "wheelset 1"                  # the worker's exception, intact
