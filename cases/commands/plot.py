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
    from railwear.cases.run import plot_result

    if not args.result.exists():
        raise FileNotFoundError(f"{args.result}: no such result file")
    hdf5.open_file(args.result, kind="run").close()     # foreign or newer file: one line, exit 2
    files = plot_result(args.result, args.out or args.result.parent)
    say = report(args)
    for f in files:
        say(f"figure: {f}")
    write_json(args, {"result": str(args.result), "figures": [str(f) for f in files]}, "figure list")
    return 0
