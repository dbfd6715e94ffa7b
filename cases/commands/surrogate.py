"""``railwear surrogate``: fit a Kriging surrogate on a results table, predict, optimise, infill.

::

    railwear surrogate TABLE.csv --inputs a,k_outer_kN_per_m --output wear_area_mm2 \\
        [--predict POINTS.csv [--observed COLUMN]] [--optimum [--optimiser multistart|pso]] \\
        [--infill K [--infill-criterion ei|mse]] [--plot DIR] [--json OUT.json] [--seed N] \\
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
``surrogate_rmse.png``. ``--json OUT`` writes keys ``theta``, ``loo_rmse``, ``predictions`` (rows
of inputs with ``value``, ``mse``, ``rmse`` [+ ``observed``, ``error_percent``]), ``optimum``
(inputs and ``value``; null without ``--optimum``), ``infill`` (rows of inputs) plus context
(inputs, output, bounds, sigma2, beta, options, loo details, figures). ``--seed`` (default 41, SMT's
default) seeds SMT's likelihood multistart, the optimiser and the infill candidates. Output files
are written atomically.
"""
from __future__ import annotations

import argparse
import json
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from railwear.cases.atomic import atomic_output

from railwear.surrogate import (KrigingSurrogate, SurrogateError, constrained_minimum, point_arrays,
                       propose_infill, read_table, resolve_column, surrogate_minimum,
                       training_arrays)
from railwear.surrogate.infill import CRITERIA
from railwear.surrogate.kriging import KRIGING_OPTIONS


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


_CONSTRAINT = re.compile(r"^\s*(?P<column>[^<>=]+?)\s*(?P<op>>=|<=)\s*(?P<bound>[^<>=]+?)\s*$")


@dataclass(frozen=True)
class Constraint:
    """A parsed ``--constraint``: ``column op bound`` with ``op`` in {">=", "<="}."""

    column: str
    op: str
    bound: float

    @property
    def g_min(self) -> float | None:
        return self.bound if self.op == ">=" else None

    @property
    def g_max(self) -> float | None:
        return self.bound if self.op == "<=" else None

    def text(self, column: str | None = None) -> str:
        return f"{column or self.column} {self.op} {self.bound:g}"


def parse_constraint(text: str) -> Constraint:
    """``"COLUMN>=VALUE"`` or ``"COLUMN<=VALUE"`` → :class:`Constraint`; :class:`SurrogateError`
    (one line, with the expected form) if malformed or the bound is not a finite number."""
    m = _CONSTRAINT.match(text or "")
    hint = 'expected "COLUMN>=VALUE" or "COLUMN<=VALUE", e.g. "critical_speed_kmh>=61"'
    if not m:
        raise SurrogateError(f"--constraint {text!r}: {hint}")
    try:
        bound = float(m["bound"])
    except ValueError:
        raise SurrogateError(f"--constraint {text!r}: bound {m['bound']!r} is not a number; "
                             f"{hint}") from None
    if not np.isfinite(bound):
        raise SurrogateError(f"--constraint {text!r}: bound must be finite")
    return Constraint(m["column"], m["op"], bound)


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
    p.add_argument("--infill-criterion", choices=CRITERIA, default="ei",
                   help="ei = expected improvement for the minimum (default), mse = largest MSE")
    p.add_argument("--plot", type=Path, metavar="DIR", help="write PNG figures to DIR")
    p.add_argument("--json", type=Path, metavar="OUT.json", help="write results as JSON")
    p.add_argument("--seed", type=_count, default=41, help="random seed (default 41)")
    p.add_argument("--poly", choices=KRIGING_OPTIONS["poly"].values, default="constant",
                   help="regression term (default constant = ordinary kriging, the paper)")
    p.add_argument("--corr", choices=KRIGING_OPTIONS["corr"].values, default="squar_exp",
                   help="correlation function (default squar_exp, the paper)")
    p.add_argument("--bounds", type=_bounds, metavar="LO:HI,...",
                   help="box of the inputs for normalisation/optimum/infill (default: data range)")
    p.add_argument("--loo", choices=("closed_form", "refit"), default="closed_form",
                   help="leave-one-out method (refit re-optimises θ n times: slow)")
    p.add_argument("--constraint", metavar='"COLUMN>=VALUE"',
                   help="second output of the table to constrain the optimum by, e.g. "
                        '"critical_speed_kmh>=61" (also <=); fits a second surrogate')
    p.set_defaults(func=run)
    return p


def _write_atomic(path: Path, text: str) -> None:
    with atomic_output(path) as tmp:
        tmp.write_text(text, encoding="utf-8")


