"""The figures of docs/longterm (issue 19) from the proxy runs' checkpoints or result files.

    .venv/bin/python docs/longterm/make_figures.py FIXED.h5 ADAPTIVE.h5 CONTROL.h5 [--out docs/longterm]

writes ``adaptive_vs_fixed.png`` (``benchmarks/bench_longterm.py compare --plot``: the largest
profile difference of the adaptive run and of the control from the fixed run over mileage, and the
qR of the wheel whose qR falls most) and ``fixed_measures.png`` (the fixed run's EN 15313
measures, wear depths and conicity over mileage, with the projected first limit).

    .venv/bin/python docs/longterm/make_figures.py variants RESULT.h5 ... --at-km M [--out docs/longterm]

writes ``variants.png``: runs of other wheel profiles and outer spring stiffnesses on the same
proxy (result files): the mean wear depth of the 8 wheels across the profile at the step nearest
``M`` km, the smallest qR and the largest Sh of the 8 wheels over mileage.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

import h5py
import numpy as np

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "benchmarks"))


def _history(path):
    """Mileage (k+1,) [m], flange (k+1, 8, 3), depth_at (k+1, 8, 2), conicity (k+1, 4) of a
    result file or checkpoint (a checkpoint has no new-profile row: its first step's stands in)."""
    with h5py.File(path, "r") as f:
        it = f["iterations"]
        m = it["mileage_m"][()] if "mileage_m" in it else it["mileage"][()]
        fl, da, con = it["flange"][()], it["depth_at"][()], it["conicity"][()]
        fl0 = f["initial/flange"][()] if "initial/flange" in f else fl[0]
        con0 = f["initial/conicity"][()] if "initial/conicity" in f else con[0]
    return (np.concatenate([[0.0], m]), np.concatenate([fl0[None], fl]),
            np.concatenate([np.zeros((1,) + da.shape[1:]), da]), np.concatenate([con0[None], con]))


def _label(r) -> str:
    """"S1002A103, k_outer 498 kN/m" from a result's case echo."""
    import tomllib

    case = tomllib.loads(r.meta.case_toml)
    wheel = case.get("wheel", {})
    name = wheel.get("profile") or (f"a = {wheel['a']:g}" if "a" in wheel else "wheel file")
    return f"{name}, k_outer {case.get('vehicle', {}).get('k_outer_kN_per_m', float('nan')):g} kN/m"


def variants(argv) -> int:
    import railwear
    from matplotlib.figure import Figure

    from railwear.wear.report import save_figure

    ap = argparse.ArgumentParser(prog="make_figures.py variants")
    ap.add_argument("results", type=Path, nargs="+")
    ap.add_argument("--at-km", type=float, required=True)
    ap.add_argument("--out", type=Path, default=Path(__file__).resolve().parent)
    args = ap.parse_args(argv)
    fig = Figure(figsize=(8, 9), layout="tight")
    a1, a2, a3 = fig.subplots(3, 1)
    for i, path in enumerate(args.results):
        r = railwear.open_result(path)
        M = r.profiles.mileage_m
        j = int(np.argmin(np.abs(M - args.at_km * 1e3)))
        col, label = f"C{i}", _label(r)
        a1.plot(r.y * 1e3, r.wear.depth[:j].sum(axis=0).mean(axis=0) * 1e3, color=col,
                label=f"{label}: {M[j] / 1e3:.0f} km")
        a2.plot(M / 1e3, np.nanmin(r.profiles.qr, axis=1) * 1e3, color=col, label=label)
        a3.plot(M / 1e3, np.nanmax(r.profiles.sh, axis=1) * 1e3, color=col, label=label)
    a1.set_xlabel("lateral position on the wheel y [mm] (flange to the left)")
    a1.set_ylabel("mean wear depth of the 8 wheels [mm]")
    a1.set_title(f"Rübeland km 0-1.5, laden, fixed 0.01 mm steps: wear at about {args.at_km:g} km")
    a2.set_ylabel("smallest qR of the 8 wheels [mm]")
    a3.set_ylabel("largest Sh of the 8 wheels [mm]")
    a3.set_xlabel("mileage [km]")
    for a in (a1, a2, a3):
        a.grid(True, alpha=0.3)
        a.legend(fontsize=8)
        a.ticklabel_format(axis="y", useOffset=False)
    save_figure(fig, args.out / "variants.png")
    print(f"figure: {args.out / 'variants.png'}")
    return 0


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    if argv[:1] == ["variants"]:
        return variants(argv[1:])
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("fixed", type=Path)
    ap.add_argument("adaptive", type=Path)
    ap.add_argument("control", type=Path)
    ap.add_argument("--out", type=Path, default=Path(__file__).resolve().parent)
    args = ap.parse_args(argv)
    import bench_longterm

    from railwear.wear.flange import FlangeLimits
    from railwear.wear.report import plot_measures

    rc = bench_longterm.main(["compare", str(args.fixed), str(args.adaptive), "--control", str(args.control),
                              "--plot", str(args.out / "adaptive_vs_fixed.png")])
    m, fl, da, con = _history(args.fixed)
    plot_measures(m, fl, da, con, FlangeLimits(), args.out / "fixed_measures.png", project=True,
                  title=f"fixed 0.01 mm steps, Rübeland km 0-1.5, laden S1002: {m[-1] / 1e3:.0f} km (limits [A])")
    return rc


if __name__ == "__main__":
    sys.exit(main())
