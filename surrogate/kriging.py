r"""Kriging surrogate (the paper's KSM, Eqs. 7–14) fitted with SMT's ``KRG`` on a table of samples.

Model (paper Eqs. 7–8, restated with the corrections of the domain brief §11.1)
---------------------------------------------------------------------------
``y(x) = f(x)ᵀβ + Z(x)`` (Eq. 7) with Z a zero-mean Gaussian process,
``Cov[Z(x_i), Z(x_j)] = σ² R(x_i, x_j)`` (Eq. 8). Correlations offered (one θ_l per input,
anisotropic — the paper prints a single θ):

* ``squar_exp``: ``R = exp(−Σ_l θ_l d_l²)`` (the paper's choice),
* ``matern52``:  ``R = Π_l (1 + √5 θ_l|d_l| + 5/3 θ_l² d_l²) exp(−√5 θ_l|d_l|)``,
* ``matern32``:  ``R = Π_l (1 + √3 θ_l|d_l|) exp(−√3 θ_l|d_l|)``,

Regression ``f``: ``constant`` (ordinary kriging, the paper) or ``linear`` (universal kriging).

Noise (beyond the paper): with ``noise="fitted"`` the samples are taken as ``y_i = y(x_i) + ε_i``,
``ε_i ~ N(0, τσ²)`` independent (homoscedastic), i.e. ``R ← R + τI``, and τ is estimated with θ by
the same likelihood (SMT ``eval_noise``; its search is Cobyla). The predictor (Eq. 13 with the
noisy R) then smooths the samples instead of interpolating them, and ``s²`` is the variance of the
noise-free response ``y(x)``. A wear run's total wear scatters from run to run (the dynamics of a
long line is chaotic), so an interpolating fit turns that scatter into bumps of the surface.

Estimation (Eqs. 9–12): GLS ``β̂ = (FᵀR⁻¹F)⁻¹FᵀR⁻¹Y``; process variance ``σ̂²``; θ maximises the
concentrated log-likelihood ``−½(n ln σ̂²(θ) + ln|R(θ)|)`` (Eq. 9, whose left side the paper
mislabels), with ``σ̂² = (Y − Fβ̂)ᵀR⁻¹(Y − Fβ̂)/n`` (Eq. 12; SMT 2.15 ``KRG`` uses the same /n).

Predictor (Eq. 13, the paper's trailing "ϑ" factor dropped):
``ŷ(x) = f(x)ᵀβ̂ + r(x)ᵀR⁻¹(Y − Fβ̂)``, ``r_i(x) = R(x, x_i)``.

Mean squared error (Eq. 14, corrected): ``s²(x) = σ̂²[1 − rᵀR⁻¹r + uᵀ(FᵀR⁻¹F)⁻¹u]`` with
``u = FᵀR⁻¹r − f(x)``; for constant regression ``uᵀ(FᵀR⁻¹F)⁻¹u = (1 − 1ᵀR⁻¹r)²/(1ᵀR⁻¹1)`` (the
paper has ``1ᵀR⁻¹r`` in the denominator — a typo — and calls the term negligible; it is not near the
boundary). ``RMSE(x) = √s²(x)``.

SMT mapping
-----------
Inputs are first mapped to the unit box ``u = (x − lower)/(upper − lower)`` (bounds from the data
unless given); SMT then standardises ``u`` and ``y`` internally (offset/scale), so the θ reported
(``theta``) refer to SMT's standardised inputs and are not comparable with MATLAB DACE or the
paper; predictions, MSE and the optimum are invariant. SMT defaults (2.15.0): ``theta0=[1e-2]``,
``theta_bounds=[1e-6, 20]``, ``hyper_opt="TNC"``, ``n_start=10``, ``nugget=100·eps``, ``seed=41``.

Options follow SMT's declared-options style (name, default, allowed values, type, description —
:data:`KRIGING_OPTIONS`) but bad values raise :class:`~surrogate.errors.SurrogateError`.
"""
from __future__ import annotations

import warnings
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy import linalg

from .design import bounds_from_data, check_bounds, to_unit
from .errors import SurrogateError, SurrogateWarning


@dataclass(frozen=True)
class Option:
    """A declared option: default, allowed values (or None), accepted types, description."""

    default: Any
    values: tuple | None
    types: tuple[type, ...]
    desc: str


