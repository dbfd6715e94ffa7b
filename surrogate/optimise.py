"""Minimum of a cheap prediction ``f(x)`` inside a box: grid oracle, multistart local search, PSO.

``f`` is vectorised: it receives points ``(m, d)`` in physical units and returns ``(m,)`` values
(e.g. :meth:`KrigingSurrogate.predict`). ``bounds`` is ``(d, 2)``. All searches run in the unit
box ``u = (x − lower)/(upper − lower)`` and are reproducible for a given ``seed``.

* :func:`grid_minimum` — dense full grid (deterministic; the oracle of the tests, brief §11.3).
* :func:`multistart_minimum` — the best points of a coarse grid plus seeded random starts, each
  polished by L-BFGS-B within the bounds (default method).
* :func:`pso_minimum` — global-best particle swarm (brief §11.3):
  ``v ← w v + c1 r1 (p_best − x) + c2 r2 (g_best − x)``, ``x ← x + v``, r1, r2 ~ U(0, 1) per
  dimension, constriction ``w = 0.729, c1 = c2 = 1.494``; positions are clipped to the box
  (velocity component zeroed at a wall); the best particle is finally polished by L-BFGS-B.
* :func:`conditional_argmin` — for each value of one input, the argmin over another (the
  "optimum line" of the paper's Fig. 11: best profile factor a for each spring stiffness).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np
from scipy import optimize

from .design import check_bounds, from_unit, full_grid, to_unit
from .errors import SurrogateError

METHODS = ("multistart", "pso", "grid")


@dataclass(frozen=True)
class Optimum:
    """Result of a minimisation: location ``x`` (d,) [input units], ``value`` [output units]."""

    x: np.ndarray
    value: float
    method: str
    n_evaluations: int


class _Counted:
    """Wrap ``f`` to count point evaluations and check its output shape."""

    def __init__(self, f: Callable, bounds: np.ndarray) -> None:
        self.f, self.bounds, self.n = f, bounds, 0

    def unit(self, u: np.ndarray) -> np.ndarray:
        u = np.atleast_2d(u)
        val = np.asarray(self.f(from_unit(u, self.bounds)), dtype=float).ravel()
        if val.size != u.shape[0]:
            raise SurrogateError(f"objective returned {val.size} values for {u.shape[0]} points")
        self.n += u.shape[0]
        return val

    def scalar(self, u: np.ndarray) -> float:
        return float(self.unit(np.clip(u, 0.0, 1.0))[0])


def _seed(seed) -> int | None:
    if seed is None:
        return None
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise SurrogateError(f"seed must be a non-negative integer, got {seed!r}")
    return int(seed)


def _polish(fc: _Counted, u0: np.ndarray) -> tuple[np.ndarray, float]:
    res = optimize.minimize(fc.scalar, u0, method="L-BFGS-B", bounds=[(0.0, 1.0)] * u0.size,
                            options={"maxiter": 200, "ftol": 1e-13, "gtol": 1e-10, "eps": 1e-7})
    u = np.clip(res.x, 0.0, 1.0)
    v = fc.scalar(u)
    f0 = fc.scalar(u0)
    return (u, v) if v <= f0 else (u0, f0)


def grid_minimum(f: Callable, bounds, n: int | list[int] = 201, chunk: int = 20000) -> Optimum:
    """Minimum of ``f`` over a full grid with ``n`` points per input (bounds included)."""
    b = check_bounds(bounds)
    pts = full_grid(b, n)
    vals = np.concatenate([np.asarray(f(pts[i:i + chunk]), dtype=float).ravel()
                           for i in range(0, len(pts), chunk)])
    k = int(np.argmin(vals))
    return Optimum(pts[k].copy(), float(vals[k]), "grid", len(pts))


def multistart_minimum(f: Callable, bounds, n_starts: int = 12, seed: int | None = 0,
                       coarse: int | None = None) -> Optimum:
    """Multistart L-BFGS-B: the ``n_starts // 2`` best points of a coarse grid (``coarse`` levels
    per input, default so that the grid has ≤ 4096 points) and ``n_starts − n_starts // 2`` seeded
    uniform random starts, each polished within the box; returns the best."""
    b = check_bounds(bounds)
    if isinstance(n_starts, bool) or not isinstance(n_starts, (int, np.integer)) or n_starts < 1:
        raise SurrogateError(f"n_starts must be an integer >= 1, got {n_starts!r}")
    d = b.shape[0]
    fc = _Counted(f, b)
    levels = coarse or max(3, min(41, int(4096 ** (1.0 / d))))
    grid_u = full_grid([[0.0, 1.0]] * d, levels)
    gv = fc.unit(grid_u)
    n_grid = max(1, n_starts // 2)
    starts = [grid_u[i] for i in np.argsort(gv, kind="stable")[:n_grid]]
    rng = np.random.default_rng(_seed(seed))
    starts += list(rng.random((n_starts - n_grid, d)))
    best_u, best_v = None, np.inf
    for u0 in starts:
        u, v = _polish(fc, np.asarray(u0, dtype=float))
        if v < best_v:
            best_u, best_v = u, v
    return Optimum(from_unit(best_u, b)[0], float(best_v), "multistart", fc.n)


def pso_minimum(f: Callable, bounds, n_particles: int = 40, iters: int = 100, seed: int | None = 0,
                w: float = 0.729, c1: float = 1.494, c2: float = 1.494, polish: bool = True
                ) -> Optimum:
    """Global-best particle swarm in the unit box (see module docstring), seeded."""
    b = check_bounds(bounds)
    for name, v in (("n_particles", n_particles), ("iters", iters)):
        if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < 1:
            raise SurrogateError(f"PSO {name} must be an integer >= 1, got {v!r}")
    d = b.shape[0]
    fc = _Counted(f, b)
    rng = np.random.default_rng(_seed(seed))
    x = rng.random((n_particles, d))
    v = (rng.random((n_particles, d)) - 0.5) * 0.2
    fx = fc.unit(x)
    pbest, pval = x.copy(), fx.copy()
    g = int(np.argmin(pval))
    for _ in range(iters):
        r1, r2 = rng.random((n_particles, d)), rng.random((n_particles, d))
        v = w * v + c1 * r1 * (pbest - x) + c2 * r2 * (pbest[g] - x)
        x = x + v
        wall = (x < 0.0) | (x > 1.0)
        x = np.clip(x, 0.0, 1.0)
        v[wall] = 0.0
        fx = fc.unit(x)
        better = fx < pval
        pbest[better], pval[better] = x[better], fx[better]
        g = int(np.argmin(pval))
    u, val = pbest[g].copy(), float(pval[g])
    if polish:
        u, val = _polish(fc, u)
    return Optimum(from_unit(u, b)[0], float(val), "pso", fc.n)


def minimise(f: Callable, bounds, method: str = "multistart", seed: int | None = 0,
             **kwargs) -> Optimum:
    """Dispatch to :func:`multistart_minimum`, :func:`pso_minimum` or :func:`grid_minimum`."""
    if method == "multistart":
        return multistart_minimum(f, bounds, seed=seed, **kwargs)
    if method == "pso":
        return pso_minimum(f, bounds, seed=seed, **kwargs)
    if method == "grid":
        return grid_minimum(f, bounds, **kwargs)
    raise SurrogateError(f"optimiser must be one of {', '.join(METHODS)}, got {method!r}")


def conditional_argmin(f: Callable, bounds, values, *, vary: int = 0, along: int = 1,
                       at=None, n: int = 401) -> tuple[np.ndarray, np.ndarray]:
    """For each ``values[k]`` of input ``along``, the argmin over input ``vary`` inside its bounds
    (other inputs held at ``at``, default the box centre): dense 1-D grid of ``n`` points, then a
    bounded scalar refinement between the neighbouring grid points.

    Returns ``(argmin, min_value)``, each of shape (len(values),), in input/output units.
    """
    b = check_bounds(bounds)
    d = b.shape[0]
    if not (0 <= vary < d and 0 <= along < d and vary != along):
        raise SurrogateError(f"conditional_argmin: bad inputs vary={vary}, along={along} for d={d}")
    base = b.mean(axis=1) if at is None else np.asarray(at, dtype=float).ravel().copy()
    grid = np.linspace(b[vary, 0], b[vary, 1], n)
    arg, val = [], []
    for v in np.atleast_1d(np.asarray(values, dtype=float)):
        pts = np.tile(base, (n, 1))
        pts[:, vary], pts[:, along] = grid, v
        fv = np.asarray(f(pts), dtype=float).ravel()
        k = int(np.argmin(fv))
        lo, hi = grid[max(k - 1, 0)], grid[min(k + 1, n - 1)]

        def g(s, v=v):
            p = base.copy()
            p[vary], p[along] = s, v
            return float(np.asarray(f(p[None, :])).ravel()[0])

        res = optimize.minimize_scalar(g, bounds=(lo, hi), method="bounded",
                                       options={"xatol": 1e-10 * (b[vary, 1] - b[vary, 0])})
        if res.fun <= fv[k]:
            arg.append(float(res.x)), val.append(float(res.fun))
        else:
            arg.append(float(grid[k])), val.append(float(fv[k]))
    return np.array(arg), np.array(val)


def surrogate_minimum(surrogate, method: str = "multistart", bounds=None, seed: int | None = 0,
                      **kwargs) -> Optimum:
    """Minimum of a fitted surrogate's prediction within ``bounds`` (default: its own bounds)."""
    b = surrogate.bounds if bounds is None else check_bounds(bounds)
    if b.shape[0] != surrogate.n_inputs:
        raise SurrogateError(f"bounds for {b.shape[0]} inputs, surrogate has {surrogate.n_inputs}")
    return minimise(surrogate.predict, b, method=method, seed=seed, **kwargs)


__all__ = ["Optimum", "METHODS", "grid_minimum", "multistart_minimum", "pso_minimum", "minimise",
           "conditional_argmin", "surrogate_minimum", "to_unit"]
