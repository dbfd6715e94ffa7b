"""Profile files: SIMPACK .prw/.prr and CSV round trips and every malformed-file case."""
import numpy as np
import pytest

from railwear.contact.errors import ProfileError
from railwear.contact.profile_io import load_profile, read_csv, read_simpack, write_csv, write_simpack
from railwear.contact.profiles import MM, rail_60e1, s1002

HEADER = """header.begin
  version = 1
  type = {type}
header.end
spline.begin
  mirror.y = {my}
  mirror.z = 0
  inversion = {inv}
  units.len.f = 1000
  point.begin
{points}
  point.end
spline.end
"""


def _simpack(tmp_path, points, type_=1, my=0, inv=0, name="p.prw"):
    body = "\n".join(f"    {y} {z}" for y, z in points) if not isinstance(points, str) else points
    path = tmp_path / name
    path.write_text(HEADER.format(type=type_, my=my, inv=inv, points=body))
    return path


def _good_points(n=20):
    y = np.linspace(-30, 30, n)
    return list(zip(y, 0.001 * y**2))


def test_roundtrip_simpack_wheel(tmp_path):
    w = s1002(spacing=0.5 * MM)
    write_simpack(w, tmp_path / "w.prw")
    back = read_simpack(tmp_path / "w.prw")
    np.testing.assert_allclose(back.y, w.y, atol=1e-12)
    np.testing.assert_allclose(back.dr, w.dr, atol=1e-12)


def test_roundtrip_simpack_rail_and_csv(tmp_path):
    r = rail_60e1("1/40", spacing=0.2 * MM)
    write_simpack(r, tmp_path / "r.prr")
    back = load_profile(tmp_path / "r.prr", "rail")
    np.testing.assert_allclose(back.z, r.z, atol=1e-12)
    write_csv(r, tmp_path / "r.csv")
    back = read_csv(tmp_path / "r.csv", "rail")
    np.testing.assert_allclose(back.y, r.y, atol=1e-12)
    w = s1002(spacing=0.5 * MM)
    write_csv(w, tmp_path / "w.csv")
    np.testing.assert_allclose(load_profile(tmp_path / "w.csv", "wheel").dr, w.dr, atol=1e-12)


def test_mirror_and_inversion_honoured(tmp_path):
    pts = _good_points()
    plain = read_simpack(_simpack(tmp_path, pts, name="a.prw"))
    mirrored = read_simpack(_simpack(tmp_path, [(-y, z) for y, z in pts][::-1], my=1, inv=1, name="b.prw"))
    np.testing.assert_allclose(mirrored.y, plain.y)
    np.testing.assert_allclose(mirrored.dr, plain.dr)


def test_manchester_wheel_orientation(reference_dir):
    w = read_simpack(reference_dir / "profiles" / "MBench_S1002_v3.prw")
    # trap T2/T3: after mirror.y the flange tip (28 mm) lies at y = -55 mm
    i = np.argmax(w.dr)
    assert w.y[i] == pytest.approx(-0.055, abs=0.3 * MM)
    assert w.dr[i] == pytest.approx(0.028, abs=1e-6)


