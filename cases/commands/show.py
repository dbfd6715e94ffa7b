"""``railwear show``: the summary of an existing result file."""
from __future__ import annotations

from pathlib import Path

from railwear.cases.commands._common import add_json, report, write_json


def add_parser(sub) -> None:
    p = sub.add_parser("show", help="print the summary of a result file (.h5)",
                       description="Print the summary of a railwear result file: status, mileage, "
                                   "wear area per wheel and in total.")
    p.add_argument("result", type=Path, help="result file written by 'railwear run'")
    add_json(p, "the summary")
    p.set_defaults(func=run)


def run(args) -> int:
    from railwear.cases.results import read_summary

    s = read_summary(args.result)
    say = report(args)
    for line in s.lines():
        say(line)
    write_json(args, s.as_dict(), "summary")
    return 0
