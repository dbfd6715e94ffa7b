"""Creep-force law (FaStrip table) against solve_patch(method="fastrip") and basic physics."""
import math

import numpy as np
import pytest
from numba import njit

from railwear.contact.creep_law import creep_forces, creep_forces_nb, creep_table
from railwear.contact.errors import ContactError
from railwear.contact.kalker import kalker_coefficients
from railwear.contact.tangential import solve_patches

G, NU, MU, N = 82e9, 0.28, 0.3, 8e4


def _grid():
    """a/b in [0.2, 5]; scaled creepage magnitude s (s = 1: linear force = mu N) from the linear
    range (0.01) to full slip (20); pure, combined, with and without spin."""
    rows = []
    dirs = [(1, 0, 0), (0, 1, 0), (0, 0, 1), (1, 1, 0), (0.7, 0, 0.7), (0, 0.7, 0.7), (0, 0.7, -0.7),
            (0.6, 0.6, 0.5), (0.5, -0.5, 0.7)]
    for aob in (0.2, 0.35, 0.5, 0.75, 1.0, 1.5, 2.0, 3.0, 5.0):
        c = 6e-3
        a, b = c * math.sqrt(aob), c / math.sqrt(aob)
        c11, c22, c23, _ = kalker_coefficients(aob, NU)
        k = MU * N / (G * c * c)
        for s in (0.01, 0.1, 0.3, 0.6, 1.0, 2.0, 5.0, 20.0):
            for d in dirs:
                rows.append((a, b, d[0] * s * k / c11, d[1] * s * k / c22, d[2] * s * k / (c * c23),
                             d[2] * s))
    return np.array(rows)


def test_agrees_with_fastrip_within_5_percent_of_mu_n():
    g = _grid()
    ref = solve_patches(g[:, 0], g[:, 1], N, g[:, 2], g[:, 3], g[:, 4], MU, G, NU, method="fastrip")
    fx, fy, mz = creep_forces(g[:, 0], g[:, 1], N, g[:, 2], g[:, 3], g[:, 4], MU, G, NU)
    err = np.maximum(np.abs(fx - ref.fx), np.abs(fy - ref.fy)) / (MU * N)
    # FaStrip is continuous through strip-theory spin |phi'| = 1 (the slip length continues to
    # |phi'| > 1); it still steps by a few % of mu N slightly above |phi'| = 1, where the
    # traction-bound check hands strips back to the FASTSIM pass, and the smooth table smears
    # that step. One 5 % band now holds everywhere (measured max 4.4 % at phi' = -1.4, a/b = 2;
    # it was 5.8 % while every strip slid for |phi'| >= 1).
    assert err.max() <= 0.05
    assert np.median(err) <= 0.01


def test_linear_range_and_saturation():
    a, b = 7e-3, 5e-3
    c = math.sqrt(a * b)
    c11, c22, c23, _ = kalker_coefficients(a / b, NU)
    fx, fy, mz = creep_forces(a, b, N, 1e-6, 0.0, 0.0, MU, G, NU)
    assert fx == pytest.approx(-G * c * c * c11 * 1e-6, rel=0.03) and abs(fy) < 1e-6 * abs(fx)
    fx, fy, mz = creep_forces(a, b, N, 0.3, -0.2, 0.0, MU, G, NU)
    assert math.hypot(fx, fy) == pytest.approx(MU * N, rel=0.005)
    assert math.hypot(fx, fy) <= MU * N * 1.005


