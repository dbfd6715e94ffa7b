"""Print the study's trends against the paper's Table 3 and its cost (for docs/study/README.md).

    python docs/study/trends.py RESULTS.csv [MORE.csv ...] --paper TABLE3.csv [--checks DIR]

Per a-level: the least-squares slope of the total wear over k_outer [% of the level's mean per
100 kN/m], the ratio of the wear at the highest and the lowest k_outer, and whether the wear
rises at every k_outer step; the same from the paper's table. Then the a of the least wear per
k_outer, the scatter left by a smooth fit (cubic in a, linear in k_outer), the mean tare critical
speed per k_outer, and the time: the wear runs' worker-seconds (the run's wall time less its
stability check's, where ``DIR/<run>_checks.json`` gives it) and the checks'. Tables are joined
by ``railwear report``'s own join (the last complete row of a point).
"""
from __future__ import annotations

import argparse
import csv
import json
from pathlib import Path

import numpy as np


def _joined(paths):
    from railwear.cases.study_report import join_study_tables, read_study_table

    t = join_study_tables([read_study_table(p) for p in paths])
    return [dict(zip(t.columns, cells)) for cells in t.cells]


def _grid(points: dict) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(a levels, k levels, wear[a, k]) with NaN where a point has no value."""
    a = np.array(sorted({p[0] for p in points}))
    k = np.array(sorted({p[1] for p in points}))
    y = np.full((a.size, k.size), np.nan)
    for (ai, ki), v in points.items():
        y[np.searchsorted(a, ai), np.searchsorted(k, ki)] = v
    return a, k, y


def level_trends(k: np.ndarray, y: np.ndarray) -> list[dict]:
    """Per row of ``y`` (an a-level over the k levels ``k`` [kN/m]): slope [%/100 kN/m], ratio
    y(k_max)/y(k_min), strictly rising at every step (rows with a gap: NaN / None)."""
    out = []
    for row in y:
        if np.any(np.isnan(row)):
            out.append({"slope_pct": np.nan, "ratio": np.nan, "rising": None})
            continue
        slope = np.polyfit(k, row, 1)[0]
        out.append({"slope_pct": 100.0 * slope * 100.0 / row.mean(), "ratio": row[-1] / row[0],
                    "rising": bool(np.all(np.diff(row) > 0))})
    return out


def smooth_fit_scatter(a: np.ndarray, k: np.ndarray, y: np.ndarray) -> float:
    """RMS residual [output units] of a least-squares fit cubic in a, linear in k over the grid."""
    A, K = np.meshgrid(a, k, indexing="ij")
    ok = ~np.isnan(y)
    u, v = (A[ok] - a.mean()) / np.ptp(a), (K[ok] - k.mean()) / np.ptp(k)
    M = np.column_stack([np.ones_like(u), u, u**2, u**3, v])
    coef, *_ = np.linalg.lstsq(M, y[ok], rcond=None)
    return float(np.sqrt(np.mean((y[ok] - M @ coef) ** 2)))


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("results", nargs="+")
    ap.add_argument("--paper", required=True)
    ap.add_argument("--checks", type=Path)
    args = ap.parse_args(argv)
    rows = [r for r in _joined(args.results) if r["status"] == "complete"]
    key = lambda r: (round(float(r["a"]), 6), round(float(r["k_outer_kN_per_m"]), 3))  # noqa: E731
    a, k, y = _grid({key(r): float(r["total_wear_area_mm2"]) for r in rows})
    paper = {}
    with open(args.paper) as fh:
        for r in csv.DictReader(line for line in fh if not line.startswith("#")):
            paper[(round(float(r["a"]), 6), round(float(r["k_outer_kN_per_m"]), 3))] = float(r["wear_area_mm2"])
    pa, pk, py = _grid(paper)
    study, ref = level_trends(k, y), level_trends(pk, py)
    print(f"{len(rows)} complete runs at {np.sum(~np.isnan(y))} points; k levels {k.tolist()} kN/m\n")
    print("| a | slope %/100 kN/m | ratio k_max/k_min | rises at every step | paper slope | paper ratio |")
    print("|---|---|---|---|---|---|")
    for i, ai in enumerate(a):
        j = int(np.argmin(np.abs(pa - ai)))
        s, p = study[i], ref[j]
        print(f"| {ai:.2f} | {s['slope_pct']:+.2f} | {s['ratio']:.3f} | {s['rising']} | "
              f"{p['slope_pct']:+.1f} | {p['ratio']:.3f} |")
    slopes = np.array([s["slope_pct"] for s in study])
    print(f"\nslope > 0 at {int(np.sum(slopes > 0))} of {a.size} a-levels; mean {np.nanmean(slopes):+.2f} "
          f"(min {np.nanmin(slopes):+.2f}, max {np.nanmax(slopes):+.2f}) %/100 kN/m; "
          f"rising at every step at {sum(bool(s['rising']) for s in study)} of {a.size} "
          f"(paper {sum(bool(p['rising']) for p in ref)} of {pa.size})")
    print("least wear over a per k_outer: " + ", ".join(
        f"k {kk:g}: a = {a[int(np.nanargmin(y[:, j]))]:.2f} ({np.nanmin(y[:, j]):.3f})" for j, kk in enumerate(k)))
    print("paper: " + ", ".join(f"k {kk:g}: a = {pa[int(np.nanargmin(py[:, j]))]:.2f}" for j, kk in enumerate(pk)))
    sc = smooth_fit_scatter(a, k, y)
    print(f"smooth fit (cubic in a, linear in k): RMS residual {sc:.4f} mm² = {100 * sc / np.nanmean(y):.2f} % "
          f"of the mean wear")
    i0 = np.unravel_index(np.nanargmin(y), y.shape)
    print(f"least wear of the runs: {np.nanmin(y):.4f} mm² at a = {a[i0[0]]:.2f}, k = {k[i0[1]]:g}")
    vc = {}
    for r in rows:
        v = r.get("critical_speed_kmh", "")
        if v not in ("", "nan"):
            vc.setdefault(round(float(r["k_outer_kN_per_m"]), 3), []).append(float(v))
    if vc:
        print("tare critical speed, mean (min–max) per k_outer: " + ", ".join(
            f"k {kk:g}: {np.mean(v):.1f} ({min(v):.1f}–{max(v):.1f}) km/h" for kk, v in sorted(vc.items())))
    wall = np.array([float(r["wall_time_s"]) for r in rows])
    chk = []
    if args.checks is not None:
        for r in rows:
            f = args.checks / f"{r['case']}_checks.json"
            chk.append(json.loads(f.read_text())["stability"]["wall_time_s"] if f.exists() else np.nan)
    chk = np.array(chk) if chk else np.full(wall.size, np.nan)
    known = ~np.isnan(chk)
    print(f"time: {wall.sum():.0f} worker-s in all over {wall.size} runs (wear runs and checks); "
          f"{int(known.sum())} runs with a check file: wear {np.sum(wall[known] - chk[known]):.0f} worker-s "
          f"(median {np.median(wall[known] - chk[known]) if known.any() else np.nan:.0f} s), checks "
          f"{np.sum(chk[known]):.0f} worker-s (median {np.median(chk[known]) if known.any() else np.nan:.0f} s)")


if __name__ == "__main__":
    main()
