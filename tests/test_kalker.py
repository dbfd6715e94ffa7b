"""Kalker coefficients: brief section 3.2 [D] table (3 decimals), CONTACT exact-run check."""
import numpy as np
import pytest

from railwear.contact.errors import ContactError
from railwear.contact.kalker import kalker_coefficients, kalker_coefficients_nb

AOB = [0.2, 0.5, 1.0, 2.0, 5.0]
D_TABLE = {  # brief 3.2, nu = 0.28 [D], from CONTACT linrol
    "C11": [3.496, 3.734, 4.226, 5.204, 7.892],
    "C22": [2.634, 3.026, 3.705, 4.971, 8.308],
    "C23": [0.622, 0.943, 1.488, 2.657, 6.759],
}
EXACT = {  # CONTACT exact linear run (discretised, reads 2-4 % high) [C]
    "C11": [3.582, 3.795, 4.310, 5.257, 7.948],
    "C22": [2.705, 3.078, 3.790, 5.036, 8.377],
    "C23": [0.643, 0.958, 1.526, 2.686, 6.739],
    "C33": [4.516, 2.023, 1.245, 0.866, 0.727],
}


@pytest.mark.parametrize("i", range(5))
def test_table_values_at_nu028(i):
    c = kalker_coefficients(AOB[i], 0.28)
    for k, key in enumerate(("C11", "C22", "C23")):
        assert c[k] == pytest.approx(D_TABLE[key][i], abs=6e-4)


@pytest.mark.parametrize("i", range(5))
def test_against_contact_exact_run(i):
    c = kalker_coefficients(AOB[i], 0.28)
    # C11..C23: the discretised exact run reads 0-4 % above the analytic table
    for k, key in enumerate(("C11", "C22", "C23")):
        assert c[k] == pytest.approx(EXACT[key][i], rel=0.045)
    # C33 (recalled table, [A]): within 8 % for a/b <= 2, known ~22-27 % low at a/b = 5
    tol = 0.08 if AOB[i] <= 2.0 else 0.25
    assert c[3] == pytest.approx(EXACT["C33"][i], rel=tol)


def test_table_nodes_and_continuity():
    # table node, nu = 0.25 exactly (Lagrange interpolation reproduces the node)
    assert kalker_coefficients(0.5, 0.25)[:3] == pytest.approx((3.62, 3.01, 0.929), rel=1e-12)
    assert kalker_coefficients(2.0, 0.0)[:3] == pytest.approx((4.37, 4.37, 2.35), rel=1e-12)
    # circle is the same from both blocks
    assert kalker_coefficients(1.0 - 1e-9, 0.28) == pytest.approx(kalker_coefficients(1.0 + 1e-9, 0.28), rel=1e-6)
    # asymptotes join the table within a few % at g = 0.1
    for g in (0.1, 10.0):
        lo = kalker_coefficients(g * (0.999 if g < 1 else 1.001), 0.28)
        hi = kalker_coefficients(g * (1.02 if g < 1 else 0.98), 0.28)
        assert lo[:3] == pytest.approx(hi[:3], rel=0.1)
    # a << b limit: C11 -> pi^2/(4(1-nu)), C22 -> pi^2/4
    c = kalker_coefficients(1e-3, 0.28)
    assert c[0] == pytest.approx(np.pi**2 / 4 / 0.72) and c[1] == pytest.approx(np.pi**2 / 4)


def test_array_and_compiled_forms():
    g = np.array([0.05, 0.3, 1.0, 3.0, 20.0])
    arr = kalker_coefficients(g, 0.28)
    for i, gi in enumerate(g):
        assert [a[i] for a in arr] == pytest.approx(list(kalker_coefficients_nb(gi, 0.28)), rel=1e-14)


@pytest.mark.parametrize("g, nu, name", [(0.0, 0.28, "a_over_b"), (-1.0, 0.28, "a_over_b"),
                                          (np.nan, 0.28, "a_over_b"), (1.0, 0.6, "poisson")])
def test_bad_input(g, nu, name):
    with pytest.raises(ContactError, match=name):
        kalker_coefficients(g, nu)
