"""The work of ``railwear report`` (see :mod:`railwear.cases.commands.report` for the options):
read the table, fit, optimise, compare, write the folder."""
from __future__ import annotations

import argparse
import csv
import io
import logging
import warnings
from pathlib import Path

import numpy as np

from railwear.cases.commands._common import check_json, report, write_json, wrote
from railwear.cases.commands._surrogate_impl import parse_constraint
from railwear.cases.commands.report import DEFAULT_CONSTRAINT
from railwear.cases.study_report import (ReportError, StudyTable, argmin_per_level,
                                         comparison_metrics, join_study_tables, markdown_table,
                                         match_points, monotone_rise, parameter_columns,
                                         read_study_table, sibling_results, wall_time_stats)
from railwear.errors import RailwearError, quote
from railwear.surrogate import (KrigingSurrogate, ResultsTable, SurrogateError,
                                constrained_minimum, point_arrays, read_table, resolve_column,
                                surrogate_minimum, training_arrays)
from railwear.surrogate.errors import SurrogateWarning

log = logging.getLogger("railwear.cli")

SEED = 41               #: SMT's default seed, as ``railwear surrogate``
BOX_RTOL = 1e-6         #: a reference point this close (relative) to the study's box is inside


def _fmt(v) -> str:
    return "–" if v is None else f"{v:.6g}"


# ------------------------------------------------------------------------------- columns
def _numeric_column(table: StudyTable, name: str, role: str) -> str:
    col = resolve_column(name, table.columns, source=table.name, role=role)
    bad = table.first_non_number(col)
    if bad is not None:
        raise ReportError(f"{table.name}: {role} '{col}' is not numeric ({table.where(bad[2])}: "
                          f"{quote(bad[1])})")
    return col


def _inputs(table: StudyTable, given) -> tuple[list[str], str]:
    if given:
        return [_numeric_column(table, n, "input column") for n in given], "--inputs"
    params, how = parameter_columns(table)
    if params is None:
        raise ReportError(f"{table.name}: cannot tell the sweep's parameter columns ({how}): "
                          f"give --inputs, e.g. --inputs a,k_outer_kN_per_m")
    return params, how


def _constraint(table: StudyTable, text, in_names, out_name):
    """``(Constraint | None, column | None, source, note)``: ``--constraint``, else the default
    when the table has its column; ``none`` turns it off."""
    if text is not None and text.strip().lower() == "none":
        return None, None, "none", "none (--constraint none)"
    if text is None:
        con = parse_constraint(DEFAULT_CONSTRAINT)
        if con.column not in table.columns:
            return None, None, "none", (f"none: the table has no column {con.column} "
                                        f"(--constraint sets one)")
    else:
        con = parse_constraint(text)
    col = _numeric_column(table, con.column, "constraint column")
    if col in in_names:
        raise ReportError(f"{table.name}: constraint column '{col}' is an input")
    if col == out_name:
        raise ReportError(f"{table.name}: constraint column '{col}' is the output")
    if text is None:
        return con, col, "default", f"{con.text(col)}, applied by default (the table has the column {col})"
    return con, col, "option", f"{con.text(col)} (--constraint)"


def _fit_table(table: StudyTable, columns: list[str], mask: np.ndarray) -> ResultsTable:
    """The complete runs' numbers of ``columns`` as a surrogate table (messages name the file and
    the row's line)."""
    data = np.column_stack([table.numbers(c)[mask] for c in columns])
    return ResultsTable(table.path, tuple(columns), data,
                        np.asarray(table.lines, dtype=int)[mask])


# ------------------------------------------------------------------------------- reference
def _reference(path, in_names, out_name, ref_output):
    """Reference table, its input and output columns, points ``P`` (m, d) and values (m,)."""
    if not Path(path).exists():
        raise ReportError(f"{path}: no such file (--reference)")
    ref = read_table(path)
    ref_in = [resolve_column(n, ref.columns, source=ref.name, role="input column") for n in in_names]
    if ref_output is not None:
        ref_out = resolve_column(ref_output, ref.columns, source=ref.name, role="reference output column")
    else:
        try:
            ref_out = resolve_column(out_name, ref.columns, source=ref.name, role="output column")
        except SurrogateError:
            others = [c for c in ref.columns if c not in ref_in]
            if len(others) != 1:
                raise ReportError(
                    f"{ref.name}: no column {out_name} and {len(others)} non-input columns "
                    f"({', '.join(others) or 'none'}): give --reference-output COLUMN") from None
            ref_out = others[0]
    if ref_out in ref_in:
        raise ReportError(f"{ref.name}: reference output column '{ref_out}' is an input")
    P, _, obs = point_arrays(ref, ref_in, ref_out)
    return ref, ref_in, ref_out, P, obs


