"""The one atomic writer of railwear: files are never half-written.

A file is written to a temporary file in the target folder and renamed onto the target only when
the writing succeeded (``os.replace``, atomic on POSIX); on an error the temporary file is removed
and the target is left as it was. The file gets ordinary permissions, ``0o666 & ~umask``
(0644 under the usual umask 022), not the private 0600 of :func:`tempfile.mkstemp`.

Temporary files are named ``.railwear-tmp.<host>.<pid>.<target name>.<random><suffix>``
(:data:`TEMP_TAG`), so that one left behind by a process that was killed (SIGKILL, power loss)
is recognised: :func:`clean_stale_temp` removes those of dead processes on this host (and any
older than :data:`STALE_AGE_S`), and every :func:`atomic_write` calls it on its folder first.

* :func:`atomic_write` — context manager: an open file (``mode="wb"`` / ``"w"``) or, with
  ``mode=None``, the temporary path for writers that open the file themselves (h5py, savefig).
* :func:`save_figure` — save a matplotlib Figure through :func:`atomic_write` (the format follows
  the suffix).
* :func:`check_writable` — can a file (or files in a folder) be written there? Checked before a
  long computation, without creating anything; raises :class:`railwear.errors.OutputError`.

Only the standard library is imported here (matplotlib is touched only through the figure passed).
"""
from __future__ import annotations

import contextlib
import os
import re
import socket
import tempfile
import time
from pathlib import Path

from railwear.errors import OutputError

__all__ = ["atomic_write", "save_figure", "FIGURE_FORMATS", "file_mode", "check_writable",
           "clean_stale_temp", "is_temp_name", "TEMP_TAG", "STALE_AGE_S"]

#: first part of the name of every temporary file railwear writes
TEMP_TAG = ".railwear-tmp"
#: a temporary file older than this [s] is stale whoever wrote it (no write lasts that long)
STALE_AGE_S = 24 * 3600.0
_TEMP_RE = re.compile(r"^\.railwear-tmp\.(?P<host>[^.]*)\.(?P<pid>\d+)\.")

#: figure formats :func:`save_figure` writes (the file suffix, lower case, without the dot)
FIGURE_FORMATS = ("png", "pdf", "svg", "jpg", "jpeg")


def _umask() -> int:
    """The process umask, read without changing it where the OS allows (Linux ``/proc``)."""
    try:
        with open("/proc/self/status", encoding="ascii") as fh:
            for line in fh:
                if line.startswith("Umask:"):
                    return int(line.split()[1], 8)
    except (OSError, ValueError, IndexError):
        pass
    mask = os.umask(0o022)      # portable fallback (sets and restores it at once)
    os.umask(mask)
    return mask


def _host() -> str:
    """This machine's name as it appears in temporary file names (no dots)."""
    return re.sub(r"[^A-Za-z0-9_-]", "-", socket.gethostname() or "host")[:64]


def is_temp_name(name: str) -> bool:
    """Whether ``name`` is a railwear temporary file name (see :data:`TEMP_TAG`)."""
    return _TEMP_RE.match(name) is not None


def _alive(pid: int) -> bool:
    if pid == os.getpid():
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except OSError:         # EPERM: it exists (another user's process)
        return True
    return True


def clean_stale_temp(folder) -> list[Path]:
    """Remove the stale railwear temporary files in ``folder``: those written on this host by a
    process that no longer runs (killed in the middle of a write), and any older than
    :data:`STALE_AGE_S`. Files of live processes (a sweep's other workers) are kept. Returns the
    removed paths; errors (a folder that is missing or read-only) are ignored."""
    removed = []
    host, now = _host(), time.time()
    try:
        entries = list(os.scandir(folder))
    except OSError:
        return removed
    for e in entries:
        m = _TEMP_RE.match(e.name)
        if m is None:
            continue
        try:
            old = now - e.stat(follow_symlinks=False).st_mtime > STALE_AGE_S
            if old or (m["host"] == host and not _alive(int(m["pid"]))):
                os.unlink(e.path)
                removed.append(Path(e.path))
        except OSError:
            continue
    return removed


def _describe(exc: OSError) -> str:
    return exc.strerror or type(exc).__name__


