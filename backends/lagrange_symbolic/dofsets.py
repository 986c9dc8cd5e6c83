"""Degrees of freedom of the symbolic turbine models and the named DOF sets of the cost hierarchy.

The 16 DOFs and their order are kanewt's one vocabulary (:mod:`harness.spec.dofs`). A derivation works
with any subset; the named sets form the hierarchy over which the derivation cost is measured (each set
contains the previous ones except ``reduced``, the literature model of the paper: first tower modes and
first flap modes at constant rotor speed).

A DOF that is not active keeps its initial rate (ElastoDyn ``ED_CalcContStateDeriv``: dq/dt = u for every
DOF, du/dt = 0 for disabled ones). In the symbolic models the inactive *rigid-body* DOFs keep a symbol
for their value (``Yaw``, and ``GeAz`` with its constant rate, so GenDOF off spins the rotor at its
initial speed); inactive *flexible* DOFs (tower, drivetrain twist, blade modes) are identically zero and
simply absent from the kinematics.
"""

from __future__ import annotations

from collections.abc import Iterable

from harness.errors import KanewtError
from harness.spec.dofs import BLADE_MODES, DOF_NAMES, in_kanewt_order

#: DOFs whose value stays a symbol when inactive (rigid-body rotations); the rest are zero when inactive.
PRESCRIBED_WHEN_INACTIVE: tuple[str, ...] = ("Yaw", "GeAz")
#: Of those, the ones whose inactive *rate* also stays a symbol (GenDOF off keeps the rotor speed).
RATE_WHEN_INACTIVE: tuple[str, ...] = ("GeAz",)

_TOWER = ["TFA1", "TFA2", "TSS1", "TSS2"]
_FLAP1 = [f"B{k}F1" for k in (1, 2, 3)]
_EDGE1 = [f"B{k}E1" for k in (1, 2, 3)]

#: The derivation-cost hierarchy, in order of increasing coupling.
DOF_SETS: dict[str, tuple[str, ...]] = {
    "tfa1": ("TFA1",),
    "tower1": ("TFA1", "TSS1"),
    "reduced": ("TFA1", "TSS1", *_FLAP1),
    "tower": tuple(_TOWER),
    "tower_yaw": (*_TOWER, "Yaw"),
    "tower_yaw_drivetrain": (*_TOWER, "Yaw", "GeAz", "DrTr"),
    "flap1": (*_TOWER, "Yaw", "GeAz", "DrTr", *_FLAP1),
    "flap1_edge1": (*_TOWER, "Yaw", "GeAz", "DrTr", *_FLAP1, *_EDGE1),
    "full16": DOF_NAMES,
}
#: The sets the default (CI) derivation-cost run covers; the nightly run covers all of them.
CI_SETS: tuple[str, ...] = ("tfa1", "tower1", "reduced", "tower", "tower_yaw", "tower_yaw_drivetrain")

def ordered(dofs: Iterable[str]) -> tuple[str, ...]:
    """The DOFs in kanewt order, checked; raises :class:`KanewtError` naming unknown or repeated DOFs."""
    dofs = list(dofs)
    chosen = in_kanewt_order(dofs)
    if len(chosen) != len(dofs):
        raise KanewtError(f"repeated DOF name(s) in {', '.join(dofs)}")
    if not dofs:
        raise KanewtError("a model needs at least one active DOF")
    return chosen


def resolve_dofs(text: str) -> tuple[str, tuple[str, ...]]:
    """``(label, dofs)`` for a named set (``tower_yaw``) or a comma-separated DOF list (``TFA1,B1F1``)."""
    key = text.strip()
    if key in DOF_SETS:
        return key, DOF_SETS[key]
    names = [s.strip() for s in key.split(",") if s.strip()]
    try:
        dofs = ordered(names)
    except KanewtError as exc:
        raise KanewtError(f"--dofs {text!r}: not a named set ({', '.join(DOF_SETS)}) and {exc}") from None
    return ",".join(dofs), dofs


def blade_modes(dofs: Iterable[str], blade: int) -> tuple[str, ...]:
    """Active modes of blade ``blade`` (1-based) in kanewt order, e.g. ``("F1", "E1")``."""
    s = set(dofs)
    return tuple(m for m in BLADE_MODES if f"B{blade}{m}" in s)
