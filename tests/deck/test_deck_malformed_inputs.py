"""Malformed or unsupported values of the inputs the reader now reads (ServoDyn's pitch control and Bladed
interface, InflowWind's wind types, AeroDyn's legacy switches, output nodes and tower table, airfoil
includes, ElastoDyn gauges, tower concentrated masses): each raises DeckError naming the file, the line, what
was expected and what was found. Each case copies the shared NREL 5MW deck and edits it."""

from __future__ import annotations

from pathlib import Path

import pytest

from harness.cli import main
from harness.deck.reader import read_deck
from harness.errors import DeckError

FST = "NREL5MW_Land.fst"
SRV, IFW, AD, AF = "ServoDyn.dat", "InflowWind.dat", "AeroDyn.dat", "Airfoils/DU21_A17.dat"
#: A valid Bladed interface: a library and an input file beside the ServoDyn file (read by name only).
DLL = [('"NaN"      DLL_FileName', '"libctrl.so" DLL_FileName'), ('"NaN"      DLL_InFile', '"ctrl.in" DLL_InFile')]
PITCH_DLL = [("          0   PCMode", "          5   PCMode"), *DLL]


def edit(path: Path, old: str, new: str) -> int:
    """Replace the single occurrence of ``old`` in ``path``; return the 1-based line where it started."""
    text = path.read_text()
    assert text.count(old) == 1, f"{old!r} occurs {text.count(old)} times in {path}"
    line = text[: text.index(old)].count("\n") + 1
    path.write_text(text.replace(old, new))
    return line


