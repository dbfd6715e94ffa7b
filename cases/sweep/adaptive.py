"""An adaptive sweep (``[design] kind = "adaptive"``): Kriging rounds whose runs are sweep runs.

:func:`run_adaptive` drives :func:`surrogate.adaptive.adaptive_minimum` (the pure rounds: LHS,
fit, optimum, stop rule, infill) with an ``evaluate`` that turns each batch of points into the
sweep's next runs ``<sweep>_<id>`` (ids in the order the points are added: the initial LHS is
``001`` … ``<count>``) and runs them as one batch through the sweep's own machinery
(:func:`cases.sweep.execution.run_specs` on one :class:`~cases.sweep.execution.Runner`: the
local Dask cluster, ``--scheduler`` or ``--local-serial``; the cluster is started once for all
rounds). The value of a run is its ``design.output`` column; a failed run is NaN (left out of
the fit, listed in the JSON and the table with its reason).

Resume: a rerun of the same command recomputes the same rounds (they are deterministic for the
sweep file and the run values), and each round's runs whose result files are complete and match
are read back instead of run (as in any sweep), so it continues where it stopped; a run whose
point differs from the stored one (the sweep file changed) is stale and runs again.

After every round the results tables are written (atomically, as by every sweep) and
``<folder>/<sweep>_adaptive.json`` (atomically): the settings, ``status`` ("running" or
"stopped"), ``stop_reason``, the run counts, the failed runs, the optimum, and per round the run
ids added, the optimum (by column), its movement, whether it was within the tolerance and the
leave-one-out RMSE of the fit [output units].
"""
from __future__ import annotations

import json
import math
import time

import numpy as np

from railwear.cases.atomic import atomic_output
from railwear.cases.sweep.designs import adaptive_settings, make_run, run_id_width
from railwear.cases.sweep.execution import (RunRecord, Runner, SweepResult, close_runner, prepare_folder,
                                            progress_bar, run_specs)
from railwear.cases.sweep.schema import RunSpec, Sweep
from railwear.cases.sweep.tables import write_tables

__all__ = ["run_adaptive", "adaptive_document", "STOP_MESSAGES"]

STOP_MESSAGES = {
    "converged": "the optimum moved less than the tolerance",
    "max_runs": "max_runs reached",
    "no_candidates": "no infill point left far enough from the runs",
    "too_few_complete": "too few complete runs for a Kriging fit",
    "constant_output": "the output is the same in every complete run: no optimum",
}


def _value(rec: RunRecord, output: str) -> float:
    v = rec.outputs.get(output, math.nan) if rec.status == "complete" else math.nan
    v = float(v) if v is not None else math.nan
    return v if math.isfinite(v) else math.nan


def adaptive_document(sweep: Sweep, settings: dict, specs: list[RunSpec], records: dict, rounds: list,
                      stop_reason: str | None, wall_time_s: float) -> dict:
    """The content of ``<sweep>_adaptive.json`` (plain data)."""
    cols = sweep.columns
    named = lambda x: None if x is None else {c: float(v) for c, v in zip(cols, x)}  # noqa: E731
    finite = lambda v: None if v is None or not math.isfinite(v) else float(v)  # noqa: E731
    failed = [s.run_id for s in specs if s.index in records and records[s.index].status != "complete"]
    last = rounds[-1] if rounds else None
    return {
        "sweep": sweep.name, "source": sweep.source, "inputs": cols, "output": settings["output"],
        "settings": {"count": settings["n_initial"], "seed": settings["seed"],
                     "criterion": settings["criterion"], "batch": settings["batch"],
                     "tolerance": named(settings["tolerance"]), "max_runs": settings["max_runs"],
                     "patience": settings["patience"], "noise": settings["noise"]},
        "status": "running" if stop_reason is None else "stopped",
        "stop_reason": stop_reason, "stop_message": STOP_MESSAGES.get(stop_reason),
        "n_runs": len(specs), "n_complete": sum(1 for s in specs if s.index in records
                                                and records[s.index].status == "complete"),
        "n_failed": len(failed), "failed_runs": failed,
        "n_rounds": len(rounds),
        "optimum": named(None if last is None else last.optimum),
        "optimum_value": finite(None if last is None else last.value),
        "rounds": [{"round": r.index, "runs_added": [specs[i].run_id for i in r.added],
                    "n_runs": r.n_runs, "n_complete": r.n_complete,
                    "optimum": named(r.optimum), "value": finite(r.value), "movement": named(r.movement),
                    "within_tolerance": r.within_tolerance, "loo_rmse": finite(r.loo_rmse)}
                   for r in rounds],
        "wall_time_s": wall_time_s,
    }


def _write_json(path, doc: dict) -> None:
    with atomic_output(path) as tmp:
        tmp.write_text(json.dumps(doc, indent=1), encoding="utf-8")


def run_adaptive(sweep: Sweep, *, scheduler: str | None = None, workers: int | None = None,
                 resume: bool = True, serial: bool = False, progress: bool = True, client=None,
                 on_record=None) -> SweepResult:
    """Run (or resume) an adaptive sweep (module doc); the arguments are :func:`run_sweep`'s.
    Returns the records in run order, with ``adaptive`` = the JSON document."""
    from railwear.surrogate.adaptive import adaptive_minimum

    t0 = time.perf_counter()
    settings = adaptive_settings(sweep)
    output = settings["output"]
    width = run_id_width(sweep, settings["max_runs"])
    folder = prepare_folder(sweep)
    runner = Runner(sweep, folder, serial=serial, scheduler=scheduler, workers=workers, client=client,
                    resume=resume)
    bar = progress_bar(sweep, settings["max_runs"], progress)
    specs: list[RunSpec] = []
    records: dict[int, RunRecord] = {}
    rounds: list = []
    json_path = sweep.adaptive_path()

    def ordered() -> list[RunRecord]:
        return [records[s.index] for s in specs if s.index in records]

    def evaluate(points: np.ndarray) -> np.ndarray:
        batch = [make_run(sweep, len(specs) + i, row, width) for i, row in enumerate(points.tolist())]
        specs.extend(batch)
        try:
            recs = run_specs(sweep, batch, runner, records, resume=resume, bar=bar, on_record=on_record)
        finally:
            write_tables(sweep, ordered())
        return np.array([_value(r, output) for r in recs], dtype=float)

    def on_round(rnd) -> None:
        rounds.append(rnd)
        _write_json(json_path, adaptive_document(sweep, settings, specs, records, rounds, None,
                                                 time.perf_counter() - t0))

    kwargs = {k: settings[k] for k in ("n_initial", "criterion", "batch", "tolerance", "max_runs", "seed",
                                       "patience")}
    bounds = [p.bounds for p in sweep.parameters]
    try:
        result = adaptive_minimum(evaluate, bounds, on_round=on_round,
                                  kriging={"noise": settings["noise"]}, **kwargs)
    finally:
        close_runner(runner, bar)
    doc = adaptive_document(sweep, settings, specs, records, rounds, result.stop_reason,
                            time.perf_counter() - t0)
    _write_json(json_path, doc)
    tables = sweep.table_paths()
    return SweepResult(sweep, ordered(), time.perf_counter() - t0, runner.mode, runner.n_workers, tables,
                       adaptive=doc)
