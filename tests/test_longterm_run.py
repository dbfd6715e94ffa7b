"""Issue 19 end to end, real Exudyn runs: a traffic cycle of two legs (laden reverse, tare
forward) on a short R 300 m curve, large depth steps, run until an Sd limit set 5 µm below the
new profile's; an interrupted run resumed from its checkpoint gives the same result; the
re-profiling comparison of the result files."""
from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np
import pytest

import railwear
from railwear.cases.cli import main
from railwear.cases.config import load_case
from railwear.cases.run import run_case
from railwear.errors import UserInputError

LINE = """# name: R 300 m right-hand curve between two straights (issue 19 test line)
kind,length_m,radius_m,superelevation_mm,inclination,speed_kmh
straight,35,,0,1:40,50
clothoid,30,-300,-70,1:40,50
arc,70,-300,-70,1:40,50
clothoid,30,,0,1:40,50
straight,35,,0,1:40,50
"""
SD_MIN_MM = 32.495          # new S1002: 32.50 mm
AT_KM = 10.0

CASE = f"""
[vehicle]
load = "laden"
[line]
file = "curve.csv"
[track]
irregularity = "none"
[contact]
fastrip_grid = [20, 20]
[traffic]
legs = [{{direction = "reverse", load = "laden"}}, {{direction = "forward", load = "tare"}}]
[wear]
until = "reprofile"
max_mileage_km = 2000.0
step_mm = 0.02
step_control = "adaptive"
step_max_mm = 0.03
[wear.limits]
sd_min_mm = {SD_MIN_MM}
[output]
folder = "out"
profiles_at_km = [{AT_KM}]
"""


@pytest.fixture(scope="module")
def case_file(tmp_path_factory) -> Path:
    d = tmp_path_factory.mktemp("longterm")
    (d / "curve.csv").write_text(LINE, encoding="utf-8")
    p = d / "lt.toml"
    p.write_text(CASE, encoding="utf-8")
    return p


@pytest.fixture(scope="module")
def reference(case_file):
    """The uninterrupted run (figures on)."""
    out = case_file.parent / "ref"
    s = run_case(load_case(case_file), out_dir=out, quiet=True)
    return s, railwear.open_result(s.result_file)


def test_runs_to_the_sd_limit_with_the_flange_thinning(reference):
    s, r = reference
    assert s.status == "complete" and s.stop_reason == "limit" and r.meta.stop_reason == "limit"
    assert s.first_limit == "Sd_min" and r.limits.first_limit == "Sd_min"
    w = r.wheel_index(r.limits.first_wheel)
    M, sd = r.profiles.mileage_m, r.profiles.sd[:, w]
    assert len(M) >= 4                                     # several wear steps before the limit
    # the flange thins with mileage (before the flange is in contact, tread wear at the rolling
    # circle, Sd's height reference, can move the Sd point down the flange by a few nm)
    assert np.all(np.diff(sd) <= 2e-8) and sd[-1] < sd[0] - 4e-6
    assert np.all(np.diff(r.profiles.flange_depth[:, w]) >= -1e-9) and r.profiles.flange_depth[-1, w] > 4e-6
    # the limit's mileage is interpolated between the step mileages around the crossing
    k = int(np.argmax(sd <= SD_MIN_MM * 1e-3))
    assert k == len(M) - 1                                 # the run stopped at the step that crossed it
    assert M[k - 1] < r.limits.first_mileage_m <= M[k]
    assert s.reprofile_km == pytest.approx(r.limits.first_mileage_m / 1e3)
    assert r.limits.mileage_of("Sd_min")[w] == pytest.approx(r.limits.first_mileage_m)


