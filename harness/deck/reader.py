"""Reader for an OpenFAST v5 input deck: ``.fst`` plus the ElastoDyn, blade, tower, AeroDyn, AeroDyn blade,
airfoil, InflowWind and ServoDyn files it names.

It returns a :class:`~harness.spec.model.TurbineSpec` (the turbine) and a :class:`DeckCase` (what the deck
says about the simulation: DOF flags, initial conditions, wind, control, time step), which
:mod:`harness.spec.cases` turns into a kanewt case. Every variable is read in the order of the current input
format and its name is checked (see :mod:`harness.deck.lines`), so a file in another format version, a
missing line or a typo fails with the file, the line and the variable expected.

Only what the 16-DOF model uses is kept; the rest is read (names checked) and discarded. Unsupported
features that would change the physics (platform DOFs, teeter, furling, pitch DOF, yaw friction, tower
influence, unsteady aerodynamics, dynamic wake, non-steady wind, pitch control) are rejected with a
message naming the variable.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from harness.deck.lines import DeckFile, to_float, to_float_or_default, to_int, tokens, unquote
from harness.errors import DeckError, MissingDeckFile
from harness.spec import model as m
from harness.spec.dofs import DOF_FLAGS

ED_DOF_FLAGS = ("FlapDOF1", "FlapDOF2", "EdgeDOF", "PitchDOF", "TeetDOF", "DrTrDOF", "GenDOF", "YawDOF",
                "TwFADOF1", "TwFADOF2", "TwSSDOF1", "TwSSDOF2", "PtfmSgDOF", "PtfmSwDOF", "PtfmHvDOF",
                "PtfmRDOF", "PtfmPDOF", "PtfmYDOF")


@dataclass
class DeckCase:
    """Simulation settings found in the deck, in kanewt case-file terms (see :mod:`harness.spec.cases`)."""

    title: str
    dofs: dict[str, bool]
    initial: dict[str, float]
    wind: dict[str, float]
    aero_enabled: bool
    vscontrl: int
    tmax: float
    dt: float
    dt_out: float
    gravity: float
    sources: dict[str, str] = field(default_factory=dict)


@dataclass
class Deck:
    spec: m.TurbineSpec
    case: DeckCase
    fst: Path


def _resolve(base: DeckFile, name: str, what: str, var: str, line: int | None = None) -> Path:
    """The file ``name`` given by variable ``var`` of ``base`` (relative to ``base``'s folder); it must exist.

    The error names ``base``, the line of ``var`` (or ``line``) and the missing path.
    """
    path = Path(name)
    if not path.is_absolute():
        path = base.path.parent / path
    if not path.is_file():
        raise MissingDeckFile(base.name, base.line(var) if line is None else line,
                              f"{what} named by '{var}' to exist", f"no file {path}")
    return path


def read_deck(fst_path: str | Path) -> Deck:
    """Read an OpenFAST ``.fst`` and every file it names that kanewt needs."""
    fst = DeckFile(Path(fst_path), what="OpenFAST .fst file")
    f = _read_fst(fst)
    comp = f["comp"]
    ed = _read_elastodyn(_resolve(fst, f["EDFile"], "the ElastoDyn file", "EDFile"))
    blade = _read_blade(ed["BldFile"], ed["BldNodes"])
    tower = _read_tower(ed["TwrFile"], ed)

    wind = {"speed": 0.0, "shear_exp": 0.0, "direction_deg": 0.0}
    if comp["CompInflow"] == 1:
        wind = _read_inflow(_resolve(fst, f["InflowFile"], "the InflowWind file", "InflowFile"))
    # The turbine's aerodynamic description is part of the spec even when this run has aero off,
    # so the AeroDyn file must exist whatever CompAero says.
    ad_path = _resolve(fst, f["AeroFile"], "the AeroDyn file", "AeroFile")
    aero = _read_aerodyn(ad_path)
    servo = _read_servodyn(_resolve(fst, f["ServoFile"], "the ServoDyn file", "ServoFile"))
    _check_held_pitch(servo, ed, comp["CompServo"])
    vscontrl = servo["VSContrl"] if comp["CompServo"] == 1 else 0
    if comp["CompServo"] != 1:
        # OpenFAST without ServoDyn: no yaw spring and no generator torque.
        servo["YawSpr"] = 0.0
        servo["YawDamp"] = 0.0
    spec = _turbine_spec(ed, servo, blade, tower, aero, f["Gravity"], f["AirDens"])
    dofs = {k: ed["dofs"][k] for k in DOF_FLAGS}
    case = DeckCase(
        title=fst.title, dofs=dofs, initial=ed["initial"], wind=wind, aero_enabled=comp["CompAero"] == 2,
        vscontrl=vscontrl, tmax=f["TMax"], dt=f["DT"] if ed["DT"] is None else ed["DT"], dt_out=f["DT_Out"],
        gravity=f["Gravity"],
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
             "UJacSclFact", "NRotors")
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
    f["DT_Out"] = fst.real("DT_Out")
    return f


def _turbine_spec(ed: dict[str, Any], servo: dict[str, Any], blade: m.Blade, tower: m.Tower,
                  aero: tuple[Any, ...], gravity: float, air_dens: float) -> m.TurbineSpec:
    """The turbine from the ElastoDyn, ServoDyn and AeroDyn values (AeroDyn's AirDens wins if it sets one)."""
    aero_blade, airfoils, aero_opts, ad_air = aero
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
    bld_paths = [_resolve(d, b, "the blade file", f"BldFile({k + 1})") for k, b in enumerate(bld_names)]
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
    ed["TwrFile"] = _resolve(d, d.string("TwrFile"), "the tower file", "TwrFile")
    return ed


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
    if d.pos < len(d.lines) and "TwCMass" in " ".join(d.lines[d.pos:]):
        raise d.error(d.pos + 1, "no tower concentrated masses (NTwCMass section unsupported)", "TwCMass")
    return m.TowerStructure(TowerHt=ed["TowerHt"], TowerBsHt=ed["TowerBsHt"], TwrNodes=ed["TwrNodes"],
                            TwrFADmp=tuple(fa), TwrSSDmp=tuple(ss), FAStTunr=tuple(fat), SSStTunr=tuple(sst),
                            **adj, **tab, **modes)


def _read_inflow(path: Path) -> dict[str, float]:
    d = DeckFile(path, what="InflowWind file")
    d.skip("Echo")
    wt = d.integer("WindType")
    if wt != 1:
        raise d.error(d.pos, "WindType = 1 (steady wind)", str(wt))
    direction = d.real("PropagationDir")
    d.require("VFlowAng", to_float, 0.0, "VFlowAng = 0")
    d.skip("VelInterpCubic")
    nvel = d.integer("NWindVel")
    d.values("WindVxiList", nvel, to_float)
    d.values("WindVyiList", nvel, to_float)
    d.values("WindVziList", nvel, to_float)
    speed = d.real("HWindSpeed")
    ref = d.real("RefHt")
    shear = d.real("PLexp")
    if abs(ref - 90.0) > 1e-9 and shear != 0.0:
        raise d.error(d.pos, "RefHt = 90 m (kanewt's shear law is about 90 m)", str(ref))
    return {"speed": speed, "shear_exp": shear, "direction_deg": direction}


def _read_aerodyn(path: Path) -> tuple[m.AeroBlade, list[m.Airfoil], m.AeroOptions, float | None]:
    d = DeckFile(path, what="AeroDyn file")
    d.skip("Echo", "DTAero")
    d.require("Wake_Mod", to_int, 1, "Wake_Mod = 1 (quasi-steady BEM)")
    for n in ("TwrPotent", "TwrShadow"):
        d.require(n, to_int, 0, f"{n} = 0 (no tower influence)")
    for n in ("TwrAero", "CavitCheck", "NacelleDrag", "CompAA"):
        if d.logical(n):
            raise d.error(d.pos, f"{n} = False", "True")
    d.skip("AA_InputFile")
    air = d.real_or_default("AirDens")
    d.skip("KinVisc", "SpdSound", "Patm", "Pvap")
    d.require("BEM_Mod", to_int, 1, "BEM_Mod = 1 (legacy blade-element frame)")
    skew = d.integer("Skew_Mod")
    if d.logical("SkewMomCorr"):
        raise d.error(d.pos, "SkewMomCorr = False", "True")
    redistr = d.value("SkewRedistr_Mod", lambda t: 1 if unquote(t).lower() == "default" else to_int(t))
    if skew == 1 and redistr != 1:
        raise d.error(d.pos, "SkewRedistr_Mod = 1 (Pitt/Peters)", str(redistr))
    d.skip("SkewRedistrFactor")
    opts = {n: d.logical(n) for n in ("TipLoss", "HubLoss", "TanInd", "AIDrag", "TIDrag")}
    tol = d.real_or_default("IndToler")
    d.skip("MaxIter")
    if d.logical("SectAvg"):
        raise d.error(d.pos, "SectAvg = False", "True")
    d.skip("SectAvgWeighting", "SectAvgNPoints", "SectAvgPsiBwd", "SectAvgPsiFwd")
    d.require("DBEMT_Mod", to_int, 0, "DBEMT_Mod = 0 (no dynamic wake)")
    d.skip("tau1_const", "OLAFInputFileName", "AoA34")
    d.require("UA_Mod", to_int, 0, "UA_Mod = 0 (no unsteady aerodynamics)")
    d.skip("FLookup", "IntegrationMethod", "UAStartRad", "UAEndRad")
    d.require("AFTabMod", to_int, 1, "AFTabMod = 1 (one table per airfoil)")
    incol = [d.integer(n) for n in ("InCol_Alfa", "InCol_Cl", "InCol_Cd", "InCol_Cm")]
    d.skip("InCol_Cpmin")
    naf = d.integer("NumAFfiles")
    if naf < 1:
        raise d.error(d.pos, "NumAFfiles >= 1", str(naf))
    first = d.string("AFNames")
    names: list[tuple[int | None, str]] = [(d.line("AFNames"), first)]
    for k in range(naf - 1):
        lineno, text = d.next_content(f"airfoil file name {k + 2} of {naf} (NumAFfiles)")
        toks = tokens(text)
        if not toks:
            raise d.error(lineno, "an airfoil file name", repr(text))
        names.append((lineno, unquote(toks[0])))
    airfoils = [_read_airfoil(_resolve(d, name, "the airfoil file", "AFNames", line), incol)
                for line, name in names]
    use_cm = d.logical("UseBlCm")
    bl_names = [d.string(f"ADBlFile({k})") for k in (1, 2, 3)]
    paths = [_resolve(d, b, "the AeroDyn blade file", f"ADBlFile({k + 1})") for k, b in enumerate(bl_names)]
    if len({p.read_text(errors="replace") for p in paths}) != 1:
        raise d.error(d.line("ADBlFile(3)"), "three identical AeroDyn blade files", ", ".join(bl_names))
    aero_blade = _read_ad_blade(paths[0], naf)
    options = m.AeroOptions(**opts, IndToler=5e-10 if tol is None else tol, Skew_Mod=skew, UseBlCm=use_cm)
    return aero_blade, airfoils, options, air


def _read_ad_blade(path: Path, naf: int) -> m.AeroBlade:
    d = DeckFile(path, what="AeroDyn blade file")
    n = d.integer("NumBlNds")
    if n < 2:
        raise d.error(d.pos, "NumBlNds >= 2", str(n))
    cols = ["BlSpn", "BlCrvAC", "BlSwpAC", "BlCrvAng", "BlTwist", "BlChord", "BlAFID"]
    tab = d.table(cols, n, "AeroDyn blade")
    ids = tab["BlAFID"]
    for j, k in enumerate(ids):
        if k != int(k) or not 1 <= k <= naf:
            line = d.pos - n + j + 1
            raise d.error(line, f"BlAFID in 1..{naf} (NumAFfiles)", repr(float(k)))
    return m.AeroBlade(**tab)


def _read_airfoil(path: Path, incol: list[int]) -> m.Airfoil:
    """AirfoilInfo v1.01 file with one table (AFTabMod = 1)."""
    d = DeckFile(path, header_lines=0, what="airfoil file")
    d.skip("InterpOrd", "NonDimArea")
    lineno, text = d.next_content("variable 'NumCoords'")
    if "numcoords" not in text.lower():
        raise d.error(lineno, "variable 'NumCoords'", repr(text.strip()))
    d.skip("BL_file")
    ntab = d.integer("NumTabs")
    if ntab != 1:
        raise d.error(d.pos, "NumTabs = 1", str(ntab))
    d.skip("Re", "UserProp")
    if d.logical("InclUAdata"):
        for n in ("alpha0", "alpha1", "alpha2", "eta_e", "C_nalpha", "T_f0", "T_V0", "T_p", "T_VL", "b1",
                  "b2", "b5", "A1", "A2", "A5", "S1", "S2", "S3", "S4", "Cn1", "Cn2", "St_sh", "Cd0", "Cm0",
                  "k0", "k1", "k2", "k3", "k1_hat", "x_cp_bar", "UACutout", "filtCutOff"):
            d.skip(n)
    nalf = d.integer("NumAlf")
    if nalf < 2:
        raise d.error(d.pos, "NumAlf >= 2", str(nalf))
    need = max(incol)
    rows = np.empty((nalf, 4))
    for r in range(nalf):
        lineno, text = d.next_content(f"row {r + 1} of {nalf} of the polar table")
        toks = tokens(text)
        if len(toks) < need:
            raise d.error(lineno, f"at least {need} columns in polar row {r + 1}", f"{len(toks)}: {text!r}")
        for c, col in enumerate(incol):
            if col == 0:
                rows[r, c] = 0.0
                continue
            try:
                rows[r, c] = to_float(toks[col - 1])
            except ValueError:
                raise d.error(lineno, f"a number in column {col} of polar row {r + 1}",
                              repr(toks[col - 1])) from None
    name = path.stem
    return m.Airfoil(name=name, alpha=rows[:, 0], cl=rows[:, 1], cd=rows[:, 2], cm=rows[:, 3])


def _read_servodyn(path: Path) -> dict[str, Any]:
    d = DeckFile(path, what="ServoDyn file")
    s: dict[str, Any] = {}
    d.skip("Echo", "DT")
    d.require("PCMode", to_int, 0, "PCMode = 0 (no pitch control)")
    d.skip("TPCOn")
    s["PitNeut"] = [d.real(f"PitNeut({k})") for k in (1, 2, 3)]
    s["PitNeut_at"] = (d.name, d.line("PitNeut(1)"))
    d.skip("PitSpr(1)", "PitSpr(2)", "PitSpr(3)", "PitDamp(1)", "PitDamp(2)", "PitDamp(3)", "TPitManS(1)",
           "TPitManS(2)", "TPitManS(3)", "PitManRat(1)", "PitManRat(2)", "PitManRat(3)", "BlPitchF(1)",
           "BlPitchF(2)", "BlPitchF(3)")
    s["VSContrl"] = d.integer("VSContrl")
    if s["VSContrl"] not in (0, 1):
        raise d.error(d.pos, "VSContrl = 0 or 1 (simple variable-speed control)", str(s["VSContrl"]))
    d.skip("GenModel")
    s["GenEff"] = d.real("GenEff")
    if not d.logical("GenTiStr"):
        raise d.error(d.pos, "GenTiStr = True (generator switched on at TimGenOn)", "False")
    d.skip("GenTiStp", "SpdGenOn")
    s["TimGenOn"] = d.real("TimGenOn")
    d.skip("TimGenOf")
    for n in ("VS_RtGnSp", "VS_RtTq", "VS_Rgn2K", "VS_SlPc"):
        s[n] = d.real(n)
    d.skip("SIG_SlPc", "SIG_SySp", "SIG_RtTq", "SIG_PORt", "TEC_Freq", "TEC_NPol", "TEC_SRes", "TEC_RRes",
           "TEC_VLL", "TEC_SLR", "TEC_RLR", "TEC_MR")
    d.require("HSSBrMode", to_int, 0, "HSSBrMode = 0 (no HSS brake)")
    d.skip("THSSBrDp", "HSSBrDT", "HSSBrTqF")
    d.require("YCMode", to_int, 0, "YCMode = 0 (no yaw control)")
    d.skip("TYCOn")
    s["YawNeut"] = d.real("YawNeut")
    s["YawSpr"] = d.real("YawSpr")
    s["YawDamp"] = d.real("YawDamp")
    return s


def _check_held_pitch(servo: dict[str, Any], ed: dict[str, Any], comp_servo: int) -> None:
    """Refuse a deck whose ServoDyn (``CompServo = 1``) would hold another pitch than ElastoDyn's ``BlPitch``.

    With ``PCMode = 0`` ServoDyn commands ``BlPitchCom = PitNeut`` at every step (ServoDyn.f90,
    Pitch_CalcOutput: "maintain initial pitch angles"), and ElastoDyn without ``PitchDOF`` takes that command
    as the blade pitch (ElastoDyn.f90, ED_CalcOutput ``y%BlPitch = u%BlPitchCom``); ``BlPitch`` only sets the
    pitch at t = 0. A kanewt case holds one pitch for the whole run, so the two must agree.
    """
    pitneut, bl_pitch = servo["PitNeut"], ed["initial"]["BlPitch"]
    if comp_servo == 1 and any(p != bl_pitch for p in pitneut):
        file, line = servo["PitNeut_at"]
        raise DeckError(file, line, f"PitNeut(1..3) = ElastoDyn's BlPitch = {bl_pitch!r} deg (with PCMode = 0 "
                        "ServoDyn holds the pitch at PitNeut)", f"PitNeut = {pitneut} deg",
                        f"BlPitch is read from {ed['path']}")


__all__ = ["Deck", "DeckCase", "read_deck", "to_float_or_default"]
