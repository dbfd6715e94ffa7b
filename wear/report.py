"""Wear reports: wear-area table (mm²) and the paper's figures (Fig. 10 wear depth across the
profile of the 8 wheels, Fig. 14 original vs worn profile, Fig. 14b the profiles at chosen
mileages) and the long-term measures over mileage (EN 15313 Sh/Sd/qR, wear depth at the rolling
circle and the flange, equivalent conicity).

The plot functions draw into a given matplotlib Axes (``ax=``) or into a new
:class:`matplotlib.figure.Figure` (no pyplot, so importing this module never selects or changes a
backend) and return the Figure; with ``path`` the figure is also saved atomically (temporary file
in the target folder, then rename; ordinary 0644 permissions) by :func:`save_figure`.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from railwear._atomic import FIGURE_FORMATS
from railwear._atomic import save_figure as _save_figure
from railwear.contact.profiles import WheelProfile
from railwear.wear.errors import WearError
from railwear.wear.samples import WHEEL_NAMES

__all__ = ["wear_area_table", "format_area_table", "plot_wear_depth", "plot_profiles", "save_figure",
           "wheel_styles", "DEPTH_UM_BELOW", "plot_measures", "plot_profiles_at"]

#: the wear-depth figure switches from mm to µm when the largest depth is below this [m]
DEPTH_UM_BELOW = 1e-4


def wear_area_table(area_m2, wheel_names=WHEEL_NAMES) -> list[tuple[str, float]]:
    """Rows ``(wheel, wear area [mm²])`` per wheel and a final ``("total", sum)`` row."""
    a = np.asarray(area_m2, dtype=float).ravel()
    if not np.all(np.isfinite(a)) or np.any(a < 0):
        raise WearError("area_m2", "wear areas must be finite and >= 0")
    names = list(wheel_names) if len(wheel_names) == a.size else [f"wheel{i}" for i in range(a.size)]
    rows = [(n, float(v * 1e6)) for n, v in zip(names, a)]
    rows.append(("total", float(a.sum() * 1e6)))
    return rows


def format_area_table(area_m2, wheel_names=WHEEL_NAMES) -> str:
    """The wear-area table as text (header states the unit)."""
    lines = [f"{'wheel':>6}  {'wear area [mm²]':>16}"]
    for name, v in wear_area_table(area_m2, wheel_names):
        lines.append(f"{name:>6}  {v:16.5f}")
    return "\n".join(lines)


def save_figure(fig, path, dpi: float = 150) -> Path:
    """Save ``fig`` to ``path`` atomically; the format follows the suffix (png, pdf, svg, jpg),
    another suffix is a :class:`WearError` on ``path``. Returns the path."""
    path = Path(path)
    if path.suffix.lower().lstrip(".") not in FIGURE_FORMATS:
        raise WearError("path", f"{path}: unsupported figure format '{path.suffix}' (png, pdf, svg, jpg)")
    return _save_figure(fig, path, dpi=dpi)


def _new_axes(ax, figsize, n: int = 1, **subplots_kw):
    """``(fig, axes)``: the given Axes (one, or a sequence of ``n``) or new ones on a pyplot-free
    Figure."""
    if ax is None:
        from matplotlib.figure import Figure

        fig = Figure(figsize=figsize, layout="tight")
        axes = fig.subplots(n, 1, squeeze=False, **subplots_kw)[:, 0] if n > 1 else [fig.subplots()]
        return fig, list(axes)
    axes = [ax] if not isinstance(ax, (list, tuple, np.ndarray)) else list(np.ravel(ax))
    return axes[0].figure, axes


def wheel_styles(n_wheels: int = 8) -> list[dict]:
    """Line styles of the wheels in the wear-depth figure: a distinct colour per wheel; bogie 1
    (wheelsets 1, 2) wide translucent lines, bogie 2 (wheelsets 3, 4) thin dotted/dash-dotted
    lines on top, so that wheelsets 1/3 and 2/4 (which wear alike) stay visible when they
    coincide; left wheels solid/dotted, right wheels dashed/dash-dotted."""
    from matplotlib import colormaps

    cmap = colormaps["tab10"]
    out = []
    for w in range(n_wheels):
        ws, right = w // 2, w % 2
        if ws % 4 < 2:      # bogie 1
            st = dict(ls="--" if right else "-", lw=2.6, alpha=0.55, zorder=2)
        else:               # bogie 2
            st = dict(ls="-." if right else ":", lw=1.4, alpha=1.0, zorder=3)
        out.append(dict(color=cmap(w % 10), **st))
    return out


def plot_wear_depth(y, depth, path=None, wheel_names=WHEEL_NAMES, title: str = "", *, ax=None):
    """Fig. 10 style: wear depth against the lateral profile coordinate [mm] for each wheel
    (1L, 1R, … 4L, 4R: eight distinct colour/line-style pairs, see :func:`wheel_styles`); depth in
    mm, or in µm when the largest depth is below 0.1 mm. ``y`` (n,) [m], ``depth`` (n_wheels, n)
    [m]. Draws into ``ax`` if given, else a new Figure; saves to ``path`` if given. Returns the
    Figure."""
    y = np.asarray(y, dtype=float)
    d = np.atleast_2d(np.asarray(depth, dtype=float))
    if d.shape[-1] != y.size:
        raise WearError("depth", f"needs {y.size} nodes per wheel, got {d.shape[-1]}")
    if not np.all(np.isfinite(d)):
        raise WearError("depth", "must be finite")
    if path is not None and Path(path).suffix.lower().lstrip(".") not in FIGURE_FORMATS:
        raise WearError("path", f"{path}: unsupported figure format '{Path(path).suffix}' (png, pdf, svg, jpg)")
    fig, (ax,) = _new_axes(ax, (8, 4.5))
    names = list(wheel_names) if len(wheel_names) == d.shape[0] else [f"wheel{i}" for i in range(d.shape[0])]
    small = float(np.max(np.abs(d), initial=0.0)) < DEPTH_UM_BELOW
    scale, unit = (1e6, "µm") if small else (1e3, "mm")
    for w, st in zip(range(d.shape[0]), wheel_styles(d.shape[0])):
        ax.plot(y * 1e3, d[w] * scale, label=names[w], **st)
    ax.set_xlabel("lateral position on the wheel y [mm] (flange < 0 < field side)")
    ax.set_ylabel(f"wear depth [{unit}]")
    ax.set_title(title or "Wear distribution across the wheel profile")
    ax.grid(True, alpha=0.3)
    ax.legend(ncol=4, fontsize=8)
    if path is not None:
        save_figure(fig, path)
    return fig


def plot_profiles(original: WheelProfile, worn, path=None, labels=None, title: str = "", *, ax=None):
    """Fig. 14 style: original profile and one or more worn profiles (radius offset [mm] against
    y [mm]), plus the removed depth (radial difference [mm]) on a second axis. ``ax``: one Axes
    (profiles only) or two (profiles, difference); default a new two-panel Figure. Saves to
    ``path`` if given. Returns the Figure."""
    worn = [worn] if isinstance(worn, WheelProfile) else list(worn)
    for p in [original, *worn]:
        if not isinstance(p, WheelProfile):
            raise WearError("profile", f"must be a WheelProfile, not {type(p).__name__}")
    if path is not None and Path(path).suffix.lower().lstrip(".") not in FIGURE_FORMATS:
        raise WearError("path", f"{path}: unsupported figure format '{Path(path).suffix}' (png, pdf, svg, jpg)")
    labels = labels or [p.name for p in worn]
    if ax is None:
        fig, axes = _new_axes(None, (8, 6), 2, sharex=True, gridspec_kw={"height_ratios": [2, 1]})
    else:
        fig, axes = _new_axes(ax, None)
        if len(axes) > 2:
            raise WearError("ax", f"one or two Axes (profiles, difference), got {len(axes)}")
    ax, ax2 = axes[0], (axes[1] if len(axes) > 1 else None)
    ax.plot(original.y * 1e3, original.dr * 1e3, "k-", lw=1.2, label=original.name)
    lo = max(original.y_range[0], *(p.y_range[0] for p in worn))
    hi = min(original.y_range[1], *(p.y_range[1] for p in worn))
    yg = np.linspace(lo, hi, 1301)
    for p, lab in zip(worn, labels):
        ax.plot(p.y * 1e3, p.dr * 1e3, lw=1.0, label=lab)
        if ax2 is not None:
            ax2.plot(yg * 1e3, (original.dr_at(yg) - p.dr_at(yg)) * 1e3, lw=1.0, label=lab)
    ax.set_ylabel("radius offset dr [mm]")
    ax.set_title(title or "Original and worn wheel profile")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    (ax2 or ax).set_xlabel("lateral position on the wheel y [mm]")
    if ax2 is not None:
        ax2.set_ylabel("radial difference [mm]")
        ax2.grid(True, alpha=0.3)
    if path is not None:
        save_figure(fig, path)
    return fig


def plot_measures(mileage, flange, depth_at=None, conicity=None, limits=None, path=None,
                  wheel_names=WHEEL_NAMES, title: str = "", *, ax=None, project: bool = False,
                  stop_on=None):
    """Long-term wear over mileage (issue 19): EN 15313 Sh, Sd, qR per wheel (with the limits of
    ``limits``, a :class:`wear.flange.FlangeLimits`, as dashed lines), the wear depth at the
    rolling circle and at the flange point per wheel (:mod:`wear.measures`), and the equivalent
    conicity (EN 15302, ŷ = 3 mm) per wheelset. ``mileage`` (k+1,) [m]; ``flange`` (k+1, 8, 3)
    [m]; ``depth_at`` (k+1, 8, 2) [m]; ``conicity`` (k+1, 4) [-] (None: panel left empty).
    ``ax``: six Axes (default a new 3 x 2 Figure). ``project``: when no limit of ``stop_on``
    (default all) is reached, the panel of the first limit projected from the trend
    (:func:`wear.limits.project_limits`, last half of the mileage) says which wheel and when.
    Saves to ``path`` if given. Returns the Figure."""
    M = np.asarray(mileage, dtype=float) / 1e3
    f = np.asarray(flange, dtype=float)
    if f.ndim != 3 or f.shape[0] != M.size or f.shape[2] != 3:
        raise WearError("flange", f"must be (k+1, n_wheels, 3) with k+1 = {M.size}, got {f.shape}")
    if path is not None and Path(path).suffix.lower().lstrip(".") not in FIGURE_FORMATS:
        raise WearError("path", f"{path}: unsupported figure format '{Path(path).suffix}' (png, pdf, svg, jpg)")
    if ax is None:
        from matplotlib.figure import Figure

        fig = Figure(figsize=(11, 10), layout="tight")
        axes = list(fig.subplots(3, 2, sharex=True).ravel())
    else:
        fig, axes = _new_axes(ax, None)
        if len(axes) != 6:
            raise WearError("ax", f"six Axes needed, got {len(axes)}")
    names = list(wheel_names) if len(wheel_names) == f.shape[1] else [f"wheel{i}" for i in range(f.shape[1])]
    styles = wheel_styles(f.shape[1])
    lim = {} if limits is None else {0: [limits.sh_max], 1: [limits.sd_min, limits.sd_max], 2: [limits.qr_min]}
    for j, (label, a) in enumerate(zip(("flange height Sh [mm]", "flange thickness Sd [mm]",
                                        "flange slope qR [mm]"), axes[:3])):
        for w, st in enumerate(styles):
            a.plot(M, f[:, w, j] * 1e3, label=names[w], **st)
        for v in lim.get(j, []):
            a.axhline(v * 1e3, color="k", ls="--", lw=1.0, label="EN 15313 limit [A]")
        a.set_ylabel(label)
    if depth_at is not None:
        d = np.asarray(depth_at, dtype=float)
        for j, (label, a) in enumerate(zip(("wear depth at the rolling circle [mm]",
                                            "wear depth at the flange (Sd point) [mm]"), axes[3:5])):
            for w, st in enumerate(styles):
                a.plot(M, d[:, w, j] * 1e3, label=names[w], **st)
            a.set_ylabel(label)
    if conicity is not None:
        c = np.asarray(conicity, dtype=float)
        for i in range(c.shape[1]):
            axes[5].plot(M, c[:, i], marker=".", label=f"wheelset {i + 1}")
        axes[5].set_ylabel("equivalent conicity at 3 mm [-]")
        axes[5].legend(fontsize=8)
    if project and limits is not None:
        _annotate_projection(axes[:3], M * 1e3, f, limits, names, stop_on)
    for a in axes:
        a.grid(True, alpha=0.3)
    for a in axes[4:]:
        a.set_xlabel("mileage [km]")
    handles, labels = axes[0].get_legend_handles_labels()
    seen = dict(zip(labels, handles))
    axes[0].legend(seen.values(), seen.keys(), ncol=3, fontsize=7)
    axes[0].set_title(title or "EN 15313 measures, wear depth and conicity over mileage")
    if path is not None:
        save_figure(fig, path)
    return fig


def _annotate_projection(axes, mileage, flange, limits, names, stop_on) -> None:
    """The first limit projected from the trend, written into its measure's panel (a run that
    reached none of ``stop_on``)."""
    from railwear.wear.limits import LIMIT_NAMES, first_limit, project_limits

    stop_on = LIMIT_NAMES if stop_on is None else tuple(stop_on)
    p = project_limits(mileage, flange, limits)
    if (p.reached & np.isin(LIMIT_NAMES, stop_on)).any():
        return
    first = first_limit(p.mileage, stop_on=stop_on)
    if first is None:
        return
    j = LIMIT_NAMES.index(first.limit)
    hi = p.high[first.wheel, j]
    text = (f"projected: {first.limit} on {names[first.wheel]} at ≈ {first.mileage / 1e3:.0f} km "
            f"({p.low[first.wheel, j] / 1e3:.0f}–{'∞' if not np.isfinite(hi) else f'{hi / 1e3:.0f}'} km)\n"
            f"trend of {p.window[0] / 1e3:.0f}–{p.window[1] / 1e3:.0f} km extrapolated, not run")
    axes[(0, 1, 1, 2)[j]].text(0.02, 0.04, text, transform=axes[(0, 1, 1, 2)[j]].transAxes, fontsize=8,
                               va="bottom", bbox=dict(boxstyle="round", fc="w", alpha=0.8))


def plot_profiles_at(y, initial_dr, worn_dr: dict, depth: dict | None = None, path=None, title: str = "", *, ax=None):
    """The paper's Fig. 14b: the mean of the 8 wheels' profiles (radius offset [mm] against y
    [mm]) new and at chosen mileages, and the mean wear depth across the profile at each.
    ``y`` (n,) [m]; ``initial_dr`` (8, n) [m]; ``worn_dr`` {mileage [m]: (8, n) [m]}; ``depth``
    {mileage [m]: (8, n) [m]} the cumulative wear depth (default: the radial difference to the new
    profile). ``ax``: two Axes (default a new two-panel Figure). Returns the Figure."""
    y = np.asarray(y, dtype=float)
    dr0 = np.asarray(initial_dr, dtype=float)
    if dr0.ndim != 2 or dr0.shape[1] != y.size:
        raise WearError("initial_dr", f"must be (n_wheels, {y.size}), got {dr0.shape}")
    if path is not None and Path(path).suffix.lower().lstrip(".") not in FIGURE_FORMATS:
        raise WearError("path", f"{path}: unsupported figure format '{Path(path).suffix}' (png, pdf, svg, jpg)")
    if ax is None:
        fig, axes = _new_axes(None, (8, 6), 2, sharex=True, gridspec_kw={"height_ratios": [2, 1]})
    else:
        fig, axes = _new_axes(ax, None)
        if len(axes) != 2:
            raise WearError("ax", f"two Axes needed (profiles, wear depth), got {len(axes)}")
    axes[0].plot(y * 1e3, dr0.mean(axis=0) * 1e3, "k-", lw=1.2, label="new")
    for m, dr in sorted(worn_dr.items()):
        dr = np.asarray(dr, dtype=float)
        lab = f"{m / 1e3:g} km"
        axes[0].plot(y * 1e3, dr.mean(axis=0) * 1e3, lw=1.0, label=lab)
        d = np.asarray(depth[m], dtype=float) if depth is not None and m in depth else dr0 - dr
        axes[1].plot(y * 1e3, d.mean(axis=0) * 1e3, lw=1.2, label=lab)
    axes[0].set_ylabel("radius offset dr, mean of the 8 wheels [mm]")
    axes[1].set_ylabel("mean wear depth [mm]")
    axes[1].set_xlabel("lateral position on the wheel y [mm] (flange < 0 < field side)")
    axes[0].set_title(title or "Worn profiles at chosen mileages (paper Fig. 14b)")
    for a in axes:
        a.grid(True, alpha=0.3)
        a.legend(fontsize=8)
    if path is not None:
        save_figure(fig, path)
    return fig
