"""The degrees of freedom of the ElastoDyn-class turbine: names, order, indices and ElastoDyn switches.

Every backend, the case files and the output channels (``Q_<DOF>``, ``QD_<DOF>``) use this one vocabulary.
The 16 DOFs in kanewt order (the order of the q and u vectors):

    TFA1 TFA2 TSS1 TSS2 Yaw GeAz DrTr B1F1 B1E1 B1F2 B2F1 B2E1 B2F2 B3F1 B3E1 B3F2

tower fore-aft and side-to-side modes 1 and 2, nacelle yaw, generator azimuth, drivetrain twist, then per
blade k its first flap, first edge and second flap mode (:data:`BLADE_MODES`, the mode order of every blade
array in :mod:`harness.physics.structure` too). Each DOF is switched by one ElastoDyn input flag
(ElastoDyn input file, ``FlapDOF1 ... TwSSDOF2``; ElastoDyn.f90 ``SetEnabledDOFIndexArrays``); a case's
``[dofs]`` table holds these flags (:data:`DOF_FLAGS`).
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping

from harness.errors import KanewtError

#: Mode order of every blade: first flap, first edge, second flap.
BLADE_MODES: tuple[str, ...] = ("F1", "E1", "F2")
#: Index of each blade mode within a blade's three coordinates (and in the blade parameter arrays).
MODE_F1, MODE_E1, MODE_F2 = (BLADE_MODES.index(m) for m in ("F1", "E1", "F2"))
#: ElastoDyn flag of each blade mode, in :data:`BLADE_MODES` order.
BLADE_MODE_FLAGS: tuple[str, ...] = ("FlapDOF1", "EdgeDOF", "FlapDOF2")
NB = 3

#: The tower modes: fore-aft 1 and 2, side-to-side 1 and 2.
TOWER_DOFS: tuple[str, ...] = ("TFA1", "TFA2", "TSS1", "TSS2")
DOF_NAMES: tuple[str, ...] = (*TOWER_DOFS, "Yaw", "GeAz", "DrTr",
                              *(f"B{k}{m}" for k in range(1, NB + 1) for m in BLADE_MODES))
NDOF = len(DOF_NAMES)
I_TFA1, I_TFA2, I_TSS1, I_TSS2, I_YAW, I_GEAZ, I_DRTR = range(7)
#: Index of blade k (0-based), mode m (index in :data:`BLADE_MODES`): ``I_BLADE0 + 3 k + m``.
I_BLADE0 = 7
#: DOFs whose coordinate is an angle (rad); the others are modal amplitudes (m).
ANGULAR_DOFS = frozenset({"Yaw", "GeAz", "DrTr"})

#: ElastoDyn flag that switches each DOF.
FLAG_OF_DOF: dict[str, str] = {
    "TFA1": "TwFADOF1", "TFA2": "TwFADOF2", "TSS1": "TwSSDOF1", "TSS2": "TwSSDOF2", "Yaw": "YawDOF",
    "GeAz": "GenDOF", "DrTr": "DrTrDOF",
    **{f"B{k}{m}": flag for k in range(1, NB + 1) for m, flag in zip(BLADE_MODES, BLADE_MODE_FLAGS, strict=True)},
}
#: The ElastoDyn DOF flags a case can set (the keys of its ``[dofs]`` table), in ElastoDyn's input-file order.
DOF_FLAGS: tuple[str, ...] = ("FlapDOF1", "FlapDOF2", "EdgeDOF", "DrTrDOF", "GenDOF", "YawDOF", "TwFADOF1",
                              "TwFADOF2", "TwSSDOF1", "TwSSDOF2")


def blade_dof(blade: int, mode: str) -> int:
    """Index in the 16-vector of mode ``mode`` (``"F1"``, ``"E1"``, ``"F2"``) of blade ``blade`` (0-based)."""
    return I_BLADE0 + 3 * blade + BLADE_MODES.index(mode)


def dofs_from_flags(flags: Mapping[str, bool]) -> tuple[str, ...]:
    """Active DOF names, in kanewt order, from ElastoDyn DOF flags (a missing flag counts as on)."""
    return tuple(d for d in DOF_NAMES if flags.get(FLAG_OF_DOF[d], True))


def in_kanewt_order(dofs: Iterable[str]) -> tuple[str, ...]:
    """The DOF names ``dofs`` in kanewt order (repeats collapse); a :class:`KanewtError` names unknown ones."""
    dofs = list(dofs)
    unknown = [d for d in dofs if d not in DOF_NAMES]
    if unknown:
        raise KanewtError(f"unknown DOF name(s) {', '.join(unknown)}; known: {', '.join(DOF_NAMES)}")
    chosen = set(dofs)
    return tuple(d for d in DOF_NAMES if d in chosen)
