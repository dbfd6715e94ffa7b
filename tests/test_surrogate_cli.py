"""End-to-end tests of ``railwear surrogate`` on the paper's Table 3 (and bad input)."""
from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from conftest import PROJECT_ROOT, require_reference

from railwear.cases.cli import main
from railwear.surrogate import KrigingSurrogate, SurrogateError

KEYS = {"theta", "loo_rmse", "predictions", "optimum", "infill"}
PNG = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def paper_files():
    return (require_reference("paper", "table3_wear_area.csv"),
            require_reference("paper", "table4_validation.csv"))


def test_cli_paper_table_end_to_end(paper_files, tmp_path, capsys):
    t3, t4 = paper_files
    out, plots = tmp_path / "res" / "surrogate.json", tmp_path / "figs"
    out.parent.mkdir()          # --json never creates its folder (issue 18); --plot does
    rc = main(["surrogate", str(t3), "--inputs", "a,k_outer_kN_per_m", "--output", "wear_area_mm2",
               "--predict", str(t4), "--observed", "wear_area_ksm_mm2", "--optimum",
               "--infill", "3", "--plot", str(plots), "--json", str(out), "--seed", "41"])
    assert rc == 0
    text = capsys.readouterr().out
    assert "theta" in text and "leave-one-out" in text and "optimum" in text
    doc = json.loads(out.read_text())
    assert KEYS <= set(doc)
    assert len(doc["theta"]) == 2 and all(t > 0 for t in doc["theta"])
    assert np.isfinite(doc["loo_rmse"]) and 0 < doc["loo_rmse"] < 0.1
    preds = doc["predictions"]
    assert len(preds) == 5
    for row in preds:
        assert {"a", "k_outer_kN_per_m", "value", "mse"} <= set(row) and row["mse"] >= 0
        assert abs(row["error_percent"]) < 3.0  # vs the paper's Kriging column
    np.testing.assert_allclose([r["value"] for r in preds], [1.071, 1.105, 0.766, 0.807, 0.711],
                               atol=6e-4)
    opt = doc["optimum"]
    assert 1.02 <= opt["a"] <= 1.04 and 298 <= opt["k_outer_kN_per_m"] <= 308
    assert opt["value"] == pytest.approx(0.553, abs=0.003)
    assert len(doc["infill"]) == 3
    for row in doc["infill"]:
        assert 0.94 <= row["a"] <= 1.05 and 298 <= row["k_outer_kN_per_m"] <= 798
    for name in ("surrogate_response.png", "surrogate_rmse.png"):
        data = (plots / name).read_bytes()
        assert data[:8] == PNG and len(data) > 5000
    # atomic writes leave no temporary files behind
    assert sorted(p.name for p in plots.iterdir()) == ["surrogate_response.png",
                                                        "surrogate_rmse.png"]
    assert [p.name for p in out.parent.iterdir()] == ["surrogate.json"]


def test_cli_prefix_names_and_options(paper_files, tmp_path):
    t3, _ = paper_files
    out = tmp_path / "r.json"
    rc = main(["surrogate", str(t3), "--inputs", "a,k_outer", "--output", "wear_area",
               "--poly", "linear", "--corr", "matern52", "--noise", "fitted", "--json", str(out)])
    assert rc == 0
    doc = json.loads(out.read_text())
    assert doc["inputs"] == ["a", "k_outer_kN_per_m"] and doc["output"] == "wear_area_mm2"
    assert doc["options"]["poly"] == "linear" and doc["options"]["corr"] == "matern52"
    # Table 3 is a smooth table of simulations: a fitted noise of less than 1 % of its range
    assert doc["options"]["noise"] == "fitted"
    assert 0 <= np.sqrt(doc["noise_variance"]) < 0.01 * np.ptp([2.0, 4.6])
    assert doc["predictions"] == [] and doc["optimum"] is None and doc["infill"] == []
    assert doc["constraint"] is None and doc["constrained_optimum"] is None


@pytest.mark.parametrize("args, words", [
    (["--inputs", "a,k_spring", "--output", "wear_area_mm2"], ["missing", "k_spring"]),
    (["--inputs", "a,k_outer", "--output", "a"], ["both an input and the output"]),
])
def test_cli_bad_columns_one_line(paper_files, capsys, args, words):
    t3, _ = paper_files
    rc = main(["surrogate", str(t3), *args])
    assert rc == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and err.startswith("railwear surrogate: error: SurrogateError")
    assert all(w in err for w in words) and str(t3) in err


