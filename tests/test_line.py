"""Line files (railwear/examples/*.csv) and their loader cases.line: shipped lines, validation, speed
profile, stretches and the Fig. 3-style plot."""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from railwear.cases.line import Line, LineError, line_statistics, load_line, plot_line
from railwear.wagon_model.track import Track

LINES = Path(__file__).resolve().parents[1] / "railwear" / "examples"
SHIPPED = sorted(LINES.glob("*.csv"))
HEADER = "kind,length_m,radius_m,superelevation_mm,inclination,speed_kmh\n"


@pytest.fixture(scope="module")
def ruebeland() -> Line:
    return load_line(LINES / "ruebeland.csv")


def test_all_shipped_lines_are_there():
    names = {p.name for p in SHIPPED}
    assert {"ruebeland.csv", "straight_500m.csv", "s_curve_r150.csv", "curve_r300.csv"} <= names
    assert (LINES / "README.md").is_file()


@pytest.mark.parametrize("path", SHIPPED, ids=lambda p: p.stem)
def test_shipped_line_loads(path):
    line = load_line(path)
    assert isinstance(line.track, Track)
    assert line.length == pytest.approx(line.track.length)
    assert line.speed_s[0] == pytest.approx(line.track.s_start)
    assert line.speed_s[-1] == pytest.approx(line.track.s_end)
    assert np.all(np.diff(line.speed_s) > 0)
    assert np.all(line.speed_v > 0) and np.all(line.speed_v <= line.line_speed(line.speed_s) + 1e-12)
    st = line.track.at(np.linspace(line.s_start, line.s_end, 2001))
    assert np.all(np.isfinite(st.x)) and np.all(st.gauge >= 1.435 - 1e-12)


def test_short_lines_run_at_constant_line_speed():
    for name, kmh in (("straight_500m", 50), ("s_curve_r150", 40), ("curve_r300", 51)):
        line = load_line(LINES / f"{name}.csv")
        np.testing.assert_allclose(line.speed_v * 3.6, kmh, rtol=1e-12)
        assert line.reversal_s == [] and line.stop_s == []
    assert load_line(LINES / "straight_500m.csv").length == pytest.approx(500.0)
    assert load_line(LINES / "curve_r300.csv").length == pytest.approx(500.0)
    st = load_line(LINES / "curve_r300.csv").track.at(400.0)
    assert st.curvature == pytest.approx(-1 / 300.0) and st.superelevation == pytest.approx(-0.070)


def test_s_curve_has_both_directions():
    line = load_line(LINES / "s_curve_r150.csv")
    assert line.length == pytest.approx(600.0)
    k = line.track.sample(0.5)["curvature"]
    assert k.max() == pytest.approx(1 / 150.0) and k.min() == pytest.approx(-1 / 150.0)
    u = line.track.sample(0.5)["superelevation"]
    assert np.all(u * k >= -1e-15)          # normally canted everywhere
    assert line.track.at(0.0).curvature == 0.0 and line.track.at(600.0).curvature == 0.0


def test_ruebeland_layout(ruebeland):
    line = ruebeland
    assert line.length == pytest.approx(15730.0, abs=10.0)
    assert line.reversal_s == [pytest.approx(5600.0, abs=50.0)]
    assert 60 <= len(line.segments) <= 120
    R = np.array([sg.radius for sg in line.segments if sg.kind == "arc"])
    assert np.sum(np.abs(R) < 200.0) >= 3 and np.abs(R).min() >= 150.0
    stats = line_statistics(line)
    assert stats["right_curved_m"] > stats["left_curved_m"]
    assert 30.0 <= stats["superelevation_mm"][0] and stats["superelevation_mm"][1] <= 100.0
    assert stats["max_cant_deficiency_mm"] <= 70.0
    lo, hi = stats["clothoid_m"]
    assert 30.0 <= lo and hi <= 80.0
    incl = line.track.sample(5.0)["inclination"]
    assert np.isclose(incl, 1 / 40).any() and np.isclose(incl, 1 / 20).any()
    names = " ".join(t for _, t in line.labels)
    for station in ("Blankenburg Nord", "Michaelstein", "Hüttenrode", "Rübeland"):
        assert station in names


def test_ruebeland_speed_profile(ruebeland):
    line = ruebeland
    v = line.speed_v
    assert np.all(v > 0) and v.max() * 3.6 <= 51.0
    assert v.max() * 3.6 >= 45.0                     # reaches line speed somewhere
    # continuous: no step between nodes ≤ 1 m apart beyond what 0.3 m/s² allows
    ds = np.diff(line.speed_s)
    assert ds.max() <= 1.0 + 1e-9
    acc = np.diff(v ** 2) / (2 * ds)                  # dv/dt = ½ d(v²)/ds
    assert np.abs(acc).max() <= 0.3 + 1e-9
    assert np.abs(np.diff(v)).max() < 0.2
    # slows at the switchback and the line ends
    for p in (0.0, line.reversal_s[0], line.length):
        assert line.speed(p) * 3.6 == pytest.approx(10.0)
    # braking starts before a lower limit: never above the limit of the segment just ahead
    assert np.all(v <= line.line_speed(line.speed_s) + 1e-12)


