"""Adaptive infill (issue 16): the pure rounds (surrogate.adaptive, real SMT Kriging) and the
adaptive sweep design (``[design] kind = "adaptive"``, cases.sweep.adaptive) end to end.

The surrogate work runs with one BLAS thread inside :func:`adaptive_minimum` itself (threadpoolctl):
on a busy machine BLAS threads make each fit ~15x slower.
"""
from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
from conftest import require_reference

from railwear.surrogate import SurrogateError, adaptive_minimum
from railwear.surrogate.adaptive import ADAPTIVE_OPTIONS, STOP_REASONS

PAPER_BOX = [[0.94, 1.05], [298.0, 798.0]]
PAPER_TOL = (0.002, 10.0)
A_STAR, K_STAR = 0.94 + 0.11 * 0.82, 298.0 + 500.0 * 0.3       # 1.0302, 448 kN/m
#: the 1-D tests: 3 likelihood starts, 4 optimiser starts, 200 infill candidates (not 2000 + a grid of 1000), infill
#: points >= 0.05 apart (the default half spacing of 1-D LHS points leaves next to no candidates)
FAST = {"n_starts": 4, "min_distance": 0.05, "n_candidates": 200, "kriging": {"n_start": 3}}


def bowl(p):
    """Analytic wear-like bowl on the paper's box: 1 + 4 (u − 0.82)² + (v − 0.3)² in unit-box
    coordinates u, v; minimum 1 at (a, k_outer) = (1.0302, 448 kN/m)."""
    u, v = (p[:, 0] - 0.94) / 0.11, (p[:, 1] - 298.0) / 500.0
    return 1.0 + 4.0 * (u - 0.82) ** 2 + (v - 0.3) ** 2


def line(p):
    """1-D test function on [0, 1] (cheap fits): sin 6x + x/2, least near x = 0.77."""
    x = p[:, 0]
    return np.sin(6.0 * x) + 0.5 * x


# ---------------------------------------------------------------------------------------------
# the pure driver
# ---------------------------------------------------------------------------------------------
def test_stops_by_the_tolerance_rule_at_the_analytic_minimum(capsys):
    res = adaptive_minimum(bowl, PAPER_BOX, seed=0)
    assert res.stop_reason == "converged"
    last, prev = res.rounds[-1], res.rounds[-2]
    # the exact rule: the optimum moved less than the tolerance per input between the last two rounds
    np.testing.assert_allclose(last.movement, np.abs(last.optimum - prev.optimum))
    assert last.within_tolerance and np.all(last.movement < PAPER_TOL)
    assert not any(r.within_tolerance for r in res.rounds[:-1])
    # found within the stop tolerance of the true minimum
    assert abs(res.optimum[0] - A_STAR) < PAPER_TOL[0] and abs(res.optimum[1] - K_STAR) < PAPER_TOL[1]
    assert res.value == pytest.approx(1.0, abs=1e-3)
    assert res.points.shape == (res.n_runs, 2) and res.rounds[0].added == tuple(range(12))
    assert res.n_runs <= 20
    with capsys.disabled():
        print(f"\n  adaptive EI on the analytic bowl: {res.n_runs} runs (12 LHS + {res.n_runs - 12} infill), "
              f"{len(res.rounds)} rounds, optimum a = {res.optimum[0]:.4f}, k = {res.optimum[1]:.1f} kN/m")


def test_table3_interpolated_finds_the_full_grid_optimum(capsys):
    """Table 3 (the paper's 12 x 6 grid) interpolated linearly as the 'simulation': EI from a
    12-point LHS (seed 1) stops by the tolerance rule after 15 runs, within the tolerance of the
    optimum of Kriging on all 72 points. Not every seed does: the rule stops while the optimum is
    still on its way in 7 of 10 seeds (benchmarks/bench_infill.py measures it over seeds and
    criteria); this test pins one that arrives."""
    path = require_reference("paper", "table3_wear_area.csv")
    from scipy.interpolate import RegularGridInterpolator

    from railwear.surrogate import KrigingSurrogate, surrogate_minimum
    from railwear.surrogate.adaptive import one_blas_thread

    data = np.loadtxt(path, delimiter=",", skiprows=2)
    a, k = np.unique(data[:, 0]), np.unique(data[:, 1])
    f = RegularGridInterpolator((a, k), data[:, 2].reshape(a.size, k.size))
    with one_blas_thread():
        full = surrogate_minimum(KrigingSurrogate().fit(data[:, :2], data[:, 2], bounds=PAPER_BOX), seed=0).x
    res = adaptive_minimum(f, PAPER_BOX, seed=1)
    assert res.stop_reason == "converged" and res.n_runs <= 20
    err = np.abs(res.optimum - full)
    assert err[0] < PAPER_TOL[0] and err[1] < PAPER_TOL[1], (res.optimum, full)
    # its true (interpolated) wear there is within 10 % of the grid's least wear
    assert f(res.optimum[None, :])[0] < 1.1 * data[:, 2].min()
    with capsys.disabled():
        print(f"\n  adaptive EI on Table 3 (seed 1): {res.n_runs} runs, optimum a = {res.optimum[0]:.4f}, "
              f"k = {res.optimum[1]:.1f} kN/m; full 72-point grid: a = {full[0]:.4f}, k = {full[1]:.1f}")


