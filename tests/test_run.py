"""`railwear run` end to end: result file, wear physics, failure paths, reproducibility, CLI."""
import json
from pathlib import Path

import h5py
import numpy as np
import pytest

from railwear.cases.cli import main
from railwear.cases.config import load_case
from railwear.cases.run import run_case

ROOT = Path(__file__).resolve().parents[1]
LINE = ROOT / "railwear" / "examples" / "curve_r300.csv"


def _case(tmp_path, **extra):
    text = f"""
[vehicle]
load = "laden"
[wheel]
profile = "S1002"
[line]
file = "{LINE.as_posix()}"
stretch_km = [0.0, {extra.get('km', 0.32)}]
[track]
irregularity = "{extra.get('irregularity', 'none')}"
seed = {extra.get('seed', 1)}
[contact]
fastrip_grid = [20, 20]
[output]
folder = "{(tmp_path / 'out').as_posix()}"
figures = {str(extra.get('figures', False)).lower()}
"""
    tmp_path.mkdir(parents=True, exist_ok=True)
    path = tmp_path / "short.toml"
    path.write_text(text)
    return load_case(path)


@pytest.fixture(scope="module")
def short_run(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("run")
    case = _case(tmp, figures=True)
    return case, run_case(case, quiet=True)


def test_result_file_complete_and_consistent(short_run):
    case, summary = short_run
    assert summary.status == "complete"
    with h5py.File(summary.result_file, "r") as f:
        assert f.attrs["status"] == "complete"
        n = f["y"].shape[0]
        assert n == 1201
        assert f["initial/dr"].shape == (8, n)
        it = f["iterations"]
        assert it["depth"].shape[1:] == (8, n) and it["dr"].shape[1:] == (8, n)
        assert np.all(it["depth"][()] >= 0)
        assert f["summary/wear_area_m2"].shape == (8,)
        assert "exudyn_version" in f.attrs and "seed" in f.attrs
        assert f["samples/normal_force"].ndim == 3
        assert "[vehicle]" in f["case_toml"][()].decode()
        depth = f["summary/depth"][()]
        # the worn profile is the original minus the wear, radially at least where it is flat
        dr0, dr1 = f["initial/dr"][()], f["summary/final_dr"][()]
        assert np.all(dr1 <= dr0 + 1e-12)
    assert summary.mileage_km == pytest.approx(0.32 - 0.0, rel=0.02)
    assert depth.max() > 0


def test_guiding_wheelsets_wear_more_in_a_curve(short_run):
    _, s = short_run
    a = s.wear_area_mm2
    leading = a["1L"] + a["1R"] + a["3L"] + a["3R"]
    trailing = a["2L"] + a["2R"] + a["4L"] + a["4R"]
    assert leading > 1.5 * trailing
    # right-hand curve: the outer (left) wheels of the leading wheelsets wear most
    assert a["1L"] > a["1R"] and a["3L"] > a["3R"]


def test_figures_written(short_run):
    _, s = short_run
    assert len(s.figures) == 4          # wear depth, profiles, measures over mileage, line
    assert any(f.endswith("_measures.png") for f in s.figures)
    for f in s.figures:
        assert Path(f).read_bytes()[:4] == b"\x89PNG"


def test_same_seed_identical_results(tmp_path):
    a = run_case(_case(tmp_path / "a", km=0.2, irregularity="low", seed=3), quiet=True)
    b = run_case(_case(tmp_path / "b", km=0.2, irregularity="low", seed=3), quiet=True)
    assert a.wear_area_mm2 == b.wear_area_mm2


def test_failure_mid_run_writes_failed_result(tmp_path):
    case = _case(tmp_path, km=0.2)
    s = run_case(case, quiet=True, fail_after=1)
    assert s.status == "failed" and "injected failure" in s.reason
    with h5py.File(s.result_file, "r") as f:
        assert f.attrs["status"] == "failed"
        assert "injected failure" in f.attrs["reason"]


def test_interrupted_write_leaves_no_result_file(tmp_path, monkeypatch):
    from railwear.wear.samples import ContactSamples
    case = _case(tmp_path, km=0.2)

    def boom(*a, **k):
        raise KeyboardInterrupt("simulated interruption while writing")

    # the samples are the last group written (after the iterations and the summary)
    monkeypatch.setattr(ContactSamples, "write_hdf5", boom)
    with pytest.raises(KeyboardInterrupt):
        run_case(case, quiet=True)
    out = tmp_path / "out"
    assert not (out / "short.h5").exists()
    assert not [p for p in out.iterdir() if p.suffix == ".h5"]


def test_cli_run_show_plot_json(tmp_path, capsys):
    case_path = tmp_path / "c.toml"
    case_path.write_text(_case(tmp_path, km=0.2).to_toml())
    summary = tmp_path / "s.json"
    rc = main(["run", str(case_path), "--quiet", "--out", str(tmp_path / "o"), "--json", str(summary)])
    assert rc == 0
    data = json.loads(summary.read_text())
    for key in ("status", "total_wear_area_mm2", "wear_area_mm2", "mileage_km", "wall_time_s", "result_file"):
        assert key in data
    assert list(data["wear_area_mm2"]) == ["1L", "1R", "2L", "2R", "3L", "3R", "4L", "4R"]
    capsys.readouterr()
    assert main(["show", data["result_file"]]) == 0
    assert "total wear area" in capsys.readouterr().out
    assert main(["plot", data["result_file"], "--out", str(tmp_path / "figs")]) == 0
    assert len(list((tmp_path / "figs").glob("*.png"))) == 3      # the line needs the line file


def test_cli_bad_case_is_one_line(tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text('[vehicle]\nload = "laden"\nk_outer_kN_per_m = "soft"\n[line]\nfile = "x.csv"\n')
    assert main(["run", str(bad)]) == 2
    err = capsys.readouterr().err.strip()
    assert "ConfigError" in err and "\n" not in err
    assert main(["show", str(tmp_path / "missing.h5")]) == 2


def test_stretch_from_mid_line_starts_on_the_track(tmp_path):
    """A stretch that starts mid-line (where the centreline is far from the origin and turned)
    runs: the wagon is placed on the track pose at its start (it used to start at the origin and
    stop at once, 'left the contact-table range')."""
    case = load_case(Path(__file__).resolve().parents[1] / "railwear" / "examples" / "demo_short.toml")
    case = case.with_overrides({"track.irregularity": "none"})
    r = run_case(case, out_dir=tmp_path, stretch=(3600.0, 3900.0), quiet=True)
    assert r.status == "complete", getattr(r, "message", "")


def test_reverse_route_keeps_the_rail_inclination():
    """The return trip runs the line backwards with its own rail inclination: the 1:20 curves of
    the Rübeland line stay 1:20 (the reverse track once fell back to 1:40 everywhere)."""
    import railwear
    from railwear.cases.line import load_line
    from railwear.wagon_model.route import build_route

    line = load_line(Path(railwear.__file__).parent / "examples" / "ruebeland.csv", v_stop_kmh=10.0)
    route = build_route(line, (3000.0, 5000.0))
    f, r = route.forward, route.reverse
    inc_f = np.asarray(f["inclination"], float) * np.ones_like(f["s"])
    inc_r = np.asarray(r["inclination"], float) * np.ones_like(r["s"])
    assert inc_f.max() == pytest.approx(1 / 20) and inc_f.min() < 1 / 30      # both occur here
    # the reverse sample at mirrored chainage has the forward inclination (the reverse pass
    # starts route.lead_out past the stretch's end, on a straight)
    s_mirror = f["s"][-1] + route.lead_out - (r["s"] - r["s"][0])
    on = s_mirror <= f["s"][-1]
    np.testing.assert_allclose(inc_r[on], np.interp(s_mirror[on], f["s"], inc_f), atol=1e-9)


def test_a_reverse_pass_starts_on_a_straight_past_the_stretch():
    """A stretch that ends in a curve: the reverse pass (a [traffic] leg, the return trip) starts
    on the next straight past its end (it used to start in the curve and leave the contact table
    at t = 0), as the forward pass starts on a straight before the stretch."""
    import railwear
    from railwear.cases.line import load_line
    from railwear.wagon_model.route import build_route

    line = load_line(Path(railwear.__file__).parent / "examples" / "s_curve_r150.csv", v_stop_kmh=10.0)
    route = build_route(line, (50.0, 300.0))             # ends in the reversing clothoid
    r = route.reverse
    assert route.lead_out > 200.0                         # to the straight at the end of the line
    n = int(20.0 / (r["s"][1] - r["s"][0]))
    assert np.all(np.abs(r["curvature"][:n]) < 1e-6)      # the first 20 m of the reverse pass are straight
    assert r["s"][-1] - r["s"][0] == pytest.approx(route.lead_out + (300.0 - 50.0) + route.lead_in, abs=0.1)
    # a stretch that ends on a straight: no lead-out
    assert build_route(line, (50.0, 590.0)).lead_out == 0.0
