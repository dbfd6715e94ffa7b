"""FaStrip / FASTSIM limits that carry their own data (no ../shared needed), issue 14:
Kalker's linear theory in the small-creepage limit (coefficients from contact/kalker.py), the
traction bound integrating to mu N (saturation), and the creep-force law's linear slope."""
import math

import numpy as np
import pytest

from railwear.contact.creep_law import creep_forces
from railwear.contact.kalker import kalker_coefficients
from railwear.contact.tangential import solve_patch, solve_patches

G, NU, MU, N = 82e9, 0.28, 0.3, 1e4
C = 3.249e-3   # m, sqrt(ab) of the issue's example (a = b = 3.249 mm at 10 kN)
RATIOS = (0.1, 0.2, 0.5, 1.0, 2.0, 5.0, 10.0)


def _ellipse(aob, c=C):
    return c * math.sqrt(aob), c / math.sqrt(aob)


def _linear_case(aob, kind, level):
    """Creepages whose linear-theory force is ``level`` mu N (brief 3.2): F = -G c^2 C11 xi,
    -G c^2 C22 eta, -G c^3 C23 phi (Fy). Returns (a, b, xi, eta, phi, F_linear)."""
    a, b = _ellipse(aob)
    c = math.sqrt(a * b)
    c11, c22, c23, _ = kalker_coefficients(aob, NU)
    s = level * MU * N / (G * c * c)
    xi, eta, phi = {"xi": (s / c11, 0.0, 0.0), "eta": (0.0, s / c22, 0.0),
                    "phi": (0.0, 0.0, s / (c * c23))}[kind]
    return a, b, xi, eta, phi, -level * MU * N


@pytest.mark.parametrize("kind, level", [(k, lv) for k in ("xi", "eta", "phi")
                                         for lv in (1e-4, 1e-3, 1e-2)
                                         if not (k == "phi" and lv > 1e-3)])
@pytest.mark.parametrize("aob", RATIOS)
def test_fastrip_reproduces_kalker_linear_theory(aob, kind, level):
    """Small creepage: FaStrip (50 x 50) = Kalker's linear theory within 1 % for a/b 0.1 ... 10 and
    all three creepages (the issue's target; CONTACT's FaStrip is 2-5 % off), at 0.01 % and 0.1 %
    of saturation (measured: xi, eta +0.03 %, spin +0.05 ... +0.44 %, largest at a/b = 0.1). At
    1 % of saturation xi/eta are within the band too (strip-theory curvature -2 d/(pi a) ~ -0.1 %),
    but the spin force has already grown by +0.1 % (a/b = 10) ... +2.4 % (a/b = 0.1): that level is
    not the small-creepage limit for spin and is not tested. Before the fix the slip zone carried
    FASTSIM's stick traction and FaStrip was 8.4 % low at 5 % of saturation."""
    a, b, xi, eta, phi, f_lin = _linear_case(aob, kind, level)
    r = solve_patch(a, b, N, xi, eta, phi, MU, G, NU, method="fastrip", grid=(50, 50))
    f = r.fx if kind == "xi" else r.fy
    assert f == pytest.approx(f_lin, rel=0.01)
    # the cross component vanishes by symmetry (to the rounding of the strip sums)
    other = r.fy if kind == "xi" else r.fx
    assert abs(other) <= 1e-6 * abs(f_lin)


@pytest.mark.parametrize("aob", [0.2, 1.0, 5.0])
def test_fastrip_issue_example_at_five_percent_of_saturation(aob):
    """Pure longitudinal creepage at 5 % of the saturation force: exact CONTACT is 1.5 % below the
    linear force for a = b (issue: -147.8 N vs -150 N); strip theory's continuum value is 1.35 %
    below. FaStrip must lie within 0.5 % ... 2.5 % below the linear force (it was 8.4 % below,
    -133.7 N)."""
    a, b, xi, eta, phi, f_lin = _linear_case(aob, "xi", 0.05)
    r = solve_patch(a, b, N, xi, eta, phi, MU, G, NU, method="fastrip", grid=(50, 50))
    assert 0.975 * abs(f_lin) <= abs(r.fx) <= 0.995 * abs(f_lin)


