"""Benchmark of long-term wear (issue 19): the adaptive depth step against the fixed one, and the
numbers of the issue's closing note from finished runs.

``accuracy``: runs CASE to ``--km`` (default 2 000) twice, with the fixed depth step (the case's
``step_mm``, 0.01 mm) and with the adaptive one (``step_control = "adaptive"``, the case's or the
default step_max_mm / step_growth / step_change_tolerance), and prints what the issue asks of the
adaptive step: the largest difference of the final profiles of the 8 wheels (radius offset on the
1201-node grid, mm; accepted: <= 0.02 mm) and the mileage at which the deepest cumulative wear of
any wheel first reaches ``--depth-mm`` (interpolated between steps; accepted: within 2 %), plus
the wear steps, dynamics passes and wall time of each. ``--stretch S0:S1`` (km) for a quick trial.
The two runs go to ``--out`` (default a temporary folder) and resume from their checkpoints when
interrupted.

``compare FIXED.h5 ADAPTIVE.h5 [--at-km M]``: the same figures from two runs already made (result
files, complete or failed, or the checkpoints of runs still going), at their common mileage (or
``--at-km``): the profiles there (each run's wear interpolated linearly within its step, as the
loop applies it), and the mileage at which the deepest wear of any wheel, and of each wheel,
reaches 0.1, 0.2, ... mm. ``--control CONTROL.h5``: a second fixed-step run whose step differs
slightly (e.g. 0.0099 mm): its departure from FIXED is how far two fixed-step runs part, and the
adaptive step's departure is also printed as a multiple of it (``CONTROL_RATIO``). ``--plot FILE``:
the departures over mileage, and qR of the wheel whose qR falls most in each run. On the proxy
stretch a 1 % smaller fixed step parted by 0.0245 mm at 380 km, beyond the issue's 0.02 mm
(issue 19 note, 2026-12-24, third session): the wear of one pass changes by 30–50 % from step to
step there, and two fixed-step runs follow different paths.

``noise RUN.h5 ... [--band-km 100]``: how much one step's wear distribution differs from the
previous step's, per mileage band: the median of the adaptive rule's change c_k (all wheels,
:func:`wear.step_control.wear_rate_change`) and of the same change of each wheel alone, and the
median of the largest wheel's; and the mileage of a step (median, coefficient of variation). A fixed-step run whose leading wheels change by more than the
rule's tolerance from step to step follows one of many paths: two such runs part by more than the
step's own error (proxy stretch, 0.01 mm steps: c of wheel 1L 0.03 below 80 km, 0.2 at
80-270 km, 0.6-0.85 beyond, issue 19 note, 2026-12-24, fourth session).

``summary RESULT.h5 ... [--at-km M ...]``: per result, the numbers of the closing note: at each
``profiles_at_km`` (and the step nearest each ``--at-km``)
the mean (over the 8 wheels) wear depth at the flange and at the rolling circle, their ratio, the
uniformity of the tread wear (the coefficient of variation of the mean wear depth over the tread,
y = -20 … +40 mm, where it is above 10 % of its peak), Sh, Sd, qR (mean and extreme); the first
EN 15313 limit (mileage, limit, wheel), or the projected one of a run that reached none
(:meth:`railwear.result.Result.projected_limits`), and the wall time.

    .venv/bin/python benchmarks/bench_longterm.py accuracy railwear/examples/ruebeland_longterm.toml [--km 2000]
        [--depth-mm 0.1] [--stretch 0:2.5] [--out DIR]
    .venv/bin/python benchmarks/bench_longterm.py compare out/fixed.h5 out/adaptive.checkpoint.h5 [--at-km 400]
        [--control out/fixed0099.checkpoint.h5]
    .venv/bin/python benchmarks/bench_longterm.py noise out/fixed.checkpoint.h5 [--band-km 100]
    .venv/bin/python benchmarks/bench_longterm.py summary out/ruebeland_longterm/*.h5

Cost of a run (measured with ``nice`` beside a 2-core sweep, the two legs of
``ruebeland_longterm.toml``: 30 s per wear step of 2 x 2.5 km of the line, 403 s per step of the
whole line, 8.2 km of mileage per step at 0.01 mm; the README has the estimate). A functional
trial on the 100 m R 300 m test curve (``tests/test_longterm_run.py``'s line with a 100 m arc,
0.02 mm fixed against 0.02 … 0.03 mm adaptive, 30 km): 6 against 5 steps, final profiles within
0.015 mm -- too short to say anything about the 2 000 km acceptance.
"""
from __future__ import annotations

