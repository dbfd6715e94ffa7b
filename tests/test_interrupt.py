"""Ctrl-C (issue 18, defect 5): a run ends "interrupted" with exit 130 — also when the interrupt
arrives inside the Exudyn solver (once reported as 'SimulationError: solver failure', exit 3, with
a failed result written), the wear kernel or the route building — leaving no result file; a serial
sweep stops at Ctrl-C instead of recording the point failed and going on, and a rerun resumes.

The signals are real (``os.kill`` of this process at a chosen moment); the subprocess versions
(SIGINT/SIGKILL from outside) are in ``test_faults.py``.
"""
from __future__ import annotations

import os
import signal

import pytest

from _tiny import entries, tiny_case
from railwear.cases.cli import main
from railwear.cases.config import load_case
from railwear.errors import EXIT_INTERRUPTED


def _sigint_after(n: int):
    """A progress callback that sends this process SIGINT at its n-th call (Ctrl-C mid-dynamics)."""
    calls = []

    def progress(*_):
        calls.append(1)
        if len(calls) == n:
            os.kill(os.getpid(), signal.SIGINT)
    return progress


def test_deferred_interrupt():
    from railwear._interrupt import deferred_interrupt

    with pytest.raises(KeyboardInterrupt):
        with deferred_interrupt() as flag:
            os.kill(os.getpid(), signal.SIGINT)
            assert flag.requested                     # deferred: the block goes on
            with deferred_interrupt() as inner:       # nested blocks share the flag
                assert inner is flag
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler
    with pytest.raises(KeyboardInterrupt):            # the second Ctrl-C raises at once
        with deferred_interrupt():
            os.kill(os.getpid(), signal.SIGINT)
            os.kill(os.getpid(), signal.SIGINT)
            pytest.fail("not interrupted")
    with deferred_interrupt() as flag:                # no Ctrl-C: nothing happens
        pass
    assert not flag.requested


def test_ctrl_c_in_the_dynamics_interrupts_the_run(tmp_path):
    """Ctrl-C inside the Exudyn solver was reported as 'SimulationError: solver failure' and a
    failed result was written; it is an interruption, and nothing is written."""
    from railwear.cases.run import run_case

    case = load_case(tiny_case(tmp_path))
    with pytest.raises(KeyboardInterrupt):
        run_case(case, quiet=True, progress=_sigint_after(2))
    assert entries(tmp_path / "out") == []            # no result (failed or half-written), no temp file
    assert run_case(case, quiet=True).status == "complete"        # and the rerun runs


@pytest.mark.parametrize("where", ["dynamics", "wear kernel", "route building"])
def test_cli_ctrl_c_is_interrupted_exit_130(tmp_path, capsys, monkeypatch, where):
    import railwear.cases.run as run_mod
    import railwear.wear.loop as loop

    if where == "dynamics":
        real = run_mod.PassProgress.update
        calls = []

        def update(self, s):
            calls.append(s)
            if len(calls) == 3:
                os.kill(os.getpid(), signal.SIGINT)
            return real(self, s)

        monkeypatch.setattr(run_mod.PassProgress, "update", update)
    else:
        def interrupt(*a, **k):
            raise KeyboardInterrupt
        if where == "wear kernel":
            monkeypatch.setattr(loop, "accumulate_wear", interrupt)
        else:
            monkeypatch.setattr(run_mod, "build_route", interrupt)
    rc = main(["-q", "run", str(tiny_case(tmp_path))])
    assert rc == EXIT_INTERRUPTED
    assert capsys.readouterr().err.strip() == "railwear run: interrupted"
    assert not [q for q in entries(tmp_path / "out") if q.endswith(".h5") or q.startswith(".")]
    if where == "route building":
        assert not (tmp_path / "out").exists()


def test_ctrl_c_stops_a_serial_sweep_and_the_rerun_resumes(tmp_path, monkeypatch):
    """Ctrl-C in run 2 of 3: the sweep stops (run 2 is not recorded failed, run 3 does not
    start), the table keeps run 1, and the rerun resumes (1 skipped, 2 run)."""
    import railwear.cases.run as run_mod
    from railwear.cases.sweep.execution import run_sweep
    from railwear.cases.sweep.load import load_sweep
    from railwear.cases.sweep.tables import read_table_h5

    tiny_case(tmp_path)
    sw = tmp_path / "sw.toml"
    sw.write_text(f'base_case = "tiny.toml"\n[[parameters]]\npath = "wheel.a"\nvalues = [0.98, 1.0, 1.02]\n'
                  f'[execution]\nfolder = "{(tmp_path / "runs").as_posix()}"\n')
    sweep = load_sweep(sw)
    started = []
    real_run_case = run_mod.run_case

    def run_case(case, **kw):
        started.append(case.name)
        if len(started) == 2:
            kw["progress"] = _sigint_after(2)
        return real_run_case(case, **kw)

    monkeypatch.setattr(run_mod, "run_case", run_case)
    with pytest.raises(KeyboardInterrupt):
        run_sweep(sweep, serial=True, progress=False)
    assert started == ["sw_001", "sw_002"]
    table = read_table_h5(sweep.table_paths()[1])
    assert table["case"] == ["sw_001"] and table["status"] == ["complete"]
    assert [q for q in entries(tmp_path / "runs") if q.endswith(".h5") and q.startswith("sw_0")] == ["sw_001.h5"]
    monkeypatch.setattr(run_mod, "run_case", real_run_case)
    res = run_sweep(sweep, serial=True, progress=False)
    assert res.n_skipped == 1 and res.n_ran == 2 and res.n_failed == 0
    assert read_table_h5(sweep.table_paths()[1])["case"] == ["sw_001", "sw_002", "sw_003"]
    assert not [q for q in entries(tmp_path / "runs") if q.startswith(".")]


def test_a_ctrl_c_that_python_swallows_still_interrupts_the_command(tmp_path, capsys, monkeypatch):
    """A SIGINT that lands in a weakref callback raises its KeyboardInterrupt there, where Python
    only prints "Exception ignored in …" and goes on (once seen in a serial sweep: it ran to the
    end and exited 0). The command line counts such an interrupt: the run completes (its result
    is whole), and the command says "interrupted" and exits 130, without the ignored-exception
    text."""
    import weakref

    import railwear.cases.run as run_mod

    class Held:
        pass

    real = run_mod.run_case

    def run_case(*a, **k):
        held = Held()
        weakref.finalize(held, lambda: os.kill(os.getpid(), signal.SIGINT))
        del held       # the finalizer runs here and the SIGINT's KeyboardInterrupt is raised inside it
        return real(*a, **k)

    monkeypatch.setattr(run_mod, "run_case", run_case)
    rc = main(["-q", "run", str(tiny_case(tmp_path))])
    assert rc == EXIT_INTERRUPTED
    assert capsys.readouterr().err.strip() == "railwear run: interrupted"
    assert [q for q in entries(tmp_path / "out") if q.endswith(".h5")]       # the run itself completed
