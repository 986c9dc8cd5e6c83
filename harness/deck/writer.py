"""Writing a complete OpenFAST v5 deck for a kanewt spec and case.

:func:`write_deck` builds the deck's ``fst_vt`` dictionary (:mod:`harness.deck.fst_vt`) and writes it with
OpenFAST's own writer, ``openfast_io.FAST_writer.InputWriter_OpenFAST`` (package ``openfast-io``, the
version released with OpenFAST v5), which emits the v5 input formats: ``<root>.fst``,
``<root>_ElastoDyn.dat``, ``<root>_ElastoDynBlade.dat``, ``<root>_ElastoDyn_tower.dat``,
``<root>_InflowWind.dat``, ``<root>_AeroDyn.dat``, ``<root>_AeroDyn_blade.dat``, ``<root>_ServoDyn.dat``
and ``Airfoils/<airfoil name>.dat``.

Three parts of openfast_io 5.0.0's writer are replaced, each for a stated reason:

* the ElastoDyn blade table gets a ``PitchAxis`` column *after* the five columns ElastoDyn reads (ElastoDyn
  finds its columns by name, ElastoDyn_IO.f90 ReadBladeFile/GetBldTbleCols, so it ignores it; openfast_io's
  reader takes the first five by position), so that the spec's ``PitchAxis`` survives the deck;
* the airfoil files are named after the spec's airfoils (openfast_io numbers them, losing the names) and
  their tables are written as given (openfast_io silently resets the end points to +-180 deg), with every
  number in shortest round-trip form;
* the fixed title line "Generated with OpenFAST_IO" of each file is replaced by the spec and case names
  (ElastoDyn's title is the spec name kanewt's reader returns).

The deck reads back through :func:`harness.deck.reader.read_deck` to the same case and spec, with three
exceptions that the deck format imposes: an OpenFAST deck has one ``Gravity``, the case's (the one kanewt's
backends simulate with), which is also read back as the spec's ``environment.Gravity``; with
``VSContrl = 0`` the spec's ``TimGenOn`` is replaced by a time after ``TMax`` (see
:func:`harness.deck.fst_vt.servodyn`); and a default ``[wind] ref_height`` is written as the number it
stands for, the hub height. Paths are written absolute; the library of ``dll = "rosco"`` is the installed
``rosco`` package's, which the reader recognises as ``"rosco"`` again.
"""

from __future__ import annotations

import copy
import hashlib
import os
import re
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

from harness.deck.channels import outlist_for, standard_outlist
from harness.deck.fst_vt import DllController, WindFile, fst_vt
from harness.errors import KanewtError
from harness.spec.cases import Case
from harness.spec.model import TurbineSpec
from harness.spec.validate import validate

__all__ = ["DEFAULT_OUTLIST", "DllController", "WindFile", "build_fst_vt", "deck_files", "deck_hash",
           "write_deck"]

#: The output channels of the OpenFAST reference runs (../shared/reference/openfast/*/<case>.out, in their
#: order), with the rates ``QD_*`` of all 16 DOFs (the references have those of blade 1 only): kanewt's standard
#: channels with nine AeroDyn blade output nodes (:func:`harness.deck.channels.standard_outlist`).
DEFAULT_OUTLIST: tuple[str, ...] = standard_outlist(9)

#: Modules whose OutList a channel may belong to, in the order they are searched.
_OUTPUT_MODULES = ("ElastoDyn", "ServoDyn", "AeroDyn", "InflowWind")
_NODAL_MODULES = ("ElastoDyn_Nodes", "AeroDyn_Nodes")
_GENERATED_TITLE = "Generated with OpenFAST_IO"
_SAFE_NAME = re.compile(r"^[A-Za-z0-9_.+-]+$")