import argparse
import math
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
#: the adaptive step passes against a control run when it departs from the fixed run by at most
#: this multiple of the control's departure (profiles, and mileage to each depth) [A]
CONTROL_RATIO = 2.0
sys.path.insert(0, str(ROOT))


def mileage_to_depth(mileage, cum_depth_peak, target: float) -> float:
    """First mileage [m] at which ``cum_depth_peak`` (k+1,) [m] reaches ``target`` [m],
    interpolated linearly between steps; NaN when it does not."""
    M, d = np.asarray(mileage, float), np.asarray(cum_depth_peak, float)
    k = np.nonzero(d >= target)[0]
    if k.size == 0:
        return math.nan
    k = int(k[0])
    if k == 0:
        return float(M[0])
    return float(M[k - 1] + (target - d[k - 1]) / (d[k] - d[k - 1]) * (M[k] - M[k - 1]))


def _run(case, out: Path, name: str):
    import dataclasses

    from railwear.cases.run import run_case

    t0 = time.perf_counter()
    s = run_case(dataclasses.replace(case, name=name), out_dir=out, quiet=False)
    return s, time.perf_counter() - t0


def accuracy(args) -> int:
    import railwear
    from railwear.cases.config import load_case

    base = load_case(args.case)
    over = {"wear.until": "mileage", "wear.max_mileage_km": None, "wear.mileage_km": float(args.km),
            "output.figures": False, "wear.max_steps": 100000}
    if args.stretch:
        a, b = (float(v) for v in args.stretch.split(":"))
        over["line.stretch_km"] = [a, b]
    adaptive = {k: getattr(base.raw.wear, k) for k in ("step_max_mm", "step_growth", "step_change_tolerance")}
    fixed = base.with_overrides({**over, "wear.step_control": "fixed", "wear.step_max_mm": None,
                                 "wear.step_growth": None, "wear.step_change_tolerance": None})
    adapt = base.with_overrides({**over, "wear.step_control": "adaptive",
                                 **{f"wear.{k}": v for k, v in adaptive.items()}})
    out = Path(args.out or tempfile.mkdtemp(prefix="bench_longterm_"))
    res = {}
    for label, case in (("fixed", fixed), ("adaptive", adapt)):
        s, wall = _run(case, out, f"{base.name}_{label}")
        if s.status != "complete":
            print(f"{label}: {s.status}: {s.reason}")
            return 3
        r = railwear.open_result(s.result_file)
        cum = np.concatenate([np.zeros((1, 8, r.y.size)), np.cumsum(r.wear.depth, axis=0)])
        res[label] = (r, cum.max(axis=(1, 2)), wall)
    (rf, pf, wf), (ra, pa, wa) = res["fixed"], res["adaptive"]
    legs = len(rf.meta.legs) or 1
    ddr = np.abs(rf.profiles.dr[-1] - ra.profiles.dr[-1]).max() * 1e3
    target = args.depth_mm * 1e-3
    mf = mileage_to_depth(rf.profiles.mileage_m, pf, target)
    ma = mileage_to_depth(ra.profiles.mileage_m, pa, target)
    print(f"{base.name} to {args.km:g} km ({' + '.join(rf.meta.legs)}), out {out}")
    for label, (r, _, wall) in res.items():
        n = len(r.wear.mileage_m)
        print(f"  {label:8s}: {n} wear steps, {n * legs} dynamics passes, wall {wall:.0f} s, "
              f"depth step {np.nanmin(r.wear.delta_d_m) * 1e3:.4f} … {np.nanmax(r.wear.delta_d_m) * 1e3:.4f} mm")
    print(f"  final profiles: largest difference {ddr:.4f} mm (accepted <= 0.02 mm): "
          f"{'PASS' if ddr <= 0.02 else 'FAIL'}")
    if math.isfinite(mf) and math.isfinite(ma):
        rel = abs(ma - mf) / mf
        print(f"  mileage to a {args.depth_mm:g} mm deepest wear: fixed {mf / 1e3:.1f} km, adaptive "
              f"{ma / 1e3:.1f} km, {100 * rel:.2f} % (accepted <= 2 %): {'PASS' if rel <= 0.02 else 'FAIL'}")
    else:
        print(f"  the deepest wear does not reach {args.depth_mm:g} mm within {args.km:g} km "
              f"(fixed {pf[-1] * 1e3:.4f} mm, adaptive {pa[-1] * 1e3:.4f} mm): give a smaller --depth-mm")
    return 0


