"""The ``fst_vt`` dictionary of an OpenFAST v5 deck, built from a kanewt spec and case.

``fst_vt`` is the nested dictionary (module -> variable -> value) that OpenFAST's own Python I/O package,
``openfast_io`` (``FAST_writer.InputWriter_OpenFAST``, ``FAST_reader.InputReader_OpenFAST``), writes and
reads; :mod:`harness.deck.writer` writes it. Every variable of every file is set here, from the spec and
the case where kanewt models it, otherwise to the value that switches the feature off, so that OpenFAST
runs exactly the model kanewt's case describes:

* glue code (FAST_Subs.f90): ``ModCoupling = 1`` (loose), ``InterpOrder = 1``, ``DT``, ``TMax``,
  ``DT_Out`` from the case; ElastoDyn, InflowWind and ServoDyn always on, AeroDyn when the case has aero;
* ElastoDyn: ``Method = 3`` (ABM4), the case's DOF flags and initial conditions, no pitch, teeter,
  platform, furling or yaw-friction DOFs;
* AeroDyn: quasi-steady BEM (``Wake_Mod = 1``, ``BEM_Mod = 1``), tip/hub loss, ``TanInd``, ``AIDrag``,
  ``TIDrag``, ``IndToler``, ``Skew_Mod`` and ``UseBlCm`` from the spec, Pitt/Peters redistribution, no
  skew momentum correction, no DBEMT, no unsteady aerodynamics (``UA_Mod = 0``, ``AoA34 = False``), no
  tower influence or drag, one polar table per airfoil (``AFTabMod = 1``) interpolated linearly;
* InflowWind: the case's ``[wind]``: steady power-law wind (``WindType = 1``) about the case's reference
  height (``Wind.reference_height``, the hub height by default), a uniform wind file (``WindType = 2``) or a
  TurbSim file (``WindType = 3``), or a :class:`WindFile` given explicitly; the wind-output point
  ``Wind1Vel*`` at (0, 0, reference height), for a TurbSim file the file's hub height;
* AeroDyn outputs: ``BlOutNd``/``TwOutNd`` from the case's ``[outputs]``; AeroDyn ignores its tower table
  without tower influence, drag or MHK (AeroDyn.f90, SetParameters: ``p%NumTwrNds = 0``) but checks
  ``TwOutNd <= NumTwrNds`` (ValidateInputData), so ``max(tower_nodes)`` nodes are written, evenly along the
  ElastoDyn tower, with zero diameter and coefficients (no tower aerodynamics);
* ServoDyn: ``VSContrl`` and ``PCMode`` from the case (simple VS law, none, or the Bladed-style DLL with the
  case's BLADED INTERFACE values, or a :class:`DllController` given explicitly), the yaw spring/damper about
  ``YawNeut`` (``YCMode = 0``), ``PitNeut = BlPitch`` because with ``PCMode = 0`` ServoDyn, not ElastoDyn,
  holds the pitch (ServoDyn.f90, Pitch_CalcOutput).

Times at which a disabled manoeuvre would start (``TPitManS``, ``TYawManS``, ``THSSBrDp``, ...) are set
beyond ``TMax``.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

from harness.spec.cases import Case
from harness.spec.model import TurbineSpec

#: InflowWind reference height of kanewt's power-law shear (m); see harness.physics.aero.from_spec.steady_wind.
REF_HEIGHT = 90.0
#: A time never reached by a run of ``tmax`` seconds (s).
NEVER = 9999.9
DEFAULT = '"default"'
UNUSED = "unused"


def never(tmax: float) -> float:
    """A time after the end of a run of ``tmax`` s (OpenFAST's conventional 9999.9 s when that is later)."""
    return max(NEVER, 10.0 * tmax)


@dataclass(frozen=True)
class WindFile:
    """An InflowWind wind file used instead of the case's steady wind.

    ``kind`` "uniform" is ``WindType = 2`` (``FileName_Uni``, ``RefHt_Uni``, ``RefLength``; IfW_UniformWind),
    "turbsim" is ``WindType = 3`` (``FileName_BTS``, a TurbSim full-field binary file). The path is written
    absolute. ``ref_length`` defaults to the rotor diameter.
    """

    kind: Literal["uniform", "turbsim"]
    path: Path
    ref_height: float = REF_HEIGHT
    ref_length: float | None = None


def wind_file_of(spec: TurbineSpec, case: Case) -> WindFile | None:
    """The case's wind file (None for steady wind)."""
    w = case.wind
    if w.type == "steady" or w.path is None:
        return None
    ref = w.reference_height(spec)
    return WindFile(w.type, w.path, REF_HEIGHT if ref is None else ref, w.ref_length)  # type: ignore[arg-type]


@dataclass(frozen=True)
class DllController:
    """A Bladed-style controller library (ServoDyn ``PCMode = VSContrl = 5``, e.g. ROSCO's ``libdiscon.so``).

    ``library`` and ``infile`` are written absolute; ``individual_pitch`` is ServoDyn's ``Ptch_Cntrl``.
    """

    library: Path
    infile: Path
    proc_name: str = "DISCON"
    individual_pitch: bool = False
    dll_dt: float | None = None
    ramp: bool = False
    bp_cutoff: float = NEVER
    nac_yaw_north: float = 0.0


def dll_of(case: Case) -> DllController | None:
    """The case's Bladed-style controller (None unless ``VSContrl = 5`` or ``PCMode = 5``); ``"rosco"`` is the
    library of the installed ``rosco`` package (:func:`harness.physics.controller.rosco.find_rosco`)."""
    c = case.control
    if not c.uses_dll or c.dll_input is None:
        return None
    if c.dll_path is None:
        from harness.physics.controller.rosco import find_rosco

        library = find_rosco().library
    else:
        library = c.dll_path
    return DllController(library, c.dll_input, c.dll_proc, c.individual_pitch, c.dll_dt, c.dll_ramp, c.bp_cutoff,
                         c.nac_yaw_north)


def _f(x: Any) -> float:
    return float(x)


def main_input(spec: TurbineSpec, case: Case) -> dict[str, Any]:
    """The ``.fst`` variables (OpenFAST glue code, FAST_Subs.f90 FAST_ReadPrimaryFile)."""
    s = case.sim
    v: dict[str, Any] = {
        "Echo": False, "AbortLevel": "FATAL", "TMax": _f(s.tmax), "DT": _f(s.dt), "ModCoupling": 1,
        "InterpOrder": 1, "NumCrctn": 0, "RhoInf": 1.0, "ConvTol": 1e-4, "MaxConvIter": 6, "DT_UJac": 99999,
        "UJacSclFact": 1e6, "NRotors": 1, "CompElast": 1, "CompInflow": 1, "CompAero": 2 if case.aero_enabled else 0,
        "CompServo": 1, "CompSeaSt": 0, "CompHydro": 0, "CompSub": 0, "CompMooring": 0, "CompIce": 0,
        "CompSoil": 0, "MHK": 0, "MirrorRotor": [False],
        "Gravity": _f(case.gravity), "AirDens": _f(spec.environment.AirDens), "WtrDens": 0.0, "KinVisc": 1.464e-05,
        "SpdSound": 335.0, "Patm": 103500.0, "Pvap": 1700.0, "WtrDpth": 0.0, "MSL2SWL": 0.0,
        "SumPrint": False, "SttsTime": max(_f(s.dt), round(_f(s.tmax) / 20.0, 6)), "ChkptTime": never(s.tmax),
        "DT_Out": _f(s.dt_out), "TStart": 0.0, "OutFileFmt": 1, "TabDelim": True, "OutFmt": "ES15.7E2",
        "Linearize": False, "CalcSteady": False, "TrimCase": 3, "TrimTol": 0.001, "TrimGain": 0.01,
        "Twr_Kdmp": 0.0, "Bld_Kdmp": 0.0, "NLinTimes": 1, "LinTimes": [0.0], "LinInputs": 1, "LinOutputs": 1,
        "LinOutJac": False, "LinOutMod": False, "WrVTK": 0, "VTK_type": 2, "VTK_fields": False, "VTK_fps": 15,
    }
    for name in ("BDBldFile(1)", "BDBldFile(2)", "BDBldFile(3)", "SeaStFile", "HydroFile", "SubFile",
                 "MooringFile", "IceFile", "SoilFile"):
        v[name] = UNUSED
    return v


def elastodyn(spec: TurbineSpec, case: Case) -> dict[str, Any]:
    """The ElastoDyn primary-file variables (ElastoDyn_IO.f90, ReadPrimaryFile)."""
    r, n, ms, dt, ini = spec.rotor, spec.nacelle, spec.masses, spec.drivetrain, case.initial
    v: dict[str, Any] = {"Echo": False, "Method": 3, "DT": _f(case.sim.dt)}
    v.update({k: bool(case.dofs[k]) for k in ("FlapDOF1", "FlapDOF2", "EdgeDOF", "DrTrDOF", "GenDOF", "YawDOF",
                                               "TwFADOF1", "TwFADOF2", "TwSSDOF1", "TwSSDOF2")})
    v.update(dict.fromkeys(("PitchDOF", "TeetDOF", "PtfmSgDOF", "PtfmSwDOF", "PtfmHvDOF", "PtfmRDOF", "PtfmPDOF",
                            "PtfmYDOF"), False))
    v.update({"OoPDefl": _f(ini.OoPDefl), "IPDefl": _f(ini.IPDefl), "TeetDefl": 0.0, "Azimuth": _f(ini.Azimuth),
              "RotSpeed": _f(ini.RotSpeed), "NacYaw": _f(ini.NacYaw), "TTDspFA": _f(ini.TTDspFA),
              "TTDspSS": _f(ini.TTDspSS)})
    for k in (1, 2, 3):
        v[f"BlPitch{k}"] = _f(ini.BlPitch)
        v[f"PreCone({k})"] = _f(r.PreCone[k - 1])
        v[f"TipMass({k})"] = _f(ms.TipMass[k - 1])
        v[f"PBrIner({k})"] = 0.0
        v[f"BlPIner({k})"] = 0.0
    v.update(dict.fromkeys(("PtfmSurge", "PtfmSway", "PtfmHeave", "PtfmRoll", "PtfmPitch", "PtfmYaw", "PtfmCMxt",
                            "PtfmCMyt", "PtfmCMzt", "PtfmRefxt", "PtfmRefyt", "PtfmRefzt", "HubIner_Teeter",
                            "PtfmMass", "PtfmRIner", "PtfmPIner", "PtfmYIner", "PtfmXYIner", "PtfmYZIner",
                            "PtfmXZIner"), 0.0))
    v["NumBl"] = int(r.NumBl)
    v.update({k: _f(getattr(r, k)) for k in ("TipRad", "HubRad", "HubCM", "UndSling", "Delta3", "AzimB1Up")})
    v.update({k: _f(getattr(n, k)) for k in ("OverHang", "ShftGagL", "ShftTilt", "NacCMxn", "NacCMyn", "NacCMzn",
                                             "NcIMUxn", "NcIMUyn", "NcIMUzn", "Twr2Shft")})
    v.update({"TowerHt": _f(spec.tower.TowerHt), "TowerBsHt": _f(spec.tower.TowerBsHt)})
    v.update({k: _f(getattr(ms, k)) for k in ("HubMass", "HubIner", "GenIner", "NacMass", "NacYIner", "YawBrMass")})
    v["BldNodes"] = int(spec.blade.BldNodes)
    v.update({"TeetMod": 0, "TeetDmpP": 0.0, "TeetDmp": 0.0, "TeetCDmp": 0.0, "TeetSStP": 0.0, "TeetHStP": 0.0,
              "TeetSSSp": 0.0, "TeetHSSp": 0.0, "YawFrctMod": 0, "M_CSmax": 0.0, "M_FCSmax": 0.0, "M_MCSmax": 0.0,
              "M_CD": 0.0, "M_FCD": 0.0, "M_MCD": 0.0, "sig_v": 0.0, "sig_v2": 0.0, "OmgCut": 0.0})
    v.update({k: _f(getattr(dt, k)) for k in ("GBoxEff", "GBRatio", "DTTorSpr", "DTTorDmp")})
    v.update({"Furling": False, "FurlFile": UNUSED, "TwrNodes": int(spec.tower.TwrNodes)})
    # Outputs (the channels are set in fst_vt["outlist"]); TwrGagNd/BldGagNd as a list so that openfast_io
    # writes "0" (with NTwGages = NBlGages = 0 ElastoDyn reads no entry of them).
    v.update({"SumPrint": False, "OutFile": 1, "TabDelim": True, "OutFmt": "ES10.3E2", "TStart": 0.0, "DecFact": 1,
              "NTwGages": 0, "TwrGagNd": [0], "NBlGages": 0, "BldGagNd": [0], "BldNd_BladesOut": 0,
              "BldNd_BlOutNd": '"All"'})
    return v


def elastodyn_blade(spec: TurbineSpec) -> dict[str, Any]:
    """The ElastoDyn blade-file variables (ElastoDyn_IO.f90, ReadBladeFile), before adjustment factors."""
    b = spec.blade
    v: dict[str, Any] = {"NBlInpSt": int(len(b.BlFract)), "BldFlDmp1": _f(b.BldFlDmp[0]),
                         "BldFlDmp2": _f(b.BldFlDmp[1]), "BldEdDmp1": _f(b.BldEdDmp[0]),
                         "FlStTunr1": _f(b.FlStTunr[0]), "FlStTunr2": _f(b.FlStTunr[1]),
                         "AdjBlMs": _f(b.AdjBlMs), "AdjFlSt": _f(b.AdjFlSt), "AdjEdSt": _f(b.AdjEdSt)}
    for k in ("BlFract", "PitchAxis", "StrcTwst", "BMassDen", "FlpStff", "EdgStff", "BldFl1Sh", "BldFl2Sh",
              "BldEdgSh"):
        v[k] = [float(x) for x in getattr(b, k)]
    return v


def elastodyn_tower(spec: TurbineSpec) -> dict[str, Any]:
    """The ElastoDyn tower-file variables (ElastoDyn_IO.f90, ReadTowerFile), before adjustment factors."""
    t = spec.tower
    v: dict[str, Any] = {"NTwInpSt": int(len(t.HtFract))}
    for k in (1, 2):
        v[f"TwrFADmp{k}"] = _f(t.TwrFADmp[k - 1])
        v[f"TwrSSDmp{k}"] = _f(t.TwrSSDmp[k - 1])
        v[f"FAStTunr{k}"] = _f(t.FAStTunr[k - 1])
        v[f"SSStTunr{k}"] = _f(t.SSStTunr[k - 1])
    v.update({k: _f(getattr(t, k)) for k in ("AdjTwMa", "AdjFASt", "AdjSSSt")})
    for k in ("HtFract", "TMassDen", "TwFAStif", "TwSSStif", "TwFAM1Sh", "TwFAM2Sh", "TwSSM1Sh", "TwSSM2Sh"):
        v[k] = [float(x) for x in getattr(t, k)]
    return v


def _wind_point_height(spec: TurbineSpec, case: Case, wind_file: WindFile | None) -> float:
    """Height (m) of the ``Wind1Vel*`` output point: the reference height, a TurbSim file's hub height."""
    if wind_file is None:
        return float(case.wind.reference_height(spec) or REF_HEIGHT)
    if wind_file.kind == "uniform":
        return float(wind_file.ref_height)
    from harness.physics.inflow.turbsim import read_turbsim

    return float(read_turbsim(wind_file.path).hub_height)


def inflowwind(spec: TurbineSpec, case: Case, wind_file: WindFile | None = None) -> dict[str, Any]:
    """The InflowWind variables (InflowWind_Subs.f90, InflowWind_ParseInputFileInfo)."""
    w = case.wind
    steady_ref = w.reference_height(spec) if w.type == "steady" else None
    steady_ref = REF_HEIGHT if steady_ref is None else steady_ref
    wind_type = {None: 1, "uniform": 2, "turbsim": 3}[None if wind_file is None else wind_file.kind]
    uni = wind_file if wind_file is not None and wind_file.kind == "uniform" else None
    bts = wind_file if wind_file is not None and wind_file.kind == "turbsim" else None
    diameter = 2.0 * _f(spec.rotor.TipRad)
    v: dict[str, Any] = {
        "Echo": False, "WindType": wind_type, "PropagationDir": _f(w.direction_deg), "VFlowAng": 0.0,
        "VelInterpCubic": False, "NWindVel": 1, "WindVxiList": [0.0], "WindVyiList": [0.0],
        "WindVziList": [_wind_point_height(spec, case, wind_file)], "HWindSpeed": _f(w.speed or 0.0),
        "RefHt": _f(steady_ref), "PLExp": _f(w.shear_exp),
        "FileName_Uni": os.path.abspath(uni.path) if uni else UNUSED,
        "RefHt_Uni": _f(uni.ref_height) if uni else REF_HEIGHT,
        "RefLength": _f(uni.ref_length) if uni and uni.ref_length is not None else diameter,
        "FileName_BTS": os.path.abspath(bts.path) if bts else UNUSED,
        "FileNameRoot": UNUSED, "TowerFile": False, "SumPrint": False,
    }
    # HAWC-format (WindType 5) and lidar lines: required by the file format, read but unused for WindType 1-3
    # and SensorType 0 (InflowWind_IO.f90); the values of OpenFAST's NREL 5MW regression decks.
    v.update({"FileName_u": UNUSED, "FileName_v": UNUSED, "FileName_w": UNUSED, "nx": 64, "ny": 32, "nz": 32,
              "dx": 16.0, "dy": 3.0, "dz": 3.0, "RefHt_Hawc": REF_HEIGHT, "ScaleMethod": 0, "SFx": 1.0, "SFy": 1.0,
              "SFz": 1.0, "SigmaFx": 12.0, "SigmaFy": 8.0, "SigmaFz": 2.0, "URef": 5.0, "WindProfile": 2,
              "PLExp_Hawc": 0.2, "Z0": 0.03, "XOffset": 0.0})
    v.update({"SensorType": 0, "NumPulseGate": 0, "PulseSpacing": 30.0, "NumBeam": 0, "FocalDistanceX": [-200.0],
              "FocalDistanceY": [0.0], "FocalDistanceZ": [0.0], "RotorApexOffsetPos": [0.0, 0.0, 0.0],
              "URefLid": 17.0, "MeasurementInterval": 0.25, "LidRadialVel": False, "ConsiderHubMotion": 1})
    return v


def aerodyn(spec: TurbineSpec, blade_out_nodes: tuple[int, ...],
            tower_out_nodes: tuple[int, ...] = ()) -> dict[str, Any]:
    """The AeroDyn primary-file variables (AeroDyn_IO.f90, ReadPrimaryFile).

    ``af_data`` holds one single-table airfoil per spec airfoil, in openfast_io's layout; the airfoil files
    are named after the airfoils (see :mod:`harness.deck.writer`).
    """
    a = spec.aero
    v: dict[str, Any] = {
        "Echo": False, "DTAero": DEFAULT, "Wake_Mod": 1, "TwrPotent": 0, "TwrShadow": 0, "TwrAero": False,
        "CavitCheck": False, "NacelleDrag": False, "CompAA": False, "AA_InputFile": UNUSED,
        "AirDens": _f(spec.environment.AirDens), "KinVisc": DEFAULT, "SpdSound": DEFAULT, "Patm": DEFAULT,
        "Pvap": DEFAULT, "BEM_Mod": 1, "Skew_Mod": int(a.Skew_Mod), "SkewMomCorr": False, "SkewRedistr_Mod": 1,
        "SkewRedistrFactor": DEFAULT, "TipLoss": bool(a.TipLoss), "HubLoss": bool(a.HubLoss),
        "TanInd": bool(a.TanInd), "AIDrag": bool(a.AIDrag), "TIDrag": bool(a.TIDrag), "IndToler": _f(a.IndToler),
        "MaxIter": 100, "SectAvg": False, "SectAvgWeighting": 1, "SectAvgNPoints": 5, "SectAvgPsiBwd": -60,
        "SectAvgPsiFwd": 60, "DBEMT_Mod": 0, "tau1_const": 20.0, "AoA34": False, "UA_Mod": 0, "FLookup": True,
        "IntegrationMethod": 3, "UAStartRad": 0.0, "UAEndRad": 1.0, "AFTabMod": 1, "InCol_Alfa": 1,
        "InCol_Cl": 2, "InCol_Cd": 3, "InCol_Cm": 4, "InCol_Cpmin": 0, "UseBlCm": bool(a.UseBlCm),
        "VolHub": 0.0, "HubCenBx": 0.0, "VolNac": 0.0, "NacCenB": [0.0, 0.0, 0.0], "NacArea": [0.0, 0.0, 0.0],
        "NacCd": [0.0, 0.0, 0.0], "NacDragAC": [0.0, 0.0, 0.0], "TFinAero": False, "TFinFile": UNUSED,
        **_tower_nodes(spec, tower_out_nodes), "SumPrint": False, "NBlOuts": len(blade_out_nodes),
        "BlOutNd": [str(int(k)) for k in blade_out_nodes] or ["0"], "NTwOuts": len(tower_out_nodes),
        "TwOutNd": [int(k) for k in tower_out_nodes] or [0], "BldNd_BladesOut": 0, "BldNd_BlOutNd": '"All"',
    }
    v["af_data"] = [[_airfoil_table(af)] for af in spec.airfoils]
    return v


def _tower_nodes(spec: TurbineSpec, tower_out_nodes: tuple[int, ...]) -> dict[str, Any]:
    """AeroDyn's tower table: none, or ``max(tower_out_nodes)`` (at least 2) nodes evenly from the tower base to
    the tower top with zero diameter and coefficients (read and validated, not used: see the module docstring)."""
    n = max(max(tower_out_nodes, default=0), 2) if tower_out_nodes else 0
    base, top = _f(spec.tower.TowerBsHt), _f(spec.tower.TowerHt)
    elev = [base + (top - base) * k / (n - 1) for k in range(n)] if n else []
    return {"NumTwrNds": n, "TwrElev": elev, **{k: [0.0] * n for k in ("TwrDiam", "TwrCd", "TwrTI", "TwrCb", "TwrCp",
                                                                         "TwrCa")}}


def _airfoil_table(af: Any) -> dict[str, Any]:
    """One AirfoilInfo table; ``Re`` is not used with ``AFTabMod = 1`` (AirfoilInfo.f90, AFI_ComputeAirfoilCoefs)."""
    n = len(af.alpha)
    return {"name": af.name, "InterpOrd": 1, "NonDimArea": 1.0, "NumCoords": "0", "BL_file": UNUSED,
            "NumTabs": 1, "Re": 1.0e6, "UserProp": 0.0, "InclUAdata": False, "NumAlf": n,
            "Alpha": [float(x) for x in af.alpha], "Cl": [float(x) for x in af.cl], "Cd": [float(x) for x in af.cd],
            "Cm": [float(x) for x in af.cm], "Cpmin": [0.0] * n}


def aerodyn_blade(spec: TurbineSpec) -> dict[str, Any]:
    """The AeroDyn blade-file variables (AeroDyn_IO.f90, ReadBladeInputs); the optional MHK and thickness
    columns are zero, which is AeroDyn's value when they are absent."""
    ab = spec.aero_blade
    n = len(ab.BlSpn)
    v: dict[str, Any] = {"NumBlNds": n, "BlAFID": [int(round(float(k))) for k in ab.BlAFID]}
    for k in ("BlSpn", "BlCrvAC", "BlSwpAC", "BlCrvAng", "BlTwist", "BlChord"):
        v[k] = [float(x) for x in getattr(ab, k)]
    for k in ("t_c", "BlCb", "BlCenBn", "BlCenBt", "BlCpn", "BlCpt", "BlCan", "BlCat", "BlCam"):
        v[k] = [0.0] * n
    return v


def servodyn(spec: TurbineSpec, case: Case, dll: DllController | None = None) -> dict[str, Any]:
    """The ServoDyn variables (ServoDyn_IO.f90, ParsePrimaryFileInfo).

    With ``VSContrl = 0`` kanewt means "no generator torque"; ServoDyn's VSContrl = 0 is an induction
    generator whose rated torque must be positive (ServoDyn.f90, ValidatePrimaryData), so the generator is
    kept off line instead: ``TimGenOn`` beyond ``TMax`` (Torque_UpdateStates, GenTiStr = True).
    """
    g, y, ini = spec.generator, spec.yaw, case.initial
    off = never(case.sim.tmax)
    ctl = case.control
    v: dict[str, Any] = {"Echo": False, "DT": DEFAULT, "PCMode": int(ctl.PCMode), "TPCOn": 0.0}
    # Override manoeuvres never start (TPitManS, TYawManS after TMax); their rates must still be non-zero
    # (ServoDyn.f90, ValidatePrimaryData).
    for k in (1, 2, 3):
        v.update({f"PitNeut({k})": _f(ini.BlPitch), f"PitSpr({k})": 0.0, f"PitDamp({k})": 0.0,
                  f"TPitManS({k})": off, f"PitManRat({k})": 8.0, f"BlPitchF({k})": _f(ini.BlPitch)})
    v.update({"VSContrl": int(case.vscontrl), "GenModel": 1, "GenEff": _f(g.GenEff), "GenTiStr": True,
              "GenTiStp": True, "SpdGenOn": NEVER, "TimGenOn": _f(g.TimGenOn) if case.vscontrl in (1, 5) else off,
              "TimGenOf": off, "VS_RtGnSp": _f(g.VS_RtGnSp), "VS_RtTq": _f(g.VS_RtTq), "VS_Rgn2K": _f(g.VS_Rgn2K),
              "VS_SlPc": _f(g.VS_SlPc)})
    # Induction-generator (VSContrl = 0) constants: validated (positive, pull-out ratio >= 1) but unused while
    # the generator is off line; OpenFAST's conventional 9999.9 (9998 poles for the Thevenin model).
    v.update(dict.fromkeys(("SIG_SlPc", "SIG_SySp", "SIG_RtTq", "SIG_PORt", "TEC_Freq", "TEC_SRes", "TEC_RRes",
                            "TEC_VLL", "TEC_SLR", "TEC_RLR", "TEC_MR"), NEVER))
    v["TEC_NPol"] = 9998
    v.update({"HSSBrMode": 0, "THSSBrDp": off, "HSSBrDT": 0.0, "HSSBrTqF": 0.0, "YCMode": 0, "TYCOn": off,
              "YawNeut": _f(y.YawNeut), "YawSpr": _f(y.YawSpr), "YawDamp": _f(y.YawDamp), "TYawManS": off,
              "YawManRat": 0.3, "NacYawF": _f(y.YawNeut), "AfCmode": 0, "AfC_Mean": 0.0, "AfC_Amp": 0.0,
              "AfC_Phase": 0.0, "CCmode": 0})
    for kind in ("B", "N", "T", "S"):
        v[f"Num{kind}StC"] = 0
        v[f"{kind}StCfiles"] = [UNUSED]
    v.update({"DLL_FileName": UNUSED, "DLL_InFile": UNUSED, "DLL_ProcName": "DISCON", "DLL_DT": DEFAULT,
              "DLL_Ramp": False, "BPCutoff": NEVER, "NacYaw_North": 0.0, "Ptch_Cntrl": 0})
    v.update(dict.fromkeys(("Ptch_SetPnt", "Ptch_Min", "Ptch_Max", "PtchRate_Min", "PtchRate_Max", "Gain_OM",
                            "GenSpd_MinOM", "GenSpd_MaxOM", "GenSpd_Dem", "GenTrq_Dem", "GenPwr_Dem"), 0.0))
    v.update({"DLL_NumTrq": 0, "GenSpd_TLU": [], "GenTrq_TLU": [], "SumPrint": False, "OutFile": 1,
              "TabDelim": True, "OutFmt": "ES10.3E2", "TStart": 0.0})
    if dll is not None:
        v.update({"PCMode": 5, "VSContrl": 5, "TimGenOn": _f(g.TimGenOn)})
    dll = dll or dll_of(case)
    if dll is not None:
        v.update({"DLL_FileName": str(Path(dll.library).absolute()), "DLL_InFile": str(Path(dll.infile).absolute()),
                  "DLL_ProcName": dll.proc_name, "DLL_DT": DEFAULT if dll.dll_dt is None else _f(dll.dll_dt),
                  "DLL_Ramp": bool(dll.ramp), "BPCutoff": _f(dll.bp_cutoff), "NacYaw_North": _f(dll.nac_yaw_north),
                  "Ptch_Cntrl": 1 if dll.individual_pitch else 0})
    return v


def fst_vt(spec: TurbineSpec, case: Case, *, blade_out_nodes: tuple[int, ...], wind_file: WindFile | None = None,
           dll: DllController | None = None) -> dict[str, Any]:
    """The complete ``fst_vt`` of the deck (without ``outlist``, which :mod:`harness.deck.writer` adds); the
    case's wind file and controller unless ``wind_file``/``dll`` are given."""
    wind_file = wind_file or wind_file_of(spec, case)
    return {
        "Fst": main_input(spec, case), "ElastoDyn": elastodyn(spec, case), "ElastoDynBlade": elastodyn_blade(spec),
        "ElastoDynTower": elastodyn_tower(spec), "InflowWind": inflowwind(spec, case, wind_file),
        "AeroDyn": aerodyn(spec, blade_out_nodes, case.outputs.tower_nodes), "AeroDynBlade": aerodyn_blade(spec),
        "ServoDyn": servodyn(spec, case, dll), "BeamDyn": {}, "BStC": [], "NStC": [], "TStC": [], "SStC": [],
    }
