"""`railwear geometry` end to end: figure, JSON keys and values, one-line errors."""
import json
import subprocess
import sys
from pathlib import Path

import pytest

from railwear.cases.cli import main
from railwear.contact.profile_io import write_simpack
from railwear.contact.profiles import s1002


def test_geometry_command_json_and_figure(tmp_path, capsys):
    out_json = tmp_path / "g.json"
    rc = main(["geometry", "--wheel", "S1002", "--rail", "60E1", "--inclination", "1/40",
               "--out", str(tmp_path), "--json", str(out_json)])
    assert rc == 0
    cap = capsys.readouterr()
    assert "tan(gamma_e)" in cap.out                     # the report on stdout
    assert "figure:" in cap.err and "numbers:" in cap.err   # files written: messages on stderr
    png = next(tmp_path.glob("geometry_*.png"))
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    data = json.loads(out_json.read_text())
    for key in ("y_mm", "dr_mm", "roll_rad", "contacts", "conicity"):
        assert key in data
    assert len(data["y_mm"]) == len(data["dr_mm"]) == len(data["roll_rad"]) == len(data["contacts"])
    pt = data["contacts"][0]["left"][0]
    assert set(pt) >= {"wheel_y_mm", "rail_y_mm", "rolling_radius_mm", "contact_angle_rad"}
    amps = [c["amplitude_mm"] for c in data["conicity"]]
    assert amps == list(range(1, 11))
    c3 = data["conicity"][2]["tan_gamma_e"]
    assert c3 == pytest.approx(0.184, abs=0.01)        # brief §2.3
    assert not list(tmp_path.glob(".*"))               # no temporary files left behind


def test_scaled_factor_and_wheel_file(tmp_path, capsys):
    assert main(["geometry", "--a", "1.03", "--out", str(tmp_path)]) == 0
    assert "S1002A103" in capsys.readouterr().out
    f = tmp_path / "w.prw"
    write_simpack(s1002(), f)
    assert main(["geometry", "--wheel-file", str(f), "--plot", str(tmp_path / "x.png")]) == 0
    assert (tmp_path / "x.png").exists()


@pytest.mark.parametrize("argv,needle", [
    (["geometry", "--a", "1.5"], "outside [0.90, 1.10]"),
    (["geometry", "--wheel", "P8"], "unknown wheel profile"),
    (["geometry", "--inclination", "1/x"], "rail inclination"),
    (["geometry", "--wheel-file", "/nonexistent/w.prw"], "file not found"),
    (["geometry", "--gauge", "2.5"], "gauge"),
])
def test_bad_input_is_one_line(tmp_path, capsys, argv, needle):
    rc = main(argv + ["--out", str(tmp_path)])
    err = capsys.readouterr().err.strip()
    assert rc == 2
    assert needle in err and "\n" not in err and "Traceback" not in err


def test_console_script_help():
    exe = Path(sys.executable).with_name("railwear")
    if not exe.exists():
        pytest.skip("railwear console script not installed in this environment")
    out = subprocess.run([str(exe), "geometry", "--help"], capture_output=True, text=True, check=True).stdout
    assert "--inclination" in out and "--json" in out