@pytest.mark.parametrize("case,match", [
    ("missing_points_block", "missing 'point.begin'"),
    ("non_numeric", "non-numeric"),
    ("nan", "not finite"),
    ("few_points", "at least 10"),
    ("non_monotonic", "not monotonic"),
    ("self_intersection", "self-intersecting"),
    ("missing_header", "missing 'header.begin'"),
    ("bad_type", "expected 0 .rail. or 1 .wheel."),
])
def test_malformed_simpack_files(tmp_path, case, match):
    pts = _good_points()
    if case == "missing_points_block":
        path = tmp_path / "p.prw"
        path.write_text("header.begin\n type = 1\nheader.end\nspline.begin\nspline.end\n")
    elif case == "non_numeric":
        path = _simpack(tmp_path, "\n".join(f"{y} {z}" for y, z in pts[:5]) + "\n1.0 abc\n")
    elif case == "nan":
        path = _simpack(tmp_path, pts[:5] + [(1.0, float("nan"))] + pts[5:])
    elif case == "few_points":
        path = _simpack(tmp_path, pts[:6])
    elif case == "non_monotonic":
        path = _simpack(tmp_path, pts[:10] + [(pts[9][0] - 5.0, 3.0)] + [(y + 40, z) for y, z in pts[10:]])
    elif case == "self_intersection":
        loop = [(0, 0), (10, 0), (10, 10), (5, -5), (3, 8), (20, 1), (21, 1), (22, 1), (23, 1), (24, 1), (25, 1)]
        path = _simpack(tmp_path, loop)
    elif case == "missing_header":
        path = tmp_path / "p.prw"
        path.write_text(HEADER.format(type=1, my=0, inv=0, points="").split("header.end\n", 1)[1])
    elif case == "bad_type":
        path = _simpack(tmp_path, pts, type_=7)
    with pytest.raises(ProfileError, match=match) as err:
        read_simpack(path)
    assert str(path) in str(err.value)


def test_error_names_the_line(tmp_path):
    pts = _good_points()
    path = _simpack(tmp_path, "\n".join(f"{y} {z}" for y, z in pts[:5]) + "\n1.0 abc\n")
    with pytest.raises(ProfileError) as err:
        read_simpack(path)
    bad_line = path.read_text().splitlines().index("1.0 abc") + 1
    assert err.value.line == bad_line and f"line {bad_line}" in str(err.value)


@pytest.mark.parametrize("text,match", [("y,z\n1,2\n3,x\n", "non-numeric"),
                                        ("1,2\n2,3\n", "at least 10"),
                                        ("".join(f"{i},{i}\n" for i in range(12)) + "5,1\n", "monotonic"),
                                        ("".join(f"{i}\n" for i in range(12)), "2 columns")])
def test_malformed_csv(tmp_path, text, match):
    path = tmp_path / "p.csv"
    path.write_text(text)
    with pytest.raises(ProfileError, match=match):
        read_csv(path, "wheel")


def test_missing_file_and_wrong_kind(tmp_path, reference_dir):
    with pytest.raises(ProfileError, match="not found"):
        load_profile(tmp_path / "nope.prw", "wheel")
    with pytest.raises(ProfileError, match="rail profile, a wheel profile was expected"):
        load_profile(reference_dir / "profiles" / "MBench_UIC60_v3.prr", "wheel")


# ---------------------------------------------------------------------------------------------
# plausible size and units, point limit, fast self-intersection check (issue 18, defect 6)
# ---------------------------------------------------------------------------------------------
def _s1002_rows(scale=1.0, spike_at=None):
    w = s1002(spacing=0.5 * MM)
    y, z = w.y / MM * scale, w.dr / MM * scale
    if spike_at is not None:
        z = z.copy()
        z[spike_at] += 500.0
    return list(zip(y, z))


def _with_units(tmp_path, rows, f):
    path = _simpack(tmp_path, rows)
    path.write_text(path.read_text().replace("units.len.f = 1000", f"units.len.f = {f}"))
    return path


def test_mm_data_declared_metres_is_refused_fast(tmp_path):
    """units.len.f = 1 with data in mm once hung the contact-table sweep (> 150 s)."""
    import time

    path = _with_units(tmp_path, _s1002_rows(), 1)
    t0 = time.perf_counter()
    with pytest.raises(ProfileError, match="mm read as metres") as err:
        read_simpack(path)
    assert time.perf_counter() - t0 < 2.0
    assert str(path) in str(err.value) and "units.len.f = 1 " in str(err.value)


