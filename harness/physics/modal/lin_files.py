"""Strict reader of OpenFAST v5 text linearization files (``<root>.<k>.lin``) and their state layout.

File format (written by ``FAST_ModGlue.f90, ModGlue_CalcWriteLinearMatrices`` and ``WrLinFile_txt_Table``):
a header with ``Simulation time`` (s), ``Rotor Speed`` (rad/s), ``Azimuth`` (rad, blade 1, ElastoDyn's
``LSSTipPxa``), ``Wind Speed`` (m/s) and the numbers of continuous states, inputs and outputs; tables
``Order of continuous states``, ``... state derivatives``, ``Order of inputs``, ``Order of outputs`` with
columns row index, operating point (three comma-separated values for an orientation), ``Rotating Frame?``
(``T``/``F``), ``Derivative Order`` (2 for ElastoDyn's q and qdot states; older files have no such column)
and description; optional ``Jacobian matrices`` (``dUdu``, ``dUdy``, ...) and the ``Linearized state
matrices`` ``A``, ``B``, ``C``, ``D``, each introduced by ``NAME: rows x cols``. The header values are printed
with ``OutFmt_t`` (four decimals here), so ``Azimuth`` and ``Rotor Speed`` carry about 5e-5 of rounding.

Why not openfast-io's reader (PyPI ``openfast_io`` 5.0.0, ``FAST_linearization_reader.FASTLinearizationFile``,
evaluated on the v5 files of ``campbell_6rpm``): it reads them and its ``A`` agrees, but (1) the package pulls
pandas, ruamel.yaml and deepdiff for a 100-line parser; (2) it stores azimuth, rotor speed and all operating
points as float32 and does not read the simulation time; (3) it checks neither the row numbering nor the
length of a table, so a file missing one table row ends in a bare ``IndexError``, and its matrix errors are
plain ``Exception`` s without line numbers (one names the matrix where the file name belongs); (4) the
``Rotating Frame?`` flags stay strings and nothing relates a state to its rate or to a DOF. This module is a
small strict reader instead: every count, index, flag and matrix size is checked, errors are
:class:`harness.errors.OutFileError` with file and line, and :func:`state_layout` turns the ElastoDyn state
descriptions (``ElastoDyn.f90, ED_InitVars``) into kanewt DOF names and blade triplets for :mod:`.mbc3`.
"""

from __future__ import annotations

import re
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from harness.errors import OutFileError
from harness.physics.modal.mbc3 import BladeGroup, Coordinate, StateLayout, find_blade_groups

__all__ = ["LinFile", "LinSeries", "LinVariable", "dof_identity", "lin_paths", "read_lin", "read_lin_series",
           "state_layout"]

_HEADER_FLOATS = {"Simulation time:": "time", "Rotor Speed:": "rotor_speed", "Azimuth:": "azimuth",
                  "Wind Speed:": "wind_speed"}
_HEADER_INTS = {"Number of continuous states:": "nx", "Number of discrete states:": "nxd",
                "Number of constraint states:": "nz", "Number of inputs:": "nu", "Number of outputs:": "ny"}
_TABLES = {"Order of continuous states:": "states", "Order of continuous state derivatives:": "state_derivatives",
           "Order of inputs:": "inputs", "Order of outputs:": "outputs"}
_MATRIX = re.compile(r"^(\w+):\s+(\d+)\s+x\s+(\d+)\s*$")
_RATE_PREFIX = "First time derivative of "
_ROW_START = r"^\s*(\d+)\s+(\S+(?:,\s*\S+)*)\s+([TF])\s+"
_ROW_DERIV = re.compile(_ROW_START + r"(?P<order>\d+)\s+(?P<desc>.*)$")
_ROW_PLAIN = re.compile(_ROW_START + r"(?P<desc>.*)$")
_BLADE_NAME = re.compile(r"^B\d")
# ElastoDyn DOF descriptions (ElastoDyn.f90, ED_InitVars LinNames) -> kanewt DOF names.
_ED_FIXED = {
    "1st tower fore-aft bending mode DOF": "TFA1", "2nd tower fore-aft bending mode DOF": "TFA2",
    "1st tower side-to-side bending mode DOF": "TSS1", "2nd tower side-to-side bending mode DOF": "TSS2",
    "Nacelle yaw DOF": "Yaw", "Variable speed generator DOF": "GeAz", "Drivetrain rotational-flexibility DOF": "DrTr",
    "Rotor-furl DOF": "RFrl", "Tail-furl DOF": "TFrl", "Hub teetering DOF": "Teet",
    "Platform horizontal surge translation DOF": "PtfmSurge", "Platform horizontal sway translation DOF": "PtfmSway",
    "Platform vertical heave translation DOF": "PtfmHeave", "Platform roll tilt rotation DOF": "PtfmRoll",
    "Platform pitch tilt rotation DOF": "PtfmPitch", "Platform yaw rotation DOF": "PtfmYaw",
}
_ED_BLADE = [(re.compile(r"^1st flapwise bending-mode DOF of blade (\d+)"), "F1"),
             (re.compile(r"^2nd flapwise bending-mode DOF of blade (\d+)"), "F2"),
             (re.compile(r"^1st edgewise bending-mode DOF of blade (\d+)"), "E1"),
             (re.compile(r"^Blade pitch DOF \(internal DOF index = DOF_BP\((\d+)\)\)"), "P")]


