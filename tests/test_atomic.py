"""The atomic writer (railwear._atomic): recognisable temporary names, stale ones of killed
processes cleaned up on the next write, and the writability check run before long computations
(issue 18, defects 4 and 9)."""
from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from railwear._atomic import atomic_write, check_writable, clean_stale_temp, is_temp_name
from railwear.errors import OutputError, RailwearError

_KILLED_WRITER = """
import os, signal, sys
from railwear._atomic import atomic_write
with atomic_write(sys.argv[1], "wb") as fh:
    fh.write(b"half a file")
    fh.flush()
    os.kill(os.getpid(), signal.SIGKILL)
"""


def unwritable_folder(tmp_path: Path) -> Path:
    """A folder this process cannot write into: a read-only folder (as a normal user), /sys
    (as root, who ignores permissions); skip when neither works."""
    if os.geteuid() != 0:
        d = tmp_path / "read_only"
        d.mkdir()
        d.chmod(0o555)
        return d
    d = Path("/sys")
    try:
        (d / "railwear-probe").touch()
    except OSError:
        return d
    pytest.skip("no unwritable folder available")


def test_temp_file_of_a_killed_writer_is_cleaned_up_by_the_next_write(tmp_path):
    target = tmp_path / "result.h5"
    p = subprocess.run([sys.executable, "-c", _KILLED_WRITER, str(target)], timeout=60)
    assert p.returncode == -signal.SIGKILL
    left = [q.name for q in tmp_path.iterdir()]
    assert not target.exists() and len(left) == 1 and is_temp_name(left[0]), left   # recognisable
    with atomic_write(tmp_path / "other.json", "w") as fh:      # the next write in that folder
        fh.write("{}")
    assert sorted(q.name for q in tmp_path.iterdir()) == ["other.json"]


def test_temp_files_of_live_processes_are_kept(tmp_path):
    """A sweep's workers write into one folder at once: only dead writers' files are stale."""
    child = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])
    try:
        from railwear._atomic import _host

        live = tmp_path / f".railwear-tmp.{_host()}.{child.pid}.r.h5.abc.h5"
        mine = tmp_path / f".railwear-tmp.{_host()}.{os.getpid()}.s.h5.abc.h5"
        dead = tmp_path / f".railwear-tmp.{_host()}.999999999.t.h5.abc.h5"
        old = tmp_path / ".railwear-tmp.otherhost.12.u.h5.abc.h5"
        for q in (live, mine, dead, old):
            q.write_bytes(b"x")
        os.utime(old, (time.time() - 2 * 86400,) * 2)
        other = tmp_path / ".railwear-tmp.otherhost.13.v.h5.abc.h5"     # another node, recent
        other.write_bytes(b"x")
        removed = clean_stale_temp(tmp_path)
        assert sorted(removed) == sorted([dead, old])
        assert live.exists() and mine.exists() and other.exists()
    finally:
        child.kill()
        child.wait()


def test_check_writable(tmp_path):
    assert check_writable(tmp_path / "new" / "deeper" / "r.h5") == tmp_path / "new" / "deeper"
    assert not (tmp_path / "new").exists()                         # nothing created
    plain = tmp_path / "plain.txt"
    plain.write_text("x")
    cases = [
        (dict(path=plain / "r.json"), "plain.txt is a file, not a folder"),
        (dict(path=plain / "out", folder=True), "plain.txt is a file, not a folder"),
        (dict(path=tmp_path), "is a folder, not a file"),
        (dict(path=tmp_path / "missing" / "r.json", create=False), "does not exist (create it first)"),
        (dict(path=unwritable_folder(tmp_path) / "out" / "r.h5"), "cannot write in"),
    ]
    for kw, words in cases:
        with pytest.raises(OutputError) as err:
            check_writable(**kw, what="--json")
        msg = str(err.value)
        assert words in msg and "\n" not in msg and msg.startswith("--json "), msg
        assert isinstance(err.value, RailwearError) and isinstance(err.value, OSError)
        assert err.value.exit_code == 2
    assert [q.name for q in tmp_path.iterdir() if q.name != "read_only"] == ["plain.txt"]   # no probes left
