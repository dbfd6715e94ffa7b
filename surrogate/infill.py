r"""Adaptive infill (beyond the paper): where to run the next ``k`` simulations.

Criteria (on a fitted :class:`~surrogate.kriging.KrigingSurrogate`):

* ``mse`` — largest predicted variance s²(x) (corrected Eq. 14): improves the model where it is
  least certain (space filling weighted by the model).
* ``ei`` — largest expected improvement for the *minimum* (Jones et al. 1998):
  ``EI(x) = (y_min − ŷ) Φ(z) + s φ(z)``, ``z = (y_min − ŷ)/s``, ``s = √s²``, with ``y_min`` the
  smallest observed output; for a surrogate with a fitted noise, the smallest *fitted* value
  ``min ŷ(x_i)`` (the "plug-in" EI: a sample's noise is not an improvement to chase).

Batch selection (greedy, "kriging believer"): after a point is chosen it is treated as observed
at its predicted value, so the posterior covariance is updated exactly at fixed θ,
``C ← C − c_j c_jᵀ / C_jj`` (the predicted mean does not change under the believer); ``y_min``
becomes ``min(y_min, ŷ_j)``. Candidates are a seeded Latin-hypercube-like random set plus a grid in
the unit box; points closer than ``min_distance`` (Euclidean, unit box) to an existing sample, to
an ``exclude`` point (e.g. a failed run, not among the samples) or to a point already chosen are
excluded. The default ``min_distance`` is ``0.5·n^(−1/d)`` (half the
typical sample spacing).
"""
from __future__ import annotations

import numpy as np
from scipy import stats

from .design import check_bounds, from_unit, full_grid, to_unit
from .errors import SurrogateError

CRITERIA = ("mse", "ei")


def expected_improvement(mean, mse, y_best: float) -> np.ndarray:
    """Expected improvement for minimisation at points with prediction ``mean`` and variance
    ``mse`` (output units²): ``EI = (y_best − ŷ)Φ(z) + sφ(z)``, ``z = (y_best − ŷ)/s``; 0 where s = 0
    and ŷ ≥ y_best."""
    mean = np.asarray(mean, dtype=float)
    s = np.sqrt(np.maximum(np.asarray(mse, dtype=float), 0.0))
    imp = y_best - mean
    with np.errstate(divide="ignore", invalid="ignore"):
        z = np.where(s > 0, imp / s, 0.0)
    ei = np.where(s > 0, imp * stats.norm.cdf(z) + s * stats.norm.pdf(z), np.maximum(imp, 0.0))
    return np.maximum(ei, 0.0)


def _min_dist(u: np.ndarray, ref: np.ndarray) -> np.ndarray:
    if ref.size == 0:
        return np.full(u.shape[0], np.inf)
    return np.sqrt(((u[:, None, :] - ref[None, :, :]) ** 2).sum(axis=2)).min(axis=1)


def propose_infill(surrogate, k: int, criterion: str = "mse", bounds=None,
                   min_distance: float | None = None, n_candidates: int = 2000,
                   seed: int | None = 0, exclude=None) -> np.ndarray:
    """The next ``k`` points (k, d) [input units] maximising ``criterion`` inside ``bounds``
    (default: the surrogate's bounds), at least ``min_distance`` (unit box) from the samples, from
    the ``exclude`` points (m, d) [input units] and from each other. Fewer than ``k`` points are
    returned only if the exclusion leaves no candidate. Reproducible for a given ``seed``."""
    if isinstance(k, bool) or not isinstance(k, (int, np.integer)) or k < 0:
        raise SurrogateError(f"infill count must be an integer >= 0, got {k!r}")
    if criterion not in CRITERIA:
        raise SurrogateError(f"infill criterion must be one of {', '.join(CRITERIA)}, got {criterion!r}")
    b = surrogate.bounds if bounds is None else check_bounds(bounds)
    d = surrogate.n_inputs
    if b.shape[0] != d:
        raise SurrogateError(f"infill bounds for {b.shape[0]} inputs, surrogate has {d}")
    if k == 0:
        return np.empty((0, d))
    if isinstance(n_candidates, bool) or not isinstance(n_candidates, (int, np.integer)) \
            or n_candidates < 10:
        raise SurrogateError(f"n_candidates must be an integer >= 10, got {n_candidates!r}")
    n = surrogate.n_samples
    dmin = 0.5 * n ** (-1.0 / d) if min_distance is None else float(min_distance)
    if not np.isfinite(dmin) or dmin < 0:
        raise SurrogateError(f"min_distance must be >= 0, got {min_distance!r}")
    if exclude is None:
        exclude = np.empty((0, d))
    try:
        exclude = np.asarray(exclude, dtype=float).reshape(-1, d) if np.size(exclude) else np.empty((0, d))
    except (TypeError, ValueError):
        raise SurrogateError(f"infill exclude points must be numbers of shape (m, {d})") from None
    if not np.all(np.isfinite(exclude)):
        raise SurrogateError("infill exclude points must be finite")
    rng = np.random.default_rng(None if seed is None else int(seed))
    levels = max(2, int(round(n_candidates ** (1.0 / d) / 2)))
    cand = np.vstack([rng.random((n_candidates, d)), full_grid([[0.0, 1.0]] * d, levels)])
    samples_u = np.vstack([to_unit(surrogate.X, b), to_unit(exclude, b) if len(exclude) else np.empty((0, d))])
    cand = cand[_min_dist(cand, samples_u) >= dmin]
    if cand.shape[0] == 0:
        return np.empty((0, d))
    x = from_unit(cand, b)
    mean = surrogate.predict(x)
    cov = surrogate.covariance(x)
    var = np.maximum(np.diag(cov).copy(), 0.0)
    y_best = float(np.min(surrogate.fitted_values()))
    alive = np.ones(cand.shape[0], dtype=bool)
    chosen: list[int] = []
    for _ in range(k):
        score = var if criterion == "mse" else expected_improvement(mean, var, y_best)
        score = np.where(alive, score, -np.inf)
        j = int(np.argmax(score))
        if not np.isfinite(score[j]):
            break
        chosen.append(j)
        y_best = min(y_best, float(mean[j]))
        alive &= np.sqrt(((cand - cand[j]) ** 2).sum(axis=1)) >= max(dmin, 1e-12)
        if var[j] > 0:
            cj = cov[:, j].copy()
            cov -= np.outer(cj, cj) / var[j]
            var = np.maximum(np.diag(cov).copy(), 0.0)
    return x[chosen].copy()