def test_fitted_noise_rounds_smooth_a_scattering_simulation():
    """A 1-D 'simulation' that scatters by 0.05 about ``line`` (deterministic: a high-frequency
    term): the rounds' Kriging fits that scatter (std within a factor 2 of the term's 0.035;
    measured 0.025) and its optimum is that of the smooth function within 0.05 (least at
    x = 0.7715; measured 0.772 after 11 runs)."""
    scatter = lambda p: line(p) + 0.05 * np.sin(7919.0 * p[:, 0])  # noqa: E731
    res = adaptive_minimum(scatter, [[0.0, 1.0]], n_initial=8, max_runs=12, tolerance=[1e-3], seed=0,
                           **{**FAST, "kriging": {"n_start": 3, "noise": "fitted"}})
    sm = res.surrogate
    assert sm.options["noise"] == "fitted"
    assert 0.5 < np.sqrt(sm.noise_variance) / (0.05 / np.sqrt(2)) < 2.0
    assert abs(res.optimum[0] - 0.77) < 0.05, res.optimum


def test_same_seed_same_points_and_rounds():
    kw = dict(n_initial=4, max_runs=6, tolerance=[1e-9], criterion="ei", **FAST)
    r1 = adaptive_minimum(line, [[0.0, 1.0]], seed=3, **kw)
    r2 = adaptive_minimum(line, [[0.0, 1.0]], seed=3, **kw)
    r3 = adaptive_minimum(line, [[0.0, 1.0]], seed=4, **{**kw, "max_runs": 4})
    assert r1.stop_reason == "max_runs" and r1.n_runs == 6 and len(r1.rounds) == 3
    np.testing.assert_array_equal(r1.points, r2.points)
    np.testing.assert_array_equal(r1.values, r2.values)
    assert [r.optimum.tolist() for r in r1.rounds] == [r.optimum.tolist() for r in r2.rounds]
    assert r1.as_json() == r2.as_json()
    assert not np.array_equal(r1.points[:4], r3.points[:4])
    # points are rounded to 12 significant digits before evaluation (the sweep's own rounding)
    assert all(float(f"{v:.12g}") == v for v in r1.points.ravel())
    json.dumps(r1.as_json())


def test_failed_points_are_left_out_and_reported():
    seen = []

    def evaluate(p):
        seen.append(p.copy())
        y = line(p)
        y[(p[:, 0] > 0.65) & (p[:, 0] < 0.9)] = np.nan     # the runs near the minimum fail
        return y

    res = adaptive_minimum(evaluate, [[0.0, 1.0]], n_initial=5, max_runs=8, tolerance=[1e-9], seed=0, **FAST)
    failed = res.failed
    assert failed.size >= 1 and np.all(np.isnan(res.values[failed]))
    assert np.all((res.points[failed, 0] > 0.65) & (res.points[failed, 0] < 0.9))
    for r in res.rounds:                               # the fits hold the complete points only
        assert r.n_complete == int(np.isfinite(res.values[:r.n_runs]).sum())
    # no point is proposed again at (or next to) a failed one
    d = np.abs(res.points[:, None, 0] - res.points[None, failed, 0])
    d[failed, np.arange(failed.size)] = np.inf
    assert d.min() > 1e-3
    doc = res.as_json()
    assert doc["failed"] == failed.tolist() and doc["values"][failed[0]] is None
    np.testing.assert_array_equal(np.vstack(seen), res.points)


def test_infill_keeps_away_from_excluded_points():
    from railwear.surrogate import KrigingSurrogate, propose_infill

    x = np.array([[0.05], [0.35], [0.6], [0.95]])
    sm = KrigingSurrogate().fit(x, line(x), bounds=[[0.0, 1.0]])
    p = propose_infill(sm, 1, "ei", seed=0, min_distance=0.05, n_candidates=100)
    q = propose_infill(sm, 1, "ei", seed=0, min_distance=0.05, n_candidates=100, exclude=p)
    assert abs(q[0, 0] - p[0, 0]) >= 0.05
    with pytest.raises(SurrogateError, match="exclude points must be finite"):
        propose_infill(sm, 1, exclude=[[np.nan]])


