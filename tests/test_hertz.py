"""Hertz ellipse: brief section 3.1 worked examples (0.5 %), limits, compiled forms, bad input."""
import math

import numpy as np
import pytest

from railwear.contact.errors import ContactError
from railwear.contact.hertz import hertz_patch, hertz_patch_array, hertz_patch_nb

E, NU = 210e9, 0.28

# brief section 3.1 table [D]: N, A, B (1/mm), a, b (mm), p0 (MPa), delta (mm)
CASES = [
    (110e3, 1.087e-3, 1.667e-3, 7.42, 5.58, 1267.0, 0.112),
    (110e3, 1.087e-3, 6.25e-3, 8.85, 2.80, 2118.0, 0.134),
    (60e3, 1.053e-3, 2.75e-3, 6.63, 3.50, 1234.0, 0.080),
]


@pytest.mark.parametrize("n, A, B, a, b, p0, d", CASES)
def test_worked_examples_within_half_percent(n, A, B, a, b, p0, d):
    r = hertz_patch(A * 1e3, B * 1e3, n, E, NU)
    assert r.a * 1e3 == pytest.approx(a, rel=5e-3)
    assert r.b * 1e3 == pytest.approx(b, rel=5e-3)
    assert r.p0 / 1e6 == pytest.approx(p0, rel=5e-3)
    # delta is tabulated to 3 decimals only: 0.5 % or half a unit of the last digit
    assert r.approach * 1e3 == pytest.approx(d, abs=max(5e-3 * d, 5e-4))


def test_section13_vector():
    r = hertz_patch(1 / 0.920, 1 / 0.600, 110e3, E, NU)
    assert (r.a * 1e3, r.b * 1e3, r.p0 / 1e6) == pytest.approx((7.42, 5.58, 1267.0), rel=5e-3)


def test_circle_matches_sphere_formula_and_swap_exchanges_axes():
    A = 2.0
    n = 1e5
    r = hertz_patch(A, A, n, E, NU)
    estar = E / (2 * (1 - NU**2))
    a_ref = (3 * n / (8 * estar * A)) ** (1 / 3)  # Johnson: a^3 = 3NR/(4E*), R = 1/(2A)
    assert r.a == pytest.approx(a_ref, rel=1e-12) and r.b == pytest.approx(a_ref, rel=1e-12)
    # nearly circular is continuous with the circle
    r2 = hertz_patch(A, A * (1 + 1e-6), n, E, NU)
    assert r2.a == pytest.approx(a_ref, rel=1e-5)
    # swapping A and B swaps a and b (a always in the rolling direction, trap T8)
    r3 = hertz_patch(1.087, 6.25, n, E, NU)
    r4 = hertz_patch(6.25, 1.087, n, E, NU)
    assert r3.a > r3.b and r4.a == pytest.approx(r3.b, rel=1e-12) and r4.b == pytest.approx(r3.a, rel=1e-12)
    # mean pressure over the ellipse equals the load: p0 = 3N/(2 pi a b)
    assert r3.p0 * 2 * math.pi * r3.a * r3.b / 3 == pytest.approx(n, rel=1e-12)


def test_load_scaling_exponents():
    r1 = hertz_patch(1.0, 3.0, 1e4, E, NU)
    r2 = hertz_patch(1.0, 3.0, 8e4, E, NU)
    assert r2.a / r1.a == pytest.approx(2.0, rel=1e-10)          # a ~ N^(1/3)
    assert r2.approach / r1.approach == pytest.approx(4.0, rel=1e-10)  # delta ~ N^(2/3)


def test_compiled_and_array_forms_agree_with_scipy_form():
    rng = np.random.default_rng(3)
    A = rng.uniform(0.3, 5.0, 200)
    B = A * np.exp(rng.uniform(-5, 5, 200))
    n = rng.uniform(1e3, 2e5, 200)
    a, b, p0, d = hertz_patch_array(A, B, n, E, NU)
    for i in range(0, 200, 20):
        r = hertz_patch(A[i], B[i], n[i], E, NU)
        s = hertz_patch_nb(A[i], B[i], n[i], E, NU)
        assert (a[i], b[i], p0[i], d[i]) == pytest.approx(tuple(r[:4]), rel=1e-9)
        assert s == pytest.approx(tuple(r[:4]), rel=1e-9)


@pytest.mark.parametrize("args, name", [
    ((-1.0, 2.0, 1e4, E, NU), "A"),
    ((1.0, 0.0, 1e4, E, NU), "B"),
    ((1.0, 2.0, 0.0, E, NU), "normal_force"),
    ((1.0, 2.0, -5.0, E, NU), "normal_force"),
    ((1.0, 2.0, float("nan"), E, NU), "normal_force"),
    ((float("nan"), 2.0, 1e4, E, NU), "A"),
    ((1.0, 2.0, 1e4, -E, NU), "youngs_modulus"),
    ((1.0, 2.0, 1e4, E, 0.7), "poisson"),
])
def test_bad_input_raises_contact_error_naming_argument(args, name):
    with pytest.raises(ContactError, match=name):
        hertz_patch(*args)


def test_array_bad_input_and_nb_nan_signal():
    with pytest.raises(ContactError, match="B"):
        hertz_patch_array([1.0, 1.0], [2.0, -1.0], 1e4, E, NU)
    assert math.isnan(hertz_patch_nb(-1.0, 1.0, 1e4, E, NU)[0])