def _inside(P, X, rtol: float = BOX_RTOL) -> np.ndarray:
    lo, hi = X.min(axis=0), X.max(axis=0)
    tol = rtol * np.maximum(np.abs(lo), np.abs(hi))
    return np.all((P >= lo - tol) & (P <= hi + tol), axis=1)


def _roles(in_names) -> tuple[int, int]:
    """``(group, along)`` of two inputs: ``along`` the spring stiffness k_outer if an input is
    named so (else the second input), ``group`` the other (the profile factor a)."""
    k = next((j for j, n in enumerate(in_names) if n.lower().startswith("k_outer")), 1)
    return 1 - k, k


def compare(X, y, run_ids, sm, P, ref_vals, in_names):
    """The comparison on the reference points ``P`` (m, d) inside the study's box, reference
    values ``ref_vals`` (m,); ``X`` (n, d), ``y`` (n,), ``run_ids``: the complete runs, ``sm`` their
    surrogate. Returns ``(numbers, rows, points, study, reference, predicted)``: the metrics, the
    rows of comparison.csv (inputs, study, reference, difference, ratio, source, run_id) and the
    arrays of the compared points (``predicted``: the study value is the Kriging prediction)."""
    inside = _inside(P, X)
    Pc, rc = P[inside], ref_vals[inside]
    idx = match_points(X, Pc)
    from_run = idx >= 0
    study = np.empty(len(Pc))
    study[from_run] = y[idx[from_run]]
    if (~from_run).any():
        study[~from_run] = sm.predict(Pc[~from_run])
    diff = study - rc
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.where(rc != 0, study / rc, np.nan)
    rows = [{**{n: float(v) for n, v in zip(in_names, Pc[i])}, "study": float(study[i]),
             "reference": float(rc[i]), "difference": float(diff[i]),
             "ratio": float(ratio[i]) if np.isfinite(ratio[i]) else None,
             "source": "run" if from_run[i] else "predicted",
             "run_id": run_ids[idx[i]] if from_run[i] else ""} for i in range(len(Pc))]
    out = {"n_reference_points": int(len(P)), "n_compared": int(len(Pc)),
           "n_outside_study_box": int((~inside).sum()), "n_from_runs": int(from_run.sum()),
           "n_predicted": int((~from_run).sum()),
           "metrics": comparison_metrics(study, rc) if len(Pc) else None,
           "monotone_rise": None, "argmin_per_level": None}
    if len(Pc) and len(in_names) == 2:
        g, k = _roles(in_names)
        ms, mr = (monotone_rise(Pc[:, g], Pc[:, k], v) for v in (study, rc))
        out["monotone_rise"] = {"along": in_names[k], "per": in_names[g],
                                "study": {key: ms[key] for key in ("n_rising", "n_levels", "all")},
                                "reference": {key: mr[key] for key in ("n_rising", "n_levels", "all")},
                                "levels": [{in_names[g]: a["level"], "study_rising": a["rising"],
                                            "reference_rising": b["rising"]}
                                           for a, b in zip(ms["levels"], mr["levels"])]}
        am_s, am_r = (argmin_per_level(Pc[:, k], Pc[:, g], v) for v in (study, rc))
        out["argmin_per_level"] = {"per": in_names[k], "of": in_names[g], "rows": [
            {in_names[k]: a["level"], f"study_{in_names[g]}": a["argmin"], "study_min": a["min"],
             f"reference_{in_names[g]}": b["argmin"], "reference_min": b["min"]}
            for a, b in zip(am_s, am_r)]}
    return out, rows, Pc, study, rc, ~from_run


# ------------------------------------------------------------------------------- files
def _csv_text(header, rows) -> str:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(header)
    w.writerows(rows)
    return buf.getvalue()


def _write_text(path: Path, text: str) -> Path:
    from railwear._atomic import atomic_write

    with atomic_write(path, "w") as fh:
        fh.write(text)
    return path


