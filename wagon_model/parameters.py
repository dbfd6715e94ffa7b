"""Parameters of the Sgnss wagon on Y25 bogies (frozen, validated dataclasses).

Provenance tags (see ``/work/shared/docs/domain-brief.md`` §0):

* **[P]** paper (Table 1 = primary springs, Table 2 = masses/inertias/track, §2.2, §4.1);
* **[L]** literature / public source named in the comment;
* **[D]** derived from [P] values;
* **[A]** assumption — a named parameter with a default, to be calibrated or replaced.

SI units throughout (m, N, kg, s, rad).  All suspension values are **per spring set** (Y25: two
nested spring sets per axlebox, 16 sets per wagon; brief §7.1/T10).

The force laws in :mod:`wagon_model.suspension` are numba functions that read plain float64
arrays; the ``to_array()`` methods below build them and the ``P_*`` / ``SB_*`` / ``CP_*`` module
constants give the index of every entry (numba treats the module-level ints as compile-time
constants).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from enum import Enum

import numpy as np

from .errors import ParameterError

__all__ = [
    "LoadState",
    "RigidBody",
    "PrimarySuspension",
    "SideBearer",
    "CentrePivot",
    "DiscreteTrack",
    "SgnssWagon",
    "GRAVITY",
    "PRIMARY_ARRAY_SIZE",
    "SIDE_BEARER_ARRAY_SIZE",
    "CENTRE_PIVOT_ARRAY_SIZE",
]

#: Standard gravity used for static loads [A: 9.81 m/s², as in the brief's §7.1 check].
GRAVITY = 9.81

# --------------------------------------------------------------------------------------------
# index layout of the numba parameter arrays
# --------------------------------------------------------------------------------------------
P_K_OUTER = 0         # outer spring vertical stiffness k_co [N/m]
P_K_INNER = 1         # inner spring vertical stiffness k_ci [N/m]
P_K_LAT_OUTER = 2     # outer spring lateral (shear) stiffness [N/m]
P_K_LAT_INNER = 3     # inner spring lateral (shear) stiffness [N/m]
P_D_ENGAGE = 4        # deflection at which the inner spring engages [m]
P_D_STOP = 5          # deflection at which the vertical bump stop engages [m]
P_K_BUMP = 6          # vertical bump-stop stiffness [N/m]
P_W_KINK = 7          # regularisation width of every force kink [m]
P_W_LAT = 8           # width of the smooth lateral-stiffness step [m]
P_LENOIR_COEF = 9     # mu_L * tan(alpha) * outer_share [-]  (friction limit / outer-spring force)
P_LENOIR_SHARE = 10   # share of the OUTER spring's force carried by the Lenoir link [-]
P_LINK_LENGTH = 11    # Lenoir link length [m]
P_K_STICK = 12        # stick stiffness of the Lenoir shoe (spring in series with the slider) [N/m]
P_LONG_CLEAR = 13     # longitudinal clearance to the bump stop [m]
P_K_LONG_BUMP = 14    # longitudinal bump-stop stiffness [N/m]
P_SHEAR_FACTOR = 15   # longitudinal / lateral spring shear stiffness ratio [-]
P_LAT_CLEAR = 16      # lateral clearance axlebox / guide to the lateral bump stop [m]
P_K_LAT_BUMP = 17     # lateral bump-stop stiffness [N/m]
P_C_SHOE = 18         # viscous damping beside the Lenoir element, vertical and lateral [N s/m]
PRIMARY_ARRAY_SIZE = 19

SB_K = 0              # side-bearer spring-pair stiffness [N/m]
SB_PRELOAD_DEFL = 1   # preload / stiffness = spring compression in the installed state [m]
SB_STOP = 2           # travel from the installed state to the bump stop [m]
SB_K_BUMP = 3         # side-bearer bump-stop stiffness [N/m]
SB_MU = 4             # friction coefficient plate / car body [-]
SB_W_KINK = 5         # regularisation width of the kinks [m]
SB_K_STICK = 6        # stick stiffness of the friction plate (spring in series with the slider) [N/m]
SIDE_BEARER_ARRAY_SIZE = 7

CP_MU_R = 0           # mu_p * r_eff [m]
CP_K_STICK = 1        # rotational stick stiffness of the pivot bowl [N m/rad]
CENTRE_PIVOT_ARRAY_SIZE = 2


# --------------------------------------------------------------------------------------------
# validation helpers
# --------------------------------------------------------------------------------------------
def _num(owner: str, name: str, value) -> float:
    fld = f"{owner}.{name}"
    if isinstance(value, bool):
        raise ParameterError(f"must be a real number, got {value!r}", fld)
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise ParameterError(f"must be a real number, got {value!r}", fld) from None
    if not math.isfinite(x):
        raise ParameterError(f"must be finite, got {value!r}", fld)
    return x


def _check(owner: str, name: str, value, lo: float | None = None, hi: float | None = None,
           lo_open: bool = True, hi_open: bool = False, unit: str = "") -> float:
    """Validate ``lo < value <= hi`` (openness per flag) and return it as float."""
    x = _num(owner, name, value)
    bad_lo = lo is not None and (x <= lo if lo_open else x < lo)
    bad_hi = hi is not None and (x >= hi if hi_open else x > hi)
    if bad_lo or bad_hi:
        lb = "(" if lo_open else "["
        rb = ")" if hi_open else "]"
        lo_s = "-inf" if lo is None else f"{lo:g}"
        hi_s = "inf" if hi is None else f"{hi:g}"
        raise ParameterError(f"must lie in {lb}{lo_s}, {hi_s}{rb} {unit}, got {x:g}".replace("  ", " "),
                             f"{owner}.{name}")
    return x


def _validate_fields(obj, specs: dict) -> None:
    """Apply ``_check`` to each field and store the float back (frozen-safe)."""
    owner = type(obj).__name__
    for name, kw in specs.items():
        object.__setattr__(obj, name, _check(owner, name, getattr(obj, name), **kw))


_POS = dict(lo=0.0)


class LoadState(str, Enum):
    """Load case of the wagon; make it explicit (brief T10: direction of the lime trains)."""

    TARE = "tare"
    LADEN = "laden"


@dataclass(frozen=True)
class RigidBody:
    """Mass [kg] and principal inertias about the body axes (x forward, y left, z up) [kg m²]."""

    mass: float
    Ixx: float
    Iyy: float
    Izz: float

    def __post_init__(self):
        _validate_fields(self, {n: _POS for n in ("mass", "Ixx", "Iyy", "Izz")})

    def inertia(self) -> np.ndarray:
        """Principal inertias as a float64 array ``[Ixx, Iyy, Izz]``."""
        return np.array([self.Ixx, self.Iyy, self.Izz], dtype=np.float64)


# --------------------------------------------------------------------------------------------
# primary suspension (one nested spring set + its share of the Lenoir damper)
# --------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class PrimarySuspension:
    """One Y25 primary spring set (outer + inner nested coil spring) and its Lenoir friction.

    Vertical deflection ``dz`` is the compression of the outer spring from its free length.
    The inner spring engages at ``dz = rest_length_outer - rest_length_inner`` (26 mm); the
    bump stop at the first coil-bind (inner: 26 + 66.6 = 92.6 mm; outer: 117.5 mm).

    Parameters (per spring set)
    ---------------------------
    k_outer : outer vertical stiffness k_co [N/m] — [P Table 1: 498 kN/m; study 298…798].
    k_inner : inner vertical stiffness k_ci [N/m]; ``None`` ⇒ ``k_total - k_outer``
        — [P Table 1: 808 kN/m; §4.1 constraint k_co + k_ci = 1306 kN/m].
    k_total : k_co + k_ci used when ``k_inner`` is None [N/m] — [P §4.1: 1306 kN/m].
    k_lat_outer, k_lat_inner : lateral (shear) stiffness of each spring [N/m] — [P Table 1: 240].
    rest_length_outer / rest_length_inner : free lengths [m] — [P Table 1: 0.260 / 0.234].
    stop_length_outer / stop_length_inner : solid (stop) lengths [m] — [P Table 1: 0.1425 / 0.1674].
    k_bump : stiffness of the vertical bump stop beyond coil bind [N/m] — [A: 20 MN/m].
    kink_width : width of the C1 regularisation of every force kink (lift-off, inner
        engagement, bump stops) [m]; the force is exact outside ±width/2 — [A: 0.5 mm].
    lateral_step_width : width of the smooth 240 → 480 kN/m lateral step, centred at the
        engagement deflection [m] — [A: 1 mm; P says "step function"].
    lenoir_mu : friction coefficient of the Lenoir friction shoe on the axlebox wear plate [-]
        — [A: 0.35; brief §7.2 dry steel/Mn-steel 0.3–0.4].
    lenoir_angle : inclination of the Lenoir link from the vertical [rad] — [A: 20°].
    lenoir_link_length : pendulum length of the link [m] — [A: 0.12 m].
    lenoir_outer_share : share of the OUTER spring's force (incl. the bump stop beyond coil bind)
        that the Lenoir link carries [-] — [D/A: 1.0. Load path: the inclined link connects the
        bogie frame and the holder of the outer spring (paper §2.2: "connects the bogie frame and
        the spring holder"; the outer spring "acts independently of the load"), so the link load is
        the outer spring's force Q_L = k_co·Δ, not a share of the spring-set force: with
        k_co + k_ci = 1306 kN/m fixed, laden Q_L goes from ≈ 16 kN (k_co = 298) to ≈ 36 kN (798)
        and with it the friction limit μ_L·tan α·Q_L and the pendulum stiffness Q_L/L (brief
        §7.2). The Italian RIV description of the Y25 ("dispositivo di smorzamento Lenoir, la cui
        forza è proporzionale al carico sulle molle") and Iwnicki et al. 2015 (VSD 53, "Dynamics
        of railway freight vehicles": load-proportional Lenoir damping) agree on the
        proportionality. Drawings of the link attachment were not found; 0.5 models one link per
        axlebox on one of its two nests, spread over the model's two spring sets].
    shoe_damping : viscous damping in parallel with the Lenoir element, vertical and lateral, per
        spring set [N s/m] — [A: 10 kN s/m, the structural damping of the shoe, link and cap path
        (≈ 12 % of critical for the 5 MN/m stick spring and a quarter wheelset); of the order of
        the paper's other damping values (Table 2: 10 kN s/m). Without it a sticking shoe is an
        undamped spring: the laden wagon's wheels bounced (≈ 30 mm lift) in 1:20 curves on the
        full line; the regularised law it replaced was a 144 kN s/m damper below 20 mm/s].
    lenoir_stick_stiffness : stiffness in series with the Lenoir slider (the shoe, link and
        spring-cap compliance seen at the wear plate), per spring set, vertical and lateral
        [N/m] — [A: 5 MN/m. The friction sticks below μ_L·tan α·Q_L, where the element is this
        spring; Iwnicki et al. 2015: "a spring in series with a slider is more realistic" than a
        velocity-regularised law, which is a viscous damper below its width and never a stiffness].
    longitudinal_clearance : free longitudinal travel to the axlebox-guide stop [m] — [A: 1 mm;
        with 5 mm the wheelsets steer almost radially (leading-axle angle of attack 0.5 mrad in
        R = 300 m), unlike the stiff-yaw Y25; with 1 mm the guides engage in curves: 2.8 mrad].
    k_long_bump : longitudinal bump-stop stiffness of the axlebox guide [N/m] — [A, calibrated:
        50 MN/m, metal-to-metal guide (steel wear plates; the range is 2 MN/m for an
        elastomer-lined stop to ≈ 50 MN/m for steel on steel, limited by the horn and axlebox
        flexibility). The one calibration reference is the paper's empty-wagon critical speed for
        S1002, 91 km/h (deceleration method). Grid, from 7 mm at 132 km/h, before the FaStrip
        correction and the shoe damping: 10 MN/m gives 70.9 km/h, 50 MN/m 84.3 km/h, 100 MN/m
        derails while hunting at 113 km/h. The final model (with both) at 50 MN/m, from 7 mm at
        110 km/h: S1002 88.9 km/h, S1002A103 87.6 km/h (paper 81).
        benchmarks/y25_study.py calibrate runs the grid].
    longitudinal_shear_factor : spring shear stiffness longitudinal / lateral [-] — [A: 1.0,
        coil springs are axisymmetric].
    lateral_clearance : free lateral travel of the axlebox in its guide (frame pedestal jaws)
        before the lateral stop, per side [m] — [A: 8 mm. The paper lists only longitudinal and
        vertical bump stops, but a Y25 axlebox guide has a lateral play of the order of ±5…10 mm
        per side, then metal-to-metal contact; 8 mm lies inside that range and above the ≈ 6 mm
        flange clearance of S1002/60E1, so the stop only acts when the frame swings beyond the
        flanging wheelset (tare hunting, body yaw), not in normal running or R ≥ 300 m curving].
    k_lat_bump : stiffness of that lateral stop per spring set [N/m] — [A: 0, i.e. the stop is
        off by default; 5 MN/m (≈ 20× the 240 kN/m spring shear) models a stiff guide stop.
        With the 1 ms step of the stability and track-shift checks the hunting wagon stays
        bounded without it; with it on, the 5 ms twist run (whose lateral travel peaks at
        7.0 mm, inside the clearance) diverged at a Newton restart once the wheelsets are
        despun each step (wagon_model.model), so it is opt-in per case
        (``[vehicle.primary] k_lat_bump``)].
    """

    k_outer: float = 498e3
    k_inner: float | None = None
    k_total: float = 1306e3
    k_lat_outer: float = 240e3
    k_lat_inner: float = 240e3
    rest_length_outer: float = 0.260
    rest_length_inner: float = 0.234
    stop_length_outer: float = 0.1425
    stop_length_inner: float = 0.1674
    k_bump: float = 20e6
    kink_width: float = 0.5e-3
    lateral_step_width: float = 1.0e-3
    lenoir_mu: float = 0.35
    lenoir_angle: float = math.radians(20.0)
    lenoir_link_length: float = 0.12
    lenoir_outer_share: float = 1.0
    lenoir_stick_stiffness: float = 5.0e6
    shoe_damping: float = 10.0e3
    longitudinal_clearance: float = 1.0e-3
    k_long_bump: float = 50e6
    longitudinal_shear_factor: float = 1.0
    lateral_clearance: float = 8.0e-3
    k_lat_bump: float = 0.0

    def __post_init__(self):
        _validate_fields(self, {
            "k_total": _POS,
            "k_lat_outer": dict(lo=0.0, lo_open=False),
            "k_lat_inner": dict(lo=0.0, lo_open=False),
            "rest_length_outer": dict(lo=0.0, hi=2.0),
            "rest_length_inner": dict(lo=0.0, hi=2.0),
            "stop_length_outer": _POS,
            "stop_length_inner": _POS,
            "k_bump": _POS,
            "kink_width": _POS,
            "lateral_step_width": _POS,
            "lenoir_mu": dict(lo=0.0, hi=1.0, lo_open=False),
            "lenoir_angle": dict(lo=0.0, hi=math.radians(80.0), lo_open=False),
            "lenoir_link_length": _POS,
            "lenoir_outer_share": dict(lo=0.0, hi=1.0, lo_open=False),
            "lenoir_stick_stiffness": _POS,
            "shoe_damping": dict(lo=0.0, lo_open=False),
            "longitudinal_clearance": dict(lo=0.0, lo_open=False),
            "k_long_bump": _POS,
            "longitudinal_shear_factor": dict(lo=0.0, lo_open=False),
            "lateral_clearance": dict(lo=0.0, lo_open=False),
            "k_lat_bump": dict(lo=0.0, lo_open=False),
        })
        owner = "PrimarySuspension"
        object.__setattr__(self, "k_outer", _check(
            owner, "k_outer", self.k_outer, 0.0, self.k_total if self.k_inner is None else None,
            hi_open=True, unit="N/m"))
        if self.k_inner is not None:
            object.__setattr__(self, "k_inner", _check(owner, "k_inner", self.k_inner, 0.0,
                                                       lo_open=False, unit="N/m"))
        if self.rest_length_inner >= self.rest_length_outer:
            raise ParameterError(
                f"must be shorter than rest_length_outer = {self.rest_length_outer:g} m "
                f"(the inner spring engages late), got {self.rest_length_inner:g} m",
                f"{owner}.rest_length_inner")
        for which in ("outer", "inner"):
            stop, rest = getattr(self, f"stop_length_{which}"), getattr(self, f"rest_length_{which}")
            if stop >= rest:
                raise ParameterError(f"must be shorter than rest_length_{which} = {rest:g} m, got {stop:g} m",
                                     f"{owner}.stop_length_{which}")
        if self.kink_width > 0.25 * self.engagement_deflection:
            raise ParameterError(
                f"must be <= engagement deflection / 4 = {0.25 * self.engagement_deflection:g} m so "
                f"the kinks stay separate, got {self.kink_width:g} m", f"{owner}.kink_width")
        if self.lateral_step_width > self.engagement_deflection:
            raise ParameterError(f"must be <= engagement deflection {self.engagement_deflection:g} m, "
                                 f"got {self.lateral_step_width:g} m", f"{owner}.lateral_step_width")
        if self.stop_deflection <= self.engagement_deflection + self.kink_width:
            raise ParameterError("stop lengths leave no travel between inner-spring engagement and "
                                 "coil bind", f"{owner}.stop_length_inner")

    # ---- derived quantities -------------------------------------------------------------
    @property
    def k_inner_resolved(self) -> float:
        """Inner stiffness actually used [N/m]: ``k_inner`` or ``k_total - k_outer`` [P §4.1]."""
        return float(self.k_total - self.k_outer) if self.k_inner is None else float(self.k_inner)

    @property
    def engagement_deflection(self) -> float:
        """Outer deflection at which the inner spring starts to carry load [m] — [D: 26 mm]."""
        return self.rest_length_outer - self.rest_length_inner

    @property
    def inner_stop_deflection(self) -> float:
        """Outer deflection at which the inner spring is solid [m] — [D: 92.6 mm]."""
        return self.engagement_deflection + self.rest_length_inner - self.stop_length_inner

    @property
    def outer_stop_deflection(self) -> float:
        """Outer deflection at which the outer spring is solid [m] — [D: 117.5 mm]."""
        return self.rest_length_outer - self.stop_length_outer

    @property
    def stop_deflection(self) -> float:
        """Deflection where the vertical bump stop starts (first coil bind) [m]."""
        return min(self.inner_stop_deflection, self.outer_stop_deflection)

    def with_k_outer(self, k_outer: float) -> "PrimarySuspension":
        """Copy with another outer stiffness and ``k_inner = k_total - k_outer`` (study design)."""
        return replace(self, k_outer=k_outer, k_inner=None)

    def to_array(self) -> np.ndarray:
        """Plain float64 array for the numba force laws (layout: ``P_*`` constants)."""
        a = np.zeros(PRIMARY_ARRAY_SIZE, dtype=np.float64)
        a[P_K_OUTER] = self.k_outer
        a[P_K_INNER] = self.k_inner_resolved
        a[P_K_LAT_OUTER] = self.k_lat_outer
        a[P_K_LAT_INNER] = self.k_lat_inner
        a[P_D_ENGAGE] = self.engagement_deflection
        a[P_D_STOP] = self.stop_deflection
        a[P_K_BUMP] = self.k_bump
        a[P_W_KINK] = self.kink_width
        a[P_W_LAT] = self.lateral_step_width
        a[P_LENOIR_COEF] = self.lenoir_mu * math.tan(self.lenoir_angle) * self.lenoir_outer_share
        a[P_LENOIR_SHARE] = self.lenoir_outer_share
        a[P_LINK_LENGTH] = self.lenoir_link_length
        a[P_K_STICK] = self.lenoir_stick_stiffness
        a[P_LONG_CLEAR] = self.longitudinal_clearance
        a[P_K_LONG_BUMP] = self.k_long_bump
        a[P_SHEAR_FACTOR] = self.longitudinal_shear_factor
        a[P_LAT_CLEAR] = self.lateral_clearance
        a[P_K_LAT_BUMP] = self.k_lat_bump
        a[P_C_SHOE] = self.shoe_damping
        return a


# --------------------------------------------------------------------------------------------
# secondary: side bearers and centre pivot
# --------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class SideBearer:
    """One elastic constant-contact side bearer (twin coil springs + friction plate).

    ``dz`` in the force law is the compression from the installed (preloaded) state.

    stiffness : summed stiffness of the spring pair [N/m] — [A: 500 kN/m; P Fig 5d unavailable].
    preload : spring force in the installed state [N] — [A: 7.5 kN].
    stop_travel : compression from the installed state to the bump stop [m] — [A: 10 mm].
    k_bump : bump-stop stiffness [N/m] — [A: 20 MN/m].
    mu : friction coefficient plate / car-body pad [-] — [A: 0.3].
    kink_width : C1 regularisation width of lift-off and bump-stop kinks [m] — [A: 0.5 mm].
    stick_stiffness : horizontal stiffness in series with the plate's slider (plate guide, pad
        and housing) [N/m] — [A: 1 MN/m; below μ·N the plate sticks and the bearer is this spring].
    half_spacing : lateral distance of each bearer from the pivot, b* [m] — [P §5.1: 0.85 m].
    """

    stiffness: float = 500e3
    preload: float = 7.5e3
    stop_travel: float = 10e-3
    k_bump: float = 20e6
    mu: float = 0.3
    kink_width: float = 0.5e-3
    stick_stiffness: float = 1.0e6
    half_spacing: float = 0.85

    def __post_init__(self):
        _validate_fields(self, {
            "stiffness": _POS, "preload": dict(lo=0.0, lo_open=False), "stop_travel": _POS,
            "k_bump": _POS, "mu": dict(lo=0.0, hi=1.0, lo_open=False), "kink_width": _POS,
            "stick_stiffness": _POS, "half_spacing": dict(lo=0.0, hi=2.0),
        })
        if self.kink_width > 0.5 * self.stop_travel:
            raise ParameterError(f"must be <= stop_travel/2 = {0.5 * self.stop_travel:g} m, "
                                 f"got {self.kink_width:g} m", "SideBearer.kink_width")

    def to_array(self) -> np.ndarray:
        """Plain float64 array for the numba law (layout: ``SB_*`` constants)."""
        a = np.zeros(SIDE_BEARER_ARRAY_SIZE, dtype=np.float64)
        a[SB_K] = self.stiffness
        a[SB_PRELOAD_DEFL] = self.preload / self.stiffness
        a[SB_STOP] = self.stop_travel
        a[SB_K_BUMP] = self.k_bump
        a[SB_MU] = self.mu
        a[SB_W_KINK] = self.kink_width
        a[SB_K_STICK] = self.stick_stiffness
        return a


@dataclass(frozen=True)
class CentrePivot:
    """Spherical centre pivot: friction moment ``|M| ≤ mu_p · Q · r_eff`` against relative rotation.

    mu : friction coefficient of the pivot bowl [-] — [A: 0.2].
    effective_radius : friction radius, 2/3 of the bowl radius for uniform pressure [m]
        — [A: 0.10 m].
    stick_stiffness : rotational stiffness in series with the bowl's slider (liner and bowl
        compliance) [N m/rad] — [A: 2 MN m/rad; below μ_p·Q·r_eff the pivot sticks].
    """

    mu: float = 0.2
    effective_radius: float = 0.10
    stick_stiffness: float = 2.0e6

    def __post_init__(self):
        _validate_fields(self, {"mu": dict(lo=0.0, hi=1.0, lo_open=False),
                                "effective_radius": dict(lo=0.0, hi=1.0),
                                "stick_stiffness": _POS})

    def to_array(self) -> np.ndarray:
        """Plain float64 array for the numba law (layout: ``CP_*`` constants)."""
        a = np.zeros(CENTRE_PIVOT_ARRAY_SIZE, dtype=np.float64)
        a[CP_MU_R] = self.mu * self.effective_radius
        a[CP_K_STICK] = self.stick_stiffness
        return a


# --------------------------------------------------------------------------------------------
# discrete track (optional)
# --------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class DiscreteTrack:
    """One 3-DOF sleeper (lateral, vertical, roll) under each wheelset [P §2.2].

    sleeper_mass : [kg] — [P Table 2: 330 kg].
    k_vertical : sleeper–ballast vertical stiffness [N/m] — [P Table 2: 150 000 kN/m].
    k_lateral : sleeper–ballast lateral stiffness [N/m] — [A: = k_vertical, the paper gives one k_t].
    damping : sleeper–ballast damping, vertical and lateral [N s/m] — [P Table 2 "contact damping
        c_c" = 10 kNs/m; A: its use as ballast damping].
    roll_inertia : sleeper roll inertia [kg m²] — [A: 330 kg · (2.6 m)²/12 ≈ 186 kg m²].
    support_half_spacing : lateral half-spacing of the rail supports used for the roll
        stiffness/damping ``k_vertical · b²`` [m] — [A: 0.75 m].
    """

    sleeper_mass: float = 330.0
    k_vertical: float = 150e6
    k_lateral: float = 150e6
    damping: float = 10e3
    roll_inertia: float = 186.0
    support_half_spacing: float = 0.75

    def __post_init__(self):
        _validate_fields(self, {n: _POS for n in ("sleeper_mass", "k_vertical", "k_lateral",
                                                   "roll_inertia", "support_half_spacing")})
        _validate_fields(self, {"damping": dict(lo=0.0, lo_open=False)})

    @property
    def roll_stiffness(self) -> float:
        """Roll stiffness ``k_vertical · b²`` [N m/rad] — [D/A]."""
        return self.k_vertical * self.support_half_spacing ** 2

    @property
    def roll_damping(self) -> float:
        """Roll damping ``damping · b²`` [N m s/rad] — [D/A]."""
        return self.damping * self.support_half_spacing ** 2


# --------------------------------------------------------------------------------------------
# wagon
# --------------------------------------------------------------------------------------------
def _laden_body() -> RigidBody:
    return RigidBody(70_000.0, 7399.0, 1_998_266.0, 2_418_154.0)   # [P Table 2]


def _tare_body() -> RigidBody:
    return RigidBody(10_600.0, 4327.0, 299_140.0, 366_177.0)       # [P Table 2]


@dataclass(frozen=True)
class SgnssWagon:
    """Sgnss container wagon on two Y25 bogies [P Table 2].

    ``load_state`` is required (brief T10: make the load case explicit).
    """

    load_state: LoadState
    car_body_laden: RigidBody = field(default_factory=_laden_body)             # [P]
    car_body_tare: RigidBody = field(default_factory=_tare_body)               # [P]
    bogie_frame: RigidBody = field(default_factory=lambda: RigidBody(1887.0, 1188.0, 1484.0, 2582.0))  # [P]
    axlebox: RigidBody = field(default_factory=lambda: RigidBody(152.0, 2.18, 7.57, 6.71))              # [P]
    wheelset: RigidBody = field(default_factory=lambda: RigidBody(1121.0, 592.9, 96.34, 592.9))         # [P]
    pivot_distance: float = 14.2           # 2a* [m] — [P]
    wheelbase: float = 1.8                 # 2a+ [m] — [P]
    wheel_diameter: float = 0.920          # [m] — [P]
    back_to_back: float = 1.360            # flange-back spacing [m] — [P]
    wheel_rail_friction: float = 0.35      # [-] — [P]
    poisson_ratio: float = 0.28            # [-] — [P]
    wheel_rail_damping: float = 10e3       # normal-contact damping c in N = N_Hertz + c·δ' [N s/m] — [A]
    secondary_damping: float = 10e3        # c_sx = c_sy = c_sz [N s/m] — [P]
    n_spring_sets: int = 16                # 2 per axlebox × 8 axleboxes — [P §2.2 / D]
    gravity: float = GRAVITY               # [m/s²] — [A]
    primary: PrimarySuspension = field(default_factory=PrimarySuspension)
    side_bearer: SideBearer = field(default_factory=SideBearer)
    centre_pivot: CentrePivot = field(default_factory=CentrePivot)
    track: DiscreteTrack | None = None     # option: discrete sleeper track [P]

    def __post_init__(self):
        try:
            object.__setattr__(self, "load_state", LoadState(self.load_state))
        except ValueError:
            raise ParameterError(f"must be 'tare' or 'laden', got {self.load_state!r}",
                                 "SgnssWagon.load_state") from None
        _validate_fields(self, {
            "pivot_distance": _POS, "wheelbase": _POS, "wheel_diameter": dict(lo=0.3, hi=1.5),
            "back_to_back": dict(lo=1.0, hi=1.5), "wheel_rail_friction": dict(lo=0.0, hi=1.0),
            "poisson_ratio": dict(lo=0.0, hi=0.5, hi_open=True),
            "secondary_damping": dict(lo=0.0, lo_open=False), "gravity": _POS,
            "wheel_rail_damping": dict(lo=0.0, lo_open=False),
        })
        if isinstance(self.n_spring_sets, bool) or not isinstance(self.n_spring_sets, int) \
                or self.n_spring_sets <= 0:
            raise ParameterError(f"must be a positive int, got {self.n_spring_sets!r}",
                                 "SgnssWagon.n_spring_sets")
        for name, typ in (("car_body_laden", RigidBody), ("car_body_tare", RigidBody),
                          ("bogie_frame", RigidBody), ("axlebox", RigidBody), ("wheelset", RigidBody),
                          ("primary", PrimarySuspension), ("side_bearer", SideBearer),
                          ("centre_pivot", CentrePivot)):
            if not isinstance(getattr(self, name), typ):
                raise ParameterError(f"must be a {typ.__name__}, got {type(getattr(self, name)).__name__}",
                                     f"SgnssWagon.{name}")
        if self.track is not None and not isinstance(self.track, DiscreteTrack):
            raise ParameterError("must be a DiscreteTrack or None", "SgnssWagon.track")

    @property
    def car_body(self) -> RigidBody:
        """Car body of the selected load state."""
        return self.car_body_laden if self.load_state is LoadState.LADEN else self.car_body_tare

    @property
    def wheel_radius(self) -> float:
        """Nominal rolling radius r0 [m]."""
        return 0.5 * self.wheel_diameter

    @property
    def sprung_mass(self) -> float:
        """Mass carried by the primary springs: car body + 2 bogie frames [kg] — [D]."""
        return self.car_body.mass + 2.0 * self.bogie_frame.mass

    @property
    def total_mass(self) -> float:
        """Wagon mass: body + 2 frames + 4 wheelsets + 8 axleboxes [kg] — [D: tare ≈ 20.07 t]."""
        return self.sprung_mass + 4.0 * self.wheelset.mass + 8.0 * self.axlebox.mass

    @property
    def spring_set_static_load(self) -> float:
        """Static vertical force on one primary spring set [N] — [D: 8.81 kN tare, 45.2 kN laden]."""
        return self.sprung_mass * self.gravity / self.n_spring_sets

    @property
    def static_wheel_load(self) -> float:
        """Static wheel force Q0 = total weight / 8 [N] — [D: ≈ 24.6 kN tare]."""
        return self.total_mass * self.gravity / 8.0

    def with_k_outer(self, k_outer: float) -> "SgnssWagon":
        """Copy with the primary outer stiffness changed and k_inner = k_total − k_outer."""
        return replace(self, primary=self.primary.with_k_outer(k_outer))

    def to_arrays(self) -> dict[str, np.ndarray]:
        """Parameter arrays of all force laws: keys ``primary``, ``side_bearer``, ``centre_pivot``."""
        return {"primary": self.primary.to_array(), "side_bearer": self.side_bearer.to_array(),
                "centre_pivot": self.centre_pivot.to_array()}
