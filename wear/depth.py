"""From one contact patch to wear depth across the wheel profile (paper Eq. 2-6, brief 5.2).

Chain, per patch (FaStrip/FASTSIM cell solution, ``contact.tangential`` grid layout: ny lateral
strips of width ``dy = 2b/ny`` centred at ``strip_y``, strip j with nx cells of length
``strip_dx[j]``):

1. wear index per cell ``I_w = |q| |s|`` (Eq. 2: local tangential traction x local micro-slip,
   zero in stick; N/mm² for the USFD law);
2. wear rate per cell ``K_w(I_w)`` (Eq. 3, :mod:`wear.laws`) [µg/(m·mm²)];
3. material per cell and passage ``K_w Δx`` with Δx in **metres** [µg/mm²], depth
   ``δ_cell = K_w Δx / ρ`` with ρ = 7850 µg/mm³ (Eq. 4; brief test vector: K_w = 55,
   Δx = 0.1 mm -> 7.0e-7 mm). In SI: ``δ_cell [m] = 1e-3 K_w Δx[m] / ρ[kg/m³]``;
   (Archard alternative: ``δ_cell = k p |s| Δx / H``);
4. strip sum ``δ_tot(y_j) = Σ_i δ_cell`` (Eq. 5): depth removed from the wheel-surface line at
   patch coordinate y_j in one passage through the contact;
5. circumferential average ``W = δ_tot v Δt / (2π R)`` (Eq. 6) with the nominal rolling radius
   R = 0.46 m: each wheel point passes the contact once per 2πR rolled;
6. mapping onto the wheel profile: the patch coordinate y lies in the contact tangent plane and
   points along the track's lateral axis (left positive), so on a **left** wheel (side +1) +y
   points to the field side (+profile y), on a **right** wheel (side -1) to the flange. The
   depth is **normal to the surface** (trap T9). Two mappings:

   * ``"arc"`` (default): patch y is arc length along the current profile from the contact point
     ``wheel_y``; strips are distributed conservatively (by overlap) onto the node cells measured
     in arc length, so ``Σ W_k Δσ_k`` equals ``Σ_j δ_j dy`` exactly (mass balance);
   * ``"tangent"``: tangent-plane projection with the recorded contact angle δ, lateral profile
     position ``wheel_y + side·y·cos δ`` (node depth = lateral-overlap average of the strips).

   Both agree to first order (``dσ = dy_profile / cos δ``, ``δ = atan(-dr')``). Treating W as
   a radial removal instead would be wrong by 1/cos δ (2.9 at 70° on the flange).

The wear area of a depth distribution is the removed cross-section ``∫ W dσ`` (arc length).
Profile node grid: 1201 nodes over y = -65 ... +60 mm (paper §3.2); node cells are bounded by the
midpoints between nodes (half cells at the two ends).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numba import njit

from railwear.contact.profiles import DEFAULT_WHEEL_GRID, WheelProfile
from railwear.wear.errors import WearError
from railwear.wear.laws import ArchardParams, UsfdParams, archard_coefficient, usfd_wear_rate

__all__ = [
    "RHO_STEEL", "NOMINAL_RADIUS", "LEFT_SIDE", "RIGHT_SIDE", "WearModel", "ProfileGrid",
    "cell_wear_depth", "strip_wear_depth", "cell_mass_rate", "circumferential_depth",
    "map_strips_to_profile", "wear_area", "patch_profile_depth", "deposit_strips_nb",
    "strip_wear_nb", "LAW_USFD", "LAW_ARCHARD", "MAPPING_ARC", "MAPPING_TANGENT",
]

RHO_STEEL = 7850.0          #: kg/m³ (= 7850 µg/mm³), wheel steel density [P]
NOMINAL_RADIUS = 0.46       #: m, nominal rolling radius of the 920 mm wheels [P Table 2]
LEFT_SIDE, RIGHT_SIDE = 1, -1
LAW_USFD, LAW_ARCHARD = 0, 1
MAPPING_ARC, MAPPING_TANGENT = 0, 1
_MAPPINGS = {"arc": MAPPING_ARC, "tangent": MAPPING_TANGENT}
_KG_PER_M2_PER_UG_PER_MM2 = 1.0e-3   # 1 µg/mm² = 1e-9 kg / 1e-6 m²


# ---------------------------------------------------------------------------------------------
# wear model (law + material)
# ---------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class WearModel:
    """Wear law and material: ``law`` "usfd" (default) or "archard", its parameters, and the
    density ``density`` [kg/m³]."""

    law: str = "usfd"
    usfd: UsfdParams = field(default_factory=UsfdParams)
    archard: ArchardParams = field(default_factory=ArchardParams)
    density: float = RHO_STEEL

    def __post_init__(self):
        if self.law not in ("usfd", "archard"):
            raise WearError("law", f"must be 'usfd' or 'archard', got {self.law!r}")
        if not (isinstance(self.density, (int, float)) and math.isfinite(self.density)
                and self.density > 0):
            raise WearError("density", f"must be a positive number of kg/m³, got {self.density!r}")

    @property
    def law_code(self) -> int:
        return LAW_USFD if self.law == "usfd" else LAW_ARCHARD

    @property
    def params_array(self) -> np.ndarray:
        return self.usfd.as_array() if self.law == "usfd" else self.archard.as_array()


def _arr(name, value, ndim=None):
    try:
        a = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise WearError(name, f"must be numeric ({exc})") from None
    if ndim is not None and a.ndim != ndim:
        raise WearError(name, f"must be {ndim}-D, got shape {a.shape}")
    if not np.all(np.isfinite(a)):
        raise WearError(name, "must be finite (NaN or inf found)")
    return a


def _positive(name, value):
    v = float(_arr(name, value, 0))
    if v <= 0.0:
        raise WearError(name, f"must be > 0, got {v!r}")
    return v


def _cells(px, py, slip_x, slip_y, pressure, strip_dx):
    px = _arr("px", px, 2)
    shape = px.shape
    out = [px]
    for name, v in (("py", py), ("slip_x", slip_x), ("slip_y", slip_y), ("pressure", pressure)):
        a = _arr(name, v, 2)
        if a.shape != shape:
            raise WearError(name, f"shape {a.shape} differs from px {shape}")
        out.append(a)
    dx = _arr("strip_dx", strip_dx, 1)
    if dx.shape[0] != shape[0]:
        raise WearError("strip_dx", f"needs one cell length per strip ({shape[0]}), got {dx.shape[0]}")
    if np.any(dx < 0.0):
        raise WearError("strip_dx", "cell lengths must be >= 0 m")
    if np.any(out[4] < 0.0):
        raise WearError("pressure", "must be >= 0 Pa")
    out.append(dx)
    return out


# ---------------------------------------------------------------------------------------------
# per-cell / per-strip (NumPy reference implementation, Eq. 2-5)
# ---------------------------------------------------------------------------------------------
def cell_wear_depth(px, py, slip_x, slip_y, pressure, strip_dx, speed: float = 1.0,
                    model: WearModel | None = None) -> np.ndarray:
    """Wear depth per cell and passage [m], shape (ny, nx) (paper Eq. 2-4).

    ``px, py`` tangential traction [Pa], ``slip_x, slip_y`` local micro-slip [-] (zero in stick),
    ``pressure`` normal pressure [Pa] (Archard only), ``strip_dx`` (ny,) cell length per strip
    [m], ``speed`` rolling speed [m/s] (Archard wear-map selection only).
    USFD: ``δ = 1e-3 K_w(I_w) Δx / ρ`` with I_w = |q||s| in N/mm², K_w in µg/(m·mm²), Δx in m,
    ρ in kg/m³. Archard: ``δ = k p |s| Δx / H``.
    """
    model = model or WearModel()
    px, py, sx, sy, pz, dx = _cells(px, py, slip_x, slip_y, pressure, strip_dx)
    dxc = dx[:, None]
    if model.law == "usfd":
        I = np.hypot(px, py) * np.hypot(sx, sy) / 1.0e6
        K = usfd_wear_rate(I, params=model.usfd)
        return _KG_PER_M2_PER_UG_PER_MM2 * K * dxc / model.density
    p = model.archard
    s = np.hypot(sx, sy)
    speed = float(_arr("speed", speed, 0))
    k = archard_coefficient(speed * s, pz, p)
    return k * pz * s * dxc / p.hardness


def strip_wear_depth(cell_depth) -> np.ndarray:
    """Strip sum (paper Eq. 5): depth removed per passage at each patch strip, Σ over the cells
    of the strip [m], shape (ny,)."""
    d = _arr("cell_depth", cell_depth, 2)
    if np.any(d < 0.0):
        raise WearError("cell_depth", "wear depths must be >= 0")
    return d.sum(axis=1)


def cell_mass_rate(cell_depth, strip_dx, dy: float, density: float = RHO_STEEL) -> float:
    """Material removed per metre rolled [kg/m] by a patch: ``Σ ρ δ_cell Δy`` -- equivalently
    ``Σ K_w ΔA`` (µg/m) for USFD. Multiply by ``v Δt`` for the mass of a time step."""
    d = _arr("cell_depth", cell_depth, 2)
    dy = _positive("dy", dy)
    _arr("strip_dx", strip_dx, 1)
    return float(density * d.sum() * dy)


def circumferential_depth(strip_depth, speed, dt, nominal_radius: float = NOMINAL_RADIUS):
    """Circumferential average of a per-passage depth over a time step (paper Eq. 6):
    ``W = δ_tot v Δt / (2π R)`` [m]; ``speed`` [m/s], ``dt`` [s], R [m] (0.46 m nominal).
    Arrays broadcast; summing over the time samples gives Eq. 6's Σ_t."""
    d = _arr("strip_depth", strip_depth)
    v = _arr("speed", speed)
    t = _arr("dt", dt)
    if np.any(d < 0):
        raise WearError("strip_depth", "must be >= 0 m")
    if np.any(v < 0):
        raise WearError("speed", "must be >= 0 m/s")
    if np.any(t < 0):
        raise WearError("dt", "must be >= 0 s")
    R = _positive("nominal_radius", nominal_radius)
    return d * v * t / (2.0 * math.pi * R)


