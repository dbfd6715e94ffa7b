"""Parameter sweeps (cases.sweep.*, ``railwear sweep``): expansion, resume, failures, Dask = serial.

The runs are tiny (tare wagon, 50 m of the R 300 m test curve, no irregularities, ~2 s each).
"""
from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import pytest

from railwear.cases.sweep.designs import expand
from railwear.cases.sweep.execution import checks_path, run_sweep
from railwear.cases.sweep.load import load_sweep
from railwear.cases.sweep.schema import SweepError
from railwear.cases.sweep.tables import read_table_h5

ROOT = Path(__file__).resolve().parents[1]
LINE = ROOT / "railwear" / "examples" / "curve_r300.csv"

TINY_CASE = f"""
[vehicle]
load = "tare"
[line]
file = "{LINE.as_posix()}"
stretch_km = [0.0, 0.05]
[track]
irregularity = "none"
[output]
figures = false
folder = "out/unused"
"""


def _case(tmp_path: Path) -> Path:
    p = tmp_path / "tiny.toml"
    p.write_text(TINY_CASE)
    return p


def _sweep(tmp_path: Path, body: str, name: str = "sw", folder: str = "runs") -> Path:
    _case(tmp_path)
    p = tmp_path / f"{name}.toml"
    p.write_text(f'base_case = "tiny.toml"\n{body}\n[execution]\nfolder = "{(tmp_path / folder).as_posix()}"\n')
    return p


# ---------------------------------------------------------------------------------------------
# expansion
# ---------------------------------------------------------------------------------------------
def test_paper_grid_expansion():
    sw = load_sweep(ROOT / "railwear" / "examples" / "paper_12x6.toml")
    runs = expand(sw)
    assert len(runs) == 72
    a = sorted({r.values["a"] for r in runs})
    k = sorted({r.values["k_outer_kN_per_m"] for r in runs})
    assert a == [round(0.94 + 0.01 * i, 2) for i in range(12)]  # exactly 0.95, not 0.9500000000000001
    assert k == [298.0 + 100 * i for i in range(6)]
    # first input varies slowest; ids, names, overrides
    assert [r.values["a"] for r in runs[:6]] == [0.94] * 6
    assert [r.values["k_outer_kN_per_m"] for r in runs[:6]] == k
    assert runs[0].run_id == "001" and runs[-1].name == "paper_12x6_072"
    assert runs[7].overrides == {"wheel.a": 0.95, "vehicle.k_outer_kN_per_m": 398.0}
    assert sw.base_case == (ROOT / "railwear" / "examples" / "ruebeland_study.toml").resolve()
    assert sw.checks is not None and sw.checks["stability"] is True    # the critical speed of every point


def test_demo_sweep_and_overrides():
    sw = load_sweep(ROOT / "railwear" / "examples" / "demo_3x2.toml")
    runs = expand(sw)
    assert len(runs) == 6
    assert runs[0].overrides["line.stretch_km"] == [0.0, 0.3]
    from railwear.cases.sweep.execution import build_run_case

    case = build_run_case(sw.base_case, runs[5].overrides, runs[5].name)
    assert case.name == "demo_3x2_006" and case.wheel.a == pytest.approx(1.03)
    assert case.vehicle.k_outer == pytest.approx(598e3) and case.line.stretch == (0.0, 300.0)


@pytest.mark.parametrize("kind", ["uniform", "lhs"])
def test_space_filling_designs(tmp_path, kind):
    body = """
[[parameters]]
path = "wheel.a"
bounds = [0.94, 1.05]
[[parameters]]
path = "vehicle.k_outer_kN_per_m"
bounds = [298.0, 798.0]
[design]
kind = "{kind}"
count = 9
seed = {seed}
"""
    r1 = expand(load_sweep(_sweep(tmp_path, body.format(kind=kind, seed=3), "s1")))
    r2 = expand(load_sweep(_sweep(tmp_path, body.format(kind=kind, seed=3), "s2")))
    r3 = expand(load_sweep(_sweep(tmp_path, body.format(kind=kind, seed=4), "s3")))
    assert len(r1) == 9
    pts = [(r.values["a"], r.values["k_outer_kN_per_m"]) for r in r1]
    assert pts == [(r.values["a"], r.values["k_outer_kN_per_m"]) for r in r2]  # seed reproducible
    assert all(0.94 <= a <= 1.05 and 298 <= k <= 798 for a, k in pts)
    assert len(set(pts)) == 9
    # each of the 9 strata of each input is hit once (Latin property; the GLP design has it too)
    for j, (lo, hi) in enumerate([(0.94, 1.05), (298.0, 798.0)]):
        strata = sorted(min(8, int((p[j] - lo) / (hi - lo) * 9)) for p in pts)
        assert strata == list(range(9))
    if kind == "lhs":
        assert pts != [(r.values["a"], r.values["k_outer_kN_per_m"]) for r in r3]