# (id, file, [(old, new), ...] (the error is at the line of the LAST edit unless `at` is given), expected, found,
#  at: the text of the line where the error is expected, after the edits, or None)
CASES = [
    ("ServoDyn DLL library missing", SRV, [("          0   PCMode", "          5   PCMode")],
     "the controller library named by 'DLL_FileName' to exist", "no file", '"NaN"      DLL_F'),
    ("ServoDyn DLL input missing", SRV, [*PITCH_DLL[:2]], "the controller input file named by 'DLL_InFile' to exist",
     "no file", '"NaN"      DLL_InFile'),
    ("ServoDyn PCMode 3", SRV, [("          0   PCMode", "          3   PCMode")],
     "PCMode = 0 (no pitch control) or 5 (Bladed-style DLL)", "3", None),
    ("ServoDyn TPCOn with a DLL", SRV, [*PITCH_DLL, ("          0   TPCOn", "         10   TPCOn")],
     "TPCOn <= 0 with PCMode = 5 (the DLL pitches from the start)", "10.0", None),
    ("ServoDyn pitch manoeuvre", SRV, [("     9999.9   TPitManS(1)", "         50   TPitManS(1)")],
     "TPitManS(1) > TMax = 100.0 s (an override pitch manoeuvre is not modelled)", "50.0", None),
    ("ServoDyn VSContrl 4", SRV, [("          1   VSContrl", "          4   VSContrl")],
     "VSContrl = 0, 1 (simple variable-speed control) or 5 (Bladed-style DLL)", "4", None),
    ("ServoDyn induction generator", SRV, [("          1   VSContrl", "          0   VSContrl")],
     "TimGenOn > TMax = 100.0 s with VSContrl = 0 (ServoDyn's induction generator is not modelled", "0.0",
     "         0   TimGenOn"),
    ("ServoDyn generator shut-down", SRV, [("     9999.9   TimGenOf", "         80   TimGenOf")],
     "TimGenOf > TMax = 100.0 s (a generator shut-down is not modelled)", "80.0", None),
    ("ServoDyn HSS brake", SRV, [("          0   HSSBrMode", "          1   HSSBrMode")],
     "HSSBrMode = 0 (no HSS brake)", "1", None),
    ("ServoDyn yaw control by the DLL", SRV, [("          0   YCMode", "          5   YCMode")],
     "YCMode = 0 (no yaw control)", "5", None),
    ("ServoDyn yaw manoeuvre", SRV, [("     9999.9   TYawManS", "         10   TYawManS")],
     "TYawManS > TMax = 100.0 s (an override yaw manoeuvre is not modelled)", "10.0", None),
    ("ServoDyn structural controller", SRV, [("0             NumNStC", "1             NumNStC")],
     "NumNStC = 0 (no structural controllers)", "1", None),
    ("ServoDyn sub-stepping", SRV, [('"default"     DT  ', '0.001     DT  ')],
     'DT = "default" or the glue-code DT = 0.005 s (ServoDyn sub-steps are not modelled)', "0.001", None),
    ("Bladed record 5", SRV, [*PITCH_DLL, ("          0   Ptch_SetPnt", "          2   Ptch_SetPnt")],
     "Ptch_SetPnt = 0 (kanewt passes 0 in avrSWAP record 5)", "2.0", None),
    ("Bladed torque-speed table", SRV, [*PITCH_DLL, ("          0   DLL_NumTrq", "          1   DLL_NumTrq"),
                                        (" (rpm)          (Nm)\n", " (rpm)          (Nm)\n1000 4000\n")],
     "DLL_NumTrq = 0 (kanewt passes no torque-speed table, record 26)", "1", "          1   DLL_NumTrq"),
    ("Bladed Ptch_Cntrl 2", SRV, [*PITCH_DLL, ("          0   Ptch_Cntrl", "          2   Ptch_Cntrl")],
     "Ptch_Cntrl = 0 (collective) or 1 (individual pitch)", "2", None),
    ("InflowWind uniform file missing", IFW, [("1 WindType", "2 WindType")],
     "the uniform wind file named by 'FileName_Uni' to exist", "WindStep.wnd", '"../Wind/WindStep.wnd"'),
    ("InflowWind TurbSim file missing", IFW, [("1 WindType", "3 WindType")],
     "the TurbSim file named by 'FileName_BTS' to exist", "NaN", '"NaN"    FileName_BTS'),
    ("InflowWind upflow", IFW, [("0 VFlowAng", "5 VFlowAng")], "VFlowAng = 0", "5.0", None),
    ("InflowWind cubic interpolation", IFW,
     [("1 WindType", "3 WindType"), ("False VelInterpCubic", "True VelInterpCubic")],
     "VelInterpCubic = False (linear interpolation in time)", "True", None),
    ("InflowWind too many points", IFW, [("1 NWindVel", "10 NWindVel")], "NWindVel in 0..9", "10", None),
    ("AeroDyn blade output node", AD,
     [("3, 5, 7, 9, 11, 13, 15, 17, 18 BlOutNd", "3, 5, 7, 9, 11, 13, 15, 17, 20 BlOutNd")],
     "BlOutNd in 1..19 (NumBlNds of the AeroDyn blade)", "[20]", None),
    ("AeroDyn tower output node", AD, [("0 NTwOuts\n1 TwOutNd", "1 NTwOuts\n3 TwOutNd")],
     "TwOutNd in 1..2 (NumTwrNds)", "[3]", "3 TwOutNd"),
    ("AeroDyn WakeMod and Wake_Mod", AD, [("1 Wake_Mod", "1 WakeMod\n1 Wake_Mod")],
     "either 'WakeMod' (legacy) or 'Wake_Mod', not both (AeroDyn LegacyAbort)", "WakeMod = 1, Wake_Mod = 1",
     "1 Wake_Mod"),
    ("AeroDyn legacy dynamic BEM", AD, [("1 Wake_Mod", "2 WakeMod")],
     "WakeMod = 1 (quasi-steady BEM; 2 is dynamic BEM)", "2", None),
    ("AeroDyn legacy frozen wake", AD, [("False CavitCheck", "True FrozenWake\nFalse CavitCheck")],
     "FrozenWake = False (a frozen wake, DBEMT_Mod = -1, is not modelled)", "True", "True FrozenWake"),
    ("AeroDyn legacy unsteady airfoils", AD, [("0 TwrPotent", "2 AFAeroMod\n0 TwrPotent")],
     "AFAeroMod = 1 (steady airfoil aerodynamics)", "2", "2 AFAeroMod"),
    ("AeroDyn legacy SkewMod", AD, [("1 Skew_Mod", "3 SkewMod")], "SkewMod = 0, 1 or 2", "3", None),
    ("AeroDyn skew for linearization", AD, [("1 Skew_Mod", "-1 Skew_Mod")],
     "Skew_Mod = 0 or 1 (no skew model or Pitt/Peters)", "-1", None),
    ("AeroDyn polar BEM", AD, [("1 BEM_Mod", "2 BEM_Mod")], "BEM_Mod = 1 (legacy blade-element frame)", "2", None),
    ("AeroDyn no UA_Mod", AD, [("0 UA_Mod\n", "")], "variable 'UA_Mod'", "True FLookup", "True FLookup"),
    ("AeroDyn tail fin", AD, [("False TFinAero", "True TFinAero")], "TFinAero = False (no tail fin)", "True", None),
    ("AeroDyn tower table row", AD, [("0.0 6.0 1.0 0.1 0 0 0", "0.0 6.0 1.0 0.1 0 0")],
     "7 numbers in row 1 of the AeroDyn tower table", "0.0 6.0 1.0 0.1 0 0", None),
    ("AeroDyn advanced SectAvg", AD,
     [("OutList_Nodal\nEND\n====\n", "OutList_Nodal\nEND\n====\nT   SectAvg  - advanced\n")],
     "no advanced option 'SectAvg = True' (sector averaging is not modelled)", "T   SectAvg", "T   SectAvg"),
    ("airfoil cubic interpolation", AF, [('"DEFAULT"     InterpOrd', '3     InterpOrd')],
     'InterpOrd = 1 or "default" (linear interpolation of the polar)', "3", None),
    ("airfoil no table", AF, [("          1   NumTabs", "          0   NumTabs")], "NumTabs >= 1", "0", None),
    ("ElastoDyn too many gauges", "ElastoDyn.dat", [("0 NBlGages", "10 NBlGages")], "NBlGages in 0..9", "10", None),
    ("ElastoDyn gauge node", "ElastoDyn.dat", [("0 NTwGages\n0 TwrGagNd", "1 NTwGages\n99 TwrGagNd")],
     "TwrGagNd in 1..20", "[99]", "99 TwrGagNd"),
    ("tower concentrated mass", "Tower.dat", [("TwSSM2Sh(6) -       , coefficient of x^6 term",
                                               "TwSSM2Sh(6)\n---- TOWER CONCENTRATED MASSES ----\n1 NTwCMass")],
     "NTwCMass = 0 (no tower concentrated masses)", "1", "1 NTwCMass"),
    ("two rotors", FST, [("1 NRotors", "2 NRotors")], "NRotors = 1 (one rotor)", "2", None),
]


