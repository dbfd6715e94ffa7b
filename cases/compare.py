"""The re-profiling comparison of ``railwear compare`` (issue 19): one row per run result file.

Each row says what the run was (case, wheel profile, k_outer, the traffic cycle's legs, the stop
criterion), how it ended (status, stop reason, mileage, wear steps, wall time) and when its wheels
reached the EN 15313 limits [A]: the first limit of ``stop_on`` (the re-profiling mileage, its
limit and wheel) and, per limit, the mileage at which the first wheel reached it (interpolated
between wear steps; None when not reached within the run). A run that reached no limit also gets
the **projected** first limit: the trend of its last half of mileage extrapolated
(:meth:`railwear.result.Result.projected_limits`), with the range of the half-window fits,
marked as a projection. Inputs are run result files
(``.h5``) or a sweep's results table (``<sweep>_results.csv``: its ``result_file`` column; a run
without one is listed as failed with its reason). The comparison runs nothing: run the cases or
the sweep first (``railwear/examples/longterm_compare.toml``: S1002 and S1002A103 × two k_outer).
"""
from __future__ import annotations

import csv
import math
import tomllib
from pathlib import Path

from railwear.errors import UserInputError
from railwear.wear.limits import PROJECTION_WINDOW

__all__ = ["compare_rows", "format_table", "LIMITS"]

LIMITS = ("Sh_max", "Sd_min", "Sd_max", "qR_min")


def _num(v) -> float | None:
    return None if v is None or not math.isfinite(v) else float(v)


def _from_echo(text: str) -> dict:
    """Profile and k_outer of a case echo (None when not readable)."""
    try:
        data = tomllib.loads(text)
    except (tomllib.TOMLDecodeError, TypeError):
        return {"profile": None, "k_outer_kN_per_m": None}
    w = data.get("wheel", {})
    profile = w.get("profile") or (f"a = {w['a']:g}" if "a" in w else (Path(w["file"]).name if "file" in w else None))
    return {"profile": profile, "k_outer_kN_per_m": data.get("vehicle", {}).get("k_outer_kN_per_m")}


def row_of(path) -> dict:
    """The comparison row of one run result file (module doc); a foreign or damaged file is a
    one-line :class:`railwear.hdf5.ResultFileError`."""
    from railwear.result import open_result

    r = open_result(path)
    m = r.meta
    row = {"case": m.case_name, **_from_echo(m.case_toml), "legs": " + ".join(m.legs) or None,
           "until": m.until, "status": m.status, "reason": m.reason, "stop_reason": m.stop_reason or None,
           "mileage_km": m.mileage_m / 1e3, "n_steps": m.n_iterations,
           "cap_km": _num(m.mileage_target_m / 1e3), "reprofile_km": None, "first_limit": None,
           "first_wheel": None, "limit_km": {n: None for n in LIMITS}, "projected": None,
           "wall_time_s": m.wall_time_s, "result_file": str(path)}
    lim = r.limits
    if lim is not None:
        if lim.first_limit:
            row.update(reprofile_km=lim.first_mileage_m / 1e3, first_limit=lim.first_limit,
                       first_wheel=lim.first_wheel)
        else:
            row["projected"] = _projected(r)
        for j, n in enumerate(lim.names):
            col = lim.mileage_m[:, j]
            finite = [v for v in col if math.isfinite(v)]
            row["limit_km"][n] = min(finite) / 1e3 if finite else None
    return row


def _projected(r) -> dict | None:
    """The projected first limit of a run that reached none (module doc), or None when its
    trend approaches no limit (or it has too few steps)."""
    p, first = r.projected_limits()
    if first is None:
        return None
    j = LIMITS.index(first.limit)
    return {"km": first.mileage / 1e3, "low_km": float(p.low[first.wheel, j]) / 1e3,
            "high_km": _num(float(p.high[first.wheel, j]) / 1e3), "limit": first.limit,
            "wheel": r.wheels[first.wheel], "window_km": [p.window[0] / 1e3, p.window[1] / 1e3]}


