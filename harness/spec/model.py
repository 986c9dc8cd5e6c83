"""The turbine specification: one typed description of the turbine that every backend builds from.

Field names are the OpenFAST input names (ElastoDyn, ServoDyn, AeroDyn), units are SI and angles are
stored in degrees exactly as the OpenFAST input files give them; the conversion to radians happens once,
in :mod:`harness.physics.structure` and in the aerodynamics set-up.

Distributed properties are stored as the input files give them, *before* the adjustment factors
(AdjBlMs, AdjFlSt, ...), which ElastoDyn applies when it reads them (ElastoDyn_IO ReadBladeFile /
ReadTowerFile); :mod:`harness.physics.structure` applies them.

Only three identical blades are represented (one :class:`BladeStructure`), which is the NREL 5MW case and
what the 16-DOF model of the paper assumes.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np


def fld(unit: str, doc: str, **kw: Any) -> Any:
    """A dataclass field carrying its unit and description (used by the TOML writer and ``spec show``)."""
    return field(metadata={"unit": unit, "doc": doc}, **kw)


def arr(unit: str, doc: str) -> Any:
    return field(metadata={"unit": unit, "doc": doc, "array": True})


@dataclass
class Environment:
    Gravity: float = fld("m/s^2", "gravitational acceleration (.fst)")
    AirDens: float = fld("kg/m^3", "air density (.fst / AeroDyn)")


@dataclass
class Rotor:
    NumBl: int = fld("-", "number of blades (only 3 is supported)")
    TipRad: float = fld("m", "preconed blade-tip radius from the rotor apex")
    HubRad: float = fld("m", "preconed hub radius (blade root) from the rotor apex")
    PreCone: tuple[float, float, float] = fld("deg", "blade cone angles (negative: upwind)")
    HubCM: float = fld("m", "distance from rotor apex to hub mass centre along the shaft")
    UndSling: float = fld("m", "undersling length (teetering rotors only; must be 0)")
    Delta3: float = fld("deg", "delta-3 angle (teetering rotors only; must be 0)")
    AzimB1Up: float = fld("deg", "azimuth at which blade 1 points up")


@dataclass
class Nacelle:
    OverHang: float = fld("m", "distance from yaw axis to rotor apex along the shaft (negative: upwind)")
    ShftGagL: float = fld("m", "distance from rotor apex to shaft strain gauges")
    ShftTilt: float = fld("deg", "shaft tilt (negative: downwind end of the shaft points down)")
    NacCMxn: float = fld("m", "downwind distance from tower top to nacelle CM")
    NacCMyn: float = fld("m", "lateral distance from tower top to nacelle CM")
    NacCMzn: float = fld("m", "vertical distance from tower top to nacelle CM")
    NcIMUxn: float = fld("m", "downwind distance from tower top to nacelle IMU")
    NcIMUyn: float = fld("m", "lateral distance from tower top to nacelle IMU")
    NcIMUzn: float = fld("m", "vertical distance from tower top to nacelle IMU")
    Twr2Shft: float = fld("m", "vertical distance from tower top to shaft")


@dataclass
class Masses:
    TipMass: tuple[float, float, float] = fld("kg", "blade tip point masses")
    HubMass: float = fld("kg", "hub mass")
    HubIner: float = fld("kg m^2", "hub inertia about the shaft axis")
    GenIner: float = fld("kg m^2", "generator inertia about the HSS")
    NacMass: float = fld("kg", "nacelle mass")
    NacYIner: float = fld("kg m^2", "nacelle inertia about the yaw axis")
    YawBrMass: float = fld("kg", "yaw bearing mass")


@dataclass
class Drivetrain:
    GBoxEff: float = fld("%", "gearbox efficiency")
    GBRatio: float = fld("-", "gearbox ratio")
    DTTorSpr: float = fld("N m/rad", "drivetrain torsional spring (LSS equivalent)")
    DTTorDmp: float = fld("N m s/rad", "drivetrain torsional damper (LSS equivalent)")


@dataclass
class Yaw:
    YawNeut: float = fld("deg", "neutral yaw position (ServoDyn)")
    YawSpr: float = fld("N m/rad", "nacelle-yaw spring constant (ServoDyn)")
    YawDamp: float = fld("N m s/rad", "nacelle-yaw damping constant (ServoDyn)")


@dataclass
class Generator:
    GenEff: float = fld("%", "generator efficiency (ServoDyn)")
    TimGenOn: float = fld("s", "time the generator is switched on (ServoDyn, GenTiStr = True)")
    VS_RtGnSp: float = fld("rpm", "rated generator speed, simple VS control (HSS)")
    VS_RtTq: float = fld("N m", "rated generator torque, region 3 (HSS)")
    VS_Rgn2K: float = fld("N m/rpm^2", "region-2 torque constant (HSS)")
    VS_SlPc: float = fld("%", "rated generator slip in region 2 1/2")


@dataclass
class BladeStructure:
    BldNodes: int = fld("-", "number of blade analysis nodes (elements) in ElastoDyn")
    BldFlDmp: tuple[float, float] = fld("%", "flap modes 1, 2 structural damping (percent of critical)")
    BldEdDmp: tuple[float] = fld("%", "edge mode 1 structural damping (percent of critical)")
    FlStTunr: tuple[float, float] = fld("-", "flap modes 1, 2 stiffness tuners")
    AdjBlMs: float = fld("-", "factor on blade mass density")
    AdjFlSt: float = fld("-", "factor on flap stiffness")
    AdjEdSt: float = fld("-", "factor on edge stiffness")
    BlFract: np.ndarray = arr("-", "blade station, fraction of the flexible length from the root")
    PitchAxis: np.ndarray = arr("-", "pitch axis, fraction of chord from the leading edge (unused)")
    StrcTwst: np.ndarray = arr("deg", "structural twist")
    BMassDen: np.ndarray = arr("kg/m", "mass per unit length")
    FlpStff: np.ndarray = arr("N m^2", "flapwise stiffness")
    EdgStff: np.ndarray = arr("N m^2", "edgewise stiffness")
    BldFl1Sh: np.ndarray = arr("-", "flap mode 1 coefficients of x^2..x^6")
    BldFl2Sh: np.ndarray = arr("-", "flap mode 2 coefficients of x^2..x^6")
    BldEdgSh: np.ndarray = arr("-", "edge mode 1 coefficients of x^2..x^6")


@dataclass
class TowerStructure:
    TowerHt: float = fld("m", "height of the tower top above ground")
    TowerBsHt: float = fld("m", "height of the tower base above ground")
    TwrNodes: int = fld("-", "number of tower analysis nodes (elements) in ElastoDyn")
    TwrFADmp: tuple[float, float] = fld("%", "fore-aft modes 1, 2 structural damping")
    TwrSSDmp: tuple[float, float] = fld("%", "side-to-side modes 1, 2 structural damping")
    FAStTunr: tuple[float, float] = fld("-", "fore-aft modes 1, 2 stiffness tuners")
    SSStTunr: tuple[float, float] = fld("-", "side-to-side modes 1, 2 stiffness tuners")
    AdjTwMa: float = fld("-", "factor on tower mass density")
    AdjFASt: float = fld("-", "factor on fore-aft stiffness")
    AdjSSSt: float = fld("-", "factor on side-to-side stiffness")
    HtFract: np.ndarray = arr("-", "tower station, fraction of the flexible height from the base")
    TMassDen: np.ndarray = arr("kg/m", "mass per unit length")
    TwFAStif: np.ndarray = arr("N m^2", "fore-aft stiffness")
    TwSSStif: np.ndarray = arr("N m^2", "side-to-side stiffness")
    TwFAM1Sh: np.ndarray = arr("-", "fore-aft mode 1 coefficients of x^2..x^6")
    TwFAM2Sh: np.ndarray = arr("-", "fore-aft mode 2 coefficients of x^2..x^6")
    TwSSM1Sh: np.ndarray = arr("-", "side-to-side mode 1 coefficients of x^2..x^6")
    TwSSM2Sh: np.ndarray = arr("-", "side-to-side mode 2 coefficients of x^2..x^6")


@dataclass
class Airfoil:
    name: str = fld("-", "airfoil name")
    alpha: np.ndarray = arr("deg", "angle of attack")
    cl: np.ndarray = arr("-", "lift coefficient")
    cd: np.ndarray = arr("-", "drag coefficient")
    cm: np.ndarray = arr("-", "pitching-moment coefficient about the aerodynamic centre")


@dataclass
class AeroBlade:
    BlSpn: np.ndarray = arr("m", "span of the node from the blade root along the pitch axis")
    BlCrvAC: np.ndarray = arr("m", "out-of-plane offset of the aerodynamic centre at zero pitch (positive downwind)")
    BlSwpAC: np.ndarray = arr("m", "in-plane offset of the aerodynamic centre at zero pitch (positive opposite "
                                   "to the rotation)")
    BlCrvAng: np.ndarray = arr("deg", "curvature angle of the node orientation (about the blade's in-plane axis)")
    BlTwist: np.ndarray = arr("deg", "aerodynamic twist")
    BlChord: np.ndarray = arr("m", "chord")
    BlAFID: np.ndarray = arr("-", "airfoil id (1-based index into the airfoil list)")


@dataclass
class AeroOptions:
    TipLoss: bool = fld("-", "Prandtl tip loss")
    HubLoss: bool = fld("-", "Prandtl hub loss")
    TanInd: bool = fld("-", "tangential induction")
    AIDrag: bool = fld("-", "drag in the axial-induction equation")
    TIDrag: bool = fld("-", "drag in the tangential-induction equation")
    IndToler: float = fld("-", "BEM convergence tolerance on the residual")
    Skew_Mod: int = fld("-", "skew model (0 none, 1 Pitt/Peters redistribution)")
    UseBlCm: bool = fld("-", "include the pitching moment")


@dataclass
class TurbineSpec:
    """Everything an ElastoDyn-class 16-DOF model, a BEM rotor and a simple VS generator need."""

    name: str
    environment: Environment
    rotor: Rotor
    nacelle: Nacelle
    masses: Masses
    drivetrain: Drivetrain
    yaw: Yaw
    generator: Generator
    blade: BladeStructure
    tower: TowerStructure
    aero_blade: AeroBlade
    airfoils: list[Airfoil]
    aero: AeroOptions

    @property
    def hub_height(self) -> float:
        """ElastoDyn's ``HubHt`` (m): ``TowerHt + Twr2Shft + OverHang sin(ShftTilt)`` (ElastoDyn_IO.f90 summary)."""
        nac = self.nacelle
        return self.tower.TowerHt + nac.Twr2Shft + nac.OverHang * math.sin(math.radians(nac.ShftTilt))

    def replace(self, **changes: Any) -> TurbineSpec:
        """A copy with some sections replaced, e.g. ``spec.replace(drivetrain=dataclasses.replace(...))``."""
        return dataclasses.replace(self, **changes)