def _steps(path) -> dict:
    """Mileage (k+1,) [m] with 0 first, profiles dr (k+1, 8, n) [m] with the new ones first,
    cumulative applied depth (k+1, 8, n) [m], steps' Δd (k,) [m] and wall times (k,) [s] of a
    result file or a checkpoint."""
    import h5py

    with h5py.File(path, "r") as f:
        it = f["iterations"]

        def field(*names):
            for n in names:
                if n in it:
                    return it[n][:]
            raise KeyError(f"{path}: none of {names} in its iterations")

        depth = field("depth")
        dr = field("dr", "profiles_dr")
        # a checkpoint has no new profiles: NaN there (a mileage within the first step compares NaN)
        dr0 = f["initial/dr"][:] if "initial/dr" in f else np.full_like(dr[0], np.nan)
        # EN 15313 flange measures (Sh, Sd, qR) after each step; the first step's stand in for the
        # new profiles' (they change by < 1 µm in it)
        fl = it["flange"][:] if "flange" in it else None
        return {"flange": None if fl is None else np.concatenate([fl[:1], fl]),
                "m": np.concatenate([[0.0], field("mileage_m", "mileage")]),
                "dr": np.concatenate([dr0[None], dr]),
                "cum": np.concatenate([np.zeros((1,) + depth.shape[1:]), np.cumsum(depth, axis=0)]),
                "delta": field("delta_d_m", "delta_d"), "wall": field("wall_time_s", "wall_time")}


def _at(r: dict, M: float, key: str) -> np.ndarray:
    k = min(max(int(np.searchsorted(r["m"], M)) - 1, 0), r["m"].size - 2)
    w = (M - r["m"][k]) / (r["m"][k + 1] - r["m"][k])
    return r[key][k] + w * (r[key][k + 1] - r[key][k])