def test_list_designs_and_integer(tmp_path):
    zipped = expand(load_sweep(_sweep(tmp_path, """
[[parameters]]
path = "wheel.a"
values = [1.0, 1.02]
[[parameters]]
path = "wear.trips"
values = [1.0, 2.6]
integer = true
[design]
kind = "list"
""")))
    assert [r.overrides for r in zipped] == [{"wheel.a": 1.0, "wear.trips": 1}, {"wheel.a": 1.02, "wear.trips": 3}]
    pts = expand(load_sweep(_sweep(tmp_path, """
[[parameters]]
path = "wheel.a"
name = "factor"
bounds = [0.9, 1.1]
[[parameters]]
path = "wheel.profile"
values = ["x"]
[design]
kind = "list"
points = [[0.95, "S1002"], [1.05, "S1002A103"]]
""", "s2")))
    assert [r.values for r in pts] == [{"factor": 0.95, "profile": "S1002"}, {"factor": 1.05, "profile": "S1002A103"}]


@pytest.mark.parametrize("body, key, words", [
    ('[[parameters]]\npath = "wheel.a"\nbounds = [1.0, 1.1]\ncount = 2\nstep = 3', "parameters[0].step", "unknown key"),
    ('[[parameters]]\npath = "wheel.aa"\nbounds = [1.0, 1.1]\ncount = 2', "parameters[0].path", "did you mean 'a'"),
    ('[[parameters]]\npath = "wheel.a"\nbounds = [1.1, 1.0]\ncount = 2', "parameters[0].bounds", "must be <"),
    ('[[parameters]]\npath = "wheel.a"\nbounds = [1.0, 1.1]', "parameters[0].count", "needs count"),
    ('[[parameters]]\npath = "wheel.a"\nbounds = [1.0, 1.1]\n[design]\nkind = "lhs"', "design.count", "needs count"),
    ('[[parameters]]\npath = "wheel.a"\nvalues = [1.0]\n[design]\nkind = "grid"', "design.kind", "full-grid"),
    ('[[parameters]]\npath = "wheel.a"\nvalues = [1.0]\n[outputs]\nfields = ["wear"]', "outputs.fields[0]",
     "unknown summary field"),
    ('[[parameters]]\npath = "wheel.a"\nvalues = [1.0]\n[execution]\nretries = -1', "execution.retries", "greater than or equal to 0"),
    ('[[parameters]]\npath = "wheel.a"\nvalues = [1.0]\n[checks]\nstability = true\nv_end_kmh = 120.0',
     "checks.v_end_kmh", "must be below v_start_kmh"),
    ('[[parameters]]\npath = "wheel.a"\nvalues = [1.0]\n[checks]\nstabilty = true', "checks.stabilty", "unknown key"),
    ('[[parameters]]\npath = "wheel.a"\nvalues = [1.0]\n[checks]\nstability = true\nmax_restarts = -1',
     "checks.max_restarts", "greater than or equal to 0"),
    ('[[parameters]]\npath = "wheel.a"\nvalues = [1.0]\n[outputs]\nfields = ["critical_speed_kmh"]',
     "outputs.fields[0]", "[checks] stability = true"),
    # type errors in the case files' words (cases.validation, shared with the case schema)
    ('design = 5\n[[parameters]]\npath = "wheel.a"\nvalues = [1.0]', "design", "must be a table, got 5"),
    ('overrides = [1]\n[[parameters]]\npath = "wheel.a"\nvalues = [1.0]', "overrides",
     "must be a table, got an array"),
    ('parameters = []', "parameters", "must be an array of at least 1 values, got 0"),
    ('[[parameters]]\npath = "wheel.a"\nvalues = 5', "parameters[0].values", "must be an array, got 5"),
    ('[[parameters]]\npath = "wheel.a"\nvalues = [[1.0]]', "parameters[0].values[0]",
     "must be a valid number, got an array"),
])
def test_sweep_file_errors(tmp_path, body, key, words):
    p = tmp_path / "bad.toml"
    _case(tmp_path)
    p.write_text(f'base_case = "tiny.toml"\n{body}\n')
    with pytest.raises(SweepError) as err:
        load_sweep(p)
    msg = str(err.value)
    assert "\n" not in msg and msg.startswith(f"{p}: {key}: "), msg
    assert words in msg


