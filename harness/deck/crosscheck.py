"""A second reading of an OpenFAST deck, by OpenFAST's own Python reader, in kanewt's field names.

``openfast_io.FAST_reader.InputReader_OpenFAST`` (package ``openfast-io``) reads a deck into its ``fst_vt``
dictionary. :func:`openfast_io_fields` maps that dictionary onto the dotted names of
:func:`harness.spec.model.iter_fields` (``rotor.TipRad``, ``blade.BMassDen``, ``airfoils[2].cl``, ...) and of
the case (``case.initial.RotSpeed``, ``case.dofs.YawDOF``, ...), and :func:`crosscheck` compares it with
kanewt's own strict reader (:func:`harness.deck.reader.read_deck`): two independent readers of the same
files must agree on every value kanewt uses.

One known difference is reported, not hidden: openfast_io 5.0.0 reads the ElastoDyn blade table by column
position (``BlFract StrcTwst BMassDen FlpStff EdgStff``), while ElastoDyn finds the columns by name
(ElastoDyn_IO.f90, ReadBladeFile/GetBldTbleCols); a blade file with a ``PitchAxis`` column before
``StrcTwst`` (the NREL 5MW ``Blade.dat``) is misread by openfast_io, and :func:`crosscheck` lists it.
"""

from __future__ import annotations

import contextlib
import io
import os
from pathlib import Path
from typing import Any

import numpy as np

from harness.deck.reader import read_deck
from harness.errors import DeckError
from harness.spec.cases import case_from_deck
from harness.spec.model import iter_fields

__all__ = ["crosscheck", "openfast_io_fields", "read_fst_vt"]

_ED_SCALARS = ("NumBl", "TipRad", "HubRad", "HubCM", "UndSling", "Delta3", "AzimB1Up", "OverHang", "ShftGagL",
               "ShftTilt", "NacCMxn", "NacCMyn", "NacCMzn", "NcIMUxn", "NcIMUyn", "NcIMUzn", "Twr2Shft", "HubMass",
               "HubIner", "GenIner", "NacMass", "NacYIner", "YawBrMass", "GBoxEff", "GBRatio", "DTTorSpr",
               "DTTorDmp")
_SECTION_OF = {"NumBl": "rotor", "TipRad": "rotor", "HubRad": "rotor", "HubCM": "rotor", "UndSling": "rotor",
               "Delta3": "rotor", "AzimB1Up": "rotor", "HubMass": "masses", "HubIner": "masses",
               "GenIner": "masses", "NacMass": "masses", "NacYIner": "masses", "YawBrMass": "masses",
               "GBoxEff": "drivetrain", "GBRatio": "drivetrain", "DTTorSpr": "drivetrain", "DTTorDmp": "drivetrain"}


def read_fst_vt(fst: str | os.PathLike[str]) -> dict[str, Any]:
    """openfast_io's ``fst_vt`` of the deck ``fst`` (its progress prints are swallowed)."""
    from openfast_io.FAST_reader import InputReader_OpenFAST

    path = Path(fst)
    reader = InputReader_OpenFAST()
    reader.FAST_InputFile = path.name
    reader.FAST_directory = str(path.parent)
    try:
        with contextlib.redirect_stdout(io.StringIO()):
            reader.execute()
    except Exception as exc:  # noqa: BLE001 - openfast_io raises anything from IndexError to ValueError
        raise DeckError(str(path), None, "a deck openfast_io can read", f"{type(exc).__name__}: {exc}") from exc
    return reader.fst_vt


def _default(value: Any, default: float) -> float:
    """A real that openfast_io may keep as the string ``"default"``."""
    if isinstance(value, str) and value.strip().strip('"').lower() == "default":
        return default
    return float(value)


