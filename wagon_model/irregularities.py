"""Track irregularities from the ERRI B176 ("German" low/high) PSDs — brief §9.2.

PSD convention (trap T11): all PSDs here are **one-sided** in the spatial angular frequency
Ω [rad/m], i.e. ``σ² = ∫₀^∞ S(Ω) dΩ``; S in m²/(rad/m), cross level as an **angle** in
rad²/(rad/m). In cycles/m: ``S_f(f) = 2π·S(2πf)`` (:func:`erri_psd_cycles`).

* vertical (longitudinal level) ``S_v = A_v Ω_c² / ((Ω² + Ω_r²)(Ω² + Ω_c²))``
* lateral (alignment)           ``S_a = A_a Ω_c² / ((Ω² + Ω_r²)(Ω² + Ω_c²))``
* cross level (angle)           ``S_c = (A_v/b²) Ω_c² Ω² / ((Ω² + Ω_r²)(Ω² + Ω_c²)(Ω² + Ω_s²))``
* gauge                         ``S_g = A_g Ω_c² Ω² / ((Ω² + Ω_r²)(Ω² + Ω_c²)(Ω² + Ω_s²))``

Ω_c = 0.8246, Ω_r = 0.0206, Ω_s = 0.4380 rad/m, b = 0.75 m; A values per level below
[L: several public codes agreeing; the SIMPACK implementation used by the paper was not seen].

Synthesis by spectral representation (brief §9.2):
``z(s) = Σ_k a_k cos(Ω_k s + φ_k)`` with ``a_k = √(2 ∫_{bin k} S dΩ)`` (so Σ a_k²/2 equals the
band variance exactly), Ω_k jittered inside log-spaced bins over the wavelength band, φ_k
uniform on [0, 2π). Frequencies and phases come from ``numpy.random.SeedSequence([seed,
component])``: the same seed reproduces the track bit for bit; components are independent.

Rails (signs follow :mod:`wagon_model.track`: lateral positive to the left, superelevation /
cross level positive when the **right** rail is higher):
``z_L = z_v − b·θ_c``, ``z_R = z_v + b·θ_c``; ``y_L = y_a + g/2``, ``y_R = y_a − g/2`` (a positive
gauge irregularity widens the track).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from .errors import TrackError

__all__ = [
    "OMEGA_C", "OMEGA_R", "OMEGA_S", "HALF_BASE", "ErriLevel", "ERRI_B176", "COMPONENTS",
    "SANITY_SIGMA", "erri_psd", "erri_psd_cycles", "band_sigma", "IrregularityComponent",
    "synthesize", "TrackIrregularities", "RailIrregularities", "sigma_check",
    "harmonic_sum_nb", "harmonic_slope_nb",
]

OMEGA_C = 0.8246   #: [rad/m] [L]
OMEGA_R = 0.0206   #: [rad/m] [L]
OMEGA_S = 0.4380   #: [rad/m] [L]
HALF_BASE = 0.75   #: b [m]: half the rail base used for the cross-level angle [L]

COMPONENTS = ("vertical", "lateral", "cross_level", "gauge")


@dataclass(frozen=True)
class ErriLevel:
    """ERRI B176 constants of one quality level [m·rad] — [L]."""

    A_a: float
    A_v: float
    A_g: float


ERRI_B176 = {
    "low": ErriLevel(A_a=2.119e-7, A_v=4.032e-7, A_g=5.32e-8),
    "high": ErriLevel(A_a=6.125e-7, A_v=1.080e-6, A_g=1.032e-7),
}

#: Sanity σ [m] over wavelengths 1–150 m (cross level as height 2b·θ) — [D: brief §9.2].
SANITY_SIGMA = {
    "low": {"vertical": 2.9e-3, "lateral": 2.1e-3, "cross_level": 1.8e-3, "gauge": 0.33e-3},
    "high": {"vertical": 4.7e-3, "lateral": 3.5e-3, "cross_level": 3.0e-3, "gauge": 0.46e-3},
}
SANITY_BAND = (1.0, 150.0)  #: wavelength band [m] of SANITY_SIGMA


def _level(level) -> ErriLevel:
    if isinstance(level, ErriLevel):
        return level
    if level not in ERRI_B176:
        raise TrackError(f"must be 'low', 'high' or an ErriLevel, got {level!r}", "level")
    return ERRI_B176[level]


def _component(component) -> str:
    if component not in COMPONENTS:
        raise TrackError(f"must be one of {COMPONENTS}, got {component!r}", "component")
    return component


def erri_psd(omega, component: str, level="low"):
    """One-sided ERRI B176 PSD at Ω [rad/m]: m²/(rad/m) (cross level: rad²/(rad/m))."""
    lv, comp = _level(level), _component(component)
    w = np.asarray(omega, dtype=float)
    if np.any(~np.isfinite(w)) or np.any(w < 0.0):
        raise TrackError("must be finite and >= 0 rad/m", "omega")
    w2 = w * w
    base = OMEGA_C ** 2 / ((w2 + OMEGA_R ** 2) * (w2 + OMEGA_C ** 2))
    if comp == "vertical":
        return lv.A_v * base
    if comp == "lateral":
        return lv.A_a * base
    hp = w2 / (w2 + OMEGA_S ** 2)
    if comp == "cross_level":
        return lv.A_v / HALF_BASE ** 2 * base * hp
    return lv.A_g * base * hp


def erri_psd_cycles(f, component: str, level="low"):
    """One-sided PSD in cycles/m: ``S_f(f) = 2π·S(2πf)`` [m²/(cycle/m)]."""
    return 2.0 * np.pi * erri_psd(2.0 * np.pi * np.asarray(f, float), component, level)


def _band(wavelength_min, wavelength_max):
    try:
        lo, hi = float(wavelength_min), float(wavelength_max)
    except (TypeError, ValueError):
        raise TrackError("wavelengths must be numbers", "wavelength_min") from None
    if not (math.isfinite(lo) and lo > 0.0):
        raise TrackError(f"must be finite and > 0 m, got {lo:g}", "wavelength_min")
    if not (math.isfinite(hi) and hi > lo):
        raise TrackError(f"must be finite and > wavelength_min = {lo:g} m, got {hi:g}", "wavelength_max")
    return lo, hi


def _bin_integrals(edges, component, level, n_sub=16):
    """∫ S dΩ over each bin by composite Simpson on a log-uniform sub-grid (vectorised)."""
    lo, hi = np.log(edges[:-1]), np.log(edges[1:])
    u = np.linspace(0.0, 1.0, 2 * n_sub + 1)
    lw = lo[:, None] + (hi - lo)[:, None] * u               # log Ω nodes per bin
    w = np.exp(lw)
    f = erri_psd(w, component, level) * w                   # dΩ = Ω d(log Ω)
    c = np.ones(u.size)
    c[1:-1:2], c[2:-1:2] = 4.0, 2.0
    return (hi - lo) / (6.0 * n_sub) * (f @ c)


def band_sigma(component: str, level="low", wavelength_min: float = 1.0,
               wavelength_max: float = 150.0) -> float:
    """Analytic σ over the wavelength band [m] (cross level: angle [rad]) = √∫S dΩ."""
    lo, hi = _band(wavelength_min, wavelength_max)
    edges = np.geomspace(2 * np.pi / hi, 2 * np.pi / lo, 401)
    return float(math.sqrt(_bin_integrals(edges, component, level).sum()))


@njit(cache=True)
def harmonic_sum_nb(s, omega, amp, phase):
    """Σ_k amp_k cos(ω_k s + φ_k) at one position ``s`` (for the Exudyn numba kernel)."""
    acc = 0.0
    for k in range(omega.size):
        acc += amp[k] * math.cos(omega[k] * s + phase[k])
    return acc


@njit(cache=True)
def harmonic_slope_nb(s, omega, amp, phase):
    """d/ds of :func:`harmonic_sum_nb` [m/m] (rate = slope × speed)."""
    acc = 0.0
    for k in range(omega.size):
        acc -= amp[k] * omega[k] * math.sin(omega[k] * s + phase[k])
    return acc


@njit(cache=True)
def _harmonic_array_nb(s, omega, amp, phase, slope):
    out = np.empty(s.size)
    for i in range(s.size):
        out[i] = (harmonic_slope_nb(s[i], omega, amp, phase) if slope
                  else harmonic_sum_nb(s[i], omega, amp, phase))
    return out


@njit(cache=True)
def _harmonic_uniform_nb(s0, ds, n, omega, amp, phase, slope):
    """Line sum on the uniform grid s0 + i·ds by a rotation recurrence (no cos per sample).

    The rotation is re-seeded from cos/sin every 2048 samples, so the error stays ~1e-13.
    """
    out = np.zeros(n)
    for k in range(omega.size):
        a = -amp[k] * omega[k] if slope else amp[k]
        cr = math.cos(omega[k] * ds)
        sr = math.sin(omega[k] * ds)
        i = 0
        while i < n:
            arg = omega[k] * (s0 + i * ds) + phase[k]
            c = math.cos(arg)
            sn = math.sin(arg)
            stop = min(n, i + 2048)
            if slope:
                for j in range(i, stop):
                    out[j] += a * sn
                    c, sn = c * cr - sn * sr, sn * cr + c * sr
            else:
                for j in range(i, stop):
                    out[j] += a * c
                    c, sn = c * cr - sn * sr, sn * cr + c * sr
            i = stop
    return out


@dataclass(frozen=True)
class IrregularityComponent:
    """One synthesised irregularity: ``z(s) = Σ a_k cos(Ω_k s + φ_k)`` (m; cross level: rad)."""

    component: str
    level: str
    omega: np.ndarray        # [rad/m]
    amplitude: np.ndarray    # [m] or [rad]
    phase: np.ndarray        # [rad]
    wavelength_min: float
    wavelength_max: float
    seed: int

    @property
    def sigma(self) -> float:
        """Ensemble σ of the line sum, √(Σ a_k²/2) [m] (cross level: rad)."""
        return float(np.sqrt(0.5 * np.sum(self.amplitude ** 2)))

    def _eval(self, s, slope: bool):
        s = np.asarray(s, dtype=float)
        if not np.all(np.isfinite(s)):
            raise TrackError("must be finite", "s")
        flat = np.ascontiguousarray(s.ravel())
        d = np.diff(flat)
        if flat.size >= 256 and d[0] > 0.0 and np.all(np.abs(d - d[0]) <= 1e-9 * max(1.0, np.abs(flat).max())):
            ds = (flat[-1] - flat[0]) / (flat.size - 1)
            out = _harmonic_uniform_nb(flat[0], ds, flat.size, self.omega, self.amplitude,
                                       self.phase, slope)
        else:
            out = _harmonic_array_nb(flat, self.omega, self.amplitude, self.phase, slope)
        out = out.reshape(s.shape)
        return float(out) if out.ndim == 0 else out

    def __call__(self, s):
        """Irregularity at ``s`` [m]."""
        return self._eval(s, False)

    def slope(self, s):
        """Derivative d/ds at ``s`` [m/m or rad/m]."""
        return self._eval(s, True)


def _seed(seed) -> int:
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise TrackError(f"must be a non-negative int, got {seed!r}", "seed")
    return int(seed)


def synthesize(component: str, level="low", seed: int = 0, wavelength_min: float = 1.0,
               wavelength_max: float = 150.0, n_lines: int = 1500) -> IrregularityComponent:
    """Synthesise one irregularity component by spectral representation (see module doc).

    ``n_lines`` log-spaced bins over Ω ∈ [2π/λ_max, 2π/λ_min]; one jittered line per bin.
    """
    comp = _component(component)
    lv = _level(level)
    lvl_name = level if isinstance(level, str) else "custom"
    lo, hi = _band(wavelength_min, wavelength_max)
    seed = _seed(seed)
    if isinstance(n_lines, bool) or not isinstance(n_lines, (int, np.integer)) or n_lines < 10:
        raise TrackError(f"must be an int >= 10, got {n_lines!r}", "n_lines")
    rng = np.random.default_rng(np.random.SeedSequence([seed, COMPONENTS.index(comp)]))
    edges = np.geomspace(2 * np.pi / hi, 2 * np.pi / lo, int(n_lines) + 1)
    var = _bin_integrals(edges, comp, lv)
    omega = edges[:-1] + rng.random(n_lines) * np.diff(edges)
    phase = rng.uniform(0.0, 2 * np.pi, n_lines)
    amp = np.sqrt(2.0 * var)
    return IrregularityComponent(comp, lvl_name, omega, amp, phase, lo, hi, seed)


@dataclass(frozen=True)
class RailIrregularities:
    """Left/right rail irregularities [m] at the queried positions."""

    z_left: np.ndarray
    z_right: np.ndarray
    y_left: np.ndarray
    y_right: np.ndarray


#: how many position arrays' rail irregularities a TrackIrregularities keeps (two legs of a cycle)
RAILS_CACHE = 2


class TrackIrregularities:
    """The four ERRI B176 components of one track, reproducible from ``seed``.

    Parameters: ``level`` ('low'/'high'), ``seed`` (int ≥ 0), wavelength band [m], ``n_lines``.
    """

    def __init__(self, level="low", seed: int = 0, wavelength_min: float = 1.0,
                 wavelength_max: float = 150.0, n_lines: int = 1500):
        self.level = level
        self.seed = _seed(seed)
        self.wavelength_min, self.wavelength_max = _band(wavelength_min, wavelength_max)
        self.components = {c: synthesize(c, level, seed, wavelength_min, wavelength_max, n_lines)
                           for c in COMPONENTS}
        self._rails_cache: list = []      # [(s, RailIrregularities)], the last RAILS_CACHE

    @property
    def vertical(self) -> IrregularityComponent:
        return self.components["vertical"]

    @property
    def lateral(self) -> IrregularityComponent:
        return self.components["lateral"]

    @property
    def cross_level(self) -> IrregularityComponent:
        """Cross-level angle θ_c [rad] (> 0: right rail higher)."""
        return self.components["cross_level"]

    @property
    def gauge(self) -> IrregularityComponent:
        return self.components["gauge"]

    def cross_level_height(self, s):
        """Cross level as the height difference z_R − z_L = 2b·θ_c [m]."""
        return 2.0 * HALF_BASE * np.asarray(self.cross_level(s))

    def rails(self, s) -> RailIrregularities:
        """Left/right rail vertical and lateral irregularities at ``s`` [m] (read-only arrays).

        The sums of 1 500 harmonics per component are kept for the last :data:`RAILS_CACHE`
        position arrays: a wear run builds its wagon on the same track sample every pass
        (2.5 % of a pass on the 1.5 km proxy of issue 19, py-spy)."""
        s_arr = np.asarray(s, dtype=float)
        for s_c, r in self._rails_cache:
            if s_c.shape == s_arr.shape and np.array_equal(s_c, s_arr):
                return r
        zv, th = np.asarray(self.vertical(s_arr)), np.asarray(self.cross_level(s_arr))
        ya, g = np.asarray(self.lateral(s_arr)), np.asarray(self.gauge(s_arr))
        r = RailIrregularities(z_left=zv - HALF_BASE * th, z_right=zv + HALF_BASE * th,
                               y_left=ya + 0.5 * g, y_right=ya - 0.5 * g)
        for a in (r.z_left, r.z_right, r.y_left, r.y_right):
            if isinstance(a, np.ndarray):
                a.flags.writeable = False
        if s_arr.ndim == 1:
            s_c = s_arr.copy()
            s_c.flags.writeable = False
            self._rails_cache = [(s_c, r)] + self._rails_cache[:RAILS_CACHE - 1]
        return r


def sigma_check(irregularities: TrackIrregularities, s, tolerance: float = 0.10) -> dict:
    """Compare the sample σ of each component on positions ``s`` with the reference σ.

    Reference: :data:`SANITY_SIGMA` (brief §9.2) for a 1–150 m band and a named level,
    otherwise the analytic :func:`band_sigma`. Cross level is compared as height 2b·θ.
    Returns ``{component: {"sigma", "reference", "rel_error", "ok"}}`` (σ in m).
    """
    if not isinstance(irregularities, TrackIrregularities):
        raise TrackError("must be a TrackIrregularities", "irregularities")
    s = np.asarray(s, float)
    if s.ndim != 1 or s.size < 100 or not np.all(np.isfinite(s)):
        raise TrackError("must be a finite 1-D array of >= 100 positions", "s")
    if not (0.0 < float(tolerance) < 1.0):
        raise TrackError("must lie in (0, 1)", "tolerance")
    band = (irregularities.wavelength_min, irregularities.wavelength_max)
    use_table = (isinstance(irregularities.level, str) and
                 np.allclose(band, SANITY_BAND, rtol=1e-9))
    report = {}
    for c in COMPONENTS:
        x = np.asarray(irregularities.components[c](s))
        scale = 2.0 * HALF_BASE if c == "cross_level" else 1.0
        sig = float(np.std(x) * scale)
        ref = (SANITY_SIGMA[irregularities.level][c] if use_table else
               band_sigma(c, irregularities.level, *band) * scale)
        rel = sig / ref - 1.0
        report[c] = {"sigma": sig, "reference": ref, "rel_error": rel, "ok": abs(rel) <= tolerance}
    return report
