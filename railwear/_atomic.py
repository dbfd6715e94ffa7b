"""The one atomic writer of railwear: files are never half-written.

A file is written to a temporary file in the target folder and renamed onto the target only when
the writing succeeded (``os.replace``, atomic on POSIX); on an error the temporary file is removed
and the target is left as it was. The file gets ordinary permissions, ``0o666 & ~umask``
(0644 under the usual umask 022), not the private 0600 of :func:`tempfile.mkstemp`.

* :func:`atomic_write` — context manager: an open file (``mode="wb"`` / ``"w"``) or, with
  ``mode=None``, the temporary path for writers that open the file themselves (h5py, savefig).
* :func:`save_figure` — save a matplotlib Figure through :func:`atomic_write` (the format follows
  the suffix).

Only the standard library is imported here (matplotlib is touched only through the figure passed).
"""
from __future__ import annotations

import contextlib
import os
import tempfile
from pathlib import Path

__all__ = ["atomic_write", "save_figure", "FIGURE_FORMATS", "file_mode"]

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
    so format-by-suffix writers keep working). The folder is created if missing. On success the
    temporary file replaces ``path``; on any exception it is removed and ``path`` is untouched.
    """
    if mode not in (None, "w", "wb"):
        raise ValueError(f"atomic_write: mode must be 'wb', 'w' or None, got {mode!r}")
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.stem}.", suffix=suffix or path.suffix or ".tmp",
                               dir=path.parent)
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
