"""``railwear plot``: redraw the figures of an existing result file."""
from __future__ import annotations

from pathlib import Path


def add_parser(sub) -> None:
    p = sub.add_parser("plot", help="redraw the figures of a result file",
                       description="Redraw the wear-depth (paper Fig. 10) and profile (Fig. 14) figures "
                                   "of a railwear result file.")
    p.add_argument("result", type=Path, help="result file written by 'railwear run'")
    p.add_argument("--out", type=Path, default=None, help="folder for the figures (default: beside the file)")
    p.set_defaults(func=run)


def run(args) -> int:
    from railwear import hdf5
    from railwear.cases.cli import UserInputError
    from railwear.cases.run import plot_result

    if not args.result.exists():
        raise FileNotFoundError(f"{args.result}: no such result file")
    try:
        hdf5.open_file(args.result, kind="run").close()     # foreign or newer file: one line, exit 2
    except hdf5.ResultFileError as exc:
        raise UserInputError(str(exc)) from None
    for f in plot_result(args.result, args.out or args.result.parent):
        print(f"figure: {f}")
    return 0
