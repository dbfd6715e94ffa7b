"""Figures of a fitted surrogate, after the paper's Fig. 11.

* :func:`plot_response_surface` — colour map of the prediction ŷ over the first two inputs, the
  training samples, the *optimum line* (for each value of input 2, the argmin of ŷ over input 1 —
  e.g. the best profile factor a for each spring stiffness k_outer) and the overall optimum.
* :func:`plot_rmse_map` — colour map of RMSE(x) = √s²(x) (corrected Eq. 14) with the samples (and
  infill points if given).
* :func:`plot_constrained_surface` — the response surface with the constraint contour.

With more than two inputs the maps are slices through ``at`` (default: the optimum, else the box
centre); with one input a single curve ŷ ± 2·RMSE is drawn. Each function draws into ``ax`` if
given, else into a new pyplot-free :class:`matplotlib.figure.Figure` (no backend is selected),
saves it atomically to ``path`` if given, and returns the Figure.
"""
from __future__ import annotations

import numpy as np

from railwear._atomic import save_figure
from railwear.surrogate.optimise import conditional_argmin

_DPI = 120


def _figure_axes(ax):
    """``(fig, ax)``: the given Axes and its Figure, or a new pyplot-free Figure with one Axes."""
    if ax is not None:
        return ax.figure, ax, False
    from matplotlib.figure import Figure

    fig = Figure(figsize=(6.4, 4.8))
    return fig, fig.subplots(), True


def _finish(fig, path, new: bool):
    if new:
        fig.tight_layout()
    if path is not None:
        save_figure(fig, path, dpi=_DPI)
    return fig


def _grid(sm, at, n: int):
    b = sm.bounds
    g1 = np.linspace(b[0, 0], b[0, 1], n)
    g2 = np.linspace(b[1, 0], b[1, 1], n)
    G1, G2 = np.meshgrid(g1, g2, indexing="ij")
    base = b.mean(axis=1) if at is None else np.asarray(at, dtype=float)
    pts = np.tile(base, (G1.size, 1))
    pts[:, 0], pts[:, 1] = G1.ravel(), G2.ravel()
    return g1, g2, G1, G2, pts, base


def _label(sm, j: int) -> str:
    return sm.input_names[j] if j < len(sm.input_names) else f"x{j}"


def _kind(sm) -> str:
    """" (fitted noise std …)" for a smoothing Kriging, "" for the interpolating one (the paper)."""
    if sm.options.get("noise") == "fitted":
        return f" (fitted noise std {sm.noise_std:.3g})"
    return ""


def _surface_decor(ax, sm, base, optimum, title: str) -> None:
    """Samples, optimum, axis labels and title (with the slice for > 2 inputs) of a 2-D map."""
    ax.plot(sm.X[:, 1], sm.X[:, 0], "k.", ms=3, label="samples")
    if optimum is not None:
        ax.plot(optimum.x[1], optimum.x[0], "r*", ms=14, mec="k", label="optimum")
    ax.set_xlabel(_label(sm, 1))
    ax.set_ylabel(_label(sm, 0))
    if sm.n_inputs > 2:
        title += " (slice through " + ", ".join(
            f"{_label(sm, j)}={base[j]:.4g}" for j in range(2, sm.n_inputs)) + ")"
    ax.set_title(title)


def plot_response_surface(sm, path=None, optimum=None, n: int = 121, *, ax=None):
    """Colour map of ŷ over inputs 1–2 with samples, optimum line and optimum; returns the Figure
    (saved to ``path`` if given)."""
    fig, ax, new = _figure_axes(ax)
    if sm.n_inputs == 1:
        x = np.linspace(sm.bounds[0, 0], sm.bounds[0, 1], 401)[:, None]
        yv, s = sm.predict(x), sm.rmse(x)
        ax.fill_between(x[:, 0], yv - 2 * s, yv + 2 * s, alpha=0.3, label="± 2 RMSE")
        ax.plot(x[:, 0], yv, label="Kriging")
        ax.plot(sm.X[:, 0], sm.y, "k.", label="samples")
        if optimum is not None:
            ax.plot(optimum.x[0], optimum.value, "r*", ms=12, label="optimum")
        ax.set_xlabel(_label(sm, 0))
        ax.set_ylabel(sm.output_name)
        ax.legend()
    else:
        at = None if optimum is None else optimum.x
        g1, g2, G1, G2, pts, base = _grid(sm, at, n)
        Z = sm.predict(pts).reshape(G1.shape)
        cs = ax.pcolormesh(G2, G1, Z, shading="auto", cmap="viridis")
        ax.contour(G2, G1, Z, levels=12, colors="w", linewidths=0.4, alpha=0.6)
        fig.colorbar(cs, ax=ax, label=sm.output_name)
        line2 = np.linspace(sm.bounds[1, 0], sm.bounds[1, 1], 41)
        arg, _ = conditional_argmin(sm.predict, sm.bounds, line2, vary=0, along=1, at=base)
        ax.plot(line2, arg, "r-", lw=1.5, label=f"optimum line (argmin over {_label(sm, 0)})")
        _surface_decor(ax, sm, base, optimum, "Kriging response surface" + _kind(sm))
        ax.legend(loc="best", fontsize=8)
    return _finish(fig, path, new)


