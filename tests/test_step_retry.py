"""A dynamics pass that derails at one step is run again at half the step
(``simulate_stretch(step_halvings=…)``, ``[solver] step_halvings``): the failure is the
integrator's when it is gone at the smaller step, and stands when it is not.

The numerical case is real: the tare wagon on the S-curve test line (R 150 m) with little
numerical damping (generalized-alpha ρ∞ = 0.9) at a 20 ms step lifts a wheel off the rail by
11 mm (unresolved flange impacts); at 10 ms the largest lift is 0.6 mm, at 2.5 ms none. Whether
a coarse-step lift passes the 28 mm flange height is chaotic, so the case stops a pass at a 5 mm
lift (``[solver] lift_limit_mm``), which the 20 ms pass exceeds and the 10 ms pass does not reach.
(At the default ρ∞ = 0.7 no wheel lifts at 5 or 2.5 ms: the unresolved flange impacts are what
numerical damping removes.) Until the contact tables were built at zero roll (issue 19) the
same happened one step size lower, at 10 ms against 5 ms."""
from __future__ import annotations

import logging
from pathlib import Path

import numpy as np
import pytest

from railwear.cases.config import load_case
from railwear.cases.line import load_line
from railwear.cases.run import rail_source, wagon, wheel_profiles
from railwear.wagon_model.errors import DerailmentError, SimulationError
from railwear.wagon_model.route import build_route
from railwear.wagon_model.simulate import simulate_stretch

EXAMPLES = Path(__file__).resolve().parents[1] / "railwear" / "examples"


def _s_curve(tmp_path, gauge_mm=1435.0):
    path = tmp_path / "s.toml"
    path.write_text(f"""
[vehicle]
load = "tare"
[wheel]
profile = "S1002"
[line]
file = "{(EXAMPLES / 's_curve_r150.csv').as_posix()}"
[track]
irregularity = "none"
model = "rigid"        # the numerical case above is the rigid track's
gauge_mm = {gauge_mm}
[solver]
spectral_radius = 0.9
lift_limit_mm = 5.0     # see the module docstring
""")
    case = load_case(path)
    line = load_line(case.line.file, v_stop_kmh=case.line.v_stop * 3.6)
    route = build_route(line, (0.0, 250.0))
    return case, route


def _run(case, route, step, halvings):
    return simulate_stretch(wheel_profiles(case), rail_source(case), route.forward, route.speed_forward,
                            wagon(case), mu=case.contact.mu, step=step, spectral_radius=case.solver.spectral_radius,
                            step_halvings=halvings, gauge=case.track.gauge, flange_back=case.track.flange_back,
                            lift_limit=case.solver.lift_limit, record="samples")


def test_a_derailment_gone_at_half_the_step_is_retried_and_logged(tmp_path, caplog):
    case, route = _s_curve(tmp_path)
    # the premise: at 20 ms this pass derails (a wheel lifts off the rail)
    with pytest.raises(DerailmentError, match="lifted") as info:
        _run(case, route, 0.02, 0)
    assert 50.0 < info.value.result.s[-1] < 200.0
    with caplog.at_level(logging.WARNING, logger="railwear.wagon_model"):
        run = _run(case, route, 0.02, 1)
    assert run.step == pytest.approx(0.01)
    # the first retry: the 20 ms failure above, run again at 10 ms (the reverse curve's transition
    # may need a second one: each retry is a 20 ms failure run again at 10 ms)
    assert run.retried and all(r[0] == pytest.approx(0.02) and r[4] == pytest.approx(0.01)
                               and "lifted" in r[1] for r in run.retried)
    (h, message, s_from, s_to, h_used) = run.retried[0]
    s_fail = float(info.value.result.s[-1])
    # from the older of the last two checkpoints (every 100 m from the start at s = 10 m; the start
    # alone before 110 m) to 50 m past the failure: only that part ran at 10 ms
    kept = list(np.arange(10.0, s_fail, 100.0))[-2:]
    assert s_from == pytest.approx(kept[0], abs=1.0) and s_to == pytest.approx(s_fail + 50.0, abs=1.0)
    # the parts of the pass: 20 ms up to the failure, 10 ms from the checkpoint, 20 ms again
    assert [p[2] for p in run.parts[:3]] == [0.02, 0.01, 0.02]
    assert any("again at 10 ms" in r.getMessage() for r in caplog.records)
    # the samples cover the whole stretch once, in order (the car body from 10 m in to 16 m
    # before the end)
    s = run.result.s
    assert np.all(np.diff(s) >= 0) and s[0] < 11.0 and s[-1] > 250.0 - 16.0 - 0.5
    assert run.distance == pytest.approx(250.0 - 10.0 - 16.0, abs=1.0)
    dt = np.diff(run.result.time)
    assert dt.min() > 0 and dt.max() < 2 * 0.02 + 1e-9      # no gap over two 20 ms steps


