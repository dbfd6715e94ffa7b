"""Result files and their read API: one HDF5 convention (railwear.hdf5), ``railwear.open_result``,
failed runs that keep their histories, refusal of foreign and newer files, dimension scales."""
from __future__ import annotations

import dataclasses
import math
import re
from pathlib import Path

import h5py
import numpy as np
import pytest

import railwear
from railwear import hdf5 as rh5
from railwear.cases.cli import main
from railwear.cases.config import load_case
from railwear.cases.results import read_summary
from railwear.cases.run import run_case
from railwear.hdf5 import ResultFileError

ROOT = Path(__file__).resolve().parents[1]
LINE = ROOT / "railwear" / "examples" / "curve_r300.csv"
WHEELS = ["1L", "1R", "2L", "2R", "3L", "3R", "4L", "4R"]
#: 60 m straight, a 40 m clothoid into an uncanted R 150 m right-hand arc, all at 100 km/h
OVERTURN_LINE = """kind,length_m,radius_m,superelevation_mm,inclination,speed_kmh
straight,60,,0,1:40,100
clothoid,40,-150,0,1:40,100
arc,200,-150,0,1:40,100
"""


def _case(folder: Path, km: float, gauge_mm: float = 1435.0, step_halvings: int = 1, line: Path = LINE):
    """A short case on the R 300 m test line (its first 100 m are straight)."""
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / "rt.toml"
    path.write_text(f"""
[vehicle]
load = "laden"
[wheel]
profile = "S1002"
[line]
file = "{line.as_posix()}"
stretch_km = [0.0, {km}]
[track]
irregularity = "none"
gauge_mm = {gauge_mm}
[contact]
fastrip_grid = [20, 20]
[solver]
step_halvings = {step_halvings}
[output]
folder = "{(folder / 'out').as_posix()}"
figures = false
""")
    return load_case(path)


@pytest.fixture(scope="module")
def straight_run(tmp_path_factory):
    """60 m of straight track, one wear iteration (a real Exudyn + FaStrip + USFD run)."""
    case = _case(tmp_path_factory.mktemp("straight"), km=0.06)
    return run_case(case, quiet=True)


@pytest.fixture(scope="module")
def derailed_run(tmp_path_factory):
    """The laden wagon at 100 km/h into an R 150 m curve without cant (5.1 m/s² lateral, beyond
    its overturning limit of ≈ 3.7 m/s²): the inner wheel of the leading wheelset lifts off the
    rail in the transition and the run fails with a DerailmentError. No retry at half the step
    (tests/test_step_retry.py): the history is that of the first failure."""
    folder = tmp_path_factory.mktemp("derail")
    line = folder / "overturn.csv"
    line.write_text(OVERTURN_LINE)
    case = _case(folder, km=0.3, step_halvings=0, line=line)
    return run_case(case, quiet=True)


