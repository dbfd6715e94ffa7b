"""Tests of the surrogate package: Kriging on the paper's Table 3 → Table 4, optimum, LOO, designs,
infill, table validation. Reference numbers: domain brief §11 (SMT 2.15.0)."""
from __future__ import annotations

import numpy as np
import pytest
from conftest import require_reference

from railwear.surrogate import (KrigingSurrogate, SurrogateError, blup, centered_l2_discrepancy,
                       check_bounds, conditional_argmin, constrained_minimum,
                       expected_improvement, explicit_points,
                       full_grid, gls_fit, grid_minimum, kriging_mse, latin_hypercube,
                       make_design, multistart_minimum, point_arrays, propose_infill,
                       pso_minimum, read_table, resolve_column, surrogate_minimum, to_unit,
                       training_arrays, uniform_design)

BOUNDS = np.array([[0.94, 1.05], [298.0, 798.0]])


# ------------------------------------------------------------------------------ paper fixtures
@pytest.fixture(scope="module")
def table3():
    return read_table(require_reference("paper", "table3_wear_area.csv"))


@pytest.fixture(scope="module")
def table4():
    return read_table(require_reference("paper", "table4_validation.csv"))


@pytest.fixture(scope="module")
def paper_model(table3):
    return KrigingSurrogate.from_table(table3, ["a", "k_outer_kN_per_m"], "wear_area_mm2")


def test_table3_reproduces_table4_kriging(paper_model, table4):
    X, names, ksm = point_arrays(table4, ["a", "k_outer_kN_per_m"], "wear_area_ksm_mm2")
    val = paper_model.validate(X, ksm)
    # the paper's own Kriging column within 3 %
    assert np.all(np.abs(val.error_percent) < 3.0), val.error_percent
    # SMT 2.15.0 reproduction numbers of the brief §11.2 (given to 3 decimals)
    np.testing.assert_allclose(val.predicted, [1.071, 1.105, 0.766, 0.807, 0.711], atol=6e-4)
    # against the paper's "simulation" column the model is as good as the paper's KSM (≤ 6 %)
    _, _, sim = point_arrays(table4, ["a", "k_outer"], "wear_area_sim_mm2")
    assert np.all(np.abs(100 * (val.predicted - sim) / sim) < 6.0)
    assert np.all(val.mse >= 0) and val.mse[0] < 1e-10  # row 1 is a Table 3 grid point


def test_brief_test_vector(paper_model):
    assert paper_model.predict([1.026, 528.8])[0] == pytest.approx(0.77, abs=0.006)


def test_optimum_is_s1002a103_at_soft_springs(paper_model):
    opt = surrogate_minimum(paper_model, method="multistart", seed=0)
    assert 1.02 <= opt.x[0] <= 1.04
    # "k_outer at the lower bound": within 2 % of the range of 298 kN/m (the Kriging minimum
    # lies ≈ 6 kN/m inside the box, 0.05 % lower than on the bound)
    assert 298.0 <= opt.x[1] <= 298.0 + 0.02 * 500.0
    assert opt.value == pytest.approx(0.553, abs=0.003)
    oracle = grid_minimum(paper_model.predict, BOUNDS, n=401)
    assert opt.value <= oracle.value + 1e-9
    assert opt.value == pytest.approx(oracle.value, rel=1e-3)
    assert np.all(np.abs(opt.x - oracle.x) <= 2 * (BOUNDS[:, 1] - BOUNDS[:, 0]) / 400)  # 2 grid steps
    pso = pso_minimum(paper_model.predict, BOUNDS, seed=3)
    assert pso.value == pytest.approx(oracle.value, rel=1e-3)
    np.testing.assert_allclose(pso.x, opt.x, rtol=1e-3)
    # reproducible with a seed
    again = pso_minimum(paper_model.predict, BOUNDS, seed=3)
    np.testing.assert_array_equal(again.x, pso.x)