def _line_of(path: Path, text: str) -> int:
    lines = path.read_text().splitlines()
    hits = [i + 1 for i, line in enumerate(lines) if line.startswith(text) or text in line]
    assert len(hits) == 1, f"{text!r} on {len(hits)} lines of {path}"
    return hits[0]


@pytest.mark.parametrize(("file", "edits", "expected", "found", "at"), [c[1:] for c in CASES],
                         ids=[c[0] for c in CASES])
def test_malformed_new_input(deck_dir: Path, file: str, edits: list[tuple[str, str]], expected: str, found: str,
                             at: str | None) -> None:
    path = deck_dir / file
    (deck_dir / "libctrl.so").write_bytes(b"")
    (deck_dir / "ctrl.in").write_text("")
    for old, new in edits:
        edit(path, old, new)
    line = _line_of(path, at if at is not None else edits[-1][1].splitlines()[-1])
    with pytest.raises(DeckError) as info:
        read_deck(deck_dir / FST)
    err = info.value
    assert (Path(err.file), err.line) == (path, line), str(err)
    assert expected in err.expected, str(err)
    assert found in err.found, str(err)
    assert str(err).startswith(f"{path}:{line}: expected {err.expected}, found {err.found}")


def test_missing_include_names_the_including_line(deck_dir: Path) -> None:
    path = deck_dir / AF
    line = edit(path, '@"DU21_A17_coords.txt"', '@"nothing.txt"')
    with pytest.raises(DeckError) as info:
        read_deck(deck_dir / FST)
    err = info.value
    assert (Path(err.file), err.line, err.expected) == (path, line, "an existing included file")
    assert err.found == f"no file {deck_dir / 'Airfoils' / 'nothing.txt'}"


def test_error_inside_an_included_file_names_that_file(deck_dir: Path) -> None:
    coords = deck_dir / "Airfoils" / "DU21_A17_coords.txt"
    line = edit(coords, "400   NumCoords", "400   NumCoordz")
    with pytest.raises(DeckError) as info:
        read_deck(deck_dir / FST)
    assert (Path(info.value.file), info.value.line) == (coords, line)
    assert info.value.expected == "variable 'NumCoords'"


def test_included_coordinates_fewer_than_numcoords(deck_dir: Path) -> None:
    """An included coordinates file shorter than its NumCoords: the next airfoil line is taken for a coordinate."""
    coords = deck_dir / "Airfoils" / "DU21_A17_coords.txt"
    edit(coords, "400   NumCoords", "401   NumCoords")
    with pytest.raises(DeckError) as info:
        read_deck(deck_dir / FST)
    assert Path(info.value.file) == deck_dir / AF
    assert info.value.expected == "two numbers (x/c, y/c) for coordinate 401 of 401"


def test_cli_exit_2_for_a_new_input(deck_dir: Path, capsys: pytest.CaptureFixture[str]) -> None:
    edit(deck_dir / IFW, "1 WindType", "3 WindType")
    assert main(["spec", "show", "--deck", str(deck_dir / FST)]) == 2
    out, err = capsys.readouterr()
    assert out == "" and "Traceback" not in err and len(err.splitlines()) == 1
    assert "expected the TurbSim file named by 'FileName_BTS' to exist" in err
