"""Fault tests (issue 18): real signals from outside, killed workers, and determinism.

* SIGINT and SIGKILL of ``railwear run`` in the middle of the dynamics, and SIGKILL in the middle
  of writing the result file; then the rerun: a complete result, no temporary file left.
* SIGINT and SIGKILL of a serial ``railwear sweep`` (to the whole process group, as a terminal's
  Ctrl-C) once its first run is done; then the rerun resumes: nothing lost (run 1 not rerun),
  nothing duplicated (one row per run), no temporary files. A Dask sweep stops at Ctrl-C too, and
  its workers ignore the terminal's SIGINT (the sweep closes them) instead of printing tracebacks.
* A Dask worker killed (SIGKILL) while it runs a sweep point: the point is retried and the sweep
  finishes.
* The same case and seed give bit-identical wear serially and on Dask workers.

All on the smallest case (tare wagon, 50–200 m of the R 300 m test curve): seconds each; the
signals come from outside (subprocesses), the reruns run in-process (no second start-up).
"""
from __future__ import annotations

import csv
import logging
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import h5py
import numpy as np
import pytest

from _tiny import entries, tiny_case
from railwear._atomic import is_temp_name

RAILWEAR = [sys.executable, "-m", "railwear.cases.cli"]
TIMEOUT = 240


def _temp_files(folder: Path) -> list[str]:
    return [n for n in entries(folder) if is_temp_name(n)]


def _start(args, **kw) -> subprocess.Popen:
    """``railwear ARGS`` in its own process group (signals go to the group, like a terminal's)."""
    return subprocess.Popen([*RAILWEAR, *args], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            start_new_session=True, **kw)


def _wait_for_text(stream, text: bytes, timeout: float = TIMEOUT) -> bytes:
    """Read ``stream`` byte by byte until ``text`` was seen (the progress bar has no newlines)."""
    seen = b""
    t0 = time.monotonic()
    while text not in seen:
        ch = stream.read(1)
        if not ch or time.monotonic() - t0 > timeout:
            raise AssertionError(f"{text!r} never appeared: {seen[-500:]!r}")
        seen += ch
    return seen


def _wait_for_file(path: Path, proc: subprocess.Popen, timeout: float = TIMEOUT) -> None:
    t0 = time.monotonic()
    while not path.exists():
        assert proc.poll() is None, proc.communicate()
        assert time.monotonic() - t0 < timeout, f"{path} never appeared"
        time.sleep(0.02)


def _rerun_run(case: Path, out: Path) -> None:
    from railwear.cases.cli import main

    assert main(["-q", "run", str(case)]) == 0
    assert entries(out) == ["tiny.h5"]                      # the result, no temporary file
    import railwear

    assert railwear.open_result(out / "tiny.h5").meta.status == "complete"


# =============================================================================================
# a run
# =============================================================================================
def test_sigint_and_sigkill_during_the_dynamics_then_rerun(tmp_path):
    case = tiny_case(tmp_path, km=0.2)
    out = tmp_path / "out"
    for sig in (signal.SIGINT, signal.SIGKILL):
        p = _start(["run", str(case)])                      # not -q: the progress bar shows the pass
        _wait_for_text(p.stderr, b"it 1 forward")
        time.sleep(0.2)                                     # well inside the dynamics
        os.killpg(p.pid, sig)
        _, err = p.communicate(timeout=TIMEOUT)
        err = err.decode(errors="replace")
        if sig == signal.SIGINT:
            assert p.returncode == 130, err
            assert err.rstrip().endswith("railwear run: interrupted") and "Traceback" not in err, err
        else:
            assert p.returncode == -signal.SIGKILL
        assert not [n for n in entries(out) if n.endswith(".h5")], sig     # no result, not even a failed one
    _rerun_run(case, out)


_KILL_WHILE_WRITING = """
import os, signal, sys
from railwear.wear.samples import ContactSamples
from railwear.cases.cli import main

def die(self, group):          # the samples are written last: the file is half-written here
    group.file.flush()
    os.kill(os.getpid(), signal.SIGKILL)

ContactSamples.write_hdf5 = die
main(["-q", "run", sys.argv[1]])
"""


def test_sigkill_while_writing_the_result_then_rerun(tmp_path):
    case = tiny_case(tmp_path)
    out = tmp_path / "out"
    p = subprocess.run([sys.executable, "-c", _KILL_WHILE_WRITING, str(case)], capture_output=True,
                       timeout=TIMEOUT)
    assert p.returncode == -signal.SIGKILL, p.stderr
    left = entries(out)
    assert len(left) == 1 and is_temp_name(left[0]), left          # a half-written temp, no tiny.h5
    _rerun_run(case, out)                                           # the temp is cleaned up


