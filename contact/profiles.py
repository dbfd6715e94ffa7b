"""Wheel and rail profiles: S1002 (EN 13715) and its scaled family S1002A*xxx*, rail 60E1 (UIC60).

Coordinates (docs/architecture.md, SI: metres):

* Wheel: lateral ``y`` from the nominal rolling-circle point (70 mm from the flange back),
  positive towards the field side, so the flange lies at negative ``y``; ``dr(y) = r(y) - r0`` the
  radius offset (large and positive on the flange).
* Rail: lateral ``y`` positive towards the field side, ``z`` the head height (upwards; top of rail
  near 0, downwards negative). A rail profile carries its inclination (``inclination_rad``): the
  points are already rotated so that the running surface falls towards the track centre.

Profiles are immutable value objects holding sampled points plus a cubic interpolant. A worn
profile is just another :class:`WheelProfile`, so the contact-geometry tables can be rebuilt from it.
"""
from __future__ import annotations

import math
import re
from dataclasses import dataclass, field

import numpy as np
from scipy.interpolate import CubicSpline

from railwear.contact.errors import ProfileError

MM = 1e-3  #: metres per millimetre

#: default wheel-profile grid of the wear model (paper §3.2): 1201 nodes over y = -65 ... +60 mm
DEFAULT_WHEEL_GRID = (1201, -0.065, 0.060)

# --------------------------------------------------------------------------------------------
# S1002 analytic definition (EN 13715; section coefficients as in domain brief §1.1).
# s [mm] from the tread datum, negative towards the flange; F(s) [mm] radius increase.
# --------------------------------------------------------------------------------------------
_A = dict(AA=1.364323640, BA=0.066666667)
_B = dict(BB=3.358537058e-2, CB=1.565681624e-3, DB=2.810427944e-5, EB=5.844240864e-8,
          FB=1.562379023e-8, GB=5.309217349e-15, HB=5.957839843e-12, IB=2.646656573e-13)
_C = (4.320221063e3, 1.038384026e3, 1.065501873e2, 6.051367875, 2.054332446e-1,
      4.169739389e-3, 4.687195829e-5, 2.252755540e-7)
_D = dict(AD=16.446, BD=13.0, CD=26.210665)
_E = dict(AE=93.576667419, BE=2.747477419)
_F = dict(AF=8.834924130, BF=20.0, CF=58.558326413)
_G = dict(AG=16.0, BG=12.0, CG=55.0)
_H = dict(AH=9.519259302, BH=20.5, CH=49.5)
#: section boundaries [mm] from the flange back to the field side: H | G | F | E | D | C | B | A
S1002_BREAKS_MM = (-70.0, -62.764705882, -49.662510381, -39.764473993, -38.426669071,
                   -35.0, -26.0, 32.15796, 60.0)
S1002_FLANGE_BACK_MM = -70.0


def s1002_radius_offset_mm(s_mm) -> np.ndarray:
    """S1002 radius increase F(s) [mm] at lateral positions ``s_mm`` [mm] (EN 13715 sections A-H).

    ``s`` is measured from the tread datum, negative towards the flange, valid on [-70, 60] mm.
    """
    s = np.asarray(s_mm, dtype=float)
    if np.any(~np.isfinite(s)) or np.any(s < -70.0 - 1e-9) or np.any(s > 60.0 + 1e-9):
        raise ProfileError("S1002 is defined on s = -70 ... +60 mm only")
    s = np.clip(s, -70.0, 60.0)
    b = S1002_BREAKS_MM
    out = np.empty_like(s)
    # A: straight field-side slope
    m = s >= b[7]
    out[m] = _A["AA"] - _A["BA"] * s[m]
    # B: tread polynomial
    m = (s >= b[6]) & (s < b[7])
    x = s[m]
    c = _B
    out[m] = (-c["BB"] * x + c["CB"] * x**2 - c["DB"] * x**3 + c["EB"] * x**4 - c["FB"] * x**5
              + c["GB"] * x**6 - c["HB"] * x**7 + c["IB"] * x**8)
    # C: flange root polynomial
    m = (s >= b[5]) & (s < b[6])
    x = s[m]
    out[m] = -sum(coef * x**k for k, coef in enumerate(_C))
    # D: concave R13 arc
    m = (s >= b[4]) & (s < b[5])
    out[m] = _D["AD"] - np.sqrt(np.maximum(_D["BD"] ** 2 - (s[m] + _D["CD"]) ** 2, 0.0))
    # E: straight flange flank (70 deg)
    m = (s >= b[3]) & (s < b[4])
    out[m] = -_E["AE"] - _E["BE"] * s[m]
    # F: convex R20 arc
    m = (s >= b[2]) & (s < b[3])
    out[m] = _F["AF"] + np.sqrt(np.maximum(_F["BF"] ** 2 - (s[m] + _F["CF"]) ** 2, 0.0))
    # G: flange tip R12
    m = (s >= b[1]) & (s < b[2])
    out[m] = _G["AG"] + np.sqrt(np.maximum(_G["BG"] ** 2 - (s[m] + _G["CG"]) ** 2, 0.0))
    # H: flange back R20.5
    m = s < b[1]
    out[m] = _H["AH"] + np.sqrt(np.maximum(_H["BH"] ** 2 - (s[m] + _H["CH"]) ** 2, 0.0))
    return out


