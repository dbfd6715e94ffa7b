"""Running a sweep: one run (:func:`execute_run`), the whole sweep (:func:`run_sweep`) and its records.

Execution (:func:`run_sweep`):

* **Dask** (default): a :class:`distributed.LocalCluster` on this machine with one single-threaded
  worker process per core (``--workers N`` to change), scheduler and its HTTP endpoint bound to
  127.0.0.1 (random free ports), no dashboard; or an existing scheduler (``--scheduler tcp://HOST:PORT``). Only the base-case path,
  the overrides, the run name and the output folder are sent to a worker; the worker loads the
  case and builds the Exudyn model itself (Exudyn models with Python user functions cannot be
  pickled). Workers must therefore see the same file system (base case, line and profile files,
  output folder) at the same absolute paths.
* **serial** (``--local-serial``): a plain loop in this process, no Dask (the baseline of
  ``benchmarks/bench_sweep.py``).

Each run is single-core in both paths (one worker thread, Numba limited to one thread in the run):
a sweep gets its parallelism from the runs, not from inside one run. :func:`run_specs` runs (or
resumes) one batch of runs on a :class:`Runner`, which keeps its client and cluster from one batch
to the next: a sweep is one batch, an adaptive design (:mod:`cases.sweep.adaptive`) one per round.

Cluster use (SLURM via dask-jobqueue; the sweep only needs a scheduler address)::

    # on the login node, in the project's venv (pip install dask-jobqueue):
    from dask_jobqueue import SLURMCluster
    cluster = SLURMCluster(cores=1, processes=1, memory="4GB", walltime="04:00:00",
                           job_extra_directives=["--partition=compute"],
                           python="/path/to/railwear/.venv/bin/python")
    cluster.scale(jobs=24)           # 24 one-core jobs = 24 workers
    print(cluster.scheduler_address) # tcp://10.1.2.3:8786
    # then, from the same machine:  railwear sweep railwear/examples/paper_12x6.toml --scheduler tcp://10.1.2.3:8786

or start ``dask scheduler`` on one node and ``dask worker tcp://HOST:8786 --nworkers 1
--nthreads 1`` in each batch job. Use one thread per worker: a run is single-core and holds the
GIL most of the time.

Resume (default on, ``--no-resume`` to rerun everything): a run whose result file exists with
root attribute ``status = "complete"`` **and** whose stored case echo equals the case of this run
is skipped and its row rebuilt from the file; a run that failed, is missing or is stale (the sweep
file changed the run's values) runs again. An interrupted sweep loses only the runs in progress
(result files are written atomically), and its tables hold every run done: they are written
again after each run, not only at the end.

Checks (``[checks] stability = true``): after its wear run, each run's case (its profiles and
springs, with ``checks.load``) goes through :func:`cases.checks.run_stability`; the critical
speed becomes the output column ``critical_speed_kmh`` (as the check reports it: where the limit
cycle dies out, or ``v_start`` if no hunting starts, ``v_end`` if it never dies out), and the
whole check result goes to ``<folder>/<run>_checks.json`` (atomic; read back on resume, a run
without it runs again). A check whose simulation fails marks the run failed, so the surrogate
table only holds design points with both numbers.

Failures: a run whose overrides are invalid (:class:`~cases.config.ConfigError`, e.g. a value out
of range or a missing line file) or whose simulation fails (derailment, wear error: the result
file is marked failed) is recorded with status ``failed`` and its reason, and the sweep goes on.
Such failures are deterministic and are not retried. Any other exception (a crash, an I/O error,
a lost worker) is retried up to ``execution.retries`` times, then recorded as failed.
"""
from __future__ import annotations

import dataclasses
import json
import math
import os
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

from railwear.cases.atomic import atomic_output
from railwear.cases.sweep.designs import expand
from railwear.cases.sweep.schema import CHECK_FIELDS, ChecksSection, RunSpec, Sweep
from railwear.cases.sweep.tables import write_tables

__all__ = ["RunRecord", "SweepResult", "run_sweep", "run_specs", "Runner", "prepare_folder", "progress_bar",
           "close_runner",
           "execute_run", "build_run_case", "checks_path", "run_checks_of", "default_workers"]


# =============================================================================================
# one run (executed in a Dask worker, or in the serial loop)
# =============================================================================================
def build_run_case(base_case, overrides: dict, name: str):
    """The run's :class:`~cases.config.Case`: base case + overrides, renamed ``name``."""
    from railwear.cases.config import load_case

    case = load_case(base_case)
    if overrides:
        case = case.with_overrides(overrides)
    return dataclasses.replace(case, name=name)


