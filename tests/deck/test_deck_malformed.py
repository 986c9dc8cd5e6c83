"""Malformed OpenFAST decks: every one raises :class:`DeckError` naming the file, the line, the variable (or
table entry) expected and what was found; through the CLI, exit code 2 and a one-line message.

Each case copies the shared NREL 5MW deck to a temporary folder and corrupts one thing in one file.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import pytest

from harness.cli import main
from harness.deck.reader import read_deck
from harness.errors import DeckError, KanewtError

FST = "NREL5MW_Land.fst"


def corrupt(path: Path, old: str, new: str) -> int:
    """Replace the single occurrence of ``old`` in ``path`` by ``new``; return the 1-based line of ``old``."""
    text = path.read_text()
    assert text.count(old) == 1, f"{old!r} occurs {text.count(old)} times in {path}"
    lineno = text[: text.index(old)].count("\n") + 1
    path.write_text(text.replace(old, new))
    return lineno


def truncate_after(path: Path, last: str) -> int:
    """Keep the lines of ``path`` up to the first one containing ``last`` (included); return their count."""
    lines = path.read_text().splitlines(keepends=True)
    keep = next(i for i, line in enumerate(lines, start=1) if last in line)
    path.write_text("".join(lines[:keep]))
    return keep


def read_error(fst: Path) -> DeckError:
    with pytest.raises(DeckError) as info:
        read_deck(fst)
    assert isinstance(info.value, KanewtError)
    return info.value


# (id, file, old text, new text, words of `expected`, words of `found`); the error is at the edited line.
EDITS = [
    ("wrong variable name", "ElastoDyn.dat", "63 TipRad", "63 TipRadius",
     "variable 'TipRad'", "TipRadius"),
    ("variable missing (line deleted)", "ElastoDyn.dat", "1.5 HubRad\n", "",
     "variable 'HubRad'", "PreCone(1)"),
    ("non-numeric real", "ElastoDyn.dat", "63 TipRad", "sixty-three TipRad",
     "a real number for 'TipRad'", "'sixty-three'"),
    ("non-integer integer", "ElastoDyn.dat", "17 BldNodes", "17.5 BldNodes",
     "an integer for 'BldNodes'", "'17.5'"),
    ("bad logical", "ElastoDyn.dat", "True FlapDOF1", "Yes FlapDOF1",
     "True/False for 'FlapDOF1'", "'Yes'"),
    ("non-numeric real in the .fst", FST, "9.80665 Gravity", "9.80665.1 Gravity",
     "a real number for 'Gravity'", "'9.80665.1'"),
    ("bad number in a table row", "Blade.dat",
     "3.5770000E-02  2.5490000E-01  1.3308000E+01  7.4055000E+02",
     "3.5770000E-02  2.5490000E-01  1.3308000E+01  7.4O55000E+02",
     "a number in column 'BMassDen' of the distributed blade properties table", "'7.4O55000E+02'"),
    ("table row with a column missing", "Tower.dat",
     "1.0000000E-01  5.2324300E+03  5.3482100E+11  5.3482100E+11",
     "1.0000000E-01  5.2324300E+03  5.3482100E+11",
     "4 columns in row 2 of the distributed tower properties table", "3 value(s)"),
    ("table column renamed", "Blade.dat", "BMassDen        FlpStff", "BMassDen        FlapStff",
     "a column 'FlpStff' in the distributed blade properties table", "FlapStff"),
    ("tower table columns out of order", "Tower.dat", "HtFract       TMassDen", "TMassDen       HtFract",
     "column 1 of the distributed tower properties table named 'HtFract'", "TMassDen"),
    ("unknown airfoil file", "AeroDyn.dat", '"Airfoils/DU30_A17.dat"', '"Airfoils/DU31_A17.dat"',
     "the airfoil file named by 'AFNames' to exist", "DU31_A17.dat"),
    ("unknown first airfoil file", "AeroDyn.dat", '"Airfoils/Cylinder1.dat" AFNames',
     '"Airfoils/Cylinder0.dat" AFNames', "the airfoil file named by 'AFNames' to exist", "Cylinder0.dat"),
    ("missing blade file", "ElastoDyn.dat", '"Blade.dat" BldFile(1)', '"NoBlade.dat" BldFile(1)',
     "the blade file named by 'BldFile(1)' to exist", "NoBlade.dat"),
    ("missing ElastoDyn file", FST, '"ElastoDyn.dat" EDFile', '"ED.dat" EDFile',
     "the ElastoDyn file named by 'EDFile' to exist", "ED.dat"),
    ("missing tower file", "ElastoDyn.dat", '"Tower.dat" TwrFile', '"Twr.dat" TwrFile',
     "the tower file named by 'TwrFile' to exist", "Twr.dat"),
    ("airfoil id out of range", "AD_blade.dat",
     "6.8333000E+00  0.0000000E+00  0.0000000E+00  0.0000000E+00  1.3308000E+01  4.1670000E+00  2",
     "6.8333000E+00  0.0000000E+00  0.0000000E+00  0.0000000E+00  1.3308000E+01  4.1670000E+00  9",
     "BlAFID in 1..8 (NumAFfiles)", "9.0"),
    ("bad number in a polar row", "Airfoils/DU21_A17.dat", "-175.00    0.394   0.0332",
     "-175.00    0.394   0.03x2", "a number in column 3 of polar row 2", "'0.03x2'"),
    ("unequal blade pitch", "ElastoDyn.dat", "0 BlPitch(3)", "1 BlPitch(3)",
     "equal BlPitch(1..3) (collective pitch)", "[0.0, 0.0, 1.0]"),
    ("platform DOF switched on", "ElastoDyn.dat", "False PtfmSgDOF", "True PtfmSgDOF",
     "PtfmSgDOF = False (not part of the 16-DOF model)", "True"),
    ("offshore module switched on", FST, "0 CompHydro", "1 CompHydro",
     "CompHydro = 0 (only land-based turbines are modelled)", "1"),
    ("pitch control switched on", "ServoDyn.dat", "          0   PCMode", "          3   PCMode",
     "PCMode = 0 (no pitch control)", "3"),
    ("unsteady airfoil aerodynamics switched on", "AeroDyn.dat", "0 UA_Mod", "4 UA_Mod",
     "UA_Mod = 0 (no unsteady aerodynamics)", "4"),
    ("wind type not modelled", "InflowWind.dat", "1 WindType", "4 WindType",
     "WindType = 1 (steady wind), 2 (uniform wind file) or 3 (TurbSim full field)", "4"),
]


@pytest.mark.parametrize(("file", "old", "new", "expected", "found"), [e[1:] for e in EDITS],
                         ids=[e[0] for e in EDITS])
def test_malformed_deck(deck_dir: Path, file: str, old: str, new: str, expected: str, found: str) -> None:
    path = deck_dir / file
    line = corrupt(path, old, new)
    err = read_error(deck_dir / FST)
    assert Path(err.file) == path
    assert err.line == line
    assert expected in err.expected
    assert found in err.found
    assert str(err).startswith(f"{path}:{line}: expected {err.expected}, found {err.found}")


def test_missing_fst(tmp_path: Path) -> None:
    err = read_error(tmp_path / "nothing.fst")
    assert (Path(err.file), err.line) == (tmp_path / "nothing.fst", None)
    assert "OpenFAST .fst file" in err.expected and err.found == "no such file"


@pytest.mark.parametrize(("file", "last_kept", "next_variable"), [
    (FST, "MirrorRotor", "Gravity"),
    ("ElastoDyn.dat", "63 TipRad", "HubRad"),
    ("ServoDyn.dat", "VS_RtTq", "VS_Rgn2K"),
    ("AD_blade.dat", "NumBlNds", None),
])
def test_truncated_file(deck_dir: Path, file: str, last_kept: str, next_variable: str | None) -> None:
    path = deck_dir / file
    kept = truncate_after(path, last_kept)
    err = read_error(deck_dir / FST)
    assert (Path(err.file), err.line) == (path, kept + 1)
    assert "end of file" in err.found
    if next_variable is not None:
        assert err.expected == f"variable '{next_variable}'"
    else:
        assert err.expected == "the column names of the AeroDyn blade table"


def test_polar_shorter_than_numalf(deck_dir: Path) -> None:
    path = deck_dir / "Airfoils" / "DU40_A17.dat"
    corrupt(path, "136   NumAlf", "140   NumAlf")
    n_lines = len(path.read_text().splitlines())
    err = read_error(deck_dir / FST)
    assert (Path(err.file), err.line) == (path, n_lines + 1)
    assert err.expected == "row 137 of 140 of the polar table" and "end of file" in err.found


def test_empty_file(deck_dir: Path) -> None:
    path = deck_dir / "ServoDyn.dat"
    path.write_text("")
    err = read_error(deck_dir / FST)
    assert (Path(err.file), err.line) == (path, 1)
    assert err.expected == "2 header lines" and "end of file" in err.found


def test_blade_table_shorter_than_nblinpst(deck_dir: Path) -> None:
    """NBlInpSt says 50 rows but there are 49: the 50th "row" is the mode-shape section line after it."""
    path = deck_dir / "Blade.dat"
    corrupt(path, "49   NBlInpSt", "50   NBlInpSt")
    err = read_error(deck_dir / FST)
    assert (Path(err.file), err.line) == (path, 66)
    assert err.expected == "6 columns in row 50 of the distributed blade properties table"


# --------------------------------------------------------------------------------------------- the CLI


def test_cli_wrong_variable_name(deck_dir: Path, capsys: pytest.CaptureFixture[str],
        one_line_error: Callable[[pytest.CaptureFixture[str]], str]) -> None:
    line = corrupt(deck_dir / "ElastoDyn.dat", "63 TipRad", "63 TipRadius")
    assert main(["spec", "show", "--deck", str(deck_dir / FST)]) == 2
    msg = one_line_error(capsys)
    assert f"{deck_dir / 'ElastoDyn.dat'}:{line}: expected variable 'TipRad', found '63 TipRadius'" in msg


def test_cli_missing_deck(tmp_path: Path, capsys: pytest.CaptureFixture[str],
        one_line_error: Callable[[pytest.CaptureFixture[str]], str]) -> None:
    assert main(["spec", "show", "--deck", str(tmp_path / "nothing.fst")]) == 2
    assert f"{tmp_path / 'nothing.fst'}: expected an existing OpenFAST .fst file" in one_line_error(capsys)


def test_cli_unknown_airfoil_file_in_simulate(deck_dir: Path, capsys: pytest.CaptureFixture[str],
        one_line_error: Callable[[pytest.CaptureFixture[str]], str]) -> None:
    """`simulate` reads the deck before it looks for the backend: the deck error comes first."""
    corrupt(deck_dir / "AeroDyn.dat", '"Airfoils/DU30_A17.dat"', '"Airfoils/DU31_A17.dat"')
    rc = main(["simulate", "--backend", "kane_native", "--case", "rated_steady",
               "--deck", str(deck_dir / FST), "--out", str(deck_dir / "x.out")])
    assert rc == 2
    assert "DU31_A17.dat" in one_line_error(capsys)
    assert not (deck_dir / "x.out").exists()
