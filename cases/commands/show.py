"""``railwear show``: the summary of an existing result file."""
from __future__ import annotations

import json
from pathlib import Path


def add_parser(sub) -> None:
    p = sub.add_parser("show", help="print the summary of a result file (.h5)",
                       description="Print the summary of a railwear result file: status, mileage, "
                                   "wear area per wheel and in total.")
    p.add_argument("result", type=Path, help="result file written by 'railwear run'")
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    p.set_defaults(func=run)


def run(args) -> int:
    from railwear.cases.cli import UserInputError
    from railwear.cases.results import read_summary
    from railwear.hdf5 import ResultFileError

    try:
        s = read_summary(args.result)
    except ResultFileError as exc:      # foreign or newer file: one line, exit 2
        raise UserInputError(str(exc)) from None
    if args.json:
        print(json.dumps(s.as_dict(), indent=1))
    else:
        for line in s.lines():
            print(line)
    return 0
