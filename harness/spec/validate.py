"""Validation of a :class:`~harness.spec.model.TurbineSpec`.

Each rule names the field and what was expected, e.g.
``blade.BMassDen[3]: must be > 0, found -1.0``. The rules follow ElastoDyn's own input checks
(ElastoDyn_IO ValidatePrimaryData, ValidateBladeData, ValidateModeShapeCoeffs: the mode-shape
coefficients must sum to 1 within 0.0015) and AeroDyn's (airfoil ids in range, polars over -180..180 deg).

The aerodynamic-centre offsets ``BlCrvAC``, ``BlSwpAC`` and the curvature angle ``BlCrvAng`` need only be
finite (AeroDyn_IO.f90, ReadBladeInputs): the shared aerodynamics models them as AeroDyn does
(:mod:`harness.physics.mapping`, :mod:`harness.physics.aero.rotor`).
"""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np

from harness.errors import SpecError
from harness.spec.model import TurbineSpec

MODE_SUM_TOL = 0.0015  # ElastoDyn ValidateModeShapeCoeffs


class _Rules:
    def __init__(self) -> None:
        self.problems: list[str] = []

    def fail(self, name: str, rule: str, found: object) -> None:
        self.problems.append(f"{name}: {rule}, found {found!r}")

    def positive(self, name: str, value: float | Iterable[float]) -> None:
        self._each(name, value, lambda x: x > 0, "must be > 0")

    def nonneg(self, name: str, value: float | Iterable[float]) -> None:
        self._each(name, value, lambda x: x >= 0, "must be >= 0")

    def finite(self, name: str, value: float | Iterable[float]) -> None:
        self._each(name, value, np.isfinite, "must be finite")

    def zero(self, name: str, value: float | Iterable[float], why: str) -> None:
        self._each(name, value, lambda x: x == 0, f"must be 0 ({why})")

    def _each(self, name: str, value, ok, rule: str) -> None:
        a = np.atleast_1d(np.asarray(value, dtype=float))
        for i, x in enumerate(a):
            if not (np.isfinite(x) and ok(x)):
                self.fail(f"{name}[{i}]" if np.ndim(value) else name, rule, float(x))
                return

    def stations(self, name: str, x: np.ndarray) -> None:
        """Stations: finite, strictly increasing, inside [0, 1], from 0 to 1 (ElastoDyn needs both ends)."""
        x = np.asarray(x, dtype=float)
        if x.size < 2:
            self.fail(name, "needs at least 2 stations", int(x.size))
            return
        self.finite(name, x)
        for i in range(1, x.size):
            if not x[i] > x[i - 1]:
                self.fail(f"{name}[{i}]", f"stations must be strictly increasing (previous {x[i - 1]!r})",
                          float(x[i]))
                return
        for i, xi in enumerate(x):
            if not 0.0 <= xi <= 1.0:
                self.fail(f"{name}[{i}]", "stations must lie within [0, 1]", float(xi))
                return
        if x[0] != 0.0:
            self.fail(f"{name}[0]", "first station must be 0", float(x[0]))
        if x[-1] != 1.0:
            self.fail(f"{name}[{x.size - 1}]", "last station must be 1", float(x[-1]))

    def same_length(self, names: list[str], arrays: list[np.ndarray]) -> None:
        n = len(arrays[0])
        for nm, a in zip(names[1:], arrays[1:], strict=True):
            if len(a) != n:
                self.fail(nm, f"must have as many rows as {names[0]} ({n})", len(a))

    def mode_shape(self, name: str, c: np.ndarray) -> None:
        c = np.asarray(c, dtype=float)
        if c.shape != (5,):
            self.fail(name, "must have 5 coefficients (x^2..x^6)", c.shape)
            return
        self.finite(name, c)
        s = float(c.sum())
        if abs(s - 1.0) > MODE_SUM_TOL:
            self.fail(name, f"coefficients must sum to 1 within {MODE_SUM_TOL} (ElastoDyn's rule); sum", s)


def validation_problems(spec: TurbineSpec) -> list[str]:
    """All rule violations of ``spec`` (empty list if valid), section by section."""
    r = _Rules()
    for check in (_check_rotor_nacelle_drivetrain, _check_blade, _check_tower, _check_aero_blade, _check_airfoils):
        check(r, spec)
    return r.problems