def _sweep_rows(path: Path) -> list:
    """Result files (or failed rows) of a sweep's results table."""
    try:
        with open(path, newline="", encoding="utf-8") as fh:
            rows = list(csv.DictReader(fh))
    except (OSError, UnicodeDecodeError, csv.Error) as exc:
        raise UserInputError(f"{path}: cannot read the sweep table ({exc})") from None
    if rows and "result_file" not in rows[0]:
        raise UserInputError(f"{path}: not a sweep results table (no result_file column)")
    out = []
    for r in rows:
        f = (r.get("result_file") or "").strip()
        if f:
            p = Path(f)
            out.append(p if p.is_absolute() else path.parent / p)
        else:
            out.append({"case": r.get("case") or r.get("run_id"), "profile": r.get("profile"),
                        "k_outer_kN_per_m": None, "legs": None, "until": None, "status": r.get("status") or "failed",
                        "reason": r.get("reason", ""), "stop_reason": None, "mileage_km": None, "n_steps": None,
                        "cap_km": None, "reprofile_km": None, "first_limit": None, "first_wheel": None,
                        "limit_km": {n: None for n in LIMITS}, "projected": None, "wall_time_s": None,
                        "result_file": ""})
    return out


def compare_rows(inputs) -> list[dict]:
    """The rows of the result files and sweep tables ``inputs``, in the order given."""
    out = []
    for item in inputs:
        path = Path(item)
        if path.suffix.lower() == ".csv":
            for x in _sweep_rows(path):
                out.append(x if isinstance(x, dict) else row_of(x))
        else:
            out.append(row_of(path))
    return out


def _fmt(v, spec: str = ".1f") -> str:
    if v is None:
        return "–"
    return format(v, spec) if isinstance(v, (int, float)) else str(v)


def _fmt_projected(p) -> str:
    if not p:
        return "–"
    hi = "∞" if p["high_km"] is None else f"{p['high_km']:.0f}"
    return f"≈ {p['km']:.0f} ({p['low_km']:.0f}–{hi}) {p['limit']} {p['wheel']}"


def format_table(rows: list[dict]) -> list[str]:
    """The rows as a text table (km); a run that reached no limit shows "> mileage"."""
    head = ["case", "profile", "k_outer", "status", "km run", "reprofile km", "first limit",
            *(f"{n} km" for n in LIMITS), "projected km (trend)", "wall s"]
    body = []
    for r in rows:
        if r["reprofile_km"] is not None:
            rep, first = _fmt(r["reprofile_km"]), f"{r['first_limit']} {r['first_wheel']}"
        elif r["status"] == "complete" and r["mileage_km"] is not None:
            rep, first = f"> {r['mileage_km']:.1f}", "none"
        else:
            rep, first = "–", "–"
        status = r["status"] + (f" ({r['stop_reason']})" if r.get("stop_reason") not in (None, "", "mileage")
                                else "")
        body.append([str(r["case"]), _fmt(r["profile"]), _fmt(r["k_outer_kN_per_m"], "g"), status,
                     _fmt(r["mileage_km"]), rep, first, *(_fmt(r["limit_km"][n]) for n in LIMITS),
                     _fmt_projected(r.get("projected")), _fmt(r["wall_time_s"], ".0f")])
    widths = [max(len(h), *(len(b[i]) for b in body)) if body else len(h) for i, h in enumerate(head)]
    lines = ["  ".join(h.ljust(w) for h, w in zip(head, widths))]
    lines += ["  ".join(c.ljust(w) for c, w in zip(b, widths)) for b in body]
    if any(r.get("projected") for r in rows):
        lines.append(f"projected km: the first limit where the last {100 * PROJECTION_WINDOW:.0f} % of a run's "
                     f"mileage, extrapolated as a straight line, reaches it (the range: the fits of each half); "
                     f"an extrapolation, not a run to the limit")
    for r in rows:
        if r["status"] != "complete" and r.get("reason"):
            lines.append(f"{r['case']}: {r['status']}: {r['reason']}")
    return lines