def test_rounds_whose_new_points_all_fail_do_not_converge():
    def evaluate(p):
        y = line(p)
        if len(p) == 1:            # every infill point fails: the fit never changes
            y[:] = np.nan
        return y

    res = adaptive_minimum(evaluate, [[0.0, 1.0]], n_initial=4, max_runs=7, tolerance=[0.5], seed=0, **FAST)
    assert res.stop_reason == "max_runs" and res.failed.tolist() == [4, 5, 6]
    assert all(r.n_complete == 4 for r in res.rounds)
    assert [r.within_tolerance for r in res.rounds] == [False] * 4   # movement 0, but no new data


def test_too_few_complete_and_batches():
    res = adaptive_minimum(lambda p: np.full(len(p), np.nan), [[0.0, 1.0]], n_initial=3, max_runs=5,
                           tolerance=[0.01])
    assert res.stop_reason == "too_few_complete" and res.n_runs == 3 and res.optimum is None
    assert len(res.rounds) == 1 and math.isnan(res.rounds[0].loo_rmse)
    calls = []
    res = adaptive_minimum(lambda p: calls.append(len(p)) or line(p), [[0.0, 1.0]], n_initial=3, batch=2,
                           max_runs=8, tolerance=[1e-9], **FAST)
    assert calls == [3, 2, 2, 1] and res.stop_reason == "max_runs"   # the last batch fills max_runs
    assert res.stop_reason in STOP_REASONS


@pytest.mark.parametrize("kwargs, words", [
    ({"n_initial": 3}, "n_initial must be an integer >= 4"),
    ({"criterion": "pi"}, "criterion must be one of mse, ei"),
    ({"batch": 0}, "batch must be an integer >= 1"),
    ({"tolerance": (0.002,)}, "tolerance has 1 values for 2 inputs"),
    ({"tolerance": (0.002, -1.0)}, "tolerance must be positive"),
    ({"max_runs": 11}, "max_runs must be an integer >= 12"),
    ({"seed": -1}, "seed must be an integer >= 0"),
    ({"patience": 0}, "patience must be an integer >= 1"),
    ({"kriging": {"corr": "cubic"}}, "Kriging option corr"),
    ({"n_starts": 0}, "n_starts must be an integer >= 1"),
    ({"min_distance": 1.5}, "min_distance must be a number in [0, 1)"),
    ({"n_candidates": 5}, "n_candidates must be an integer >= 10"),
])
def test_bad_driver_options(kwargs, words):
    import re

    with pytest.raises(SurrogateError, match=re.escape(words)) as err:
        adaptive_minimum(bowl, PAPER_BOX, **kwargs)
    assert "\n" not in str(err.value)


def test_bad_evaluate_results_and_declared_defaults():
    with pytest.raises(SurrogateError, match="evaluate returned 1 values for 12 points"):
        adaptive_minimum(lambda p: [1.0], PAPER_BOX)
    with pytest.raises(SurrogateError, match="infinite value for point 0; use NaN"):
        adaptive_minimum(lambda p: np.full(len(p), np.inf), PAPER_BOX)
    with pytest.raises(SurrogateError, match="evaluate must be a callable"):
        adaptive_minimum(None, PAPER_BOX)
    import inspect

    sig = inspect.signature(adaptive_minimum).parameters
    for name, opt in ADAPTIVE_OPTIONS.items():      # the declared options are the signature's defaults
        assert sig[name].default == opt.default, name


# ---------------------------------------------------------------------------------------------
# the sweep design
# ---------------------------------------------------------------------------------------------
def _write(tmp_path: Path, design: str, params: str | None = None, outputs: str = "") -> Path:
    from _tiny import tiny_case

    tiny_case(tmp_path)
    params = params if params is not None else ('[[parameters]]\npath = "wheel.a"\nbounds = [0.98, 1.04]\n'
                                                '[[parameters]]\npath = "vehicle.k_outer_kN_per_m"\n'
                                                'bounds = [298.0, 798.0]\n')
    p = tmp_path / "ad.toml"
    p.write_text(f'base_case = "tiny.toml"\n{params}[design]\nkind = "adaptive"\n{design}\n{outputs}'
                 f'[execution]\nfolder = "{(tmp_path / "runs").as_posix()}"\n')
    return p