def test_stretch_lengths_and_content(ruebeland):
    line = ruebeland
    a = line.stretch(5000.0, 7000.0)
    assert a.length == pytest.approx(2000.0)
    assert a.track.s_start == pytest.approx(5000.0) and a.reversal_s == [pytest.approx(5600.0)]
    b = line.stretch(5000.0, 7000.0, rebase=True)
    assert b.length == pytest.approx(2000.0) and b.track.s_start == 0.0 and b.reversal_s == [pytest.approx(600.0)]
    s = np.linspace(5000.0, 7000.0, 401)
    full, cut = line.track.at(s), b.track.at(s - 5000.0)
    for f in ("curvature", "superelevation", "inclination", "gauge", "x", "y", "heading"):
        np.testing.assert_allclose(getattr(cut, f), getattr(full, f), atol=1e-6, err_msg=f)
    np.testing.assert_allclose(b.speed(s - 5000.0), line.speed(s), atol=1e-12)
    runs = line.split_at_reversals()
    assert [r.length for r in runs] == [pytest.approx(5600.0), pytest.approx(10130.0)]
    assert all(r.reversal_s == [] for r in runs)
    with pytest.raises(LineError):
        line.stretch(100.0, 20000.0)
    with pytest.raises(LineError):
        line.stretch(300.0, 300.0)


def test_samples_format_round_trip(tmp_path, ruebeland):
    """A survey table (s, κ, u, inclination, v) reproduces the same line at its nodes."""
    line = ruebeland.stretch(2300.0, 3800.0, rebase=True)
    s = np.unique(np.concatenate((np.arange(0.0, 1500.0 + 1e-9, 5.0),
                                  np.cumsum([0.0] + [sg.length for sg in line.track.segments]))))
    st = line.track.at(s)
    rows = ["# survey drop-in test", "s_m,curvature_1pkm,superelevation_mm,inclination,speed_kmh,label"]
    for i, x in enumerate(s):
        rows.append(f"{x:.6f},{st.curvature[i] * 1000:.12g},{st.superelevation[i] * 1000:.9g},"
                    f"1:{1 / st.inclination[i]:.9g},40,{'reversal' if x == 700.0 else ''}")
    p = tmp_path / "survey.csv"
    p.write_text("\n".join(rows) + "\n", encoding="utf-8")
    got = load_line(p)
    assert got.length == pytest.approx(1500.0) and got.reversal_s == [700.0]
    q = np.linspace(0.0, 1500.0, 777)
    np.testing.assert_allclose(got.track.curvature(q), line.track.curvature(q), atol=1e-9)
    np.testing.assert_allclose(got.track.superelevation(q), line.track.superelevation(q), atol=1e-6)


BAD = [
    ("tunnel,100,,0,1:40,50", "kind", "unknown kind"),
    ("straight,abc,,0,1:40,50", "length_m", "not a number"),
    ("arc,100,,0,1:40,50", "radius_m", "needs a radius"),
    ("straight,0,,0,1:40,50", "length_m", "> 0"),
    ("straight,-5,,0,1:40,50", "length_m", "> 0"),
    ("straight,100,,0,1:40,0", "speed_kmh", "speed"),
    ("straight,100,,0,1:40,170", "speed_kmh", "speed"),
    ("straight,100,,0,1:40,fast", "speed_kmh", "not a number"),
    ("clothoid,50,-200,-250,1:40,50", "superelevation_mm", "superelevation"),
    ("clothoid,50,40,0,1:40,50", "radius_m", ">= 50"),
    ("straight,100,,0,40,50", "inclination", "1:n"),
    ("straight,100,,0,1/40,50", "inclination", "1:n"),
    ("straight,100,,0,1:x,50", "inclination", "1:n"),
    ("arc,100,300,0,1:40,50", "radius_m", "curvature jumps"),
    ("straight,100,,20,1:40,50", "superelevation_mm", "only clothoids ramp"),
]


@pytest.mark.parametrize("row, column, reason", BAD, ids=[b[0] for b in BAD])
def test_bad_rows_name_file_line_and_column(tmp_path, row, column, reason):
    p = tmp_path / "bad.csv"
    p.write_text("# a comment\n" + HEADER + "straight,100,,0,1:40,50\n\n" + row + "\n"
                 "straight,100,,0,1:40,50\n", encoding="utf-8")
    with pytest.raises(LineError) as exc:
        load_line(p)
    msg = str(exc.value)
    assert "\n" not in msg
    assert msg.startswith(f"{p}:5:"), msg
    assert f"column '{column}'" in msg and reason in msg, msg
    assert exc.value.line == 5 and exc.value.column == column
    assert isinstance(exc.value, ValueError)


def test_bad_header_and_empty(tmp_path):
    p = tmp_path / "h.csv"
    p.write_text("kind,length_m,radius_m,superelevation_mm,inclination\nstraight,1,,0,1:40\n")
    with pytest.raises(LineError, match=r"h\.csv:1: column 'speed_kmh'"):
        load_line(p)
    p.write_text(HEADER.replace("speed_kmh", "speed_kmh,colour") + "straight,1,,0,1:40,50,red\n")
    with pytest.raises(LineError, match="unknown column 'colour'"):
        load_line(p)
    p.write_text("# only comments\n")
    with pytest.raises(LineError, match="no header"):
        load_line(p)
    p.write_text(HEADER + "clothoid,50,300,50,1:40,50\n")
    with pytest.raises(LineError, match=r"h\.csv:2: column 'kind'.*first segment"):
        load_line(p)
    with pytest.raises(LineError, match="no such file"):
        load_line(tmp_path / "missing.csv")


def test_plot_writes_png(tmp_path, ruebeland):
    out = tmp_path / "fig" / "ruebeland.png"
    plot_line(ruebeland.stretch(4000.0, 8000.0), out)
    data = out.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 10_000
    assert not [q for q in out.parent.iterdir() if q.name.startswith(".")]   # no temp file left


def test_gauge_follows_paper_eq1(ruebeland):
    st = ruebeland.track.at(np.linspace(0.0, ruebeland.length, 3001))
    np.testing.assert_allclose(st.gauge, 1.435 + 2.0 * np.abs(st.curvature), atol=1e-12)
    assert math.isclose(st.gauge.max(), 1.435 + 2.0 / 180.0, rel_tol=1e-9)