def test_optimum_line_over_a(paper_model):
    arg, val = conditional_argmin(paper_model.predict, BOUNDS, [298.0, 498.0, 798.0])
    np.testing.assert_allclose(arg, [1.034, 1.034, 1.033], atol=1e-3)
    assert np.all(np.diff(val) > 0)  # wear rises with k_outer along the optimum line


def test_predictor_and_mse_are_eqs_13_and_14(paper_model):
    pts = np.array([[0.981, 540.4], [1.026, 528.8], [0.945, 790.0], [1.049, 300.0]])
    R, F, Yn, ym, ys = paper_model.training_matrices()
    r, f = paper_model.correlation_terms(pts)
    beta, s2 = gls_fit(R, F, Yn)
    np.testing.assert_allclose(blup(r, f, R, F, Yn, beta) * ys + ym, paper_model.predict(pts),
                               rtol=1e-8)
    mse = kriging_mse(r, f, R, F, s2) * ys**2
    np.testing.assert_allclose(mse, paper_model.mse(pts), rtol=1e-6)
    # constant trend: corrected Eq. 14 written out, denominator 1ᵀR⁻¹1
    one = np.ones(len(Yn))
    Ri = np.linalg.inv(R)
    eq14 = s2 * ys**2 * (1 - np.einsum("mi,ij,mj->m", r, Ri, r)
                         + (1 - r @ Ri @ one) ** 2 / (one @ Ri @ one))
    np.testing.assert_allclose(eq14, paper_model.mse(pts), rtol=1e-6)
    np.testing.assert_allclose(np.sqrt(paper_model.mse(pts)), paper_model.rmse(pts))
    assert paper_model.sigma2 == pytest.approx(s2 * ys**2, rel=1e-10)  # Eq. 12 (/n) as in SMT
    # interpolation: zero MSE and exact values at the samples
    np.testing.assert_allclose(paper_model.predict(paper_model.X[:5]), paper_model.y[:5], atol=1e-6)
    assert np.all(paper_model.mse(paper_model.X[:5]) < 1e-10)


def test_loo_closed_form(paper_model):
    loo = paper_model.loo()
    assert np.isfinite(loo.rmse) and loo.rmse > 0
    assert loo.rmse == pytest.approx(0.0437, rel=0.05)  # SMT 2.15.0, squar_exp, constant
    assert loo.rmse == pytest.approx(np.sqrt(np.mean(loo.residuals**2)))
    assert np.all(loo.mse > 0)
    # closed form == explicit re-estimation of β without sample i (θ, σ² fixed)
    R, F, Yn, ym, ys = paper_model.training_matrices()
    n = len(Yn)
    for i in (0, 17, 40, 71):
        keep = np.arange(n) != i
        Rk = R[np.ix_(keep, keep)]
        beta, _ = gls_fit(Rk, F[keep], Yn[keep])
        pred = blup(R[i, keep][None], F[i:i + 1], Rk, F[keep], Yn[keep], beta)[0] * ys + ym
        assert loo.predictions[i] == pytest.approx(pred, rel=1e-7)


def _toy(n_side=4):
    X = full_grid([[0.0, 2.0], [-1.0, 1.0]], n_side)
    y = np.sin(2 * X[:, 0]) + 0.5 * X[:, 1] ** 2
    return X, y


def test_loo_refit_small_table():
    X, y = _toy(4)
    sm = KrigingSurrogate(n_start=2).fit(X, y)
    refit, closed = sm.loo("refit"), sm.loo()
    assert np.all(np.isfinite(refit.residuals)) and refit.rmse > 0
    assert 0.2 < refit.rmse / closed.rmse < 5.0
    with pytest.raises(SurrogateError):
        sm.loo("jackknife")


@pytest.mark.parametrize("poly", ["constant", "linear"])
@pytest.mark.parametrize("corr", ["squar_exp", "matern52", "matern32"])
def test_options_fit_table3(table3, table4, poly, corr):
    sm = KrigingSurrogate.from_table(table3, ["a", "k_outer"], "wear_area", poly=poly, corr=corr,
                                    n_start=4)  # same θ as the default 10 starts, faster
    X, _, ksm = point_arrays(table4, ["a", "k_outer"], "wear_area_ksm")
    val = sm.validate(X, ksm)
    assert np.all(np.abs(val.error_percent) < 6.0)  # measured worst: 5.6 % (matern32, linear)
    assert np.isfinite(sm.loo().rmse)
    assert sm.theta.shape == (2,) and np.all(sm.theta > 0)