@pytest.mark.parametrize("design, key, words", [
    ('criterion = "pi"', "design.criterion", "criterion must be one of ei, mse, got 'pi'"),
    ('count = 3', "design.count", "starts from at least 4 runs"),
    ('max_runs = 10', "design.max_runs", "must be >= the initial LHS size design.count = 12, got 10"),
    ('batch = 0', "design.batch", "greater than or equal to 1"),
    ('patience = 0', "design.patience", "greater than or equal to 1"),
    ('tolerance = [0.002]', "design.tolerance", "1 values for 2 parameters"),
    ('tolerance = [0.002, -10.0]', "design.tolerance[1]", "must be a positive number, got -10.0"),
    ('tolerance = [0.002, "10"]', "design.tolerance[1]", "must be a number, got '10'"),
    ('tolerance = "small"', "design.tolerance", "must be an array (in [[parameters]] order) or a table"),
    ('[design.tolerance]\nb = 0.002', "design.tolerance.b", "not a parameter (give a column or path: a, wheel.a"),
    ('[design.tolerance]\na = 0.002\n"wheel.a" = 0.001', "design.tolerance.wheel.a", "already has a tolerance"),
    ('[design.tolerance]\nk_outer_kN_per_m = 0.0', "design.tolerance.k_outer_kN_per_m", "must be a positive number"),
    ('output = "mileage"', "design.output", "'mileage' is not an output column of the sweep"),
    ('points = [[1.0, 500.0]]', "design.points", "only used by kind = 'list'"),
    ('noise = "white"', "design.noise", "'none' or 'fitted'"),
])
def test_bad_adaptive_options_one_line(tmp_path, design, key, words):
    from railwear.cases.sweep.load import load_sweep
    from railwear.cases.sweep.schema import SweepError

    p = _write(tmp_path, design)
    with pytest.raises(SweepError) as err:
        load_sweep(p)
    msg = str(err.value)
    assert "\n" not in msg and msg.startswith(f"{p}: {key}: "), msg
    assert words in msg


@pytest.mark.parametrize("params, design, key, words", [
    ('[[parameters]]\npath = "wheel.a"\nvalues = [1.0, 1.02]\n', "", "parameters[0].bounds", "needs bounds"),
    ('[[parameters]]\npath = "wheel.a"\nbounds = [0.98, 1.04]\ncount = 3\n', "", "parameters[0].count",
     "not used by an adaptive design"),
    ('[[parameters]]\npath = "wear.trips"\nbounds = [1.0, 4.0]\ninteger = true\n', "", "parameters[0].integer",
     "continuous parameters"),
    # the box's corners go through the case schema too (later runs may lie anywhere in it)
    ('[[parameters]]\npath = "vehicle.k_outer_kN_per_m"\nbounds = [298.0, 1201.0]\n', "count = 3",
     "parameters[0].bounds", "the corner (k_outer_kN_per_m = 1201) of the adaptive design's box: "
     "must be less than or equal to 1200, got 1201.0"),
])
def test_bad_adaptive_parameters(tmp_path, params, design, key, words):
    from railwear.cases.sweep.load import load_sweep
    from railwear.cases.sweep.schema import SweepError

    p = _write(tmp_path, design, params)
    with pytest.raises(SweepError) as err:
        load_sweep(p)
    msg = str(err.value)
    assert "\n" not in msg and msg.startswith(f"{p}: {key}: "), msg
    assert words in msg


def test_adaptive_keys_refused_by_other_kinds(tmp_path):
    from _tiny import tiny_case

    from railwear.cases.sweep.load import load_sweep
    from railwear.cases.sweep.schema import SweepError

    tiny_case(tmp_path)
    for design, key, words in (('kind = "full-grid"\nmax_runs = 20', "design.max_runs",
                                "only used by kind = 'adaptive'"),
                               ('kind = "lhs"\ncount = 5\ncriterion = "ei"', "design.criterion",
                                "a lhs design's criterion must be one of center"),
                               ('kind = "list"\ncriterion = "ese"', "design.criterion", "not used by a list design")):
        p = tmp_path / "x.toml"
        p.write_text(f'base_case = "tiny.toml"\n[[parameters]]\npath = "wheel.a"\nvalues = [1.0]\n'
                     f'[design]\n{design}\n')
        with pytest.raises(SweepError) as err:
            load_sweep(p)
        assert str(err.value).startswith(f"{p}: {key}: ") and words in str(err.value), str(err.value)


def test_sweep_criteria_are_the_surrogate_packages():
    from railwear.cases.sweep import schema
    from railwear.surrogate import design, infill

    assert schema.LHS_CRITERIA == design.LHS_CRITERIA
    assert sorted(schema.INFILL_CRITERIA) == sorted(infill.CRITERIA)