@dataclass(frozen=True)
class LinVariable:
    """One row of a ``.lin`` table. ``derivative_order`` is ``None`` in files without that column."""

    index: int
    operating_point: tuple[float, ...]
    rotating: bool
    derivative_order: int | None
    description: str


@dataclass(frozen=True)
class LinFile:
    """One ``.lin`` file. Matrices absent from the file are ``None``; SI units (s, rad, rad/s, m/s)."""

    path: Path
    time: float
    rotor_speed: float
    azimuth: float
    wind_speed: float
    states: tuple[LinVariable, ...]
    state_derivatives: tuple[LinVariable, ...]
    inputs: tuple[LinVariable, ...]
    outputs: tuple[LinVariable, ...]
    a: np.ndarray | None
    b: np.ndarray | None = None
    c: np.ndarray | None = None
    d: np.ndarray | None = None
    jacobians: dict[str, np.ndarray] = field(default_factory=dict)

    @property
    def state_descriptions(self) -> list[str]:
        return [v.description for v in self.states]


class _Lines:
    """Line cursor with 1-based line numbers for error messages."""

    def __init__(self, path: Path) -> None:
        self.path = path
        try:
            self.lines = path.read_text(encoding="utf-8", errors="replace").splitlines()
        except OSError as err:
            raise OutFileError(f"cannot read linearization file: {err.strerror}", file=str(path)) from None
        self.pos = 0

    def error(self, message: str) -> OutFileError:
        """Error at the line read last."""
        return OutFileError(message, file=str(self.path), line=self.pos)

    def file_error(self, message: str) -> OutFileError:
        return OutFileError(message, file=str(self.path))

    def next(self, what: str) -> str:
        if self.pos >= len(self.lines):
            raise self.error(f"expected {what}, found the end of the file")
        self.pos += 1
        return self.lines[self.pos - 1]


def _parse_header(cur: _Lines) -> dict[str, float]:
    values: dict[str, float] = {}
    while True:
        line = cur.next("the 'Jacobians included in this file?' header line").strip()
        for key, name in {**_HEADER_FLOATS, **_HEADER_INTS}.items():
            if line.startswith(key):
                tok = line[len(key):].split()
                try:
                    values[name] = int(tok[0]) if key in _HEADER_INTS else float(tok[0])
                except (IndexError, ValueError):
                    raise cur.error(f"expected a number after {key!r}, found {line!r}") from None
        if line.startswith("Jacobians included in this file?"):
            break
    missing = [k for k, nm in {**_HEADER_FLOATS, **_HEADER_INTS}.items() if nm not in values]
    if missing:
        raise cur.error(f"header lacks {', '.join(repr(m) for m in missing)}")
    return values


def _parse_table_row(cur: _Lines, expected_index: int, has_deriv: bool) -> LinVariable:
    line = cur.next(f"row {expected_index} of a table")
    m = (_ROW_DERIV if has_deriv else _ROW_PLAIN).match(line)
    if m is None or int(m.group(1)) != expected_index:
        raise cur.error(f"expected table row {expected_index} (index, operating point, T/F"
                        f"{', derivative order' if has_deriv else ''}, description), found {line.strip()!r}")
    try:
        op = tuple(float(v) for v in m.group(2).split(","))
    except ValueError:
        raise cur.error(f"expected a numeric operating point in row {expected_index}, found {m.group(2)!r}") from None
    if not all(np.isfinite(op)):
        raise cur.error(f"non-finite operating point in row {expected_index}: {m.group(2)!r}")
    order = int(m.group("order")) if has_deriv else None
    return LinVariable(expected_index, op, m.group(3) == "T", order, m.group("desc").strip())