def _writer_class() -> type:
    """openfast_io's writer with kanewt's blade, airfoil and title handling (imported lazily)."""
    try:
        from openfast_io.FAST_writer import InputWriter_OpenFAST
    except ImportError as exc:  # pragma: no cover - a declared dependency
        raise KanewtError("writing an OpenFAST deck needs the package openfast-io (pip install 'openfast-io>=5')"
                          ) from exc

    class KanewtDeckWriter(InputWriter_OpenFAST):
        def write_ElastoDynBlade(self, bldInd: int | None = None) -> None:  # noqa: N802 - openfast_io's name
            _write_ed_blade(Path(self.FAST_runDirectory) / self.fst_vt["ElastoDyn"]["BldFile1"],
                            self.fst_vt["ElastoDynBlade"])

        def write_AeroDynPolar(self) -> None:  # noqa: N802 - openfast_io's name
            ad = self.fst_vt["AeroDyn"]
            folder = Path(self.FAST_runDirectory) / "Airfoils"
            folder.mkdir(parents=True, exist_ok=True)
            ad["NumAFfiles"] = len(ad["af_data"])
            ad["AFNames"] = []
            for tables in ad["af_data"]:
                table = tables[0]
                name = f"Airfoils/{table['name']}.dat"
                _write_airfoil(Path(self.FAST_runDirectory) / name, table)
                ad["AFNames"].append(name)

    return KanewtDeckWriter


def _num(x: float) -> str:
    """Shortest text that reads back to the same double (Python's repr)."""
    return repr(float(x))


def _write_ed_blade(path: Path, b: dict[str, Any]) -> None:
    """ElastoDyn blade file (ElastoDyn_IO.f90, ReadBladeFile), PitchAxis as a sixth, unread column."""
    lines = ["------- ELASTODYN INDIVIDUAL BLADE INPUT FILE --------------------------", _GENERATED_TITLE,
             "---------------------- BLADE PARAMETERS ----------------------------------------",
             f"{b['NBlInpSt']:<22d} NBlInpSt    - Number of blade input stations (-)"]
    for var, key, what in (("BldFlDmp(1)", "BldFlDmp1", "flap mode 1 damping (%)"),
                           ("BldFlDmp(2)", "BldFlDmp2", "flap mode 2 damping (%)"),
                           ("BldEdDmp(1)", "BldEdDmp1", "edge mode 1 damping (%)")):
        lines.append(f"{_num(b[key]):<22} {var:<11} - Blade {what}")
    lines.append("---------------------- BLADE ADJUSTMENT FACTORS --------------------------------")
    for var, key in (("FlStTunr(1)", "FlStTunr1"), ("FlStTunr(2)", "FlStTunr2"), ("AdjBlMs", "AdjBlMs"),
                     ("AdjFlSt", "AdjFlSt"), ("AdjEdSt", "AdjEdSt")):
        lines.append(f"{_num(b[key]):<22} {var:<11} - (-)")
    lines += ["---------------------- DISTRIBUTED BLADE PROPERTIES ----------------------------",
              "BlFract StrcTwst BMassDen FlpStff EdgStff PitchAxis", "(-) (deg) (kg/m) (Nm^2) (Nm^2) (-)"]
    cols = ("BlFract", "StrcTwst", "BMassDen", "FlpStff", "EdgStff", "PitchAxis")
    for row in zip(*(b[c] for c in cols), strict=True):
        lines.append("  ".join(_num(x) for x in row))
    lines.append("---------------------- BLADE MODE SHAPES ---------------------------------------")
    for mode, what in (("BldFl1Sh", "Flap mode 1"), ("BldFl2Sh", "Flap mode 2"), ("BldEdgSh", "Edge mode 1")):
        for power, c in enumerate(b[mode], start=2):
            lines.append(f"{_num(c):<22} {f'{mode}({power})':<11} - {what}, coefficient of x^{power}")
    path.write_text("\n".join(lines) + "\n")


def _write_airfoil(path: Path, t: dict[str, Any]) -> None:
    """AirfoilInfo v1.01 file with one table and no unsteady-aerodynamics data (AirfoilInfo.f90, ReadAFfile)."""
    lines = ["! ------------ AirfoilInfo v1.01.x Input File ----------------------------------",
             f"! {t['name']}: written by kanewt", "! ------------------------------------------------------------",
             f"{t['InterpOrd']:<22d} InterpOrd   ! Interpolation order {{1=linear; 3=cubic spline}}",
             f"{_num(t['NonDimArea']):<22} NonDimArea  ! Non-dimensional area (unused)",
             "0                      NumCoords   ! Number of coordinates in the airfoil shape file",
             f'"{t["BL_file"]}"               BL_file     ! Boundary-layer file (aeroacoustics only)',
             f"{t['NumTabs']:<22d} NumTabs     ! Number of airfoil tables in this file",
             "! ------------------------------------------------------------",
             f"{_num(t['Re'] * 1e-6):<22} Re          ! Reynolds number in millions (unused with AFTabMod = 1)",
             f"{int(t['UserProp']):<22d} UserProp    ! User property (control) setting",
             "False                  InclUAdata  ! No unsteady aerodynamics data",
             f"{t['NumAlf']:<22d} NumAlf      ! Number of data lines in the following table",
             "!    Alpha      Cl      Cd        Cm", "!    (deg)      (-)     (-)       (-)"]
    for row in zip(t["Alpha"], t["Cl"], t["Cd"], t["Cm"], strict=True):
        lines.append("  ".join(_num(x) for x in row))
    path.write_text("\n".join(lines) + "\n")


