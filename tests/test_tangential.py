"""FASTSIM / FaStrip: CONTACT fastsim example, linear theory, saturation, symmetry, properties."""
import json
import math

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st
from numba import njit

from conftest import require_reference
from railwear.contact.errors import ContactError
from railwear.contact.kalker import kalker_coefficients
from railwear.contact.tangential import (BOUND_ELLIPTIC, METHOD_FASTRIP, patch_cells_nb, solve_patch,
                                solve_patches)

G, NU, MU, N = 82e9, 0.28, 0.3, 8e4


def _ellipse(aob, c=6e-3):
    return c * math.sqrt(aob), c / math.sqrt(aob)


def _fastsim_cases():
    path = require_reference("contact", "from_ref_out.json")
    return json.loads(path.read_text())["fastsim"]["cases"]


def _run(case, method, bound, n):
    """CONTACT case -> our conventions. Units only (mm -> m, 1/mm -> 1/m). Case 8 rolls in -x
    (CHI = 180 deg): mirror x -> -x, which maps it to +x rolling with xi -> -xi, eta -> eta,
    phi -> -phi, and the results fx -> -fx, fy -> fy, mz -> -mz."""
    xi, eta, phi = case["CKSI"], case["CETA"], case["CPHI"] * 1e3
    mirror = abs(case["CHI"]) > 1.0
    if mirror:
        xi, phi = -xi, -phi
    r = solve_patch(case["AA"] * 1e-3, case["BB"] * 1e-3, case["FN"], xi, eta, phi, case["FSTAT"],
                    case["G"] * 1e6, case["NU"], method=method, grid=(n, n), bound=bound)
    mz = -r.mz if mirror else r.mz
    return r.fy, mz * 1e3  # N, N mm


# CONTACT grid 44 x 44 (220 x 220) with SCALE 1.1 = 40 x 40 (200 x 200) cells across the ellipse
_GRID = {44: 40, 220: 200}
_FASTSIM = {"fastsim_parabolic_bound": "parabolic", "fastsim_elliptic_bound": "elliptic"}


@pytest.mark.parametrize("icase", [2, 3, 5, 6, 8])
def test_fastsim_reproduces_contact_fastsim(icase):
    case = _fastsim_cases()[icase - 1]
    fy, mz = _run(case, "fastsim", _FASTSIM[case["method"]], _GRID[case["MX"]])
    mun = case["FSTAT"] * case["FN"]
    assert abs(fy - case["FY"]) <= 0.02 * mun          # 2 % of mu N
    assert mz == pytest.approx(case["MZ"], rel=0.05)   # 5 %


@pytest.mark.parametrize("bound", ["parabolic", "elliptic"])
def test_grid_refinement_trend_as_contact(bound):
    cases = _fastsim_cases()
    coarse, fine = {"parabolic": (2, 5), "elliptic": (3, 6)}[bound]
    mun = 0.3 * 82000.0
    d_ref = (cases[fine - 1]["FY"] - cases[coarse - 1]["FY"]) / mun
    d_our = (_run(cases[fine - 1], "fastsim", bound, 200)[0]
             - _run(cases[coarse - 1], "fastsim", bound, 40)[0]) / mun
    if bound == "parabolic":
        # a clear shift (CONTACT -0.024 mu N, ours -0.036): same sign, within 0.015 mu N
        assert np.sign(d_our) == np.sign(d_ref) and abs(d_our - d_ref) <= 0.015
    else:
        # elliptic: grid-converged in both (CONTACT +0.006, ours -0.004 mu N): both below 0.01
        assert abs(d_ref) <= 0.01 and abs(d_our) <= 0.01


@pytest.mark.parametrize("method", ["fastsim", "fastrip"])
@pytest.mark.parametrize("n", [40, 200])
def test_totals_within_contact_fastrip_error_band_vs_exact(method, n):
    """CONTACT's own FaStrip is 0.036 mu N from the exact half-space solution (-0.6435 vs -0.6074);
    ours (elliptic bound) must be at least as close."""
    cases = _fastsim_cases()
    exact = cases[0]["FY"]
    band = abs(cases[3]["FY"] - exact)
    fy, _ = _run(cases[0], method, "elliptic", n)
    assert abs(fy - exact) <= band