# ----------------------------------------------------------------------------------------------
def test_round_trip_of_a_complete_run(straight_run):
    s = straight_run
    assert s.status == "complete", s.reason
    r = railwear.open_result(s.result_file)
    m = r.meta
    assert (m.status, m.case_name, m.format_version, m.n_iterations) == ("complete", "rt", rh5.FORMAT_VERSION, 1)
    assert m.railwear_version == railwear.__version__ and "[vehicle]" in m.case_toml
    assert m.created.endswith("+00:00")               # UTC
    assert m.mileage_m == pytest.approx(60.0, rel=0.02)
    assert r.wheels == tuple(WHEELS) and r.history is None and not r.failed
    n = r.y.size
    assert n == 1201 and r.y[0] == pytest.approx(-0.065) and r.y[-1] == pytest.approx(0.060)
    assert r.profiles.dr.shape == (2, 8, n) and r.profiles.flange.shape == (2, 8, 3)
    assert r.wear.depth.shape == (1, 8, n) and r.wear.direction == ("forward",)
    # the same numbers as the run's own summary (mm²) and as the file's summary group
    np.testing.assert_allclose(r.wear.total_area * 1e6, [s.wear_area_mm2[w] for w in WHEELS], rtol=1e-12)
    with h5py.File(s.result_file, "r") as f:
        np.testing.assert_array_equal(r.wear.total_depth, f["summary/depth"][()])
        np.testing.assert_array_equal(r.profiles.dr[-1], f["summary/final_dr"][()])
    # worn = initial minus wear: the radius only decreases, by at most the applied depth (+ smoothing)
    d = r.profiles.dr[0] - r.profiles.dr[1]
    assert np.all(d >= -1e-12) and d.max() == pytest.approx(r.wear.total_depth.max(), rel=0.05)
    # straight, ideal track, symmetric wagon: left and right wheels wear alike (within 0.1 %)
    a = r.wear.total_area
    np.testing.assert_allclose(a[0::2], a[1::2], rtol=1e-3)
    # a new S1002 profile: Sh 28 mm, Sd 32.5 mm (EN 15313) before the run
    np.testing.assert_allclose(r.profiles.sh[0], 28e-3, atol=0.05e-3)
    np.testing.assert_allclose(r.profiles.sd[0], 32.5e-3, atol=0.1e-3)
    # the stored contact samples: thinned by 10, loaded patches
    smp = r.samples
    assert r.samples_thin == 10 and smp.normal_force.shape[1:] == (8, 3)
    assert np.all(smp.normal_force[smp.valid] > 0) and smp.n_samples > 5
    # on straight, ideal track each wheel carries its static load (vertical part of the patch forces)
    from railwear.wagon_model.parameters import SgnssWagon

    q = np.where(smp.valid, smp.normal_force * np.cos(smp.contact_angle), 0.0).sum(axis=2)
    assert np.median(q) == pytest.approx(SgnssWagon("laden").static_wheel_load, rel=0.1)
    # read_summary (railwear show) reads the new layout
    rs = read_summary(s.result_file)
    assert rs.n_iterations == 1 and rs.wear_area_mm2 == s.wear_area_mm2


def test_dimension_scales_attached(straight_run):
    with h5py.File(straight_run.result_file, "r") as f:
        assert f.attrs["format"] == "railwear" and f.attrs["kind"] == "run"
        assert int(f.attrs["format_version"]) == rh5.FORMAT_VERSION
        assert [v.decode() for v in f["wheel"][()]] == WHEELS
        for path, names in (("initial/dr", ("wheel", "y")), ("iterations/depth", ("iteration", "wheel", "y")),
                            ("iterations/flange", ("iteration", "wheel", "flange_measure")),
                            ("summary/wear_area_m2", ("wheel",)), ("samples/normal_force", ("time", "wheel", "patch"))):
            ds = f[path]
            assert rh5.dim_names(ds) == names, path
            for i, name in enumerate(names):
                assert ds.dims[i][0].attrs["NAME"].decode() == name
        assert f["iterations/depth"].dims[2][0].name == "/y"
        assert f["iterations/depth"].dims[1][0].name == "/wheel"
        assert f["samples/normal_force"].dims[0][0].name == "/samples/time"
        # no JSON blobs, no comma-joined names
        assert not any(isinstance(v, str) and v.startswith("{") for v in f.attrs.values())


def test_failed_run_keeps_its_history(derailed_run):
    s = derailed_run
    assert s.status == "failed" and "DerailmentError" in s.reason
    r = railwear.open_result(s.result_file)
    assert r.failed and r.meta.n_iterations == 0 and "DerailmentError" in r.meta.reason
    h = r.history
    assert h is not None and h.iteration == 0 and h.status == "failed"
    assert h.message in r.meta.reason
    m = h.time.size
    assert m >= 5 and h.Y.shape == (m, 8) and h.Q.shape == (m, 8) and h.wheel_lift.shape == (m, 8)
    assert h.wheelset_y.shape == (m, 4)
    # a wear run records the contact samples only (memory flat in line length, issue 15): the
    # history keeps Y, Q, wheel lift and the wheelset motion, not the whole element record
    assert h.record is None
    with pytest.raises(KeyError, match="Y, Q and wheel lift only"):
        h.field("normal_force")
    assert np.all(np.diff(h.time) > 0) and np.all(np.diff(h.s) >= 0)
    # the history ends at the failure: the wheel named in the reason ("wheel 1L lifted 35.7 mm off
    # the rail (limit 28.0 mm)") has that lift in the last sample, beyond the limit, and no load
    match = re.search(r"wheel (\d[LR]) lifted ([\d.]+) mm off the rail \(limit ([\d.]+) mm\)", h.message)
    assert match, h.message
    w = r.wheel_index(match.group(1))
    assert h.wheel_lift[-1, w] * 1e3 == pytest.approx(float(match.group(2)), abs=0.05)
    assert h.wheel_lift[-1, w] > float(match.group(3)) * 1e-3 and h.Q[-1, w] == 0.0
    # the initial profiles are there (the partial wear loop), but no wear was applied
    assert r.profiles.dr.shape[0] == 1 and r.wear.depth.shape[0] == 0
    with h5py.File(s.result_file, "r") as f:
        assert f["history/Y"].dims[0][0].name == "/history/time"
        assert f["history/Y"].dims[1][0].name == "/wheel"
        assert "record" not in f["history"]


