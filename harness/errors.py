"""User-facing error types of kanewt.

Every error a user can cause (a bad deck, spec, case or output file, a failed simulation)
is a :class:`KanewtError`; the CLI prints ``str(err)`` on one line and exits with code 2.
Programming errors stay ordinary Python exceptions.
"""

from __future__ import annotations

__all__ = [
    "KanewtError",
    "DeckError",
    "CaseError",
    "SpecError",
    "OutFileError",
    "ChannelError",
    "SimulationError",
    "UnsupportedCaseError",
]


class KanewtError(Exception):
    """Base class of all user-facing kanewt errors."""


def _location(file: str | None, line: int | None) -> str:
    """Return ``"FILE:LINE: "``, ``"FILE: "`` or ``""`` depending on what is known."""
    if file is None:
        return ""
    return f"{file}:{line}: " if line is not None else f"{file}: "


class DeckError(KanewtError):
    """An OpenFAST input deck (or other line-oriented input) has an unexpected entry.

    The message reads ``"FILE:LINE: expected EXPECTED, found FOUND"`` followed by
    ``" (HINT)"`` when a hint is given. ``line`` is 1-based, or ``None`` for file-level problems.
    """

    def __init__(self, file: str, line: int | None, expected: str, found: str, hint: str = "") -> None:
        self.file = str(file)
        self.line = line
        self.expected = expected
        self.found = found
        self.hint = hint
        msg = f"{_location(self.file, line)}expected {expected}, found {found}"
        if hint:
            msg += f" ({hint})"
        super().__init__(msg)


class MissingDeckFile(DeckError):
    """A file an OpenFAST deck names does not exist (the deck is incomplete)."""


class CaseError(KanewtError):
    """A load case is ill-formed or inconsistent with the model."""


class UnsupportedCaseError(CaseError, NotImplementedError):
    """A backend's model cannot run this case by its definition (e.g. a controller DLL for a model with a
    prescribed rotor speed, aerodynamics for a structure-only backend). A :class:`CaseError` (exit 2 in the
    CLI) and a ``NotImplementedError``, so that the results store and the nightly record it as "unsupported"
    (:func:`harness.run.store.classify_exception`), not as a failure."""


class SpecError(KanewtError):
    """A turbine specification violates one or more rules.

    ``problems`` lists the individual violations (one human-readable string each).
    """

    def __init__(self, message: str, problems: list[str] | None = None) -> None:
        self.problems = list(problems) if problems is not None else [message]
        super().__init__(message)


class OutFileError(KanewtError):
    """An OpenFAST output file (``.out``/``.outb``) or kanewt result file cannot be read or written.

    The message is prefixed with ``"FILE:LINE: "`` (or ``"FILE: "``) when the location is known.
    """

    def __init__(self, message: str, *, file: str | None = None, line: int | None = None) -> None:
        self.file = None if file is None else str(file)
        self.line = line
        self.reason = message
        super().__init__(_location(self.file, line) + message)


class ChannelError(KanewtError, KeyError):
    """A requested output channel does not exist in a result (also a ``KeyError``)."""

    def __str__(self) -> str:  # KeyError would repr() the message
        return str(self.args[0]) if self.args else ""


class SimulationError(KanewtError):
    """A simulation backend failed (diverged, did not converge, or crashed)."""
