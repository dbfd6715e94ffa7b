"""The contact-geometry report: numbers (JSON) and the figure of ``railwear geometry``.

Figure panels: contact-point chart (wheel above rail, one line per wheelset displacement
y = −10 … +10 mm joining the contact point on the wheel to the one on the rail), rolling-radius
difference Δr(y), equivalent conicity tanγe(ŷ) (EN 15302). Report units: mm.
"""
from __future__ import annotations

import json
from dataclasses import dataclass

import numpy as np

from railwear._atomic import atomic_write, save_figure
from railwear.contact.conicity import equivalent_conicity
from railwear.contact.geometry import LEFT, RIGHT, ContactTable, WheelsetTrack
from railwear.contact.profiles import MM

AMPLITUDES_MM = np.arange(1.0, 10.0 + 1e-9, 1.0)


@dataclass
class GeometryReport:
    track: WheelsetTrack
    table: ContactTable
    conicity: np.ndarray          # tanγe at AMPLITUDES_MM (NaN where not evaluable)

    @classmethod
    def compute(cls, track: WheelsetTrack, y_max: float = 15 * MM, step: float = 0.05 * MM):
        table = track.table(-y_max, y_max, step)
        con = equivalent_conicity(table.y / MM, table.rolling_radius_difference() / MM, AMPLITUDES_MM)
        return cls(track, table, con)

    # -- numbers ------------------------------------------------------------------------------
    def flange_contact_onset_mm(self) -> float:
        """Smallest y > 0 [mm] at which the left wheel touches below −25 mm (flange root/flange)."""
        wy = self.table.primary("wheel_y")[:, LEFT]
        hit = (self.table.y > 0) & (wy < -25 * MM)
        return float(self.table.y[hit].min() / MM) if hit.any() else float("nan")

    def to_dict(self) -> dict:
        t = self.table
        contacts = []
        for k, y in enumerate(t.y):
            entry = {"y_mm": round(float(y / MM), 6)}
            for side, name in ((LEFT, "left"), (RIGHT, "right")):
                pts = []
                for q in range(t.wheel_y.shape[2]):
                    if not np.isfinite(t.wheel_y[k, side, q]):
                        continue
                    pts.append({"wheel_y_mm": float(t.wheel_y[k, side, q] / MM),
                                "rail_y_mm": float(t.rail_y[k, side, q] / MM),
                                "rolling_radius_mm": float(t.rolling_radius[k, side, q] / MM),
                                "contact_angle_rad": float(t.contact_angle[k, side, q]),
                                "gap_mm": float(t.gap[k, side, q] / MM)})
                entry[name] = pts
            contacts.append(entry)
        return {
            "wheel": {"left": t.wheel_names[0], "right": t.wheel_names[1]},
            "rail": {"left": t.rail_names[0], "right": t.rail_names[1]},
            "gauge_mm": self.track.gauge / MM, "flange_back_mm": self.track.flange_back / MM,
            "nominal_radius_mm": self.track.r0 / MM,
            "units": "mm, rad; y = wheelset lateral displacement (left +); dr = r_left - r_right",
            "y_mm": (t.y / MM).tolist(),
            "dr_mm": (t.rolling_radius_difference() / MM).tolist(),
            "roll_rad": t.roll.tolist(),
            "contacts": contacts,
            "conicity": [{"amplitude_mm": float(a), "tan_gamma_e": (None if not np.isfinite(c) else float(c))}
                         for a, c in zip(AMPLITUDES_MM, self.conicity)],
            "flange_contact_onset_mm": self.flange_contact_onset_mm(),
        }

    def write_json(self, path) -> None:
        with atomic_write(path, "w") as fh:
            fh.write(json.dumps(self.to_dict(), indent=1, allow_nan=False))

    def summary_lines(self) -> list[str]:
        t = self.table
        lines = [f"wheel {t.wheel_names[0]} / {t.wheel_names[1]} on rail {t.rail_names[0]}; gauge "
                 f"{self.track.gauge / MM:.1f} mm, flange-back {self.track.flange_back / MM:.1f} mm, "
                 f"r0 {self.track.r0 / MM:.0f} mm",
                 "  amplitude [mm]   " + "".join(f"{a:7.0f}" for a in AMPLITUDES_MM[:6]),
                 "  tan(gamma_e)     " + "".join(f"{c:7.3f}" if np.isfinite(c) else "    n/a"
                                               for c in self.conicity[:6]),
                 f"  flange-root contact from y = {self.flange_contact_onset_mm():.2f} mm"]
        for r in self.track.rails:
            if r.note:
                lines.append(f"  note: {r.note}")
        return lines

    # -- figure -------------------------------------------------------------------------------
    def plot(self, path=None, *, ax=None):
        """The report figure: contact-point chart, Δr(y), tanγe(ŷ). ``ax``: a sequence of three
        Axes (chart, Δr, conicity) to draw into; default a new pyplot-free Figure (no backend is
        selected). Saved atomically to ``path`` (PNG) if given. Returns the Figure."""
        from matplotlib import cm
        from matplotlib.colors import Normalize

        t, wt = self.table, self.track
        if ax is None:
            from matplotlib.figure import Figure

            fig = Figure(figsize=(12, 8.5))
            gs = fig.add_gridspec(2, 2, height_ratios=[1.25, 1])
            ax, ax2, ax3 = fig.add_subplot(gs[0, :]), fig.add_subplot(gs[1, 0]), fig.add_subplot(gs[1, 1])
            new = True
        else:
            axes = list(np.ravel(ax)) if isinstance(ax, (list, tuple, np.ndarray)) else [ax]
            if len(axes) != 3:
                raise ValueError(f"GeometryReport.plot: ax must be three Axes (chart, dr, conicity), got {len(axes)}")
            ax, ax2, ax3 = axes
            fig, new = ax.figure, False
        # left wheel and rail at the centred position, in track Y [mm]; wheel lifted by 12 mm
        lift = 12.0
        w, r = wt.wheels[LEFT], wt.rails[LEFT]
        ys = np.linspace(*w.y_range, 800)
        ax.plot((wt.datum_offset + ys) / MM, lift - w.dr_at(ys) / MM, "k", lw=1.2, label=f"wheel {w.name} (+{lift:.0f} mm)")
        yr = np.linspace(*r.y_range, 800)
        zr = r.z_at(yr)
        ax.plot((wt.rail_offsets[LEFT] + yr) / MM, (zr - zr.max()) / MM, color="0.35", lw=1.2, label=f"rail {r.name}")
        sel = np.nonzero(np.abs(t.y) <= 10 * MM + 1e-12)[0][::4]
        colours = cm.coolwarm(np.linspace(0, 1, sel.size))
        for c, k in zip(colours, sel):
            for q in range(t.wheel_y.shape[2]):
                if not np.isfinite(t.wheel_y[k, LEFT, q]):
                    continue
                sw = t.wheel_y[k, LEFT, q]
                Yw = (wt.datum_offset + sw) / MM
                Yr = (wt.rail_offsets[LEFT] + t.rail_y[k, LEFT, q]) / MM
                zw = lift - w.dr_at(sw) / MM
                zrr = (r.z_at(t.rail_y[k, LEFT, q]) - zr.max()) / MM
                ax.plot([Yw, Yr], [zw, zrr], color=c, lw=0.7)
        sm = cm.ScalarMappable(cmap=cm.coolwarm, norm=Normalize(-10, 10))
        fig.colorbar(sm, ax=ax, label="wheelset lateral displacement y [mm]", pad=0.01)
        ax.set_xlabel("track lateral position, left rail [mm]")
        ax.set_ylabel("height [mm]")
        ax.set_title("contact points, left wheel on left rail (y > 0: towards this rail)")
        ax.set_aspect("equal")
        ax.set_xlim(680, 820)
        ax.set_ylim(-20, lift + 6)
        ax.legend(loc="upper right", fontsize=8)

        ax2.plot(t.y / MM, t.rolling_radius_difference() / MM, "C0")
        ax2.set_xlabel("y [mm]")
        ax2.set_ylabel("Δr = r_left − r_right [mm]")
        ax2.set_title("rolling-radius difference")
        ax2.grid(alpha=0.3)
        ok = np.isfinite(self.conicity)
        ax3.plot(AMPLITUDES_MM[ok], self.conicity[ok], "o-", color="C3")
        ax3.set_xlabel("amplitude ŷ [mm]")
        ax3.set_ylabel("tan γe")
        ax3.set_title("equivalent conicity (EN 15302 integration)")
        ax3.grid(alpha=0.3)
        if new:
            fig.suptitle(f"{t.wheel_names[0]} on {t.rail_names[0]}, gauge {wt.gauge / MM:.1f} mm, "
                         f"flange-back {wt.flange_back / MM:.0f} mm")
            fig.tight_layout()
        if path is not None:
            save_figure(fig, path, dpi=110)
        return fig