def _wear_like(X):
    """A smooth response of the study's size (mm²): a minimum at x0 = 0.6, a slope in x1."""
    return 2.2 + 0.3 * (X[:, 0] - 0.6) ** 2 + 0.05 * X[:, 1]


@pytest.mark.parametrize("seed", [0, 1])
def test_fitted_noise_is_the_samples_scatter_and_is_filtered_out(seed):
    """Samples of a known response plus N(0, 0.03²) noise (the study's run-to-run scatter, ~1.4 %):
    the fitted noise std is the true one within 30 % (49 samples: its sampling error is ~10 %),
    and the fitted-noise surface is closer to the noise-free response than the samples are: its
    RMS error over a fine grid is below half the noise std (measured 0.005–0.014 mm² over 14 seeds
    and two grids), where the interpolating surface has the whole noise at every sample."""
    g = full_grid([[0.0, 1.0], [0.0, 1.0]], 7)
    y = _wear_like(g) + np.random.default_rng(seed).normal(0.0, 0.03, len(g))
    fitted = KrigingSurrogate(noise="fitted", n_start=3).fit(g, y)
    interp = KrigingSurrogate(n_start=3).fit(g, y)
    assert 0.7 < fitted.noise_std / 0.03 < 1.3 and fitted.noise_std ** 2 == pytest.approx(fitted.noise_variance)
    assert interp.noise_variance == 0.0
    np.testing.assert_array_equal(interp.fitted_values(), y)   # error at a sample: the noise
    np.testing.assert_allclose(interp.predict(g), y, atol=1e-6)
    fine = full_grid([[0.0, 1.0], [0.0, 1.0]], 41)
    assert np.sqrt(np.mean((fitted.predict(fine) - _wear_like(fine)) ** 2)) < 0.5 * 0.03
    # the smoothed values at the samples scatter about the samples by about the noise
    assert 0.6 < np.std(fitted.fitted_values() - y) / 0.03 < 1.3
    # s² is the noise-free response's variance, and the covariance's diagonal (infill) is s²
    np.testing.assert_allclose(np.diag(fitted.covariance(fine[:25])), fitted.mse(fine[:25]),
                               rtol=1e-9, atol=1e-15)
    assert fitted.summary()["options"]["noise"] == "fitted"
    assert fitted.summary()["options"]["hyper_opt"] == "Cobyla"   # the optimiser that ran


def test_fitted_noise_on_noise_free_samples_interpolates():
    """No scatter, no noise: τσ² at SMT's lower bound, the samples reproduced to 1e-6 mm²."""
    g = full_grid([[0.0, 1.0], [0.0, 1.0]], 7)
    sm = KrigingSurrogate(noise="fitted", n_start=3).fit(g, _wear_like(g))
    assert sm.noise_variance < 1e-8 * np.var(_wear_like(g))
    np.testing.assert_allclose(sm.fitted_values(), _wear_like(g), atol=1e-6)


def test_fit_is_reproducible():
    X, y = _toy(4)
    a = KrigingSurrogate(seed=7, n_start=3).fit(X, y)
    b = KrigingSurrogate(seed=7, n_start=3).fit(X, y)
    np.testing.assert_array_equal(a.theta, b.theta)