def _outputs_of(summary, outputs) -> dict:
    out = {}
    for f in outputs:
        if f in CHECK_FIELDS:
            continue
        base, _, sub = f.partition(".")
        if sub:
            table = getattr(summary, base) or {}     # wear_area_mm2.<wheel>, limit_km.<limit>
            out[f] = float(table.get(sub, math.nan))
        else:
            out[f] = float(getattr(summary, base))
    return out


def checks_path(out_dir, name: str) -> Path:
    """The JSON file of a run's ``[checks]`` results."""
    return Path(out_dir) / f"{name}_checks.json"


def run_checks_of(case, checks: dict, out_dir, name: str) -> tuple[dict, str]:
    """Run the sweep's ``[checks]`` on a run's case and write ``<run>_checks.json``
    (atomically); returns (output values by column, failure reason or "")."""
    from railwear.cases.checks import run_stability

    settings = ChecksSection(**checks)
    check_case = case.with_overrides({"vehicle.load": settings.load})
    res = run_stability(check_case, **settings.stability_kwargs())
    v = res.values
    crit = v.get("critical_speed_kmh")
    reason = "" if v.get("status") == "complete" and crit is not None else (
        f"stability check: {v.get('detection')}; {v.get('message') or v.get('critical_speed_note')}")
    doc = {"case_toml": case.to_toml(), "checks": checks, "stability": res.as_json()}
    with atomic_output(checks_path(out_dir, name)) as tmp:
        tmp.write_text(json.dumps(doc, indent=1, default=str), encoding="utf-8")
    return {"critical_speed_kmh": float(crit) if crit is not None else math.nan}, reason


def _read_checks(path: Path, case, checks: dict) -> dict | None:
    """The check outputs stored in ``path`` if they belong to this case and these settings."""
    from railwear.cases.config import same_case

    try:
        doc = json.loads(path.read_text(encoding="utf-8"))
        if doc.get("checks") != checks or not same_case(str(doc.get("case_toml")), case):
            return None
        crit = doc["stability"].get("critical_speed_kmh")
    except (OSError, ValueError, KeyError, AttributeError):
        return None
    return None if crit is None else {"critical_speed_kmh": float(crit)}


def execute_run(base_case: str, overrides: dict, name: str, out_dir: str, outputs: tuple,
                numba_threads: int | None = None, checks: dict | None = None, resume: bool = True) -> dict:
    """Run one sweep run (and its ``checks``, see the module doc); returns a plain record dict
    (status, reason, outputs, wall_time_s, result_file). Only plain data goes in and out, so it
    works in any Dask worker: the case and the Exudyn model are built here.

    Deterministic failures (invalid overrides, model failures) return status "failed"; other
    exceptions propagate so that the caller (Dask ``retries`` or the serial loop) tries again.
    ``resume``: a run that was interrupted continues from its checkpoint (:mod:`cases.checkpoint`).
    """
    from railwear.cases.run import run_case

    t0 = time.perf_counter()
    if numba_threads:
        try:
            import numba

            numba.set_num_threads(min(numba_threads, numba.config.NUMBA_NUM_THREADS))
        except Exception:  # pragma: no cover - numba missing or threading layer refuses
            pass
    nan_out = {f: math.nan for f in outputs}
    result_file = str(Path(out_dir) / f"{name}.h5")

    def failed(exc):
        return {"status": "failed", "reason": f"{type(exc).__name__}: {exc}", "outputs": nan_out,
                "wall_time_s": time.perf_counter() - t0, "result_file": ""}

    try:
        case = build_run_case(base_case, overrides, name)
    except ValueError as exc:  # ConfigError and other input errors: deterministic
        return failed(exc)
    try:
        summary = run_case(case, out_dir=out_dir, quiet=True, resume=resume)
    except (ValueError, FileNotFoundError) as exc:  # bad input met while building (profiles, line)
        return failed(exc)
    outs = _outputs_of(summary, outputs) if summary.status == "complete" else nan_out
    status, reason = summary.status, summary.reason
    if checks and status == "complete":
        try:
            check_outs, check_reason = run_checks_of(case, checks, out_dir, name)
        except ValueError as exc:   # the check's case is invalid (e.g. load override): deterministic
            check_outs, check_reason = {f: math.nan for f in CHECK_FIELDS}, f"checks: {exc}"
        outs = {**outs, **check_outs}
        if check_reason:
            status, reason = "failed", check_reason
    outs = {f: outs.get(f, math.nan) for f in outputs}
    return {"status": status, "reason": reason, "outputs": outs,
            "wall_time_s": time.perf_counter() - t0 if checks else float(summary.wall_time_s),
            "result_file": str(summary.result_file or result_file)}