# ---------------------------------------------------------------------------------------------
# profile node grid and mapping
# ---------------------------------------------------------------------------------------------
_GL_X = np.array([-0.8611363115940526, -0.3399810435848563, 0.3399810435848563, 0.8611363115940526])
_GL_W = np.array([0.3478548451374538, 0.6521451548625461, 0.6521451548625461, 0.3478548451374538])


@dataclass(frozen=True, eq=False)
class ProfileGrid:
    """The wear node grid of one wheel profile.

    ``y`` (n,) node positions [m] (uniform, default 1201 over -65 ... +60 mm); ``y_edges`` (n+1,)
    node-cell bounds (midpoints, clipped to the grid ends); ``sigma_edges`` (n+1,) arc length of
    the profile at those bounds [m] (from ``y_edges[0]``); ``dsigma`` (n,) arc length of each node
    cell; ``slope`` (n,) d(dr)/dy at the nodes. Build with :meth:`for_profile`.
    """

    y: np.ndarray
    y_edges: np.ndarray
    sigma_edges: np.ndarray
    dsigma: np.ndarray
    slope: np.ndarray
    profile_name: str = ""

    @staticmethod
    def for_profile(profile: WheelProfile, n: int = DEFAULT_WHEEL_GRID[0],
                    y_min: float = DEFAULT_WHEEL_GRID[1], y_max: float = DEFAULT_WHEEL_GRID[2]
                    ) -> "ProfileGrid":
        if not isinstance(profile, WheelProfile):
            raise WearError("profile", f"must be a WheelProfile, not {type(profile).__name__}")
        if not (isinstance(n, (int, np.integer)) and n >= 3):
            raise WearError("n", f"the node grid needs >= 3 nodes, got {n!r}")
        lo, hi = profile.y_range
        if not (math.isfinite(y_min) and math.isfinite(y_max) and lo - 1e-12 <= y_min < y_max <= hi + 1e-12):
            raise WearError("y_min", f"grid [{y_min * 1e3:.3f}, {y_max * 1e3:.3f}] mm must lie inside "
                                     f"the profile's [{lo * 1e3:.3f}, {hi * 1e3:.3f}] mm")
        y = np.linspace(y_min, y_max, int(n))
        edges = np.concatenate([[y_min], 0.5 * (y[1:] + y[:-1]), [y_max]])
        # arc length per edge interval, 4-point Gauss-Legendre on the spline slope
        mid = 0.5 * (edges[1:] + edges[:-1])
        half = 0.5 * (edges[1:] - edges[:-1])
        pts = mid[:, None] + half[:, None] * _GL_X[None, :]
        slope_pts = profile.slope_at(pts.ravel()).reshape(pts.shape)
        ds = half * (np.sqrt(1.0 + slope_pts ** 2) @ _GL_W)
        sigma = np.concatenate([[0.0], np.cumsum(ds)])
        arrs = [y, edges, sigma, ds, profile.slope_at(y)]
        for a in arrs:
            a.setflags(write=False)
        return ProfileGrid(*arrs, profile_name=profile.name)

    @property
    def n(self) -> int:
        return int(self.y.size)

    def sigma_at(self, y) -> np.ndarray:
        """Arc length [m] at lateral positions ``y`` [m] (linear within node cells)."""
        return np.interp(np.asarray(y, dtype=float), self.y_edges, self.sigma_edges)


