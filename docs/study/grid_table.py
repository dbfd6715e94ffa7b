"""Print the study's a × k_outer grid as a Markdown table (for docs/study/README.md).

    python docs/study/grid_table.py RESULTS.csv [MORE.csv ...] [--paper TABLE3.csv]

Each cell is "total wear area [mm²] / tare critical speed [km/h]" of the run at that point
("–" where there is none, "(failed)" after a failed run's wear); then per a the ratio of the
wear at the highest and the lowest k_outer, beside the paper's ratio when --paper is given.
Tables are joined by ``railwear report``'s own join (the last complete row of a point).
"""
from __future__ import annotations

import argparse
import csv
import math
from pathlib import Path


def _rows(paths):
    """The joined tables' rows by (a, k_outer), as ``railwear report`` joins them."""
    from railwear.cases.study_report import join_study_tables, read_study_table

    t = join_study_tables([read_study_table(p) for p in paths])
    rows = [dict(zip(t.columns, cells)) for cells in t.cells]
    return {(round(float(r["a"]), 6), round(float(r["k_outer_kN_per_m"]), 3)): r for r in rows}


def _float(text):
    try:
        return float(text)
    except (TypeError, ValueError):
        return math.nan


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("results", nargs="+")
    ap.add_argument("--paper")
    args = ap.parse_args(argv)
    runs = _rows(args.results)
    paper = {}
    if args.paper:
        with open(args.paper, newline="") as fh:
            for r in csv.DictReader(line for line in fh if not line.startswith("#")):
                paper[(round(float(r["a"]), 6), round(float(r["k_outer_kN_per_m"]), 3))] = float(r["wear_area_mm2"])
    a_levels = sorted({a for a, _ in runs})
    k_levels = sorted({k for _, k in runs})
    lo, hi = k_levels[0], k_levels[-1]
    head = ["a"] + [f"k {k:g}" for k in k_levels] + [f"{hi:g} / {lo:g}"] + (["paper"] if paper else [])
    print("| " + " | ".join(head) + " |")
    print("|" + "---|" * len(head))
    for a in a_levels:
        cells = [f"{a:.2f}"]
        for k in k_levels:
            r = runs.get((a, k))
            if r is None:
                cells.append("–")
                continue
            w, v = _float(r["total_wear_area_mm2"]), _float(r.get("critical_speed_kmh"))
            if r["status"] != "complete":
                cells.append("(failed)" if math.isnan(w) else f"{w:.3f} / (check failed)")
            else:
                cells.append(f"{w:.3f} / {v:.1f}")
        w_lo = _float(runs.get((a, lo), {}).get("total_wear_area_mm2"))
        w_hi = _float(runs.get((a, hi), {}).get("total_wear_area_mm2"))
        cells.append(f"{w_hi / w_lo:.3f}" if w_lo > 0 and w_hi > 0 else "–")
        if paper:
            p_lo, p_hi = paper.get((a, lo)), paper.get((a, hi))
            cells.append(f"{p_hi / p_lo:.3f}" if p_lo and p_hi else "–")
        print("| " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