@pytest.mark.parametrize("icase", [4, 7])
def test_fastrip_reproduces_contact_fastrip(icase):
    """CONTACT's FaStrip (M=5, elliptic bound) on the fastsim example. Here the strip-theory spin
    phi' = -1.002 (|phi'| > 1) and eta' phi' < 0: the slip length continues smoothly through
    |phi'| = 1 and the central strips keep a leading adhesion zone (measured after issue 14, slip
    zone at the bound: FY -0.6357 / -0.6427 mu N vs CONTACT -0.6435 / -0.6442, exact -0.6074;
    before: -0.628 / -0.633). Sliding every strip for |phi'| >= 1 (2023 CONTACT source) gave
    -0.591 / -0.595 mu N, i.e. the plain FASTSIM pass."""
    case = _fastsim_cases()[icase - 1]
    fy, mz = _run(case, "fastrip", "elliptic", _GRID[case["MX"]])
    assert abs(fy - case["FY"]) <= 0.02 * case["FSTAT"] * case["FN"]   # 2 % of mu N
    assert mz == pytest.approx(case["MZ"], rel=0.05)                  # 5 %


def test_fastrip_grid_refinement_trend_as_contact():
    """CONTACT's FaStrip moves by -0.0007 mu N from 40x40 to 200x200; ours in the same direction
    and by less than 0.01 mu N."""
    cases = _fastsim_cases()
    mun = cases[3]["FSTAT"] * cases[3]["FN"]
    d_ref = (cases[6]["FY"] - cases[3]["FY"]) / mun
    d_our = (_run(cases[6], "fastrip", "elliptic", 200)[0]
             - _run(cases[3], "fastrip", "elliptic", 40)[0]) / mun
    assert np.sign(d_our) == np.sign(d_ref) and abs(d_our) <= 0.01


@pytest.mark.parametrize("eta", [-6.25e-4, 6.25e-4])
def test_fastrip_continuous_through_unit_strip_spin(eta):
    """FaStrip forces vary continuously with spin through |phi'| = 1 (fastsim-example ellipse):
    no jump between phi' = 0.999 and 1.001, either sign of eta' phi'."""
    a, b = 8e-3, 4e-3
    c11, c22, c23, _ = kalker_coefficients(a / b, NU)
    p0 = 1.5 * 82000.0 / (math.pi * a * b)
    phi1 = 2 * math.pi * MU * p0 / (3 * G * math.sqrt(a * b) * c23)   # |phi'| = 1
    out = []
    for f in (0.999, 1.0, 1.001):
        r = solve_patch(a, b, 82000.0, 0.0, eta, f * phi1, MU, G, NU, grid=(40, 40))
        out.append((r.fy, r.mz))
    mun = MU * 82000.0
    assert abs(out[2][0] - out[0][0]) <= 0.005 * mun
    assert abs(out[1][0] - out[0][0]) <= 0.005 * mun
    assert abs(out[2][1] - out[0][1]) <= 0.01 * abs(out[0][1])


@pytest.mark.parametrize("aob", [0.2, 1.0, 5.0])
@pytest.mark.parametrize("method, grid", [("fastrip", (50, 50)), ("fastsim", (100, 50))])
def test_linear_theory_limit(aob, method, grid):
    """fx = -G c^2 C11 xi, fy = -G c^2 (C22 eta + c C23 phi) within 2 %. FASTSIM's implicit-Euler
    step (as CONTACT) over-predicts by 1/nx, hence nx = 100 for it; FaStrip on 50 x 50."""
    a, b = _ellipse(aob)
    c = math.sqrt(a * b)
    c11, c22, c23, _ = kalker_coefficients(aob, NU)
    k = dict(method=method, grid=grid)
    assert solve_patch(a, b, N, 1e-7, 0, 0, MU, G, NU, **k).fx == pytest.approx(-G * c * c * c11 * 1e-7, rel=0.02)
    assert solve_patch(a, b, N, 0, 1e-7, 0, MU, G, NU, **k).fy == pytest.approx(-G * c * c * c22 * 1e-7, rel=0.02)
    phi = 1e-5
    assert solve_patch(a, b, N, 0, 0, phi, MU, G, NU, **k).fy == pytest.approx(-G * c**3 * c23 * phi, rel=0.02)
    r = solve_patch(a, b, N, 0, 1e-7, phi, MU, G, NU, **k)
    assert r.fy == pytest.approx(-G * c * c * (c22 * 1e-7 + c * c23 * phi), rel=0.02)


