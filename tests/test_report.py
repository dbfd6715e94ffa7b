"""``railwear report``: the study report of a sweep's results table (real files, real Kriging).

The study is synthetic but shaped like the paper's: total wear y = 1 + 5 (a − 1.02)² + 0.001 k
[mm²] on a 4 × 3 grid (a = 0.96 … 1.05, k_outer = 298, 498, 798 kN/m), a critical speed
40 + 300 (a − 0.96) km/h (≥ 61 from a = 1.03 on) and one failed run (005, a derailment).
"""
from __future__ import annotations

import contextlib
import csv
import io
import json

import numpy as np
import pytest
from conftest import require_reference

from railwear.cases.cli import main
from railwear.cases.study_report import (argmin_per_level, comparison_metrics, match_points,
                                         monotone_rise)

PNG = b"\x89PNG\r\n\x1a\n"
A_LEVELS = (0.96, 0.99, 1.02, 1.05)
K_LEVELS = (298.0, 498.0, 798.0)
FAILED = "005"
HEADER = ["run_id", "case", "a", "k_outer_kN_per_m", "status", "reason", "total_wear_area_mm2",
          "wear_area_mm2.1L", "wear_area_mm2.1R", "wear_area_mm2.2L", "wear_area_mm2.2R",
          "critical_speed_kmh", "mileage_km", "wall_time_s", "result_file"]
FILES = {"results.csv", "response_surface.png", "rmse_map.png", "constrained_surface.png",
         "report.json", "report.md", "comparison.csv", "comparison.png"}


def wear(a, k):
    return 1.0 + 5.0 * (a - 1.02) ** 2 + 0.001 * k


def write_study(folder, name="st"):
    """``<folder>/<name>_results.csv`` as ``railwear sweep`` writes it; returns its path and the
    complete runs' (a, k, y)."""
    rows, done = [], []
    for i, (a, k) in enumerate(((a, k) for a in A_LEVELS for k in K_LEVELS), start=1):
        rid = f"{i:03d}"
        if rid == FAILED:
            rows.append([rid, f"{name}_{rid}", a, k, "failed", "DerailmentError: derailed at km 4.2",
                         "", "", "", "", "", "", "", 12.5, ""])
            continue
        y = wear(a, k)
        rows.append([rid, f"{name}_{rid}", a, k, "complete", "", y, 0.3 * y, 0.3 * y, 0.2 * y,
                     0.2 * y, 40.0 + 300.0 * (a - 0.96), 2.5, 20.0 + i, f"{name}_{rid}.h5"])
        done.append((a, k, y))
    path = folder / f"{name}_results.csv"
    with path.open("w", newline="") as fh:
        w = csv.writer(fh, lineterminator="\n")
        w.writerow(HEADER)
        w.writerows([[repr(c) if isinstance(c, float) else c for c in r] for r in rows])
    return path, done


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    """One report of the synthetic study against a reference equal to its complete runs."""
    folder = tmp_path_factory.mktemp("study")
    table, done = write_study(folder)
    ref = folder / "same.csv"
    with ref.open("w", newline="") as fh:
        fh.write("# the study's own complete runs\n")
        w = csv.writer(fh, lineterminator="\n")
        w.writerow(["a", "k_outer_kN_per_m", "wear_area_mm2"])
        w.writerows([[repr(a), repr(k), repr(y)] for a, k, y in done])
    out = folder / "report"
    so, se = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(so), contextlib.redirect_stderr(se):
        rc = main(["report", str(table), "--out", str(out), "--reference", str(ref)])
    return {"folder": folder, "table": table, "out": out, "ref": ref, "rc": rc,
            "stdout": so.getvalue(), "stderr": se.getvalue()}


