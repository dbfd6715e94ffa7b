"""Errors raised by :mod:`surrogate` for bad user input.

Every message is one line and names what is wrong: the file, the column and the row (1-based line
number in the file) where that applies, so ``railwear surrogate`` can print it as is.
"""
from __future__ import annotations

from railwear.errors import RailwearError


class SurrogateError(RailwearError, ValueError):
    """Bad input to the surrogate package (table, design, options, points).

    Subclasses :class:`ValueError` so that generic callers can still catch it; as a
    :class:`railwear.errors.RailwearError` the ``railwear`` CLI prints it in one line (exit status 2).
    """

    def __init__(self, message: str) -> None:
        # keep the message on one line whatever the caller passed in
        super().__init__(" ".join(str(message).split()))


class SurrogateWarning(UserWarning):
    """The fit or a prediction is legal but not to be trusted as it stands: a constant output (no
    optimum exists), or prediction points outside the training data's box (extrapolation)."""