def _s1002_sample_mm(spacing_mm: float) -> np.ndarray:
    """Sample positions [mm] over [-70, 60] with every section boundary included."""
    pts = [np.array(S1002_BREAKS_MM + (-55.0,))]  # joints and the flange tip
    for lo, hi in zip(S1002_BREAKS_MM[:-1], S1002_BREAKS_MM[1:]):
        n = max(int(math.ceil((hi - lo) / spacing_mm)), 1)
        pts.append(np.linspace(lo, hi, n + 1))
    s = np.unique(np.round(np.concatenate(pts), 12))
    return s


# --------------------------------------------------------------------------------------------
# Profile value objects
# --------------------------------------------------------------------------------------------
def _check_points(y: np.ndarray, z: np.ndarray, what: str, source: str | None):
    if y.ndim != 1 or z.ndim != 1 or y.shape != z.shape:
        raise ProfileError(f"{what}: y and z must be 1-D arrays of equal length", source)
    if y.size < 10:
        raise ProfileError(f"{what}: {y.size} points, at least 10 are needed", source)
    if not (np.all(np.isfinite(y)) and np.all(np.isfinite(z))):
        raise ProfileError(f"{what}: non-finite (NaN/inf) coordinates", source)
    if np.any(np.diff(y) <= 0.0):
        i = int(np.argmax(np.diff(y) <= 0.0))
        raise ProfileError(f"{what}: y is not strictly increasing at point {i + 1} "
                           f"(y = {y[i] / MM:.4f} mm, next {y[i + 1] / MM:.4f} mm)", source)


@dataclass(frozen=True, eq=False)
class WheelProfile:
    """A wheel profile: radius offset ``dr`` [m] against lateral position ``y`` [m].

    ``y`` is strictly increasing, from the flange back side (negative) to the field side. The
    profile is for a *right-hand* wheel orientation in the sense of the architecture (field side
    positive); the left wheel is its mirror image and uses the same object.
    """

    y: np.ndarray
    dr: np.ndarray
    name: str = "wheel"
    source: str | None = None
    _spline: CubicSpline = field(init=False, repr=False)

    def __post_init__(self):
        y = np.ascontiguousarray(self.y, dtype=float)
        dr = np.ascontiguousarray(self.dr, dtype=float)
        _check_points(y, dr, f"wheel profile '{self.name}'", self.source)
        y.setflags(write=False)
        dr.setflags(write=False)
        object.__setattr__(self, "y", y)
        object.__setattr__(self, "dr", dr)
        object.__setattr__(self, "_spline", CubicSpline(y, dr, bc_type="natural"))

    # -- evaluation -------------------------------------------------------------------------
    @property
    def y_range(self) -> tuple[float, float]:
        return float(self.y[0]), float(self.y[-1])

    def dr_at(self, y) -> np.ndarray:
        """Radius offset dr [m] at lateral positions ``y`` [m] (cubic interpolation)."""
        return self._spline(np.asarray(y, dtype=float))

    def slope_at(self, y) -> np.ndarray:
        """d(dr)/dy [-] at ``y`` [m]."""
        return self._spline(np.asarray(y, dtype=float), 1)

    def curvature_at(self, y) -> np.ndarray:
        """Signed curvature of the radius-offset curve, ``dr'' / (1 + dr'^2)^1.5`` [1/m].

        Positive where ``dr`` is convex in ``y`` (the wheel surface is then *concave* seen from the
        rail, e.g. the S1002 flange-root throat); the convex-towards-the-rail curvature used by
        Hertz is the negative of this value.
        """
        y = np.asarray(y, dtype=float)
        d1 = self._spline(y, 1)
        d2 = self._spline(y, 2)
        return d2 / (1.0 + d1 * d1) ** 1.5

    def resample(self, n: int = DEFAULT_WHEEL_GRID[0], y_min: float = DEFAULT_WHEEL_GRID[1],
                 y_max: float = DEFAULT_WHEEL_GRID[2], name: str | None = None) -> "WheelProfile":
        """The same profile sampled at ``n`` equidistant nodes over [y_min, y_max] [m]."""
        if n < 10:
            raise ProfileError(f"resample: n = {n}, at least 10 nodes are needed")
        lo, hi = self.y_range
        if not (lo - 1e-12 <= y_min < y_max <= hi + 1e-12):
            raise ProfileError(f"resample: range [{y_min / MM:.3f}, {y_max / MM:.3f}] mm is outside "
                               f"the profile's [{lo / MM:.3f}, {hi / MM:.3f}] mm")
        y = np.linspace(y_min, y_max, n)
        return WheelProfile(y, self.dr_at(y), name or self.name, self.source)

    def scaled(self, a: float) -> "WheelProfile":
        """Radius offset multiplied by ``a`` about the tread datum (paper §4.1): ``dr_a = a·dr``."""
        return WheelProfile(self.y.copy(), a * self.dr, f"{self.name}*{a:g}", self.source)

    # -- EN 13715 style measures used for sanity checks -------------------------------------------
    def flange_height(self) -> float:
        """Radial height of the flange tip above the rolling circle, max(dr) [m]."""
        return float(np.max(self.dr))