def _spec_fields(vt: dict[str, Any]) -> dict[str, Any]:
    ed, edb, edt = vt["ElastoDyn"], vt["ElastoDynBlade"], vt["ElastoDynTower"]
    ad, adb, srv = vt["AeroDyn"], vt["AeroDynBlade"], vt["ServoDyn"]
    edb = edb[0] if isinstance(edb, list) else edb
    adb = adb[0] if isinstance(adb, list) else adb
    out: dict[str, Any] = {"environment.Gravity": vt["Fst"]["Gravity"],
                           "environment.AirDens": _default(ad.get("AirDens", "default"), vt["Fst"]["AirDens"])
                           if vt["Fst"]["CompAero"] == 2 else None}
    for k in _ED_SCALARS:
        out[f"{_SECTION_OF.get(k, 'nacelle')}.{k}"] = ed[k]
    out["rotor.PreCone"] = [ed[f"PreCone({k})"] for k in (1, 2, 3)]
    out["masses.TipMass"] = [ed[f"TipMass({k})"] for k in (1, 2, 3)]
    out.update({f"yaw.{k}": srv[k] for k in ("YawNeut", "YawSpr", "YawDamp")})
    out.update({f"generator.{k}": srv[k] for k in ("GenEff", "TimGenOn", "VS_RtGnSp", "VS_RtTq", "VS_Rgn2K",
                                                   "VS_SlPc")})
    out.update({"blade.BldNodes": ed["BldNodes"], "blade.BldFlDmp": [edb["BldFlDmp1"], edb["BldFlDmp2"]],
                "blade.BldEdDmp": [edb["BldEdDmp1"]], "blade.FlStTunr": [edb["FlStTunr1"], edb["FlStTunr2"]]})
    for k in ("AdjBlMs", "AdjFlSt", "AdjEdSt", "BlFract", "StrcTwst", "BMassDen", "FlpStff", "EdgStff", "BldFl1Sh",
              "BldFl2Sh", "BldEdgSh"):
        out[f"blade.{k}"] = edb[k]
    out.update({"tower.TowerHt": ed["TowerHt"], "tower.TowerBsHt": ed["TowerBsHt"], "tower.TwrNodes": ed["TwrNodes"]})
    for pair in ("TwrFADmp", "TwrSSDmp", "FAStTunr", "SSStTunr"):
        out[f"tower.{pair}"] = [edt[f"{pair}1"], edt[f"{pair}2"]]
    for k in ("AdjTwMa", "AdjFASt", "AdjSSSt", "HtFract", "TMassDen", "TwFAStif", "TwSSStif", "TwFAM1Sh",
              "TwFAM2Sh", "TwSSM1Sh", "TwSSM2Sh"):
        out[f"tower.{k}"] = edt[k]
    if vt["Fst"]["CompAero"] == 2:
        out.update(_aero_fields(ad, adb))
    out["name"] = None  # the ElastoDyn title, which openfast_io does not keep
    out["blade.PitchAxis"] = None  # not read by openfast_io
    return out


def _aero_fields(ad: dict[str, Any], adb: dict[str, Any]) -> dict[str, Any]:
    """The AeroDyn part (openfast_io reads the AeroDyn files only when ``CompAero = 2``)."""
    out: dict[str, Any] = {f"aero_blade.{k}": adb[k] for k in ("BlSpn", "BlCrvAC", "BlSwpAC", "BlCrvAng",
                                                                "BlTwist", "BlChord", "BlAFID")}
    for i, (name, tables) in enumerate(zip(ad["AFNames"], ad["af_data"], strict=True)):
        t = tables[0]
        out[f"airfoils[{i}].name"] = Path(name).stem
        for mine, theirs in (("alpha", "Alpha"), ("cl", "Cl"), ("cd", "Cd"), ("cm", "Cm")):
            out[f"airfoils[{i}].{mine}"] = t[theirs]
    out.update({f"aero.{k}": bool(ad[k]) for k in ("TipLoss", "HubLoss", "TanInd", "AIDrag", "TIDrag", "UseBlCm")})
    out["aero.IndToler"] = _default(ad["IndToler"], 5e-10)
    out["aero.Skew_Mod"] = ad["Skew_Mod"]
    return out