def test_report_writes_the_folder(study):
    out = study["out"]
    assert study["rc"] == 0
    assert {p.name for p in out.iterdir()} == FILES          # and no temporary files left
    for name in FILES:
        if name.endswith(".png"):
            data = (out / name).read_bytes()
            assert data[:8] == PNG and len(data) > 5000, name
    rows = list(csv.DictReader((out / "results.csv").open()))
    assert len(rows) == 12 and list(rows[0]) == HEADER       # every run, as read
    assert [r["status"] for r in rows].count("failed") == 1
    assert rows[4]["run_id"] == FAILED and rows[4]["reason"].startswith("DerailmentError")


def test_report_numbers(study):
    doc = json.loads((study["out"] / "report.json").read_text())
    assert doc["inputs"] == ["a", "k_outer_kN_per_m"] and doc["output"] == "total_wear_area_mm2"
    assert (doc["n_runs"], doc["n_complete"], doc["n_failed"]) == (12, 11, 1)
    assert doc["failed_run_ids"] == [FAILED]
    assert doc["failed_runs"][0]["reason"] == "DerailmentError: derailed at km 4.2"
    assert 0 <= doc["loo_rmse"] < 1e-3
    opt = doc["optimum"]
    # the true minimum is a = 1.02 at the smallest k; the Kriging optimum within ±0.005
    assert opt["a"] == pytest.approx(1.02, abs=0.005)
    assert opt["k_outer_kN_per_m"] == pytest.approx(298.0, abs=1.0)
    assert opt["value"] == pytest.approx(wear(1.02, 298.0), abs=2e-3)
    # default constraint (the table has critical_speed_kmh): 61 km/h needs a >= 1.03
    assert doc["constraint"]["column"] == "critical_speed_kmh" and doc["constraint"]["source"] == "default"
    co = doc["constrained_optimum"]
    assert co["constraint"]["active"] and co["constraint"]["value"] >= 61.0 - 1e-3
    assert co["x"]["a"] == pytest.approx(1.03, abs=0.003)
    wt = doc["wall_time_s"]
    assert wt["total"] == pytest.approx(12.5 + sum(20.0 + i for i in range(1, 13) if i != 5))
    assert wt["per_run"][FAILED] == 12.5 and len(wt["per_run"]) == 12


def test_report_says_the_failure_loudly(study):
    md = (study["out"] / "report.md").read_text()
    assert "WARNING: 1 of 12 runs FAILED" in md
    failed = md.split("## Failed runs")[1].split("##")[0]
    assert "| 005 | st_005 | failed | DerailmentError: derailed at km 4.2 |" in failed
    for section in ("## Optimum", "## Comparison with", "| unconstrained |", "| constrained ("):
        assert section in md
    # the command's own text report (stdout) and warning (stderr)
    assert "FAILED runs (not in the fit): 1 of 12" in study["stdout"]
    assert "005  st_005  failed: DerailmentError" in study["stdout"]
    assert "warning: 1 of 12 runs failed and are not in the fit: 005" in study["stderr"]


def test_comparison_with_itself_is_exact(study):
    doc = json.loads((study["out"] / "report.json").read_text())
    c = doc["comparison"]
    assert (c["n_reference_points"], c["n_compared"], c["n_from_runs"], c["n_predicted"]) == (11, 11, 11, 0)
    m = c["metrics"]
    assert m["mean_ratio"] == 1.0 and m["min_ratio"] == 1.0 and m["max_ratio"] == 1.0
    assert m["max_abs_difference"] == 0.0 and m["pearson"] == pytest.approx(1.0)
    mr = c["monotone_rise"]
    assert mr["along"] == "k_outer_kN_per_m" and mr["per"] == "a"
    assert mr["study"] == mr["reference"] == {"n_rising": 4, "n_levels": 4, "all": True}
    rows = c["argmin_per_level"]["rows"]
    assert [r["k_outer_kN_per_m"] for r in rows] == list(K_LEVELS)
    assert all(r["study_a"] == r["reference_a"] == 1.02 for r in rows)
    table = list(csv.DictReader((study["out"] / "comparison.csv").open()))
    assert len(table) == 11 and {r["source"] for r in table} == {"run"}
    assert all(float(r["difference"]) == 0.0 and float(r["ratio"]) == 1.0 for r in table)
    assert list(table[0]) == ["a", "k_outer_kN_per_m", "study_total_wear_area_mm2",
                              "reference_wear_area_mm2", "difference", "ratio", "source", "run_id"]


