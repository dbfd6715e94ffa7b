"""Exceptions of the ``wagon_model`` package.

Every exception names the *field* (parameter, argument or data column) that is wrong and the
*reason*, e.g. ``ParameterError: PrimarySuspension.k_outer: must lie in (0, k_total) = (0, 1306000)
N/m, got 1400000``. All derive from :class:`WagonModelError`, itself a :class:`ValueError` and a
:class:`railwear.errors.RailwearError`, so the CLI can catch one class and print one line.
"""
from __future__ import annotations

from railwear.errors import RailwearError, RunFailedError

__all__ = [
    "WagonModelError",
    "ParameterError",
    "TrackError",
    "SimulationError",
    "DerailmentError",
]


class WagonModelError(RailwearError, ValueError):
    """Base class: bad input or an impossible state in the wagon model.

    Attributes
    ----------
    field : str | None
        Name of the offending parameter / argument (``"Class.field"`` for dataclass fields).
    reason : str
        Human-readable reason.
    """

    def __init__(self, reason: str, field: str | None = None):
        self.reason = reason
        self.field = field
        super().__init__(f"{field}: {reason}" if field else reason)


class ParameterError(WagonModelError):
    """A vehicle / suspension / track-model parameter is out of its valid range."""


class TrackError(WagonModelError):
    """A track layout, track query or irregularity specification is unusable."""


class SimulationError(WagonModelError, RunFailedError):
    """A simulation could not be run or did not converge (for the Exudyn assembly).

    A run failure: the command line exits with status 3 (:class:`railwear.errors.RunFailedError`).
    """

    exit_code = RunFailedError.exit_code


class DerailmentError(SimulationError):
    """The simulated vehicle left the rails (e.g. flange climb, wheel lift beyond the limit)."""
