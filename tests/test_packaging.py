"""The built wheel, installed into a fresh venv: one top-level import name (``railwear``), a
working console script, and a shipped case that runs from the installed package data.

The fresh venv gets the dependencies (exudyn, numpy, …) through a ``.pth`` file naming this
project's site-packages directory: a path entry only — the editable install's own ``.pth`` files
there are not processed, so ``railwear`` comes from the wheel."""
from __future__ import annotations

import os
import subprocess
import sys
import sysconfig
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

pytestmark = pytest.mark.slow


#: numba cache of the installed copy: thrown away with the temporary folder (numba keys its cache
#: files by the source path, so the user cache would collect one set per temporary venv)
_NUMBA_CACHE: dict = {}


def _run(cmd, cwd, **kw):
    """Run ``cmd`` in ``cwd`` (never the repository: ``python -c`` would import its source tree)."""
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "PYTHONHOME", "VIRTUAL_ENV")}
    env["MPLBACKEND"] = "Agg"
    if "dir" in _NUMBA_CACHE:
        env["NUMBA_CACHE_DIR"] = _NUMBA_CACHE["dir"]
    p = subprocess.run([str(c) for c in cmd], capture_output=True, text=True, env=env, timeout=600, cwd=cwd, **kw)
    assert p.returncode == 0, f"{cmd}: exit {p.returncode}\n{p.stdout[-2000:]}\n{p.stderr[-4000:]}"
    return p


@pytest.fixture(scope="module")
def fresh_venv(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("pkg")
    _NUMBA_CACHE["dir"] = str(tmp / "numba-cache")
    wheels = tmp / "wheels"
    # no build isolation: setuptools and wheel come from the test extra, nothing is downloaded
    _run([sys.executable, "-m", "pip", "wheel", ROOT, "--no-deps", "--no-build-isolation", "-q", "-w", wheels], tmp)
    (wheel,) = wheels.glob("railwear-*.whl")
    venv = tmp / "venv"
    _run([sys.executable, "-m", "venv", "--without-pip", venv], tmp)
    py = venv / "bin" / "python"
    site = Path(_run([py, "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"], tmp).stdout.strip())
    before = set(os.listdir(site))
    _run([sys.executable, "-m", "pip", "--python", py, "install", "--no-deps", "-q", wheel], tmp)
    after = set(os.listdir(site))
    # the dependencies: this project's site-packages as a plain path entry
    (site / "_railwear_test_deps.pth").write_text(sysconfig.get_paths()["purelib"] + "\n")
    return venv, py, site, wheel, after - before, tmp


def test_only_railwear_is_installed(fresh_venv):
    venv, py, site, wheel, new, tmp = fresh_venv
    assert new == {"railwear", f"{wheel.name.split('-py')[0]}.dist-info"}, sorted(new)
    import zipfile

    tops = {n.split("/")[0] for n in zipfile.ZipFile(wheel).namelist()}
    assert tops == {"railwear", f"{wheel.name.split('-py')[0]}.dist-info"}, sorted(tops)
    p = _run([py, "-c", "import railwear, railwear.cases.cli, railwear.result; print(railwear.__file__); "
                        "print(railwear.__version__); print(callable(railwear.open_result))"], tmp)
    file, version, ok = p.stdout.split()
    assert Path(file).is_relative_to(site) and version != "0+unknown" and ok == "True"


def test_console_script_and_package_data(fresh_venv, tmp_path):
    venv, py, site, wheel, _, _ = fresh_venv
    p = _run([venv / "bin" / "railwear", "--help"], tmp_path)
    assert "usage: railwear" in p.stdout and "run" in p.stdout
    p = _run([venv / "bin" / "railwear", "examples", "--copy", tmp_path / "ex"], tmp_path)
    assert {"demo_short.toml", "ruebeland.csv", "paper_12x6.toml"} <= {f.name for f in (tmp_path / "ex").iterdir()}


@pytest.mark.skipif(not os.environ.get("RAILWEAR_TEST_INSTALLED_RUN"),
                    reason="set RAILWEAR_TEST_INSTALLED_RUN=1: the installed copy's kernels compile afresh "
                           "(~3 min); the same case runs from the copied examples in "
                           "test_a_copied_example_runs")
def test_a_shipped_case_runs_from_the_installed_package(fresh_venv, tmp_path):
    venv, py, site, wheel, _, _ = fresh_venv
    # a shipped case (package data of the installed package, wherever the examples live)
    case = next((site / "railwear").rglob("test_curve.toml"))
    out = tmp_path / "out"
    p = _run([venv / "bin" / "railwear", "run", case, "--stretch", "0:0.06", "--quiet", "--out", out], tmp_path)
    assert "complete" in p.stdout
    (h5,) = out.glob("*.h5")
    p = _run([py, "-c", f"import railwear; r = railwear.open_result({str(h5)!r}); "
                        "print(r.meta.status, r.meta.n_iterations, round(r.meta.mileage_m), "
                        "r.wear.total_area.sum() > 0, railwear.__file__)"], tmp_path)
    status, n_it, mileage, worn, file = p.stdout.split()
    assert (status, n_it, worn) == ("complete", "1", "True") and abs(int(mileage) - 60) <= 2
    assert Path(file).is_relative_to(site)


def test_a_copied_example_runs(tmp_path):
    """``railwear examples --copy`` then a shipped case (60 m of the R 300 m test curve) runs from
    the copy and its result opens (the installed-package variant above is opt-in)."""
    from railwear.cases.cli import main

    assert main(["-q", "examples", "--copy", str(tmp_path / "ex")]) == 0
    out = tmp_path / "out"
    assert main(["-q", "run", str(tmp_path / "ex" / "test_curve.toml"), "--stretch", "0:0.06", "--out", str(out)]) == 0
    import railwear

    (h5,) = out.glob("*.h5")
    r = railwear.open_result(h5)
    assert r.meta.status == "complete" and r.wear.total_area.sum() > 0
