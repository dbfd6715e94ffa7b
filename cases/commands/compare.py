"""``railwear compare``: the re-profiling mileage of several runs, side by side (issue 19).

::

    railwear compare RESULT.h5 ... | SWEEP_results.csv [--json PATH|-]

One row per run: case, wheel profile, k_outer, status, mileage run, the first EN 15313 limit
[A] reached (its mileage, limit and wheel: the re-profiling mileage) and the mileage at which the
first wheel reached each limit (:mod:`railwear.cases.compare`). It runs nothing: run the cases, or
the sweep ``railwear/examples/longterm_compare.toml``, first.
"""
from __future__ import annotations

from pathlib import Path

from railwear.cases.commands._common import add_json, report, write_json


def add_parser(sub) -> None:
    p = sub.add_parser("compare", help="re-profiling mileage of runs side by side (EN 15313 limits)",
                       description="Tabulate the re-profiling mileage of run result files (or of the runs of "
                                   "a sweep's <sweep>_results.csv): the first EN 15313 limit reached "
                                   "(mileage, limit, wheel) and the mileage of each limit, per run; for a run "
                                   "that reached none, the first limit projected from the trend of its last "
                                   "half of mileage (an extrapolation, marked so).")
    p.add_argument("results", type=Path, nargs="+", metavar="RESULT",
                   help="run result files (.h5) or a sweep results table (<sweep>_results.csv)")
    add_json(p, "the rows")
    p.set_defaults(func=run)


def run(args) -> int:
    from railwear.cases.compare import compare_rows, format_table

    rows = compare_rows(args.results)
    say = report(args)
    say(f"railwear compare: {len(rows)} run(s); EN 15313 limits [A], mileages interpolated between wear steps")
    for line in format_table(rows):
        say("  " + line)
    write_json(args, {"runs": rows}, "rows")
    return 0