@dataclass(frozen=True, eq=False)
class RailProfile:
    """A rail-head profile: height ``z`` [m] (up) against lateral position ``y`` [m] (field side +).

    ``inclination_rad`` records the rail inclination built into the points (0 for an upright
    rail, atan(1/40) for 1:40). ``y`` is strictly increasing from the gauge side to the field side.
    """

    y: np.ndarray
    z: np.ndarray
    name: str = "rail"
    inclination_rad: float = 0.0
    source: str | None = None
    note: str = ""
    _spline: CubicSpline = field(init=False, repr=False)

    def __post_init__(self):
        y = np.ascontiguousarray(self.y, dtype=float)
        z = np.ascontiguousarray(self.z, dtype=float)
        _check_points(y, z, f"rail profile '{self.name}'", self.source)
        y.setflags(write=False)
        z.setflags(write=False)
        object.__setattr__(self, "y", y)
        object.__setattr__(self, "z", z)
        object.__setattr__(self, "_spline", CubicSpline(y, z, bc_type="natural"))

    @property
    def y_range(self) -> tuple[float, float]:
        return float(self.y[0]), float(self.y[-1])

    def z_at(self, y) -> np.ndarray:
        return self._spline(np.asarray(y, dtype=float))

    def slope_at(self, y) -> np.ndarray:
        return self._spline(np.asarray(y, dtype=float), 1)

    def curvature_at(self, y) -> np.ndarray:
        """Curvature of the head, convex (crown) positive: ``-z'' / (1 + z'^2)^1.5`` [1/m]."""
        y = np.asarray(y, dtype=float)
        d1 = self._spline(y, 1)
        d2 = self._spline(y, 2)
        return -d2 / (1.0 + d1 * d1) ** 1.5


# --------------------------------------------------------------------------------------------
# Named profiles
# --------------------------------------------------------------------------------------------
A_MIN, A_MAX = 0.90, 1.10
_SCALED_NAME = re.compile(r"^S1002A(\d{3})$", re.IGNORECASE)


def s1002(spacing: float = 0.1 * MM, y_min: float = -0.070, y_max: float = 0.060) -> WheelProfile:
    """S1002 wheel (EN 13715, flange height 28 mm, flange thickness 32.5 mm, 6.7 % slope).

    Sampled from the analytic sections every ``spacing`` [m] (section joints included) over
    [y_min, y_max] ⊂ [-70, 60] mm.
    """
    return s1002_scaled(1.0, spacing, y_min, y_max)


def s1002_scaled(a: float, spacing: float = 0.1 * MM, y_min: float = -0.070,
                 y_max: float = 0.060) -> WheelProfile:
    """Scaled S1002 of the paper (§4.1): ``dr_a(y) = a·dr_S1002(y)`` about the tread datum.

    ``a`` must lie in [0.90, 1.10]; the profile is named ``S1002A103`` for a = 1.03.
    """
    if not isinstance(a, (int, float)) or not math.isfinite(a) or not (A_MIN - 1e-12 <= a <= A_MAX + 1e-12):
        raise ProfileError(f"profile factor a = {a!r} is outside [{A_MIN:.2f}, {A_MAX:.2f}]")
    if not (spacing > 0):
        raise ProfileError(f"spacing = {spacing!r} must be positive")
    if not (-0.070 - 1e-12 <= y_min < y_max <= 0.060 + 1e-12):
        raise ProfileError("S1002 is defined on y = -70 ... +60 mm only")
    s = _s1002_sample_mm(spacing / MM)
    s = s[(s >= y_min / MM - 1e-9) & (s <= y_max / MM + 1e-9)]
    name = "S1002" if abs(a - 1.0) < 1e-12 else f"S1002A{round(a * 100):03d}"
    return WheelProfile(s * MM, a * s1002_radius_offset_mm(s) * MM, name)