def test_cli_bad_table_one_line(tmp_path, capsys):
    p = tmp_path / "bad.csv"
    p.write_text("x,y,out\n0,0,1\n0,1,\n1,0,2\n1,1,3\n")
    assert main(["surrogate", str(p), "--inputs", "x,y", "--output", "out"]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "out" in err and "row 3" in err
    assert main(["surrogate", str(tmp_path / "nope.csv"), "--inputs", "x", "--output", "y"]) == 2


def test_installed_console_script(paper_files, tmp_path):
    exe = PROJECT_ROOT / ".venv" / "bin" / "railwear"
    if not exe.exists():
        exe = Path(sys.executable).with_name("railwear")
    if not exe.exists():
        pytest.skip("railwear console script not installed (pip install -e .)")
    t3, t4 = paper_files
    out = tmp_path / "r.json"
    res = subprocess.run([str(exe), "surrogate", str(t3), "--inputs", "a,k_outer_kN_per_m",
                          "--output", "wear_area_mm2", "--predict", str(t4), "--optimum",
                          "--json", str(out)], capture_output=True, text=True, timeout=120)
    assert res.returncode == 0, res.stderr
    doc = json.loads(out.read_text())
    assert KEYS <= set(doc) and len(doc["predictions"]) == 5


# ------------------------------------------------------------------------------ --constraint
def _speed(ua, uk):
    """Monotone 'critical speed' [km/h] of the synthetic table (unit-box inputs)."""
    return 50.0 + 15.0 * np.tanh(2.0 * (ua - 0.3)) + 3.0 * uk


@pytest.fixture()
def two_output_table(tmp_path):
    """5 × 5 table: a wear-like bowl (minimum at a = 0.9895, k = 423 kN/m, critical speed there
    ≈ 55 km/h) and a critical speed increasing with a."""
    lines = ["# synthetic: two outputs", "a,k_outer_kN_per_m,wear_area_mm2,critical_speed_kmh"]
    for ua in np.linspace(0.0, 1.0, 5):
        for uk in np.linspace(0.0, 1.0, 5):
            wear = 1.0 - np.exp(-3.0 * ((ua - 0.45) ** 2 + (uk - 0.25) ** 2))
            lines.append(f"{0.94 + 0.11 * ua:.4f},{298 + 500 * uk:.1f},{wear:.6f},"
                         f"{_speed(ua, uk):.4f}")
    p = tmp_path / "two.csv"
    p.write_text("\n".join(lines) + "\n")
    return p


def test_cli_constrained_optimum(two_output_table, tmp_path, capsys):
    out, plots = tmp_path / "c.json", tmp_path / "figs"
    rc = main(["surrogate", str(two_output_table), "--inputs", "a,k_outer", "--output",
               "wear_area", "--optimum", "--constraint", "critical_speed>=61", "--json", str(out),
               "--plot", str(plots)])
    assert rc == 0
    text = capsys.readouterr().out
    assert "constrained optimum (critical_speed_kmh >= 61, active)" in text
    assert "unconstrained" in text
    doc = json.loads(out.read_text())
    con = doc["constraint"]
    assert con["column"] == "critical_speed_kmh" and con["op"] == ">=" and con["bound"] == 61
    assert len(con["theta"]) == 2 and con["loo_rmse"] >= 0
    copt = doc["constrained_optimum"]
    assert {"x", "value", "rmse", "constraint", "unconstrained"} <= set(copt)
    c = copt["constraint"]
    assert {"column", "op", "bound", "value", "rmse", "active"} <= set(c)
    assert c["active"] is True and c["value"] >= 61.0 and c["value"] == pytest.approx(61, abs=1e-3)
    x = copt["x"]
    ua, uk = (x["a"] - 0.94) / 0.11, (x["k_outer_kN_per_m"] - 298) / 500
    assert _speed(ua, uk) == pytest.approx(61.0, abs=0.5)  # the true speed, not the prediction
    free = copt["unconstrained"]
    assert free["x"] == {k: doc["optimum"][k] for k in ("a", "k_outer_kN_per_m")}
    assert free["feasible"] is False and free["constraint_value"] < 61
    assert x["a"] > free["x"]["a"] + 0.02  # a higher profile factor buys the stability
    assert copt["value"] > doc["optimum"]["value"]
    assert str(plots / "surrogate_constrained.png") in doc["figures"]
    assert (plots / "surrogate_constrained.png").read_bytes()[:8] == PNG
    # an inactive bound (<= 66 holds at the unconstrained optimum): same optimum
    rc = main(["surrogate", str(two_output_table), "--inputs", "a,k_outer", "--output",
               "wear_area", "--optimum", "--constraint", "critical_speed_kmh <= 66",
               "--json", str(out)])
    assert rc == 0
    copt = json.loads(out.read_text())["constrained_optimum"]
    assert copt["constraint"]["active"] is False and copt["constraint"]["value"] <= 66
    assert copt["value"] == pytest.approx(copt["unconstrained"]["value"], abs=1e-6)


@pytest.mark.parametrize("constraint, words", [
    ("critical_speed_kmh=>61", ['"COLUMN>=VALUE"']),
    ("critical_speed_kmh>=fast", ["'fast' is not a number"]),
    ("critical_speed_kmh>=inf", ["finite"]),
    (">=61", ['"COLUMN>=VALUE"']),
    ("v_crit>=61", ["missing constraint column 'v_crit'"]),
    ("a>=1.0", ["constraint column 'a' is an input"]),
    ("critical_speed_kmh>=70", ["no point satisfies critical_speed_kmh >= 70",
                                "the largest predicted value is"]),
])
def test_cli_bad_constraint_one_line(two_output_table, capsys, constraint, words):
    rc = main(["surrogate", str(two_output_table), "--inputs", "a,k_outer", "--output",
               "wear_area", "--optimum", "--constraint", constraint])
    assert rc == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and err.startswith("railwear surrogate: error: SurrogateError")
    assert all(w in err for w in words), err


def test_cli_constraint_column_not_finite(two_output_table, capsys):
    lines = two_output_table.read_text().splitlines()
    lines[4] = ",".join(lines[4].split(",")[:3] + ["nan"])  # file line 5
    two_output_table.write_text("\n".join(lines) + "\n")
    rc = main(["surrogate", str(two_output_table), "--inputs", "a,k_outer", "--output",
               "wear_area", "--constraint", "critical_speed_kmh>=61"])
    assert rc == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and str(two_output_table) in err
    assert "column 'critical_speed_kmh', row 5: missing value (NaN)" in err


def _table(path, text):
    path.write_text(text) if isinstance(text, str) else path.write_bytes(text)
    return path


def test_constant_output_and_extrapolation_are_flagged(tmp_path, capsys):
    """A constant output warns (no numpy warning leaks), reports no optimum; a prediction point
    outside the training box is flagged per row in the JSON (issue 18, defect 8)."""
    rng = np.random.default_rng(2)
    X = rng.random((10, 2)) * [0.11, 500] + [0.94, 298]
    t = _table(tmp_path / "const.csv", "a,k,w\n" + "".join(f"{a},{k},2.5\n" for a, k in X))
    pts = _table(tmp_path / "pts.csv", f"a,k\n{X[0, 0]},{X[0, 1]}\n3.0,5000\n")
    out = tmp_path / "o.json"
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)   # log10(0) of SMT's likelihood must not leak
        rc = main(["surrogate", str(t), "--inputs", "a,k", "--output", "w", "--optimum",
                   "--predict", str(pts), "--json", str(out)])
    assert rc == 0
    err = capsys.readouterr().err
    assert "constant" in err and "outside the training box" in err
    doc = json.loads(out.read_text())
    assert doc["constant_output"] is True and doc["optimum"] is None
    assert [p["outside_training_box"] for p in doc["predictions"]] == [False, True]
    assert len(doc["warnings"]) == 2