#: ``noise`` option: interpolating Kriging (the paper) or a fitted homoscedastic noise variance
NOISE_CHOICES = ("none", "fitted")
#: initial relative noise τ₀ of a fitted-noise likelihood search (SMT's bounds: [100·eps, 1e10])
NOISE0 = 1e-2

KRIGING_OPTIONS: dict[str, Option] = {
    "poly": Option("constant", ("constant", "linear"), (str,),
                   "regression f(x): constant (ordinary kriging, paper) or linear"),
    "corr": Option("squar_exp", ("squar_exp", "matern52", "matern32"), (str,),
                   "correlation function R (squared exponential = paper)"),
    "theta0": Option((1e-2,), None, (list, tuple, np.ndarray, float, int),
                     "initial θ (one value for all inputs or one per input)"),
    "theta_bounds": Option((1e-6, 20.0), None, (list, tuple, np.ndarray),
                           "[lower, upper] bounds of θ in the likelihood search"),
    "nugget": Option(100.0 * np.finfo(float).eps, None, (float, int),
                     "jitter added to the diagonal of R (dimensionless)"),
    "noise": Option("none", NOISE_CHOICES, (str,),
                    "none: interpolate the samples (paper); fitted: estimate a noise variance τσ²"),
    "n_start": Option(10, None, (int,), "number of likelihood-optimiser starts"),
    "hyper_opt": Option("TNC", ("TNC", "Cobyla"), (str,), "optimiser of the likelihood"),
    "seed": Option(41, None, (int,), "seed of SMT's multistart (reproducibility)"),
}


def check_options(options: dict[str, Any]) -> dict[str, Any]:
    """Complete ``options`` with defaults and validate them; :class:`SurrogateError` if bad."""
    unknown = sorted(set(options) - set(KRIGING_OPTIONS))
    if unknown:
        raise SurrogateError(f"unknown Kriging option(s) {', '.join(unknown)}; "
                             f"known: {', '.join(KRIGING_OPTIONS)}")
    out: dict[str, Any] = {}
    for name, spec in KRIGING_OPTIONS.items():
        value = options.get(name, spec.default)
        if value is None:
            value = spec.default
        if isinstance(value, bool) or not isinstance(value, spec.types + (np.integer, np.floating)):
            raise SurrogateError(f"Kriging option {name}: wrong type {type(value).__name__} "
                                 f"({spec.desc})")
        if spec.values is not None and value not in spec.values:
            raise SurrogateError(f"Kriging option {name} must be one of "
                                 f"{', '.join(spec.values)}, got {value!r}")
        out[name] = value
    t0 = np.atleast_1d(np.asarray(out["theta0"], dtype=float))
    tb = np.asarray(out["theta_bounds"], dtype=float).ravel()
    if tb.size != 2 or not (0 < tb[0] < tb[1]) or not np.all(np.isfinite(tb)):
        raise SurrogateError(f"Kriging option theta_bounds must be [lower, upper] with "
                             f"0 < lower < upper, got {out['theta_bounds']!r}")
    if t0.size < 1 or np.any(t0 <= 0) or not np.all(np.isfinite(t0)):
        raise SurrogateError(f"Kriging option theta0 must be positive, got {out['theta0']!r}")
    if not (0 <= float(out["nugget"]) < 1):
        raise SurrogateError(f"Kriging option nugget must be in [0, 1), got {out['nugget']!r}")
    if int(out["n_start"]) < 1:
        raise SurrogateError(f"Kriging option n_start must be >= 1, got {out['n_start']!r}")
    if int(out["seed"]) < 0:
        raise SurrogateError(f"Kriging option seed must be >= 0, got {out['seed']!r}")
    out["theta0"] = t0
    out["theta_bounds"] = tb
    out["nugget"] = float(out["nugget"])
    out["n_start"] = int(out["n_start"])
    out["seed"] = int(out["seed"])
    return out


# ----------------------------------------------------------------------------------------------
# Pure GLS / BLUP formulas (Eqs. 10–14) on a given correlation matrix — used to cross-check SMT
# ----------------------------------------------------------------------------------------------
def gls_fit(R: np.ndarray, F: np.ndarray, Y: np.ndarray) -> tuple[np.ndarray, float]:
    """GLS trend and process variance (Eqs. 11–12): ``β̂ = (FᵀR⁻¹F)⁻¹FᵀR⁻¹Y``,
    ``σ̂² = (Y − Fβ̂)ᵀR⁻¹(Y − Fβ̂)/n`` (the paper's Eq. 12 normalisation)."""
    cf = linalg.cho_factor(R, lower=True)
    RiF = linalg.cho_solve(cf, F)
    beta = np.linalg.solve(F.T @ RiF, RiF.T @ Y)
    res = Y - F @ beta
    sigma2 = float(res @ linalg.cho_solve(cf, res) / len(Y))
    return beta, sigma2


