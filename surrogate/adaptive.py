r"""Adaptive infill (beyond the paper): the minimum of an expensive function by Kriging rounds.

:func:`adaptive_minimum` starts from a Latin hypercube (:func:`~surrogate.design.latin_hypercube`)
and adds points by expected improvement or largest MSE (:func:`~surrogate.infill.propose_infill`)
until the surrogate's optimum stops moving. It knows nothing of railways: ``evaluate`` maps
points (m, d) [input units] to values (m,) [output units], NaN for a failed evaluation.

Rounds (r = 1, 2, …):

1. fit a :class:`~surrogate.kriging.KrigingSurrogate` on every *complete* point evaluated so far
   (NaN values are left out of the fit and reported), with the design box as its unit box;
2. its optimum ``x*_r`` (:func:`~surrogate.optimise.surrogate_minimum`, seeded multistart);
   movement ``Δ_r = |x*_r − x*_{r−1}|`` per input (none at r = 1); leave-one-out RMSE (closed form);
3. **stop rule** — stop at round r with reason

   * ``converged``: the optimum moved less than the tolerance in the last ``patience`` rounds
     (default 1: between the last two rounds). A round r ≥ 2 is *within tolerance* when
     ``Δ_r,j < tolerance_j`` for every input j (strictly less, in input units) and its fit holds
     at least one complete point the fit of round r − 1 did not (a round whose new points all
     failed fits the same data again and does not count);
   * ``max_runs``: else, when ``max_runs`` points have been evaluated (failed ones count: each is a
     run that was paid for);
   * ``no_candidates``: else, when the infill finds no candidate far enough from the points;

   otherwise propose ``min(batch, max_runs − n)`` points (the "kriging believer" batch of
   :func:`propose_infill`, at least ``min_distance`` from every point, failed ones included),
   evaluate them, next round.
4. ``too_few_complete`` (fewer than d + 2 complete points: no fit) and ``constant_output`` (all
   complete values equal: no optimum) stop at once.

Proposed points are rounded to ``digits`` significant digits before evaluation (the sweep's
own rounding), so the points fitted are exactly the points evaluated. Deterministic for a given
``seed`` and values: the LHS, the optimiser (seed ``seed``) and the infill candidates of round r
(seed drawn from ``SeedSequence([seed, r])``) are seeded, SMT's likelihood search uses its own
seed, and the surrogate work runs with one BLAS thread (threadpoolctl, when installed): on a busy
machine BLAS threads make each fit several times slower.

Options are declared SMT-style in :data:`ADAPTIVE_OPTIONS`; bad ones raise
:class:`~surrogate.errors.SurrogateError`.
"""
from __future__ import annotations

import contextlib
import math
from dataclasses import dataclass
from typing import Any, Callable

import numpy as np

from .design import LHS_CRITERIA, check_bounds, latin_hypercube
from .errors import SurrogateError
from .infill import CRITERIA, propose_infill
from .kriging import Option

__all__ = ["ADAPTIVE_OPTIONS", "STOP_REASONS", "AdaptiveRound", "AdaptiveResult", "adaptive_minimum",
           "round_significant"]

ADAPTIVE_OPTIONS: dict[str, Option] = {
    "n_initial": Option(12, None, (int,), "size of the initial Latin hypercube (>= number of inputs + 2)"),
    "criterion": Option("ei", CRITERIA, (str,), "infill criterion: ei (expected improvement of the "
                                                "minimum) or mse (largest predicted variance)"),
    "batch": Option(1, None, (int,), "points proposed and evaluated per round (>= 1)"),
    "tolerance": Option((0.002, 10.0), None, (list, tuple, np.ndarray),
                        "stop when the optimum moves by less than this per input [input units]"),
    "max_runs": Option(40, None, (int,), "most points evaluated in all, failed ones included "
                                         "(>= n_initial)"),
    "seed": Option(0, None, (int,), "seed of the LHS, the optimiser and the infill candidates"),
    "lhs_criterion": Option("ese", LHS_CRITERIA, (str,), "SMT LHS criterion of the initial design"),
    "patience": Option(1, None, (int,), "consecutive rounds within tolerance that stop (1: the optimum "
                                        "moved less than the tolerance once)"),
    "n_starts": Option(12, None, (int,), "starts of the multistart search of each round's optimum "
                                         "(surrogate_minimum; half on a coarse grid, half seeded random)"),
    "min_distance": Option(None, None, (float, int, type(None)), "least distance of an infill point from "
                           "the points (unit box; None: propose_infill's 0.5 n^(-1/d))"),
    "n_candidates": Option(2000, None, (int,), "random infill candidates per round (plus a grid; "
                                               "propose_infill)"),
    "digits": Option(12, None, (int, type(None)), "significant digits of the evaluated points (None: "
                                                  "not rounded)"),
}