def parse_wheel_name(name: str) -> float:
    """Profile factor ``a`` of a wheel name: 'S1002' → 1.0, 'S1002A103' → 1.03."""
    key = name.strip().upper()
    if key == "S1002":
        return 1.0
    m = _SCALED_NAME.match(key)
    if not m:
        raise ProfileError(f"unknown wheel profile name '{name}' (known: S1002, S1002Axxx with "
                           f"xxx = 100·a, a in [{A_MIN:.2f}, {A_MAX:.2f}])")
    a = int(m.group(1)) / 100.0
    if not (A_MIN - 1e-12 <= a <= A_MAX + 1e-12):
        raise ProfileError(f"wheel profile '{name}': factor a = {a:.2f} is outside "
                           f"[{A_MIN:.2f}, {A_MAX:.2f}]")
    return a


def wheel_by_name(name: str, spacing: float = 0.1 * MM) -> WheelProfile:
    """A named wheel profile: 'S1002' or a scaled 'S1002Axxx'."""
    return s1002_scaled(parse_wheel_name(name), spacing)


# -- rail 60E1 ---------------------------------------------------------------------------------
#: 60E1 head geometry (un-canted, mm; domain brief §1.2, derived from the MBench UIC60 file)
R60E1 = dict(R_crown=300.0, a_crown=10.5, R_mid=80.0, c_mid=(7.7, 80.1347), a_mid=25.988,
             R_corner=13.0, c_corner=(23.0162, 14.9089), a_corner=36.0, flank_a0=35.287,
             flank_slope=1.0 / 20.0, z_end=38.5)


def _rail_60e1_depth_mm(a_abs: np.ndarray) -> np.ndarray:
    """Depth below the crown top [mm] of the un-canted 60E1 head at |lateral| = a_abs [mm]."""
    g = R60E1
    a = np.asarray(a_abs, dtype=float)
    out = np.empty_like(a)
    m = a <= g["a_crown"]
    out[m] = g["R_crown"] - np.sqrt(g["R_crown"] ** 2 - a[m] ** 2)
    m = (a > g["a_crown"]) & (a <= g["a_mid"])
    ca, cz = g["c_mid"]
    out[m] = cz - np.sqrt(g["R_mid"] ** 2 - (a[m] - ca) ** 2)
    m = (a > g["a_mid"]) & (a <= g["a_corner"])
    ca, cz = g["c_corner"]
    out[m] = cz - np.sqrt(np.maximum(g["R_corner"] ** 2 - (a[m] - ca) ** 2, 0.0))
    m = a > g["a_corner"]
    out[m] = (a[m] - g["flank_a0"]) / g["flank_slope"]
    return out


def _rail_60e1_upright_mm(spacing_mm: float) -> tuple[np.ndarray, np.ndarray]:
    """Upright 60E1 head as a closed-form curve: (a [mm] lateral from the head centre, z [mm] up).

    The flank is sampled by depth (it is steep), the rest by lateral position.
    """
    g = R60E1
    a_top = np.arange(0.0, g["a_corner"], spacing_mm)
    a_top = np.unique(np.concatenate([a_top, [g["a_crown"], g["a_mid"], g["a_corner"]]]))
    z_top = -_rail_60e1_depth_mm(a_top)
    z0 = _rail_60e1_depth_mm(np.array([g["a_corner"]]))[0]
    depth = np.arange(z0, g["z_end"] + 1e-9, spacing_mm)[1:]
    a_fl = g["flank_a0"] + g["flank_slope"] * depth
    a_half = np.concatenate([a_top, a_fl])
    z_half = np.concatenate([z_top, -depth])
    a = np.concatenate([-a_half[:0:-1], a_half])
    z = np.concatenate([z_half[:0:-1], z_half])
    return a, z