def test_paper_table3_as_reference(study, tmp_path):
    t3 = require_reference("paper", "table3_wear_area.csv")
    out = tmp_path / "vs_paper"
    rc = main(["report", str(study["table"]), "--out", str(out), "--reference", str(t3),
               "--constraint", "none", "-q"])
    assert rc == 0
    doc = json.loads((out / "report.json").read_text())
    assert doc["constraint"] is None and doc["constrained_optimum"] is None
    c = doc["comparison"]
    assert c["reference_output"] == "wear_area_mm2"       # its only non-input column
    # 72 points; a = 0.94, 0.95 lie outside the study's box (0.96 … 1.05): 10 × 6 = 60 compared,
    # 11 at runs of the study, the other 49 (also the failed run's point) predicted
    assert (c["n_reference_points"], c["n_outside_study_box"], c["n_compared"]) == (72, 12, 60)
    assert (c["n_from_runs"], c["n_predicted"]) == (11, 49)
    rows = list(csv.DictReader((out / "comparison.csv").open()))
    assert len(rows) == 60 and sum(r["source"] == "predicted" for r in rows) == 49
    failed_point = [r for r in rows if float(r["a"]) == 0.99 and float(r["k_outer_kN_per_m"]) == 498]
    assert failed_point[0]["source"] == "predicted" and failed_point[0]["run_id"] == ""
    m = c["metrics"]
    assert m["n"] == 60 and 0.5 < m["mean_ratio"] < 3.0 and -1 <= m["pearson"] <= 1
    # Table 3: least wear at a = 1.03 for every k_outer; wear rises with k_outer for every a
    assert {r["reference_a"] for r in c["argmin_per_level"]["rows"]} == {1.03}
    assert c["monotone_rise"]["reference"] == {"n_rising": 10, "n_levels": 10, "all": True}
    assert (out / "comparison.png").read_bytes()[:8] == PNG


def test_surrogate_csv_takes_the_inputs_from_the_results_beside_it(study, tmp_path, capsys):
    sur = study["folder"] / "st_surrogate.csv"
    rows = list(csv.DictReader(study["table"].open()))
    with sur.open("w", newline="") as fh:
        w = csv.writer(fh, lineterminator="\n")
        w.writerow(["a", "k_outer_kN_per_m", "total_wear_area_mm2"])
        w.writerows([[r["a"], r["k_outer_kN_per_m"], r["total_wear_area_mm2"]]
                     for r in rows if r["status"] == "complete"])
    rc = main(["report", str(sur), "--out", str(tmp_path / "r"), "-q"])
    cap = capsys.readouterr()
    assert rc == 0
    doc = json.loads((tmp_path / "r" / "report.json").read_text())
    assert doc["inputs"] == ["a", "k_outer_kN_per_m"] and "st_results.csv" in doc["inputs_from"]
    assert doc["n_runs"] == 11 and doc["constraint"] is None      # no critical_speed_kmh column
    assert "no column critical_speed_kmh" in doc["constraint_note"]
    assert any("FAILED" in w and FAILED in w for w in doc["warnings"])   # the sibling's failure
    assert "FAILED" in cap.err
    assert not (tmp_path / "r" / "constrained_surface.png").exists()


def _bad(args, capsys):
    rc = main(["report", *map(str, args)])
    err = capsys.readouterr().err.strip()
    return rc, err


