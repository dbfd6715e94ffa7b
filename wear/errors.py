"""Exceptions of the wear package."""
from __future__ import annotations

from railwear.errors import RailwearError


class WearError(RailwearError, ValueError):
    """Invalid input to a wear computation (a law, a depth, samples, a profile update, a plot).

    The message names the offending field and the reason, e.g.
    ``WearError: delta_d: must be > 0 (got -1e-05 m)``. ``field`` and ``reason`` are kept as
    attributes so callers (the CLI) can print them in one line.
    """

    def __init__(self, field: str, reason: str):
        self.field = field
        self.reason = reason
        super().__init__(f"{field}: {reason}")
