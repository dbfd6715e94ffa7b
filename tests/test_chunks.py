"""One pass on several cores (wagon_model.chunks): chunk plan, sample merge, forked workers."""
from __future__ import annotations

from pathlib import Path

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


def test_plan_covers_the_stretch_and_starts_every_chunk_on_straight_track():
    s, kappa = _line()
    ch = plan_chunks(s, kappa, 10.0, 7990.0, 4, lead_in=100.0)
    assert len(ch) == 4 and ch[0].keep_from == 10.0 and ch[-1].keep_to == 7990.0
    for a, b in zip(ch[:-1], ch[1:]):
        assert a.keep_to == b.keep_from                       # no gap, no overlap
        assert b.run_from == pytest.approx(b.keep_from - 100.0)
        # the whole wagon stands on straight track where the chunk's run starts
        under = (s >= b.run_from - 15.0) & (s <= b.run_from + 15.0)
        assert np.all(kappa[under] == 0.0)
    # the even split at 2005 m would start its run at 1905 m, inside the curve: moved
    assert abs(ch[1].keep_from - 2005.0) <= 1000.0 and not (1835 < ch[1].run_from < 2165)
    # no straight track within reach of a split: that boundary is dropped (fewer chunks)
    kappa[(s > 800) & (s < 3600)] = 1 / 300.0
    ch = plan_chunks(s, kappa, 10.0, 7990.0, 4, lead_in=100.0, reach=300.0)
    assert len(ch) == 3
    for c in ch[1:]:
        assert np.all(kappa[(s >= c.run_from - 15.0) & (s <= c.run_from + 15.0)] == 0.0)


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


def test_a_run_on_two_workers_matches_the_serial_run(tmp_path):
    """``railwear run --workers 2``: the pass split in two chunks (100 m lead-in started on the
    straight between two curves, discarded) gives the same wear as the serial run, per wheel
    within 1 % (the issue's bound), laden, low irregularities."""
    if not fork_available():
        pytest.skip("needs POSIX fork")
    import railwear
    from railwear.cases.config import load_case
    from railwear.cases.run import run_case

    line = tmp_path / "two_curves.csv"     # 700 m: a curve, 150 m straight, a reverse curve
    line.write_text("kind,length_m,radius_m,superelevation_mm,inclination,speed_kmh\n"
                    "straight,100,,0,1:40,40\nclothoid,40,300,60,1:40,40\narc,100,300,60,1:40,40\n"
                    "clothoid,40,,0,1:40,40\nstraight,150,,0,1:40,40\nclothoid,40,-300,-60,1:40,40\n"
                    "arc,150,-300,-60,1:40,40\nclothoid,40,,0,1:40,40\nstraight,40,,0,1:40,40\n")
    case_file = tmp_path / "c.toml"
    case_file.write_text(f'[vehicle]\nload = "laden"\n[line]\nfile = "{line.as_posix()}"\nstretch_km = [0.0, 0.7]\n'
                         f'[track]\nirregularity = "low"\n[contact]\nfastrip_grid = [20, 20]\n'
                         f'[output]\nfigures = false\nfolder = "{(tmp_path / "o").as_posix()}"\n')
    case = load_case(case_file)
    serial = run_case(case, out_dir=tmp_path / "s", quiet=True)
    chunked = run_case(case, out_dir=tmp_path / "c", quiet=True, workers=2)
    assert serial.status == chunked.status == "complete"
    a0 = np.array([serial.wear_area_mm2[w] for w in sorted(serial.wear_area_mm2)])
    a1 = np.array([chunked.wear_area_mm2[w] for w in sorted(chunked.wear_area_mm2)])
    np.testing.assert_allclose(a1, a0, rtol=0.01)


def test_the_contact_tables_are_built_before_the_workers_fork(monkeypatch):
    """The forked workers inherit the parent's contact tables (simulate.contact_table's cache):
    when the chunks start, the tables of both rail inclinations of the track are there, and a
    worker's own lookup returns the same table object."""
    from railwear.contact.profiles import rail_60e1, s1002
    from railwear.wagon_model import chunks, simulate
    from railwear.wagon_model.parameters import SgnssWagon

    s = np.arange(0.0, 1200.0, 0.5)
    z = np.zeros_like(s)
    track = dict(s=s, x=s, y=z, heading=z, cant_angle=z, curvature=z, superelevation=z,
                 inclination=np.where(s < 600, 1 / 40, 1 / 20))
    rail = lambda tan_d: rail_60e1(f"1/{round(1 / tan_d)}")       # noqa: E731
    wagon = SgnssWagon("laden")
    seen = {}

    class Started(Exception):
        pass

    def fake_run_chunks(job, n, workers, progress=None):
        seen["n"] = n
        seen["cached"] = dict(simulate._table_cache)          # what the workers would inherit
        seen["tables"] = simulate.stretch_tables([s1002()] * 8, rail, track, wagon)
        raise Started

    simulate._table_cache.clear()
    monkeypatch.setattr(chunks, "run_chunks", fake_run_chunks)
    with pytest.raises(Started):
        chunks.simulate_stretch_chunked([s1002()] * 8, rail, track, 10.0, wagon, workers=2)
    assert seen["n"] == 2
    incl, tables = seen["tables"]
    assert len(incl) == 2 and len(seen["cached"]) == 2            # one table per inclination, shared
    assert all(t in seen["cached"].values() for ws in tables for t in ws)
