"""The figures of docs/longterm (issue 19) from the proxy runs' checkpoints or result files.

    .venv/bin/python docs/longterm/make_figures.py FIXED.h5 ADAPTIVE.h5 CONTROL.h5 [--out docs/longterm]

writes ``adaptive_vs_fixed.png`` (``benchmarks/bench_longterm.py compare --plot``: the largest
profile difference of the adaptive run and of the control from the fixed run over mileage, and the
qR of the wheel whose qR falls most) and ``fixed_measures.png`` (the fixed run's EN 15313
measures, wear depths and conicity over mileage, with the projected first limit).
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


def main(argv=None) -> int:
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