def check_writable(path, *, folder: bool = False, create: bool = True, what: str = "output") -> Path:
    """Check, without creating anything, that ``path`` can be written: a file (default) or, with
    ``folder=True``, a folder to write files into. ``create``: missing folders may be created
    (then the nearest existing one must be writable); otherwise the folder must exist.

    Raises :class:`railwear.errors.OutputError` (one line naming ``what`` and the path) when a
    part of the path is a regular file, the target is a folder where a file is wanted, the folder
    is missing (``create=False``) or not writable (probed by creating and removing a temporary
    file: permissions, read-only file systems and root alike). Returns the folder that will hold
    the files."""
    path = Path(path)
    target_dir = path if folder else path.parent
    if not folder and path.is_dir():
        raise OutputError(f"{what} {path}: is a folder, not a file")
    d = target_dir
    while not d.exists() and not d.is_symlink():
        if not create:
            raise OutputError(f"{what} {path}: the folder {target_dir} does not exist (create it first)")
        if d.parent == d:
            break
        d = d.parent
    if not d.is_dir():
        raise OutputError(f"{what} {path}: {d} is a file, not a folder")
    try:
        fd, probe = tempfile.mkstemp(prefix=f"{TEMP_TAG}.{_host()}.{os.getpid()}.probe.", dir=d)
        os.close(fd)
        os.unlink(probe)
    except OSError as exc:
        where = "" if d == target_dir else " (the nearest existing folder)"
        raise OutputError(f"{what} {path}: cannot write in {d}{where}: {_describe(exc)}") from None
    return target_dir


def file_mode() -> int:
    """Permission bits of a newly written file: ``0o666 & ~umask`` (0o644 under umask 022)."""
    return 0o666 & ~_umask()


@contextlib.contextmanager
def atomic_write(path, mode: str | None = "wb", *, encoding: str | None = None,
                 suffix: str | None = None):
    """Write ``path`` atomically.

    ``mode`` ``"wb"`` (default) or ``"w"`` yields the open temporary file (text mode: ``encoding``,
    default UTF-8); ``mode=None`` yields the temporary :class:`~pathlib.Path` (an empty file) for
    writers that open it by name. ``suffix`` is the temporary file's suffix (default the target's,
    so format-by-suffix writers keep working). The folder is created if missing; stale temporary
    files in it are removed first (:func:`clean_stale_temp`). On success the temporary file
    replaces ``path``; on any exception it is removed and ``path`` is untouched.
    """
    if mode not in (None, "w", "wb"):
        raise ValueError(f"atomic_write: mode must be 'wb', 'w' or None, got {mode!r}")
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    clean_stale_temp(path.parent)
    fd, tmp = tempfile.mkstemp(prefix=f"{TEMP_TAG}.{_host()}.{os.getpid()}.{path.name}.",
                               suffix=suffix or path.suffix or ".tmp", dir=path.parent)
    tmp = Path(tmp)
    try:
        os.chmod(tmp, file_mode())          # an ordinary file, not mkstemp's private 0600
        if mode is None:
            os.close(fd)
            fd = -1
            yield tmp
        else:
            kw = {"encoding": encoding or "utf-8"} if mode == "w" else {}
            with os.fdopen(fd, mode, **kw) as fh:
                fd = -1
                yield fh
        os.replace(tmp, path)
    except BaseException:
        if fd >= 0:
            os.close(fd)
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise


def save_figure(fig, path, *, dpi: float = 150) -> Path:
    """Save the matplotlib ``fig`` to ``path`` atomically (format from the suffix: png, pdf, svg,
    jpg); returns the path. Raises :class:`ValueError` for another suffix. The figure stays open
    (a figure made by pyplot is the caller's to close)."""
    path = Path(path)
    fmt = path.suffix.lower().lstrip(".")
    if fmt not in FIGURE_FORMATS:
        raise ValueError(f"{path}: unsupported figure format '{path.suffix}' "
                         f"({', '.join(FIGURE_FORMATS)})")
    with atomic_write(path, "wb") as fh:
        fig.savefig(fh, format="jpeg" if fmt == "jpg" else fmt, dpi=dpi)
    return path
