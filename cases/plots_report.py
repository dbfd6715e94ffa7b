"""The comparison figure of ``railwear report --reference``: three panels side by side on the same
axes — the study's output, the reference's, and the difference (study − reference).

The first two panels share one colour scale (same limits, one colour bar); the difference has a
symmetric diverging scale of its own. Two inputs: colour maps over (input 2 → x axis, input 1 →
y axis, as :mod:`railwear.cases.plots_surrogate`), drawn cell by cell when the points form a grid,
else as coloured markers; points where the study value is a Kriging prediction are marked ×.
One input: curves. The figure is a pyplot-free :class:`matplotlib.figure.Figure` (no backend is
selected), saved atomically.
"""
from __future__ import annotations

import numpy as np

from railwear._atomic import save_figure
from railwear.cases.study_report import group_levels

_DPI = 120


def grid_cells(x1, x2, v):
    """Put the values ``v`` at points (``x1``, ``x2``) (n,) on the grid of their levels:
    ``(levels1, levels2, V)`` with ``V[i, j]`` the value at (levels1[i], levels2[j]), NaN where
    there is no point; None if fewer than a quarter of the cells would be filled (a scattered
    design, not a grid)."""
    l1, i1 = group_levels(x1)
    l2, i2 = group_levels(x2)
    if len(np.asarray(v)) < 0.25 * l1.size * l2.size:
        return None
    V = np.full((l1.size, l2.size), np.nan)
    V[i1, i2] = np.asarray(v, dtype=float)
    return l1, l2, V


def _edges(levels):
    """Cell edges around sorted level values (midpoints; half a step beyond the ends)."""
    if levels.size == 1:
        w = 0.5 * max(abs(levels[0]) * 0.01, 1e-12)
        return np.array([levels[0] - w, levels[0] + w])
    mid = 0.5 * (levels[1:] + levels[:-1])
    return np.concatenate([[2 * levels[0] - mid[0]], mid, [2 * levels[-1] - mid[-1]]])


def _map(ax, X, v, cmap, vmin, vmax):
    cells = grid_cells(X[:, 0], X[:, 1], v)
    if cells is not None:
        l1, l2, V = cells
        return ax.pcolormesh(_edges(l2), _edges(l1), np.ma.masked_invalid(V), cmap=cmap,
                             vmin=vmin, vmax=vmax, shading="flat")
    return ax.scatter(X[:, 1], X[:, 0], c=v, cmap=cmap, vmin=vmin, vmax=vmax, s=60,
                      marker="s", edgecolors="k", linewidths=0.3)


def plot_comparison(X, study, reference, input_names, output_name: str, reference_name: str,
                    predicted=None, path=None, *, title: str | None = None):
    """Study vs reference at the points ``X`` (n, d ≤ 2) [input units]: ``study``, ``reference``
    (n,) [output units]; ``predicted`` (n,) bool marks study values that are Kriging predictions.
    Returns the Figure (saved to ``path`` if given)."""
    from matplotlib.figure import Figure

    X = np.atleast_2d(np.asarray(X, dtype=float))
    s = np.asarray(study, dtype=float).ravel()
    r = np.asarray(reference, dtype=float).ravel()
    diff = s - r
    pred = np.zeros(s.size, bool) if predicted is None else np.asarray(predicted, bool).ravel()
    d = X.shape[1]
    if d not in (1, 2):
        raise ValueError(f"plot_comparison: {d} inputs; the figure is drawn for 1 or 2")
    fig = Figure(figsize=(15.0, 4.6), layout="constrained")
    axes = fig.subplots(1, 3, sharex=True, sharey=d == 2)
    lo = float(np.nanmin(np.concatenate([s, r])))
    hi = float(np.nanmax(np.concatenate([s, r])))
    if hi <= lo:
        lo, hi = lo - 0.5 * max(abs(lo), 1e-12), hi + 0.5 * max(abs(hi), 1e-12)
    m = float(np.nanmax(np.abs(diff))) if diff.size else 0.0
    m = m if m > 0 else max(1e-12, 1e-6 * max(abs(lo), abs(hi)))
    labels = (f"this study: {output_name}", f"reference: {reference_name}",
              "difference (study − reference)")
    if d == 2:
        cs = _map(axes[0], X, s, "viridis", lo, hi)
        _map(axes[1], X, r, "viridis", lo, hi)
        cd = _map(axes[2], X, diff, "RdBu_r", -m, m)
        same = output_name if reference_name == output_name else f"{output_name} | {reference_name}"
        fig.colorbar(cs, ax=list(axes[:2]), label=same, shrink=0.9)
        fig.colorbar(cd, ax=axes[2], label=f"Δ {output_name}", shrink=0.9)
        for j, (ax, lab) in enumerate(zip(axes, labels)):
            ax.plot(X[:, 1], X[:, 0], "k.", ms=2)
            if pred.any() and j != 1:
                ax.plot(X[pred, 1], X[pred, 0], "wx", ms=6, mew=1.2,
                        label="study value predicted (no run)")
            ax.set_xlabel(input_names[1])
            ax.set_title(lab, fontsize=10)
        axes[0].set_ylabel(input_names[0])
        if pred.any():
            axes[0].legend(loc="upper right", fontsize=7)
    else:
        order = np.argsort(X[:, 0])
        x = X[order, 0]
        for ax, v, lab in ((axes[0], s, labels[0]), (axes[1], r, labels[1])):
            ax.plot(x, v[order], "o-", ms=4)
            ax.set_ylim(lo - 0.05 * (hi - lo), hi + 0.05 * (hi - lo))
            ax.set_ylabel(output_name)
            ax.set_title(lab, fontsize=10)
        if pred.any():
            axes[0].plot(X[pred, 0], s[pred], "rx", ms=7, label="predicted (no run)")
            axes[0].legend(fontsize=7)
        axes[2].axhline(0.0, color="0.5", lw=0.8)
        axes[2].plot(x, diff[order], "o-", ms=4, color="C3")
        axes[2].set_ylim(-1.1 * m, 1.1 * m)
        axes[2].set_ylabel(f"Δ {output_name}")
        axes[2].set_title(labels[2], fontsize=10)
        for ax in axes:
            ax.set_xlabel(input_names[0])
    if title:
        fig.suptitle(title, fontsize=11)
    if path is not None:
        save_figure(fig, path, dpi=_DPI)
    return fig