@njit(cache=True)
def _interp_nb(x, xp, fp):
    n = xp.shape[0]
    if x <= xp[0]:
        return fp[0] + (x - xp[0])          # beyond the grid: unit metric (lost anyway)
    if x >= xp[n - 1]:
        return fp[n - 1] + (x - xp[n - 1])
    k = np.searchsorted(xp, x) - 1
    if k < 0:
        k = 0
    t = (x - xp[k]) / (xp[k + 1] - xp[k])
    return fp[k] + t * (fp[k + 1] - fp[k])


@njit(cache=True)
def deposit_strips_nb(strip_y, dy, strip_depth, centre, scale, side, edges, out):
    """Distribute strip depths onto node cells by overlap (compiled, conservative).

    Strip j covers ``centre + side·scale·(strip_y[j] ± dy/2)`` in the coordinate of ``edges``
    (n+1 increasing node-cell bounds: arc length for the "arc" mapping with scale 1, lateral y
    for "tangent" with scale cos δ). Adds ``δ_j · overlap / cell width`` to ``out[k]`` (n,).
    Returns the area [m²] (normal depth x arc length) that fell outside the grid.
    """
    n = out.shape[0]
    lost = 0.0
    for j in range(strip_y.shape[0]):
        d = strip_depth[j]
        if d == 0.0:
            continue
        e0 = centre + side * scale * (strip_y[j] - 0.5 * dy)
        e1 = centre + side * scale * (strip_y[j] + 0.5 * dy)
        if e0 > e1:
            e0, e1 = e1, e0
        width = e1 - e0
        k = np.searchsorted(edges, e0, side="right") - 1
        if k < 0:
            k = 0
        covered = 0.0
        while k < n and edges[k] < e1:
            lo = e0 if e0 > edges[k] else edges[k]
            hi = e1 if e1 < edges[k + 1] else edges[k + 1]
            ov = hi - lo
            if ov > 0.0:
                out[k] += d * ov / (edges[k + 1] - edges[k])
                covered += ov
            k += 1
        if width > 0.0 and covered < width:
            lost += d * dy * (width - covered) / width
    return lost


