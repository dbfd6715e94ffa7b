"""Plot functions draw into a given Axes and return the Figure, no library module selects a
matplotlib backend, and the one figure saver writes atomically with ordinary permissions."""
from __future__ import annotations

import os
import subprocess
import sys

import numpy as np
import pytest
from matplotlib.figure import Figure

from railwear._atomic import atomic_write, save_figure
from railwear.contact.profiles import WheelProfile, s1002

PLOTTING_MODULES = ("railwear.wear.report", "railwear.cases.plots_surrogate", "railwear.cases.line",
                    "railwear.cases.geometry_report", "railwear.cases.checks", "railwear.cases.run",
                    "railwear.cases.cli")


def test_no_backend_change_on_import():
    """Importing (and plotting with) the library keeps the user's backend (here 'svg', chosen
    before); only ``railwear.cases.cli.main`` selects Agg."""
    code = ("import matplotlib; matplotlib.use('svg'); "
            + "; ".join(f"import {m}" for m in PLOTTING_MODULES)
            + "; import numpy as np; from railwear.wear.report import plot_wear_depth; "
              "plot_wear_depth(np.linspace(-0.05, 0.05, 11), np.zeros((8, 11))); "
              "print(matplotlib.get_backend())")
    env = {k: v for k, v in os.environ.items() if k != "MPLBACKEND"}
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=300)
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip().lower() == "svg"


def _depth(scale):
    y = np.linspace(-0.06, 0.05, 221)
    bump = np.exp(-((y + 0.01) / 0.01) ** 2)
    # wheelsets 1/3 and 2/4 wear alike (the leading wheelsets of each bogie): identical curves
    d = np.array([bump * (1.0 if ws % 2 == 0 else 0.5) * (1.0 if side == 0 else 0.8)
                  for ws in range(4) for side in range(2)])
    return y, d * scale


def test_wear_depth_into_given_axes_eight_distinguishable_wheels():
    from railwear.wear.report import plot_wear_depth

    fig = Figure()
    ax = fig.subplots()
    y, d = _depth(3e-6)                                  # 3 µm: drawn in µm
    out = plot_wear_depth(y, d, ax=ax)
    assert out is fig and len(ax.lines) == 8
    from matplotlib.colors import to_hex

    assert len({to_hex(line.get_color()) for line in ax.lines}) == 8     # eight colours
    assert len({(line.get_linestyle(), line.get_linewidth()) for line in ax.lines}) == 4  # 4 styles
    # wheelsets 1 and 3 (same curve) differ in line style and width, so both stay visible
    l1, l3 = ax.lines[0], ax.lines[4]
    assert np.allclose(l1.get_ydata(), l3.get_ydata())
    assert (l1.get_linestyle(), l1.get_linewidth()) != (l3.get_linestyle(), l3.get_linewidth())
    assert to_hex(l1.get_color()) != to_hex(l3.get_color())
    assert "µm" in ax.get_ylabel() and np.max(l1.get_ydata()) == pytest.approx(3.0)
    fig2 = plot_wear_depth(*_depth(0.5e-3))              # 0.5 mm: drawn in mm, a new Figure
    assert isinstance(fig2, Figure) and fig2 is not fig
    assert "[mm]" in fig2.axes[0].get_ylabel()
    assert np.max(fig2.axes[0].lines[0].get_ydata()) == pytest.approx(0.5)


def test_profiles_and_line_into_given_axes(tmp_path):
    from railwear.cases.line import load_line, plot_line
    from railwear.examples import example_path
    from railwear.wear.report import plot_profiles

    p = s1002()
    worn = WheelProfile(p.y, p.dr - 1e-4 * np.exp(-(p.y / 0.01) ** 2), "worn")
    fig = Figure()
    ax1, ax2 = fig.subplots(2, 1)
    assert plot_profiles(p, worn, ax=[ax1, ax2]) is fig
    assert len(ax1.lines) == 2 and len(ax2.lines) == 1
    assert np.max(ax2.lines[0].get_ydata()) == pytest.approx(0.1, rel=1e-2)   # 0.1 mm removed
    single = Figure().subplots()
    assert plot_profiles(p, worn, ax=single) is single.figure and len(single.lines) == 2
    with example_path("straight_500m.csv") as f:
        line = load_line(f)
    fig = Figure()
    axes = fig.subplots(3, 1)
    assert plot_line(line, ax=axes) is fig and all(a.lines for a in axes)
    out = plot_line(line, tmp_path / "line.png")
    assert isinstance(out, Figure) and (tmp_path / "line.png").read_bytes()[:4] == b"\x89PNG"


def test_geometry_report_into_given_axes():
    from railwear.cases.geometry_report import GeometryReport
    from railwear.contact.geometry import WheelsetTrack
    from railwear.contact.profiles import rail_by_name

    rep = GeometryReport.compute(WheelsetTrack(s1002(), rail_by_name("60E1", "1/40")))
    fig = Figure()
    axes = fig.subplots(1, 3)
    assert rep.plot(ax=axes) is fig and all(a.lines for a in axes)
    assert isinstance(rep.plot(), Figure)


def test_surrogate_maps_into_given_axes():
    from railwear.cases.plots_surrogate import plot_response_surface, plot_rmse_map
    from railwear.surrogate import KrigingSurrogate

    g = np.linspace(0.0, 1.0, 4)
    X = np.array([(a, b) for a in g for b in g])
    y = (X[:, 0] - 0.4) ** 2 + 0.5 * (X[:, 1] - 0.6) ** 2
    sm = KrigingSurrogate(seed=41).fit(X, y, input_names=["a", "k"], output_name="w")
    fig = Figure()
    ax = fig.subplots()
    assert plot_response_surface(sm, ax=ax, n=21) is fig
    assert ax.get_xlabel() == "k" and ax.get_ylabel() == "a" and ax.collections
    assert isinstance(plot_rmse_map(sm, n=21), Figure)


@pytest.mark.parametrize("umask,mode", [(0o022, 0o644), (0o077, 0o600), (0o002, 0o664)])
def test_saved_figure_mode_honours_umask(tmp_path, umask, mode):
    fig = Figure()
    fig.subplots().plot([0, 1], [0, 1])
    old = os.umask(umask)
    try:
        path = save_figure(fig, tmp_path / "f.png")
    finally:
        os.umask(old)
    assert path.stat().st_mode & 0o777 == mode
    assert path.read_bytes()[:4] == b"\x89PNG"
    assert [q.name for q in tmp_path.iterdir()] == ["f.png"]       # no temporary file left


def test_atomic_write_leaves_target_untouched_on_error(tmp_path):
    target = tmp_path / "r.json"
    target.write_text("old")
    with pytest.raises(RuntimeError):
        with atomic_write(target, "w") as fh:
            fh.write("half")
            raise RuntimeError("interrupted")
    assert target.read_text() == "old" and [q.name for q in tmp_path.iterdir()] == ["r.json"]
    with atomic_write(target, None) as tmp:                         # path form (h5py, savefig)
        assert tmp.parent == tmp_path and tmp != target
        tmp.write_text("new")
    assert target.read_text() == "new"
    with pytest.raises(ValueError, match="unsupported figure format"):
        save_figure(Figure(), tmp_path / "f.xyz")