@pytest.mark.parametrize("method", ["fastsim", "fastrip"])
@pytest.mark.parametrize("bound", ["elliptic", "parabolic"])
@pytest.mark.parametrize("direction", [(1, 0, 0), (0, 1, 0), (0.6, -0.8, 0)])
def test_saturation_at_mu_n_never_above(method, bound, direction):
    a, b = _ellipse(2.0)
    cx, cy, _ = (0.5 * d for d in direction)
    r = solve_patch(a, b, N, cx, cy, 0.0, MU, G, NU, method=method, bound=bound)
    f = math.hypot(r.fx, r.fy)
    assert f == pytest.approx(MU * N, rel=0.005)
    assert f <= MU * N * 1.005
    # full sliding: dissipation = mu N |w| (frictional power / V)
    assert r.dissipation == pytest.approx(MU * N * math.hypot(cx, cy), rel=0.02)


@pytest.mark.parametrize("method", ["fastsim", "fastrip"])
def test_symmetries(method):
    a, b = _ellipse(0.6)
    args = (1.2e-3, -0.8e-3, 0.9)
    r = solve_patch(a, b, N, *args, MU, G, NU, method=method)
    rr = solve_patch(a, b, N, *(-v for v in args), MU, G, NU, method=method)
    assert (rr.fx, rr.fy, rr.mz) == pytest.approx((-r.fx, -r.fy, -r.mz), rel=1e-10, abs=1e-9)
    assert rr.dissipation == pytest.approx(r.dissipation, rel=1e-10)
    rm = solve_patch(a, b, N, args[0], -args[1], -args[2], MU, G, NU, method=method)  # mirror y
    assert (rm.fx, rm.fy, rm.mz) == pytest.approx((r.fx, -r.fy, -r.mz), rel=1e-10, abs=1e-9)


def test_grid_contract_and_outputs():
    a, b = 7e-3, 4e-3
    nx, ny = 30, 20
    r = solve_patch(a, b, N, 1e-3, 5e-4, 0.3, MU, G, NU, grid=(nx, ny))
    assert r.px.shape == (ny, nx) and r.y.shape == (ny,) and r.dx.shape == (ny,)
    dy = 2 * b / ny
    assert r.dy == pytest.approx(dy)
    assert np.allclose(r.y, -b + (np.arange(ny) + 0.5) * dy)
    aj = a * np.sqrt(1 - (r.y / b) ** 2)
    assert np.allclose(r.dx, 2 * aj / nx)
    assert np.allclose(r.x[:, 0], aj - 0.5 * r.dx)         # cell 0 at the leading edge (+x)
    assert np.allclose(r.x[:, -1], -aj + 0.5 * r.dx)
    da = r.dx[:, None] * dy
    assert float((r.pressure * da).sum()) == pytest.approx(N, rel=0.01)   # elliptic Hertz: sum p dA = N
    assert float((r.px * da).sum()) == pytest.approx(r.fx, rel=1e-12)
    assert np.array_equal(r.in_slip, (r.slip_x != 0) | (r.slip_y != 0))
    q = np.hypot(r.px, r.py)
    assert np.all(q <= MU * r.pressure * (1 + 1e-12))                   # Coulomb bound per cell
    s = np.hypot(r.slip_x, r.slip_y)
    assert float((q * s * da).sum()) == pytest.approx(r.dissipation, rel=1e-12)
    # slip opposes traction (friction on the wheel opposes its micro-slip)
    ins = r.in_slip
    assert np.all((r.px * r.slip_x + r.py * r.slip_y)[ins] < 0)