def _case_fields(vt: dict[str, Any]) -> dict[str, Any]:
    fst, ed, srv = vt["Fst"], vt["ElastoDyn"], vt["ServoDyn"]
    out: dict[str, Any] = {f"case.dofs.{k}": bool(ed[k]) for k in (
        "FlapDOF1", "FlapDOF2", "EdgeDOF", "DrTrDOF", "GenDOF", "YawDOF", "TwFADOF1", "TwFADOF2", "TwSSDOF1",
        "TwSSDOF2")}
    out.update({f"case.initial.{k}": ed[k] for k in ("OoPDefl", "IPDefl", "TTDspFA", "TTDspSS", "Azimuth",
                                                     "NacYaw", "RotSpeed")})
    out["case.initial.BlPitch"] = ed["BlPitch1"]
    ifw = vt.get("InflowWind") or {}
    if fst["CompInflow"] == 1:
        out["case.wind.direction_deg"] = ifw["PropagationDir"]
        if ifw["WindType"] == 1:
            out.update({"case.wind.speed": ifw["HWindSpeed"], "case.wind.shear_exp": ifw["PLExp"],
                        "case.wind.ref_height": ifw["RefHt"]})
        elif ifw["WindType"] == 2:
            out.update({"case.wind.ref_height": ifw["RefHt_Uni"], "case.wind.ref_length": ifw["RefLength"]})
    out["case.aero_enabled"] = fst["CompAero"] == 2
    out["case.vscontrl"] = srv["VSContrl"] if fst["CompServo"] == 1 else 0
    out["case.pcmode"] = srv["PCMode"] if fst["CompServo"] == 1 else 0
    out["case.sim.tmax"] = fst["TMax"]
    out["case.sim.dt"] = _default(ed["DT"], fst["DT"])
    out["case.sim.dt_out"] = fst["DT_Out"]
    out["case.gravity"] = fst["Gravity"]
    return out


def openfast_io_fields(fst: str | os.PathLike[str]) -> dict[str, Any]:
    """openfast_io's reading of the deck ``fst`` under kanewt's dotted field names.

    A field openfast_io does not read is absent (the aerodynamic fields when ``CompAero /= 2``, the wind
    when ``CompInflow /= 1``) or ``None`` (``name``, ``blade.PitchAxis``).
    """
    vt = read_fst_vt(fst)
    return {**_spec_fields(vt), **_case_fields(vt)}


def _differs(a: Any, b: Any, rtol: float) -> str | None:
    if isinstance(a, str | bool) or isinstance(b, str | bool) or a is None or b is None:
        return None if a == b else f"{a!r} != {b!r}"
    xa, xb = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    if xa.shape != xb.shape:
        return f"shape {xa.shape} != {xb.shape}"
    bad = np.abs(xa - xb) > rtol * np.maximum(np.maximum(np.abs(xa), np.abs(xb)), 1e-300)
    if not bad.any():
        return None
    i = int(np.flatnonzero(bad.ravel())[0])
    return f"{xa.ravel()[i]!r} != {xb.ravel()[i]!r} (first of {int(bad.sum())} values)"


def crosscheck(fst: str | os.PathLike[str], rtol: float = 1e-12) -> list[str]:
    """Differences between kanewt's reading and openfast_io's reading of the deck ``fst`` (empty: agree).

    Each entry reads ``field: kanewt value != openfast_io value``; fields openfast_io does not read
    (``name``, ``blade.PitchAxis``, the wind when InflowWind is off, the aerodynamics when AeroDyn is off)
    are skipped.
    """
    deck = read_deck(fst)
    case = case_from_deck(deck.case)
    mine = {n: v for n, v, _ in iter_fields(deck.spec)}
    mine.update({f"case.dofs.{k}": v for k, v in case.dofs.items()})
    mine.update({f"case.initial.{k}": getattr(case.initial, k) for k in vars(case.initial)})
    mine.update({f"case.wind.{k}": getattr(case.wind, k) for k in vars(case.wind)})
    mine.update({"case.aero_enabled": case.aero_enabled, "case.vscontrl": case.vscontrl,
                 "case.pcmode": case.control.PCMode, "case.gravity": case.gravity,
                 "case.sim.tmax": case.sim.tmax, "case.sim.dt": case.sim.dt, "case.sim.dt_out": case.sim.dt_out})
    theirs = openfast_io_fields(fst)
    aero_off = not case.aero_enabled
    diffs = []
    for name in sorted(mine):
        if name not in theirs:
            unread = name.startswith("case.wind.") or (aero_off and name.startswith(("aero", "airfoils")))
            if not unread:
                diffs.append(f"{name}: read by kanewt, not by openfast_io")
            continue
        if theirs[name] is None:
            continue
        d = _differs(mine[name], theirs[name], rtol)
        if d:
            diffs.append(f"{name}: {d}")
    diffs += [f"{n}: read by openfast_io, not by kanewt" for n in sorted(set(theirs) - set(mine))]
    return diffs
