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