def compare(args) -> int:
    try:
        fx, ad = _steps(args.fixed), _steps(args.adaptive)
        ctl = None if args.control is None else _steps(args.control)
    except (OSError, KeyError) as exc:
        print(f"bench_longterm compare: {exc}", file=sys.stderr)
        return 2
    ends = [r["m"][-1] for r in (fx, ad, ctl) if r is not None]
    if min(len(r["m"]) for r in (fx, ad, ctl) if r is not None) < 3:
        print("bench_longterm compare: each run needs at least 2 wear steps", file=sys.stderr)
        return 2
    M = min(ends) if args.at_km is None else args.at_km * 1e3
    if M > min(ends) * (1 + 1e-9):
        print(f"bench_longterm compare: --at-km {args.at_km:g} is beyond a run ("
              f"{' / '.join(f'{e / 1e3:.1f}' for e in ends)} km)", file=sys.stderr)
        return 2
    nf, na = int(np.searchsorted(fx["m"], M)), int(np.searchsorted(ad["m"], M))
    print(f"at {M / 1e3:.1f} km: fixed {nf} steps (median {np.median(fx['wall'][:nf]):.0f} s), adaptive {na} "
          f"steps (median {np.median(ad['wall'][:na]):.0f} s), adaptive Δd {np.min(ad['delta'][:na]) * 1e3:.4f} … "
          f"{np.max(ad['delta'][:na]) * 1e3:.4f} mm")
    ddr = np.abs(_at(fx, M, "dr") - _at(ad, M, "dr"))
    print(f"  profiles: largest difference {np.max(ddr) * 1e3:.4f} mm (accepted <= 0.02 mm): "
          f"{'PASS' if np.max(ddr) <= 0.02e-3 else 'FAIL'}; per wheel {np.round(ddr.max(axis=1) * 1e3, 4)}")
    runs = [("adaptive", ad)] + ([] if ctl is None else [("control", ctl)])
    if all(r["flange"] is not None for _, r in [("fixed", fx)] + runs):
        parts = []
        for name, r in runs:
            d = np.abs(_at(fx, M, "flange") - _at(r, M, "flange")).max(axis=0) * 1e3
            parts.append(f"{name} {d[0]:.3f} / {d[1]:.3f} / {d[2]:.3f}")
        print(f"  EN 15313 measures, largest |Δ| Sh / Sd / qR [mm]: {'; '.join(parts)}")
    if ctl is not None:
        dc = np.max(np.abs(_at(fx, M, "dr") - _at(ctl, M, "dr")))
        ratio = np.max(ddr) / dc if dc > 0 else math.inf
        print(f"  control (fixed step, {np.median(ctl['delta'][:int(np.searchsorted(ctl['m'], M))]) * 1e3:.4f} mm): "
              f"largest difference {dc * 1e3:.4f} mm; adaptive / control {ratio:.2f} "
              f"(accepted <= {CONTROL_RATIO:g}: {'PASS' if ratio <= CONTROL_RATIO else 'FAIL'})")
    if args.plot is not None:
        _plot_departure(fx, ad, ctl, M, args.plot)
        print(f"  figure: {args.plot}")
    peak_f = _at(fx, M, "cum").max()
    for t_mm in np.arange(0.1, peak_f * 1e3 + 1e-9, 0.1):
        t = t_mm * 1e-3
        mf = mileage_to_depth(fx["m"], fx["cum"].max(axis=(1, 2)), t)
        ma = mileage_to_depth(ad["m"], ad["cum"].max(axis=(1, 2)), t)
        per = [(mileage_to_depth(fx["m"], fx["cum"][:, w].max(axis=1), t),
                mileage_to_depth(ad["m"], ad["cum"][:, w].max(axis=1), t)) for w in range(fx["cum"].shape[1])]
        rel = [b / a - 1 for a, b in per if math.isfinite(a) and math.isfinite(b) and a <= M and b <= M]
        if not (math.isfinite(mf) and math.isfinite(ma)):
            continue
        worst = max(rel, key=abs) if rel else math.nan
        print(f"  deepest wear {t_mm:.1f} mm: fixed {mf / 1e3:.1f} km, adaptive {ma / 1e3:.1f} km "
              f"({100 * (ma / mf - 1):+.2f} %); worst wheel {100 * worst:+.2f} % of {len(rel)} "
              f"(accepted within 2 %: {'PASS' if abs(worst) <= 0.02 and abs(ma / mf - 1) <= 0.02 else 'FAIL'})")
        if ctl is not None:
            mc = mileage_to_depth(ctl["m"], ctl["cum"].max(axis=(1, 2)), t)
            if math.isfinite(mc) and mc <= M:
                rc = mc / mf - 1
                ok = abs(ma / mf - 1) <= max(0.02, CONTROL_RATIO * abs(rc))
                print(f"    control {mc / 1e3:.1f} km ({100 * rc:+.2f} %): adaptive within 2 % or {CONTROL_RATIO:g}× "
                      f"the control's departure: {'PASS' if ok else 'FAIL'}")
    return 0


