"""The ``railwear`` command line as a whole: --version, exit status 0/1/2/3/4, ``--json -``,
output piped into ``head``, start-up time of ``--help``, the shipped examples and ``--copy``."""
from __future__ import annotations

import functools
import json
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

import pytest

import railwear
from railwear.cases.cli import main
from railwear.errors import (EXIT_BAD_INPUT, EXIT_INTERNAL, EXIT_OK, EXIT_RUN_FAILED,
                             EXIT_VERDICT_FAIL, RailwearError)

EXAMPLES = Path(railwear.__file__).parent / "examples"
HEAVY = ("numpy", "scipy", "matplotlib", "h5py", "exudyn", "numba", "smt", "pydantic", "dask")


def _cli(*args, **kw):
    """Run ``python -m railwear.cases.cli ARGS`` in a fresh interpreter."""
    return subprocess.run([sys.executable, "-m", "railwear.cases.cli", *args], capture_output=True,
                          text=True, timeout=kw.pop("timeout", 300), **kw)


def _shell(pipeline: str):
    """Run a shell pipeline with ``railwear`` = this interpreter's CLI; the status is that of the
    first failing command (pipefail), i.e. railwear's own when ``head`` succeeds."""
    rw = f"{sys.executable} -m railwear.cases.cli"
    return subprocess.run(["bash", "-c", "set -o pipefail; " + pipeline.replace("railwear", rw, 1)],
                          capture_output=True, text=True, timeout=300)


# ------------------------------------------------------------------------------ version, help
def test_version():
    r = _cli("--version")
    assert r.returncode == 0 and r.stdout.strip() == f"railwear {railwear.__version__}"
    assert railwear.__version__ != "0+unknown"          # read from the installed metadata


def test_help_lists_exit_codes_and_no_internal_references(capsys):
    with pytest.raises(SystemExit) as e:
        main(["--help"])
    assert e.value.code == 0
    text = capsys.readouterr().out
    for code, word in ((0, "ok"), (1, "verdict fail"), (2, "bad input"), (3, "run failed"), (4, "internal error")):
        assert f"  {code}    {word}" in text
    helps = [text]
    for cmd in ("run", "show", "plot", "geometry", "surrogate", "sweep", "report", "check", "examples"):
        with pytest.raises(SystemExit):
            main([cmd, "--help"])
        out = capsys.readouterr().out
        assert "--json PATH|-" in out and "-q, --quiet" in out and "-v, --verbose" in out, cmd
        helps.append(out)
    joined = "\n".join(helps)
    for ref in ("trap T", "brief T", "brief §", "issue 1", "cases/cases", "cases/sweeps"):
        assert ref not in joined


def test_help_is_fast_and_imports_nothing_heavy():
    """``railwear --help`` imports only the standard library (the subcommands import their work
    inside ``run``) and starts in < 1 s (a generous bound on a shared machine; target < 0.5 s)."""
    code = ("import sys; from railwear.cases.cli import build_parser; build_parser().format_help(); "
            f"print(sorted({{m.split('.')[0] for m in sys.modules}} & set({HEAVY!r})))")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert r.returncode == 0 and r.stdout.strip() == "[]", r.stdout + r.stderr
    times = []
    for _ in range(5):
        t0 = time.perf_counter()
        r = _cli("--help", timeout=60)
        times.append(time.perf_counter() - t0)
        assert r.returncode == 0 and "exit status" in r.stdout
    t0 = time.perf_counter()
    subprocess.run([sys.executable, "-c", "pass"], check=True)
    floor = time.perf_counter() - t0
    med = statistics.median(times)
    print(f"railwear --help: median {med:.3f} s of 5 (python start-up {floor:.3f} s)")
    assert med < 1.0


# ------------------------------------------------------------------------------ exit status
def test_exit_0_and_json_to_stdout(capsys):
    assert main(["examples", "--json", "-"]) == EXIT_OK
    cap = capsys.readouterr()
    data = json.loads(cap.out)                           # stdout holds the JSON only
    names = [d["name"] for d in data]
    assert {"demo_short.toml", "demo_3x2.toml", "ruebeland.csv"} <= set(names)
    assert "demo_short.toml" in cap.err                  # the text report went to stderr
    assert main(["-q", "examples", "--json", "-"]) == EXIT_OK
    cap = capsys.readouterr()
    assert json.loads(cap.out) == data and cap.err == ""  # -q: no messages


def test_exit_2_bad_input_one_line(tmp_path, capsys):
    assert main(["run", str(tmp_path / "missing.toml")]) == EXIT_BAD_INPUT
    err = capsys.readouterr().err.strip()
    assert err.startswith("railwear run: error: ") and "missing.toml" in err and "\n" not in err
    assert main(["examples", "--force"]) == EXIT_BAD_INPUT
    assert "--force" in capsys.readouterr().err
    with pytest.raises(SystemExit) as e:                 # argparse usage errors are bad input too
        main(["run", "--no-such-option", "x.toml"])
    assert e.value.code == EXIT_BAD_INPUT
    assert main([]) == EXIT_BAD_INPUT                    # no command: the help, on stderr


