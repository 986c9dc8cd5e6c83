"""Validation rules of the turbine specification (harness.spec.validate).

Each case breaks one rule of the default NREL 5MW spec with ``dataclasses.replace`` and checks that
:class:`SpecError` is raised, that one of its problems names the field and states the rule, and that the
one-line form used by the CLI carries both.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from typing import Any

import numpy as np
import pytest

from harness.errors import SpecError
from harness.spec import default_spec
from harness.spec.model import TurbineSpec
from harness.spec.validate import MODE_SUM_TOL, validate, validation_problems


def changed(section: str, field: str, fn: Callable[[Any], Any]) -> TurbineSpec:
    """The default spec with ``section.field`` replaced by ``fn(copy of the old value)``."""
    spec = default_spec()
    obj = getattr(spec, section)
    old = getattr(obj, field)
    new = fn(old.copy() if isinstance(old, np.ndarray) else old)
    return spec.replace(**{section: dataclasses.replace(obj, **{field: new})})


def at(i: int, value: float) -> Callable[[np.ndarray], np.ndarray]:
    def f(a: np.ndarray) -> np.ndarray:
        a[i] = value
        return a

    return f


def swap(i: int, j: int) -> Callable[[np.ndarray], np.ndarray]:
    def f(a: np.ndarray) -> np.ndarray:
        a[[i, j]] = a[[j, i]]
        return a

    return f


def add_first(delta: float) -> Callable[[np.ndarray], np.ndarray]:
    """Add ``delta`` to the first coefficient (x^2) of a mode shape: its sum moves by ``delta``."""
    return lambda a: np.concatenate([[a[0] + delta], a[1:]])


def trim_polar(spec: TurbineSpec, k: int, lo: float, hi: float) -> TurbineSpec:
    af = spec.airfoils[k]
    keep = (af.alpha >= lo) & (af.alpha <= hi)
    new = dataclasses.replace(af, alpha=af.alpha[keep], cl=af.cl[keep], cd=af.cd[keep], cm=af.cm[keep])
    return spec.replace(airfoils=[new if i == k else a for i, a in enumerate(spec.airfoils)])


def const(value: Any) -> Callable[[Any], Any]:
    return lambda _old: value


# (id, bad spec builder, field named in the problem, words of the rule)
CASES: list[tuple[str, Callable[[], TurbineSpec], str, str]] = [
    # negative or zero mass / stiffness
    ("blade mass density negative", lambda: changed("blade", "BMassDen", at(3, -1.0)),
     "blade.BMassDen[3]", "must be > 0"),
    ("blade flap stiffness zero", lambda: changed("blade", "FlpStff", at(0, 0.0)),
     "blade.FlpStff[0]", "must be > 0"),
    ("blade edge stiffness negative", lambda: changed("blade", "EdgStff", at(48, -5.0e6)),
     "blade.EdgStff[48]", "must be > 0"),
    ("tower mass density zero", lambda: changed("tower", "TMassDen", at(5, 0.0)),
     "tower.TMassDen[5]", "must be > 0"),
    ("tower fore-aft stiffness negative", lambda: changed("tower", "TwFAStif", at(10, -1.0)),
     "tower.TwFAStif[10]", "must be > 0"),
    ("tower side-side stiffness zero", lambda: changed("tower", "TwSSStif", at(2, 0.0)),
     "tower.TwSSStif[2]", "must be > 0"),
    ("hub mass zero", lambda: changed("masses", "HubMass", const(0.0)), "masses.HubMass", "must be > 0"),
    ("nacelle mass negative", lambda: changed("masses", "NacMass", const(-240000.0)),
     "masses.NacMass", "must be > 0"),
    ("tip mass negative", lambda: changed("masses", "TipMass", const((0.0, -1.0, 0.0))),
     "masses.TipMass[1]", "must be >= 0"),
    ("drivetrain spring zero", lambda: changed("drivetrain", "DTTorSpr", const(0.0)),
     "drivetrain.DTTorSpr", "must be > 0"),
    ("gearbox ratio negative", lambda: changed("drivetrain", "GBRatio", const(-97.0)),
     "drivetrain.GBRatio", "must be > 0"),
    ("mass adjustment zero", lambda: changed("blade", "AdjBlMs", const(0.0)), "blade.AdjBlMs", "must be > 0"),
    ("nacelle yaw inertia below parallel-axis bound",
     lambda: changed("masses", "NacYIner", const(240000.0 * 1.9**2 * 0.99)),
     "masses.NacYIner", "parallel-axis theorem"),
    # stations
    ("blade stations not increasing", lambda: changed("blade", "BlFract", swap(4, 5)),
     "blade.BlFract[5]", "stations must be strictly increasing"),
    ("tower stations repeated", lambda: changed("tower", "HtFract", at(3, 0.2)),
     "tower.HtFract[3]", "stations must be strictly increasing"),
    ("blade station above 1", lambda: changed("blade", "BlFract", at(48, 1.05)),
     "blade.BlFract[48]", "stations must lie within [0, 1]"),
    ("tower station below 0", lambda: changed("tower", "HtFract", at(0, -0.05)),
     "tower.HtFract[0]", "stations must lie within [0, 1]"),
    ("blade stations stop short of the tip", lambda: changed("blade", "BlFract", at(48, 0.999)),
     "blade.BlFract[48]", "last station must be 1"),
    ("tower stations start above the base", lambda: changed("tower", "HtFract", at(0, 0.01)),
     "tower.HtFract[0]", "first station must be 0"),
    ("blade table columns of unequal length",
     lambda: changed("blade", "BMassDen", lambda a: a[:-1]),
     "blade.BMassDen", "must have as many rows as blade.BlFract (49)"),
    ("aerodynamic span not increasing", lambda: changed("aero_blade", "BlSpn", swap(2, 3)),
     "aero_blade.BlSpn[3]", "must be strictly increasing"),
    # mode shapes: the coefficients of x^2..x^6 must sum to 1 within 0.0015 (ElastoDyn)
    ("flap mode 1 sum off by 0.002", lambda: changed("blade", "BldFl1Sh", add_first(0.002)),
     "blade.BldFl1Sh", "coefficients must sum to 1 within 0.0015"),
    ("edge mode sum off by -0.0016", lambda: changed("blade", "BldEdgSh", add_first(-0.0016)),
     "blade.BldEdgSh", "coefficients must sum to 1 within 0.0015"),
    ("tower fore-aft mode 2 sum off by 0.01", lambda: changed("tower", "TwFAM2Sh", add_first(0.01)),
     "tower.TwFAM2Sh", "coefficients must sum to 1 within 0.0015"),
    ("tower side-side mode with 4 coefficients", lambda: changed("tower", "TwSSM1Sh", lambda a: a[:4]),
     "tower.TwSSM1Sh", "must have 5 coefficients"),
    # airfoils
    ("airfoil id above the number of airfoils", lambda: changed("aero_blade", "BlAFID", at(4, 9.0)),
     "aero_blade.BlAFID[4]", "must be an airfoil id in 1..8"),
    ("airfoil id zero", lambda: changed("aero_blade", "BlAFID", at(0, 0.0)),
     "aero_blade.BlAFID[0]", "must be an airfoil id in 1..8"),
    ("airfoil id not an integer", lambda: changed("aero_blade", "BlAFID", at(7, 2.5)),
     "aero_blade.BlAFID[7]", "must be an airfoil id in 1..8"),
    ("airfoil id NaN", lambda: changed("aero_blade", "BlAFID", at(7, float("nan"))),
     "aero_blade.BlAFID[7]", "must be an airfoil id in 1..8"),
    ("polar stops at +-170 deg", lambda: trim_polar(default_spec(), 2, -170.0, 170.0),
     "airfoils[2] (DU40_A17).alpha", "polar must cover -180..180 deg"),
    ("polar stops at 175 deg", lambda: trim_polar(default_spec(), 6, -180.0, 175.0),
     "airfoils[6] (DU21_A17).alpha", "polar must cover -180..180 deg"),
    # rotor geometry
    ("hub radius equal to tip radius", lambda: changed("rotor", "HubRad", const(63.0)),
     "rotor.HubRad", "must be < TipRad (63.0)"),
    ("hub radius above tip radius", lambda: changed("rotor", "HubRad", const(70.0)),
     "rotor.HubRad", "must be < TipRad (63.0)"),
    ("two blades", lambda: changed("rotor", "NumBl", const(2)), "rotor.NumBl", "must be 3"),
    ("precone beyond 30 deg", lambda: changed("rotor", "PreCone", const((-2.5, -35.0, -2.5))),
     "rotor.PreCone[1]", "must be within -30..30 deg"),
    ("tower top below its base", lambda: changed("tower", "TowerHt", const(-1.0)),
     "tower.TowerHt", "must be > TowerBsHt (0.0)"),
    ("aerodynamic span beyond the blade", lambda: changed("aero_blade", "BlSpn", at(18, 62.0)),
     "aero_blade.BlSpn", "must lie within 0..61.5 m (TipRad - HubRad)"),
    ("teetering undersling", lambda: changed("rotor", "UndSling", const(0.1)),
     "rotor.UndSling", "must be 0 (teetering rotors are not modelled)"),
    ("generator efficiency above 100 %", lambda: changed("generator", "GenEff", const(101.0)),
     "generator.GenEff", "must be in (0, 100] %"),
    ("BEM tolerance zero", lambda: changed("aero", "IndToler", const(0.0)),
     "aero.IndToler", "must be in (0, 1e-2)"),
]


@pytest.mark.parametrize(("builder", "field", "rule"), [c[1:] for c in CASES], ids=[c[0] for c in CASES])
def test_rule_names_field_and_rule(builder: Callable[[], TurbineSpec], field: str, rule: str) -> None:
    spec = builder()
    with pytest.raises(SpecError) as info:
        validate(spec, "test spec")
    err = info.value
    hits = [p for p in err.problems if p.startswith(field + ":") and rule in p]
    assert hits, f"no problem naming {field!r} with rule {rule!r} in {err.problems}"
    assert "found" in hits[0]
    assert str(err).startswith("test spec: invalid turbine specification")
    assert field in str(err) and rule in str(err)


def test_default_spec_has_no_problems() -> None:
    assert validation_problems(default_spec()) == []
    assert validate(default_spec()) is default_spec()


def test_mode_shape_tolerance_boundary() -> None:
    """ElastoDyn's rule is |sum - 1| <= 0.0015: an offset of 0.001 passes, 0.0016 fails."""
    assert MODE_SUM_TOL == 0.0015
    assert validation_problems(changed("blade", "BldFl2Sh", add_first(0.001))) == []
    problems = validation_problems(changed("blade", "BldFl2Sh", add_first(0.0016)))
    assert len(problems) == 1 and problems[0].startswith("blade.BldFl2Sh:")


def test_every_problem_is_reported_at_once() -> None:
    spec = changed("masses", "HubMass", const(-1.0))
    spec = spec.replace(rotor=dataclasses.replace(spec.rotor, HubRad=64.0),
                        blade=dataclasses.replace(spec.blade, FlpStff=-spec.blade.FlpStff))
    with pytest.raises(SpecError) as info:
        validate(spec)
    fields = {p.split(":")[0] for p in info.value.problems}
    assert {"masses.HubMass", "rotor.HubRad", "blade.FlpStff[0]"} <= fields
    assert f"({len(info.value.problems)} problem(s))" in str(info.value)


def test_validation_does_not_modify_the_default() -> None:
    before = default_spec().blade.BMassDen.copy()
    validation_problems(changed("blade", "BMassDen", at(3, -1.0)))
    np.testing.assert_array_equal(default_spec().blade.BMassDen, before)
