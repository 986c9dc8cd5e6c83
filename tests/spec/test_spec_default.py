"""The embedded default turbine (reference/nrel5mw/) is the public NREL 5MW deck, field by field."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np

from harness.deck.reader import read_deck
from harness.run.inputs import load_spec
from harness.spec import default_spec, default_spec_dir, spec_hash
from harness.spec.model import SECTIONS, compare_specs, iter_fields
from harness.spec.validate import validation_problems

RTOL = 1e-12


def _without_name(a, b):
    """``b`` with ``a``'s name: the name is a label, not a physical field."""
    return dataclasses.replace(b, name=a.name)


def test_default_spec_equals_deck_field_by_field(nrel5mw_fst: Path) -> None:
    default = default_spec()
    deck = read_deck(nrel5mw_fst).spec
    assert compare_specs(default, _without_name(default, deck), rtol=RTOL) == []


def test_compare_specs_detects_a_relative_change_just_above_rtol(nrel5mw_fst: Path) -> None:
    """The comparison above is not vacuous: a relative change of 1e-11 in one number is reported."""
    deck = read_deck(nrel5mw_fst).spec
    stiff = deck.tower.TwFAStif.copy()
    stiff[4] *= 1.0 + 1e-11
    changed = deck.replace(tower=dataclasses.replace(deck.tower, TwFAStif=stiff))
    diffs = compare_specs(default_spec(), _without_name(default_spec(), changed), rtol=RTOL)
    assert len(diffs) == 1 and diffs[0].startswith("tower.TwFAStif:")


def test_default_and_deck_have_the_same_hash(nrel5mw_fst: Path) -> None:
    assert spec_hash(default_spec()) == spec_hash(read_deck(nrel5mw_fst).spec)
    assert spec_hash(load_spec(deck=nrel5mw_fst)) == spec_hash(default_spec())


def test_default_spec_is_valid_and_complete() -> None:
    spec = default_spec()
    assert validation_problems(spec) == []
    for section in SECTIONS:
        assert dataclasses.is_dataclass(getattr(spec, section)), section
    # Table sizes of the NREL 5MW input files: 49 blade stations, 11 tower stations, 19 AeroDyn nodes,
    # 8 airfoils (Blade.dat NBlInpSt, Tower.dat NTwInpSt, AD_blade.dat NumBlNds, AeroDyn.dat NumAFfiles).
    assert spec.blade.BlFract.shape == (49,)
    assert spec.tower.HtFract.shape == (11,)
    assert spec.aero_blade.BlSpn.shape == (19,)
    assert [af.name for af in spec.airfoils] == ["Cylinder1", "Cylinder2", "DU40_A17", "DU35_A17", "DU30_A17",
                                                 "DU25_A17", "DU21_A17", "NACA64_A17"]
    for name, value, _ in iter_fields(spec):
        if not isinstance(value, str | bool):
            assert np.all(np.isfinite(np.asarray(value, dtype=float))), name


def test_default_spec_key_numbers() -> None:
    """A few published NREL 5MW numbers (Jonkman et al. 2009, NREL/TP-500-38060) as the deck gives them."""
    s = default_spec()
    assert (s.rotor.TipRad, s.rotor.HubRad, s.rotor.PreCone) == (63.0, 1.5, (-2.5, -2.5, -2.5))
    assert (s.nacelle.ShftTilt, s.nacelle.OverHang, s.tower.TowerHt) == (-5.0, -5.0191, 87.6)
    assert (s.masses.HubMass, s.masses.NacMass, s.drivetrain.GBRatio) == (56780.0, 240000.0, 97.0)
    assert s.drivetrain.DTTorSpr == 867637000.0
    assert s.blade.AdjBlMs == 1.04536


def test_default_spec_dir_is_the_reference_folder() -> None:
    folder = default_spec_dir()
    assert (folder / "turbine.toml").is_file()
    assert folder.name == "nrel5mw" and folder.parent.name == "reference"