# =============================================================================================
# resume
# =============================================================================================
def _complete_result(spec: RunSpec, sweep: Sweep) -> dict | None:
    """The record of an existing complete result file of this run, or None (missing, failed,
    unreadable, or stale: the stored case differs from this run's case)."""
    from railwear import hdf5 as rh5
    from railwear.cases.config import same_case
    from railwear.cases.results import read_summary

    path = sweep.folder_abs() / f"{spec.name}.h5"
    if not path.is_file():
        return None
    try:   # a foreign, damaged or truncated file is a ResultFileError (a ValueError): run again
        with rh5.reading(path, kind="run") as f:
            if str(f.attrs.get("status", "")) != "complete":
                return None
            stored = f["case_toml"][()] if "case_toml" in f else b""
        stored = stored.decode() if isinstance(stored, bytes) else str(stored)
        case = build_run_case(sweep.base_case, spec.overrides, spec.name)
        if not same_case(stored, case):      # stale: the sweep file changed the run's values
            return None
        summary = read_summary(path)
    except (OSError, KeyError, ValueError):
        return None
    outputs = _outputs_of(summary, sweep.outputs)
    if sweep.checks:
        checked = _read_checks(checks_path(sweep.folder_abs(), spec.name), case, sweep.checks)
        if checked is None:
            return None
        outputs.update(checked)
    return {"status": "complete", "reason": "", "outputs": {f: outputs[f] for f in sweep.outputs},
            "wall_time_s": float(summary.wall_time_s), "result_file": str(path)}


# =============================================================================================
# the sweep
# =============================================================================================
@dataclass
class RunRecord:
    spec: RunSpec
    status: str
    reason: str
    outputs: dict
    wall_time_s: float
    result_file: str
    skipped: bool = False   #: taken from an existing complete result file (resume)

    def row(self, sweep: Sweep) -> dict:
        r = {"run_id": self.spec.run_id, "case": self.spec.name, **self.spec.values,
             "status": self.status, "reason": self.reason}
        r.update({f: self.outputs.get(f, math.nan) for f in sweep.outputs})
        if "wall_time_s" not in sweep.outputs:
            r["wall_time_s"] = self.wall_time_s
        r["result_file"] = self.result_file
        return r


@dataclass
class SweepResult:
    sweep: Sweep
    records: list[RunRecord]
    wall_time_s: float
    mode: str                       #: "serial" | "local-cluster" | "scheduler" | "client"
    n_workers: int
    tables: tuple[Path, Path, Path]
    adaptive: dict | None = None    #: an adaptive design: the content of ``<sweep>_adaptive.json``

    @property
    def n_skipped(self) -> int:
        return sum(r.skipped for r in self.records)

    @property
    def n_failed(self) -> int:
        return sum(r.status != "complete" for r in self.records)

    @property
    def n_ran(self) -> int:
        return sum(not r.skipped for r in self.records)

    def rows(self) -> list[dict]:
        return [r.row(self.sweep) for r in self.records]


def _record(spec: RunSpec, rec: dict, skipped: bool = False) -> RunRecord:
    return RunRecord(spec, rec["status"], rec["reason"], dict(rec["outputs"]), float(rec["wall_time_s"]),
                     rec["result_file"], skipped)


def _crash_record(spec: RunSpec, exc: BaseException, attempts: int, sweep: Sweep) -> RunRecord:
    reason = f"{type(exc).__name__}: {' '.join(str(exc).split())} (after {attempts} attempt(s))"
    return RunRecord(spec, "failed", reason, {f: math.nan for f in sweep.outputs}, 0.0, "")


def default_workers() -> int:
    """Cores available to this process."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not Linux
        return max(1, os.cpu_count() or 1)


def prepare_folder(sweep: Sweep) -> Path:
    """The sweep folder, checked writable (before any run, not after them), created, and cleared of
    the temporary files of runs killed in an earlier attempt."""
    from railwear._atomic import check_writable, clean_stale_temp
    from railwear.errors import OutputError

    folder = sweep.folder_abs()
    check_writable(folder, folder=True, what="sweep folder")
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise OutputError(f"sweep folder {folder}: {exc.strerror or exc}") from None
    clean_stale_temp(folder)
    return folder


def close_runner(runner: "Runner", bar) -> None:
    """Close the runner (its cluster) and then the progress bar, even if the first fails."""
    try:
        runner.close()
    finally:
        if bar is not None:
            bar.close()


def progress_bar(sweep: Sweep, total: int, enabled: bool):
    """The sweep's tqdm bar (None when ``enabled`` is false)."""
    if not enabled:
        return None
    from tqdm import tqdm

    return tqdm(total=total, unit="run", desc=sweep.name, dynamic_ncols=True, smoothing=0.1)


