"""The work of ``railwear surrogate`` (see :mod:`railwear.cases.commands.surrogate` for the
options): fit, leave-one-out, predictions, optimum, constrained optimum, infill, figures, JSON."""
from __future__ import annotations

import argparse
import logging
import re
import warnings
from dataclasses import dataclass

import numpy as np

from railwear.cases.commands._common import report, write_json
from railwear.surrogate.errors import SurrogateWarning
from railwear.surrogate import (KrigingSurrogate, SurrogateError, constrained_minimum, point_arrays,
                                propose_infill, read_table, resolve_column, surrogate_minimum,
                                training_arrays)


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


log = logging.getLogger("railwear.cli")


def _row(names, x, **extra) -> dict:
    row = {n: float(v) for n, v in zip(names, x)}
    row.update({k: (None if v is None else v if isinstance(v, bool) else float(v)) for k, v in extra.items()})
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
    sm_g = KrigingSurrogate(poly=args.poly, corr=args.corr, seed=args.seed, noise=args.noise).fit(
        Xg, yg, bounds=args.bounds, input_names=in_names, output_name=col)
    return con, col, sm_g


def run(args: argparse.Namespace) -> int:
    say = report(args)        # the text report: stdout, or stderr with --json -
    table = read_table(args.table)
    X, y, in_names, out_name = training_arrays(table, args.inputs, args.output)
    if args.bounds is not None and len(args.bounds) != len(in_names):
        raise SurrogateError(f"--bounds gives {len(args.bounds)} intervals for "
                             f"{len(in_names)} inputs")
    if args.observed and not args.predict:
        raise SurrogateError("--observed needs --predict POINTS.csv")
    con, con_col, sm_g = _constraint_model(table, args, in_names, out_name)
    notes: list[str] = []      # warnings for the user: logged (stderr) and listed in the JSON
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", SurrogateWarning)
        sm = KrigingSurrogate(poly=args.poly, corr=args.corr, seed=args.seed, noise=args.noise).fit(
            X, y, bounds=args.bounds, input_names=in_names, output_name=out_name)
    notes += [str(w.message) for w in caught if issubclass(w.category, SurrogateWarning)]
    for n_ in notes:
        log.warning("warning: %s", n_)
    info = sm.summary()
    say(f"railwear surrogate: {table.name}: {sm.n_samples} samples, inputs "
          f"{', '.join(in_names)} -> output {out_name}")
    say(f"  Kriging (SMT {info['options']['smt_version']} KRG, poly={args.poly}, "
          f"corr={args.corr}, seed={args.seed}); inputs normalised to the unit box "
          + ", ".join(f"{n} in [{lo:g}, {hi:g}]" for n, (lo, hi) in zip(in_names, sm.bounds)))
    say("  theta (SMT-standardised inputs) = [" + ", ".join(_fmt(t) for t in sm.theta)
          + f"], sigma2 = {_fmt(sm.sigma2)}, beta = [" + ", ".join(_fmt(b) for b in sm.beta) + "]"
          + (f", noise std = {_fmt(sm.noise_std)} {out_name}"
             if args.noise == "fitted" else ""))
    loo = sm.loo(args.loo)
    say(f"  leave-one-out ({loo.method}): RMSE = {_fmt(loo.rmse)} {out_name}, "
          f"max |error| = {_fmt(loo.max_abs)}, RMSE/range = {100 * loo.nrmse:.2f} %")
    constraint = None
    if sm_g is not None:
        loo_g = sm_g.loo(args.loo)
        say(f"  constraint {con.text(con_col)}: second Kriging on {con_col}, theta = ["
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
        outside = sm.outside_training_box(P)
        if outside.any():
            notes.append(f"{int(outside.sum())} of {len(P)} prediction points lie outside the training "
                         f"box: extrapolated (the prediction tends to the trend, its rmse to sigma)")
            log.warning("warning: %s", notes[-1])
        say(f"  predictions at {ptable.name}:")
        head = "    " + "  ".join(f"{n:>16s}" for n in in_names) + f"  {'value':>12s}  {'rmse':>10s}"
        if obs is not None:
            head += f"  {'observed':>10s}  {'error_%':>8s}"
        say(head)
        for i in range(len(P)):
            extra = {"value": pred[i], "mse": mse[i], "rmse": np.sqrt(mse[i]),
                     "outside_training_box": bool(outside[i])}
            line = ("    " + "  ".join(f"{v:16.6g}" for v in P[i])
                    + f"  {pred[i]:12.6g}  {np.sqrt(mse[i]):10.3g}")
            if obs is not None:
                err = 100.0 * (pred[i] - obs[i]) / obs[i] if obs[i] != 0 else float("nan")
                extra.update(observed=obs[i], error_percent=err if np.isfinite(err) else None)
                line += f"  {obs[i]:10.6g}  {err:8.2f}"
            predictions.append(_row(in_names, P[i], **extra))
            say(line)

    optimum = None
    opt = None
    if args.optimum and sm.constant_output:
        say("  optimum: none (the output is constant)")
    elif args.optimum:
        opt = surrogate_minimum(sm, method=args.optimiser, seed=args.seed)
        optimum = _row(in_names, opt.x, value=opt.value, rmse=float(sm.rmse(opt.x[None])[0]))
        say(f"  optimum ({opt.method}): " + ", ".join(
            f"{n} = {_fmt(v)}" for n, v in zip(in_names, opt.x)) + f" -> {out_name} = {_fmt(opt.value)}")

    constrained = None
    copt = None
    if opt is not None and sm_g is not None:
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
        say(f"  constrained optimum ({con.text(con_col)}, "
              f"{'active' if copt.active else 'inactive'}):")
        cols = in_names + [out_name, con_col]
        say("    " + f"{'':15s}" + "  ".join(f"{n:>{w}s}" for n in cols))
        for label, x_, v_, g_ in (("unconstrained", opt.x, opt.value, g_opt),
                                  ("constrained", copt.x, copt.value, copt.constraint_value)):
            say(f"    {label:15s}" + "  ".join(f"{val:>{w}.6g}" for val in [*x_, v_, g_]))
        if not ok_opt:
            say(f"    the unconstrained optimum violates {con.text(con_col)} "
                  f"(predicted {con_col} = {_fmt(g_opt)})")

    infill_pts = np.empty((0, len(in_names)))
    if args.infill:
        infill_pts = propose_infill(sm, args.infill, criterion=args.infill_criterion,
                                    seed=args.seed)
        say(f"  infill ({args.infill_criterion}, {len(infill_pts)} points):")
        for p_ in infill_pts:
            say("    " + ", ".join(f"{n} = {_fmt(v)}" for n, v in zip(in_names, p_)))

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
        say("  figures: " + ", ".join(figures))

    if args.json:
        doc = {
            "theta": sm.theta.tolist(),
            "loo_rmse": loo.rmse,
            "constant_output": sm.constant_output,
            "warnings": notes,
            "predictions": predictions,
            "optimum": optimum,
            "infill": [_row(in_names, p_) for p_ in infill_pts],
            "constraint": constraint,
            "constrained_optimum": constrained,
            "table": str(args.table), "inputs": in_names, "output": out_name,
            "n_samples": sm.n_samples, "bounds": sm.bounds.tolist(),
            "sigma2": sm.sigma2, "noise_variance": sm.noise_variance, "beta": sm.beta.tolist(),
            "options": info["options"],
            "loo": {"method": loo.method, "rmse": loo.rmse, "max_abs": loo.max_abs,
                    "nrmse": loo.nrmse},
            "infill_criterion": args.infill_criterion if args.infill else None,
            "figures": figures,
        }
        write_json(args, doc, "json", indent=2, allow_nan=False)
    return 0
