"""Wear reports: wear-area table (mm²) and the paper's figures (Fig. 10 wear depth across the
profile of the 8 wheels, Fig. 14 original vs worn profile), matplotlib Agg, saved atomically
(temporary file in the target folder, then rename: results are never half-written)."""
from __future__ import annotations

import os
import tempfile
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from railwear.contact.profiles import WheelProfile  # noqa: E402
from railwear.wear.errors import WearError  # noqa: E402
from railwear.wear.samples import WHEEL_NAMES  # noqa: E402

__all__ = ["wear_area_table", "format_area_table", "plot_wear_depth", "plot_profiles", "save_figure"]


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


def save_figure(fig, path) -> Path:
    """Save ``fig`` to ``path`` atomically (temporary file in the same folder, then
    ``os.replace``); the format follows the suffix. Closes the figure."""
    path = Path(path)
    if path.suffix.lower().lstrip(".") not in ("png", "pdf", "svg", "jpg", "jpeg"):
        plt.close(fig)
        raise WearError("path", f"unsupported figure format '{path.suffix}' (png, pdf, svg, jpg)")
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.stem}.", suffix=path.suffix, dir=path.parent)
    os.close(fd)
    try:
        fig.savefig(tmp, format=path.suffix.lower().lstrip("."), dpi=150)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
    finally:
        plt.close(fig)
    return path


def plot_wear_depth(y, depth, path, wheel_names=WHEEL_NAMES, title: str = "") -> Path:
    """Fig. 10 style: wear depth [mm] against the lateral profile coordinate [mm] for each wheel
    (1L, 1R, ... 4L, 4R; left wheels solid, right dashed). ``y`` (n,) [m], ``depth``
    (n_wheels, n) [m]."""
    y = np.asarray(y, dtype=float)
    d = np.atleast_2d(np.asarray(depth, dtype=float))
    if d.shape[-1] != y.size:
        raise WearError("depth", f"needs {y.size} nodes per wheel, got {d.shape[-1]}")
    if not np.all(np.isfinite(d)):
        raise WearError("depth", "must be finite")
    fig, ax = plt.subplots(figsize=(8, 4.5))
    names = list(wheel_names) if len(wheel_names) == d.shape[0] else [f"wheel{i}" for i in range(d.shape[0])]
    cmap = plt.get_cmap("tab10")
    for w in range(d.shape[0]):
        ax.plot(y * 1e3, d[w] * 1e3, color=cmap(w // 2), ls="-" if w % 2 == 0 else "--",
                lw=1.2, label=names[w])
    ax.set_xlabel("lateral position on the wheel y [mm] (flange < 0 < field side)")
    ax.set_ylabel("wear depth [mm]")
    ax.set_title(title or "Wear distribution across the wheel profile")
    ax.grid(True, alpha=0.3)
    ax.legend(ncol=4, fontsize=8)
    fig.tight_layout()
    return save_figure(fig, path)


def plot_profiles(original: WheelProfile, worn, path, labels=None, title: str = "") -> Path:
    """Fig. 14 style: original profile and one or more worn profiles (radius offset [mm] against
    y [mm]), plus the removed depth (radial difference) on a second axis."""
    worn = [worn] if isinstance(worn, WheelProfile) else list(worn)
    for p in [original, *worn]:
        if not isinstance(p, WheelProfile):
            raise WearError("profile", f"must be a WheelProfile, not {type(p).__name__}")
    labels = labels or [p.name for p in worn]
    fig, (ax, ax2) = plt.subplots(2, 1, figsize=(8, 6), sharex=True,
                                  gridspec_kw={"height_ratios": [2, 1]})
    lo = max(original.y_range[0], *(p.y_range[0] for p in worn))
    hi = min(original.y_range[1], *(p.y_range[1] for p in worn))
    y = np.linspace(lo, hi, 1301)
    ax.plot(original.y * 1e3, original.dr * 1e3, "k-", lw=1.2, label=original.name)
    for p, lab in zip(worn, labels):
        ax.plot(p.y * 1e3, p.dr * 1e3, lw=1.0, label=lab)
        ax2.plot(y * 1e3, (original.dr_at(y) - p.dr_at(y)) * 1e3, lw=1.0, label=lab)
    ax.set_ylabel("radius offset dr [mm]")
    ax.set_title(title or "Original and worn wheel profile")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    ax2.set_xlabel("lateral position on the wheel y [mm]")
    ax2.set_ylabel("radial difference [mm]")
    ax2.grid(True, alpha=0.3)
    fig.tight_layout()
    return save_figure(fig, path)