class Runner:
    """Runs batches of a sweep's runs: a plain loop in this process (``serial``), or Dask — an
    existing ``client``, else a Client of ``scheduler``, else a LocalCluster of ``workers`` (default:
    one per core, at most one per pending run of the first batch) single-threaded worker processes.
    The client (and a cluster) is made at the first batch with runs and kept for the later ones;
    :meth:`close` ends what this runner started. ``mode`` / ``n_workers`` say what ran."""

    def __init__(self, sweep: Sweep, folder: Path, *, serial: bool = False, scheduler: str | None = None,
                 workers: int | None = None, client=None, resume: bool = True):
        self.sweep, self.folder, self.serial, self.resume = sweep, folder, serial, resume
        self.scheduler, self.workers = scheduler, workers
        self.client, self.cluster, self.own_client = client, None, client is None
        self.mode, self.n_workers = "serial", 1
        self._started = False

    def _args(self, spec: RunSpec) -> tuple:
        sw = self.sweep
        return str(sw.base_case), spec.overrides, spec.name, str(self.folder), tuple(sw.outputs)

    def run(self, todo: list[RunSpec], done: Callable[[RunRecord], None]) -> None:
        """Run ``todo``; ``done(record)`` as each one ends (a crash after the retries is a failed
        record). Ctrl-C (or an error here) cancels the runs not yet started and propagates."""
        if not todo:
            return
        if self.serial:
            self._run_serial(todo, done)
        else:
            if not self._started:
                self._start(len(todo))
            self._run_dask(todo, done)

    def _run_serial(self, todo, done) -> None:
        sw = self.sweep
        for spec in todo:
            for attempt in range(1, sw.retries + 2):
                try:
                    rec = _record(spec, execute_run(*self._args(spec), numba_threads=1, checks=sw.checks,
                                                    resume=self.resume))
                    break
                except (KeyboardInterrupt, SystemExit):
                    raise
                except Exception as exc:  # noqa: BLE001 - crash: retry, then record
                    if attempt > sw.retries:
                        rec = _crash_record(spec, exc, attempt, sw)
            done(rec)

    def _start(self, n_pending: int) -> None:
        import logging

        from distributed import Client, LocalCluster

        self._started = True
        if self.client is not None:
            self.mode = "client"
        elif self.scheduler:
            self.client = Client(self.scheduler)
            self.mode = "scheduler"
        else:
            import signal
            import threading

            from railwear.cases._dask_plugins import IgnoreSigint

            n = self.workers or min(default_workers(), n_pending)
            # the workers are spawned ignoring SIGINT (inherited; the plugin keeps it so for workers
            # a nanny restarts): Ctrl-C is this process's to handle (stop, write the table, close)
            main = threading.current_thread() is threading.main_thread()
            old = signal.signal(signal.SIGINT, signal.SIG_IGN) if main else None
            try:
                self.cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True, host="127.0.0.1",
                                            dashboard_address="127.0.0.1:0", scheduler_kwargs={"dashboard": False},
                                            silence_logs=logging.ERROR)
                self.client = Client(self.cluster)
                self.client.register_plugin(IgnoreSigint())
            finally:
                if main:
                    signal.signal(signal.SIGINT, old)
            self.mode = "local-cluster"
        if self.cluster is not None:
            self.n_workers = len(self.cluster.workers)
        else:
            try:
                self.n_workers = len(self.client.scheduler_info(n_workers=-1).get("workers", {}))
            except TypeError:  # older distributed: no n_workers argument
                self.n_workers = len(self.client.scheduler_info().get("workers", {}))

    def _run_dask(self, todo, done) -> None:
        from distributed import as_completed

        sw, client = self.sweep, self.client
        futures = {}
        try:
            for spec in todo:
                fut = client.submit(execute_run, *self._args(spec), numba_threads=1, checks=sw.checks,
                                    resume=self.resume,
                                    key=f"railwear-{spec.name}-{os.getpid()}-{time.time_ns()}", pure=False,
                                    retries=sw.retries)
                futures[fut] = spec
            for fut in as_completed(futures):
                spec = futures[fut]
                try:
                    rec = _record(spec, fut.result())
                except (KeyboardInterrupt, SystemExit):
                    raise
                except Exception as exc:  # noqa: BLE001 - crashed after the retries, or a lost worker
                    rec = _crash_record(spec, exc, sw.retries + 1, sw)
                done(rec)
        except BaseException:
            # Ctrl-C (or an error here): the runs not yet started are cancelled (one running on a
            # worker finishes its atomic write or is lost with its worker; a rerun resumes)
            if futures:
                try:
                    client.cancel(list(futures))
                except Exception:  # noqa: BLE001 - the cluster may be going away already
                    pass
            raise

    def close(self) -> None:
        """Close the client and cluster this runner started (not a client it was given)."""
        if self.own_client and self.client is not None:
            try:
                self.client.close()
            finally:
                if self.cluster is not None:
                    self.cluster.close()
            self.client = self.cluster = None