def test_injected_failure_keeps_completed_iterations(tmp_path):
    """A run that fails after its first iteration (the loop's failure path) keeps that iteration."""
    s = run_case(_case(tmp_path, km=0.06), quiet=True, fail_after=1)
    assert s.status == "failed" and s.n_iterations == 1
    r = railwear.open_result(s.result_file)
    assert r.meta.n_iterations == 1 and r.wear.depth.shape[0] == 1 and r.wear.total_area.sum() > 0
    assert r.history is None                 # a wear-side failure: no dynamics to keep


def test_contact_failure_inside_the_loop_writes_a_failed_result(tmp_path, monkeypatch):
    """A ContactError of the worn profiles (here: in the profile update) is a failed run with its
    result file, not an escaping exception that leaves only the checkpoint."""
    from railwear.contact.errors import ContactError
    from railwear.wear import loop as loop_mod

    calls = {"n": 0}
    real = loop_mod.update_profiles

    def failing_update(*args, **kwargs):
        calls["n"] += 1
        if calls["n"] == 1:
            raise ContactError("no rigid contact at y = 9 mm on the worn profile")
        return real(*args, **kwargs)

    monkeypatch.setattr(loop_mod, "update_profiles", failing_update)
    s = run_case(_case(tmp_path, km=0.06), quiet=True)
    assert s.status == "failed" and "ContactError" in s.reason and s.n_iterations == 0
    r = railwear.open_result(s.result_file)
    assert r.failed and "no rigid contact" in r.meta.reason and r.profiles.dr.shape[0] == 1