def test_bad_input_is_one_line_and_exit_2(study, tmp_path, capsys):
    table, out = study["table"], tmp_path / "never"
    nowhere = tmp_path / "missing_results.csv"
    lone = tmp_path / "lone_surrogate.csv"
    lone.write_text("a,k_outer_kN_per_m,total_wear_area_mm2\n1,2,3\n2,3,4\n3,4,5\n4,5,7\n")
    ref_other = tmp_path / "other_inputs.csv"
    ref_other.write_text("profile_factor,k_spring,wear_area_mm2\n1.0,298,1.2\n")
    cases = [
        ([table, "--out", out, "--output", "wear_total_mm2"], [table.name, "'wear_total_mm2'"]),
        ([table, "--out", out, "--inputs", "a,k_spring"], [table.name, "'k_spring'"]),
        ([table, "--out", out, "--output", "reason"], [table.name, "'reason'", "not numeric"]),
        ([nowhere, "--out", out], [nowhere.name, "no such file"]),
        ([table, "--out", out, "--reference", ref_other], [ref_other.name, "missing input column 'a'"]),
        ([table, "--out", out, "--reference", tmp_path / "nope.csv"], ["nope.csv", "no such file"]),
        ([lone, "--out", out], [lone.name, "give --inputs"]),
        ([table, "--out", out, "--constraint", "critical_speed_kmh>>61"], ["--constraint"]),
    ]
    for args, words in cases:
        rc, err = _bad(args, capsys)
        assert rc == 2, (args, err)
        assert err.count("\n") == 0 and err.startswith("railwear report: error: "), err
        assert "Traceback" not in err
        for w in words:
            assert w in err, (w, err)
    assert not out.exists()                 # refused before anything is written


# ------------------------------------------------------------------------------- pure functions
def test_match_points_relative_tolerance():
    X = np.array([[1.02, 298.0], [0.96, 798.0]])
    P = np.array([[1.02 * (1 + 5e-7), 298.0], [0.96, 798.0 * (1 + 5e-6)], [0.96, 798.0]])
    np.testing.assert_array_equal(match_points(X, P), [0, -1, 1])


def test_comparison_numbers_small_cases():
    m = comparison_metrics([2.0, 4.0, 1.0], [1.0, 2.0, 0.0])
    assert m["mean_ratio"] == 2.0 and m["n"] == 3       # the ratio at reference 0 is left out
    assert m["max_abs_difference"] == 2.0
    assert comparison_metrics([1.0, 1.0], [1.0, 2.0])["pearson"] is None   # a constant side
    a = [1.0, 1.0, 1.0, 2.0, 2.0, 2.0]
    k = [300, 500, 700, 300, 500, 700]
    r = monotone_rise(a, k, [1, 2, 3, 3, 2, 4])
    assert (r["n_rising"], r["n_levels"], r["all"]) == (1, 2, False)
    rows = argmin_per_level(k, a, [1, 2, 3, 0.5, 2.5, 1])
    assert [(x["level"], x["argmin"]) for x in rows] == [(300, 2.0), (500, 1.0), (700, 2.0)]


