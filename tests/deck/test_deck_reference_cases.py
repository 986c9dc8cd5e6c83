"""The later OpenFAST reference decks read to the case OpenFAST ran: ROSCO through ServoDyn's Bladed interface
(rosco_16ms, rosco_step, turb_16ms_rosco), uniform and TurbSim wind (rosco_step, turb_*), and the second turbine
(windpact_9ms, read unedited, its spec equal to OpenFAST's ElastoDyn summary and to kanewt's own format)."""

from __future__ import annotations

import dataclasses
import filecmp
import shutil
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

from harness.cli import main
from harness.deck.reader import read_deck
from harness.errors import DeckError, KanewtError
from harness.paths import SHARED_DIR
from harness.physics.aero.from_spec import rotor_aero_from_spec
from harness.physics.structure import turbine_parameters
from harness.run.inputs import load_spec
from harness.spec.cases import case_from_deck, read_case
from harness.spec.files import read_spec, write_spec
from harness.spec.model import compare_specs, iter_fields
from harness.spec.validate import validation_problems

SHARED = SHARED_DIR
ROSCO_CASES = ("rosco_16ms", "rosco_step", "turb_16ms_rosco")


def _rosco_library() -> Path:
    from harness.physics.controller.rosco import find_rosco

    try:
        return find_rosco(require_version=None).library
    except KanewtError as err:
        pytest.skip(f"ROSCO's controller library is not installed ({err})")


@pytest.fixture
def complete_deck(reference_deck: Callable[[str], Path]) -> Callable[[str], Path]:
    """``make(case)``: the reference deck completed as OpenFAST ran it: the shared turbine files (conftest's
    ``reference_deck``), the case folder's DISCON.IN, Cp table and wind file beside the ServoDyn file, and ROSCO's
    ``libdiscon.so`` (a link to the installed ``rosco`` package's library) as ``DLL_FileName`` names it."""

    def make(case: str) -> Path:
        fst = reference_deck(case)
        folder = fst.parent
        shared_case = SHARED / "reference" / "openfast" / case
        for f in shared_case.iterdir():
            if f.is_file() and f.suffix in (".IN", ".txt", ".wnd", ".bts"):
                shutil.copyfile(f, folder / f.name)
        if (folder / "DISCON.IN").is_file():
            (folder / "libdiscon.so").symlink_to(_rosco_library())
        return fst

    return make


@pytest.mark.parametrize("name", ROSCO_CASES)
def test_rosco_decks_read_to_the_dll_case(complete_deck: Callable[[str], Path], shared_dir: Path, name: str) -> None:
    fst = complete_deck(name)
    case = case_from_deck(read_deck(fst).case)
    c = case.control
    assert (c.VSContrl, c.PCMode, c.dll, c.dll_proc, c.dll_dt, c.dll_ramp) == (5, 5, "rosco", "DISCON", None, False)
    assert (c.bp_cutoff, c.nac_yaw_north, c.individual_pitch) == (9999.9, 0.0, True)  # Ptch_Cntrl = 1
    assert c.dll_input == fst.parent / "DISCON.IN"  # DLL_InFile relative to the ServoDyn file
    json_case = read_case(shared_dir / "reference" / "openfast" / name / "case.json")
    assert filecmp.cmp(c.dll_input, json_case.control.dll_input, shallow=False)
    assert (case.initial, case.sim, case.dofs, case.wind.type) == (json_case.initial, json_case.sim, json_case.dofs,
                                                                  json_case.wind.type)
    # the ROSCO decks ask for the pitch of blades 2 and 3 as well (README: added channels)
    assert case.outputs.channels == ("BldPitch2", "BldPitch3", "BlPitchC2", "BlPitchC3")
    assert case.outputs.blade_nodes == (3, 5, 7, 9, 11, 13, 15, 17, 18)


def test_uniform_and_turbsim_decks_read_their_wind_files(complete_deck: Callable[[str], Path],
                                                          shared_dir: Path) -> None:
    root = shared_dir / "reference" / "openfast"
    step = case_from_deck(read_deck(complete_deck("rosco_step")).case)
    want = read_case(root / "rosco_step" / "case.json")
    assert (step.wind.type, step.wind.ref_height, step.wind.ref_length) == ("uniform", 90.0, 125.88)
    assert dataclasses.replace(step.wind, path=want.wind.path) == want.wind
    assert filecmp.cmp(step.wind.path, want.wind.path, shallow=False)
    for name in ("turb_8ms_vs", "turb_16ms_rosco"):
        turb = case_from_deck(read_deck(complete_deck(name)).case)
        assert (turb.wind.type, turb.wind.speed, turb.wind.ref_height) == ("turbsim", None, None)
        assert turb.wind.path.name == read_case(root / name / "case.json").wind.path.name
    vs = case_from_deck(read_deck(complete_deck("turb_8ms_vs")).case)
    assert (vs.vscontrl, vs.control.PCMode, vs.control.uses_dll) == (1, 0, False)


def test_rosco_deck_without_its_controller_names_the_missing_library(reference_deck: Callable[[str], Path]) -> None:
    fst = reference_deck("rosco_16ms")
    with pytest.raises(DeckError) as info:
        read_deck(fst)
    err = info.value
    assert err.expected == "the controller library named by 'DLL_FileName' to exist"
    assert str(fst.parent / "libdiscon.so") in err.found and err.file == str(fst.parent / "ServoDyn.dat")