def test_library_constant_output_has_no_optimum():
    from railwear.surrogate import surrogate_minimum
    from railwear.surrogate.errors import SurrogateWarning

    X = np.random.default_rng(1).random((8, 2))
    with pytest.warns(SurrogateWarning, match="constant"):
        sm = KrigingSurrogate().fit(X, np.full(8, 3.0))
    assert sm.constant_output and sm.predict([[0.5, 0.5]])[0] == pytest.approx(3.0)
    with pytest.raises(SurrogateError, match="no optimum"):
        surrogate_minimum(sm)
    sm2 = KrigingSurrogate().fit(X, X[:, 0] + X[:, 1] ** 2)
    assert not sm2.constant_output
    assert sm2.outside_training_box([[0.5, 0.5], [2.0, 0.5], [0.5, -1.0]]).tolist() == [False, True, True]


@pytest.mark.parametrize("content, words", [
    (bytes(range(256)) * 4, "not UTF-8 text"),
    (b"a,w\n1,\x002\n", "NUL bytes"),
])
def test_binary_table_is_one_line_error(tmp_path, capsys, content, words):
    t = _table(tmp_path / "bin.csv", content)
    rc = main(["surrogate", str(t), "--inputs", "a", "--output", "w"])
    assert rc == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and words in err and str(t) in err and "Traceback" not in err