def _parse_table(cur: _Lines, n: int) -> tuple[LinVariable, ...]:
    head = cur.next("the table column header")
    if "Operating Point" not in head or "Rotating Frame?" not in head:
        raise cur.error(f"expected the column header 'Row/Column Operating Point Rotating Frame? ...', found "
                        f"{head.strip()!r}")
    has_deriv = "Derivative Order" in head
    cur.next("the table rule line")
    return tuple(_parse_table_row(cur, i + 1, has_deriv) for i in range(n))


def _parse_matrix(cur: _Lines, rows: int, cols: int, name: str) -> np.ndarray:
    out = np.empty((rows, cols))
    for i in range(rows):
        line = cur.next(f"row {i + 1} of the {rows} x {cols} matrix {name}")
        tok = line.split()
        if len(tok) != cols:
            raise cur.error(f"matrix {name} row {i + 1}: expected {cols} numbers, found {len(tok)}")
        try:
            out[i] = [float(t) for t in tok]
        except ValueError:
            bad = next(t for t in tok if not _is_float(t))
            raise cur.error(f"matrix {name} row {i + 1}: expected a number, found {bad!r}") from None
        if not np.all(np.isfinite(out[i])):
            raise cur.error(f"matrix {name} row {i + 1}: non-finite entry")
    return out


def _is_float(tok: str) -> bool:
    try:
        float(tok)
    except ValueError:
        return False
    return True


def read_lin(path: str | Path) -> LinFile:
    """Read one OpenFAST ``.lin`` text file; :class:`~harness.errors.OutFileError` names file and line on error."""
    cur = _Lines(Path(path))
    head = _parse_header(cur)
    if head["nxd"] != 0 or head["nz"] != 0:
        raise cur.error(f"discrete ({head['nxd']:.0f}) or constraint ({head['nz']:.0f}) states are not supported")
    sizes = {"states": int(head["nx"]), "state_derivatives": int(head["nx"]), "inputs": int(head["nu"]),
             "outputs": int(head["ny"])}
    tables: dict[str, tuple[LinVariable, ...]] = {}
    mats: dict[str, np.ndarray] = {}
    expected = {"A": (sizes["states"], sizes["states"]), "B": (sizes["states"], sizes["inputs"]),
                "C": (sizes["outputs"], sizes["states"]), "D": (sizes["outputs"], sizes["inputs"])}
    while cur.pos < len(cur.lines):
        line = cur.next("a table or matrix").strip()
        if line in _TABLES:
            key = _TABLES[line]
            if key in tables:
                raise cur.error(f"table {line!r} appears twice")
            tables[key] = _parse_table(cur, sizes[key])
        elif (m := _MATRIX.match(line)) is not None:
            name, rows, cols = m.group(1), int(m.group(2)), int(m.group(3))
            if name in expected and (rows, cols) != expected[name]:
                raise cur.error(f"matrix {name}: expected {expected[name][0]} x {expected[name][1]} from the header, "
                                f"found {rows} x {cols}")
            mats[name] = _parse_matrix(cur, rows, cols, name)
    for key in ("states", "state_derivatives"):
        if sizes[key] > 0 and key not in tables:
            raise cur.file_error(f"no table of {key.replace('_', ' ')} although the header lists {sizes[key]} states")
    if sizes["states"] > 0 and "A" not in mats:
        raise cur.file_error("no state matrix 'A:'")
    return LinFile(path=cur.path, time=head["time"], rotor_speed=head["rotor_speed"], azimuth=head["azimuth"],
                   wind_speed=head["wind_speed"], states=tables.get("states", ()),
                   state_derivatives=tables.get("state_derivatives", ()), inputs=tables.get("inputs", ()),
                   outputs=tables.get("outputs", ()), a=mats.pop("A", None), b=mats.pop("B", None),
                   c=mats.pop("C", None), d=mats.pop("D", None), jacobians=mats)


def dof_identity(description: str) -> tuple[str, bool] | None:
    """``(kanewt DOF name, is_rate)`` of an ElastoDyn state description, ``None`` for any other state.

    ``"ED 1st flapwise bending-mode DOF of blade 2 (internal ...), m" -> ("B2F1", False)``;
    ``"ED First time derivative of Nacelle yaw DOF (...), rad/s" -> ("Yaw", True)``.
    """
    text = description.strip()
    if not text.startswith("ED "):
        return None
    text = text[3:]
    is_rate = text.startswith(_RATE_PREFIX)
    if is_rate:
        text = text[len(_RATE_PREFIX):]
    for prefix, name in _ED_FIXED.items():
        if text.startswith(prefix + " ("):
            return name, is_rate
    for pattern, label in _ED_BLADE:
        m = pattern.match(text)
        if m:
            return f"B{int(m.group(1))}{label}", is_rate
    return None