def test_both_legs_wear_the_same_profiles_with_the_wheelset_order_reversed(reference):
    _, r = reference
    assert r.meta.legs == ("reverse laden", "forward tare")
    assert set(r.wear.load) == {"laden+tare"} and set(r.wear.direction) == {"reverse+forward"}
    d = r.wear.leg_distance_m
    assert d.shape[1] == 2 and np.allclose(d[:, 0], d[:, 1], rtol=0.02)    # the same stretch both ways
    # right-hand curve: the left rail is the outer one in both directions (the wagon is not
    # turned); the leading wheelset's outer wheel wears its flange: 4L on the reverse leg (wheelset
    # 4 leads), 1L on the forward one; their right wheels on the inner rail do not
    fl = r.profiles.flange_depth[-1]
    i = {n: r.wheel_index(n) for n in ("1L", "1R", "4L", "4R")}
    assert fl[i["4L"]] > 0 and fl[i["1L"]] > 0
    assert fl[i["4R"]] < 0.1 * fl[i["4L"]] and fl[i["1R"]] < 0.1 * fl[i["1L"]]
    # the laden leg wears more: the laden-leading wheel 4L is the one at the limit
    assert r.limits.first_wheel == "4L"


def test_outputs_per_step_figures_and_profiles_at_the_chosen_mileage(reference):
    s, r = reference
    k = len(r.wear.mileage_m)
    assert r.profiles.depth_at.shape == (k + 1, 8, 2) and r.profiles.conicity.shape == (k + 1, 4)
    assert np.all(np.isfinite(r.profiles.conicity)) and 0.1 < r.profiles.conicity[0, 0] < 0.3
    assert np.all(r.profiles.rolling_circle_depth[1:] >= 0)
    assert AT_KM * 1e3 in r.profiles_at
    j = int(np.argmin(np.abs(r.profiles.mileage_m - AT_KM * 1e3)))
    assert r.profiles.mileage_m[j] == pytest.approx(AT_KM * 1e3, rel=1e-9)      # a step ended there
    np.testing.assert_array_equal(r.profile_at(AT_KM * 1e3), r.profiles.dr[j])
    # the adaptive step: Δd0 first, within [Δd0 (or a shortened step), Δd_max]
    assert r.wear.delta_d_m[0] == pytest.approx(2e-5) and np.all(r.wear.delta_d_m <= 3e-5 * (1 + 1e-9))
    names = {Path(f).name for f in s.figures}
    assert {"lt_measures.png", "lt_profiles_at.png"} <= names
    for f in s.figures:
        assert Path(f).read_bytes()[:4] == b"\x89PNG"
    assert not (Path(s.result_file).parent / "lt.checkpoint.h5").exists()    # removed: complete


def test_an_interrupted_run_resumes_from_its_checkpoint_with_the_same_result(case_file, reference):
    from railwear.cases.checkpoint import checkpoint_path, read_checkpoint

    _, ref = reference
    case = load_case(case_file)
    out = case_file.parent / "interrupted"
    # a failure injected after the second wear step (cases.run's fail_after, in the loop's
    # on_iteration, after the checkpoint is written): the run ends failed and keeps its checkpoint
    s1 = run_case(case, out_dir=out, quiet=True, fail_after=2)
    assert s1.status == "failed" and "injected failure" in s1.reason and s1.n_iterations == 2
    cp = checkpoint_path(out, case.name)
    assert cp.is_file()
    assert read_checkpoint(cp, case.with_overrides({"track.seed": 2}))[0] is None     # another case
    assert read_checkpoint(cp, case, workers=2)[0] is None
    # another stop criterion or output-only key is the same run: it resumes
    assert len(read_checkpoint(cp, case.with_overrides({"wear.max_mileage_km": 900.0, "output.figures": False}))[0]
               .iterations) == 2
    # a run stopped by max_steps keeps its checkpoint, to go on with a higher max_steps
    s_mid = run_case(case.with_overrides({"wear.max_steps": 3}), out_dir=out, quiet=True)
    assert s_mid.status == "complete" and s_mid.stop_reason == "max_steps" and s_mid.n_iterations == 3
    assert cp.is_file() and len(read_checkpoint(cp, case)[0].iterations) == 3
    # the same max_steps again: a one-line error, and the checkpoint stays
    with pytest.raises(UserInputError, match="raise wear.max_steps to go on"):
        run_case(case.with_overrides({"wear.max_steps": 3}), out_dir=out, quiet=True)
    assert len(read_checkpoint(cp, case)[0].iterations) == 3
    s2 = run_case(case, out_dir=out, quiet=True)                   # resumes (the default)
    assert s2.status == "complete" and not cp.exists()
    r = railwear.open_result(s2.result_file)
    assert r.meta.resumed_from_step == 3
    np.testing.assert_allclose(r.profiles.mileage_m, ref.profiles.mileage_m, rtol=1e-9)
    np.testing.assert_allclose(r.profiles.dr, ref.profiles.dr, rtol=0, atol=1e-12)
    np.testing.assert_allclose(r.profiles.flange, ref.profiles.flange, rtol=0, atol=1e-12)
    np.testing.assert_allclose(r.wear.delta_d_m, ref.wear.delta_d_m, rtol=1e-9)
    assert r.limits.first_mileage_m == pytest.approx(ref.limits.first_mileage_m, rel=1e-9)
    assert r.meta.wall_time_s >= s1.wall_time_s       # the wall time counts the interrupted part