SECTIONS: tuple[str, ...] = (
    "environment", "rotor", "nacelle", "masses", "drivetrain", "yaw", "generator", "blade", "tower",
    "aero_blade", "aero",
)


def iter_fields(obj: Any, prefix: str = ""):
    """Yield ``(dotted_name, value, metadata)`` for every leaf field of a spec (recursively)."""
    if dataclasses.is_dataclass(obj):
        for f in dataclasses.fields(obj):
            yield from _iter_value(getattr(obj, f.name), f"{prefix}{f.name}", dict(f.metadata))
    else:
        raise TypeError(type(obj))


def _iter_value(value: Any, name: str, meta: dict):
    if dataclasses.is_dataclass(value):
        yield from iter_fields(value, name + ".")
    elif isinstance(value, list) and value and dataclasses.is_dataclass(value[0]):
        for i, item in enumerate(value):
            yield from iter_fields(item, f"{name}[{i}].")
    else:
        yield name, value, meta


def compare_specs(a: TurbineSpec, b: TurbineSpec, rtol: float = 1e-12) -> list[str]:
    """Field-by-field differences between two specs (relative tolerance ``rtol``); empty if equal."""
    fa = {n: v for n, v, _ in iter_fields(a)}
    fb = {n: v for n, v, _ in iter_fields(b)}
    diffs: list[str] = []
    for name in sorted(set(fa) | set(fb)):
        if name not in fa or name not in fb:
            diffs.append(f"{name}: present in only one spec")
            continue
        va, vb = fa[name], fb[name]
        if isinstance(va, str | bool) or isinstance(vb, str | bool):
            if va != vb:
                diffs.append(f"{name}: {va!r} != {vb!r}")
            continue
        xa, xb = np.asarray(va, dtype=float), np.asarray(vb, dtype=float)
        if xa.shape != xb.shape:
            diffs.append(f"{name}: shape {xa.shape} != {xb.shape}")
            continue
        scale = np.maximum(np.abs(xa), np.abs(xb))
        bad = np.abs(xa - xb) > rtol * np.where(scale > 0, scale, 1.0)
        if np.any(bad):
            i = int(np.flatnonzero(bad.ravel())[0])
            diffs.append(f"{name}: {xa.ravel()[i]!r} != {xb.ravel()[i]!r} (first of {int(bad.sum())})")
    return diffs
