"""Wear-rate laws: USFD (paper Eq. 3) and a local Archard law with a Jendel-type wear map.

USFD (University of Sheffield; Lewis & Olofsson 2004 regimes, Braghin et al. 2006 coefficients for
R8T wheel vs UIC60 900A rail; paper Eq. 2-3, domain brief 5.1). The law is defined in its own
units, so the functions here take the wear index in N/mm² and return the wear rate in
µg/(m·mm²) (mass per metre rolled per mm² of contact); the names carry the unit suffix:

    I_w = |q| |s|                       [N/mm²]   (Eq. 2; q tangential traction, s micro-slip)
    K_w = 5.3 I_w                       I_w < 10.4            (mild)
    K_w = 55.0                          10.4 <= I_w <= 77.2   (severe)
    K_w = 61.9 I_w - 4778.7             I_w > 77.2            (catastrophic)

As published the catastrophic line is discontinuous at 77.2 (it gives -0.02 there and only reaches
55 at I_w = 78.09). ``variant="published"`` reproduces that (clipped at 0: never negative);
``variant="continuous"`` uses ``max(55, 61.9 I_w - 4778.7)`` above 77.2.

Archard (paper 1.3.1, brief 5.3): local depth per cell passage ``dz = k p |s| dx / H`` with the
dimensionless wear coefficient ``k`` from a wear map over sliding velocity ``v_s = V |s|`` and
contact pressure ``p`` (Jendel 2002). The map values are recollections **[A]**; every number is a
field of :class:`ArchardParams`.

Scalar versions for compiled code: :func:`usfd_rate_nb`, :func:`archard_k_nb`. Their parameter
vectors come from :meth:`UsfdParams.as_array` / :meth:`ArchardParams.as_array`.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, fields

import numpy as np
from numba import njit

from railwear.wear.errors import WearError

__all__ = [
    "UsfdParams", "ArchardParams", "usfd_wear_rate", "usfd_rate_nb", "wear_index_N_per_mm2",
    "archard_coefficient", "archard_wear", "archard_k_nb", "USFD_VARIANTS",
]

USFD_VARIANTS = ("published", "continuous")
PA_PER_N_PER_MM2 = 1.0e6


def _finite_array(name: str, value) -> np.ndarray:
    try:
        arr = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise WearError(name, f"must be numeric ({exc})") from None
    if not np.all(np.isfinite(arr)):
        raise WearError(name, "must be finite (NaN or inf found)")
    return arr


def _check_params(obj) -> None:
    for f in fields(obj):
        v = getattr(obj, f.name)
        if isinstance(v, bool) or isinstance(v, str):
            continue
        if not (isinstance(v, (int, float)) and math.isfinite(v)):
            raise WearError(f.name, f"must be a finite number (got {v!r})")


# ---------------------------------------------------------------------------------------------
# USFD
# ---------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class UsfdParams:
    """USFD wear-function coefficients (paper Eq. 3; Braghin et al. 2006, R8T vs UIC60 900A).

    Units: thresholds in N/mm², rates in µg/(m·mm²), slopes in µg/(m·mm²) per N/mm².
    ``variant``: "published" (discontinuous at ``t_severe_max``) or "continuous"
    (``max(severe, cat_slope I - cat_offset)`` above it).
    """

    mild_slope: float = 5.3
    t_mild_max: float = 10.4
    severe: float = 55.0
    t_severe_max: float = 77.2
    cat_slope: float = 61.9
    cat_offset: float = 4778.7
    variant: str = "published"

    def __post_init__(self):
        _check_params(self)
        if self.variant not in USFD_VARIANTS:
            raise WearError("variant", f"must be one of {USFD_VARIANTS}, got {self.variant!r}")
        if not (0.0 < self.t_mild_max <= self.t_severe_max):
            raise WearError("t_mild_max", "thresholds must satisfy 0 < t_mild_max <= t_severe_max")
        for name in ("mild_slope", "severe", "cat_slope"):
            if getattr(self, name) < 0.0:
                raise WearError(name, "must be >= 0")

    def as_array(self) -> np.ndarray:
        """Parameter vector for :func:`usfd_rate_nb`."""
        return np.array([self.mild_slope, self.t_mild_max, self.severe, self.t_severe_max,
                         self.cat_slope, self.cat_offset,
                         1.0 if self.variant == "continuous" else 0.0])


@njit(cache=True)
def usfd_rate_nb(I_w_N_per_mm2, prm):
    """USFD wear rate K_w [µg/(m·mm²)] of one wear index I_w [N/mm²] (paper Eq. 3, compiled).

    ``prm`` = :meth:`UsfdParams.as_array`. Never negative; no validation (I_w >= 0 expected).
    """
    I = I_w_N_per_mm2
    if I < prm[1]:
        k = prm[0] * I
    elif I <= prm[3]:
        k = prm[2]
    else:
        k = prm[4] * I - prm[5]
        if prm[6] != 0.0 and k < prm[2]:
            k = prm[2]
    if k < 0.0:
        k = 0.0
    return k


def usfd_wear_rate(I_w_N_per_mm2, variant: str = "published", params: UsfdParams | None = None):
    """USFD wear rate K_w [µg/(m·mm²)] for wear index ``I_w_N_per_mm2`` [N/mm²] (paper Eq. 3).

    Three regimes exactly as published (mild 5.3 I, severe 55, catastrophic 61.9 I - 4778.7);
    ``variant="continuous"`` makes the catastrophic regime ``max(55, ...)``. The result is never
    negative. ``params`` overrides the coefficients (its ``variant`` wins if given).
    Test vector (brief 13): 5 / 50 / 100 N/mm² -> 26.5 / 55.0 / 1411.3.
    Raises :class:`WearError` for a non-finite or negative index.
    """
    if params is None:
        params = UsfdParams(variant=variant)
    I = _finite_array("I_w_N_per_mm2", I_w_N_per_mm2)
    if np.any(I < 0.0):
        raise WearError("I_w_N_per_mm2", "wear index must be >= 0 (it is |q|·|s|)")
    p = params
    k = np.where(I < p.t_mild_max, p.mild_slope * I,
                 np.where(I <= p.t_severe_max, p.severe, p.cat_slope * I - p.cat_offset))
    if p.variant == "continuous":
        k = np.where(I > p.t_severe_max, np.maximum(k, p.severe), k)
    k = np.maximum(k, 0.0)
    return float(k) if k.ndim == 0 else k


def wear_index_N_per_mm2(px, py, slip_x, slip_y):
    """Local wear index I_w = |q|·|s| [N/mm²] (paper Eq. 2) from the tangential traction
    ``px, py`` [Pa] and the local micro-slip ``slip_x, slip_y`` [-] (zero in stick; trap T9:
    micro-slip, not rigid creepage). Equals the friction power density divided by the rolling
    speed."""
    px = _finite_array("px", px)
    py = _finite_array("py", py)
    sx = _finite_array("slip_x", slip_x)
    sy = _finite_array("slip_y", slip_y)
    try:
        q = np.hypot(px, py)
        s = np.hypot(sx, sy)
        return q * s / PA_PER_N_PER_MM2
    except ValueError as exc:
        raise WearError("px", f"traction and slip arrays must have the same shape ({exc})") from None


# ---------------------------------------------------------------------------------------------
# Archard
# ---------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class ArchardParams:
    """Local Archard law with a Jendel (2002) style wear map (brief 5.3; all values **[A]**:
    recollected, to be checked against the source before quantitative use).

    ``k`` (dimensionless) by sliding velocity ``v_s`` [m/s]: ``k_low`` for v_s < ``v_low``,
    ``k_mid`` for v_low <= v_s <= ``v_high``, ``k_high`` above; ``k_seizure`` wherever the
    pressure exceeds ``seizure_ratio`` x ``hardness`` [Pa]. Defaults: midpoints of the ranges in
    the brief (300-400, 1-10, 30-40, 1000-1200 x 1e-4), H = 2.75 GPa (2.5-3.0 GPa).
    """

    v_low: float = 0.2
    v_high: float = 0.7
    k_low: float = 350e-4
    k_mid: float = 5.5e-4
    k_high: float = 35e-4
    k_seizure: float = 1100e-4
    seizure_ratio: float = 0.8
    hardness: float = 2.75e9

    def __post_init__(self):
        _check_params(self)
        if not (0.0 <= self.v_low <= self.v_high):
            raise WearError("v_low", "must satisfy 0 <= v_low <= v_high")
        for name in ("k_low", "k_mid", "k_high", "k_seizure"):
            if getattr(self, name) < 0.0:
                raise WearError(name, "must be >= 0")
        if self.hardness <= 0.0:
            raise WearError("hardness", "must be > 0 Pa")
        if self.seizure_ratio <= 0.0:
            raise WearError("seizure_ratio", "must be > 0")

    def as_array(self) -> np.ndarray:
        """Parameter vector for :func:`archard_k_nb`."""
        return np.array([self.v_low, self.v_high, self.k_low, self.k_mid, self.k_high,
                         self.k_seizure, self.seizure_ratio, self.hardness])


@njit(cache=True)
def archard_k_nb(v_slide, pressure, prm):
    """Wear coefficient k [-] of the Archard wear map at sliding velocity ``v_slide`` [m/s] and
    pressure ``pressure`` [Pa] (compiled; ``prm`` = :meth:`ArchardParams.as_array`)."""
    if pressure > prm[6] * prm[7]:
        return prm[5]
    if v_slide < prm[0]:
        return prm[2]
    if v_slide <= prm[1]:
        return prm[3]
    return prm[4]


def archard_coefficient(v_slide, pressure, params: ArchardParams | None = None):
    """Wear coefficient k [-] from the wear map for sliding velocity ``v_slide`` [m/s] and
    contact pressure ``pressure`` [Pa] (arrays broadcast)."""
    p = params or ArchardParams()
    v = _finite_array("v_slide", v_slide)
    pr = _finite_array("pressure", pressure)
    if np.any(v < 0.0):
        raise WearError("v_slide", "sliding velocity must be >= 0")
    if np.any(pr < 0.0):
        raise WearError("pressure", "must be >= 0 Pa")
    k = np.where(v < p.v_low, p.k_low, np.where(v <= p.v_high, p.k_mid, p.k_high))
    k = np.where(pr > p.seizure_ratio * p.hardness, p.k_seizure, k)
    return float(k) if k.ndim == 0 else k


def archard_wear(pressure, slip_x, slip_y, dx, speed, params: ArchardParams | None = None):
    """Local Archard wear depth per cell passage [m]: ``dz = k p |s| dx / H`` (paper 1.3.1,
    brief 5.3). ``pressure`` [Pa], micro-slip ``slip_x, slip_y`` [-], cell length ``dx`` [m]
    (|s|·dx is the sliding distance of the cell), rolling ``speed`` [m/s] (for the sliding
    velocity V|s| that selects k). Arrays broadcast."""
    p = params or ArchardParams()
    pr = _finite_array("pressure", pressure)
    s = np.hypot(_finite_array("slip_x", slip_x), _finite_array("slip_y", slip_y))
    dxa = _finite_array("dx", dx)
    v = _finite_array("speed", speed)
    if np.any(dxa < 0.0):
        raise WearError("dx", "cell length must be >= 0 m")
    if np.any(v < 0.0):
        raise WearError("speed", "must be >= 0 m/s")
    k = archard_coefficient(v * s, pr, p)
    return k * pr * s * dxa / p.hardness