def _outlist(channels: Iterable[str]) -> dict[str, dict[str, bool]]:
    """openfast_io's ``outlist`` with exactly ``channels`` switched on, each in the module that outputs it."""
    from openfast_io.FAST_vars_out import FstOutput

    table = {mod: dict.fromkeys(FstOutput[mod], False) for mod in _OUTPUT_MODULES}
    table.update({mod: dict.fromkeys(FstOutput[mod], False) for mod in _NODAL_MODULES})
    lookup = {mod: {k.lower(): k for k in FstOutput[mod]} for mod in _OUTPUT_MODULES}
    for ch in channels:
        for mod in _OUTPUT_MODULES:
            key = lookup[mod].get(str(ch).lower())
            if key is not None:
                table[mod][key] = True
                break
        else:
            raise KanewtError(f"output channel {ch!r} is not an output of ElastoDyn, ServoDyn, AeroDyn or "
                              "InflowWind (OpenFAST v5 OutListParameters)")
    return table


def _check_names(spec: TurbineSpec, root: str) -> None:
    if not _SAFE_NAME.match(root):
        raise KanewtError(f"deck root name {root!r} must be a plain file name (letters, digits, _ . + -)")
    names = [af.name for af in spec.airfoils]
    for name in names:
        if not _SAFE_NAME.match(name):
            raise KanewtError(f"airfoil name {name!r} cannot be a file name (letters, digits, _ . + - only)")
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        raise KanewtError(f"airfoil names must be unique to name their files; repeated: {', '.join(dup)}")
    if "\n" in spec.name or "\r" in spec.name:
        raise KanewtError(f"spec name {spec.name!r} must be one line (it is the ElastoDyn title line)")


def build_fst_vt(spec: TurbineSpec, case: Case, *, outlist: Sequence[str] | None = None,
                 blade_out_nodes: Sequence[int] | None = None, wind_file: WindFile | None = None,
                 dll: DllController | None = None,
                 overrides: Mapping[str, Mapping[str, Any]] | None = None) -> dict[str, Any]:
    """The deck as openfast_io's ``fst_vt`` dictionary (also usable with openfast_io's own tools).

    ``outlist`` and ``blade_out_nodes`` default to the case's (:func:`harness.deck.channels.outlist_for` of
    ``case.outputs``). ``overrides`` sets variables by module and openfast_io name, e.g. ``{"Fst":
    {"Linearize": True, "NLinTimes": 2, "LinTimes": [30.0, 60.0]}}`` for an OpenFAST linearization; only
    existing variables of the modules written here may be set.
    """
    nodes = tuple(int(k) for k in (case.outputs.blade_nodes if blade_out_nodes is None else blade_out_nodes))
    n_ad = len(spec.aero_blade.BlSpn)
    if not len(nodes) <= 9 or any(not 1 <= k <= n_ad for k in nodes):
        raise KanewtError(f"blade_out_nodes {nodes}: AeroDyn outputs 0 to 9 nodes among 1..{n_ad} (NumBlNds)")
    if outlist is None:
        outlist = outlist_for(len(nodes), case.outputs.channels)
    vt = fst_vt(spec, case, blade_out_nodes=nodes, wind_file=wind_file, dll=dll)
    for module, values in (overrides or {}).items():
        target = vt.get(module)
        if not isinstance(target, dict) or not target or module == "BeamDyn":
            raise KanewtError(f"overrides: no module {module!r}; modules: Fst, ElastoDyn, ElastoDynBlade, "
                              "ElastoDynTower, InflowWind, AeroDyn, AeroDynBlade, ServoDyn")
        unknown = sorted(set(values) - set(target))
        if unknown:
            raise KanewtError(f"overrides: {module} has no variable(s) {', '.join(unknown)}")
        target.update(values)
    vt["outlist"] = _outlist(outlist)
    return vt


