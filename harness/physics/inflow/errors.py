"""Errors of the inflow package (all :class:`harness.errors.KanewtError`).

* :class:`WindFileError`: a wind file cannot be used (missing, truncated, malformed row, wrong
  magic number, a grid that does not cover the rotor); the message starts with ``FILE:LINE:``
  (text files) or ``FILE:`` (binary files) and says what was expected.
* :class:`WindRangeError`: a requested point or time lies outside the wind field, where
  InflowWind v5 stops the simulation with a fatal error (``IfW_FlowField.f90``,
  ``Grid3DField_GetCell``); the message names the file, the time and the point.
* :class:`WindInputError`: a bad plain parameter (non-finite speed, non-positive reference height).
"""

from __future__ import annotations

from pathlib import Path

from harness.errors import KanewtError

__all__ = ["InflowError", "WindFileError", "WindRangeError", "WindInputError"]


class InflowError(KanewtError, ValueError):
    """Base class of the inflow errors."""


class WindFileError(InflowError):
    """A wind file is unusable: ``"FILE:LINE: message"`` (``line`` is 1-based, or None)."""

    def __init__(self, file: str | Path, message: str, line: int | None = None) -> None:
        self.file = str(file)
        self.line = line
        self.reason = message
        where = f"{self.file}:{line}: " if line is not None else f"{self.file}: "
        super().__init__(where + message)


class WindRangeError(InflowError):
    """A point or a time outside the wind field (InflowWind stops with a fatal error there)."""


class WindInputError(InflowError):
    """A plain wind parameter is invalid (the message names the parameter and the value found)."""
