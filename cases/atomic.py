"""Results are never half-written: the package's one atomic writer, re-exported for ``cases``.

:func:`atomic_write` and :func:`save_figure` live in :mod:`railwear._atomic` (standard library
only, so ``wear`` and ``contact`` can use it too); :func:`atomic_output` is the path-yielding form
used by the HDF5 and table writers (``atomic_write(path, mode=None)``).
"""
from __future__ import annotations

from railwear._atomic import FIGURE_FORMATS, atomic_write, file_mode, save_figure

__all__ = ["atomic_output", "atomic_write", "save_figure", "file_mode", "FIGURE_FORMATS"]


def atomic_output(path, suffix: str | None = None):
    """Yield a temporary path beside ``path``; on success it replaces ``path`` atomically.

    On an exception the temporary file is removed and ``path`` is left untouched.
    Same as ``atomic_write(path, mode=None, suffix=suffix)``.
    """
    return atomic_write(path, mode=None, suffix=suffix)