def plot_rmse_map(sm, path=None, optimum=None, infill=None, n: int = 121, *, ax=None):
    """Colour map of RMSE(x) = √s²(x) over inputs 1–2 with samples (and infill points); returns
    the Figure (saved to ``path`` if given)."""
    fig, ax, new = _figure_axes(ax)
    if sm.n_inputs == 1:
        x = np.linspace(sm.bounds[0, 0], sm.bounds[0, 1], 401)[:, None]
        ax.plot(x[:, 0], sm.rmse(x))
        ax.plot(sm.X[:, 0], np.zeros(len(sm.X)), "k.", label="samples")
        ax.set_xlabel(_label(sm, 0))
        ax.set_ylabel(f"RMSE of {sm.output_name}")
    else:
        at = None if optimum is None else optimum.x
        g1, g2, G1, G2, pts, base = _grid(sm, at, n)
        S = sm.rmse(pts).reshape(G1.shape)
        cs = ax.pcolormesh(G2, G1, S, shading="auto", cmap="magma")
        fig.colorbar(cs, ax=ax, label=f"RMSE of {sm.output_name}")
        ax.plot(sm.X[:, 1], sm.X[:, 0], "c.", ms=3, label="samples")
        if infill is not None and len(infill):
            infill = np.asarray(infill)
            ax.plot(infill[:, 1], infill[:, 0], "g^", ms=7, mec="k", label="infill")
        ax.set_xlabel(_label(sm, 1))
        ax.set_ylabel(_label(sm, 0))
        ax.set_title("Kriging RMSE = √MSE (Eq. 14)" + _kind(sm))
        ax.legend(loc="best", fontsize=8)
    return _finish(fig, path, new)


def plot_constrained_surface(sm, sm_g, op: str, bound: float, path=None, optimum=None,
                             constrained=None, n: int = 121, *, ax=None):
    """Response surface of ``sm`` with the contour ``g = bound`` of the constraint surrogate
    ``sm_g`` (``op`` ">=" or "<=" the feasible side; the infeasible side hatched) and the
    unconstrained / constrained optima (slice through the constrained optimum for more than two
    inputs); one input: the curve with the infeasible intervals shaded. Returns the Figure (saved
    to ``path`` if given)."""
    fig, ax, new = _figure_axes(ax)
    rule = f"{sm_g.output_name} {op} {bound:g}"
    if sm.n_inputs == 1:
        x = np.linspace(sm.bounds[0, 0], sm.bounds[0, 1], 401)[:, None]
        gv = sm_g.predict(x)
        bad = gv < bound if op == ">=" else gv > bound
        ax.plot(x[:, 0], sm.predict(x), label="Kriging")
        ax.fill_between(x[:, 0], 0, 1, where=bad, transform=ax.get_xaxis_transform(),
                        color="0.6", alpha=0.4, label=f"infeasible ({rule} violated)")
        for o, style, name in ((optimum, "r*", "optimum"), (constrained, "ws", "constrained optimum")):
            if o is not None:
                ax.plot(o.x[0], o.value, style, ms=10, mec="k", label=name)
        ax.set_xlabel(_label(sm, 0))
        ax.set_ylabel(sm.output_name)
    else:
        at = constrained.x if constrained is not None else (optimum.x if optimum is not None else None)
        _, _, G1, G2, pts, base = _grid(sm, at, n)
        Z = sm.predict(pts).reshape(G1.shape)
        Gc = sm_g.predict(pts).reshape(G1.shape)
        cs = ax.pcolormesh(G2, G1, Z, shading="auto", cmap="viridis")
        fig.colorbar(cs, ax=ax, label=sm.output_name)
        if Gc.min() < bound < Gc.max():
            ax.contour(G2, G1, Gc, levels=[bound], colors="r", linewidths=1.8, linestyles="--")
            infeasible = [Gc.min() - 1.0, bound] if op == ">=" else [bound, Gc.max() + 1.0]
            ax.contourf(G2, G1, Gc, levels=infeasible, colors="none", hatches=["//"])
        ax.plot([], [], "r--", label=f"{sm_g.output_name} = {bound:g} (hatched: infeasible)")
        if constrained is not None:
            ax.plot(constrained.x[1], constrained.x[0], "ws", ms=9, mec="k",
                    label=f"constrained optimum ({rule})")
        _surface_decor(ax, sm, base, optimum, "Kriging response surface with constraint")
    ax.legend(loc="best", fontsize=8)
    return _finish(fig, path, new)