@pytest.mark.parametrize("method", ["fastrip", "fastsim"])
@pytest.mark.parametrize("bound", ["elliptic", "parabolic"])
@pytest.mark.parametrize("aob", [0.2, 1.0, 5.0])
def test_full_sliding_reaches_mu_n(method, bound, aob):
    """Large creepage: |F| = mu N within 0.2 % on 50 x 50 and never above it (the cell pressures
    are normalised so that sum p_z dA = N exactly; before, full sliding stopped at 0.995 mu N).
    The 0.2 % leaves room for the parts of the patch that have not yet saturated at |s| = 0.5."""
    a, b = _ellipse(aob)
    for d in ((1.0, 0.0), (0.0, 1.0), (0.6, -0.8)):
        r = solve_patch(a, b, N, 0.5 * d[0], 0.5 * d[1], 0.0, MU, G, NU, method=method,
                        bound=bound, grid=(50, 50))
        f = math.hypot(r.fx, r.fy)
        assert f == pytest.approx(MU * N, rel=0.002)
        assert f <= MU * N * (1.0 + 1e-12)
        # the discretised bound integrates to N (grid contract: cell area dx_j dy)
        assert float((r.pressure * r.dx[:, None] * r.dy).sum()) == pytest.approx(N, rel=1e-12)


@pytest.mark.parametrize("grid", [(10, 10), (50, 50), (37, 80)])
def test_discretised_pressure_integrates_to_n_on_any_grid(grid):
    a, b = _ellipse(0.5)
    for bound in ("elliptic", "parabolic"):
        r = solve_patch(a, b, N, 1e-3, 0.0, 0.0, MU, G, NU, grid=grid, bound=bound)
        assert float((r.pressure * r.dx[:, None] * r.dy).sum()) == pytest.approx(N, rel=1e-12)


@pytest.mark.parametrize("aob", [0.2, 0.5, 1.0, 2.0, 5.0])
def test_creep_law_linear_slope_is_kalker(aob):
    """The dynamics creep law (FaStrip table) has Kalker's linear slope within 1 % for all three
    creepages (it stores FaStrip's slope at the t = 0 nodes)."""
    for kind in ("xi", "eta", "phi"):
        a, b, xi, eta, phi, f_lin = _linear_case(aob, kind, 1e-4)
        fx, fy, _ = creep_forces(a, b, N, xi, eta, phi, MU, G, NU)
        assert (fx if kind == "xi" else fy) == pytest.approx(f_lin, rel=0.01)


def test_creep_law_follows_corrected_fastrip_at_small_forces():
    """At F/(mu N) = 0.05 ... 0.2 (where the old table was 7-8 % below Vermeulen-Johnson and
    10-14 % below FASTSIM) the law agrees with FaStrip 50 x 50 within 0.5 % of mu N (measured
    <= 0.3 %), and for pure xi / eta both lie within 3 % of Vermeulen-Johnson,
    F/(mu N) = 1 - (1 - s/3)^3 with s the linear-theory force / (mu N) (measured 1.8-2.7 % above;
    exact CONTACT at s = 0.05 is 0.985 s, VJ 0.983 s)."""
    rows = []
    for aob in (0.2, 1.0, 5.0):
        for kind in ("xi", "eta", "phi"):
            for level in (0.05, 0.1, 0.2):
                rows.append(_linear_case(aob, kind, level) + (kind, level))
    a, b, xi, eta, phi, f_lin, kind, level = (np.array(v) for v in zip(*rows))
    r = solve_patches(a, b, N, xi, eta, phi, MU, G, NU, method="fastrip")
    fx, fy, _ = creep_forces(a, b, N, xi, eta, phi, MU, G, NU)
    ref = np.where(kind == "xi", r.fx, r.fy)
    law = np.where(kind == "xi", fx, fy)
    assert np.all(np.abs(law - ref) <= 0.005 * MU * N)
    vj = -(1.0 - (1.0 - level / 3.0) ** 3) * MU * N
    pure = kind != "phi"
    assert np.all(np.abs(law[pure] / vj[pure] - 1.0) <= 0.03)
    assert np.all(np.abs(ref[pure] / vj[pure] - 1.0) <= 0.03)
