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
* :func:`constrained_minimum` — minimum of ``f`` subject to ``g_min ≤ g(x) ≤ g_max`` for a second
  vectorised prediction ``g`` (e.g. wear area subject to critical speed ≥ V_max + margin): dense
  grid, the best feasible grid points polished by SLSQP with the inequality constraint(s).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np
from scipy import optimize

from .design import check_bounds, from_unit, full_grid, to_unit
from .errors import SurrogateError

METHODS = ("multistart", "pso", "grid")
CONSTRAINED_METHODS = ("multistart", "grid")


@dataclass(frozen=True)
class Optimum:
    """Result of a minimisation: location ``x`` (d,) [input units], ``value`` [output units]."""

    x: np.ndarray
    value: float
    method: str
    n_evaluations: int


@dataclass(frozen=True)
class ConstrainedOptimum(Optimum):
    """Result of :func:`constrained_minimum`: an :class:`Optimum` plus the constraint.

    ``constraint_value`` is ``g(x)`` at the optimum [units of g]; ``g_min`` / ``g_max`` the bounds
    (``None`` when absent); ``active`` is True when the constraint binds, i.e. the unconstrained
    minimum of ``f`` in the box (``unconstrained``, with its own ``g`` value
    ``unconstrained_constraint_value``) violates it — then the optimum lies on ``g = bound``.
    """

    constraint_value: float
    g_min: float | None
    g_max: float | None
    active: bool
    unconstrained: Optimum
    unconstrained_constraint_value: float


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


def _bound(value, what: str) -> float | None:
    if value is None:
        return None
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise SurrogateError(f"{what} must be a number, got {value!r}") from None
    if not np.isfinite(v):
        raise SurrogateError(f"{what} must be finite, got {value!r}")
    return v


def _describe(name: str, g_min: float | None, g_max: float | None) -> str:
    if g_min is not None and g_max is not None:
        return f"{g_min:g} <= {name} <= {g_max:g}"
    return f"{name} >= {g_min:g}" if g_min is not None else f"{name} <= {g_max:g}"


def _eval_chunks(fc: _Counted, u: np.ndarray, what: str, chunk: int = 20000) -> np.ndarray:
    v = np.concatenate([fc.unit(u[i:i + chunk]) for i in range(0, len(u), chunk)])
    if not np.all(np.isfinite(v)):
        raise SurrogateError(f"constrained minimum: {what} is not finite at some grid points")
    return v