def test_metre_data_is_refused_naming_the_unit(tmp_path):
    path = _simpack(tmp_path, _s1002_rows(scale=1e-3))
    with pytest.raises(ProfileError, match="metres read as mm"):
        read_simpack(path)
    csv = tmp_path / "m.csv"
    csv.write_text("".join(f"{y / 1000},{z / 1000}\n" for y, z in _s1002_rows()))
    with pytest.raises(ProfileError, match=r"metres read as mm \(CSV profiles are in mm\)"):
        read_csv(csv, "wheel")


def test_spike_is_refused_naming_its_line(tmp_path):
    rows = _s1002_rows(spike_at=100)
    path = _simpack(tmp_path, rows)
    with pytest.raises(ProfileError, match="spans .* mm in height.*spike") as err:
        read_simpack(path)
    spike_line = next(i for i, t in enumerate(path.read_text().splitlines(), 1) if t.strip().startswith(f"{rows[100][0]} "))
    assert err.value.line == spike_line


def test_real_profiles_are_plausible(reference_dir):
    for name, kind in (("MBench_S1002_v3.prw", "wheel"), ("MBench_UIC60_v3.prr", "rail")):
        load_profile(reference_dir / "profiles" / name, kind)


def test_point_limit(tmp_path):
    from railwear.contact.profile_io import MAX_POINTS

    y = np.linspace(-60, 60, MAX_POINTS + 1)
    path = tmp_path / "big.csv"
    path.write_text("".join(f"{a:.6f},{0.001 * a * a:.6f}\n" for a in y))
    with pytest.raises(ProfileError, match=f"at most {MAX_POINTS}"):
        read_csv(path, "wheel")


def test_self_intersection_check_is_fast_on_large_profiles():
    """A profile that turns back in y (a vertical flange back measured with scatter) of MAX_POINTS
    points is checked in well under a second (the O(n²) check took 51 s for 40 k points)."""
    import time

    from railwear.contact.profile_io import MAX_POINTS, _segments_intersect

    y = np.linspace(-0.07, 0.07, MAX_POINTS)
    z = 0.001 * np.sin(40 * y)
    y[100:110] = y[100] - 1e-6 * np.arange(10)   # a small turn-back, no crossing
    t0 = time.perf_counter()
    assert _segments_intersect(y, z) is None
    assert time.perf_counter() - t0 < 1.0


def _brute_intersect(y, z):
    n = y.size - 1
    for i in range(n):
        for j in range(i + 2, n):
            r = (y[i + 1] - y[i], z[i + 1] - z[i])
            s_ = (y[j + 1] - y[j], z[j + 1] - z[j])
            den = r[0] * s_[1] - r[1] * s_[0]
            if den == 0:
                continue
            q = (y[j] - y[i], z[j] - z[i])
            t = (q[0] * s_[1] - q[1] * s_[0]) / den
            u = (q[0] * r[1] - q[1] * r[0]) / den
            if 1e-12 < t < 1 - 1e-12 and 1e-12 < u < 1 - 1e-12:
                return True
    return False


def test_self_intersection_matches_brute_force():
    """Property: the sorted-interval check finds a crossing exactly when the all-pairs check does."""
    from hypothesis import given, settings, strategies as st

    from railwear.contact.profile_io import _segments_intersect

    @settings(max_examples=300, deadline=None)
    @given(st.lists(st.tuples(st.integers(-20, 20), st.integers(-20, 20)), min_size=4, max_size=25))
    def check(pts):
        y = np.array([p[0] for p in pts], float) + 1e-3 * np.arange(len(pts))
        z = np.array([p[1] for p in pts], float)
        assert (_segments_intersect(y, z) is not None) == _brute_intersect(y, z)

    check()


def test_written_profiles_have_normal_permissions(tmp_path):
    import os
    import stat

    old = os.umask(0o022)
    try:
        write_csv(s1002(spacing=0.5 * MM), tmp_path / "w.csv")
        write_simpack(s1002(spacing=0.5 * MM), tmp_path / "w.prw")
    finally:
        os.umask(old)
    for name in ("w.csv", "w.prw"):
        assert stat.S_IMODE((tmp_path / name).stat().st_mode) == 0o644
