"""Errors of the Bladed-style controller interface (all :class:`harness.errors.KanewtError`).

* :class:`ControllerLoadError`: the library, its procedure, the controller's input file or the folder
  for its output files is missing or unusable (checked before the library is called, because a
  Fortran controller that cannot open a file stops the whole process instead of returning an error).
* :class:`ControllerAbort`: the controller returned ``aviFAIL < 0``; ServoDyn treats this as a fatal
  error (``BladedInterface.f90``, ``CallBladedLegacyDLL``: ``ErrStat = ErrID_Fatal`` with the DLL's
  ``avcMSG`` as the message). It is also a :class:`harness.errors.SimulationError`.
* :class:`ControllerProtocolError`: the DLL returned a demand ServoDyn rejects as fatal
  (``CheckDLLReturnValues``/``Retrieve_avrSWAP``: generator contactor not 0/1, brake flag not 0/1/16,
  too many logging channels). Also a :class:`harness.errors.SimulationError`.
"""

from __future__ import annotations

from harness.errors import KanewtError, SimulationError

__all__ = ["ControllerError", "ControllerLoadError", "ControllerAbort", "ControllerProtocolError"]


class ControllerError(KanewtError):
    """Base class of the controller interface's errors."""


class ControllerLoadError(ControllerError):
    """A controller library, procedure or file cannot be used; ``path`` names the offending file."""

    def __init__(self, message: str, path: str | None = None) -> None:
        self.path = path
        super().__init__(message)


class ControllerAbort(ControllerError, SimulationError):
    """The controller asked to stop the simulation (``aviFAIL < 0``).

    Attributes:
        message: the controller's own message (``avcMSG``), stripped of its C terminator.
        time: simulation time of the call (s); ``status``: the call's ``avrSWAP(1)``;
        library: the library file; fail: the returned ``aviFAIL``.
    """

    def __init__(self, message: str, *, library: str, time: float, status: int, fail: int) -> None:
        self.message = message
        self.library = library
        self.time = time
        self.status = status
        self.fail = fail
        text = message if message else "(no message)"
        super().__init__(f"{library}: controller aborted (aviFAIL = {fail}) at t = {time:.4f} s, "
                         f"status {status}: {text}")


class ControllerProtocolError(ControllerError, SimulationError):
    """ServoDyn cannot use what the DLL returned; the message quotes ServoDyn's and names the record."""

    def __init__(self, message: str, *, library: str, time: float) -> None:
        self.library = library
        self.time = time
        super().__init__(f"{library}: at t = {time:.4f} s: {message}")
