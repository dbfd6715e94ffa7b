"""Exceptions of the contact package: each names the file/argument and the reason."""
from railwear.errors import RailwearError


class ProfileError(RailwearError, ValueError):
    """A wheel or rail profile (file or parameters) is unusable.

    The message names the file (if any), the line (if known) and the reason, e.g.
    ``ProfileError: wheel.prw, line 42: non-numeric value 'abc'``.
    """

    def __init__(self, reason: str, file: str | None = None, line: int | None = None):
        self.reason = reason
        self.file = file
        self.line = line
        where = ""
        if file is not None:
            where = f"{file}"
            if line is not None:
                where += f", line {line}"
            where += ": "
        super().__init__(where + reason)


class ContactError(RailwearError, ValueError):
    """Contact geometry or contact mechanics cannot be computed for the given input.

    Raised instead of returning NaN (e.g. no contact found, a non-positive load, a concave
    Hertz case); the message names the argument and the reason.
    """