def blup(r: np.ndarray, f: np.ndarray, R: np.ndarray, F: np.ndarray, Y: np.ndarray,
         beta: np.ndarray) -> np.ndarray:
    """Kriging predictor (Eq. 13): ``ŷ = f(x)ᵀβ̂ + r(x)ᵀR⁻¹(Y − Fβ̂)`` for rows of ``r`` (m, n)
    and ``f`` (m, p)."""
    gamma = linalg.cho_solve(linalg.cho_factor(R, lower=True), Y - F @ beta)
    return f @ beta + r @ gamma


def kriging_mse(r: np.ndarray, f: np.ndarray, R: np.ndarray, F: np.ndarray,
                sigma2: float) -> np.ndarray:
    """Corrected Eq. 14: ``s² = σ̂²[1 − rᵀR⁻¹r + uᵀ(FᵀR⁻¹F)⁻¹u]``, ``u = FᵀR⁻¹r − f``; for
    ``F = 1`` this is ``σ̂²[1 − rᵀR⁻¹r + (1 − 1ᵀR⁻¹r)²/(1ᵀR⁻¹1)]``."""
    cf = linalg.cho_factor(R, lower=True)
    Rir = linalg.cho_solve(cf, r.T)              # (n, m)
    RiF = linalg.cho_solve(cf, F)                # (n, p)
    u = F.T @ Rir - f.T                          # (p, m)
    A = F.T @ RiF
    term = np.sum(u * np.linalg.solve(A, u), axis=0)
    return np.maximum(sigma2 * (1.0 - np.sum(r.T * Rir, axis=0) + term), 0.0)


# ----------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class LooResult:
    """Leave-one-out cross-validation of a fitted surrogate (output units, e.g. mm²).

    ``residuals = y_i − ŷ_{−i}(x_i)``; ``rmse = √mean(residuals²)``; ``nrmse = rmse/(max y − min y)``;
    ``standardised = residuals/√mse`` (≈ N(0, 1) if the model's uncertainty is right).
    """

    method: str
    predictions: np.ndarray
    residuals: np.ndarray
    mse: np.ndarray
    rmse: float
    max_abs: float
    nrmse: float

    @property
    def standardised(self) -> np.ndarray:
        return self.residuals / np.sqrt(np.maximum(self.mse, np.finfo(float).tiny))


@dataclass(frozen=True)
class ValidationResult:
    """Predictions at extra points against observed values (the paper's Table 4 layout).

    ``error = predicted − observed``; ``error_percent = 100·error/observed`` (Table 4 sign
    convention: (KSM − simulation)/simulation).
    """

    x: np.ndarray
    observed: np.ndarray
    predicted: np.ndarray
    mse: np.ndarray
    error: np.ndarray = field(init=False)
    error_percent: np.ndarray = field(init=False)

    def __post_init__(self) -> None:
        err = self.predicted - self.observed
        object.__setattr__(self, "error", err)
        with np.errstate(divide="ignore", invalid="ignore"):
            object.__setattr__(self, "error_percent", 100.0 * err / self.observed)

    @property
    def rmse(self) -> float:
        return float(np.sqrt(np.mean(self.error**2)))