def test_every_package_error_is_a_railwear_error():
    from railwear.cases.config import ConfigError
    from railwear.cases.line import LineError
    from railwear.cases.sweep.schema import SweepError
    from railwear.contact.errors import ContactError, ProfileError
    from railwear.errors import RunFailedError, UserInputError
    from railwear.surrogate.errors import SurrogateError
    from railwear.wagon_model.errors import (DerailmentError, ParameterError, SimulationError,
                                             TrackError, WagonModelError)
    from railwear.wear.errors import WearError

    bad_input = [ConfigError("c.toml", "wheel.a", "too big"), LineError("no header", "l.csv", 1),
                 SweepError("s.toml", "base_case", "missing"), ContactError("no contact"),
                 ProfileError("bad", "w.prw", 3), SurrogateError("bad\n table"),
                 ParameterError("must be > 0", "k"), TrackError("bad"), WagonModelError("bad"),
                 WearError("delta_d", "must be > 0"), UserInputError("--x: bad")]
    for exc in bad_input:
        assert isinstance(exc, RailwearError) and isinstance(exc, ValueError)
        assert exc.exit_code == EXIT_BAD_INPUT and "\n" not in exc.one_line()
    for exc in (SimulationError("diverged"), DerailmentError("flange climb", "1R")):
        assert isinstance(exc, RunFailedError) and exc.exit_code == EXIT_RUN_FAILED
    assert str(ConfigError("c.toml", "wheel.a", "too big")) == "c.toml: wheel.a: too big"
    assert str(DerailmentError("flange climb", "1R")) == "1R: flange climb"


def test_exit_4_internal_error(monkeypatch, capsys):
    from railwear.cases.commands import examples as cmd

    def boom(args):
        raise RuntimeError("something\nunexpected")

    monkeypatch.setattr(cmd, "run", boom)
    assert main(["examples"]) == EXIT_INTERNAL
    err = capsys.readouterr().err.strip()
    assert err.startswith("railwear examples: internal error: RuntimeError: something unexpected")
    assert "please report" in err and "-v" in err and "Traceback" not in err and "\n" not in err
    assert main(["examples", "-v"]) == EXIT_INTERNAL
    err = capsys.readouterr().err
    assert "please report" in err and "Traceback" in err and "RuntimeError" in err


def test_exit_1_verdict_fail(tmp_path, monkeypatch, capsys):
    """The linear stability check of the tare S1002 wagon on a 5–10 km/h grid: unstable already at
    5 km/h (test_linear_stability), so the verdict is FAIL and the exit status 1. The four
    wheelsets carry the same new S1002 wheels, so one contact table serves all four (the check
    builds four identical ones)."""
    import railwear.cases.checks as checks

    def setup_one_table(case):
        from railwear.cases.run import rail_profile, wagon, wheel_profiles
        from railwear.wagon_model.contact_tables import dynamics_table

        wheels, wg = wheel_profiles(case), wagon(case)
        assert all(w.name == wheels[0].name for w in wheels)
        table = dynamics_table(wheels[0], rail_profile(case), wheel_right=wheels[1], gauge=case.track.gauge,
                               flange_back=case.track.flange_back, nominal_radius=wg.wheel_radius,
                               y_max=checks.TABLE_Y_MAX)
        return wg, [table] * 4

    monkeypatch.setattr(checks, "_setup", setup_one_table)
    rc = main(["check", str(EXAMPLES / "check_s1002.toml"), "--test", "linear", "--v-min-kmh", "5",
               "--v-max-kmh", "10", "--v-step-kmh", "5", "--out", str(tmp_path), "--no-figures",
               "--json", "-"])
    cap = capsys.readouterr()
    assert rc == EXIT_VERDICT_FAIL, cap.err
    data = json.loads(cap.out)
    assert data["pass"] is False and data["tests"]["linear"]["pass"] is False
    assert "FAIL" in cap.err and (tmp_path / "check_s1002_check.h5").is_file()