def step_changes(r: dict) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Of a run read by :func:`_steps`: the mileage at the end of steps 2 … k (k−1,) [m], the
    change c of the wear-rate distribution over all wheels (k−1,) and of each wheel alone
    (k−1, 8) [-], each between a step and the one before (the wear rate is the step's smoothed
    applied depth per metre of its mileage, as the adaptive rule takes it)."""
    from railwear.wear.step_control import wear_rate_change

    depth = np.diff(r["cum"], axis=0)                     # (k, 8, n) [m]
    rate = depth / np.diff(r["m"])[:, None, None]         # [m/m]
    c_all = np.array([wear_rate_change(rate[k], rate[k - 1]) for k in range(1, rate.shape[0])])
    c_wheel = np.array([[wear_rate_change(rate[k, w], rate[k - 1, w]) for w in range(rate.shape[1])]
                        for k in range(1, rate.shape[0])])
    return r["m"][2:], c_all, c_wheel


def noise(args) -> int:
    if not args.band_km > 0:
        print(f"bench_longterm noise: --band-km must be > 0, got {args.band_km:g}", file=sys.stderr)
        return 2
    from railwear.wear.samples import WHEEL_NAMES

    for path in args.runs:
        try:
            r = _steps(path)
        except (OSError, KeyError) as exc:
            print(f"bench_longterm noise: {exc}", file=sys.stderr)
            return 2
        m, c_all, c_wheel = step_changes(r)
        print(f"{path}: {m.size + 1} steps to {r['m'][-1] / 1e3:.1f} km; per band: the median depth step, the "
              f"median mileage of a step and its coefficient of variation, and the medians of the change of "
              f"one step's wear distribution against the step before [-], over all wheels, of the largest "
              f"wheel, of each wheel")
        print(f"  {'band [km]':>13} {'steps':>5} {'Δd [mm]':>8} {'km/step':>7} {'CV':>5} {'all':>5} {'max':>5} "
              + " ".join(f"{w:>5}" for w in WHEEL_NAMES))
        band = args.band_km * 1e3
        for lo in np.arange(0.0, m[-1], band):
            s = (m > lo) & (m <= lo + band)
            if not s.any():
                continue
            with np.errstate(all="ignore"):
                cw = np.nanmedian(c_wheel[s], axis=0)
                cmax = np.nanmedian(np.nanmax(c_wheel[s], axis=1))
            dd = np.median(r["delta"][1:][s]) * 1e3
            km = np.diff(r["m"])[1:][s] / 1e3
            print(f"  {lo / 1e3:6.0f}-{(lo + band) / 1e3:<6.0f} {int(s.sum()):5d} {dd:8.4f} {np.median(km):7.2f} "
                  f"{np.std(km) / np.mean(km):5.2f} {np.nanmedian(c_all[s]):5.2f} "
                  f"{cmax:5.2f} " + " ".join(f"{v:5.2f}" for v in cw))
    return 0


def _plot_departure(fx: dict, ad: dict, ctl: dict | None, M: float, path) -> None:
    """Figure of ``compare --plot``: over mileage, the largest profile difference of the adaptive
    run (and the control) from the fixed run, and qR of the wheel whose qR falls most in the
    fixed run to ``M`` [m], in each run."""
    from matplotlib.figure import Figure

    from railwear.wear.report import save_figure
    from railwear.wear.samples import WHEEL_NAMES

    grid = np.linspace(0.0, M, 200)[1:]
    runs = [("adaptive", ad, "C1")] + ([] if ctl is None else [("control (fixed, other step)", ctl, "C2")])
    fig = Figure(figsize=(8, 7), layout="tight")
    a1, a2 = fig.subplots(2, 1, sharex=True)
    for name, r, col in runs:
        d = [np.max(np.abs(_at(fx, m, "dr") - _at(r, m, "dr"))) * 1e3 for m in grid]
        a1.plot(grid / 1e3, d, color=col, label=name)
    a1.axhline(0.02, color="k", ls="--", lw=1, label="issue 19: 0.02 mm")
    a1.set_ylabel("largest profile difference from the fixed run [mm]")
    a1.legend(fontsize=8)
    if fx["flange"] is not None:
        k_m = int(np.searchsorted(fx["m"], M, side="right")) - 1
        with np.errstate(invalid="ignore"):
            w = int(np.nanargmax(fx["flange"][0, :, 2] - fx["flange"][k_m, :, 2]))
        for name, r, col in [("fixed", fx, "C0")] + runs:
            if r["flange"] is not None:
                k = int(np.searchsorted(r["m"], M, side="right"))
                a2.plot(r["m"][:k] / 1e3, r["flange"][:k, w, 2] * 1e3, color=col, label=name)
        a2.set_ylabel(f"flange slope qR of wheel {WHEEL_NAMES[w]} [mm]")
        a2.legend(fontsize=8)
    a2.set_xlabel("mileage [km]")
    for a in (a1, a2):
        a.grid(True, alpha=0.3)
    a1.set_title("adaptive against fixed depth step (issue 19)")
    save_figure(fig, path)


def _tread_cv(depth_mean, y) -> float:
    sel = (y >= -0.020) & (y <= 0.040)
    d = depth_mean[sel]
    d = d[d > 0.1 * d.max()] if d.max() > 0 else d
    return float(np.std(d) / np.mean(d)) if d.size and np.mean(d) > 0 else math.nan


def summary(args) -> int:
    import railwear

    for path in args.results:
        r = railwear.open_result(path)
        print(f"{r.meta.case_name}: {r.meta.status}, {r.meta.mileage_m / 1e3:.1f} km in {r.meta.n_iterations} "
              f"steps ({' + '.join(r.meta.legs)}), wall {r.meta.wall_time_s:.0f} s")
        M = r.profiles.mileage_m
        chosen = sorted(set(r.profiles_at or {}) | {km * 1e3 for km in args.at_km if km * 1e3 <= M[-1] * (1 + 1e-9)})
        for m in chosen:
            j = int(np.argmin(np.abs(M - m)))
            cum = r.wear.depth[:j].sum(axis=0).mean(axis=0)
            fl, rc = r.profiles.flange_depth[j].mean(), r.profiles.rolling_circle_depth[j].mean()
            f = r.profiles.flange[j] * 1e3
            print(f"  at {M[j] / 1e3:.1f} km (step {j}): mean wear depth at the flange {fl * 1e3:.4f} mm, at the "
                  f"rolling circle {rc * 1e3:.4f} mm (flange / tread {fl / rc if rc > 0 else math.nan:.2f}), tread wear "
                  f"CV {_tread_cv(cum, r.y):.2f}; Sh {f[:, 0].mean():.3f} (max {f[:, 0].max():.3f}), "
                  f"Sd {f[:, 1].mean():.3f} (min {f[:, 1].min():.3f}), qR {f[:, 2].mean():.3f} "
                  f"(min {f[:, 2].min():.3f}) mm")
        if r.limits is not None and r.limits.first_limit:
            print(f"  first EN 15313 limit [A]: {r.limits.first_limit} on {r.limits.first_wheel} at "
                  f"{r.limits.first_mileage_m / 1e3:.1f} km")
        elif r.limits is not None:
            p, first = r.projected_limits()
            proj = ("no trend towards a limit" if first is None else
                    f"projected (trend of {p.window[0] / 1e3:.0f}-{p.window[1] / 1e3:.0f} km): {first.limit} on "
                    f"{r.wheels[first.wheel]} at {first.mileage / 1e3:.0f} km")
            print(f"  no EN 15313 limit reached; {proj}")
    return 0


def _positive(text: str) -> float:
    """argparse type: a positive number (a one-line usage error otherwise)."""
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not (v > 0 and np.isfinite(v)):
        raise argparse.ArgumentTypeError(f"must be > 0, got {text}")
    return v


def _stretch(text: str) -> str:
    """argparse type: ``S0:S1`` [km] with 0 <= S0 < S1."""
    try:
        a, b = (float(v) for v in text.split(":"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be S0:S1 in km, e.g. 0:1.5, got {text!r}") from None
    if not 0 <= a < b:
        raise argparse.ArgumentTypeError(f"needs 0 <= S0 < S1, got {text!r}")
    return text


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    sub = p.add_subparsers(dest="cmd", required=True)
    a = sub.add_parser("accuracy", help="adaptive against fixed depth step")
    a.add_argument("case", type=Path)
    a.add_argument("--km", type=_positive, default=2000.0)
    a.add_argument("--depth-mm", type=_positive, default=0.1)
    a.add_argument("--stretch", type=_stretch, default=None, metavar="S0:S1")
    a.add_argument("--out", default=None)
    a.set_defaults(func=accuracy)
    c = sub.add_parser("compare", help="adaptive against fixed depth step, from two runs made")
    c.add_argument("fixed", type=Path)
    c.add_argument("adaptive", type=Path)
    c.add_argument("--at-km", type=_positive, default=None)
    c.add_argument("--control", type=Path, default=None, help="a second fixed-step run (slightly different step)")
    c.add_argument("--plot", type=Path, default=None, help="figure: the departures and qR over mileage (png, pdf, svg)")
    c.set_defaults(func=compare)
    n = sub.add_parser("noise", help="change of each step's wear distribution per mileage band")
    n.add_argument("runs", type=Path, nargs="+")
    n.add_argument("--band-km", type=_positive, default=100.0)
    n.set_defaults(func=noise)
    s = sub.add_parser("summary", help="the closing note's numbers of finished runs")
    s.add_argument("results", type=Path, nargs="+")
    s.add_argument("--at-km", type=_positive, nargs="*", default=[],
                   help="mileages [km] to report besides the profiles_at_km (the step nearest each)")
    s.set_defaults(func=summary)
    args = p.parse_args(argv)
    return args.func(args)


if __name__ == "__main__":
    sys.exit(main())