#: why the rounds stopped (see the module docstring)
STOP_REASONS = ("converged", "max_runs", "no_candidates", "too_few_complete", "constant_output")


@dataclass(frozen=True)
class AdaptiveRound:
    """One round: the fit on the complete points so far and its optimum.

    ``added``: indices (into :attr:`AdaptiveResult.points`) of the points new in this round (round 1:
    the initial LHS); ``optimum`` (d,) [input units] and ``value`` [output units] of the surrogate
    (None when there is none); ``movement`` ``|x*_r − x*_{r−1}|`` (d,) [input units], None in round
    1; ``within_tolerance``: every movement below the tolerance and new complete points in the fit
    (the stop rule); ``loo_rmse`` [output units] the closed-form leave-one-out RMSE of the fit."""

    index: int
    added: tuple[int, ...]
    n_runs: int
    n_complete: int
    optimum: np.ndarray | None
    value: float | None
    movement: np.ndarray | None
    within_tolerance: bool
    loo_rmse: float


@dataclass(frozen=True)
class AdaptiveResult:
    """The points evaluated (in order), their values (NaN: failed), the rounds and why they
    stopped; ``surrogate`` is the last fit (None without one)."""

    points: np.ndarray
    values: np.ndarray
    rounds: tuple[AdaptiveRound, ...]
    stop_reason: str
    options: dict
    surrogate: Any = None

    @property
    def n_runs(self) -> int:
        return int(self.points.shape[0])

    @property
    def failed(self) -> np.ndarray:
        """Indices of the failed points (NaN values)."""
        return np.flatnonzero(np.isnan(self.values))

    @property
    def optimum(self) -> np.ndarray | None:
        return None if not self.rounds or self.rounds[-1].optimum is None else self.rounds[-1].optimum

    @property
    def value(self) -> float | None:
        return None if not self.rounds else self.rounds[-1].value

    def runs_to_reach(self, target, tolerance=None) -> int | None:
        """The run count of the first round from which on every round's optimum lies within
        ``tolerance`` (default: the stop tolerance) of ``target`` per input; None if the last one
        does not."""
        tol = np.asarray(self.options["tolerance"] if tolerance is None else tolerance, dtype=float)
        target = np.asarray(target, dtype=float)
        n = None
        for r in self.rounds:
            ok = r.optimum is not None and bool(np.all(np.abs(r.optimum - target) < tol))
            n = (r.n_runs if n is None else n) if ok else None
        return n

    def as_json(self) -> dict:
        """Plain data (JSON-ready): options, stop reason, points, values, failed, rounds."""
        def arr(a):
            return None if a is None else [float(v) for v in np.ravel(a)]

        def num(v):
            return None if v is None or not math.isfinite(v) else float(v)

        return {"options": {k: (list(v) if isinstance(v, (tuple, np.ndarray)) else v)
                            for k, v in self.options.items()},
                "stop_reason": self.stop_reason, "n_runs": self.n_runs,
                "n_failed": int(self.failed.size), "failed": [int(i) for i in self.failed],
                "optimum": arr(self.optimum), "value": num(self.value),
                "points": [arr(p) for p in self.points], "values": [num(v) for v in self.values],
                "rounds": [{"round": r.index, "added": list(r.added), "n_runs": r.n_runs,
                            "n_complete": r.n_complete, "optimum": arr(r.optimum), "value": num(r.value),
                            "movement": arr(r.movement), "within_tolerance": r.within_tolerance,
                            "loo_rmse": num(r.loo_rmse)} for r in self.rounds]}