# =============================================================================================
# a sweep
# =============================================================================================
def _sweep_file(tmp_path: Path, n: int = 3) -> Path:
    """A sweep of ``n`` tiny runs (wheel.a = 0.97, 0.99, …) into ``tmp_path/runs``."""
    tiny_case(tmp_path)
    values = ", ".join(f"{0.97 + 0.02 * i:.2f}" for i in range(n))
    sw = tmp_path / "sw.toml"
    sw.write_text(f'base_case = "tiny.toml"\n[[parameters]]\npath = "wheel.a"\nvalues = [{values}]\n'
                  f'[execution]\nfolder = "{(tmp_path / "runs").as_posix()}"\n')
    return sw


def _table(runs: Path) -> list[dict]:
    with open(runs / "sw_results.csv", newline="") as fh:
        return list(csv.DictReader(fh))


def _resume(sw: Path, runs: Path, done: list[str], first_mtime: int, n: int, capsys,
            check: str = "sw_001") -> None:
    """Rerun the sweep: it resumes the ``done`` runs and completes the rest, one row each; the
    file of run ``check`` (modified at ``first_mtime``) is kept, not rerun."""
    from railwear.cases.cli import main

    capsys.readouterr()
    assert main(["sweep", str(sw), "--local-serial", "-q"]) == 0
    assert f"{n} runs ({len(done)} resumed, {n - len(done)} run, 0 failed)" in capsys.readouterr().out
    rows = _table(runs)
    assert [row["case"] for row in rows] == [f"sw_{i:03d}" for i in range(1, n + 1)]   # nothing duplicated
    assert all(row["status"] == "complete" for row in rows)
    assert (runs / f"{check}.h5").stat().st_mtime_ns == first_mtime                  # nothing lost, not rerun
    assert _temp_files(runs) == []


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGKILL], ids=["SIGINT", "SIGKILL"])
def test_signal_to_a_sweep_after_one_point_then_resume(tmp_path, capsys, sig):
    sw = _sweep_file(tmp_path)
    runs = tmp_path / "runs"
    p = _start(["-q", "sweep", str(sw), "--local-serial"])
    # SIGKILL once the table is there: it is written after every run, so it outlives the kill
    _wait_for_file(runs / ("sw_001.h5" if sig == signal.SIGINT else "sw_results.csv"), p)
    first = (runs / "sw_001.h5").stat().st_mtime_ns
    os.killpg(p.pid, sig)
    _, err = p.communicate(timeout=TIMEOUT)
    err = err.decode(errors="replace")
    if sig == signal.SIGINT:
        assert p.returncode == 130, err
        assert err.strip() == "railwear sweep: interrupted", err
        rows = _table(runs)                  # the table was written with the runs recorded so far
        assert all(r["status"] == "complete" and Path(r["result_file"]).is_file() for r in rows)
    else:
        assert p.returncode == -signal.SIGKILL
        rows = _table(runs)
        assert rows and rows[0]["case"] == "sw_001" and rows[0]["status"] == "complete", rows
    done = [n for n in entries(runs) if n.startswith("sw_0") and n.endswith(".h5")]
    _resume(sw, runs, done, first, 3, capsys)


# =============================================================================================
# Dask workers
# =============================================================================================
@pytest.fixture(scope="module")
def dask_client():
    from distributed import Client, LocalCluster

    cluster = LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                           dashboard_address="127.0.0.1:0", scheduler_kwargs={"dashboard": False},
                           silence_logs=logging.CRITICAL)
    client = Client(cluster)
    yield client
    client.close()
    cluster.close()


_WEAR_FIELDS = ("iterations/depth", "iterations/dr", "iterations/area", "summary/depth",
                "summary/wear_area_m2", "summary/final_dr", "samples/normal_force", "samples/creepage_x")