def write_deck(spec: TurbineSpec, case: Case, folder: str | os.PathLike[str], *,
               outlist: Sequence[str] | None = None, root: str = "kanewt",
               blade_out_nodes: Sequence[int] | None = None, wind_file: WindFile | None = None,
               dll: DllController | None = None,
               overrides: Mapping[str, Mapping[str, Any]] | None = None) -> Path:
    """Write the OpenFAST v5 deck of ``spec`` and ``case`` into ``folder``; return the ``.fst`` path.

    The case's wind (steady, uniform or TurbSim file), control (with the Bladed-DLL block) and ``[outputs]``
    are written. ``outlist`` are the output channels (OpenFAST names, any module among ElastoDyn, ServoDyn,
    AeroDyn, InflowWind; default: kanewt's standard channels plus ``case.outputs.channels``);
    ``blade_out_nodes`` are AeroDyn's ``BlOutNd`` for the ``B1N<m>...`` channels (default
    ``case.outputs.blade_nodes``). ``wind_file`` replaces the case's wind by an InflowWind uniform or TurbSim
    file; ``dll`` replaces ``PCMode``/``VSContrl`` by 5 and the case's controller by this one; ``overrides``
    sets any other variable (see :func:`build_fst_vt`). The spec is validated first
    (:func:`harness.spec.validate.validate`).
    """
    spec = validate(spec, f"spec of the deck for case {case.name!r}")
    _check_names(spec, root)
    vt = build_fst_vt(spec, case, outlist=outlist, blade_out_nodes=blade_out_nodes, wind_file=wind_file, dll=dll,
                      overrides=overrides)
    out = Path(folder)
    out.mkdir(parents=True, exist_ok=True)
    writer = _writer_class()()
    writer.fst_vt = copy.deepcopy(vt)
    writer.FAST_runDirectory = str(out)
    writer.FAST_namingOut = root
    # The AeroDyn file is written even without aerodynamics: the turbine's aerodynamic description is part of
    # the deck kanewt reads back (openfast_io writes it only when CompAero = 2).
    writer.fst_vt["Fst"]["AeroFile"] = f"{root}_AeroDyn.dat"
    writer.execute()
    if writer.fst_vt["Fst"]["CompAero"] != 2:
        writer.write_AeroDyn()
    titled = {f"{root}_ElastoDyn.dat": spec.name}
    case_title = f"{spec.name}; case {case.name}"
    for name in (f"{root}.fst", f"{root}_ElastoDynBlade.dat", f"{root}_ElastoDyn_tower.dat",
                 f"{root}_InflowWind.dat", f"{root}_AeroDyn.dat", f"{root}_AeroDyn_blade.dat",
                 f"{root}_ServoDyn.dat"):
        titled.setdefault(name, case_title)
    for name, title in titled.items():
        _set_title(out / name, title)
    return out / f"{root}.fst"


def _set_title(path: Path, title: str) -> None:
    """Replace openfast_io's fixed title (line 2, which OpenFAST reads as the file's title)."""
    lines = path.read_text().split("\n")
    if len(lines) < 2 or lines[1].strip() != _GENERATED_TITLE:
        raise KanewtError(f"{path}: line 2 is not openfast_io's title line {_GENERATED_TITLE!r} "
                          "(an openfast-io version kanewt does not know?)")
    lines[1] = title
    path.write_text("\n".join(lines))


def deck_files(fst: str | os.PathLike[str]) -> list[Path]:
    """The input files of a deck written by :func:`write_deck` (every file in its folder but outputs)."""
    folder = Path(fst).parent
    skip = (".out", ".outb", ".sum", ".ech", ".log", ".lin")
    return sorted(p for p in folder.rglob("*") if p.is_file() and not p.name.endswith(skip))


def deck_hash(fst: str | os.PathLike[str]) -> str:
    """SHA-256 over the deck's input files (relative names and contents), e.g. for result provenance."""
    folder = Path(fst).parent
    h = hashlib.sha256()
    for p in deck_files(fst):
        h.update(str(p.relative_to(folder)).encode() + b"\0" + p.read_bytes() + b"\0")
    return h.hexdigest()