def round_significant(x, digits: int | None) -> np.ndarray:
    """``x`` rounded to ``digits`` significant digits per element (as ``float(f"{v:.{digits}g}")``);
    unchanged for None."""
    x = np.asarray(x, dtype=float)
    if digits is None:
        return x.copy()
    return np.vectorize(lambda v: float(f"{v:.{digits}g}"), otypes=[float])(x)


def _int_option(name: str, value, minimum: int) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < minimum:
        raise SurrogateError(f"adaptive option {name} must be an integer >= {minimum}, got {value!r}")
    return int(value)


def _check(d: int, n_initial, criterion, batch, tolerance, max_runs, seed, lhs_criterion, digits,
           patience, n_starts, min_distance, n_candidates) -> dict:
    n_initial = _int_option("n_initial", n_initial, d + 2)
    patience = _int_option("patience", patience, 1)
    n_starts = _int_option("n_starts", n_starts, 1)
    n_candidates = _int_option("n_candidates", n_candidates, 10)
    if min_distance is not None:
        if isinstance(min_distance, bool) or not isinstance(min_distance, (int, float, np.integer, np.floating)) \
                or not (0 <= min_distance < 1):
            raise SurrogateError(f"adaptive option min_distance must be a number in [0, 1) (unit box) or "
                                 f"None, got {min_distance!r}")
        min_distance = float(min_distance)
    batch = _int_option("batch", batch, 1)
    max_runs = _int_option("max_runs", max_runs, n_initial)
    seed = _int_option("seed", seed, 0)
    if criterion not in CRITERIA:
        raise SurrogateError(f"adaptive option criterion must be one of {', '.join(CRITERIA)}, got {criterion!r}")
    if lhs_criterion not in LHS_CRITERIA:
        raise SurrogateError(f"adaptive option lhs_criterion must be one of {', '.join(LHS_CRITERIA)}, "
                             f"got {lhs_criterion!r}")
    if digits is not None:
        digits = _int_option("digits", digits, 1)
    try:
        tol = np.atleast_1d(np.asarray(tolerance, dtype=float))
    except (TypeError, ValueError):
        raise SurrogateError(f"adaptive option tolerance must be numbers, got {tolerance!r}") from None
    if tol.ndim != 1 or tol.size != d:
        raise SurrogateError(f"adaptive option tolerance has {tol.size} values for {d} inputs")
    if not np.all(np.isfinite(tol)) or np.any(tol <= 0):
        raise SurrogateError(f"adaptive option tolerance must be positive and finite, got {tol.tolist()}")
    return {"n_initial": n_initial, "criterion": criterion, "batch": batch, "tolerance": tuple(tol.tolist()),
            "max_runs": max_runs, "seed": seed, "patience": patience, "n_starts": n_starts,
            "min_distance": min_distance, "n_candidates": n_candidates, "lhs_criterion": lhs_criterion,
            "digits": digits}


@contextlib.contextmanager
def one_blas_thread():
    """Limit BLAS to one thread (threadpoolctl; no-op without it). Small Kriging matrices gain
    nothing from threads, and on a busy machine waiting BLAS threads slow each fit ~15×."""
    try:
        import scipy.linalg  # noqa: F401 - load scipy's BLAS before limiting the loaded libraries
        from smt.surrogate_models import KRG  # noqa: F401
        from threadpoolctl import threadpool_limits
    except ImportError:   # pragma: no cover - threadpoolctl comes with SMT's scikit-learn
        yield
        return
    with threadpool_limits(limits=1, user_api="blas"):
        yield


def _evaluate(evaluate: Callable, pts: np.ndarray) -> np.ndarray:
    vals = np.asarray(evaluate(pts.copy()), dtype=float).ravel()
    if vals.size != pts.shape[0]:
        raise SurrogateError(f"evaluate returned {vals.size} values for {pts.shape[0]} points")
    if np.any(np.isinf(vals)):
        i = int(np.flatnonzero(np.isinf(vals))[0])
        raise SurrogateError(f"evaluate returned an infinite value for point {i}; use NaN for a failed run")
    return vals