def _cell(v) -> str:
    if v is None:
        return ""
    return repr(v) if isinstance(v, float) else str(v)


def _noise_words(kriging: dict, out: str) -> str:
    if kriging.get("noise") == "fitted":
        return f"fitted noise std {_fmt(kriging['noise_std'])} {out}"
    return "interpolating"


def markdown(doc: dict) -> str:
    """The human summary of the report's numbers ``doc`` (report.md)."""
    ins, out = doc["inputs"], doc["output"]
    L = [f"# Study report: {doc['table']}", ""]
    if doc["n_failed"]:
        L += [f"> **WARNING: {doc['n_failed']} of {doc['n_runs']} runs FAILED and are not in the "
              f"fit: {', '.join(doc['failed_run_ids'])}** (see *Failed runs*).", ""]
    L += [f"- runs: {doc['n_runs']}, complete: {doc['n_complete']}, failed: {doc['n_failed']}",
          f"- inputs: {', '.join(ins)} ({doc['inputs_from']}); output: {out}",
          f"- constraint: {doc['constraint_note']}",
          f"- Kriging (ordinary, squared-exponential, {_noise_words(doc['kriging'], out)}, seed "
          f"{SEED}) on the {doc['n_complete']} complete runs: leave-one-out RMSE = "
          f"{_fmt(doc['loo_rmse'])} {out} (RMSE/range = {100 * doc['loo']['nrmse']:.2f} %)"]
    if doc["constraint"] is not None:
        c = doc["constraint"]
        L.append(f"- constraint surrogate on {c['column']}: leave-one-out RMSE = {_fmt(c['loo_rmse'])}"
                 + (f", fitted noise std {_fmt(c['noise_std'])}" if doc["kriging"]["noise"] == "fitted"
                    else ""))
    wt = doc["wall_time_s"]
    if wt is not None:
        L.append(f"- wall time: {wt['total']:.1f} s in all (sum over {wt['n']} runs), per run "
                 f"mean {wt['mean']:.1f} s, min {wt['min']:.1f} s, max {wt['max']:.1f} s")
    for w in doc["warnings"]:
        L.append(f"- warning: {w}")
    L += ["", "## Optimum", ""]
    con = doc["constraint"]
    cols = ["", *ins, out] + ([con["column"]] if con else [])
    rows = []
    if doc["optimum"] is not None:
        o = doc["optimum"]
        rows.append(["unconstrained", *(o[n] for n in ins), o["value"]]
                    + ([o.get("constraint_value")] if con else []))
    co = doc["constrained_optimum"]
    if co is not None:
        rows.append([f"constrained ({con['column']} {con['op']} {con['bound']:g}, "
                     f"{'active' if co['constraint']['active'] else 'inactive'})",
                     *(co["x"][n] for n in ins), co["value"], co["constraint"]["value"]])
    L += markdown_table(cols, rows) if rows else ["none (the output is constant)"]
    if con is not None and co is None:
        L += ["", f"constrained optimum: none ({doc['constrained_optimum_note']})"]
    L += ["", "## Failed runs", ""]
    if doc["failed_runs"]:
        L += markdown_table(["run_id", "case", "status", "reason"],
                            [[f["run_id"], f["case"], f["status"], f["reason"]]
                             for f in doc["failed_runs"]])
    else:
        L.append("none: every run is complete")
    c = doc["comparison"]
    if c is not None:
        m = c["metrics"] or {}
        L += ["", f"## Comparison with {c['reference']} ({c['reference_output']})", "",
              f"{c['n_compared']} of the reference's {c['n_reference_points']} points lie in the "
              f"study's input box ({c['n_outside_study_box']} outside, left out): "
              f"{c['n_from_runs']} with a run of the study, {c['n_predicted']} predicted by the "
              f"Kriging surrogate (rows marked `predicted` in comparison.csv).", ""]
        mrows = [["mean ratio study/reference", m.get("mean_ratio")],
                 ["min / max ratio", f"{_fmt(m.get('min_ratio'))} / {_fmt(m.get('max_ratio'))}"],
                 ["Pearson correlation", m.get("pearson")],
                 ["mean difference (study − reference)", m.get("mean_difference")],
                 ["RMS difference", m.get("rms_difference")],
                 ["max |difference|", m.get("max_abs_difference")]]
        mr = c["monotone_rise"]
        if mr is not None:
            for side in ("study", "reference"):
                mrows.append([f"{side}: rises with {mr['along']} for every {mr['per']}",
                              f"{mr[side]['n_rising']} of {mr[side]['n_levels']} {mr['per']}-levels"])
        L += markdown_table(["metric", "value"], mrows)
        am = c["argmin_per_level"]
        if am is not None:
            L += ["", f"### {am['of']} of the least {out} per {am['per']}", ""]
            L += markdown_table([am["per"], f"{am['of']} (study)", f"{am['of']} (reference)"],
                                [[r[am["per"]], r[f"study_{am['of']}"], r[f"reference_{am['of']}"]]
                                 for r in am["rows"]])
    L += ["", "## Files", ""] + [f"- `{Path(f).name}`" for f in doc["files"]]
    return "\n".join(L) + "\n"