def test_same_case_and_seed_bit_identical_serially_and_on_dask(tmp_path, dask_client):
    from railwear.cases.sweep.execution import run_sweep
    from railwear.cases.sweep.load import load_sweep

    results = {}
    for mode in ("serial", "dask"):
        folder = tmp_path / mode
        tiny_case(folder, km=0.1, irregularity="low", seed=7)
        sw = folder / "sw.toml"
        sw.write_text(f'base_case = "tiny.toml"\n[[parameters]]\npath = "wheel.a"\nvalues = [0.98, 1.02]\n'
                      f'[execution]\nfolder = "{(folder / "runs").as_posix()}"\n')
        res = run_sweep(load_sweep(sw), serial=mode == "serial", client=None if mode == "serial" else dask_client,
                        progress=False)
        assert res.n_failed == 0, [r.reason for r in res.records]
        results[mode] = res
    for a, b in zip(results["serial"].records, results["dask"].records):
        assert a.outputs == b.outputs
        with h5py.File(a.result_file, "r") as fa, h5py.File(b.result_file, "r") as fb:
            assert fa.attrs["seed"] == fb.attrs["seed"] == 7
            for name in _WEAR_FIELDS:
                x, y = fa[name][()], fb[name][()]
                assert x.dtype == y.dtype and x.shape == y.shape and x.tobytes() == y.tobytes(), name
            assert np.max(fa["summary/depth"][()]) > 0


def test_killed_dask_worker_point_is_retried_and_the_sweep_finishes(tmp_path, dask_client):
    from railwear.cases.sweep.execution import run_sweep
    from railwear.cases.sweep.load import load_sweep

    sweep = load_sweep(_sweep_file(tmp_path, n=2))
    pids = dask_client.run(os.getpid)                      # worker address -> pid
    out: dict = {}
    th = threading.Thread(target=lambda: out.update(res=run_sweep(sweep, client=dask_client, progress=False)))
    th.start()
    t0 = time.monotonic()
    busy = []
    while not busy:
        assert time.monotonic() - t0 < TIMEOUT and th.is_alive(), "no point ever ran"
        busy = [a for a, keys in dask_client.processing().items() if keys and a in pids]
        time.sleep(0.01)
    os.kill(pids[busy[0]], signal.SIGKILL)                 # the worker dies in the middle of a point
    th.join(TIMEOUT)
    assert not th.is_alive()
    res = out["res"]
    assert [r.spec.name for r in res.records] == ["sw_001", "sw_002"]
    assert [r.status for r in res.records] == ["complete", "complete"], [r.reason for r in res.records]
    assert _temp_files(tmp_path / "runs") == []
    assert [r["case"] for r in _table(tmp_path / "runs")] == ["sw_001", "sw_002"]


def _executing(dask_worker) -> int:
    """Tasks a Dask worker's threads are running, cancelled ones included."""
    return len(dask_worker.state.executing)


def test_ctrl_c_stops_a_dask_sweep_and_its_workers_ignore_it(tmp_path, dask_client, capsys):
    """Ctrl-C reaches the workers too (one process group): with the sweep's plugin they ignore it
    (no event-loop tracebacks; the sweep closes them), and the sweep itself stops: the table
    keeps the runs done, the pending ones are cancelled, and the rerun resumes."""
    from railwear.cases._dask_plugins import IgnoreSigint
    from railwear.cases.sweep.execution import run_sweep
    from railwear.cases.sweep.load import load_sweep

    dask_client.register_plugin(IgnoreSigint())
    pids = dask_client.run(os.getpid)
    for pid in pids.values():
        os.kill(pid, signal.SIGINT)
    time.sleep(0.3)
    assert dask_client.run(os.getpid) == pids               # the same workers, alive
    # 6 points on 2 one-thread workers: the scheduler hands a worker its next point as soon as
    # one ends, and a loaded machine can deliver the first record late, so with 4 points all
    # of them had started (and, cancelled, ran to the end) before the Ctrl-C of the first
    # record (CI beside two wear runs). 6 leaves room for that lag.
    sw = _sweep_file(tmp_path, n=6)
    runs = tmp_path / "runs"
    recorded = []

    def ctrl_c_after_the_first_point(rec):
        recorded.append(rec.spec.name)
        if len(recorded) == 1:
            os.kill(os.getpid(), signal.SIGINT)

    with pytest.raises(KeyboardInterrupt):
        run_sweep(load_sweep(sw), client=dask_client, progress=False, on_record=ctrl_c_after_the_first_point)
    first_name = recorded[0]
    first = (runs / f"{first_name}.h5").stat().st_mtime_ns
    t0 = time.monotonic()
    # a point running on a worker ends: the scheduler forgets a cancelled task at once, but its
    # worker thread runs it to the end (and writes its file), so wait for the workers too
    while any(dask_client.processing().values()) or any(dask_client.run(_executing).values()):
        assert time.monotonic() - t0 < TIMEOUT
        time.sleep(0.05)
    rows = _table(runs)
    assert [r["case"] for r in rows] == [first_name] and rows[0]["status"] == "complete"
    done = [n for n in entries(runs) if n.startswith("sw_0") and n.endswith(".h5")]
    assert len(done) < 6                                    # it stopped
    _resume(sw, runs, done, first, 6, capsys, check=first_name)
