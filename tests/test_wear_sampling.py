"""Adaptive patch sampling of the wear post-processing (issue 15): on smooth histories it stays
within 1 % of solving every patch with far fewer solutions, a step in the contact state is kept,
and the case setting is validated."""
import math

import numpy as np
import pytest

from railwear.contact.profiles import s1002
from railwear.wear.accumulate import WearSettings, accumulate_wear
from railwear.wear.errors import WearError
from railwear.wear.samples import ContactSamples, adaptive_records


def _history(n, frac, seed=0):
    """8 wheels, one tread patch each, sampled every 0.1 m at 10 m/s; ``frac(s)`` in [0, 1] the
    curve-ness along the samples (0 tangent, 1 full curve)."""
    rng = np.random.default_rng(seed)
    s = 0.1 * np.arange(n)
    f = frac(s)[:, None, None]
    side = np.where(np.arange(8) % 2 == 0, 1.0, -1.0)[None, :, None]
    lead = np.where(np.arange(8) // 2 % 2 == 0, 1.0, 0.4)[None, :, None]     # leading wheelsets wear more
    shape = (n, 8, 1)
    ones = np.ones(shape)
    ph = rng.uniform(0, 2 * np.pi, (1, 8, 1))
    wob = np.sin(2 * np.pi * s[:, None, None] / 15.0 + ph)          # 15 m hunting-like wobble
    N = 60e3 * (1 + 0.15 * f * side) * (1 + 0.03 * wob) * ones
    cx = (2e-4 + 1.2e-3 * f * side * lead) * (1 + 0.1 * wob) * ones
    cy = (1e-4 + 2.5e-3 * f * lead) * (1 + 0.1 * wob) * ones
    sp = side * (0.2 + 1.5 * f * lead) * ones
    a = 6e-3 * (1 + 0.05 * f * side) * ones
    b = 4e-3 * (1 + 0.05 * f * side) * ones
    wy = (-2e-3 - 6e-3 * f * lead + 0.3e-3 * wob) * ones
    return ContactSamples(normal_force=N, creepage_x=cx, creepage_y=cy, spin=sp, a=a, b=b,
                          wheel_y=wy, rail_y=-wy, contact_angle=np.full(shape, 0.05),
                          mu=np.full(shape, 0.35), speed=np.full(n, 10.0), dt=np.full(n, 0.01),
                          valid=np.ones(shape, bool), s=s)


@pytest.fixture(scope="module")
def prof():
    return s1002()


def test_curve_entry_within_one_percent_with_fewer_solutions(prof):
    # 300 m: 100 m tangent, 100 m transition, 100 m full curve
    h = _history(3000, lambda s: np.clip((s - 100.0) / 100.0, 0.0, 1.0))
    ref = accumulate_wear(h, prof, WearSettings(sampling="all"))
    new = accumulate_wear(h, prof, WearSettings(sampling="adaptive"))
    assert ref.n_evaluated == h.n_patches
    assert new.n_evaluated < 0.5 * ref.n_evaluated
    np.testing.assert_allclose(new.area, ref.area, rtol=0.01)
    assert abs(new.area.sum() / ref.area.sum() - 1) < 0.01
    # the distribution across the profile, not only the total
    l1 = np.abs(new.depth - ref.depth).sum(axis=1) / ref.depth.sum(axis=1)
    assert np.all(l1 < 0.02), l1
    np.testing.assert_allclose(new.mass, ref.mass, rtol=0.01)
    assert new.distance == ref.distance and new.n_patches == ref.n_patches
    # a looser tolerance solves fewer patches
    loose = accumulate_wear(h, prof, WearSettings(sampling_tolerance=0.3, sampling_spacing=5.0))
    assert loose.n_evaluated < new.n_evaluated


def test_step_change_is_kept(prof):
    # constant state, then at sample 400 a step: N +30 %, creepages x2, contact 3 mm to the flange
    n, k = 800, 400
    h = _history(n, lambda s: np.zeros_like(s))
    f = {key: (np.array(v) if isinstance(v, np.ndarray) else v) for key, v in h.__dict__.items()}
    for name in ("normal_force", "creepage_x", "creepage_y", "spin", "wheel_y"):
        f[name] = np.broadcast_to(f[name][:1], f[name].shape).copy()     # no wobble: piecewise constant
    f["normal_force"][k:] *= 1.3
    f["creepage_x"][k:] *= 2.0
    f["creepage_y"][k:] *= 2.0
    f["wheel_y"][k:] -= 3e-3
    h = ContactSamples(**f)
    node_s, node_w, node_p, offsets, mem_s, mem_f = adaptive_records(h, 0.1, 1e-3, 1.0)
    # no group straddles the step, every record is a member once
    for g in range(node_s.size):
        m = mem_s[offsets[g]:offsets[g + 1]]
        assert np.all(m < k) or np.all(m >= k)
        assert m.min() <= node_s[g] <= m.max()
    assert np.sort(mem_s).size == h.n_patches and np.all(mem_f == 1.0)
    ref = accumulate_wear(h, prof, WearSettings(sampling="all"))
    new = accumulate_wear(h, prof)
    assert new.n_evaluated <= 0.15 * ref.n_evaluated
    np.testing.assert_allclose(new.depth, ref.depth, rtol=1e-9, atol=1e-12 * ref.depth.max())
    np.testing.assert_allclose(new.area, ref.area, rtol=1e-9)
    # both contact bands are there: the step moved part of the wear 3 mm towards the flange
    y = ref.y
    band0 = ref.depth[0][np.abs(y - (-2e-3)) < 1e-3].max()
    band1 = ref.depth[0][np.abs(y - (-5e-3)) < 1e-3].max()
    assert band0 > 0 and band1 > 0


def test_gap_in_contact_closes_a_group(prof):
    h = _history(200, lambda s: np.zeros_like(s))
    valid = np.array(h.valid)
    valid[50:60] = False
    h2 = ContactSamples(**{**h.__dict__, "valid": valid})
    node_s, _, _, offsets, mem_s, _ = adaptive_records(h2, 0.5, 0.01, 100.0)
    for g in range(node_s.size):
        m = mem_s[offsets[g]:offsets[g + 1]]
        assert np.all(m < 50) or np.all(m >= 60)
    assert node_s.size == 2 * 8


def test_setting_is_validated(tmp_path):
    for kw, field in ((dict(sampling="every"), "sampling"),
                      (dict(sampling_tolerance=0.9), "sampling_tolerance"),
                      (dict(sampling_tolerance=math.nan), "sampling_tolerance"),
                      (dict(sampling_y_tolerance=-1e-3), "sampling_y_tolerance"),
                      (dict(sampling_spacing=0.0), "sampling_spacing")):
        with pytest.raises(WearError, match=field):
            WearSettings(**kw)
    from railwear.cases.config import ConfigError, load_case

    (tmp_path / "line.csv").write_text("kind,length_m\nstraight,100\n")
    base = '[vehicle]\nload = "laden"\n[line]\nfile = "line.csv"\n[wear]\n'
    path = tmp_path / "c.toml"
    path.write_text(base + 'sampling = "all"\nsampling_tolerance = 0.2\n'
                    'sampling_y_tolerance_mm = 2.0\nsampling_spacing_m = 3.0\n')
    case = load_case(path)
    assert (case.wear.sampling, case.wear.sampling_tolerance) == ("all", 0.2)
    assert case.wear.sampling_y_tolerance == pytest.approx(2e-3)
    assert case.wear.sampling_spacing == 3.0
    path.write_text(base)
    assert load_case(path).wear.sampling == "adaptive"
    for line, key in (('sampling = "every"', "wear.sampling"),
                      ("sampling_tolerance = 0.9", "wear.sampling_tolerance"),
                      ("sampling_spacing_m = 0", "wear.sampling_spacing_m")):
        path.write_text(base + line + "\n")
        with pytest.raises(ConfigError) as ei:
            load_case(path)
        text = str(ei.value)
        assert "\n" not in text and text.startswith(f"{path}: {key}: "), text
