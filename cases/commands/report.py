"""``railwear report``: the study report of a sweep — its runs, failures, Kriging surrogate,
optimum and, with ``--reference``, the comparison with a reference table — in one folder.

::

    railwear report RESULTS.csv [MORE.csv ...] --out DIR [--inputs a,k_outer_kN_per_m] \\
        [--output total_wear_area_mm2] [--constraint "critical_speed_kmh>=61" | none] \\
        [--reference TABLE.csv [--reference-output COLUMN]] [--noise none|fitted] [--json PATH|-]

RESULTS.csv is a sweep's ``<sweep>_results.csv`` (or its numbers-only ``<sweep>_surrogate.csv``).
Several tables with the same columns (a study run in parts, or some points run again) are joined
into one; a design point in several of them keeps the row of the last table where it is complete.
The inputs default to the sweep's parameter columns (those between ``case`` and ``status``; for a
``_surrogate.csv`` those of the ``_results.csv`` beside it), the output to total_wear_area_mm2;
the constraint critical_speed_kmh>=61 applies by default when the table has that column
(``--constraint none``: no constraint). Runs whose status is not "complete" are left out of the
fit and listed as failed. Column names match exactly, ignoring case, or as a unique prefix.

DIR (created) receives results.csv (the table as read), response_surface.png, rmse_map.png,
constrained_surface.png (with a constraint), report.json (the numbers) and report.md (a summary
with tables); with ``--reference``: comparison.csv (inputs, study, reference, difference, ratio,
source = run | predicted, on the reference's points inside the study's input box; a point
without a run of the study, within 1e-6 relative, takes the Kriging prediction) and
comparison.png (study, reference on one colour scale, and their difference). The reference's
output column defaults to the study's output name, else to its only column that is not an input.
Kriging as ``railwear surrogate`` (ordinary kriging, squared-exponential, seed 41); it interpolates
the runs (the paper's KSM) unless ``--noise fitted``, which estimates a noise variance of the runs
with θ and smooths them (a run's wear scatters from run to run by about 1 %: the interpolating fit
turns that scatter into bumps). Every file is written atomically.
"""
from __future__ import annotations

import argparse
from pathlib import Path

from railwear.cases.commands._common import add_json
from railwear.cases.commands.surrogate import NOISE_CHOICES

#: the output and the constraint that apply unless told otherwise
DEFAULT_OUTPUT = "total_wear_area_mm2"
DEFAULT_CONSTRAINT = "critical_speed_kmh>=61"


def _names(text: str) -> list[str]:
    names = [t.strip() for t in text.split(",")]
    if not names or any(not t for t in names):
        raise argparse.ArgumentTypeError(f"expected comma-separated column names, got {text!r}")
    return names


def add_parser(subparsers) -> argparse.ArgumentParser:
    p = subparsers.add_parser(
        "report", help="study report of a sweep: failed runs, surrogate, optimum, comparison, figures",
        description=(__doc__.split("::")[0].strip() + "\n\n"
                     + __doc__.split("::")[1].strip().split("\n\n", 1)[1]).replace("``", ""),
        formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("results", type=Path, metavar="RESULTS.csv", nargs="+",
                   help="a sweep's <sweep>_results.csv (or <sweep>_surrogate.csv); several tables of "
                        "one study run in parts are joined (a point in several: its last complete row)")
    p.add_argument("--out", type=Path, required=True, metavar="DIR",
                   help="folder for the report (created)")
    p.add_argument("--inputs", type=_names, default=None, metavar="COL,COL",
                   help="comma-separated input columns (default: the sweep's parameter columns)")
    p.add_argument("--output", default=DEFAULT_OUTPUT,
                   help=f"output column (default {DEFAULT_OUTPUT})")
    p.add_argument("--constraint", metavar='"COLUMN>=VALUE"',
                   help=f'constrain the optimum by a second output ("COLUMN>=VALUE" or <=); default '
                        f'"{DEFAULT_CONSTRAINT}" when the table has that column; "none": no constraint')
    p.add_argument("--reference", type=Path, metavar="TABLE.csv",
                   help="reference table to compare with (e.g. the paper's Table 3)")
    p.add_argument("--reference-output", metavar="COLUMN",
                   help="output column of the reference (default: the study's output name, else the "
                        "reference's only non-input column)")
    p.add_argument("--noise", choices=NOISE_CHOICES, default="none",
                   help="none: the Kriging interpolates the runs (paper, default); fitted: it estimates "
                        "the runs' noise variance and smooths them")
    add_json(p, "the report's numbers (as report.json)")
    p.set_defaults(func=run, json_checked_by_command=True)
    return p


def run(args: argparse.Namespace) -> int:
    from railwear.cases.commands._report_impl import run as _run

    return _run(args)