@njit(cache=True)
def strip_wear_nb(px, py, slip_x, slip_y, pressure, strip_dx, dy, speed, law_code, prm, density,
                  strip_depth):
    """Per-strip wear depth per passage [m] into ``strip_depth`` (ny,) (Eq. 2-5, compiled) and
    return the mass removed per metre rolled [kg/m] (``Σ ρ δ_cell dy``)."""
    ny, nx = px.shape
    mass = 0.0
    for j in range(ny):
        dxj = strip_dx[j]
        acc = 0.0
        for i in range(nx):
            sx = slip_x[j, i]
            sy = slip_y[j, i]
            if sx == 0.0 and sy == 0.0:
                continue
            s = math.sqrt(sx * sx + sy * sy)
            if law_code == LAW_USFD:
                qx = px[j, i]
                qy = py[j, i]
                I = math.sqrt(qx * qx + qy * qy) * s * 1.0e-6
                if I < prm[1]:
                    kw = prm[0] * I
                elif I <= prm[3]:
                    kw = prm[2]
                else:
                    kw = prm[4] * I - prm[5]
                    if prm[6] != 0.0 and kw < prm[2]:
                        kw = prm[2]
                    if kw < 0.0:
                        kw = 0.0
                acc += kw                       # µg/(m·mm²); x dx below
            else:
                pz = pressure[j, i]
                vs = speed * s
                if pz > prm[6] * prm[7]:
                    k = prm[5]
                elif vs < prm[0]:
                    k = prm[2]
                elif vs <= prm[1]:
                    k = prm[3]
                else:
                    k = prm[4]
                acc += k * pz * s / prm[7]      # depth per metre of cell length
        if law_code == LAW_USFD:
            dj = 1.0e-3 * acc * dxj / density
        else:
            dj = acc * dxj
        strip_depth[j] = dj
        mass += density * dj * dy
    return mass