def _check_rotor_nacelle_drivetrain(r: _Rules, spec: TurbineSpec) -> None:
    """Environment, rotor geometry, nacelle, lumped masses, drivetrain, yaw spring and generator."""
    env, rot, nac, ms, dt = spec.environment, spec.rotor, spec.nacelle, spec.masses, spec.drivetrain
    r.nonneg("environment.Gravity", env.Gravity)
    r.positive("environment.AirDens", env.AirDens)
    if rot.NumBl != 3:
        r.fail("rotor.NumBl", "must be 3 (the 16-DOF model has three blades)", rot.NumBl)
    r.positive("rotor.HubRad", rot.HubRad)
    r.positive("rotor.TipRad", rot.TipRad)
    if not rot.HubRad < rot.TipRad:
        r.fail("rotor.HubRad", f"must be < TipRad ({rot.TipRad})", rot.HubRad)
    if len(rot.PreCone) != 3:
        r.fail("rotor.PreCone", "must have 3 values", len(rot.PreCone))
    for i, c in enumerate(rot.PreCone):
        if not -30.0 <= c <= 30.0:
            r.fail(f"rotor.PreCone[{i}]", "must be within -30..30 deg", c)
    r.zero("rotor.UndSling", rot.UndSling, "teetering rotors are not modelled")
    r.zero("rotor.Delta3", rot.Delta3, "teetering rotors are not modelled")
    if not -60.0 <= nac.ShftTilt <= 60.0:
        r.fail("nacelle.ShftTilt", "must be within -60..60 deg", nac.ShftTilt)
    for name in ("OverHang", "NacCMxn", "NacCMyn", "NacCMzn", "Twr2Shft"):
        r.finite(f"nacelle.{name}", getattr(nac, name))
    r.nonneg("masses.TipMass", ms.TipMass)
    r.positive("masses.HubMass", ms.HubMass)
    r.positive("masses.HubIner", ms.HubIner)
    r.nonneg("masses.GenIner", ms.GenIner)
    r.positive("masses.NacMass", ms.NacMass)
    r.nonneg("masses.YawBrMass", ms.YawBrMass)
    nacd2 = ms.NacYIner - ms.NacMass * (nac.NacCMxn**2 + nac.NacCMyn**2)
    if not nacd2 > 0:
        r.fail("masses.NacYIner", "must exceed NacMass*(NacCMxn^2+NacCMyn^2) (parallel-axis theorem)",
               ms.NacYIner)
    if not 0 < dt.GBoxEff <= 100:
        r.fail("drivetrain.GBoxEff", "must be in (0, 100] %", dt.GBoxEff)
    r.positive("drivetrain.GBRatio", dt.GBRatio)
    r.positive("drivetrain.DTTorSpr", dt.DTTorSpr)
    r.nonneg("drivetrain.DTTorDmp", dt.DTTorDmp)
    r.nonneg("yaw.YawSpr", spec.yaw.YawSpr)
    r.nonneg("yaw.YawDamp", spec.yaw.YawDamp)
    g = spec.generator
    if not 0 < g.GenEff <= 100:
        r.fail("generator.GenEff", "must be in (0, 100] %", g.GenEff)
    r.positive("generator.VS_RtGnSp", g.VS_RtGnSp)
    r.positive("generator.VS_RtTq", g.VS_RtTq)
    r.positive("generator.VS_Rgn2K", g.VS_Rgn2K)
    r.positive("generator.VS_SlPc", g.VS_SlPc)
    r.nonneg("generator.TimGenOn", g.TimGenOn)


def _check_blade(r: _Rules, spec: TurbineSpec) -> None:
    """ElastoDyn blade: nodes, damping, tuners, distributed properties and mode shapes."""
    b = spec.blade
    if b.BldNodes < 1:
        r.fail("blade.BldNodes", "must be >= 1", b.BldNodes)
    r.nonneg("blade.BldFlDmp", b.BldFlDmp)
    r.nonneg("blade.BldEdDmp", b.BldEdDmp)
    r.positive("blade.FlStTunr", b.FlStTunr)
    for name in ("AdjBlMs", "AdjFlSt", "AdjEdSt"):
        r.positive(f"blade.{name}", getattr(b, name))
    bnames = ["blade.BlFract", "blade.PitchAxis", "blade.StrcTwst", "blade.BMassDen", "blade.FlpStff",
              "blade.EdgStff"]
    r.same_length(bnames, [b.BlFract, b.PitchAxis, b.StrcTwst, b.BMassDen, b.FlpStff, b.EdgStff])
    r.stations("blade.BlFract", b.BlFract)
    r.finite("blade.StrcTwst", b.StrcTwst)
    r.positive("blade.BMassDen", b.BMassDen)
    r.positive("blade.FlpStff", b.FlpStff)
    r.positive("blade.EdgStff", b.EdgStff)
    for name in ("BldFl1Sh", "BldFl2Sh", "BldEdgSh"):
        r.mode_shape(f"blade.{name}", getattr(b, name))