def test_bad_options_and_inputs():
    for opts in ({"poly": "cubic"}, {"corr": "gauss"}, {"nugget": -1.0}, {"theta0": [0.0]},
                 {"noise": "white"}, {"noise": True},
                 {"theta_bounds": [5, 1]}, {"n_start": 0}, {"foo": 1}, {"seed": "x"}):
        with pytest.raises(SurrogateError):
            KrigingSurrogate(**opts)
    sm = KrigingSurrogate()
    with pytest.raises(SurrogateError, match="not fitted"):
        sm.predict([[0.0, 0.0]])
    X, y = _toy(3)
    with pytest.raises(SurrogateError):
        sm.fit(X[:3], y[:3])  # fewer than d + 2
    with pytest.raises(SurrogateError):
        sm.fit(np.vstack([X, X[:1]]), np.append(y, 0.0))  # duplicate
    with pytest.raises(SurrogateError):
        sm.fit(X, y, bounds=[[0, 1]])
    sm.fit(X, y)
    with pytest.raises(SurrogateError):
        sm.predict([[0.0, 0.0, 1.0]])
    with pytest.raises(SurrogateError):
        sm.predict([[np.nan, 0.0]])


# ------------------------------------------------------------------------------ designs
def test_full_grid_matches_table3_layout(table3):
    X, _, _, _ = training_arrays(table3, ["a", "k_outer"], "wear_area")
    g = full_grid(BOUNDS, [12, 6])
    assert g.shape == (72, 2)
    np.testing.assert_allclose(g, X, atol=1e-12)  # same points, same row order
    assert full_grid(BOUNDS, 3).shape == (9, 2)
    with pytest.raises(SurrogateError):
        full_grid(BOUNDS, [12])
    with pytest.raises(SurrogateError):
        full_grid(BOUNDS, 1)


def _one_per_stratum(u, n):
    return all(sorted(np.floor(u[:, j] * n).astype(int).tolist()) == list(range(n))
               for j in range(u.shape[1]))


def test_uniform_design():
    d = uniform_design(BOUNDS, 13)
    assert d.shape == (13, 2)
    u = to_unit(d, BOUNDS)
    assert np.all((u > 0) & (u < 1)) and _one_per_stratum(u, 13)
    np.testing.assert_array_equal(d, uniform_design(BOUNDS, 13))  # deterministic
    np.testing.assert_array_equal(d, uniform_design(BOUNDS, 13, seed=5))  # exhaustive search
    # large design: seeded subset of the shifts, reproducible for a seed
    big = uniform_design([[0, 1]] * 3, 30, seed=4, max_shifts=50)
    np.testing.assert_array_equal(big, uniform_design([[0, 1]] * 3, 30, seed=4, max_shifts=50))
    assert big.shape == (30, 3) and _one_per_stratum(big, 30)
    # more uniform than SMT's optimised (ESE) Latin hypercubes (centred L2 discrepancy 0.044)
    cd_lhs = [centered_l2_discrepancy(to_unit(latin_hypercube(BOUNDS, 13, seed=s), BOUNDS))
              for s in range(3)]
    assert centered_l2_discrepancy(u) == pytest.approx(0.0437, abs=5e-4)
    assert centered_l2_discrepancy(u) < min(cd_lhs)


def test_centered_l2_discrepancy_is_scipys_cd():
    """CD2 is the root of scipy's centred discrepancy (method "CD" gives CD2²): Hickernell's
    closed form on random points."""
    from scipy.stats import qmc

    u = np.random.default_rng(0).random((17, 3))
    n, d = u.shape
    z = np.abs(u - 0.5)
    t2 = 2.0 / n * np.sum(np.prod(1 + 0.5 * z - 0.5 * z**2, axis=1))
    diff = np.abs(u[:, None, :] - u[None, :, :])
    t3 = np.sum(np.prod(1 + 0.5 * z[:, None, :] + 0.5 * z[None, :, :] - 0.5 * diff, axis=2)) / n**2
    cd2 = centered_l2_discrepancy(u)
    assert cd2 == pytest.approx(np.sqrt((13.0 / 12.0) ** d - t2 + t3), rel=1e-12)
    assert cd2 ** 2 == pytest.approx(qmc.discrepancy(u, method="CD"), rel=1e-12)


def test_uniform_design_ties_keep_the_first_candidate():
    """In 1-D every shift gives the same points (equal discrepancy up to rounding): the first
    candidate (generator 1, no shift) is returned, whatever the rounding of the sum."""
    np.testing.assert_allclose(uniform_design([[0.0, 1.0]], 5).ravel(), [0.3, 0.5, 0.7, 0.9, 0.1])