def test_a_study_run_in_parts_is_joined(study, tmp_path, capsys):
    """Two tables of one study (a sweep and a second sweep that runs the failed point 005 again
    and, failing, point 001): the report fits all 12 points, takes 005 from its rerun and keeps
    001's earlier complete run; tables of another shape are refused in one line."""
    rows = list(csv.reader(study["table"].open()))
    header, body = rows[0], rows[1:]
    part1, part2 = tmp_path / "p1_results.csv", tmp_path / "p2_results.csv"
    a5, k5 = float(body[4][2]), float(body[4][3])
    y5 = wear(a5, k5)
    rerun = ["001", "p2_001", body[4][2], body[4][3], "complete", "", repr(y5), *[repr(0.25 * y5)] * 4,
             "45.0", "2.5", "30.0", "p2_001.h5"]
    refail = ["002", "p2_002", body[0][2], body[0][3], "failed", "DerailmentError: again", *[""] * 7,
              "9.0", ""]
    for path, part in ((part1, body[:6]), (part2, body[6:] + [rerun, refail])):
        with path.open("w", newline="") as fh:
            csv.writer(fh, lineterminator="\n").writerows([header, *part])
    out = tmp_path / "joined"
    so = io.StringIO()
    with contextlib.redirect_stdout(so):
        assert main(["report", str(part1), str(part2), "--out", str(out), "--constraint", "none"]) == 0
    doc = json.loads((out / "report.json").read_text())
    assert doc["tables"] == [str(part1), str(part2)]
    assert doc["table"] == f"{part1} + {part2}"
    assert (doc["n_runs"], doc["n_complete"], doc["n_failed"]) == (12, 12, 0)
    assert any("2 row(s) left out" in w and "p1_results.csv: 005" in w and "p2_results.csv: 002" in w
               for w in doc["warnings"]), doc["warnings"]
    got = {(float(r["a"]), float(r["k_outer_kN_per_m"])): r for r in csv.DictReader((out / "results.csv").open())}
    assert len(got) == 12 and got[(a5, k5)]["case"] == "p2_001"
    assert got[(float(body[0][2]), float(body[0][3]))]["status"] == "complete"
    assert doc["optimum"]["a"] == pytest.approx(1.02, abs=0.005)
    other = tmp_path / "other_results.csv"
    other.write_text(",".join(header[:6] + ["wear_total"] + header[7:]) + "\n" + ",".join(body[0]) + "\n")
    capsys.readouterr()
    rc, err = _bad([part1, other, "--out", tmp_path / "never"], capsys)
    assert rc == 2 and err.count("\n") == 0 and "other_results.csv" in err and "'wear_total'" in err, err


def test_fitted_noise_report_finds_the_noise_and_the_optimum(study, tmp_path):
    """A 6 × 4 study whose runs scatter by N(0, 0.01²) mm² about ``1 + 50 (a − 1.02)² + 0.001 k``
    (the a-effect 0.18 mm² at the box's edge, the k-effect 0.5): ``--noise fitted`` reports the
    scatter within 40 % (24 runs) and the optimum of the noise-free wear (a = 1.02 within 0.01,
    the softest k); the default report interpolates (noise std 0)."""
    header, rows = HEADER, []
    rng = np.random.default_rng(5)
    for i, (a, k) in enumerate(((a, k) for a in np.linspace(0.96, 1.08, 6) for k in (298.0, 498.0, 648.0, 798.0)),
                               start=1):
        y = float(1.0 + 50.0 * (a - 1.02) ** 2 + 0.001 * k + rng.normal(0.0, 0.01))
        rows.append([f"{i:03d}", f"n_{i:03d}", repr(float(a)), repr(k), "complete", "", repr(y),
                     *[repr(0.25 * y)] * 4, "70.0", "2.5", "20.0", f"n_{i:03d}.h5"])
    table = tmp_path / "n_results.csv"
    with table.open("w", newline="") as fh:
        csv.writer(fh, lineterminator="\n").writerows([header, *rows])
    out = tmp_path / "noisy"
    with contextlib.redirect_stdout(io.StringIO()) as so:
        assert main(["report", str(table), "--out", str(out), "--constraint", "none",
                     "--noise", "fitted"]) == 0
    doc = json.loads((out / "report.json").read_text())
    assert doc["kriging"]["noise"] == "fitted"
    assert 0.6 < doc["kriging"]["noise_std"] / 0.01 < 1.4
    assert doc["optimum"]["a"] == pytest.approx(1.02, abs=0.01)
    assert doc["optimum"]["k_outer_kN_per_m"] == pytest.approx(298.0, abs=5.0)
    assert "fitted noise std" in (out / "report.md").read_text()
    assert "noise std" in so.getvalue()
    plain = json.loads((study["out"] / "report.json").read_text())["kriging"]
    assert plain["noise"] == "none" and plain["noise_std"] == 0.0