def _check_tower(r: _Rules, spec: TurbineSpec) -> None:
    """ElastoDyn tower: height, nodes, damping, tuners, distributed properties and mode shapes."""
    t = spec.tower
    if not t.TowerHt > t.TowerBsHt:
        r.fail("tower.TowerHt", f"must be > TowerBsHt ({t.TowerBsHt})", t.TowerHt)
    if t.TwrNodes < 1:
        r.fail("tower.TwrNodes", "must be >= 1", t.TwrNodes)
    r.nonneg("tower.TwrFADmp", t.TwrFADmp)
    r.nonneg("tower.TwrSSDmp", t.TwrSSDmp)
    r.positive("tower.FAStTunr", t.FAStTunr)
    r.positive("tower.SSStTunr", t.SSStTunr)
    for name in ("AdjTwMa", "AdjFASt", "AdjSSSt"):
        r.positive(f"tower.{name}", getattr(t, name))
    r.same_length(["tower.HtFract", "tower.TMassDen", "tower.TwFAStif", "tower.TwSSStif"],
                  [t.HtFract, t.TMassDen, t.TwFAStif, t.TwSSStif])
    r.stations("tower.HtFract", t.HtFract)
    r.positive("tower.TMassDen", t.TMassDen)
    r.positive("tower.TwFAStif", t.TwFAStif)
    r.positive("tower.TwSSStif", t.TwSSStif)
    for name in ("TwFAM1Sh", "TwFAM2Sh", "TwSSM1Sh", "TwSSM2Sh"):
        r.mode_shape(f"tower.{name}", getattr(t, name))


def _check_aero_blade(r: _Rules, spec: TurbineSpec) -> None:
    """AeroDyn blade: node spans within the blade, chords, aerodynamic-centre offsets, airfoil ids."""
    ab, rot = spec.aero_blade, spec.rotor
    anames = ["aero_blade.BlSpn", "aero_blade.BlCrvAC", "aero_blade.BlSwpAC", "aero_blade.BlCrvAng",
              "aero_blade.BlTwist", "aero_blade.BlChord", "aero_blade.BlAFID"]
    r.same_length(anames, [ab.BlSpn, ab.BlCrvAC, ab.BlSwpAC, ab.BlCrvAng, ab.BlTwist, ab.BlChord, ab.BlAFID])
    span = np.asarray(ab.BlSpn, dtype=float)
    if span.size < 2:
        r.fail("aero_blade.BlSpn", "needs at least 2 nodes", int(span.size))
    else:
        for i in range(1, span.size):
            if not span[i] > span[i - 1]:
                r.fail(f"aero_blade.BlSpn[{i}]", "must be strictly increasing", float(span[i]))
                break
        flex = rot.TipRad - rot.HubRad
        if span[0] < 0 or span[-1] > flex * (1 + 1e-6):
            r.fail("aero_blade.BlSpn", f"must lie within 0..{flex} m (TipRad - HubRad)",
                   (float(span[0]), float(span[-1])))
    r.positive("aero_blade.BlChord", ab.BlChord)
    for name in ("BlCrvAC", "BlSwpAC", "BlCrvAng"):
        r.finite(f"aero_blade.{name}", getattr(ab, name))
    if not np.any(np.asarray(ab.BlCrvAC, dtype=float)):
        r.zero("aero_blade.BlCrvAng", ab.BlCrvAng, "AeroDyn sets it to 0 when every BlCrvAC is 0, "
               "AeroDyn_IO.f90 ReadBladeInputs")
    ids = np.asarray(ab.BlAFID, dtype=float)
    for i, k in enumerate(ids):
        if not np.isfinite(k) or int(k) != k or not 1 <= int(k) <= len(spec.airfoils):
            r.fail(f"aero_blade.BlAFID[{i}]", f"must be an airfoil id in 1..{len(spec.airfoils)}", float(k))


def _check_airfoils(r: _Rules, spec: TurbineSpec) -> None:
    """Airfoil polars over -180..180 deg, and the AeroDyn solver options."""
    for k, af in enumerate(spec.airfoils):
        nm = f"airfoils[{k}] ({af.name})"
        r.same_length([f"{nm}.alpha", f"{nm}.cl", f"{nm}.cd", f"{nm}.cm"], [af.alpha, af.cl, af.cd, af.cm])
        a = np.asarray(af.alpha, dtype=float)
        if a.size < 2 or not np.all(np.isfinite(a)) or np.any(np.diff(a) <= 0):
            r.fail(f"{nm}.alpha", "must be finite and strictly increasing with >= 2 rows", a[:3].tolist())
        elif a[0] > -180.0 or a[-1] < 180.0:
            r.fail(f"{nm}.alpha", "polar must cover -180..180 deg", (float(a[0]), float(a[-1])))
        r.finite(f"{nm}.cl", af.cl)
        r.nonneg(f"{nm}.cd", af.cd)
        r.finite(f"{nm}.cm", af.cm)
    if not 0 < spec.aero.IndToler < 1e-2:
        r.fail("aero.IndToler", "must be in (0, 1e-2)", spec.aero.IndToler)
    if spec.aero.Skew_Mod not in (0, 1):
        r.fail("aero.Skew_Mod", "must be 0 (none) or 1 (Pitt/Peters)", spec.aero.Skew_Mod)


def validate(spec: TurbineSpec, source: str = "spec") -> TurbineSpec:
    """Raise :class:`SpecError` listing every violated rule; return ``spec`` when valid."""
    problems = validation_problems(spec)
    if problems:
        head = f"{source}: invalid turbine specification ({len(problems)} problem(s))"
        raise SpecError(head + "\n  " + "\n  ".join(problems), problems=problems)
    return spec