def test_solve_patches_matches_solve_patch_strips_and_chunks():
    rng = np.random.default_rng(7)
    m = 40
    a = rng.uniform(3e-3, 9e-3, m)
    b = rng.uniform(3e-3, 9e-3, m)
    cx, cy, sp = rng.normal(0, 1e-3, m), rng.normal(0, 1e-3, m), rng.normal(0, 0.5, m)
    for method in ("fastsim", "fastrip"):
        r = solve_patches(a, b, N, cx, cy, sp, MU, G, NU, method=method, strip_reductions=True,
                          chunk_size=7)
        r2 = solve_patches(a, b, N, cx, cy, sp, MU, G, NU, method=method)
        assert np.array_equal(r.fy, r2.fy) and np.array_equal(r.dissipation, r2.dissipation)
        assert np.allclose(r.strip_dissipation.sum(axis=1), r.dissipation, rtol=1e-12, atol=1e-12)
        for k in (0, 13, 39):
            s = solve_patch(a[k], b[k], N, cx[k], cy[k], sp[k], MU, G, NU, method=method)
            assert (r.fx[k], r.fy[k], r.mz[k], r.dissipation[k]) == pytest.approx(
                (s.fx, s.fy, s.mz, s.dissipation), rel=1e-12, abs=1e-9)
            assert np.allclose(r.strip_y[k], s.y)


@njit(cache=True)
def _call_kernel_from_njit(a, b):
    ny, nx = 8, 10
    px = np.empty((ny, nx)); py = np.empty((ny, nx)); sx = np.empty((ny, nx))
    sy = np.empty((ny, nx)); pz = np.empty((ny, nx)); yy = np.empty(ny); dd = np.empty(ny)
    return patch_cells_nb(a, b, 8e4, 1e-3, 0.0, 0.0, 0.3, 82e9, 0.28, METHOD_FASTRIP,
                          BOUND_ELLIPTIC, px, py, sx, sy, pz, yy, dd)


def test_cell_kernel_callable_from_njit():
    fx, fy, mz, d = _call_kernel_from_njit(6e-3, 5e-3)
    s = solve_patch(6e-3, 5e-3, 8e4, 1e-3, 0.0, 0.0, 0.3, 82e9, 0.28, grid=(10, 8))
    assert (fx, fy, mz, d) == pytest.approx((s.fx, s.fy, s.mz, s.dissipation), rel=1e-12, abs=1e-12)


@settings(max_examples=50, deadline=None)
@given(aob=st.floats(0.1, 10.0), cx=st.floats(-0.02, 0.02), cy=st.floats(-0.02, 0.02),
       sp=st.floats(-5.0, 5.0), mu=st.floats(0.05, 0.8), method=st.sampled_from(["fastsim", "fastrip"]),
       bound=st.sampled_from(["elliptic", "parabolic"]))
def test_properties(aob, cx, cy, sp, mu, method, bound):
    a, b = _ellipse(aob)
    r = solve_patch(a, b, N, cx, cy, sp, mu, G, NU, method=method, bound=bound, grid=(20, 20))
    vals = (r.fx, r.fy, r.mz, r.dissipation)
    assert all(math.isfinite(v) for v in vals)
    # never above mu N beyond the 0.5 % of the discretised (cell-centre) pressure on 20 x 20
    assert math.hypot(r.fx, r.fy) <= mu * N * 1.005
    assert r.dissipation >= 0.0
    z = solve_patch(a, b, N, 0.0, 0.0, 0.0, mu, G, NU, method=method, bound=bound, grid=(20, 20))
    assert (z.fx, z.fy, z.mz, z.dissipation) == (0.0, 0.0, 0.0, 0.0)


@pytest.mark.parametrize("kw, name", [
    (dict(normal_force=-1.0), "normal_force"), (dict(a=0.0), "a"), (dict(b=-1e-3), "b"),
    (dict(mu=0.0), "mu"), (dict(mu=float("nan")), "mu"), (dict(creepage_x=float("nan")), "creepage_x"),
    (dict(spin=float("inf")), "spin"), (dict(shear_modulus=0.0), "shear_modulus"),
    (dict(poisson=0.5), "poisson"), (dict(method="kalker"), "method"), (dict(bound="flat"), "bound"),
    (dict(grid=(0, 10)), "grid"),
])
def test_bad_input_raises_contact_error(kw, name):
    args = dict(a=6e-3, b=4e-3, normal_force=N, creepage_x=1e-3, creepage_y=0.0, spin=0.0, mu=MU,
                shear_modulus=G, poisson=NU)
    extra = {k: kw.pop(k) for k in list(kw) if k in ("method", "bound", "grid")}
    args.update(kw)
    with pytest.raises(ContactError, match=name):
        solve_patch(**args, **extra)
    if not extra:
        arr = {k: np.array([v, v]) for k, v in args.items()}
        with pytest.raises(ContactError, match=name):
            solve_patches(**arr)
