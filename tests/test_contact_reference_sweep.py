"""FaStrip / FASTSIM against CONTACT's exact half-space solution on the public Hertzian sweep
(``../shared/reference/contact/hertzian_sweep_40kN.json``: 120 cases, FN = 40 kN, mu = 0.3, a/b =
0.2 ... 5, longitudinal / lateral / spin / lateral+spin / combined, eight creepage levels; with
CONTACT's own FaStrip and FASTSIM results and its discretised Kalker coefficients). Skipped with a
clear reason when the shared reference folder is absent (issue 14).

Conversion (file header): mm -> m, CPHI 1/mm -> 1/m (x 1000), same sign convention as
contact.tangential (CONTACT: forces on body 1, creepage of body 1 relative to body 2, rolling in
+x); FRIC_POWER [W] = -V dissipation with V = VELOC/1000 m/s. Error measures: force error
|F - F_exact| (vector, x-y) in % of mu N; frictional-power error |P - P_exact|/|P_exact| in % over
the cases with |F_exact| >= 0.5 mu N (where it is wear-relevant and well defined).
"""
import json
import math

import numpy as np
import pytest

from conftest import require_reference
from railwear.contact.kalker import kalker_coefficients
from railwear.contact.tangential import solve_patches


def _sweep():
    path = require_reference("contact", "hertzian_sweep_40kN.json")
    return json.loads(path.read_text())


@pytest.fixture(scope="module")
def sweep():
    d = _sweep()
    geo = {k["ratio_a_over_b"]: (k["a"] * 1e-3, k["b"] * 1e-3) for k in d["kalker_linear"]}
    cs = d["cases"]
    ab = np.array([geo[c["ratio"]] for c in cs])
    arr = lambda f: np.array([f(c) for c in cs])
    out = dict(d=d, cases=cs, a=ab[:, 0], b=ab[:, 1], fn=arr(lambda c: c["FN"]),
               mu=arr(lambda c: c["mu"]), cx=arr(lambda c: c["CKSI"]),
               cy=arr(lambda c: c["CETA"]), sp=arr(lambda c: c["CPHI"] * 1e3),
               G=d["materials"]["G"] * 1e6, nu=d["materials"]["nu"],
               V=d["materials"]["VELOC"] * 1e-3)
    out["col"] = lambda m, q: arr(lambda c: c["results"][m][q])
    fx, fy = out["col"]("exact", "FX"), out["col"]("exact", "FY")
    out["sel"] = np.hypot(fx, fy) >= 0.5 * out["mu"] * out["fn"]
    return out


def _errors(s, fx, fy, power):
    mun = s["mu"] * s["fn"]
    ex, ey, ep = s["col"]("exact", "FX"), s["col"]("exact", "FY"), s["col"]("exact", "FRIC_POWER")
    fe = np.hypot(fx - ex, fy - ey) / mun * 100.0
    pe = np.abs(power - ep)[s["sel"]] / np.abs(ep[s["sel"]]) * 100.0
    return fe, pe


def _ours(s, method, bound):
    r = solve_patches(s["a"], s["b"], s["fn"], s["cx"], s["cy"], s["sp"], s["mu"], s["G"], s["nu"],
                      method=method, bound=bound, grid=(50, 50))
    return _errors(s, r.fx, r.fy, -s["V"] * r.dissipation)


def _contact(s, method):
    return _errors(s, s["col"](method, "FX"), s["col"](method, "FY"), s["col"](method, "FRIC_POWER"))


def _stats(e):
    return np.median(e), np.percentile(e, 90), e.max()


def test_sweep_file_is_what_the_tests_assume(sweep):
    assert len(sweep["cases"]) == 120 and sweep["sel"].sum() >= 30
    assert set(sweep["mu"]) == {0.3} and set(sweep["fn"]) == {40000.0}


def test_fastrip_forces_at_contact_fastrip_level(sweep):
    """FaStrip 50 x 50 force error vs exact: median <= 0.7, p90 <= 3.6, max <= 8.0 % of mu N.
    Measured 0.63 / 3.54 / 7.79 (before issue 14: 1.83 / 5.87 / 13.67); CONTACT's own FaStrip on
    its (coarser, uniform) grids 0.46 / 3.46 / 7.40 -- on par, not better everywhere (see the
    median), the remaining difference being mostly pure creepage at 120 % of the linear
    saturation level for a/b = 2, 5 (strip theory's own error, 2 % of mu N)."""
    fe, _ = _ours(sweep, "fastrip", "elliptic")
    med, p90, mx = _stats(fe)
    cmed, cp90, cmx = _stats(_contact(sweep, "fastrip_elliptic")[0])
    assert med <= 0.7 and p90 <= 3.6 and mx <= 8.0, (med, p90, mx)
    assert p90 <= cp90 + 0.2 and mx <= cmx + 0.5, ((p90, mx), (cp90, cmx))