def test_compare_tabulates_the_reprofiling_mileage(tmp_path, reference, capsys):
    s, r = reference
    table = tmp_path / "sw_results.csv"
    with open(table, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["run_id", "case", "a", "status", "reason", "result_file"])
        w.writerow(["001", "sw_001", "1.0", "complete", "", s.result_file])
        w.writerow(["002", "sw_002", "1.03", "failed", "DerailmentError: wheel 1L climbs", ""])
    dest = tmp_path / "cmp.json"
    assert main(["compare", s.result_file, str(table), "--json", str(dest)]) == 0
    text = capsys.readouterr().out
    assert "Sd_min 4L" in text and "sw_002: failed: DerailmentError" in text
    rows = json.loads(dest.read_text())["runs"]
    assert len(rows) == 3 and rows[0]["reprofile_km"] == pytest.approx(r.limits.first_mileage_m / 1e3)
    assert rows[0]["profile"] == "S1002" and rows[0]["first_limit"] == "Sd_min"
    assert rows[1]["case"] == rows[0]["case"] and rows[2]["status"] == "failed"
    assert rows[0]["limit_km"]["Sd_min"] == pytest.approx(rows[0]["reprofile_km"])
    assert rows[0]["projected"] is None                   # it reached its limit: nothing projected
    assert main(["compare", str(tmp_path / "none.h5")]) == 2
    # the read API's projection keeps a limit reached within the run at its crossing
    p, first = r.projected_limits()
    assert first.limit == r.limits.first_limit and r.wheels[first.wheel] == r.limits.first_wheel
    assert first.mileage == pytest.approx(r.limits.first_mileage_m, rel=1e-9) and p.reached.any()


def test_compare_marks_the_projection_of_a_run_short_of_the_limits():
    from railwear.cases.compare import format_table

    row = {"case": "lt", "profile": "S1002", "k_outer_kN_per_m": 498.0, "status": "complete", "reason": "",
           "stop_reason": "mileage", "mileage_km": 2000.0, "reprofile_km": None, "first_limit": None,
           "first_wheel": None, "limit_km": {n: None for n in ("Sh_max", "Sd_min", "Sd_max", "qR_min")},
           "projected": {"km": 3677.0, "low_km": 3526.0, "high_km": None, "limit": "qR_min", "wheel": "3L",
                         "window_km": [1000.0, 2000.0]}, "wall_time_s": 10.0}
    lines = format_table([row])
    assert "> 2000.0" in lines[1] and "≈ 3677 (3526–∞) qR_min 3L" in lines[1]
    assert "extrapolation, not a run to the limit" in lines[-1]


def test_cli_resume_options():
    from railwear.cases.cli import build_parser

    p = build_parser()
    assert p.parse_args(["run", "c.toml"]).resume is True
    assert p.parse_args(["run", "c.toml", "--no-resume"]).resume is False
