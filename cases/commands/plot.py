"""``railwear plot``: redraw the figures of an existing result file."""
from __future__ import annotations

from pathlib import Path

from railwear.cases.commands._common import add_json, report, write_json


def add_parser(sub) -> None:
    p = sub.add_parser("plot", help="redraw the figures of a result file",
                       description="Redraw the wear-depth (paper Fig. 10) and profile (Fig. 14) figures "
                                   "of a railwear result file; prints the figure files.")
    p.add_argument("result", type=Path, help="result file written by 'railwear run'")
    p.add_argument("--out", type=Path, default=None, help="folder for the figures (default: beside the file)")
    add_json(p, "the list of figures")
    p.set_defaults(func=run)


def run(args) -> int:
    from railwear import hdf5
    from railwear._atomic import check_writable
    from railwear.cases.run import plot_result

    hdf5.open_file(args.result, kind="run").close()     # missing, foreign, newer, not HDF5: one line
    out = args.out or args.result.parent
    check_writable(out, folder=True, what="--out")
    files = plot_result(args.result, out)                # damage further in: one line too
    say = report(args)
    for f in files:
        say(f"figure: {f}")
    write_json(args, {"result": str(args.result), "figures": [str(f) for f in files]}, "figure list")
    return 0