def test_latin_hypercube():
    a = latin_hypercube(BOUNDS, 20, seed=1)
    assert a.shape == (20, 2)
    assert np.all(a >= BOUNDS[:, 0]) and np.all(a <= BOUNDS[:, 1])
    assert _one_per_stratum(to_unit(a, BOUNDS), 20)
    np.testing.assert_array_equal(a, latin_hypercube(BOUNDS, 20, seed=1))
    assert not np.array_equal(a, latin_hypercube(BOUNDS, 20, seed=2))
    with pytest.raises(SurrogateError):
        latin_hypercube(BOUNDS, 20, criterion="best")


def test_explicit_points_and_bounds():
    p = explicit_points(BOUNDS, [[0.97, 498.0], [1.05, 298.0]])
    assert p.shape == (2, 2)
    with pytest.raises(SurrogateError, match="outside"):
        explicit_points(BOUNDS, [[1.06, 498.0]])
    with pytest.raises(SurrogateError):
        explicit_points(BOUNDS, [[1.0, 498.0, 3.0]])
    for bad in ([[1, 0]], [[0, np.inf]], [[0, 1, 2]]):
        with pytest.raises(SurrogateError):
            check_bounds(bad)
    assert make_design("full", BOUNDS, levels=[2, 3]).shape == (6, 2)
    assert make_design("lhs", BOUNDS, n=5, seed=0).shape == (5, 2)
    assert make_design("uniform", BOUNDS, n=7).shape == (7, 2)
    assert make_design("explicit", BOUNDS, points=[[1.0, 500.0]]).shape == (1, 2)
    with pytest.raises(SurrogateError):
        make_design("sobol", BOUNDS, n=8)


# ------------------------------------------------------------------------------ optimiser
def test_optimisers_on_analytic_functions():
    b = [[-2.0, 2.0], [-1.0, 3.0]]

    def f(x):  # minimum 0 at (1, 1) inside; second basin near (−1, 1)
        return (x[:, 0] ** 2 - 1) ** 2 + 0.3 * (x[:, 0] - 1) ** 2 + (x[:, 1] - 1) ** 2

    for opt in (multistart_minimum(f, b, seed=0), pso_minimum(f, b, seed=0)):
        np.testing.assert_allclose(opt.x, [1.0, 1.0], atol=1e-4)
        assert opt.value < 1e-8

    def g(x):  # minimum on the boundary x0 = 2
        return -x[:, 0] + (x[:, 1] - 0.5) ** 2

    for opt in (multistart_minimum(g, b, seed=1), pso_minimum(g, b, seed=1)):
        np.testing.assert_allclose(opt.x, [2.0, 0.5], atol=1e-4)
    with pytest.raises(SurrogateError):
        multistart_minimum(f, b, n_starts=0)
    with pytest.raises(SurrogateError):
        pso_minimum(f, b, seed=-1)


def _bowl(x):  # unconstrained minimum 0 at (0.7, 0.3)
    return (x[:, 0] - 0.7) ** 2 + (x[:, 1] - 0.3) ** 2


def _first(x):
    return x[:, 0]