# ------------------------------------------------------------------------------------------------ WindPACT
@pytest.fixture(scope="module")
def windpact_fst() -> Path:
    fst = SHARED / "reference" / "openfast" / "windpact_9ms" / "deck" / "WP.fst"
    if not fst.is_file():
        pytest.skip(f"shared WindPACT deck not found at {fst}")
    return fst


def test_windpact_deck_reads_unedited(windpact_fst: Path) -> None:
    deck = read_deck(windpact_fst)
    spec, case = deck.spec, case_from_deck(deck.case)
    assert validation_problems(spec) == []
    ab = spec.aero_blade
    assert ab.BlCrvAC[1] == pytest.approx(-3.0018025e-3, rel=1e-12) and ab.BlSwpAC[4] == -0.23741081
    assert not ab.BlCrvAng.any()  # the file's column (zeros) is used: BlCrvAng is given
    assert [af.name for af in spec.airfoils] == ["cylinder", "s818_2703", "s825_2103", "s826_1603"]
    assert not spec.airfoils[1].cm.any()  # InCol_Cm = 0: no pitching moment column
    assert (case.wind.speed, case.wind.ref_height, case.initial.BlPitch, case.initial.RotSpeed) == (
        9.0, 84.2876, 2.6, 20.463)
    assert (case.outputs.blade_nodes, case.outputs.tower_nodes, case.outputs.channels) == ((), (), ())
    assert case.wind.ref_height == pytest.approx(turbine_parameters(spec).hub_height, abs=5e-5)  # RefHt = HubHt


def test_windpact_summary_is_openfasts(windpact_fst: Path) -> None:
    """BldMass, RotMass, TwrMass, TwrTpMass of OpenFAST's ElastoDyn summary for this deck (issue 18)."""
    summary = turbine_parameters(load_spec(deck=windpact_fst)).summary()
    got = {k: round(summary[k], 2) for k in ("BldMass", "RotMass", "TwrMass", "TwrTpMass")}
    assert got == {"BldMass": 3912.59, "RotMass": 26885.77, "TwrMass": 123003.38, "TwrTpMass": 78055.77}
    assert summary["HubHt"] == pytest.approx(84.2876, abs=5e-5)


def test_windpact_spec_show(windpact_fst: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["spec", "show", "--deck", str(windpact_fst)]) == 0
    out = capsys.readouterr().out
    for line in ("RotMass            26885.77 kg", "TwrTpMass          78055.77 kg", "TwrMass           123003.38 kg",
                 "BldMass             3912.59 kg"):
        assert line in out
    assert "17 aerodynamic nodes, 4 airfoils" in out


def test_windpact_aerodynamics_models_the_offsets(windpact_fst: Path) -> None:
    """The shared aerodynamics builds the WindPACT rotor with its aerodynamic-centre offsets (BlCrvAC, BlSwpAC):
    the Prandtl distances follow the offset line, which is longer than the span (AeroDyn's zLocal)."""
    spec = load_spec(deck=windpact_fst)
    rot = rotor_aero_from_spec(spec)
    assert rot.n_nodes == 17 and rot.offsets[4].tolist() == [-0.04361587, -0.23741081]
    plain = rotor_aero_from_spec(spec.replace(aero_blade=dataclasses.replace(
        spec.aero_blade, BlCrvAC=np.zeros(17), BlSwpAC=np.zeros(17))))
    assert np.all(rot.stations.hub_const[0, 1:] > plain.stations.hub_const[0, 1:])


def test_windpact_in_kanewts_format_reads_back_equal(windpact_fst: Path, tmp_path: Path,
                                                     capsys: pytest.CaptureFixture[str]) -> None:
    """``kanewt spec write FOLDER --deck WP.fst``, then read_spec: every field equal (no tolerance)."""
    assert main(["spec", "write", str(tmp_path / "wp"), "--deck", str(windpact_fst)]) == 0
    assert "wrote" in capsys.readouterr().out
    deck_spec = read_deck(windpact_fst).spec
    back = read_spec(tmp_path / "wp")
    assert compare_specs(deck_spec, back, rtol=0.0) == []
    fields = {n: v for n, v, _ in iter_fields(back)}
    assert len(fields) == len(list(iter_fields(deck_spec)))
    assert np.array_equal(fields["aero_blade.BlSwpAC"], deck_spec.aero_blade.BlSwpAC)
    write_spec(back, tmp_path / "again")
    assert compare_specs(read_spec(tmp_path / "again"), deck_spec, rtol=0.0) == []


def test_windpact_deck_copied_elsewhere_reads_the_same(windpact_fst: Path, tmp_path: Path) -> None:
    """Paths are relative to each file (WP_Baseline/...), so the deck folder can move."""
    moved = tmp_path / "moved"
    shutil.copytree(windpact_fst.parent, moved)
    a, b = read_deck(windpact_fst), read_deck(moved / "WP.fst")
    assert compare_specs(a.spec, b.spec, rtol=0.0) == []
    assert case_from_deck(a.case) == dataclasses.replace(case_from_deck(b.case), name="WP")
