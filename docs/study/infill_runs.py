"""How many runs the adaptive infill needed to find the full grid's optimum (issue 16).

    python docs/study/infill_runs.py ADAPTIVE.json REPORT.json [--tolerance 0.002,10]

``ADAPTIVE.json`` is an adaptive sweep's ``<sweep>_adaptive.json`` (its rounds, each with the run
count and the Kriging optimum); ``REPORT.json`` is ``railwear report``'s summary of the full grid,
whose ``optimum`` is the target (the same Kriging noise setting as the adaptive run should be
used: ``report_noise/`` for ``noise = "fitted"``). A round's optimum has *found* the grid's when
|Δa| and |Δk_outer| are within the tolerance (default: the sweep's own stop tolerance). Prints
one row per round, then the run count of the first round that found it, the count from which
every later round does, and the count at which the sweep's stop rule stopped (if it has).
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path


def _load(path: str, what: str) -> dict:
    try:
        return json.loads(Path(path).read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        sys.exit(f"{path}: cannot read the {what}: {exc}")


def found_rows(rounds: list[dict], target: dict, tolerance: dict) -> list[dict]:
    """Per round: run count, optimum, value, |Δ| to the target per input, and found (bool)."""
    rows = []
    for r in rounds:
        opt = r.get("optimum")
        if not opt:
            continue
        err = {c: abs(opt[c] - target[c]) for c in tolerance}
        rows.append({"round": r["round"], "n_runs": r["n_runs"], "optimum": opt, "value": r.get("value"),
                     "error": err, "found": all(err[c] <= tolerance[c] for c in tolerance),
                     "loo_rmse": r.get("loo_rmse")})
    return rows


def main(argv=None) -> int:
    try:
        return _main(argv)
    except (KeyError, TypeError, IndexError) as exc:
        sys.exit(f"infill_runs: not an adaptive sweep document and a report summary as railwear writes "
                 f"them (missing or malformed {exc})")


def _main(argv) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("adaptive")
    ap.add_argument("report")
    ap.add_argument("--tolerance", help="a,k_outer [-, kN/m] (default: the sweep's)")
    args = ap.parse_args(argv)
    doc, rep = _load(args.adaptive, "adaptive sweep document"), _load(args.report, "report summary")
    inputs = doc["inputs"]
    if args.tolerance:
        try:
            tolerance = dict(zip(inputs, (float(v) for v in args.tolerance.split(","))))
        except ValueError:
            sys.exit(f"--tolerance: expected two numbers 'a,k', got {args.tolerance!r}")
    else:
        tolerance = doc["settings"]["tolerance"]
    target = rep["optimum"]
    missing = [c for c in inputs if c not in target]
    if missing:
        sys.exit(f"{args.report}: its optimum has no {missing} (not the same inputs as the sweep)")
    rows = found_rows(doc["rounds"], target, tolerance)
    a, k = inputs
    print(f"target (full grid, {rep.get('n_complete')} runs): {a} = {target[a]:.4f}, {k} = {target[k]:.1f}, "
          f"value {target['value']:.4f}; tolerance {tolerance[a]:g} / {tolerance[k]:g}")
    print(f"{'round':>5} {'runs':>4} {a:>7} {k:>8} {'value':>7} {'|da|':>7} {'|dk|':>6} {'LOO':>7} found")
    for r in rows:
        o, e = r["optimum"], r["error"]
        loo = "" if r["loo_rmse"] is None else f"{r['loo_rmse']:.4f}"
        print(f"{r['round']:>5} {r['n_runs']:>4} {o[a]:7.4f} {o[k]:8.1f} {r['value']:7.4f} {e[a]:7.4f} "
              f"{e[k]:6.1f} {loo:>7} {'yes' if r['found'] else 'no'}")
    first = next((r["n_runs"] for r in rows if r["found"]), None)
    stays = None
    for r in reversed(rows):
        if not r["found"]:
            break
        stays = r["n_runs"]
    print(f"first found after {first if first is not None else '-'} runs; found in every later round from "
          f"{stays if stays is not None else '-'} runs; status {doc['status']}"
          + (f" ({doc['stop_reason']}) after {doc['n_runs']} runs" if doc["status"] == "stopped" else
             f", {doc['n_runs']} runs so far"))
    return 0


if __name__ == "__main__":
    sys.exit(main())