def _row(names, x, **extra) -> dict:
    row = {n: float(v) for n, v in zip(names, x)}
    row.update({k: (None if v is None else float(v)) for k, v in extra.items()})
    return row


def _fmt(v: float) -> str:
    return f"{v:.6g}"


def _constraint_model(table, args, in_names, out_name):
    """Parse ``--constraint`` and fit its surrogate on the same inputs; ``(Constraint, column,
    KrigingSurrogate)`` or ``(None, None, None)`` without the option."""
    if args.constraint is None:
        return None, None, None
    con = parse_constraint(args.constraint)
    col = resolve_column(con.column, table.columns, source=table.name, role="constraint column")
    if col in in_names:
        raise SurrogateError(f"{table.name}: constraint column '{col}' is an input "
                             f"(restrict inputs with --bounds)")
    if col == out_name:
        raise SurrogateError(f"{table.name}: constraint column '{col}' is the output")
    Xg, yg, _, _ = training_arrays(table, in_names, col)
    sm_g = KrigingSurrogate(poly=args.poly, corr=args.corr, seed=args.seed).fit(
        Xg, yg, bounds=args.bounds, input_names=in_names, output_name=col)
    return con, col, sm_g


def run(args: argparse.Namespace) -> int:
    table = read_table(args.table)
    X, y, in_names, out_name = training_arrays(table, args.inputs, args.output)
    if args.bounds is not None and len(args.bounds) != len(in_names):
        raise SurrogateError(f"--bounds gives {len(args.bounds)} intervals for "
                             f"{len(in_names)} inputs")
    if args.observed and not args.predict:
        raise SurrogateError("--observed needs --predict POINTS.csv")
    con, con_col, sm_g = _constraint_model(table, args, in_names, out_name)
    sm = KrigingSurrogate(poly=args.poly, corr=args.corr, seed=args.seed).fit(
        X, y, bounds=args.bounds, input_names=in_names, output_name=out_name)
    info = sm.summary()
    print(f"railwear surrogate: {table.name}: {sm.n_samples} samples, inputs "
          f"{', '.join(in_names)} -> output {out_name}")
    print(f"  Kriging (SMT {info['options']['smt_version']} KRG, poly={args.poly}, "
          f"corr={args.corr}, seed={args.seed}); inputs normalised to the unit box "
          + ", ".join(f"{n} in [{lo:g}, {hi:g}]" for n, (lo, hi) in zip(in_names, sm.bounds)))
    print("  theta (SMT-standardised inputs) = [" + ", ".join(_fmt(t) for t in sm.theta)
          + f"], sigma2 = {_fmt(sm.sigma2)}, beta = [" + ", ".join(_fmt(b) for b in sm.beta) + "]")
    loo = sm.loo(args.loo)
    print(f"  leave-one-out ({loo.method}): RMSE = {_fmt(loo.rmse)} {out_name}, "
          f"max |error| = {_fmt(loo.max_abs)}, RMSE/range = {100 * loo.nrmse:.2f} %")
    constraint = None
    if sm_g is not None:
        loo_g = sm_g.loo(args.loo)
        print(f"  constraint {con.text(con_col)}: second Kriging on {con_col}, theta = ["
              + ", ".join(_fmt(t) for t in sm_g.theta) + f"], leave-one-out RMSE = "
              f"{_fmt(loo_g.rmse)} {con_col} (RMSE/range = {100 * loo_g.nrmse:.2f} %)")
        constraint = {"column": con_col, "op": con.op, "bound": con.bound,
                      "theta": sm_g.theta.tolist(), "sigma2": sm_g.sigma2,
                      "loo_rmse": loo_g.rmse, "loo": {"method": loo_g.method, "rmse": loo_g.rmse,
                                                      "max_abs": loo_g.max_abs,
                                                      "nrmse": loo_g.nrmse}}

    predictions = []
    if args.predict:
        ptable = read_table(args.predict)
        P, _, obs = point_arrays(ptable, args.inputs, args.observed)
        pred, mse = sm.predict_with_mse(P)
        print(f"  predictions at {ptable.name}:")
        head = "    " + "  ".join(f"{n:>16s}" for n in in_names) + f"  {'value':>12s}  {'rmse':>10s}"
        if obs is not None:
            head += f"  {'observed':>10s}  {'error_%':>8s}"
        print(head)
        for i in range(len(P)):
            extra = {"value": pred[i], "mse": mse[i], "rmse": np.sqrt(mse[i])}
            line = ("    " + "  ".join(f"{v:16.6g}" for v in P[i])
                    + f"  {pred[i]:12.6g}  {np.sqrt(mse[i]):10.3g}")
            if obs is not None:
                err = 100.0 * (pred[i] - obs[i]) / obs[i] if obs[i] != 0 else float("nan")
                extra.update(observed=obs[i], error_percent=err if np.isfinite(err) else None)
                line += f"  {obs[i]:10.6g}  {err:8.2f}"
            predictions.append(_row(in_names, P[i], **extra))
            print(line)

    optimum = None
    opt = None
    if args.optimum:
        opt = surrogate_minimum(sm, method=args.optimiser, seed=args.seed)
        optimum = _row(in_names, opt.x, value=opt.value, rmse=float(sm.rmse(opt.x[None])[0]))
        print(f"  optimum ({opt.method}): " + ", ".join(
            f"{n} = {_fmt(v)}" for n, v in zip(in_names, opt.x)) + f" -> {out_name} = {_fmt(opt.value)}")

    constrained = None
    copt = None
    if args.optimum and sm_g is not None:
        copt = constrained_minimum(sm.predict, sm_g.predict, sm.bounds, g_min=con.g_min,
                                   g_max=con.g_max, seed=args.seed, name=con_col)
        g_opt = float(sm_g.predict(opt.x[None])[0])
        ok_opt = g_opt >= con.bound if con.op == ">=" else g_opt <= con.bound
        constrained = {
            "x": _row(in_names, copt.x), "value": copt.value,
            "rmse": float(sm.rmse(copt.x[None])[0]),
            "method": "grid+SLSQP",
            "constraint": {"column": con_col, "op": con.op, "bound": con.bound,
                           "value": copt.constraint_value,
                           "rmse": float(sm_g.rmse(copt.x[None])[0]), "active": copt.active},
            "unconstrained": {"x": _row(in_names, opt.x), "value": opt.value,
                              "constraint_value": g_opt, "feasible": bool(ok_opt)},
        }
        w = max(16, *(len(n) for n in in_names + [out_name, con_col]))
        print(f"  constrained optimum ({con.text(con_col)}, "
              f"{'active' if copt.active else 'inactive'}):")
        cols = in_names + [out_name, con_col]
        print("    " + f"{'':15s}" + "  ".join(f"{n:>{w}s}" for n in cols))
        for label, x_, v_, g_ in (("unconstrained", opt.x, opt.value, g_opt),
                                  ("constrained", copt.x, copt.value, copt.constraint_value)):
            print(f"    {label:15s}" + "  ".join(f"{val:>{w}.6g}" for val in [*x_, v_, g_]))
        if not ok_opt:
            print(f"    the unconstrained optimum violates {con.text(con_col)} "
                  f"(predicted {con_col} = {_fmt(g_opt)})")

    infill_pts = np.empty((0, len(in_names)))
    if args.infill:
        infill_pts = propose_infill(sm, args.infill, criterion=args.infill_criterion,
                                    seed=args.seed)
        print(f"  infill ({args.infill_criterion}, {len(infill_pts)} points):")
        for p_ in infill_pts:
            print("    " + ", ".join(f"{n} = {_fmt(v)}" for n, v in zip(in_names, p_)))

    figures = []
    if args.plot:
        from railwear.cases.plots_surrogate import plot_constrained_surface, plot_response_surface, plot_rmse_map

        f = args.plot / "surrogate_response.png"
        plot_response_surface(sm, f, opt)
        figures.append(str(f))
        f = args.plot / "surrogate_rmse.png"
        plot_rmse_map(sm, f, opt, infill_pts)
        figures.append(str(f))
        if sm_g is not None:
            f = args.plot / "surrogate_constrained.png"
            plot_constrained_surface(sm, sm_g, con.op, con.bound, f, opt, copt)
            figures.append(str(f))
        print("  figures: " + ", ".join(figures))

    if args.json:
        doc = {
            "theta": sm.theta.tolist(),
            "loo_rmse": loo.rmse,
            "predictions": predictions,
            "optimum": optimum,
            "infill": [_row(in_names, p_) for p_ in infill_pts],
            "constraint": constraint,
            "constrained_optimum": constrained,
            "table": str(args.table), "inputs": in_names, "output": out_name,
            "n_samples": sm.n_samples, "bounds": sm.bounds.tolist(),
            "sigma2": sm.sigma2, "beta": sm.beta.tolist(), "options": info["options"],
            "loo": {"method": loo.method, "rmse": loo.rmse, "max_abs": loo.max_abs,
                    "nrmse": loo.nrmse},
            "infill_criterion": args.infill_criterion if args.infill else None,
            "figures": figures,
        }
        _write_atomic(args.json, json.dumps(doc, indent=2, allow_nan=False) + "\n")
        print(f"  json: {args.json}")
    return 0