def test_zero_symmetry_and_bound_on_random_contacts():
    rng = np.random.default_rng(5)
    m = 2000
    a = rng.uniform(2e-3, 1e-2, m)
    b = rng.uniform(2e-3, 1e-2, m)
    cx, cy, sp = rng.normal(0, 3e-3, m), rng.normal(0, 3e-3, m), rng.normal(0, 2.0, m)
    nn = rng.uniform(1e3, 1.5e5, m)
    mu = rng.uniform(0.1, 0.6, m)
    fx, fy, mz = creep_forces(a, b, nn, cx, cy, sp, mu, G, NU)
    assert np.all(np.isfinite(fx) & np.isfinite(fy) & np.isfinite(mz))
    assert np.all(np.hypot(fx, fy) <= mu * nn * 1.005)
    rx, ry, rz = creep_forces(a, b, nn, -cx, -cy, -sp, mu, G, NU)
    assert np.allclose(rx, -fx) and np.allclose(ry, -fy) and np.allclose(rz, -mz)
    mx, my, mmz = creep_forces(a, b, nn, cx, -cy, -sp, mu, G, NU)     # mirror in y
    tol = 1e-5 * mu * nn  # table nodes mirror each other to rounding of the FaStrip sums
    assert np.all(np.abs(mx - fx) <= tol) and np.all(np.abs(my + fy) <= tol)
    assert creep_forces(5e-3, 4e-3, N, 0.0, 0.0, 0.0, MU, G, NU) == (0.0, 0.0, 0.0)


@njit(cache=True)
def _scalar(table):
    return creep_forces_nb(table, 6e-3, 4e-3, 8e4, 1e-3, -5e-4, 0.2, 0.3, 82e9, 0.28)


def test_scalar_compiled_form_matches_batch():
    r = _scalar(creep_table(NU))
    assert r == pytest.approx(creep_forces(6e-3, 4e-3, 8e4, 1e-3, -5e-4, 0.2, 0.3, 82e9, NU), rel=1e-12)


@pytest.mark.parametrize("kw, name", [(dict(normal_force=-1.0), "normal_force"), (dict(a=0.0), "a"),
                                      (dict(mu=0.0), "mu"), (dict(spin=float("nan")), "spin"),
                                      (dict(poisson=0.7), "poisson")])
def test_bad_input(kw, name):
    args = dict(a=6e-3, b=4e-3, normal_force=N, creepage_x=1e-3, creepage_y=0.0, spin=0.0, mu=MU,
                shear_modulus=G, poisson=NU)
    args.update(kw)
    with pytest.raises(ContactError, match=name):
        creep_forces(**args)


# ---- the disk cache of the table (issue 15) ------------------------------------------------------
def test_disk_cache_hit_returns_the_table_and_a_damaged_file_is_rebuilt(tmp_path, monkeypatch):
    import railwear.contact.creep_law as cl

    ref = creep_table(NU)                       # this process's table (built or from the user cache)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    key = round(NU, 6)
    path = cl.cache_path(NU)
    assert path.parent == tmp_path / "railwear" and path.name.startswith("creep-table-")
    builds = []
    real_build = cl._build_table
    monkeypatch.setattr(cl, "_build_table", lambda nu: builds.append(nu) or real_build(nu))
    # a cache file as a first run writes it -> the next process loads it, builds nothing
    cl._store(path, cl._table_key(key), ref)
    assert not list(path.parent.glob("*.part"))          # written under a temporary name, renamed
    monkeypatch.setattr(cl, "_tables", {})
    tab = creep_table(NU)
    assert builds == [] and tab.shape == ref.shape and not tab.flags.writeable
    np.testing.assert_array_equal(tab, ref)
    # a file of other inputs / sources under this name, and a truncated one, are not trusted
    assert cl._load_cached(path, cl._table_key(0.25)) is None
    raw = path.read_bytes()
    path.write_bytes(raw[: len(raw) // 2])
    assert cl._load_cached(path, cl._table_key(key)) is None
    # a damaged file (bytes flipped inside the table) is rebuilt and rewritten
    path.write_bytes(raw[:4000] + bytes(b ^ 0xFF for b in raw[4000:4100]) + raw[4100:])
    monkeypatch.setattr(cl, "_tables", {})
    tab = creep_table(NU)
    assert builds == [key]
    np.testing.assert_array_equal(tab, ref)              # the build is deterministic
    fixed = cl._load_cached(path, cl._table_key(key))
    assert fixed is not None
    np.testing.assert_array_equal(fixed, ref)


def test_cache_key_follows_inputs_and_sources():
    import railwear.contact.creep_law as cl

    assert cl._table_key(0.28) == cl._table_key(0.28)
    assert cl._table_key(0.28) != cl._table_key(0.3)
    assert cl.cache_path(0.28) != cl.cache_path(0.3)