def test_constrained_minimum_analytic():
    b = [[0.0, 1.0], [0.0, 1.0]]
    for method, tol in (("multistart", 1e-3), ("grid", 1e-2)):
        opt = constrained_minimum(_bowl, _first, b, g_min=0.8, method=method, seed=0)
        np.testing.assert_allclose(opt.x, [0.8, 0.3], atol=tol)
        assert opt.active and opt.constraint_value >= 0.8 and opt.g_min == 0.8 and opt.g_max is None
        assert opt.value == pytest.approx(0.01, abs=2 * tol)
        np.testing.assert_allclose(opt.unconstrained.x, [0.7, 0.3], atol=tol)
    # inactive: the unconstrained optimum satisfies g >= 0.5
    opt = constrained_minimum(_bowl, _first, b, g_min=0.5)
    np.testing.assert_allclose(opt.x, [0.7, 0.3], atol=1e-3)
    assert not opt.active and opt.constraint_value == pytest.approx(0.7, abs=1e-3)
    assert opt.value < 1e-8
    # upper bound, and a band
    opt = constrained_minimum(_bowl, _first, b, g_max=0.6)
    np.testing.assert_allclose(opt.x, [0.6, 0.3], atol=1e-3)
    assert opt.active and opt.constraint_value <= 0.6
    opt = constrained_minimum(_bowl, _first, b, g_min=0.2, g_max=0.45)
    np.testing.assert_allclose(opt.x, [0.45, 0.3], atol=1e-3)
    assert opt.active and 0.2 <= opt.constraint_value <= 0.45
    # nonlinear constraint: inside the circle of radius 0.5 → projection of (0.7, 0.3) onto it
    opt = constrained_minimum(_bowl, lambda x: np.hypot(x[:, 0], x[:, 1]), b, g_max=0.5)
    np.testing.assert_allclose(opt.x, 0.5 * np.array([0.7, 0.3]) / np.hypot(0.7, 0.3), atol=1e-3)
    assert opt.constraint_value <= 0.5


def test_constrained_minimum_errors():
    b = [[0.0, 1.0], [0.0, 1.0]]
    with pytest.raises(SurrogateError, match=r"no point satisfies critical_speed_kmh >= 1\.5: "
                                             r"the largest predicted value is 1$"):
        constrained_minimum(_bowl, _first, b, g_min=1.5, name="critical_speed_kmh")
    with pytest.raises(SurrogateError, match="g <= -1: the smallest predicted value is 0"):
        constrained_minimum(_bowl, _first, b, g_max=-1.0)
    for kw, words in ((dict(), "g_min and/or g_max"), (dict(g_min=0.6, g_max=0.4), "> g_max"),
                      (dict(g_min=float("nan")), "finite"), (dict(g_max="x"), "number"),
                      (dict(g_min=0.5, method="pso"), "multistart, grid"),
                      (dict(g_min=0.5, n_starts=0), "n_starts")):
        with pytest.raises(SurrogateError, match=words):
            constrained_minimum(_bowl, _first, b, **kw)
    with pytest.raises(SurrogateError, match="not finite"):
        constrained_minimum(_bowl, lambda x: np.where(x[:, 0] > 0.5, x[:, 0], np.nan), b, g_min=0.0)


# ------------------------------------------------------------------------------ infill
def test_expected_improvement_formula():
    assert expected_improvement([1.0], [1.0], 1.0)[0] == pytest.approx(1 / np.sqrt(2 * np.pi))
    np.testing.assert_allclose(expected_improvement([0.5, 2.0], [0.0, 0.0], 1.0), [0.5, 0.0])
    assert expected_improvement([0.0], [0.04], 1.0)[0] == pytest.approx(1.0, abs=1e-6)


@pytest.mark.parametrize("criterion", ["mse", "ei"])
def test_infill_inside_bounds_and_away(paper_model, criterion):
    k = 5
    pts = propose_infill(paper_model, k, criterion=criterion, seed=2)
    assert pts.shape == (k, 2)
    assert np.all(pts >= BOUNDS[:, 0]) and np.all(pts <= BOUNDS[:, 1])
    u, s = to_unit(pts, BOUNDS), to_unit(paper_model.X, BOUNDS)
    dmin = 0.5 * 72 ** (-1 / 2)
    d_samples = np.sqrt(((u[:, None] - s[None]) ** 2).sum(-1)).min(axis=1)
    assert np.all(d_samples >= dmin - 1e-12)
    d_pair = np.sqrt(((u[:, None] - u[None]) ** 2).sum(-1)) + np.eye(k) * 9
    assert np.all(d_pair >= dmin - 1e-12)
    np.testing.assert_array_equal(pts, propose_infill(paper_model, k, criterion=criterion, seed=2))
    if criterion == "mse":  # well above the typical uncertainty
        ref = paper_model.rmse(latin_hypercube(BOUNDS, 400, seed=0))
        assert np.all(paper_model.rmse(pts) > np.median(ref))
    else:  # first point where improvement of the minimum is likely: the a ≈ 1.03 valley
        assert 1.02 <= pts[0, 0] <= 1.045 and paper_model.predict(pts[:1])[0] < 0.6


