"""Issue 15, the wear loop end to end: contact tables reused for unchanged profiles, the compact
sample record, the progress of a dynamics pass, and Exudyn's allocation warning."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from railwear.contact.profiles import rail_60e1, s1002, s1002_scaled
from railwear.wagon_model.model import WagonModel
from railwear.wagon_model.parameters import SgnssWagon
from railwear.wagon_model.simulate import contact_table, table_key
from railwear.wagon_model.track import Track, arc, clothoid, straight

OPTS = dict(gauge=1.435, flange_back=1.360, nominal_radius=0.46)


def test_contact_table_reused_for_an_unchanged_profile_and_rebuilt_for_a_changed_one():
    t1 = contact_table(s1002(), rail_60e1("1/40"), wheel_right=s1002(), **OPTS)
    # new objects with the same points (a profile is rebuilt every iteration): the same table
    t2 = contact_table(s1002(), rail_60e1("1/40"), wheel_right=s1002(), **OPTS)
    assert t2 is t1
    # a changed wheel (0.2 % thicker flange), another rail inclination, another gauge: rebuilt
    t3 = contact_table(s1002_scaled(1.002), rail_60e1("1/40"), wheel_right=s1002(), **OPTS)
    t4 = contact_table(s1002(), rail_60e1("1/20"), wheel_right=s1002(), **OPTS)
    assert t3 is not t1 and t4 is not t1
    flange = np.abs(t1.y) > 8e-3           # flange contact: where the wheel shape differs
    d3 = np.nanmax(np.abs(t3.rolling_radius[flange, 0] - t1.rolling_radius[flange, 0]))
    assert d3 > 1e-6                        # the scaled flange's radius differs by > 1 µm
    assert not np.allclose(t4.contact_angle[:, 0, 0], t1.contact_angle[:, 0, 0], equal_nan=True)
    assert table_key(s1002(), rail_60e1("1/40"), s1002(), **OPTS) != \
        table_key(s1002(), rail_60e1("1/40"), s1002(), **{**OPTS, "gauge": 1.445})


def test_compact_sample_record_gives_the_same_contact_samples():
    table = contact_table(s1002(), rail_60e1("1/40"), wheel_right=s1002(), **OPTS)
    track = Track([straight(40.0), clothoid(30.0, radius_end=300.0, superelevation_end=0.06),
                   arc(120.0, 300.0, 0.06)]).sample(0.25)
    runs = [WagonModel(SgnssWagon("laden"), table, track, 12.0).run(3.0, sample_every=2, record=rec)
            for rec in ("all", "samples")]
    a, b = (r.contact_samples() for r in runs)
    assert runs[1].record is None and runs[1].sample_fields.shape[0] == 10
    assert a.keys() == b.keys() and a["valid"].sum() > 0
    for k in a:
        np.testing.assert_array_equal(a[k], b[k], err_msg=k)
    # the compact record keeps the wheel forces and lift (a failed wear run's history): the same
    for name in ("Y", "Q", "wheel_lift"):
        np.testing.assert_array_equal(getattr(runs[0], name), getattr(runs[1], name), err_msg=name)


def test_progress_advances_during_the_pass_and_no_allocation_warning(tmp_path, capfd, monkeypatch):
    """The progress callback sees the km of the pass increase to its end (every 10 m), and the
    Exudyn allocation warning is not printed even with its threshold lowered to 100 news."""
    import sys

    import exudyn.solver

    sys.path.insert(0, str(Path(__file__).parent))
    from test_run import _case

    from railwear.cases.run import run_case

    monkeypatch.setattr(exudyn.solver, "solverCheckMemoryAllocationsThreshold", 100)
    calls = []
    s = run_case(_case(tmp_path, km=0.2), quiet=True, progress=lambda *a: calls.append(a))
    assert s.status == "complete"
    assert exudyn.solver.solverCheckMemoryAllocationsThreshold == 100     # restored after the solve
    it, direction, km, total = zip(*calls)
    assert set(it) == {1} and set(direction) == {"forward"}
    assert total[0] == pytest.approx(0.2, abs=1e-3)
    assert len(km) >= 15 and km[0] == 0.0 and km[-1] == pytest.approx(total[-1])
    assert np.all(np.diff(km) > 0)                 # advances during the pass, never back
    assert np.max(np.diff(km)) < 0.05              # no jump: at most ~10 m between calls
    assert "memory allocations" not in capfd.readouterr().out


def test_a_finished_run_and_a_closed_model_are_freed():
    """Exudyn holds the user functions, which reference the model and the run's sample buffers,
    through C++ (invisible to the garbage collector): without clearing them every wear
    iteration's model and samples stayed in memory (the full line's 3.1 GB)."""
    import gc
    import weakref

    table = contact_table(s1002(), rail_60e1("1/40"), wheel_right=s1002(), **OPTS)
    m = WagonModel(SgnssWagon("laden"), table, Track([straight(300.0)]).sample(0.25), 10.0)
    r = m.run(0.3, sample_every=2, record="samples")
    buf = weakref.ref(r.sample_fields.base)
    model = weakref.ref(m)
    del r
    gc.collect()
    assert buf() is None                   # the run's samples go with its result
    m.close()
    del m
    gc.collect()
    assert model() is None                 # a closed model goes too
