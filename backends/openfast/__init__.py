"""openfast: OpenFAST v5 itself as a backend, a reference for any spec and case on demand.

The deck is written by :mod:`harness.deck.writer`; the executable is found through the backend option
``exe``, the environment variable ``KANEWT_OPENFAST`` or ``openfast`` on ``PATH``
(:mod:`backends.openfast.executable`). ``campbell``: OpenFAST's own ``CalcSteady`` linearization, its ``.lin``
files read by ``harness.physics.modal.lin_files`` (:mod:`backends.openfast.campbell`). ``modes``: one OpenFAST
linearization of the case's operating point with zero deflections (:mod:`backends.openfast.modes`). ``fingerprint``: the
results store keys a run by the deck it writes and the OpenFAST version, not by kanewt's physics sources
(:mod:`backends.openfast.fingerprint`).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from harness.run.registry import Backend


def backends() -> list[Backend]:
    from backends.openfast.campbell import campbell_for_case
    from backends.openfast.executable import version
    from backends.openfast.fingerprint import fingerprint
    from backends.openfast.modes import modes_for_case
    from backends.openfast.run import simulate
    from harness.run.registry import Backend

    return [Backend(
        name="openfast",
        description="OpenFAST v5 (ElastoDyn, AeroDyn, InflowWind, ServoDyn) on the deck kanewt writes for the case",
        simulate=simulate, version=version, modes=modes_for_case, campbell=campbell_for_case,
        fingerprint=fingerprint, unavailable=_unavailable)]


def _unavailable() -> str | None:
    """Why OpenFAST cannot run here (no executable found, :func:`backends.openfast.executable.find_executable`),
    or None."""
    from backends.openfast.executable import find_executable
    from harness.errors import KanewtError

    try:
        find_executable()
    except KanewtError as exc:
        return str(exc)
    return None