def test_notebook_style(straight_run, derailed_run):
    """What a notebook does: open, plot into the user's Axes, read a failed run's history."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    backend = matplotlib.get_backend()
    fig, (ax0, ax1) = plt.subplots(1, 2)
    r = railwear.open_result(straight_run.result_file)
    lines = [ax0.plot(r.y * 1e3, r.wear.total_depth[i] * 1e6, label=w)[0] for i, w in enumerate(r.wheels)]
    assert len(ax0.get_lines()) == 8
    np.testing.assert_allclose(lines[0].get_ydata().max(), r.wear.total_depth[0].max() * 1e6)
    h = railwear.open_result(derailed_run.result_file).history
    ax1.plot(h.s, h.wheel_lift * 1e3)
    assert len(ax1.get_lines()) == 8 and matplotlib.get_backend() == backend
    plt.close(fig)


def test_to_xarray(straight_run, derailed_run):
    xr = pytest.importorskip("xarray")
    ds = railwear.open_result(straight_run.result_file).to_xarray()
    assert isinstance(ds, xr.Dataset)
    assert list(ds["wheel"].values) == WHEELS and ds.sizes["iteration"] == 2 and ds.sizes["y"] == 1201
    np.testing.assert_allclose(ds["depth"].sum("iteration").sel(wheel="1L").values,
                               railwear.open_result(straight_run.result_file).wear.total_depth[0])
    assert float(ds["mileage_m"][-1]) == pytest.approx(60.0, rel=0.02)
    hx = railwear.open_result(derailed_run.result_file).history.to_xarray()
    assert hx["Y"].dims == ("time", "wheel")


def test_to_xarray_without_xarray_names_the_extra(straight_run, monkeypatch):
    import sys

    monkeypatch.setitem(sys.modules, "xarray", None)     # as if not installed
    with pytest.raises(ImportError, match=r"railwear\[xarray\]"):
        railwear.open_result(straight_run.result_file).to_xarray()


# ----------------------------------------------------------------------------------------------
# refusals: foreign files, newer formats, other kinds (no simulation needed)
# ----------------------------------------------------------------------------------------------
def test_foreign_hdf5_refused(tmp_path, capsys):
    p = tmp_path / "foreign.h5"
    with h5py.File(p, "w") as f:
        f["x"] = np.arange(3)
    with pytest.raises(ResultFileError, match="not a railwear result file: no format attribute"):
        railwear.open_result(p)
    with pytest.raises(ResultFileError, match="not a railwear result file"):
        read_summary(p)
    (tmp_path / "text.h5").write_text("not hdf5")
    with pytest.raises(ResultFileError, match="not a railwear result file"):
        railwear.open_result(tmp_path / "text.h5")
    with pytest.raises(FileNotFoundError):
        railwear.open_result(tmp_path / "missing.h5")
    assert main(["show", str(p)]) == 2
    err = capsys.readouterr().err.strip()
    assert "no format attribute" in err and "\n" not in err
    assert main(["plot", str(p)]) == 2


def _minimal(path, kind="run", version=None):
    with rh5.create(path, kind) as f:
        if version is not None:
            f.attrs["format_version"] = version
            f.attrs["railwear_version"] = "9.9.0"
    return path


def test_newer_format_version_refused(tmp_path):
    p = _minimal(tmp_path / "new.h5", version=rh5.FORMAT_VERSION + 1)
    msg = (f"written by railwear 9.9.0 with format {rh5.FORMAT_VERSION + 1}; this railwear "
           f"({railwear.__version__}) reads format <= {rh5.FORMAT_VERSION}; upgrade railwear")
    with pytest.raises(ResultFileError) as err:
        railwear.open_result(p)
    assert msg in str(err.value) and err.value.field == "format_version"
    with pytest.raises(ResultFileError, match="upgrade"):
        read_summary(p)


def test_other_kind_refused(tmp_path):
    p = _minimal(tmp_path / "sweep.h5", kind="sweep")
    with pytest.raises(ResultFileError, match="a railwear 'sweep' file, expected run"):
        railwear.open_result(p)
    with pytest.raises(ValueError, match="kind"):
        rh5.create(tmp_path / "x.h5", "table")


def test_convention_root_attributes(tmp_path):
    import datetime as dt

    p = _minimal(tmp_path / "c.h5", kind="check")
    with rh5.open_file(p) as f:
        assert f.attrs["format"] == "railwear" and f.attrs["kind"] == "check"
        created = dt.datetime.fromisoformat(f.attrs["created"])
        assert created.utcoffset() == dt.timedelta(0)
        assert abs((dt.datetime.now(dt.timezone.utc) - created).total_seconds()) < 60


def test_mapping_round_trip(tmp_path):
    """Structured metadata as groups/attributes/datasets, not JSON: what goes in comes out."""
    values = {"profile": "S1002", "speed_kmh": 5.0, "n": 3, "ok": True, "missing": None,
              "speeds_kmh": [5.0, 10.0], "with_gap": [1.0, None], "names": ["a", "b"],
              "shims": {"front_mm": 2.0, "rear_mm": 0.0}, "nan": math.nan,
              "restarts": [{"v_start_kmh": 110.0, "message": "derailed"}, {"v_start_kmh": 100.0, "message": ""}],
              "no_restarts": []}
    with rh5.create(tmp_path / "m.h5", "check") as f:
        rh5.write_mapping(f.create_group("values"), values)
    with rh5.open_file(tmp_path / "m.h5") as f:
        back = rh5.read_mapping(f["values"])
    assert back["profile"] == "S1002" and back["n"] == 3 and back["ok"] is True and back["missing"] is None
    assert back["speeds_kmh"].tolist() == [5.0, 10.0] and math.isnan(back["with_gap"][1])
    assert back["names"] == ["a", "b"] and back["shims"] == {"front_mm": 2.0, "rear_mm": 0.0}
    assert math.isnan(back["nan"])
    assert back["restarts"] == values["restarts"] and len(back["no_restarts"]) == 0


# ----------------------------------------------------------------------------------------------
# the same convention in the sweep table and the check file (writers fed directly: no runs)
# ----------------------------------------------------------------------------------------------
def test_sweep_table_convention(tmp_path):
    from railwear.cases.sweep.designs import expand
    from railwear.cases.sweep.execution import RunRecord
    from railwear.cases.sweep.load import load_sweep
    from railwear.cases.sweep.tables import read_table_h5, write_tables

    sw = load_sweep(ROOT / "railwear" / "examples" / "demo_3x2.toml")
    sw = dataclasses.replace(sw, folder=tmp_path)
    specs = expand(sw)[:3]
    recs = [RunRecord(sp, "complete" if i != 1 else "failed", "" if i != 1 else "DerailmentError: x",
                      {f: (float(i + 1) if i != 1 else math.nan) for f in sw.outputs}, 1.5 * i, f"r{i}.h5")
            for i, sp in enumerate(specs)]
    _, h5_path, _ = write_tables(sw, recs)
    with rh5.open_file(h5_path, kind="sweep") as f:
        assert rh5.strings(f["run"]) == [sp.run_id for sp in specs]
        cols = rh5.strings(f["columns"])
        assert cols[:2] == ["run_id", "case"] and rh5.strings(f["outputs"]) == list(sw.outputs)
        for c in cols:
            assert f["table"][c].dims[0][0].name == "/run", c
        assert rh5.text(f["sweep_toml"]) == sw.text and "base_case" in sw.text
    t = read_table_h5(h5_path)
    assert t["status"] == ["complete", "failed", "complete"] and t["reason"][1] == "DerailmentError: x"
    out0 = sw.outputs[0]
    assert t[out0][0] == 1.0 and math.isnan(t[out0][1])
    with pytest.raises(ResultFileError, match="a railwear 'sweep' file, expected run"):
        railwear.open_result(h5_path)


def test_check_file_convention(tmp_path):
    from railwear.cases.checks import CheckResult, read_hdf5, write_hdf5

    case = load_case(ROOT / "railwear" / "examples" / "check_s1002.toml")
    s = np.linspace(0.0, 100.0, 11)
    twist = CheckResult("twist", {"profile": "S1002", "max_y_over_q": 0.42, "shims_used": "standard",
                                  "shims_standard": {"1_mm": 2.0}, "message": None},
                        True, 3.0, {"s": s, "wheel_lift": np.zeros((11, 8)), "Q": np.ones((11, 8))},
                        ["note one"])
    lin = CheckResult("linear", {"speeds_kmh": [5.0, 10.0], "critical_speed_kmh": None,
                                 "friction": {"detection": "unstable at all speeds"}},
                      None, 1.0, {"speed": np.array([5.0, 10.0]) / 3.6, "damping_ratio": np.array([-0.1, -0.2])})
    p = tmp_path / "c_check.h5"
    write_hdf5(p, case, [twist, lin])
    with h5py.File(p, "r") as f:
        assert f.attrs["kind"] == "check" and f.attrs["created"].endswith("+00:00")
        assert "values_json" not in f["twist"].attrs
        assert f["twist/Q"].dims[0][0].name == "/twist/s"
        assert f["linear/damping_ratio"].dims[0][0].name == "/linear/speed"
    back = read_hdf5(p)
    assert back["case_name"] == case.name
    assert back["twist"]["passed"] is True and back["twist"]["verdict"] == "pass"
    assert back["twist"]["values"]["max_y_over_q"] == 0.42 and back["twist"]["values"]["message"] is None
    assert back["twist"]["values"]["shims_standard"] == {"1_mm": 2.0} and back["twist"]["notes"] == ["note one"]
    assert back["linear"]["passed"] is None and back["linear"]["verdict"] == "none"
    assert back["linear"]["values"]["friction"]["detection"] == "unstable at all speeds"
    np.testing.assert_array_equal(back["linear"]["series"]["damping_ratio"], [-0.1, -0.2])