def test_a_derailment_at_every_step_stands_and_names_the_steps(tmp_path):
    """The laden wagon at 100 km/h into an uncanted R 150 m curve (5.1 m/s², beyond its
    overturning limit) lifts its inner wheel at 5 ms and at 2.5 ms: a real derailment, and the
    error names both steps."""
    line = tmp_path / "overturn.csv"
    line.write_text("kind,length_m,radius_m,superelevation_mm,inclination,speed_kmh\n"
                    "straight,60,,0,1:40,100\nclothoid,40,-150,0,1:40,100\narc,200,-150,0,1:40,100\n")
    path = tmp_path / "o.toml"
    path.write_text(f'[vehicle]\nload = "laden"\n[wheel]\nprofile = "S1002"\n[line]\nfile = "{line.as_posix()}"\n'
                    '[track]\nirregularity = "none"\n')
    case = load_case(path)
    route = build_route(load_line(case.line.file, v_stop_kmh=case.line.v_stop * 3.6), (0.0, 300.0))
    with pytest.raises(DerailmentError, match="lifted") as info:
        _run(case, route, 0.005, 1)
    msg = str(info.value)
    assert "at a step of 2.5 ms" in msg and "(at 5 ms: " in msg and msg.count("lifted") == 2


def test_a_wheelset_that_does_not_fit_the_gauge_is_refused_before_the_dynamics(tmp_path):
    """S1002 at 1.360 m back-to-back on a 1.400 m gauge rides on both flanges, 18 mm high: not a
    run (and not retried), but one error naming the gauge."""
    case, route = _s_curve(tmp_path, gauge_mm=1400.0)
    with pytest.raises(SimulationError, match=r"gauge: wheelset 1: .*1400\.0 mm gauge.*narrower than the flange "
                                              r"spacing; centred, the wheelset rides 18\.\d mm high") as info:
        _run(case, route, 0.005, 1)
    assert not isinstance(info.value, DerailmentError)


def test_fit_check_passes_the_nominal_gauge_and_refuses_below_the_flange_spacing():
    from railwear.contact.profiles import rail_60e1, s1002_scaled
    from railwear.wagon_model.contact_tables import dynamics_table, fit_problem

    rail = rail_60e1("1/40")
    for a in (0.94, 1.0, 1.05):
        assert fit_problem(dynamics_table(s1002_scaled(a), rail, gauge=1.435)) == ""
        assert fit_problem(dynamics_table(s1002_scaled(a), rail, gauge=1.425)) == ""     # 0.2-0.4 mm up
        assert "narrower" in fit_problem(dynamics_table(s1002_scaled(a), rail, gauge=1.410))


@pytest.mark.parametrize("bad", [-1, 1.5, True, "1"])
def test_step_halvings_must_be_a_count(tmp_path, bad):
    case, route = _s_curve(tmp_path)
    with pytest.raises(SimulationError, match="step_halvings"):
        _run(case, route, 0.005, bad)


def test_a_retried_pass_is_recorded_in_the_result_file(tmp_path):
    """``railwear run`` of the case at 5 ms (a case's step is at most 10 ms), where a wheel lifts
    about 6 mm, stopped at a 2 mm lift (at 2.5 ms none lifts): complete, and the result file says
    which pass ran again at which step and why (``Metadata.retried_passes``, ``railwear show``)."""
    import railwear
    from railwear.cases.results import read_summary
    from railwear.cases.run import run_case

    case, _ = _s_curve(tmp_path)
    case = case.with_overrides({"solver.step_s": 0.005, "solver.lift_limit_mm": 2.0, "line.stretch_km": [0.0, 0.25],
                                "output.folder": str(tmp_path / "out"), "output.figures": False,
                                "contact.fastrip_grid": [20, 20]})
    summary = run_case(case, quiet=True)
    assert summary.status == "complete", summary.reason
    lines = railwear.open_result(summary.result_file).meta.retried_passes
    assert lines                      # one or two (the second transition), as above
    for line in lines:
        assert line.startswith("iteration 1 forward: ") and "lifted" in line
        assert line.endswith(" m ran again at 2.5 ms") and "at 5 ms; s = " in line
        assert f"  retried at half the step: {line}" in read_summary(summary.result_file).lines()


@pytest.mark.parametrize("bad", ["0", "-5", "150", '"28"'])
def test_a_bad_lift_limit_is_a_one_line_error(tmp_path, bad):
    from railwear.errors import RailwearError

    p = tmp_path / "c.toml"
    p.write_text(f'[vehicle]\nload = "tare"\n[line]\nfile = "{(EXAMPLES / "s_curve_r150.csv").as_posix()}"\n'
                 f'[solver]\nlift_limit_mm = {bad}\n')
    with pytest.raises(RailwearError, match="lift_limit_mm") as info:
        load_case(p)
    assert "\n" not in str(info.value)
