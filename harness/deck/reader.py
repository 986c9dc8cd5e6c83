"""Reader for an OpenFAST v5 input deck: ``.fst`` plus the ElastoDyn, blade, tower, AeroDyn, AeroDyn blade,
airfoil, InflowWind and ServoDyn files it names.

It returns a :class:`~harness.spec.model.TurbineSpec` (the turbine) and a :class:`DeckCase` (what the deck
says about the simulation: DOF flags, initial conditions, wind, control, time step), which
:mod:`harness.spec.cases` turns into a kanewt case. Every variable is read in the order of the current input
format and its name is checked (see :mod:`harness.deck.lines`), so a file in another format version, a
missing line or a typo fails with the file, the line and the variable expected.

Only what the 16-DOF model uses is kept; the rest is read (names checked) and discarded. Unsupported
features that would change the physics (platform DOFs, teeter, furling, pitch DOF, yaw friction, tower
influence or concentrated tower masses, unsteady aerodynamics, dynamic wake, yaw control, manoeuvres, ...)
are rejected with a message naming the variable. Optional lines are optional exactly where OpenFAST v5's
parsers make them so (see :mod:`harness.deck.aerodyn`; ElastoDyn_IO.f90: the blade-node output section of the
primary file and the ``NTwCMass`` section of the tower file; FAST_Subs.f90: ``DT_Out`` may be "default").

The modules are read by :mod:`harness.deck.aerodyn` (AeroDyn, its blade and airfoil files),
:mod:`harness.deck.inflowwind` and :mod:`harness.deck.servodyn`; this module reads the ``.fst``, ElastoDyn
and its blade and tower files and assembles the :class:`Deck`. The case's ``[outputs]`` come from AeroDyn's
``BlOutNd``/``TwOutNd`` and from the OutLists of ElastoDyn, InflowWind, AeroDyn and ServoDyn (the channels not
in kanewt's standard set, :func:`harness.deck.channels.extra_channels`).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

import harness.spec.model as m
from harness.deck.aerodyn import read_aerodyn, skip_nodal_outputs
from harness.deck.channels import extra_channels
from harness.deck.inflowwind import read_inflowwind
from harness.deck.lines import DeckFile, resolve, to_float, to_float_or_default, to_int
from harness.deck.servodyn import read_servodyn
from harness.errors import DeckError
from harness.spec.dofs import DOF_FLAGS

ED_DOF_FLAGS = ("FlapDOF1", "FlapDOF2", "EdgeDOF", "PitchDOF", "TeetDOF", "DrTrDOF", "GenDOF", "YawDOF",
                "TwFADOF1", "TwFADOF2", "TwSSDOF1", "TwSSDOF2", "PtfmSgDOF", "PtfmSwDOF", "PtfmHvDOF",
                "PtfmRDOF", "PtfmPDOF", "PtfmYDOF")


@dataclass
class DeckCase:
    """Simulation settings found in the deck, in kanewt case-file terms (see :mod:`harness.spec.cases`):
    ``wind``, ``control`` and ``outputs`` are the case's ``[wind]``, ``[control]`` and ``[outputs]`` tables,
    their file paths absolute."""

    title: str
    dofs: dict[str, bool]
    initial: dict[str, float]
    wind: dict[str, Any]
    aero_enabled: bool
    control: dict[str, Any]
    outputs: dict[str, Any]
    tmax: float
    dt: float
    dt_out: float
    gravity: float
    sources: dict[str, str] = field(default_factory=dict)

    @property
    def vscontrl(self) -> int:
        return int(self.control["VSContrl"])


@dataclass
class Deck:
    spec: m.TurbineSpec
    case: DeckCase
    fst: Path




def read_deck(fst_path: str | Path) -> Deck:
    """Read an OpenFAST ``.fst`` and every file it names that kanewt needs."""
    fst = DeckFile(Path(fst_path), what="OpenFAST .fst file")
    f = _read_fst(fst)
    comp = f["comp"]
    ed = _read_elastodyn(resolve(fst, f["EDFile"], "the ElastoDyn file", "EDFile"))
    blade = _read_blade(ed["BldFile"], ed["BldNodes"])
    tower = _read_tower(ed["TwrFile"], ed)
    dt = f["DT"] if ed["DT"] is None else ed["DT"]
    wind: dict[str, Any] = {"type": "steady", "speed": 0.0, "shear_exp": 0.0, "direction_deg": 0.0}
    ifw_channels: list[str] = []
    if comp["CompInflow"] == 1:
        ifw = read_inflowwind(resolve(fst, f["InflowFile"], "the InflowWind file", "InflowFile"))
        wind, ifw_channels = ifw["wind"], ifw["channels"]
    # The turbine's aerodynamic description is part of the spec even when this run has aero off,
    # so the AeroDyn file must exist whatever CompAero says.
    aero = read_aerodyn(resolve(fst, f["AeroFile"], "the AeroDyn file", "AeroFile"))
    servo = read_servodyn(resolve(fst, f["ServoFile"], "the ServoDyn file", "ServoFile"), f["DT"], f["TMax"])
    _check_held_pitch(servo, ed, comp["CompServo"])
    control = servo["control"]
    if comp["CompServo"] != 1:
        # OpenFAST without ServoDyn: no yaw spring, no generator torque and no controller.
        servo["YawSpr"] = 0.0
        servo["YawDamp"] = 0.0
        control = {"VSContrl": 0, "PCMode": 0}
    spec = _turbine_spec(ed, servo, blade, tower, aero, f["Gravity"], f["AirDens"])
    names = [*ed["channels"], *ifw_channels, *aero["channels"], *servo["channels"]]
    outputs = {"blade_nodes": aero["blade_nodes"], "tower_nodes": aero["tower_nodes"],
               "channels": list(extra_channels(names, len(aero["blade_nodes"])))}
    case = DeckCase(
        title=fst.title, dofs={k: ed["dofs"][k] for k in DOF_FLAGS}, initial=ed["initial"], wind=wind,
        aero_enabled=comp["CompAero"] == 2, control=control, outputs=outputs, tmax=f["TMax"], dt=dt,
        dt_out=f["DT_Out"], gravity=f["Gravity"],
        sources={"fst": str(fst.path), "elastodyn": f["EDFile"], "aerodyn": f["AeroFile"],
                 "servodyn": f["ServoFile"], "inflowwind": f["InflowFile"]},
    )
    return Deck(spec=spec, case=case, fst=fst.path)


def _read_fst(fst: DeckFile) -> dict[str, Any]:
    """The glue-code file: time step and length, module switches (land-based ElastoDyn turbines only),
    environment, module file names and the output step."""
    f: dict[str, Any] = {}
    fst.skip("Echo", "AbortLevel")
    f["TMax"] = fst.real("TMax")
    f["DT"] = fst.real("DT")
    fst.skip("ModCoupling", "InterpOrder", "NumCrctn", "RhoInf", "ConvTol", "MaxConvIter", "DT_UJac",
             "UJacSclFact")
    fst.require("NRotors", to_int, 1, "NRotors = 1 (one rotor)")
    comp = {n: fst.integer(n) for n in ("CompElast", "CompInflow", "CompAero", "CompServo", "CompSeaSt",
                                        "CompHydro", "CompSub", "CompMooring", "CompIce", "CompSoil", "MHK")}
    fst.skip("MirrorRotor")
    if comp["CompElast"] != 1:
        raise fst.error(fst.line("CompElast"), "CompElast = 1 (ElastoDyn)", str(comp["CompElast"]))
    for n in ("CompSeaSt", "CompHydro", "CompSub", "CompMooring", "CompIce", "CompSoil", "MHK"):
        if comp[n] != 0:
            raise fst.error(fst.line(n), f"{n} = 0 (only land-based turbines are modelled)", str(comp[n]))
    if comp["CompAero"] not in (0, 2):
        raise fst.error(fst.line("CompAero"), "CompAero = 0 or 2 (AeroDyn)", str(comp["CompAero"]))
    f["comp"] = comp
    f["Gravity"] = fst.real("Gravity")
    f["AirDens"] = fst.real("AirDens")
    fst.skip("WtrDens", "KinVisc", "SpdSound", "Patm", "Pvap", "WtrDpth", "MSL2SWL")
    f["EDFile"] = fst.string("EDFile")
    fst.skip("BDBldFile(1)", "BDBldFile(2)", "BDBldFile(3)")
    for name in ("InflowFile", "AeroFile", "ServoFile"):
        f[name] = fst.string(name)
    fst.skip("SeaStFile", "HydroFile", "SubFile", "MooringFile", "IceFile", "SoilFile", "SumPrint",
             "SttsTime", "ChkptTime")
    dt_out = fst.real_or_default("DT_Out")
    f["DT_Out"] = f["DT"] if dt_out is None else dt_out  # "default": DT (FAST_Subs.f90, FAST_ReadPrimaryFile)
    return f


def _turbine_spec(ed: dict[str, Any], servo: dict[str, Any], blade: m.BladeStructure, tower: m.TowerStructure,
                  aero: dict[str, Any], gravity: float, air_dens: float) -> m.TurbineSpec:
    """The turbine from the ElastoDyn, ServoDyn and AeroDyn values (AeroDyn's AirDens wins if it sets one)."""
    aero_blade, airfoils, aero_opts, ad_air = aero["blade"], aero["airfoils"], aero["options"], aero["AirDens"]
    return m.TurbineSpec(
        name=ed["title"] or "OpenFAST deck",
        environment=m.Environment(Gravity=gravity, AirDens=air_dens if ad_air is None else ad_air),
        rotor=m.Rotor(NumBl=ed["NumBl"], TipRad=ed["TipRad"], HubRad=ed["HubRad"],
                      PreCone=tuple(ed["PreCone"]), HubCM=ed["HubCM"], UndSling=ed["UndSling"],
                      Delta3=ed["Delta3"], AzimB1Up=ed["AzimB1Up"]),
        nacelle=m.Nacelle(**{k: ed[k] for k in ("OverHang", "ShftGagL", "ShftTilt", "NacCMxn", "NacCMyn",
                                               "NacCMzn", "NcIMUxn", "NcIMUyn", "NcIMUzn", "Twr2Shft")}),
        masses=m.Masses(TipMass=tuple(ed["TipMass"]), HubMass=ed["HubMass"], HubIner=ed["HubIner"],
                        GenIner=ed["GenIner"], NacMass=ed["NacMass"], NacYIner=ed["NacYIner"],
                        YawBrMass=ed["YawBrMass"]),
        drivetrain=m.Drivetrain(GBoxEff=ed["GBoxEff"], GBRatio=ed["GBRatio"], DTTorSpr=ed["DTTorSpr"],
                                DTTorDmp=ed["DTTorDmp"]),
        yaw=m.Yaw(YawNeut=servo["YawNeut"], YawSpr=servo["YawSpr"], YawDamp=servo["YawDamp"]),
        generator=m.Generator(GenEff=servo["GenEff"], TimGenOn=servo["TimGenOn"],
                              VS_RtGnSp=servo["VS_RtGnSp"], VS_RtTq=servo["VS_RtTq"],
                              VS_Rgn2K=servo["VS_Rgn2K"], VS_SlPc=servo["VS_SlPc"]),
        blade=blade, tower=tower, aero_blade=aero_blade, airfoils=airfoils, aero=aero_opts,
    )


def _read_elastodyn(path: Path) -> dict[str, Any]:
    d = DeckFile(path, what="ElastoDyn file")
    ed: dict[str, Any] = {"title": d.title, "path": d.name}
    d.skip("Echo")
    method = d.integer("Method")
    if method not in (1, 2, 3):
        raise d.error(d.pos, "Method 1, 2 or 3", str(method))
    ed["DT"] = d.real_or_default("DT")
    ed["dofs"] = {n: d.logical(n) for n in ED_DOF_FLAGS}
    for n in ED_DOF_FLAGS:
        if n not in DOF_FLAGS and ed["dofs"][n]:
            raise d.error(d.line(n), f"{n} = False (not part of the 16-DOF model)", "True")
    ini: dict[str, float] = {}
    ini["OoPDefl"] = d.real("OoPDefl")
    ini["IPDefl"] = d.real("IPDefl")
    pitches = [d.real(f"BlPitch({k})") for k in (1, 2, 3)]
    if len(set(pitches)) != 1:
        raise d.error(d.line("BlPitch(3)"), "equal BlPitch(1..3) (collective pitch)", str(pitches))
    ini["BlPitch"] = pitches[0]
    d.skip("TeetDefl")
    ini["Azimuth"] = d.real("Azimuth")
    ini["RotSpeed"] = d.real("RotSpeed")
    ini["NacYaw"] = d.real("NacYaw")
    ini["TTDspFA"] = d.real("TTDspFA")
    ini["TTDspSS"] = d.real("TTDspSS")
    for n in ("PtfmSurge", "PtfmSway", "PtfmHeave", "PtfmRoll", "PtfmPitch", "PtfmYaw"):
        d.require(n, to_float, 0.0, f"{n} = 0 (no platform)")
    ed["initial"] = ini
    ed["NumBl"] = d.integer("NumBl")
    if ed["NumBl"] != 3:
        raise d.error(d.pos, "NumBl = 3", str(ed["NumBl"]))
    ed["TipRad"] = d.real("TipRad")
    ed["HubRad"] = d.real("HubRad")
    ed["PreCone"] = [d.real(f"PreCone({k})") for k in (1, 2, 3)]
    for n in ("HubCM", "UndSling", "Delta3", "AzimB1Up", "OverHang", "ShftGagL", "ShftTilt", "NacCMxn",
              "NacCMyn", "NacCMzn", "NcIMUxn", "NcIMUyn", "NcIMUzn", "Twr2Shft", "TowerHt", "TowerBsHt"):
        ed[n] = d.real(n)
    d.skip("PtfmCMxt", "PtfmCMyt", "PtfmCMzt", "PtfmRefxt", "PtfmRefyt", "PtfmRefzt")
    ed["TipMass"] = [d.real(f"TipMass({k})") for k in (1, 2, 3)]
    d.skip("PBrIner(1)", "PBrIner(2)", "PBrIner(3)", "BlPIner(1)", "BlPIner(2)", "BlPIner(3)")
    for n in ("HubMass", "HubIner"):
        ed[n] = d.real(n)
    d.skip("HubIner_Teeter")
    for n in ("GenIner", "NacMass", "NacYIner", "YawBrMass"):
        ed[n] = d.real(n)
    d.skip("PtfmMass", "PtfmRIner", "PtfmPIner", "PtfmYIner", "PtfmXYIner", "PtfmYZIner", "PtfmXZIner")
    ed["BldNodes"] = d.integer("BldNodes")
    bld_names = [d.string(f"BldFile({k})") for k in (1, 2, 3)]
    bld_paths = [resolve(d, b, "the blade file", f"BldFile({k + 1})") for k, b in enumerate(bld_names)]
    texts = {p.read_text(errors="replace") for p in bld_paths}
    if len(texts) != 1:
        raise d.error(d.line("BldFile(3)"), "three identical blade files (kanewt models identical blades)",
                      ", ".join(bld_names))
    ed["BldFile"] = bld_paths[0]
    d.skip("TeetMod", "TeetDmpP", "TeetDmp", "TeetCDmp", "TeetSStP", "TeetHStP", "TeetSSSp", "TeetHSSp")
    d.require("YawFrctMod", to_int, 0, "YawFrctMod = 0 (no yaw friction)")
    d.skip("M_CSmax", "M_FCSmax", "M_MCSmax", "M_CD", "M_FCD", "M_MCD", "sig_v", "sig_v2", "OmgCut")
    for n in ("GBoxEff", "GBRatio", "DTTorSpr", "DTTorDmp"):
        ed[n] = d.real(n)
    if d.logical("Furling"):
        raise d.error(d.pos, "Furling = False", "True")
    d.skip("FurlFile")
    ed["TwrNodes"] = d.integer("TwrNodes")
    ed["TwrFile"] = resolve(d, d.string("TwrFile"), "the tower file", "TwrFile")
    ed["channels"] = _elastodyn_outputs(d, ed)
    return ed


def _elastodyn_outputs(d: DeckFile, ed: dict[str, Any]) -> list[str]:
    """The OUTPUT section: strain-gauge nodes (checked, not kept) and the OutList; then the optional blade-node
    output section, which ElastoDyn skips when it is missing or ill-formed (ElastoDyn_IO.f90, ReadPrimaryFile)."""
    d.skip("SumPrint", "OutFile", "TabDelim", "OutFmt", "TStart", "DecFact")
    for count, nodes, n_max in (("NTwGages", "TwrGagNd", ed["TwrNodes"]), ("NBlGages", "BldGagNd", ed["BldNodes"])):
        n = d.integer(count)
        if not 0 <= n <= 9:
            raise d.error(d.pos, f"{count} in 0..9", str(n))
        bad = [k for k in d.values(nodes, n, to_int) if not 1 <= k <= n_max]
        if bad:
            raise d.error(d.pos, f"{nodes} in 1..{n_max}", str(bad))
    channels = d.outlist()
    skip_nodal_outputs(d)
    return channels


def _read_blade(path: Path, bld_nodes: int) -> m.BladeStructure:
    d = DeckFile(path, what="ElastoDyn blade file")
    n = d.integer("NBlInpSt")
    if n < 2:
        raise d.error(d.pos, "NBlInpSt >= 2", str(n))
    fl = [d.real("BldFlDmp(1)"), d.real("BldFlDmp(2)")]
    ed_ = d.real("BldEdDmp(1)")
    tun = [d.real("FlStTunr(1)"), d.real("FlStTunr(2)")]
    adj = {k: d.real(k) for k in ("AdjBlMs", "AdjFlSt", "AdjEdSt")}
    cols = ["BlFract", "PitchAxis", "StrcTwst", "BMassDen", "FlpStff", "EdgStff"]
    tab = d.table(cols, n, "distributed blade properties", optional=("PitchAxis",))
    tab.setdefault("PitchAxis", np.full(n, 0.25))
    modes = {}
    for mode in ("BldFl1Sh", "BldFl2Sh", "BldEdgSh"):
        modes[mode] = np.array([d.real(f"{mode}({k})") for k in range(2, 7)])
    return m.BladeStructure(BldNodes=bld_nodes, BldFlDmp=tuple(fl), BldEdDmp=(ed_,), FlStTunr=tuple(tun),
                            **adj, **{c: tab[c] for c in cols}, **modes)


def _read_tower(path: Path, ed: dict[str, Any]) -> m.TowerStructure:
    d = DeckFile(path, what="ElastoDyn tower file")
    n = d.integer("NTwInpSt")
    if n < 2:
        raise d.error(d.pos, "NTwInpSt >= 2", str(n))
    fa = [d.real("TwrFADmp(1)"), d.real("TwrFADmp(2)")]
    ss = [d.real("TwrSSDmp(1)"), d.real("TwrSSDmp(2)")]
    fat = [d.real("FAStTunr(1)"), d.real("FAStTunr(2)")]
    sst = [d.real("SSStTunr(1)"), d.real("SSStTunr(2)")]
    adj = {k: d.real(k) for k in ("AdjTwMa", "AdjFASt", "AdjSSSt")}
    cols = ["HtFract", "TMassDen", "TwFAStif", "TwSSStif"]
    tab = d.table(cols, n, "distributed tower properties", first_n=4)
    modes = {}
    for mode in ("TwFAM1Sh", "TwFAM2Sh", "TwSSM1Sh", "TwSSM2Sh"):
        modes[mode] = np.array([d.real(f"{mode}({k})") for k in range(2, 7)])
    # Optional section (ElastoDyn_IO.f90, ReadTowerFile: "Don't set error since this section is optional").
    n_cmass = d.optional("NTwCMass", to_int, 0)
    if n_cmass != 0:
        raise d.error(d.line("NTwCMass"), "NTwCMass = 0 (no tower concentrated masses)", str(n_cmass))
    return m.TowerStructure(TowerHt=ed["TowerHt"], TowerBsHt=ed["TowerBsHt"], TwrNodes=ed["TwrNodes"],
                            TwrFADmp=tuple(fa), TwrSSDmp=tuple(ss), FAStTunr=tuple(fat), SSStTunr=tuple(sst),
                            **adj, **tab, **modes)


def _check_held_pitch(servo: dict[str, Any], ed: dict[str, Any], comp_servo: int) -> None:
    """Refuse a deck whose ServoDyn (``CompServo = 1``) would hold another pitch than ElastoDyn's ``BlPitch``.

    With ``PCMode = 0`` ServoDyn commands ``BlPitchCom = PitNeut`` at every step (ServoDyn.f90,
    Pitch_CalcOutput: "maintain initial pitch angles"), and ElastoDyn without ``PitchDOF`` takes that command
    as the blade pitch (ElastoDyn.f90, ED_CalcOutput ``y%BlPitch = u%BlPitchCom``); ``BlPitch`` only sets the
    pitch at t = 0. A kanewt case holds one pitch for the whole run, so the two must agree.
    """
    pitneut, bl_pitch = servo["PitNeut"], ed["initial"]["BlPitch"]
    if comp_servo == 1 and servo["PCMode"] == 0 and any(p != bl_pitch for p in pitneut):
        file, line = servo["PitNeut_at"]
        raise DeckError(file, line, f"PitNeut(1..3) = ElastoDyn's BlPitch = {bl_pitch!r} deg (with PCMode = 0 "
                        "ServoDyn holds the pitch at PitNeut)", f"PitNeut = {pitneut} deg",
                        f"BlPitch is read from {ed['path']}")


__all__ = ["Deck", "DeckCase", "read_deck", "to_float_or_default"]
