"""Damaged result files (issue 18, defect 2): ``railwear show`` / ``plot`` on a file that is not
HDF5, truncated, corrupted in the middle, a folder or a foreign HDF5 file end with one line and
exit status 2 (they gave OSError tracebacks or internal errors); reading damaged files in-process
raises :class:`railwear.hdf5.ResultFileError` and nothing else."""
from __future__ import annotations

from pathlib import Path

import h5py
import numpy as np
import pytest

from _tiny import one_line_error, tiny_case
from railwear.cases.cli import main
from railwear.cases.config import load_case
from railwear.errors import EXIT_BAD_INPUT
from railwear.hdf5 import ResultFileError


@pytest.fixture(scope="module")
def result_file(tmp_path_factory):
    from railwear.cases.run import run_case

    tmp = tmp_path_factory.mktemp("result")
    case = load_case(tiny_case(tmp))
    s = run_case(case, quiet=True)
    assert s.status == "complete"
    return Path(s.result_file)


def _damaged(result_file: Path, folder: Path) -> dict[str, Path]:
    data = result_file.read_bytes()
    folder.mkdir()
    files = {}
    files["text"] = folder / "text.h5"
    files["text"].write_text("status = complete\n")
    files["truncated"] = folder / "truncated.h5"
    files["truncated"].write_bytes(data[: len(data) // 2])
    # corrupted in the middle: the compressed chunk of the wear depth (what plot reads)
    with h5py.File(result_file, "r") as f:
        info = f["summary/depth"].id.get_chunk_info(0)
    b = bytearray(data)
    b[info.byte_offset: info.byte_offset + info.size] = bytes(info.size)
    files["corrupted"] = folder / "corrupted.h5"
    files["corrupted"].write_bytes(bytes(b))
    files["folder"] = folder / "folder.h5"
    files["folder"].mkdir()
    files["foreign"] = folder / "foreign.h5"
    with h5py.File(files["foreign"], "w") as f:
        f["x"] = [1.0]
    return files


@pytest.mark.parametrize("command", ["show", "plot"])
def test_damaged_result_files_one_line_exit_2(result_file, tmp_path, capsys, command):
    files = _damaged(result_file, tmp_path / "damaged")
    expected = {"text": "not an HDF5 file", "truncated": "truncated", "folder": "is a folder",
                "foreign": "no format attribute", "corrupted": "damaged railwear run file"}
    for kind, path in files.items():
        if command == "show" and kind == "corrupted":
            continue            # show does not read the wear depth (covered in-process below)
        rc = main(["-q", command, str(path)] + (["--out", str(tmp_path / "figs")] if command == "plot" else []))
        assert rc == EXIT_BAD_INPUT, kind
        one_line_error(capsys.readouterr().err, f"railwear {command}: error: ResultFileError: {path}",
                        expected[kind])
    assert not list((tmp_path / "figs").glob("*.png")) if (tmp_path / "figs").exists() else True


def test_damage_anywhere_is_a_result_file_error(result_file, tmp_path, monkeypatch):
    """Overwrite 256 bytes at 40 places (headers, B-trees, compressed chunks), or cut the file:
    reading it (summary, plot data, open_result) works or raises ResultFileError, nothing else."""
    import railwear
    import railwear.wear.report as report
    from railwear.cases.results import read_summary
    from railwear.cases.run import plot_result

    monkeypatch.setattr(report, "plot_wear_depth", lambda *a, **k: None)    # reading only
    monkeypatch.setattr(report, "plot_profiles", lambda *a, **k: None)
    monkeypatch.setattr(report, "plot_measures", lambda *a, **k: None)
    monkeypatch.setattr(report, "plot_profiles_at", lambda *a, **k: None)
    data = result_file.read_bytes()
    rng = np.random.default_rng(18)
    refused = 0
    for k in range(48):
        b = bytearray(data)
        if k < 40:
            pos = int(len(data) * k / 40)
            b[pos: pos + 256] = rng.integers(0, 256, 256, dtype=np.uint8).tobytes()
        else:
            b = b[: int(len(data) * (k - 39) / 9)]
        p = tmp_path / f"d{k}.h5"
        p.write_bytes(bytes(b))
        for read in (read_summary, railwear.open_result, lambda q: plot_result(q, tmp_path)):
            try:
                read(p)
            except ResultFileError as exc:
                assert "\n" not in exc.one_line() and str(p) in str(exc)
                refused += 1
    assert refused > 20