def adaptive_minimum(evaluate: Callable[[np.ndarray], np.ndarray], bounds, *, n_initial: int = 12,
                     criterion: str = "ei", batch: int = 1, tolerance=(0.002, 10.0), max_runs: int = 40,
                     seed: int = 0, patience: int = 1, n_starts: int = 12, min_distance: float | None = None,
                     n_candidates: int = 2000, lhs_criterion: str = "ese", digits: int | None = 12,
                     kriging: dict | None = None,
                     on_round: Callable[[AdaptiveRound], None] | None = None) -> AdaptiveResult:
    """Minimise ``evaluate`` over the box ``bounds`` (d, 2) [input units] by Kriging rounds (stop
    rule: module docstring).

    ``evaluate(points (m, d)) -> values (m,)`` [output units], NaN = failed (left out of the fit,
    reported in :attr:`AdaptiveResult.failed`); ``tolerance`` (d,) [input units]; ``kriging``: options
    of :class:`KrigingSurrogate` (default: the paper's constant / squared exponential);
    ``on_round(round)`` is called after each round (e.g. to save progress)."""
    from .kriging import KrigingSurrogate
    from .optimise import surrogate_minimum

    if not callable(evaluate):
        raise SurrogateError("evaluate must be a callable: points (m, d) -> values (m,)")
    b = check_bounds(bounds)
    d = b.shape[0]
    opts = _check(d, n_initial, criterion, batch, tolerance, max_runs, seed, lhs_criterion, digits, patience,
                  n_starts, min_distance, n_candidates)
    kopts = dict(kriging or {})
    KrigingSurrogate(**kopts)          # validates the Kriging options before anything is evaluated
    tol = np.asarray(opts["tolerance"])
    with one_blas_thread():
        x0 = round_significant(latin_hypercube(b, opts["n_initial"], seed=opts["seed"],
                                               criterion=opts["lhs_criterion"]), opts["digits"])
    X, y = x0, _evaluate(evaluate, x0)
    rounds: list[AdaptiveRound] = []
    added = tuple(range(len(y)))
    prev_opt, prev_complete, sm, streak = None, 0, None, 0
    stop = None
    while stop is None:
        ok = np.isfinite(y)
        n_complete = int(ok.sum())
        opt = value = move = None
        loo = math.nan
        within = False
        if n_complete < d + 2:
            stop = "too_few_complete"
        else:
            with one_blas_thread():
                with _quiet():
                    sm = KrigingSurrogate(**kopts).fit(X[ok], y[ok], bounds=b)
                if sm.constant_output:
                    stop = "constant_output"
                else:
                    o = surrogate_minimum(sm, seed=opts["seed"], n_starts=opts["n_starts"])
                    opt, value = np.asarray(o.x, dtype=float), float(o.value)
                    loo = float(sm.loo().rmse)
            if opt is not None and prev_opt is not None:
                move = np.abs(opt - prev_opt)
                within = bool(n_complete > prev_complete and np.all(move < tol))
        streak = streak + 1 if within else 0
        if stop is None:
            if streak >= opts["patience"]:
                stop = "converged"
            elif len(y) >= opts["max_runs"]:
                stop = "max_runs"
        new = None
        if stop is None:
            k = min(opts["batch"], opts["max_runs"] - len(y))
            r_seed = int(np.random.SeedSequence([opts["seed"], len(rounds) + 1]).generate_state(1)[0])
            with one_blas_thread():
                new = propose_infill(sm, k, criterion=opts["criterion"], bounds=b, seed=r_seed,
                                     exclude=X[~ok], min_distance=opts["min_distance"],
                                     n_candidates=opts["n_candidates"])
            new = round_significant(new, opts["digits"])
            if new.shape[0] == 0:
                stop = "no_candidates"
        rnd = AdaptiveRound(len(rounds) + 1, added, len(y), n_complete, opt, value, move, within, loo)
        rounds.append(rnd)
        if on_round is not None:
            on_round(rnd)
        if stop is None:
            prev_opt, prev_complete = opt, n_complete
            added = tuple(range(len(y), len(y) + new.shape[0]))
            X, y = np.vstack([X, new]), np.concatenate([y, _evaluate(evaluate, new)])
    return AdaptiveResult(X, y, tuple(rounds), stop, opts, sm)


@contextlib.contextmanager
def _quiet():
    """The fit's SurrogateWarning (a constant output) is a stop reason here, not a warning."""
    import warnings

    from .errors import SurrogateWarning

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SurrogateWarning)
        yield