def run_specs(sweep: Sweep, specs: list[RunSpec], runner: Runner, records: dict[int, RunRecord], *,
              resume: bool = True, bar=None, on_record: Callable[[RunRecord], None] | None = None
              ) -> list[RunRecord]:
    """Run (or resume) the runs ``specs`` of ``sweep`` on ``runner``: a run whose result file is
    complete and matches it is taken from that file (``skipped``), the others run. Every record
    goes into ``records`` (by run index) as it arrives, so that an interrupted batch keeps the
    runs done, and the sweep's tables are written again after every run that ran (atomically,
    every record so far in run order: a sweep that is killed, even with SIGKILL, leaves the table
    of its runs done); ``on_record`` is then called for the run. Returns the records in ``specs``
    order."""
    todo: list[RunSpec] = []
    n_resumed = 0
    for spec in specs:
        found = _complete_result(spec, sweep) if resume else None
        if found is not None:
            records[spec.index] = _record(spec, found, skipped=True)
            n_resumed += 1
        else:
            todo.append(spec)
    if bar is not None and n_resumed:
        bar.update(n_resumed)
        bar.set_postfix_str(f"{sum(r.skipped for r in records.values())} resumed", refresh=True)

    def done(rec: RunRecord):
        records[rec.spec.index] = rec
        if bar is not None:
            nf = sum(r.status != "complete" for r in records.values())
            bar.update(1)
            if nf:
                bar.set_postfix_str(f"{nf} failed", refresh=True)
        write_tables(sweep, [records[i] for i in sorted(records)])
        if on_record is not None:
            on_record(rec)

    runner.run(todo, done)
    return [records[s.index] for s in specs]


def run_sweep(sweep: Sweep, *, scheduler: str | None = None, workers: int | None = None,
              resume: bool = True, serial: bool = False, progress: bool = True,
              client=None, on_record: Callable[[RunRecord], None] | None = None) -> SweepResult:
    """Run (or resume) the sweep and write its tables; returns the records in design order.

    ``serial``: plain loop in this process. Otherwise Dask: ``client`` (an existing
    :class:`distributed.Client`), else ``scheduler`` (address of a running scheduler), else a
    LocalCluster with ``workers`` (default: one per core, at most one per pending run) single-
    threaded worker processes, scheduler on 127.0.0.1, no dashboard. An adaptive design runs its
    rounds (:func:`cases.sweep.adaptive.run_adaptive`, same arguments).
    """
    if sweep.design.kind == "adaptive":
        from railwear.cases.sweep.adaptive import run_adaptive

        return run_adaptive(sweep, scheduler=scheduler, workers=workers, resume=resume, serial=serial,
                            progress=progress, client=client, on_record=on_record)
    t0 = time.perf_counter()
    specs = expand(sweep)
    folder = prepare_folder(sweep)
    records: dict[int, RunRecord] = {}
    runner = Runner(sweep, folder, serial=serial, scheduler=scheduler, workers=workers, client=client,
                    resume=resume)
    bar = progress_bar(sweep, len(specs), progress)
    try:
        run_specs(sweep, specs, runner, records, resume=resume, bar=bar, on_record=on_record)
    finally:
        try:
            close_runner(runner, bar)
        finally:
            ordered = [records[s.index] for s in specs if s.index in records]
            tables = write_tables(sweep, ordered)
    return SweepResult(sweep, ordered, time.perf_counter() - t0, runner.mode, runner.n_workers, tables)
