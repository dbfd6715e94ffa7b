"""``railwear surrogate``: fit a Kriging surrogate on a results table, predict, optimise, infill.

::

    railwear surrogate TABLE.csv --inputs a,k_outer_kN_per_m --output wear_area_mm2 \\
        [--predict POINTS.csv [--observed COLUMN]] [--optimum [--optimiser multistart|pso]] \\
        [--infill K [--infill-criterion ei|mse]] [--plot DIR] [--json PATH|-] [--seed N] \\
        [--poly constant|linear] [--corr squar_exp|matern52|matern32] [--bounds LO:HI,...] \\
        [--loo closed_form|refit] [--constraint "COLUMN>=VALUE" | "COLUMN<=VALUE"]

Column names are matched exactly, then ignoring case, then as a prefix of exactly one column
(``--inputs a,k_outer --output wear_area`` works on the paper's Table 3); an ambiguous prefix is
an error listing the candidates. ``POINTS.csv`` must contain the input columns (same matching);
``--observed`` names a column of it to compare the predictions with (e.g. ``wear_area_ksm_mm2`` of
the paper's Table 4): error_percent = 100·(predicted − observed)/observed.

Prints the fitted hyperparameters, the leave-one-out error, the predictions, the optimum and the
infill points. ``--plot DIR`` writes ``surrogate_response.png`` (colour map, samples, optimum line
= argmin over input 1 for each value of input 2, optimum — after the paper's Fig. 11) and
``surrogate_rmse.png``. ``--json PATH`` (``-``: stdout) writes keys ``theta``, ``loo_rmse``, ``predictions`` (rows
of inputs with ``value``, ``mse``, ``rmse`` [+ ``observed``, ``error_percent``]), ``optimum``
(inputs and ``value``; null without ``--optimum``), ``infill`` (rows of inputs) plus context
(inputs, output, bounds, sigma2, beta, options, loo details, figures). ``--seed`` (default 41, SMT's
default) seeds SMT's likelihood multistart, the optimiser and the infill candidates. Output files
are written atomically.
"""
from __future__ import annotations

import argparse
from pathlib import Path

from railwear.cases.commands._common import add_json

#: choices of the options, as :mod:`railwear.surrogate` defines them (a test checks that they
#: agree; written here so that ``--help`` does not import numpy, scipy and SMT)
INFILL_CRITERIA = ("mse", "ei")
POLY_CHOICES = ("constant", "linear")
CORR_CHOICES = ("squar_exp", "matern52", "matern32")
NOISE_CHOICES = ("none", "fitted")


def _names(text: str) -> list[str]:
    names = [t.strip() for t in text.split(",")]
    if not names or any(not t for t in names):
        raise argparse.ArgumentTypeError(f"expected comma-separated column names, got {text!r}")
    return names


def _count(text: str) -> int:
    try:
        k = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer, got {text!r}") from None
    if k < 0:
        raise argparse.ArgumentTypeError(f"expected an integer >= 0, got {k}")
    return k


def _bounds(text: str) -> list[tuple[float, float]]:
    out = []
    for part in text.split(","):
        try:
            lo, hi = (float(v) for v in part.split(":"))
        except ValueError:
            raise argparse.ArgumentTypeError(
                f"bounds must be LO:HI per input, comma-separated, got {part!r}") from None
        out.append((lo, hi))
    return out


def add_parser(subparsers) -> argparse.ArgumentParser:
    p = subparsers.add_parser(
        "surrogate", help="Kriging surrogate of a results table: fit, LOO, predict, optimum, infill",
        description=__doc__.split("::")[0].strip(),
        formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("table", type=Path, help="results table CSV (header line; '#' lines ignored)")
    p.add_argument("--inputs", type=_names, required=True,
                   help="comma-separated input columns (exact, or unique prefix)")
    p.add_argument("--output", required=True, help="output column (exact, or unique prefix)")
    p.add_argument("--predict", type=Path, metavar="POINTS.csv",
                   help="CSV of points (input columns) to predict at")
    p.add_argument("--observed", metavar="COLUMN",
                   help="column of POINTS.csv with observed values to compare with")
    p.add_argument("--optimum", action="store_true", help="minimise the prediction within bounds")
    p.add_argument("--optimiser", choices=("multistart", "pso"), default="multistart",
                   help="optimiser for --optimum (default multistart L-BFGS-B)")
    p.add_argument("--infill", type=_count, default=0, metavar="K",
                   help="propose K new sample points")
    p.add_argument("--infill-criterion", choices=INFILL_CRITERIA, default="ei",
                   help="ei = expected improvement for the minimum (default), mse = largest MSE")
    p.add_argument("--plot", type=Path, metavar="DIR", help="write PNG figures to DIR")
    add_json(p, "the results")
    p.add_argument("--seed", type=_count, default=41, help="random seed (default 41)")
    p.add_argument("--poly", choices=POLY_CHOICES, default="constant",
                   help="regression term (default constant = ordinary kriging, the paper)")
    p.add_argument("--corr", choices=CORR_CHOICES, default="squar_exp",
                   help="correlation function (default squar_exp, the paper)")
    p.add_argument("--noise", choices=NOISE_CHOICES, default="none",
                   help="none: interpolate the samples (default, the paper); fitted: estimate their "
                        "noise variance and smooth them")
    p.add_argument("--bounds", type=_bounds, metavar="LO:HI,...",
                   help="box of the inputs for normalisation/optimum/infill (default: data range)")
    p.add_argument("--loo", choices=("closed_form", "refit"), default="closed_form",
                   help="leave-one-out method (refit re-optimises θ n times: slow)")
    p.add_argument("--constraint", metavar='"COLUMN>=VALUE"',
                   help="second output of the table to constrain the optimum by, e.g. "
                        '"critical_speed_kmh>=61" (also <=); fits a second surrogate')
    p.set_defaults(func=run)
    return p


def run(args: argparse.Namespace) -> int:
    from railwear.cases.commands._surrogate_impl import run as _run

    return _run(args)