def state_layout(lin: LinFile) -> StateLayout:
    """DOF identities and blade triplets of the continuous states of ``lin`` (ElastoDyn DOFs).

    Each ElastoDyn DOF must appear once as a displacement and once as ``First time derivative of``, both with
    derivative order 2 (when the column is present), and the ``Rotating Frame?`` flag must be ``T`` exactly for
    blade DOFs. States of other modules are not supported yet (they would need their own names and triplets).
    """
    q: dict[str, int] = {}
    qd: dict[str, int] = {}
    for k, var in enumerate(lin.states):
        ident = dof_identity(var.description)
        line = f"continuous state {var.index}"
        if ident is None:
            raise OutFileError(f"{line}: not an ElastoDyn DOF state: {var.description!r}", file=str(lin.path))
        name, is_rate = ident
        if var.derivative_order not in (None, 2):
            raise OutFileError(f"{line}: expected derivative order 2 for {name}, found {var.derivative_order}",
                               file=str(lin.path))
        if var.rotating != bool(_BLADE_NAME.match(name)):
            raise OutFileError(f"{line}: rotating-frame flag {'T' if var.rotating else 'F'} does not fit DOF {name}",
                               file=str(lin.path))
        target = qd if is_rate else q
        if name in target:
            raise OutFileError(f"{line}: DOF {name} {'rate ' if is_rate else ''}appears twice", file=str(lin.path))
        target[name] = k
    if set(q) != set(qd):
        raise OutFileError(f"DOFs without both displacement and rate states: {sorted(set(q) ^ set(qd))}",
                           file=str(lin.path))
    names = list(q)
    coords = tuple(Coordinate(nm, (q[nm], qd[nm])) for nm in names)
    groups = find_blade_groups(names)
    index = {nm: i for i, nm in enumerate(names)}
    blade_groups = tuple(BladeGroup(lab, (index[m[0]], index[m[1]], index[m[2]])) for lab, m in groups.items())
    return StateLayout(len(lin.states), coords, blade_groups)


@dataclass(frozen=True)
class LinSeries:
    """The ``.lin`` files of one periodic linearization, in file order ``<root>.1.lin, <root>.2.lin, ...``."""

    files: tuple[LinFile, ...]
    layout: StateLayout

    @property
    def a(self) -> np.ndarray:
        return np.stack([f.a for f in self.files if f.a is not None])

    @property
    def azimuths(self) -> np.ndarray:
        return np.array([f.azimuth for f in self.files])

    @property
    def rotor_speed(self) -> float:
        """Mean rotor speed of the files (rad/s)."""
        return float(np.mean([f.rotor_speed for f in self.files]))


def _file_number(path: Path) -> int:
    m = re.search(r"\.(\d+)\.lin$", path.name)
    if m is None:
        raise OutFileError("expected a file name '<root>.<number>.lin'", file=str(path))
    return int(m.group(1))


def read_lin_series(paths: Iterable[str | Path], rotor_speed_rtol: float = 1e-3) -> LinSeries:
    """Read a set of ``.lin`` files (sorted by their number) and check they describe one system.

    All files must list the same states (descriptions and rotating flags) and rotor speeds equal within
    ``rotor_speed_rtol``; the state layout comes from the first file (:func:`state_layout`).
    """
    ordered = sorted((Path(p) for p in paths), key=_file_number)
    if not ordered:
        raise OutFileError("no linearization files given")
    files = tuple(read_lin(p) for p in ordered)
    ref = files[0]
    key = [(v.description, v.rotating) for v in ref.states]
    for f in files[1:]:
        if [(v.description, v.rotating) for v in f.states] != key:
            raise OutFileError(f"states differ from those of {ref.path.name}", file=str(f.path))
        if abs(f.rotor_speed - ref.rotor_speed) > rotor_speed_rtol * max(abs(ref.rotor_speed), 1e-12):
            raise OutFileError(f"rotor speed {f.rotor_speed} rad/s differs from {ref.rotor_speed} rad/s of "
                               f"{ref.path.name}", file=str(f.path))
    return LinSeries(files, state_layout(ref))


def lin_paths(folder: str | Path, pattern: str = "*.lin") -> Sequence[Path]:
    """The ``.lin`` files of ``folder`` matching ``pattern``."""
    return sorted(Path(folder).glob(pattern))