def constrained_minimum(f: Callable, g: Callable, bounds, g_min: float | None = None,
                        g_max: float | None = None, method: str = "multistart",
                        seed: int | None = 0, n_grid: int | list[int] | None = None,
                        n_starts: int = 8, name: str = "g") -> ConstrainedOptimum:
    """Minimum of ``f(x)`` in the box ``bounds`` subject to ``g(x) ≥ g_min`` and/or
    ``g(x) ≤ g_max``.

    ``f`` and ``g`` are vectorised like the other searches ((m, d) points in input units → (m,)
    values), e.g. two :meth:`KrigingSurrogate.predict`; ``g_min`` / ``g_max`` are in the units of
    ``g`` (at least one, finite, ``g_min ≤ g_max``); ``name`` names ``g`` in messages.

    1. ``f`` and ``g`` on a full grid of the unit box, ``n_grid`` levels per input (default: about
       6·10⁴ points in all — 2001 for one input, 244 for two, 39 for three);
    2. the unconstrained minimum: best grid point polished by L-BFGS-B (as in
       :func:`multistart_minimum`);
    3. ``method="multistart"``: the ``n_starts`` best feasible grid points and ``n_starts // 2``
       seeded random points are polished by SLSQP (box bounds, constraint(s) ``g − g_min ≥ 0``,
       ``g_max − g ≥ 0`` scaled by the range of ``g`` on the grid; finite-difference step 10⁻⁶
       of the box — smaller steps see the round-off of a smooth, ill-conditioned Kriging
       predictor and stop SLSQP early); a polished point that misses
       the constraint by rounding is pulled back towards its (feasible) start by bisection.
       ``method="grid"``: the best feasible grid point only.
    4. the best *feasible* candidate (grid point, polished points, the unconstrained minimum if
       feasible) is returned.

    Raises :class:`SurrogateError` if no grid point is feasible, naming the constraint and the
    best value of ``g`` that the grid reaches, e.g. "no point satisfies critical_speed_kmh >= 61:
    the largest predicted value is 55.2".
    """
    b = check_bounds(bounds)
    lo, hi = _bound(g_min, "g_min"), _bound(g_max, "g_max")
    if lo is None and hi is None:
        raise SurrogateError("constrained minimum needs g_min and/or g_max")
    if lo is not None and hi is not None and lo > hi:
        raise SurrogateError(f"constrained minimum: g_min {lo:g} > g_max {hi:g}")
    if method not in CONSTRAINED_METHODS:
        raise SurrogateError(f"constrained optimiser must be one of "
                             f"{', '.join(CONSTRAINED_METHODS)}, got {method!r}")
    if isinstance(n_starts, bool) or not isinstance(n_starts, (int, np.integer)) or n_starts < 1:
        raise SurrogateError(f"n_starts must be an integer >= 1, got {n_starts!r}")
    rng = np.random.default_rng(_seed(seed))
    d = b.shape[0]
    levels = n_grid if n_grid is not None else max(3, min(2001, int(round(6e4 ** (1.0 / d)))))
    grid_u = full_grid([[0.0, 1.0]] * d, levels)
    fc, gc = _Counted(f, b), _Counted(g, b)
    fv, gv = _eval_chunks(fc, grid_u, "f"), _eval_chunks(gc, grid_u, name)
    what = _describe(name, lo, hi)

    def feasible(gval):
        gval = np.asarray(gval, dtype=float)
        ok = np.ones(gval.shape, dtype=bool)
        if lo is not None:
            ok &= gval >= lo
        if hi is not None:
            ok &= gval <= hi
        return ok

    mask = feasible(gv)
    # unconstrained minimum (also decides whether the constraint is active)
    k0 = int(np.argmin(fv))
    u_free, f_free = (_polish(fc, grid_u[k0]) if method == "multistart"
                      else (grid_u[k0], float(fv[k0])))
    g_free = float(gc.unit(u_free)[0])
    free = Optimum(from_unit(u_free, b)[0], float(f_free), method, fc.n)
    if not mask.any():
        if lo is not None and hi is not None:
            reach = (f"the predicted values range over [{gv.min():.6g}, {gv.max():.6g}]"
                     f" ({len(gv)} grid points, none inside)")
        elif lo is not None:
            reach = f"the largest predicted value is {gv.max():.6g}"
        else:
            reach = f"the smallest predicted value is {gv.min():.6g}"
        raise SurrogateError(f"no point satisfies {what}: {reach}")

    idx = np.flatnonzero(mask)
    order = idx[np.argsort(fv[idx], kind="stable")]
    cands = [(float(fv[order[0]]), grid_u[order[0]], float(gv[order[0]]))]
    if feasible(g_free):
        cands.append((float(f_free), u_free, g_free))
    if method == "multistart":
        fs = max(float(np.ptp(fv)), 1e-300)
        gs = float(np.ptp(gv)) or max(float(np.max(np.abs(gv))), 1e-300)
        margin = 1e-9  # aim slightly inside, in units of the range of g
        cons = []
        if lo is not None:
            cons.append({"type": "ineq", "fun": lambda u: (gc.scalar(u) - lo) / gs - margin})
        if hi is not None:
            cons.append({"type": "ineq", "fun": lambda u: (hi - gc.scalar(u)) / gs - margin})
        f_ref = float(fv[order[0]])
        starts = [grid_u[i] for i in order[:n_starts]] + list(rng.random((n_starts // 2, d)))
        for u0 in starts:
            u0 = np.asarray(u0, dtype=float)
            with np.errstate(all="ignore"):
                res = optimize.minimize(lambda u: (fc.scalar(u) - f_ref) / fs, u0, method="SLSQP",
                                        bounds=[(0.0, 1.0)] * d, constraints=cons,
                                        options={"maxiter": 200, "ftol": 1e-14, "eps": 1e-6})
            u = np.clip(res.x, 0.0, 1.0)
            gu = float(gc.unit(u)[0])
            if not feasible(gu):
                g0 = float(gc.unit(u0)[0])
                if not feasible(g0):
                    continue  # random start, infeasible polish: drop
                t_in, t_out = 1.0, 0.0  # u(t) = u + t (u0 − u): t=1 feasible, t=0 not
                for _ in range(50):
                    t = 0.5 * (t_in + t_out)
                    if feasible(gc.unit(u + t * (u0 - u))[0]):
                        t_in = t
                    else:
                        t_out = t
                u = u + t_in * (u0 - u)
                gu = float(gc.unit(u)[0])
            cands.append((float(fc.unit(u)[0]), u, gu))
    val, u_best, g_best = min(cands, key=lambda c: c[0])
    return ConstrainedOptimum(from_unit(u_best, b)[0], float(val), method, fc.n,
                              constraint_value=float(g_best), g_min=lo, g_max=hi,
                              active=not bool(feasible(g_free)), unconstrained=free,
                              unconstrained_constraint_value=g_free)


def surrogate_minimum(surrogate, method: str = "multistart", bounds=None, seed: int | None = 0,
                      **kwargs) -> Optimum:
    """Minimum of a fitted surrogate's prediction within ``bounds`` (default: its own bounds)."""
    b = surrogate.bounds if bounds is None else check_bounds(bounds)
    if getattr(surrogate, "constant_output", False):
        raise SurrogateError(f"output '{surrogate.output_name}' is constant over the training samples: "
                             f"every point is a minimum, there is no optimum to report")
    if b.shape[0] != surrogate.n_inputs:
        raise SurrogateError(f"bounds for {b.shape[0]} inputs, surrogate has {surrogate.n_inputs}")
    return minimise(surrogate.predict, b, method=method, seed=seed, **kwargs)


__all__ = ["Optimum", "ConstrainedOptimum", "METHODS", "CONSTRAINED_METHODS", "grid_minimum",
           "multistart_minimum", "pso_minimum", "minimise",
           "conditional_argmin", "constrained_minimum", "surrogate_minimum", "to_unit"]
