"""The one DOF vocabulary (harness/spec/dofs.py): order, indices, ElastoDyn flags and name checks."""

from __future__ import annotations

import pytest

from harness.errors import KanewtError
from harness.spec.cases import get_case
from harness.spec.dofs import (
    BLADE_MODE_FLAGS,
    BLADE_MODES,
    DOF_FLAGS,
    DOF_NAMES,
    FLAG_OF_DOF,
    I_BLADE0,
    I_DRTR,
    I_GEAZ,
    I_TFA1,
    I_TSS2,
    I_YAW,
    MODE_E1,
    MODE_F1,
    MODE_F2,
    NB,
    NDOF,
    blade_dof,
    dofs_from_flags,
    in_kanewt_order,
)

# kanewt's DOF order, written out independently of the code (the q/u order and the Q_*/QD_* channels).
KANEWT_ORDER = ("TFA1 TFA2 TSS1 TSS2 Yaw GeAz DrTr B1F1 B1E1 B1F2 B2F1 B2E1 B2F2 B3F1 B3E1 B3F2").split()


def test_order_and_indices() -> None:
    assert list(DOF_NAMES) == KANEWT_ORDER and NDOF == 16 and NB == 3
    assert [DOF_NAMES[i] for i in (I_TFA1, I_TSS2, I_YAW, I_GEAZ, I_DRTR, I_BLADE0)] == [
        "TFA1", "TSS2", "Yaw", "GeAz", "DrTr", "B1F1"]
    assert BLADE_MODES == ("F1", "E1", "F2") and (MODE_F1, MODE_E1, MODE_F2) == (0, 1, 2)
    assert [DOF_NAMES[blade_dof(k, m)] for k in range(NB) for m in BLADE_MODES] == KANEWT_ORDER[7:]


def test_every_dof_has_one_case_flag_and_every_flag_switches_a_dof() -> None:
    assert set(FLAG_OF_DOF) == set(DOF_NAMES)
    assert set(FLAG_OF_DOF.values()) == set(DOF_FLAGS)
    assert BLADE_MODE_FLAGS == tuple(FLAG_OF_DOF[f"B1{m}"] for m in BLADE_MODES) == ("FlapDOF1", "EdgeDOF",
                                                                                     "FlapDOF2")
    assert len(DOF_FLAGS) == len(set(DOF_FLAGS)) == 10


def test_dofs_from_flags_follow_the_case_flags() -> None:
    assert dofs_from_flags({}) == DOF_NAMES                       # a missing flag counts as on
    parked = get_case("free_decay_parked")                        # GenDOF off
    assert dofs_from_flags(parked.dofs) == tuple(d for d in DOF_NAMES if d != "GeAz")
    assert dofs_from_flags(get_case("rigid_rated_aero").dofs) == ()
    no_edge = dofs_from_flags({"EdgeDOF": False, "TwSSDOF2": False})
    assert "B2E1" not in no_edge and "TSS2" not in no_edge and len(no_edge) == 12


def test_in_kanewt_order_sorts_collapses_and_names_unknown_dofs() -> None:
    assert in_kanewt_order(["B1F1", "TFA1", "B1F1", "Yaw"]) == ("TFA1", "Yaw", "B1F1")
    with pytest.raises(KanewtError, match=r"unknown DOF name\(s\) B4F1, Pitch; known: TFA1, TFA2"):
        in_kanewt_order(["TFA1", "B4F1", "Pitch"])