def test_missing_base_case_and_cli_one_line(tmp_path):
    p = tmp_path / "bad.toml"
    p.write_text('base_case = "nope.toml"\n[[parameters]]\npath = "wheel.a"\nvalues = [1.0]\n')
    with pytest.raises(SweepError, match="base_case: case file not found"):
        load_sweep(p)
    out = subprocess.run([sys.executable, "-m", "railwear.cases.cli", "sweep", str(p)], capture_output=True, text=True)
    assert out.returncode == 2
    assert out.stderr.strip().count("\n") == 0 and "SweepError" in out.stderr and "base_case" in out.stderr


# ---------------------------------------------------------------------------------------------
# running (serial, resume, failures, Dask)
# ---------------------------------------------------------------------------------------------
GRID = """
[[parameters]]
path = "vehicle.k_outer_kN_per_m"
values = [498.0, 598.0]
[outputs]
fields = ["total_wear_area_mm2", "wear_area_mm2.1L", "mileage_km"]
"""


@pytest.fixture(scope="module")
def serial_run(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("serial")
    sw = load_sweep(_sweep(tmp, GRID))
    tables_seen = []       # the results table as it stands when each run arrives

    def seen(rec):
        lines = sw.table_paths()[0].read_text().splitlines()
        tables_seen.append([line.split(",")[1] for line in lines[1:]])

    res = run_sweep(sw, serial=True, progress=False, on_record=seen)
    res.tables_seen = tables_seen
    return sw, res


def _comparable(rows):
    return [{k: v for k, v in r.items() if k not in ("wall_time_s", "result_file")} for r in rows]


def test_serial_sweep_table(serial_run):
    sw, res = serial_run
    assert [r.status for r in res.records] == ["complete", "complete"], [r.reason for r in res.records]
    rows = res.rows()
    assert [r["k_outer_kN_per_m"] for r in rows] == [498.0, 598.0]
    assert all(r["total_wear_area_mm2"] > 0 and r["mileage_km"] == pytest.approx(0.05) for r in rows)
    csv_path, h5_path, sur_path = res.tables
    h5 = read_table_h5(h5_path)
    assert h5["case"] == ["sw_001", "sw_002"] and h5["status"] == ["complete"] * 2
    assert h5["total_wear_area_mm2"] == [r["total_wear_area_mm2"] for r in rows]
    header = csv_path.read_text().splitlines()[0].split(",")
    assert header[:4] == ["run_id", "case", "k_outer_kN_per_m", "status"]
    from railwear.surrogate.table import read_table

    t = read_table(sur_path)  # the numeric table feeds `railwear surrogate`
    assert t.columns == ("k_outer_kN_per_m", "total_wear_area_mm2", "wear_area_mm2.1L", "mileage_km")
    assert t.data.shape == (2, 4)
    for r in res.records:
        assert Path(r.result_file) == sw.folder_abs() / f"{r.spec.name}.h5"
    # the table is written after every run, not only at the end: a killed sweep keeps its rows
    assert res.tables_seen == [["sw_001"], ["sw_001", "sw_002"]]


def test_resume_repeats_only_the_lost_run(serial_run):
    sw, res = serial_run
    files = [Path(r.result_file) for r in res.records]
    mtime0 = files[0].stat().st_mtime_ns
    files[1].unlink()  # simulated interruption: run 002 was lost
    ran = []
    res2 = run_sweep(sw, serial=True, progress=False, on_record=lambda r: ran.append(r.spec.name))
    assert ran == ["sw_002"]
    assert [r.skipped for r in res2.records] == [True, False]
    assert files[0].stat().st_mtime_ns == mtime0 and files[1].is_file()
    assert _comparable(res2.rows()) == _comparable(res.rows())
    # everything complete now: nothing runs again
    ran.clear()
    res3 = run_sweep(sw, serial=True, progress=False, on_record=lambda r: ran.append(r.spec.name))
    assert ran == [] and res3.n_skipped == 2


CHECKED = GRID + """
[checks]
stability = true
v_start_kmh = 60.0
v_end_kmh = 40.0
deceleration = 2.0
hold_m = 20.0
"""


def test_sweep_with_stability_check_column_and_resume(tmp_path):
    """[checks] stability = true: every run also goes through the deceleration method (tare); its
    critical speed is the column critical_speed_kmh (within [v_end, v_start]), in the surrogate
    table too; the check results are kept beside the run, and a run without them runs again."""
    sw = load_sweep(_sweep(tmp_path, CHECKED))
    assert sw.outputs[-1] == "critical_speed_kmh" and sw.checks["load"] == "tare"
    res = run_sweep(sw, serial=True, progress=False)
    assert [r.status for r in res.records] == ["complete", "complete"], [r.reason for r in res.records]
    crit = [r.outputs["critical_speed_kmh"] for r in res.records]
    assert all(40.0 <= c <= 60.0 for c in crit), crit
    doc = json.loads(checks_path(sw.folder_abs(), "sw_001").read_text())
    assert doc["stability"]["load"] == "tare" and doc["stability"]["v_start_kmh"] == 60.0
    assert doc["stability"]["critical_speed_kmh"] == crit[0]
    from railwear.surrogate.table import read_table

    t = read_table(res.tables[2])
    assert t.columns[-1] == "critical_speed_kmh" and list(t.data[:, -1]) == crit
    checks_path(sw.folder_abs(), "sw_002").unlink()        # lost check result: that run again
    ran = []
    res2 = run_sweep(sw, serial=True, progress=False, on_record=lambda r: ran.append(r.spec.name))
    assert ran == ["sw_002"] and [r.outputs["critical_speed_kmh"] for r in res2.records] == crit


def test_failed_runs_are_recorded_and_others_complete(tmp_path):
    """A run that fails (a 1400 mm gauge, narrower than the wheelset's flange spacing: it cannot
    run on its treads, found when its contact tables are built) is recorded failed with its
    reason; the others complete. (Values the case schema rejects never reach a run: the sweep is
    refused at load time.)"""
    sw = load_sweep(_sweep(tmp_path, """
[[parameters]]
path = "wheel.a"
values = [1.0, 1.0, 1.02]
[[parameters]]
path = "track.gauge_mm"
values = [1435.0, 1400.0, 1435.0]
[design]
kind = "list"
[overrides.vehicle]
load = "laden"
"""))
    res = run_sweep(sw, serial=True, progress=False)
    st = [r.status for r in res.records]
    assert st == ["complete", "failed", "complete"]
    r1 = res.records[1]
    assert "SimulationError: gauge: wheelset 1: " in r1.reason and "narrower than the flange spacing" in r1.reason
    assert math.isnan(r1.outputs["total_wear_area_mm2"]) and res.records[0].outputs["total_wear_area_mm2"] > 0
    h5 = read_table_h5(res.tables[1])
    assert h5["status"] == st and h5["reason"][1] == r1.reason
    sur = res.tables[2].read_text().splitlines()
    assert len(sur) == 3  # header + the two complete runs
    assert sur[0] == "a,gauge_mm,total_wear_area_mm2,mileage_km"


def test_missing_line_file_of_a_run_is_refused_at_load(tmp_path):
    with pytest.raises(SweepError, match=r"parameters\[0\]\.values: run 2: .*missing_line.csv"):
        load_sweep(_sweep(tmp_path, f"""
[[parameters]]
path = "line.file"
values = ["{LINE.as_posix()}", "missing_line.csv"]
[design]
kind = "list"
"""))


def test_crash_is_retried_then_recorded(tmp_path, monkeypatch):
    import railwear.cases.sweep.execution as mod
    calls = []

    def boom(*args, **kw):
        calls.append(args[2])
        raise RuntimeError("worker lost")

    monkeypatch.setattr(mod, "execute_run", boom)
    sw = load_sweep(_sweep(tmp_path, '[[parameters]]\npath = "wheel.a"\nvalues = [1.0]\n'))
    res = run_sweep(sw, serial=True, progress=False)
    assert calls == ["sw_001", "sw_001"]  # retries = 1 by default
    assert res.records[0].status == "failed" and "RuntimeError: worker lost (after 2 attempt(s))" in res.records[0].reason


def test_dask_local_cluster_matches_serial(serial_run, tmp_path):
    sw_serial, res_serial = serial_run
    sw = load_sweep(_sweep(tmp_path, GRID))
    res = run_sweep(sw, workers=2, progress=False)
    assert res.mode == "local-cluster" and res.n_workers == 2
    assert _comparable(res.rows()) == _comparable(res_serial.rows())
    assert all(Path(r.result_file).parent == sw.folder_abs() for r in res.records)


@pytest.mark.parametrize("body, key, words", [
    ('[[parameters]]\npath = "wheel.a"\nvalues = [1.0, 1.0]\n[design]\nkind = "list"', "design",
     "run 2 repeats run 1"),
    ('[[parameters]]\npath = "wheel.a"\nbounds = [0.9, 1.1]\n[design]\nkind = "list"\npoints = [[1.0], [1.0]]',
     "design", "run 2 repeats run 1"),
    ('[[parameters]]\npath = "wheel.a"\nbounds = [0.9, 1.1]\n[design]\nkind = "list"\npoints = []', "design",
     "no runs"),
    ('[[parameters]]\npath = "wheel.a"\nvalues = ["big"]\n[design]\nkind = "list"', "parameters[0].values",
     "valid number"),
    ('[[parameters]]\npath = "wheel.a"\nbounds = [0.5, 1.1]\n[design]\nkind = "lhs"\ncount = 5',
     "parameters[0].bounds", "greater than or equal to 0.9"),
    ('[[parameters]]\npath = "vehicle.k_outer_kN_per_m"\nbounds = [-100, 500]\n[design]\nkind = "lhs"\ncount = 5',
     "parameters[0].bounds", "greater than or equal to 100"),
    ('[[parameters]]\npath = "wheel.a"\nbounds = [0.95, 1.05]\n[design]\nkind = "list"\npoints = [[1.0], ["x"]]',
     "design.points[1][0]", "valid number"),
])
def test_sweep_design_checked_before_running(tmp_path, body, key, words):
    """Duplicate or empty designs and values the case schema rejects are refused at load time
    (so also by --dry-run), naming the sweep-file key."""
    p = _sweep(tmp_path, body)
    with pytest.raises(SweepError) as err:
        load_sweep(p)
    msg = str(err.value)
    assert "\n" not in msg and msg.startswith(f"{p}: {key}: "), msg
    assert words in msg


def test_the_study_case_is_the_whole_line_case_with_one_pass_per_trip():
    """ruebeland_study.toml (the base of paper_12x6 / paper_adaptive) differs from
    ruebeland_s1002.toml in the wear step alone, so that the study's difference from the paper's
    0.01 mm steps is the step's (benchmarks/bench_study_step.py); and its step is above the peak
    depth of one trip on the line (0.035-0.045 mm), i.e. one dynamics pass per trip."""
    import tomllib

    ex = ROOT / "railwear" / "examples"
    study = tomllib.loads((ex / "ruebeland_study.toml").read_text(encoding="utf-8"))
    paper = tomllib.loads((ex / "ruebeland_s1002.toml").read_text(encoding="utf-8"))
    assert study["wear"].pop("step_mm") >= 0.1
    assert paper["wear"].get("step_mm", 0.01) == 0.01
    study.pop("output"), paper.pop("output")
    assert study == paper
