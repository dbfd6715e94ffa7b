"""``railwear run``: run a case file (dynamics ⇄ wear loop) and report the wheel wear."""
from __future__ import annotations

import argparse
from pathlib import Path

from railwear.cases.commands._common import add_json, report, write_json


def _stretch(text: str):
    """``S0:S1`` [km] -> (s0, s1) [m]; only the form is checked here, the values against the
    line (finite, start < end, inside the line) before the run (:func:`cases.run.run_case`)."""
    try:
        a, b = (float(v) for v in text.split(":"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"--stretch '{text}' is not of the form S0:S1 (km)") from None
    return a * 1e3, b * 1e3


def add_parser(sub) -> None:
    p = sub.add_parser("run", help="run a case: dynamics and wear loop, result file, figures",
                       description="Run a case file (TOML): the wagon on the line with the wear loop "
                                   "(profile updates every 0.01 mm of wear by default), over the traffic "
                                   "cycle's legs, to the mileage or the first EN 15313 limit. Writes "
                                   "OUT/<case>.h5 (complete, or marked failed with the reason) and figures; "
                                   "a run of several wear steps keeps OUT/<case>.checkpoint.h5 until it is "
                                   "complete and resumes from it. Exit status 3 when the run failed "
                                   "(e.g. derailed).")
    p.add_argument("case", type=Path, help="case file (TOML); 'railwear examples' lists the shipped ones")
    p.add_argument("--out", type=Path, default=None, help="output folder (default: the case's [output] folder)")
    p.add_argument("--stretch", type=_stretch, default=None, metavar="S0:S1",
                   help="run only this stretch of the line, in km (e.g. 0:2.5); it must lie on the line")
    p.add_argument("--workers", type=int, default=1, metavar="N",
                   help="split each dynamics pass into N chunks run on N processes (each chunk starts "
                        "100 m early, that lead-in discarded); default 1")
    p.add_argument("--resume", action=argparse.BooleanOptionalAction, default=True,
                   help="continue from OUT/<case>.checkpoint.h5 when an interrupted or failed run of the "
                        "same case, stretch and --workers left one (default: on); --no-resume starts "
                        "from the beginning")
    add_json(p, "the summary")
    p.set_defaults(func=run, json_checked_by_command=True)


def run(args) -> int:
    from railwear.cases.commands._common import check_json
    from railwear.cases.config import load_case
    from railwear.cases.run import run_case
    from railwear.errors import EXIT_RUN_FAILED, UserInputError

    if args.workers < 1:
        raise UserInputError(f"--workers must be >= 1, got {args.workers}")
    case = load_case(args.case)
    out = args.out if args.out is not None else case.output.folder
    check_json(args, creates=out)        # before the run; the output folder is checked by run_case
    summary = run_case(case, out_dir=args.out, stretch=args.stretch, quiet=args.quiet, workers=args.workers,
                       stretch_key="--stretch", resume=args.resume)
    say = report(args)
    for line in summary.lines():
        say(line)
    write_json(args, summary.as_dict(), "summary",
               done=f"the run is {summary.status}, its result file {summary.result_file}")
    return 0 if summary.status == "complete" else EXIT_RUN_FAILED