def parse_inclination(value) -> float:
    """Rail inclination as an angle [rad] from '1/40', '1:40', 'inf', '1:inf', 40 or 0.025.

    A bare number n ≥ 1 means 1:n; a number below 1 is the tangent itself.
    """
    if isinstance(value, str):
        text = value.strip().lower().replace(" ", "")
        if text in ("inf", "1/inf", "1:inf", "0", "none", "1:∞", "1/∞"):
            return 0.0
        m = re.fullmatch(r"1[:/]([0-9.]+)", text)
        try:
            n = float(m.group(1)) if m else float(text)
        except ValueError:
            raise ProfileError(f"rail inclination '{value}' is not of the form 1/40, 1:20 or inf") from None
        if m:
            if n <= 0:
                raise ProfileError(f"rail inclination '{value}': 1:n needs n > 0")
            return math.atan(1.0 / n)
        value = n
    v = float(value)
    if not math.isfinite(v):
        return 0.0
    if v < 0:
        raise ProfileError(f"rail inclination {value!r} must not be negative")
    t = 1.0 / v if v >= 1.0 else v
    if t > 0.2:
        raise ProfileError(f"rail inclination {value!r} is steeper than 1:5")
    return math.atan(t)


def rail_60e1(inclination="1/40", spacing: float = 0.05 * MM) -> RailProfile:
    """Rail 60E1 (UIC60) head from its arcs (R300, R80, R13, 1:20 flank; brief §1.2).

    The head is rotated by the rail inclination so that the running surface falls towards the
    track centre (the crown's highest point moves towards the field side, trap T1) and shifted so
    that its highest point is at (0, 0). A right rail, field side at positive ``y``.
    """
    delta = parse_inclination(inclination)
    a, z = _rail_60e1_upright_mm(spacing / MM)
    c, s = math.cos(delta), math.sin(delta)
    # counter-clockwise rotation in (y, z): the field side (+y) rises, the gauge side falls
    y_r = a * c - z * s
    z_r = a * s + z * c
    i_top = int(np.argmax(z_r))
    # keep the envelope visible from above: at steep inclinations (1:20 makes the gauge flank
    # vertical) flank points hidden under the head are dropped, and so are points less than
    # 1e-3 of the point spacing beside the last kept one (a near-vertical pair made the
    # profile's cubic spline overshoot by ~2 mm at the 1:20 gauge corner; the 1:40 flank
    # steps 0.025 of the spacing)
    min_step = 1e-3 * spacing / MM
    keep = np.zeros(y_r.size, dtype=bool)
    keep[i_top] = True
    lo = hi = y_r[i_top]
    for i in range(i_top - 1, -1, -1):
        if y_r[i] < lo - min_step:
            keep[i], lo = True, y_r[i]
    for i in range(i_top + 1, y_r.size):
        if y_r[i] > hi + min_step:
            keep[i], hi = True, y_r[i]
    y_r, z_r = y_r[keep], z_r[keep]
    i_top = int(np.argmax(z_r))
    y_r = y_r - y_r[i_top]
    z_r = z_r - z_r[i_top]
    label = "1:inf" if delta == 0 else f"1:{1.0 / math.tan(delta):g}"
    return RailProfile(y_r * MM, z_r * MM, f"60E1 {label}", delta)


def rail_by_name(name: str, inclination="1/40") -> RailProfile:
    """A named rail: '60E1' / 'UIC60', or '60E2' (60E1 head geometry is used, see the note)."""
    key = name.strip().upper().replace(" ", "").replace("-", "")
    if key in ("60E1", "UIC60", "UIC60E1"):
        return rail_60e1(inclination)
    if key in ("60E2", "UIC60E2"):
        base = rail_60e1(inclination)
        return RailProfile(base.y.copy(), base.z.copy(), base.name.replace("60E1", "60E2(=60E1 geometry)"),
                           base.inclination_rad,
                           note="60E2 head geometry is not in the reference material: 60E1 geometry "
                                "is used. Give the measured 60E2 head with --rail-file to use it.")
    raise ProfileError(f"unknown rail profile name '{name}' (known: 60E1, UIC60, 60E2)")


def incline(rail: RailProfile, angle: float) -> RailProfile:
    """Rotate a rail profile by a further inclination ``angle`` [rad] (running surface falling
    towards the track centre) and move its highest point back to (0, 0)."""
    if angle == 0.0:
        return rail
    c, s = math.cos(angle), math.sin(angle)
    y = rail.y * c - rail.z * s
    z = rail.y * s + rail.z * c
    if np.any(np.diff(y) <= 0):
        raise ProfileError(f"inclining '{rail.name}' by {angle:.4f} rad makes its flank overhang", rail.source)
    i = int(np.argmax(z))
    return RailProfile(y - y[i], z - z[i], f"{rail.name} +1:{1 / math.tan(angle):g}",
                       rail.inclination_rad + angle, rail.source, rail.note)