def test_exit_3_run_failed(tmp_path, monkeypatch, capsys):
    """A run that fails after its first wear iteration (run_case's ``fail_after`` hook): the result
    file is written, marked failed, and the exit status is 3."""
    import railwear.cases.run as run_mod

    line = EXAMPLES / "curve_r300.csv"
    case = tmp_path / "c.toml"
    case.write_text(f'[vehicle]\nload = "laden"\n[wheel]\nprofile = "S1002"\n[line]\nfile = "{line.as_posix()}"\n'
                    f'stretch_km = [0.0, 0.1]\n[track]\nirregularity = "none"\n[contact]\nfastrip_grid = [20, 20]\n'
                    f'[output]\nfolder = "{(tmp_path / "out").as_posix()}"\nfigures = false\n')
    monkeypatch.setattr(run_mod, "run_case", functools.partial(run_mod.run_case, fail_after=1))
    rc = main(["-q", "run", str(case), "--json", str(tmp_path / "s.json")])
    assert rc == EXIT_RUN_FAILED
    summary = json.loads((tmp_path / "s.json").read_text())
    assert summary["status"] == "failed" and "injected failure" in summary["reason"]
    assert Path(summary["result_file"]).is_file()
    assert "failed" in capsys.readouterr().out


# ------------------------------------------------------------------------------ pipes
def test_piped_into_head_exits_quietly(tmp_path):
    r = _shell("railwear examples | head -1")
    assert r.returncode == 0 and r.stdout.count("\n") == 1 and r.stderr == ""
    # an output much larger than the pipe buffer (the geometry JSON, ~1 MB) cut after 100 bytes
    r = _shell(f"railwear -q geometry --plot {tmp_path / 'g.png'} --json - | head -c 100")
    assert r.returncode == 0, r.stderr
    assert len(r.stdout) == 100 and "Traceback" not in r.stderr and "BrokenPipe" not in r.stderr


# ------------------------------------------------------------------------------ examples
def test_examples_are_package_data():
    from railwear.examples import example_path, example_text, list_examples

    ex = list_examples()
    kinds = {e.name: e.kind for e in ex}
    assert kinds["demo_short.toml"] == "case" and kinds["paper_12x6.toml"] == "sweep"
    assert kinds["ruebeland.csv"] == "line"
    assert all(e.description and "\n" not in e.description for e in ex)
    assert "base_case" in example_text("demo_3x2.toml")
    with example_path("demo_short.toml") as p:
        assert p.is_file()
    with pytest.raises(FileNotFoundError, match="no such example"):
        example_text("nope.toml")


def test_examples_copy(tmp_path, capsys):
    from railwear.cases.config import load_case
    from railwear.cases.sweep.load import load_sweep

    dest = tmp_path / "ex"
    assert main(["examples", "--copy", str(dest)]) == EXIT_OK
    shipped = sorted(p.name for p in EXAMPLES.iterdir() if p.suffix in (".toml", ".csv", ".md"))
    assert sorted(p.name for p in dest.iterdir()) == shipped
    for name in shipped:
        assert (dest / name).read_bytes() == (EXAMPLES / name).read_bytes()
        assert (dest / name).stat().st_mode & 0o777 == 0o666 & ~_umask()
    case = load_case(dest / "demo_short.toml")               # references resolve in the copy
    assert Path(case.line.file) == (dest / "ruebeland.csv").resolve()
    assert load_sweep(dest / "demo_3x2.toml").base_case == (dest / "demo_short.toml").resolve()
    capsys.readouterr()
    (dest / "demo_short.toml").write_text("# edited\n")
    assert main(["examples", "--copy", str(dest)]) == EXIT_BAD_INPUT   # refuses to overwrite
    err = capsys.readouterr().err
    assert "exist" in err and "--force" in err and "\n" not in err.strip()
    assert (dest / "demo_short.toml").read_text() == "# edited\n"     # nothing copied
    assert main(["examples", "--copy", str(dest), "--force"]) == EXIT_OK
    assert (dest / "demo_short.toml").read_bytes() == (EXAMPLES / "demo_short.toml").read_bytes()


def _umask() -> int:
    m = os.umask(0o022)
    os.umask(m)
    return m


# ------------------------------------------------------------------------------ consistency
def test_light_defaults_agree_with_the_library():
    """The command modules spell out a few defaults/choices so that --help imports nothing heavy;
    they must agree with the library's."""
    from railwear.cases.commands import geometry, surrogate
    from railwear.contact.geometry import FLANGE_BACK_SPACING, NOMINAL_GAUGE, NOMINAL_RADIUS
    from railwear.surrogate.infill import CRITERIA
    from railwear.surrogate.kriging import KRIGING_OPTIONS

    assert (geometry.DEFAULT_GAUGE, geometry.DEFAULT_FLANGE_BACK, geometry.DEFAULT_RADIUS) == (
        NOMINAL_GAUGE, FLANGE_BACK_SPACING, NOMINAL_RADIUS)
    assert set(surrogate.INFILL_CRITERIA) == set(CRITERIA)
    assert tuple(surrogate.POLY_CHOICES) == tuple(KRIGING_OPTIONS["poly"].values)
    assert tuple(surrogate.CORR_CHOICES) == tuple(KRIGING_OPTIONS["corr"].values)
    assert tuple(surrogate.NOISE_CHOICES) == tuple(KRIGING_OPTIONS["noise"].values)
