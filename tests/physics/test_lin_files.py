"""The strict ``.lin`` reader on OpenFAST v5 files: values, DOF identities, and clear errors on damaged files."""

from __future__ import annotations

import re
import shutil
from pathlib import Path

import numpy as np
import pytest

from harness.errors import OutFileError
from harness.physics.modal.lin_files import dof_identity, read_lin, read_lin_series, state_layout


def test_reads_header_tables_and_state_matrix(lin_dir: Path) -> None:
    lin = read_lin(lin_dir / "case.1.lin")
    assert (lin.time, lin.rotor_speed, lin.azimuth, lin.wind_speed) == (550.005, 0.6283, 0.0031, 0.0)
    assert len(lin.states) == len(lin.state_derivatives) == 30
    assert lin.inputs == lin.outputs == ()
    assert lin.b is None and lin.c is None and lin.d is None and lin.jacobians == {}
    first, blade = lin.states[0], lin.states[6]
    assert first.operating_point == (-1.3728448e-02,) and not first.rotating and first.derivative_order == 2
    assert blade.rotating and blade.description.startswith("ED 1st flapwise bending-mode DOF of blade 1")
    assert lin.state_derivatives[15].description.startswith("First time derivative of ED First time derivative")
    assert lin.a is not None and lin.a.shape == (30, 30)
    assert lin.a[15, 0] == -4.5717207
    # ElastoDyn's q rows are exactly d/dt q = qdot
    np.testing.assert_array_equal(lin.a[:15], np.hstack([np.zeros((15, 15)), np.eye(15)]))
    # the operating-point derivative of q is the operating-point qdot
    assert [v.operating_point for v in lin.state_derivatives[:15]] == [v.operating_point for v in lin.states[15:]]


def test_state_layout_gives_kanewt_dof_names_and_blade_triplets(lin_dir: Path) -> None:
    layout = state_layout(read_lin(lin_dir / "case.1.lin"))
    names = [c.name for c in layout.coordinates]
    assert names[:6] == ["TFA1", "TSS1", "TFA2", "TSS2", "Yaw", "DrTr"]
    assert [c.states for c in layout.coordinates[:2]] == [(0, 15), (1, 16)]
    assert {g.label: [names[m] for m in g.members] for g in layout.blade_groups} == {
        "F1": ["B1F1", "B2F1", "B3F1"], "E1": ["B1E1", "B2E1", "B3E1"], "F2": ["B1F2", "B2F2", "B3F2"]}


@pytest.mark.parametrize("description, expected", [
    ("ED 1st tower fore-aft bending mode DOF (internal DOF index = DOF_TFA1), m", ("TFA1", False)),
    ("ED First time derivative of 2nd flapwise bending-mode DOF of blade 3 (internal DOF index = DOF_BF(3,2)), m/s",
     ("B3F2", True)),
    ("ED Variable speed generator DOF (internal DOF index = DOF_GeAz), rad", ("GeAz", False)),
    ("ED Blade pitch DOF (internal DOF index = DOF_BP(2)), rad", ("B2P", False)),
    ("ED Platform pitch tilt rotation DOF (internal DOF index = DOF_P), rad", ("PtfmPitch", False)),
    ("BD_1 X translation displacement, node 2, m", None),
])
def test_dof_identity_of_elastodyn_descriptions(description: str, expected: tuple[str, bool] | None) -> None:
    assert dof_identity(description) == expected


def damaged(lin_dir: Path, tmp_path: Path, edit: str) -> tuple[Path, int]:
    """A copy of ``case.1.lin`` with one defect; returns the path and the 1-based line the error must name."""
    lines = (lin_dir / "case.1.lin").read_text().splitlines(keepends=True)
    a_line = next(i for i, ln in enumerate(lines) if ln.startswith("A:"))
    row30 = next(i for i, ln in enumerate(lines) if re.match(r"^\s+30\s", ln))
    bad = row30 + 1
    if edit == "drop_table_row":
        del lines[row30]
    elif edit == "bad_number":
        bad = a_line + 17
        lines[bad - 1] = lines[bad - 1].replace("E+00", "E+0X", 1)
    elif edit == "short_matrix":
        lines = lines[:a_line + 20]
        bad = a_line + 20
    elif edit == "bad_flag":
        lines[row30] = lines[row30].replace(" T ", " X ", 1)
    elif edit == "wrong_count":
        bad = next(i for i, ln in enumerate(lines) if "Number of continuous states" in ln) + 1
        lines[bad - 1] = lines[bad - 1].replace("30", "31")
        bad = row30 + 2   # the states table now needs a 31st row
    elif edit == "matrix_size":
        bad = a_line + 1
        lines[a_line] = lines[a_line].replace("30 x 30", "30 x 29")
    path = tmp_path / "case.1.lin"
    path.write_text("".join(lines))
    return path, bad


@pytest.mark.parametrize("edit, message", [
    ("drop_table_row", "expected table row 30"),
    ("bad_number", "matrix A row 16: expected a number, found '-4.5717207E+0X'"),
    ("short_matrix", "expected row 20 of the 30 x 30 matrix A, found the end of the file"),
    ("bad_flag", "expected table row 30"),
    ("wrong_count", "expected table row 31"),
    ("matrix_size", "matrix A: expected 30 x 30 from the header, found 30 x 29"),
])
def test_damaged_files_raise_errors_naming_file_and_line(lin_dir: Path, tmp_path: Path, edit: str,
                                                         message: str) -> None:
    path, line = damaged(lin_dir, tmp_path, edit)
    with pytest.raises(OutFileError) as info:
        read_lin(path)
    assert message in str(info.value)
    assert str(info.value).startswith(f"{path}:{line}: ")


def test_layout_rejects_a_wrong_rotating_flag(lin_dir: Path, tmp_path: Path) -> None:
    text = (lin_dir / "case.1.lin").read_text()
    row = re.search(r"^\s+1\s+\S+\s+F\s+2\s+ED 1st tower.*$", text, flags=re.M)
    assert row is not None
    path = tmp_path / "case.1.lin"
    path.write_text(text.replace(row.group(0), row.group(0).replace(" F ", " T ", 1), 1))
    with pytest.raises(OutFileError, match="rotating-frame flag T does not fit DOF TFA1"):
        state_layout(read_lin(path))


def test_series_rejects_files_of_different_systems(lin_dir: Path, tmp_path: Path) -> None:
    for k in (1, 2):
        shutil.copyfile(lin_dir / f"case.{k}.lin", tmp_path / f"case.{k}.lin")
    other = tmp_path / "case.2.lin"
    other.write_text(other.read_text().replace("Nacelle yaw DOF", "Rotor-furl DOF"))
    with pytest.raises(OutFileError, match="states differ from those of case.1.lin"):
        read_lin_series([tmp_path / "case.2.lin", tmp_path / "case.1.lin"])
    with pytest.raises(OutFileError, match="<root>.<number>.lin"):
        read_lin_series([lin_dir / "case.fst"])


def test_file_without_state_matrix_is_rejected(lin_dir: Path, tmp_path: Path) -> None:
    text = (lin_dir / "case.1.lin").read_text()
    path = tmp_path / "case.1.lin"
    path.write_text(text[:text.index("Linearized state matrices:")])
    with pytest.raises(OutFileError) as info:
        read_lin(path)
    assert str(info.value) == f"{path}: no state matrix 'A:'"
