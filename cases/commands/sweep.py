"""``railwear sweep``: run a parameter sweep (design over case keys) on Dask, or in a plain loop.

::

    railwear sweep SWEEP.toml [--scheduler tcp://HOST:PORT] [--workers N] [--resume | --no-resume]
                              [--local-serial] [--dry-run] [--json PATH|-] [-q] [-v]

Default: a LocalCluster on this machine, one single-threaded worker process per core (``--workers
N`` to change), scheduler on 127.0.0.1, no dashboard. ``--scheduler`` uses a running Dask
scheduler instead (e.g. a dask-jobqueue SLURMCluster; see :mod:`railwear.cases.sweep.execution`).
``--local-serial`` runs the same runs in a plain loop in this process, without Dask. ``--resume`` (default) skips runs
whose result file is complete and matches the run; ``--no-resume`` reruns everything.
``--dry-run`` prints the runs and exits. Exit status 0 when every run is complete, 3 when some
failed (the table records their reasons), 2 for a bad sweep file.

An adaptive design (``[design] kind = "adaptive"``) runs its Kriging rounds with the same options
(:mod:`railwear.cases.sweep.adaptive`); ``--dry-run`` prints its initial runs, and the report
ends with the rounds' stop reason and optimum (also in ``FOLDER/<sweep>_adaptive.json``).
"""
from __future__ import annotations

import argparse
from pathlib import Path

from railwear.cases.commands._common import add_json, report, write_json, wrote


def _positive(text: str) -> int:
    try:
        n = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"--workers {text!r} is not an integer") from None
    if n < 1:
        raise argparse.ArgumentTypeError(f"--workers must be >= 1, got {n}")
    return n


def add_parser(sub) -> None:
    p = sub.add_parser("sweep", help="parameter sweep of a case on Dask (resumable), results table",
                       description="Run the runs of a sweep file (base case, [[parameters]], [design], "
                                   "[outputs], [execution]) on a Dask cluster or in a plain loop. Each "
                                   "run writes FOLDER/<sweep>_<id>.h5; the table goes to "
                                   "FOLDER/<sweep>_results.csv/.h5 and FOLDER/<sweep>_surrogate.csv. "
                                   "Exit status 3 when some run failed.")
    p.add_argument("sweep", type=Path, help="sweep file (TOML), e.g. demo_3x2.toml of 'railwear examples'")
    g = p.add_mutually_exclusive_group()
    g.add_argument("--scheduler", default=None, metavar="ADDR",
                   help="address of a running Dask scheduler (tcp://HOST:PORT), e.g. of a SLURM cluster")
    g.add_argument("--local-serial", action="store_true",
                   help="plain loop in this process, no Dask (baseline)")
    p.add_argument("--workers", type=_positive, default=None, metavar="N",
                   help="worker processes of the local cluster (default: one per core)")
    p.add_argument("--resume", action=argparse.BooleanOptionalAction, default=True,
                   help="skip runs whose result file is complete and matches (default: on)")
    p.add_argument("--dry-run", action="store_true", help="print the runs and exit")
    add_json(p, "the runs (id, values, status, reason) and the tables")
    p.set_defaults(func=run, json_checked_by_command=True)


def run(args) -> int:
    from railwear.cases.commands._common import check_json
    from railwear.cases.sweep.designs import expand
    from railwear.cases.sweep.execution import run_sweep
    from railwear.cases.sweep.load import load_sweep
    from railwear.errors import EXIT_RUN_FAILED, UserInputError

    if args.workers is not None and args.scheduler:
        raise UserInputError("--workers applies to the local cluster, not to --scheduler")
    sweep = load_sweep(args.sweep)
    check_json(args, creates=None if args.dry_run else sweep.folder_abs())   # before any run
    specs = expand(sweep)
    cols = sweep.columns
    say = report(args)
    adaptive = sweep.design.kind == "adaptive"
    if args.dry_run:
        if adaptive:
            from railwear.cases.sweep.designs import adaptive_settings

            st = adaptive_settings(sweep)
            say(f"sweep {sweep.name}: adaptive design of {sweep.base_case}: {len(specs)} initial runs, then "
                f"{st['criterion']} infill ({st['batch']} per round) up to {st['max_runs']} runs in all, "
                f"minimising {st['output']}; folder {sweep.folder_abs()}")
        else:
            say(f"sweep {sweep.name}: {len(specs)} runs of {sweep.base_case} ({sweep.design.kind}), "
                f"folder {sweep.folder_abs()}")
        say("  " + "  ".join(["run_id", *cols]))
        for s in specs:
            say("  " + "  ".join([s.run_id, *(f"{s.values[c]:g}" if isinstance(s.values[c], float)
                                              else str(s.values[c]) for c in cols)]))
        write_json(args, {"sweep": sweep.name, "base_case": str(sweep.base_case),
                          "folder": str(sweep.folder_abs()), "design": sweep.design.kind,
                          "runs": [{"run_id": s.run_id, "values": dict(s.values)} for s in specs]},
                   "runs", default=str)
        return 0
    res = run_sweep(sweep, scheduler=args.scheduler, workers=args.workers, resume=args.resume,
                    serial=args.local_serial, progress=not args.quiet)
    how = {"serial": "plain loop", "local-cluster": f"local cluster, {res.n_workers} worker(s)",
           "scheduler": f"scheduler {args.scheduler}, {res.n_workers} worker(s)"}.get(res.mode, res.mode)
    say(f"sweep {sweep.name}: {len(res.records)} runs ({res.n_skipped} resumed, {res.n_ran} run, "
        f"{res.n_failed} failed) in {res.wall_time_s:.1f} s ({how})")
    for r in res.records:
        if r.status != "complete":
            say(f"  failed {r.spec.name} ({', '.join(f'{c}={r.spec.values[c]}' for c in cols)}): {r.reason}")
    ad = res.adaptive
    if ad is not None:
        opt = ad["optimum"]
        where = ("no optimum" if opt is None else
                 ", ".join(f"{c} = {v:.6g}" for c, v in opt.items()) + f": {ad['output']} = {ad['optimum_value']:.6g}")
        say(f"adaptive: stopped after {ad['n_rounds']} rounds, {ad['n_runs']} runs ({ad['stop_message']}); "
            f"optimum {where}")
    csv_path, h5_path, sur_path = res.tables
    for what, path in (("table", csv_path), ("table", h5_path), ("surrogate input", sur_path)):
        wrote(what, path)
    if ad is not None:
        wrote("adaptive rounds", sweep.adaptive_path())
    write_json(args, {"sweep": sweep.name, "mode": res.mode, "n_workers": res.n_workers,
                      "wall_time_s": res.wall_time_s, "n_failed": res.n_failed, "n_skipped": res.n_skipped,
                      "runs": [{"run_id": r.spec.run_id, "values": dict(r.spec.values), "status": r.status,
                                "reason": r.reason, "result_file": str(r.result_file), "skipped": r.skipped}
                               for r in res.records],
                      "tables": {"csv": str(csv_path), "hdf5": str(h5_path), "surrogate": str(sur_path)},
                      **({"adaptive": ad, "adaptive_json": str(sweep.adaptive_path())} if ad is not None else {})},
               "runs", default=str, done=f"the sweep finished; its table is {csv_path}")
    return 0 if res.n_failed == 0 else EXIT_RUN_FAILED