@pytest.mark.parametrize("category", ["lateral+spin", "longitudinal+lateral+spin", "spin"])
def test_fastrip_spin_categories_no_worse_than_contact_fastrip(sweep, category):
    """The issue's worst category (lateral creepage with spin): our FaStrip's worst force error per
    spin category within 0.6 % of mu N of CONTACT's FaStrip worst case (measured: lateral+spin
    7.79 vs 7.40, combined 6.01 vs 5.95, spin 5.92 vs 5.48; it was 13.7 % with lateral+spin)."""
    fe, _ = _ours(sweep, "fastrip", "elliptic")
    ce, _ = _contact(sweep, "fastrip_elliptic")
    m = np.array([c["category"] == category for c in sweep["cases"]])
    assert fe[m].max() <= ce[m].max() + 0.6, (fe[m].max(), ce[m].max())


def test_linear_level_cases_follow_linear_theory(sweep):
    """Pure longitudinal / lateral cases at 5 % of saturation: FaStrip within 2.5 % (relative) of
    the exact solution for every a/b (it was 8-10 % low)."""
    fe = solve_patches(sweep["a"], sweep["b"], sweep["fn"], sweep["cx"], sweep["cy"], sweep["sp"],
                       sweep["mu"], sweep["G"], sweep["nu"], method="fastrip")
    for k, c in enumerate(sweep["cases"]):
        if c["level"] == 0.05 and c["category"] in ("longitudinal", "lateral"):
            ours = fe.fx[k] if c["category"] == "longitudinal" else fe.fy[k]
            exact = c["results"]["exact"]["FX" if c["category"] == "longitudinal" else "FY"]
            assert ours == pytest.approx(exact, rel=0.025), (c["id"], ours, exact)


def test_frictional_power_fastsim_parabolic_meets_goal(sweep):
    """Frictional power (what USFD turns into wear) at |F| >= 0.5 mu N: FASTSIM with Kalker's
    parabolic bound reaches the goal p90 <= 12 % (measured 2.3 / 5.3 / 29 % median / p90 / max;
    CONTACT's FASTSIM parabolic 2.6 / 8.4 / 23). FaStrip's elliptic-bound slip field is worse
    (measured 1.4 / 23.8 / 46 %; CONTACT's FaStrip 3.5 / 26.3 / 49), so the wear side uses
    ``[contact] method = "fastsim-parabolic"`` when the wear matters (cases/config.py)."""
    _, pe = _ours(sweep, "fastsim", "parabolic")
    med, p90, mx = _stats(pe)
    assert p90 <= 12.0 and med <= 4.0, (med, p90, mx)
    _, cpe = _contact(sweep, "fastsim_parabolic")
    assert p90 <= _stats(cpe)[1]


def test_fastrip_power_no_worse_than_contact_fastrip(sweep):
    """FaStrip's frictional power p90 not above CONTACT's FaStrip p90 (measured 23.8 vs 26.3 %)."""
    _, pe = _ours(sweep, "fastrip", "elliptic")
    _, cpe = _contact(sweep, "fastrip_elliptic")
    assert _stats(pe)[1] <= _stats(cpe)[1]


def test_fastsim_parabolic_forces(sweep):
    """FASTSIM parabolic forces within 0.1 % of mu N of CONTACT's FASTSIM parabolic statistics
    (measured 0.43 / 3.98 / 7.50 vs 0.39 / 3.90 / 8.35)."""
    fe, _ = _ours(sweep, "fastsim", "parabolic")
    ce, _ = _contact(sweep, "fastsim_parabolic")
    assert _stats(fe)[1] <= _stats(ce)[1] + 0.1 and fe.max() <= ce.max() + 0.1


def test_kalker_table_vs_contact_discretised_coefficients(sweep):
    """Our Kalker coefficients (Kalker's table, CONTACT linrol) lie 0-4 % below CONTACT's
    discretised exact linear run stored in the file (brief 3.2)."""
    for k in sweep["d"]["kalker_linear"]:
        c11, c22, c23, _ = kalker_coefficients(k["ratio_a_over_b"], sweep["nu"])
        for ours, ref in ((c11, k["C11"]), (c22, k["C22"]), (c23, k["C23"])):
            assert 0.955 <= ours / ref <= 1.005, (k["ratio_a_over_b"], ours, ref)