# ------------------------------------------------------------------------------- the command
def run(args: argparse.Namespace) -> int:
    from railwear._atomic import check_writable

    say = report(args)
    out_dir = Path(args.out)
    check_writable(out_dir, folder=True, what="--out")
    check_json(args, creates=out_dir)
    paths = args.results if isinstance(args.results, (list, tuple)) else [args.results]
    table = join_study_tables([read_study_table(p) for p in paths])
    in_names, inputs_from = _inputs(table, args.inputs)
    out_name = _numeric_column(table, args.output, "output column")
    if out_name in in_names:
        raise ReportError(f"{table.name}: column '{out_name}' is both an input and the output")
    con, con_col, con_source, con_note = _constraint(table, args.constraint, in_names, out_name)
    if args.reference_output is not None and args.reference is None:
        raise ReportError("--reference-output needs --reference TABLE.csv")

    complete = table.complete()
    ids = table.run_ids()
    failed = [{"run_id": ids[i], "case": table.cell(i, "case"),
               "status": table.cell(i, "status") or "?", "reason": table.cell(i, "reason"),
               "line": table.lines[i]} for i in np.flatnonzero(~complete)]
    n, n_ok, d = table.n_rows, int(complete.sum()), len(in_names)
    if n_ok < d + 2:
        raise ReportError(f"{table.name}: {n_ok} complete runs of {n}, need at least {d + 2} "
                          f"(number of inputs + 2) to fit a Kriging model"
                          + (f"; failed: {', '.join(f['run_id'] for f in failed[:10])}"
                             + (" …" if len(failed) > 10 else "") if failed else ""))
    fit = _fit_table(table, in_names + [out_name] + ([con_col] if con_col else []), complete)
    X, y, _, _ = training_arrays(fit, in_names, out_name)
    ok_ids = [ids[i] for i in np.flatnonzero(complete)]
    ref = None
    if args.reference is not None:     # read and check before the fit
        ref = _reference(args.reference, in_names, out_name, args.reference_output)
        if not _inside(ref[3], X).any():
            box = ", ".join(f"{nm} in [{lo:g}, {hi:g}]" for nm, lo, hi in
                            zip(in_names, X.min(axis=0), X.max(axis=0)))
            raise ReportError(f"{ref[0].name}: none of its {len(ref[3])} points lies in the "
                              f"study's input box ({box}): nothing to compare")

    notes: list[str] = []
    if table.replaced:
        notes.append(f"{len(table.replaced)} row(s) left out for another run of the same point "
                     f"(the last complete one is kept): "
                     + ", ".join(table.replaced))
    if failed:
        notes.append(f"{len(failed)} of {n} runs failed and are not in the fit: "
                     + ", ".join(f["run_id"] for f in failed))
    if not table.has_status:
        notes.append("the table has no status column: every row is taken as a complete run")
        sib = sibling_results(table.path)
        sib_failed = []
        if sib is not None:
            try:
                st = read_study_table(sib)
                sib_failed = [i for i, ok in zip(st.run_ids(), st.complete()) if not ok]
            except (RailwearError, OSError):
                pass
        if sib_failed:
            notes.append(f"{sib.name} beside it lists {len(sib_failed)} FAILED runs that this table "
                         f"leaves out ({', '.join(sib_failed[:10])}{' …' if len(sib_failed) > 10 else ''}): "
                         f"report on {sib.name} to list them")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", SurrogateWarning)
        sm = KrigingSurrogate(seed=SEED, noise=args.noise).fit(X, y, input_names=in_names,
                                                               output_name=out_name)
    notes += [str(w.message) for w in caught if issubclass(w.category, SurrogateWarning)]
    loo = sm.loo()
    sm_g = con_doc = None
    if con is not None:
        Xg, yg, _, _ = training_arrays(fit, in_names, con_col)
        sm_g = KrigingSurrogate(seed=SEED, noise=args.noise).fit(Xg, yg, input_names=in_names,
                                                                 output_name=con_col)
        loo_g = sm_g.loo()
        con_doc = {"column": con_col, "op": con.op, "bound": con.bound, "source": con_source,
                   "loo_rmse": loo_g.rmse, "theta": sm_g.theta.tolist(),
                   "noise_std": sm_g.noise_std}

    opt = copt = None
    optimum = constrained = None
    copt_note = ""
    if not sm.constant_output:
        opt = surrogate_minimum(sm, seed=SEED)
        optimum = {**{nm: float(v) for nm, v in zip(in_names, opt.x)}, "value": float(opt.value),
                   "rmse": float(sm.rmse(opt.x[None])[0])}
        if sm_g is not None:
            optimum["constraint_value"] = float(sm_g.predict(opt.x[None])[0])
            try:
                copt = constrained_minimum(sm.predict, sm_g.predict, sm.bounds, g_min=con.g_min,
                                           g_max=con.g_max, seed=SEED, name=con_col)
            except SurrogateError as exc:       # no feasible point: say so, the report goes on
                copt_note = str(exc)
                notes.append(f"constrained optimum: {copt_note}")
            if copt is not None:
                constrained = {"x": {nm: float(v) for nm, v in zip(in_names, copt.x)},
                               "value": float(copt.value), "rmse": float(sm.rmse(copt.x[None])[0]),
                               "constraint": {"column": con_col, "op": con.op, "bound": con.bound,
                                              "value": float(copt.constraint_value),
                                              "active": bool(copt.active)}}
    for w in notes:
        log.warning("warning: %s", w)

    wt_col = "wall_time_s" if "wall_time_s" in table.columns and table.is_numeric("wall_time_s") else None
    wt = None
    if wt_col:
        t = table.numbers(wt_col)
        wt = wall_time_stats(t)
        if wt is not None:
            wt["per_run"] = {i: (float(v) if np.isfinite(v) else None) for i, v in zip(ids, t)}

    # ---- files
    files: list[str] = []
    f = _write_text(out_dir / "results.csv", _csv_text(table.columns, table.cells))
    files.append(str(f))
    from railwear.cases.plots_surrogate import (plot_constrained_surface, plot_response_surface,
                                                plot_rmse_map)

    for name, draw in (("response_surface.png", lambda p: plot_response_surface(sm, p, opt)),
                       ("rmse_map.png", lambda p: plot_rmse_map(sm, p, opt))):
        draw(out_dir / name)
        files.append(str(out_dir / name))
    if sm_g is not None:
        plot_constrained_surface(sm, sm_g, con.op, con.bound, out_dir / "constrained_surface.png",
                                 opt, copt)
        files.append(str(out_dir / "constrained_surface.png"))

    comparison = None
    if ref is not None:
        rtable, _, ref_out, P, obs = ref
        comparison, rows, Pc, study, rc, pred = compare(X, y, ok_ids, sm, P, obs, in_names)
        comparison = {"reference": str(rtable.name), "reference_output": ref_out, **comparison}
        header = [*in_names, f"study_{out_name}", f"reference_{ref_out}", "difference", "ratio",
                  "source", "run_id"]
        f = _write_text(out_dir / "comparison.csv", _csv_text(header, [
            [*(_cell(r[nm]) for nm in in_names), _cell(r["study"]), _cell(r["reference"]),
             _cell(r["difference"]), _cell(r["ratio"]), r["source"], r["run_id"]] for r in rows]))
        files.append(str(f))
        if d <= 2:
            from railwear.cases.plots_report import plot_comparison

            plot_comparison(Pc, study, rc, in_names, out_name, ref_out, pred,
                            out_dir / "comparison.png",
                            title=f"{' + '.join(q.name for q in (table.sources or (table.path,)))} vs "
                                  f"{Path(rtable.name).name}")
            files.append(str(out_dir / "comparison.png"))
        else:
            notes.append(f"comparison.png is drawn for 1 or 2 inputs, the study has {d}")
            log.warning("warning: %s", notes[-1])

    doc = {
        "table": table.name, "tables": [str(p) for p in (table.sources or (table.path,))],
        "inputs": in_names, "inputs_from": inputs_from, "output": out_name,
        "n_runs": n, "n_complete": n_ok, "n_failed": len(failed),
        "failed_run_ids": [f_["run_id"] for f_ in failed], "failed_runs": failed,
        "constraint": con_doc, "constraint_note": con_note,
        "loo_rmse": loo.rmse,
        "loo": {"method": loo.method, "rmse": loo.rmse, "max_abs": loo.max_abs, "nrmse": loo.nrmse},
        "kriging": {"theta": sm.theta.tolist(), "sigma2": sm.sigma2, "beta": sm.beta.tolist(),
                    "bounds": sm.bounds.tolist(), "seed": SEED, "noise": args.noise,
                    "noise_std": sm.noise_std},
        "constant_output": bool(sm.constant_output),
        "optimum": optimum, "constrained_optimum": constrained,
        "constrained_optimum_note": copt_note,
        "wall_time_s": wt, "comparison": comparison, "warnings": notes,
        "files": files + [str(out_dir / "report.json"), str(out_dir / "report.md")],
    }
    import json

    _write_text(out_dir / "report.json", json.dumps(doc, indent=1, allow_nan=False) + "\n")
    _write_text(out_dir / "report.md", markdown(doc))
    wrote("report", out_dir / "report.md")

    # ---- the text report
    say(f"railwear report: {table.name}: {n} runs, {n_ok} complete, {len(failed)} failed")
    if failed:
        say(f"  FAILED runs (not in the fit): {len(failed)} of {n}")
        for f_ in failed:
            say(f"    {f_['run_id']}  {f_['case']}  {f_['status']}: {f_['reason']}")
    say(f"  inputs {', '.join(in_names)} ({inputs_from}) -> output {out_name}")
    say(f"  constraint: {con_note}")
    if args.noise == "fitted":
        say(f"  Kriging with a fitted noise: noise std = {_fmt(sm.noise_std)} {out_name}")
    say(f"  leave-one-out RMSE = {_fmt(loo.rmse)} {out_name} (RMSE/range = {100 * loo.nrmse:.2f} %)")
    if optimum is not None:
        say("  optimum: " + ", ".join(f"{nm} = {_fmt(optimum[nm])}" for nm in in_names)
            + f" -> {out_name} = {_fmt(optimum['value'])}")
    else:
        say("  optimum: none (the output is constant)")
    if constrained is not None:
        say(f"  constrained optimum ({con.text(con_col)}, "
            f"{'active' if constrained['constraint']['active'] else 'inactive'}): "
            + ", ".join(f"{nm} = {_fmt(constrained['x'][nm])}" for nm in in_names)
            + f" -> {out_name} = {_fmt(constrained['value'])}, {con_col} = "
            f"{_fmt(constrained['constraint']['value'])}")
    if wt is not None:
        say(f"  wall time: {wt['total']:.1f} s (sum over {wt['n']} runs), mean {wt['mean']:.1f} s per run")
    if comparison is not None:
        m = comparison["metrics"] or {}
        say(f"  comparison with {comparison['reference']} ({comparison['reference_output']}): "
            f"{comparison['n_compared']} points ({comparison['n_from_runs']} runs, "
            f"{comparison['n_predicted']} predicted), mean ratio {_fmt(m.get('mean_ratio'))}, "
            f"Pearson {_fmt(m.get('pearson'))}")
        mr = comparison["monotone_rise"]
        if mr is not None:
            say(f"    rises with {mr['along']} for every {mr['per']}: study "
                f"{mr['study']['n_rising']} of {mr['study']['n_levels']}, reference "
                f"{mr['reference']['n_rising']} of {mr['reference']['n_levels']} {mr['per']}-levels")
    say(f"  report: {out_dir / 'report.md'} ({len(doc['files'])} files in {out_dir})")
    write_json(args, doc, "json", indent=2, allow_nan=False)
    return 0