class KrigingSurrogate:
    """A Kriging model of one output over ``d`` inputs (the fitted state of SMT's ``KRG``).

    >>> sm = KrigingSurrogate(poly="constant", corr="squar_exp").fit(X, y)   # doctest: +SKIP
    >>> sm.predict([[1.026, 528.8]])                                         # doctest: +SKIP
    """

    def __init__(self, **options: Any) -> None:
        self.options = check_options(options)
        self._sm = None
        self.bounds: np.ndarray | None = None
        self.X: np.ndarray | None = None
        self.y: np.ndarray | None = None
        self.input_names: list[str] = []
        self.output_name: str = "y"
        self.constant_output = False     #: all training outputs equal: a flat surrogate, no optimum

    # -------------------------------------------------------------------------------- fitting
    @classmethod
    def from_table(cls, table, inputs, output, *, bounds=None, **options) -> "KrigingSurrogate":
        """Fit on a :class:`~surrogate.table.ResultsTable` (columns resolved and validated)."""
        from .table import training_arrays

        X, y, in_names, out_name = training_arrays(table, inputs, output)
        return cls(**options).fit(X, y, bounds=bounds, input_names=in_names, output_name=out_name)

    def fit(self, X, y, *, bounds=None, input_names=None, output_name: str = "y"
            ) -> "KrigingSurrogate":
        """Fit on samples ``X`` (n, d) [input units] and ``y`` (n,) [output units]; returns self.

        ``bounds`` (d, 2) defines the unit box of the normalisation and the default search box of
        the optimiser/infill; default: the data's bounding box.
        """
        from smt.surrogate_models import KRG

        X = np.atleast_2d(np.asarray(X, dtype=float))
        y = np.asarray(y, dtype=float).ravel()
        if X.shape[0] != y.size:
            raise SurrogateError(f"{X.shape[0]} input rows but {y.size} output values")
        n, d = X.shape
        if n < d + 2:
            raise SurrogateError(f"{n} samples, need at least {d + 2} (number of inputs + 2)")
        if not (np.all(np.isfinite(X)) and np.all(np.isfinite(y))):
            raise SurrogateError("samples contain NaN or infinite values")
        if len(np.unique(X, axis=0)) < n:
            raise SurrogateError("samples contain duplicate input points")
        b = bounds_from_data(X) if bounds is None else check_bounds(bounds)
        if b.shape[0] != d:
            raise SurrogateError(f"bounds given for {b.shape[0]} inputs, samples have {d}")
        names = list(input_names) if input_names is not None else [f"x{j}" for j in range(d)]
        if len(names) != d:
            raise SurrogateError(f"{len(names)} input names for {d} inputs")
        theta0 = self.options["theta0"]
        if theta0.size not in (1, d):
            raise SurrogateError(f"Kriging option theta0 has {theta0.size} values for {d} inputs")
        o = self.options
        noisy = o["noise"] == "fitted"
        sm = KRG(poly=o["poly"], corr=o["corr"], theta0=list(theta0),
                 theta_bounds=list(o["theta_bounds"]), nugget=o["nugget"], n_start=o["n_start"],
                 # SMT's noise search runs on Cobyla only (it switches with a warning otherwise)
                 hyper_opt="Cobyla" if noisy else o["hyper_opt"], seed=o["seed"],
                 eval_noise=noisy, noise0=[NOISE0 if noisy else 0.0], print_global=False)
        sm.set_training_values(to_unit(X, b), y)
        constant = bool(np.ptp(y) <= 1e-12 * max(1.0, float(np.max(np.abs(y)))))
        if constant:
            warnings.warn(f"output '{output_name}' is constant ({y[0]:g}) over all {n} samples: the "
                          f"surrogate is flat and has no optimum", SurrogateWarning, stacklevel=2)
        try:
            with warnings.catch_warnings(), np.errstate(divide="ignore", invalid="ignore"):
                if constant:   # σ² = 0: SMT's likelihood takes log10(0); the flat fit itself is exact
                    warnings.simplefilter("ignore", RuntimeWarning)
                sm.train()
        except (np.linalg.LinAlgError, linalg.LinAlgError, FloatingPointError) as exc:
            raise SurrogateError(f"Kriging fit failed: {exc}") from exc
        self._sm, self.bounds, self.X, self.y = sm, b, X, y
        self.constant_output = constant
        self.input_names, self.output_name = names, output_name
        return self

    # -------------------------------------------------------------------------------- state
    @property
    def is_fitted(self) -> bool:
        return self._sm is not None

    def _need_fit(self):
        if self._sm is None:
            raise SurrogateError("the surrogate is not fitted: call fit() first")
        return self._sm

    @property
    def smt_model(self):
        """The underlying trained SMT ``KRG`` object."""
        return self._need_fit()

    @property
    def n_inputs(self) -> int:
        return int(self._need_fit().nx)

    @property
    def n_samples(self) -> int:
        return int(self._need_fit().nt)

    @property
    def theta(self) -> np.ndarray:
        """θ_l per input (SMT ``optimal_theta``, on SMT-standardised unit-box inputs)."""
        return np.asarray(self._need_fit().optimal_theta, dtype=float).copy()

    @property
    def sigma2(self) -> float:
        """Process variance σ̂² [output units²] (Eq. 12, /n)."""
        return float(np.ravel(self._need_fit().optimal_par["sigma2"])[0])

    @property
    def noise_variance(self) -> float:
        """Variance τσ̂² of the samples' noise [output units²]; 0 for an interpolating fit."""
        sm = self._need_fit()
        if self.options["noise"] != "fitted":
            return 0.0
        return float(np.ravel(sm.optimal_noise)[0]) * self.sigma2

    @property
    def noise_std(self) -> float:
        """Standard deviation √(τσ̂²) of the samples' noise [output units]; 0 when interpolating."""
        return float(np.sqrt(self.noise_variance))

    def fitted_values(self) -> np.ndarray:
        """ŷ(x_i) at the samples [output units]: the samples themselves for an interpolating fit,
        the smoothed response for a fitted noise."""
        self._need_fit()
        if self.options["noise"] != "fitted":
            return self.y.copy()
        return self.predict(self.X)

    @property
    def beta(self) -> np.ndarray:
        """GLS trend coefficients β̂ in output units (on SMT-standardised inputs)."""
        sm = self._need_fit()
        b = np.ravel(sm.optimal_par["beta"]) * float(np.ravel(sm.y_std)[0])
        b[0] += float(np.ravel(sm.y_mean)[0])
        return b

    def summary(self) -> dict[str, Any]:
        """Plain-data description of the fit (JSON-ready)."""
        import smt

        return {
            "inputs": list(self.input_names), "output": self.output_name,
            "n_samples": self.n_samples, "bounds": self.bounds.tolist(),
            "constant_output": self.constant_output,
            "theta": self.theta.tolist(), "sigma2": self.sigma2, "beta": self.beta.tolist(),
            "noise_variance": self.noise_variance,
            "options": {"poly": self.options["poly"], "corr": self.options["corr"],
                        "noise": self.options["noise"],
                        "theta0": self.options["theta0"].tolist(),
                        "theta_bounds": self.options["theta_bounds"].tolist(),
                        "nugget": self.options["nugget"], "n_start": self.options["n_start"],
                        # the optimiser used: a fitted noise runs on Cobyla (SMT's only one for it)
                        "hyper_opt": ("Cobyla" if self.options["noise"] == "fitted"
                                      else self.options["hyper_opt"]),
                        "seed": self.options["seed"],
                        "smt_version": smt.__version__},
        }

    # -------------------------------------------------------------------------------- predict
    def _points(self, x) -> np.ndarray:
        sm = self._need_fit()
        try:
            p = np.asarray(x, dtype=float)
        except (TypeError, ValueError):
            raise SurrogateError("prediction points must be numbers") from None
        if p.ndim == 1 and p.size == sm.nx:
            p = p.reshape(1, -1)
        if p.ndim != 2 or p.shape[1] != sm.nx:
            raise SurrogateError(f"prediction points have shape {p.shape}, expected (m, {sm.nx})")
        if not np.all(np.isfinite(p)):
            raise SurrogateError("prediction points contain NaN or infinite values")
        return to_unit(p, self.bounds)

    def outside_training_box(self, x, rel_tol: float = 1e-9) -> np.ndarray:
        """(m,) bool: point lies outside the bounding box of the training inputs (the prediction
        there is an extrapolation that tends to the trend β̂, with an MSE that grows to σ̂²)."""
        self._need_fit()
        self._points(x)   # validates
        p = np.atleast_2d(np.asarray(x, dtype=float))
        lo, hi = self.X.min(axis=0), self.X.max(axis=0)
        tol = rel_tol * np.maximum(hi - lo, 1e-300)
        return np.any((p < lo - tol) | (p > hi + tol), axis=1)

    def predict(self, x) -> np.ndarray:
        """Predicted output ŷ(x) (Eq. 13) at points ``x`` (m, d) [output units], shape (m,)."""
        u = self._points(x)
        return np.asarray(self._sm.predict_values(u), dtype=float).ravel()

    def mse(self, x) -> np.ndarray:
        """Predicted variance s²(x) (corrected Eq. 14) [output units²], shape (m,)."""
        u = self._points(x)
        return np.maximum(np.asarray(self._sm.predict_variances(u), dtype=float).ravel(), 0.0)

    def rmse(self, x) -> np.ndarray:
        """RMSE(x) = √s²(x) [output units]."""
        return np.sqrt(self.mse(x))

    def predict_with_mse(self, x) -> tuple[np.ndarray, np.ndarray]:
        return self.predict(x), self.mse(x)

    def covariance(self, x) -> np.ndarray:
        """Posterior covariance σ̂²[R(x, x') − rᵀR⁻¹r' + uᵀ(FᵀR⁻¹F)⁻¹u'] between points (m, m);
        its diagonal is :meth:`mse`."""
        from smt.surrogate_models.krg_based.krg_sampling import covariance_matrix

        u = self._points(x)
        c = np.asarray(covariance_matrix(self._sm, u, conditioned=True), dtype=float)
        return 0.5 * (c + c.T)

    def correlation_terms(self, x) -> tuple[np.ndarray, np.ndarray]:
        """``(r, f)`` at points x in SMT's standardised space: r (m, n) = R(x, x_i) and the
        regression row f(x) (m, p) — for checks of Eqs. 13–14 with :func:`blup`/:func:`kriging_mse`."""
        from smt.surrogate_models.krg_based.distances import differences

        sm = self._need_fit()
        xn = (self._points(x) - sm.X_offset) / sm.X_scale
        d = differences(xn, Y=sm.X_norma.copy())
        r = sm.corr(sm._componentwise_distance(d)).reshape(xn.shape[0], sm.nt)
        f = sm._regression_types[self.options["poly"]](xn)
        return np.asarray(r), np.asarray(f)

    def training_matrices(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, float, float]:
        """``(R, F, Y_std, y_mean, y_std)``: the correlation matrix of the samples (with nugget),
        the regression matrix and the standardised outputs used by SMT."""
        sm = self._need_fit()
        C = sm.optimal_par["C"]
        return (C @ C.T, np.asarray(sm.F), np.ravel(sm.y_norma).copy(),
                float(np.ravel(sm.y_mean)[0]), float(np.ravel(sm.y_std)[0]))

    # -------------------------------------------------------------------------------- checks
    def loo(self, method: str = "closed_form") -> LooResult:
        """Leave-one-out cross-validation.

        ``closed_form`` (default, fast): θ and σ̂² fixed at the full fit, β re-estimated for each
        left-out sample (Dubrule 1983): with ``K = [[R, F], [Fᵀ, 0]]`` and ``H = K⁻¹``,
        ``y_i − ŷ_{−i}(x_i) = (H [Y; 0])_i / H_ii`` and ``s²_{−i}(x_i) = σ̂²/H_ii``.
        ``refit``: n full re-fits (θ re-optimised each time; ~0.4 s per fit for 72 samples).
        With a fitted noise, R holds τ on its diagonal: the residual is that of the left-out
        *sample* (noise included) and ``s²_{−i}`` its predictive variance.
        """
        sm = self._need_fit()
        if method == "closed_form":
            R, F, Yn, _, ystd = self.training_matrices()
            n, p = F.shape
            K = np.block([[R, F], [F.T, np.zeros((p, p))]])
            H = np.linalg.inv(K)
            hdiag = np.diag(H)[:n]
            res = (H[:n, :n] @ Yn) / hdiag * ystd
            mse = self.sigma2 / hdiag
            pred = self.y - res
        elif method == "refit":
            pred = np.empty(self.n_samples)
            mse = np.empty(self.n_samples)
            opts = {k: v for k, v in self.options.items()}
            for i in range(self.n_samples):
                keep = np.arange(self.n_samples) != i
                sub = KrigingSurrogate(**opts).fit(self.X[keep], self.y[keep], bounds=self.bounds)
                pred[i] = sub.predict(self.X[i:i + 1])[0]
                mse[i] = sub.mse(self.X[i:i + 1])[0]
            res = self.y - pred
        else:
            raise SurrogateError(f"LOO method must be closed_form or refit, got {method!r}")
        rmse = float(np.sqrt(np.mean(res**2)))
        span = float(np.ptp(self.y)) or 1.0
        return LooResult(method, pred, res, mse, rmse, float(np.max(np.abs(res))), rmse / span)

    def validate(self, x, observed) -> ValidationResult:
        """Compare predictions at extra points ``x`` (m, d) with ``observed`` values (m,)."""
        obs = np.asarray(observed, dtype=float).ravel()
        pts = np.atleast_2d(np.asarray(x, dtype=float))
        if obs.size != pts.shape[0]:
            raise SurrogateError(f"{pts.shape[0]} validation points but {obs.size} observed values")
        pred, mse = self.predict_with_mse(pts)
        return ValidationResult(pts.copy(), obs, pred, mse)