def test_paper_adaptive_example():
    from _tiny import EXAMPLES

    from railwear.cases.sweep.designs import adaptive_settings, expand
    from railwear.cases.sweep.load import load_sweep

    sw = load_sweep(EXAMPLES / "paper_adaptive.toml")
    assert sw.base_case == (EXAMPLES / "ruebeland_study.toml").resolve()
    assert [p.bounds for p in sw.parameters] == [(0.94, 1.05), (298.0, 798.0)]
    st = adaptive_settings(sw)
    assert st == {"n_initial": 12, "criterion": "ei", "batch": 1, "tolerance": (0.002, 10.0), "max_runs": 40,
                  "seed": 0, "patience": 1, "output": "total_wear_area_mm2", "noise": "none"}
    runs = expand(sw)                                 # the initial LHS, as the driver draws it
    assert [r.name for r in runs] == [f"paper_adaptive_{i:03d}" for i in range(1, 13)]
    from railwear.surrogate import latin_hypercube
    from railwear.surrogate.adaptive import round_significant

    lhs = round_significant(latin_hypercube(PAPER_BOX, 12, seed=0), 12)
    assert [(r.values["a"], r.values["k_outer_kN_per_m"]) for r in runs] == [tuple(x) for x in lhs.tolist()]


def test_adaptive_sweep_end_to_end_and_resume(tmp_path, capsys):
    """``railwear sweep`` of kind adaptive on the tiny case (tare wagon, 50 m of the R 300 m curve;
    one parameter a, 3-point LHS, max_runs 4, a tolerance too small to stop early), serially;
    run again: every run is resumed (none re-run), the same points and rounds; with the last run's
    file lost (an interruption), only that run runs again."""
    from railwear.cases.cli import main
    from railwear.cases.sweep.tables import read_table_h5

    p = _write(tmp_path, "count = 3\nmax_runs = 4\ntolerance = [1e-9]",
               '[[parameters]]\npath = "wheel.a"\nbounds = [0.98, 1.04]\n')
    runs = tmp_path / "runs"
    out1, out2, out3 = (tmp_path / f"o{i}.json" for i in (1, 2, 3))
    assert main(["-q", "sweep", str(p), "--local-serial", "--json", str(out1)]) == 0
    first = json.loads(out1.read_text())
    doc = json.loads((runs / "ad_adaptive.json").read_text())
    assert first["adaptive"] == {**doc, "wall_time_s": first["adaptive"]["wall_time_s"]}
    assert doc["status"] == "stopped" and doc["stop_reason"] == "max_runs" and doc["n_runs"] == 4
    assert [r["runs_added"] for r in doc["rounds"]] == [["001", "002", "003"], ["004"]]
    assert doc["rounds"][0]["movement"] is None and doc["rounds"][1]["movement"]["a"] >= 0
    assert all(r["loo_rmse"] is not None and r["optimum"]["a"] is not None for r in doc["rounds"])
    assert [r["run_id"] for r in first["runs"]] == ["001", "002", "003", "004"]
    assert not any(r["skipped"] for r in first["runs"]) and {r["status"] for r in first["runs"]} == {"complete"}
    table = read_table_h5(runs / "ad_results.h5")
    assert table["case"] == [f"ad_00{i}" for i in range(1, 5)]
    points = [r["values"]["a"] for r in first["runs"]]
    assert table["a"] == points and all(0.98 <= a <= 1.04 for a in points)
    # the whole command again: all four resumed, the same points, rounds and optimum
    mtimes = {f.name: f.stat().st_mtime_ns for f in runs.glob("ad_00*.h5")}
    assert main(["-q", "sweep", str(p), "--local-serial", "--json", str(out2)]) == 0
    again = json.loads(out2.read_text())
    assert all(r["skipped"] for r in again["runs"]) and again["n_skipped"] == 4
    assert [r["values"]["a"] for r in again["runs"]] == points
    strip = lambda d: {k: v for k, v in d.items() if k != "wall_time_s"}  # noqa: E731
    assert strip(again["adaptive"]) == strip(doc)
    assert {f.name: f.stat().st_mtime_ns for f in runs.glob("ad_00*.h5")} == mtimes
    # an interruption lost the last run: only it runs again, at the same point
    (runs / "ad_004.h5").unlink()
    assert main(["-q", "sweep", str(p), "--local-serial", "--json", str(out3)]) == 0
    third = json.loads(out3.read_text())
    assert [r["skipped"] for r in third["runs"]] == [True] * 3 + [False]
    assert [r["values"]["a"] for r in third["runs"]] == points
    assert strip(third["adaptive"]) == strip(doc)
    capsys.readouterr()