def _mapping_code(mapping: str) -> int:
    if mapping not in _MAPPINGS:
        raise WearError("mapping", f"must be one of {sorted(_MAPPINGS)}, got {mapping!r}")
    return _MAPPINGS[mapping]


def _side(side) -> int:
    if side not in (LEFT_SIDE, RIGHT_SIDE):
        raise WearError("side", f"must be +1 (left wheel) or -1 (right wheel), got {side!r}")
    return int(side)


def map_strips_to_profile(strip_y, dy, strip_depth, wheel_y, contact_angle, side, grid: ProfileGrid,
                          mapping: str = "arc") -> tuple[np.ndarray, float]:
    """Map strip depths of one patch onto the profile nodes (normal depth, conservative).

    ``strip_y`` (ny,) patch strip centres [m] (track-lateral direction in the contact plane),
    ``dy`` strip width [m], ``strip_depth`` (ny,) depth [m]; ``wheel_y`` contact point on the
    profile [m]; ``contact_angle`` δ [rad] (used by the "tangent" mapping); ``side`` +1 left
    wheel / -1 right wheel; ``grid`` the wheel's :class:`ProfileGrid`. Returns (depth per node
    (n,) [m], area that fell outside the grid [m²]).
    """
    if not isinstance(grid, ProfileGrid):
        raise WearError("grid", f"must be a ProfileGrid, not {type(grid).__name__}")
    sy = _arr("strip_y", strip_y, 1)
    sd = _arr("strip_depth", strip_depth, 1)
    if sd.shape != sy.shape:
        raise WearError("strip_depth", f"shape {sd.shape} differs from strip_y {sy.shape}")
    if np.any(sd < 0.0):
        raise WearError("strip_depth", "must be >= 0 m")
    dy = _positive("dy", dy)
    yc = float(_arr("wheel_y", wheel_y, 0))
    delta = float(_arr("contact_angle", contact_angle, 0))
    if abs(delta) >= 0.5 * math.pi:
        raise WearError("contact_angle", f"|δ| must be < 90°, got {math.degrees(delta):.2f}°")
    side = _side(side)
    out = np.zeros(grid.n)
    if _mapping_code(mapping) == MAPPING_ARC:
        centre = float(grid.sigma_at(yc))
        lost = deposit_strips_nb(sy, dy, sd, centre, 1.0, side, grid.sigma_edges, out)
    else:
        lost = deposit_strips_nb(sy, dy, sd, yc, math.cos(delta), side, grid.y_edges, out)
    return out, float(lost)


def wear_area(depth, grid: ProfileGrid) -> np.ndarray:
    """Removed cross-section ``∫ W dσ`` [m²] of node depths ``depth`` (..., n) [m] normal to the
    surface, integrated over the profile arc length."""
    d = _arr("depth", depth)
    if d.shape[-1] != grid.n:
        raise WearError("depth", f"last axis must have {grid.n} nodes, got {d.shape[-1]}")
    return d @ grid.dsigma


def patch_profile_depth(patch, grid: ProfileGrid, wheel_y: float, contact_angle: float, side: int,
                        speed: float, dt: float, model: WearModel | None = None,
                        nominal_radius: float = NOMINAL_RADIUS, mapping: str = "arc"):
    """Whole chain for one solved patch (a ``contact.tangential.PatchResult``) and one time step:
    Eq. 2-6 and the profile mapping. Returns (node depth (n,) [m], mass removed in the step [kg],
    area outside the grid [m²]). NumPy reference path (the batched kernel is in
    :mod:`wear.accumulate`)."""
    model = model or WearModel()
    cd = cell_wear_depth(patch.px, patch.py, patch.slip_x, patch.slip_y, patch.pressure, patch.dx,
                         speed, model)
    sd = strip_wear_depth(cd)
    w = circumferential_depth(sd, speed, dt, nominal_radius)
    depth, lost = map_strips_to_profile(patch.y, patch.dy, w, wheel_y, contact_angle, side, grid,
                                        mapping)
    mass = cell_mass_rate(cd, patch.dx, patch.dy, model.density) * speed * dt
    return depth, mass, lost