def test_infill_errors(paper_model):
    assert propose_infill(paper_model, 0).shape == (0, 2)
    with pytest.raises(SurrogateError):
        propose_infill(paper_model, 2, criterion="pi")
    with pytest.raises(SurrogateError):
        propose_infill(paper_model, -1)


# ------------------------------------------------------------------------------ tables
def _write(tmp_path, text, name="t.csv"):
    p = tmp_path / name
    p.write_text(text)
    return p


def _grid_csv(rows):
    return "# comment\nx1,x2,out_mm2\n" + "".join(f"{a},{b},{c}\n" for a, b, c in rows)


GOOD = [(0, 0, 1.0), (0, 1, 2.0), (1, 0, 1.5), (1, 1, 3.0), (0.5, 0.5, 2.2)]


def _error(tmp_path, text, inputs=("x1", "x2"), output="out_mm2"):
    p = _write(tmp_path, text)
    with pytest.raises(SurrogateError) as exc:
        training_arrays(read_table(p), list(inputs), output)
    msg = str(exc.value)
    assert "\n" not in msg and str(p) in msg
    return msg


def test_table_ok_and_prefix_resolution(tmp_path):
    t = read_table(_write(tmp_path, _grid_csv(GOOD)))
    X, y, names, out = training_arrays(t, ["x1", "X2"], "out")
    assert names == ["x1", "x2"] and out == "out_mm2" and X.shape == (5, 2)
    assert resolve_column("k_outer", ("a", "k_outer_kN_per_m")) == "k_outer_kN_per_m"
    with pytest.raises(SurrogateError, match="ambiguous"):
        resolve_column("x", t.columns)


def test_bad_tables(tmp_path):
    msg = _error(tmp_path, _grid_csv(GOOD), inputs=("x1", "x3"))
    assert "x3" in msg and "missing" in msg
    msg = _error(tmp_path, _grid_csv(GOOD[:3] + [(1, 1, "nan")] + GOOD[4:]))
    assert "out_mm2" in msg and "row 6" in msg and "NaN" in msg  # line 6 of the file
    msg = _error(tmp_path, _grid_csv(GOOD[:3] + [(1, "", 3.0)] + GOOD[4:]))
    assert "x2" in msg and "row 6" in msg
    msg = _error(tmp_path, _grid_csv(GOOD[:3]))
    assert "3 samples" in msg and "at least 4" in msg
    msg = _error(tmp_path, _grid_csv(GOOD + [(0, 1, 2.5)]))
    assert "duplicate" in msg and "row 8" in msg and "row 4" in msg
    msg = _error(tmp_path, _grid_csv(GOOD[:2] + [(1, 0, "abc")] + GOOD[3:]))
    assert "not a number" in msg and "row 5" in msg
    msg = _error(tmp_path, "# only a comment\n")
    _error(tmp_path, _grid_csv(GOOD), output="x1", inputs=("x1", "x2"))


def test_paper_table_ambiguous_output(table4):
    with pytest.raises(SurrogateError, match="ambiguous"):
        training_arrays(table4, ["a", "k_outer"], "wear_area")


def test_infill_toy_without_reference():
    X, y = _toy(4)
    sm = KrigingSurrogate(n_start=3).fit(X, y)
    b = np.array([[0.0, 2.0], [-1.0, 1.0]])
    for crit in ("mse", "ei"):
        pts = propose_infill(sm, 4, criterion=crit, seed=0, min_distance=0.1)
        assert pts.shape == (4, 2)
        assert np.all(pts >= b[:, 0]) and np.all(pts <= b[:, 1])
        u, s = to_unit(pts, b), to_unit(X, b)
        assert np.sqrt(((u[:, None] - s[None]) ** 2).sum(-1)).min() >= 0.1 - 1e-12
