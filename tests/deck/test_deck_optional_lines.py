"""Optional input lines: kanewt's reader accepts a deck with and without each line OpenFAST v5.0.0's parsers
treat as optional (or in its legacy spelling), and reads both to the same turbine and case.

Each edit cites the routine that makes the line optional. The last two tests run OpenFAST itself on the deck
with every edit applied at once, to show that OpenFAST accepts the edited files too (skipped without the
executable).
"""

from __future__ import annotations

import dataclasses
import re
import subprocess
from pathlib import Path

import numpy as np
import pytest

from harness.deck.aerodyn import cant_angle_deg
from harness.deck.reader import read_deck
from harness.spec.cases import case_from_deck
from harness.spec.model import compare_specs

FST = "NREL5MW_Land.fst"


def _line_index(lines: list[str], var: str) -> int:
    hits = [i for i, line in enumerate(lines) if var.lower() in [t.strip('"').lower() for t in line.split()[:2]]]
    assert len(hits) == 1, f"{var}: {len(hits)} lines"
    return hits[0]


def replace_lines(path: Path, first: str, last: str | None, new: list[str]) -> None:
    """Replace the lines from the one holding variable ``first`` to the one holding ``last`` (``"EOF"``: the end
    of the file) by ``new``."""
    lines = path.read_text().splitlines()
    a = _line_index(lines, first)
    b = a if last is None else len(lines) - 1 if last == "EOF" else _line_index(lines, last)
    path.write_text("\n".join(lines[:a] + new + lines[b + 1:]) + "\n")


def replace_text(path: Path, old: str, new: str) -> None:
    text = path.read_text()
    assert text.count(old) == 1, f"{old!r} occurs {text.count(old)} times in {path}"
    path.write_text(text.replace(old, new))


AIRFOIL, AIRFOIL2 = "Airfoils/DU21_A17.dat", "Airfoils/DU25_A17.dat"
#: (id, file, first variable, last variable or None, replacement lines, the OpenFAST routine making it optional)
WITHOUT = [
    ("AeroDyn Wake_Mod", "AeroDyn.dat", "Wake_Mod", None, [], "AeroDyn_IO ParsePrimaryFileInfo: newInputMissing"),
    ("AeroDyn BEM_Mod", "AeroDyn.dat", "BEM_Mod", None, [], "newInputMissing (and its comment line)"),
    ("AeroDyn SkewMomCorr", "AeroDyn.dat", "SkewMomCorr", None, [], "newInputMissing"),
    ("AeroDyn SkewRedistr_Mod", "AeroDyn.dat", "SkewRedistr_Mod", None, [], "newInputMissing"),
    ("AeroDyn SectAvg block", "AeroDyn.dat", "SectAvg", "SectAvgPsiFwd", [], "newInputMissing"),
    ("AeroDyn AoA34", "AeroDyn.dat", "AoA34", None, [], "newInputMissing"),
    ("AeroDyn UA integration and radii", "AeroDyn.dat", "IntegrationMethod", "UAEndRad", [],
     "ParseVar errors not checked"),
    ("AeroDyn tail fin", "AeroDyn.dat", "Tail", "TFinFile", [], "legacy files without the section (LegacyWarning)"),
    ("AeroDyn nodal outputs", "AeroDyn.dat", "BldNd_BladesOut", "EOF", [], "nodal section ignored when missing"),
    ("ElastoDyn nodal outputs", "ElastoDyn.dat", "BldNd_BladesOut", "EOF", [], "ElastoDyn_IO ReadPrimaryFile"),
    ("airfoil BL_file", AIRFOIL, "BL_file", None, [], "AirfoilInfo ReadAFfile: BL_file optional"),
    ("airfoil UA data", AIRFOIL, "InclUAdata", "filtCutOff", [], "ReadAFfile: InclUAdata optional"),
    ("airfoil UA coefficient", AIRFOIL2, "T_VL", None, [], "ReadAFfile: each UA coefficient optional"),
]
#: Lines OpenFAST accepts instead of (or in addition to) the current ones.
INSTEAD = [
    ("AeroDyn legacy WakeMod", "AeroDyn.dat", "Wake_Mod", None, ["1 WakeMod"], "legacyInputPresent: WakeMod"),
    ("AeroDyn legacy AFAeroMod", "AeroDyn.dat", "TwrPotent", None, ["1 AFAeroMod", "0 TwrPotent"],
     "legacyInputPresent: AFAeroMod 1 = UA_Mod 0"),
    ("AeroDyn legacy FrozenWake", "AeroDyn.dat", "CavitCheck", None, ["False FrozenWake", "False CavitCheck"],
     "legacyInputPresent: FrozenWake"),
    ("AeroDyn legacy SkewMod", "AeroDyn.dat", "Skew_Mod", None, ["2 SkewMod"], "legacy SkewMod 2 = Skew_Mod 1"),
    ("AeroDyn legacy SkewModFactor", "AeroDyn.dat", "SkewRedistrFactor", None, ['"default" SkewModFactor'],
     "legacyInputPresent: SkewModFactor"),
    ("AeroDyn legacy UAMod", "AeroDyn.dat", "UA_Mod", None, ["0 UAMod"], "legacy UAMod when UA_Mod is missing"),
    ("airfoil RelThickness", AIRFOIL, "NonDimArea", None, ["0.21 RelThickness", "1 NonDimArea"],
     "ReadAFfile: RelThickness optional"),
    ("airfoil Ctrl", AIRFOIL, "UserProp", None, ["0 Ctrl"], "ReadAFfile: Ctrl, the old name of UserProp"),
    ("airfoil UA coefficients of v5", AIRFOIL, "eta_e", "C_nalpha", ["12 alphaUpper", "-12 alphaLower", "1 eta_e",
                                                                     "6.2 C_nalpha", "6.2 C_lalpha"],
     "ReadAFfile: the UA coefficients OpenFAST v5 added"),
    ("airfoil inline coordinates", AIRFOIL, "NumCoords", None,
     ["3 NumCoords", "0.25 0", "1.0 0.002", "0.5 0.06"], "ReadAFfile: NumCoords rows instead of an include"),
    ("tower NTwCMass 0", "Tower.dat", "TwSSM2Sh(6)", None,
     ["-135.838   TwSSM2Sh(6)", "---- TOWER CONCENTRATED MASSES ----", "0 NTwCMass"],
     "ElastoDyn_IO ReadTowerFile: optional section"),
]


def _apply(folder: Path, edits: list[tuple]) -> None:
    for _id, file, first, last, new, _why in edits:
        replace_lines(folder / file, first, last, new)
    if any(e[0] == "AeroDyn BEM_Mod" for e in edits):
        # Without BEM_Mod, AeroDyn does not read the comment line after it (ParsePrimaryFileInfo).
        replace_text(folder / "AeroDyn.dat", "--- Skew correction\n", "")
    if any(e[0] == "AeroDyn SectAvg block" for e in edits):
        replace_text(folder / "AeroDyn.dat", "--- Dynamic wake/inflow\n", "")
    if any(e[0] == "AeroDyn legacy SkewModFactor" for e in edits):
        replace_text(folder / "AeroDyn.dat", "--- BEM algorithm\n", "")


def _same_deck(a: Path, b: Path) -> None:
    da, db = read_deck(a), read_deck(b)
    assert compare_specs(da.spec, db.spec, rtol=0.0) == []
    assert case_from_deck(da.case) == case_from_deck(db.case)


@pytest.mark.parametrize("edit", WITHOUT + INSTEAD, ids=[e[0] for e in WITHOUT + INSTEAD])
def test_optional_line(deck_dir: Path, nrel5mw_fst: Path, edit: tuple) -> None:
    _apply(deck_dir, [edit])
    _same_deck(nrel5mw_fst, deck_dir / FST)


def test_airfoil_without_include_and_without_bl_file(deck_dir: Path, nrel5mw_fst: Path) -> None:
    """WindPACT's layout: no coordinates, no BL_file line (the issue's cylinder.dat:10 failure)."""
    for name in ("Cylinder1", "DU40_A17", "NACA64_A17"):
        path = deck_dir / "Airfoils" / f"{name}.dat"
        replace_lines(path, "NumCoords", None, ["0 NumCoords"])
        replace_lines(path, "BL_file", None, [])
    _same_deck(nrel5mw_fst, deck_dir / FST)


def test_only_the_first_airfoil_table_is_used(deck_dir: Path, nrel5mw_fst: Path) -> None:
    """AFTabMod = 1: AeroDyn uses the first of NumTabs tables (AirfoilInfo.f90, AFI_ComputeAirfoilCoefs1D)."""
    path = deck_dir / AIRFOIL
    lines = path.read_text().splitlines()
    start = _line_index(lines, "Re")
    table = lines[start:]
    second = [re.sub(r"^(\s*-?[\d.]+\s+)(-?[\d.]+)", lambda m: f"{m.group(1)}{2 * float(m.group(2))!r}", row)
              for row in table]  # a different second table: Cl doubled
    path.write_text("\n".join(lines[:start] + table + second) + "\n")
    replace_lines(path, "NumTabs", None, ["2 NumTabs"])
    _same_deck(nrel5mw_fst, deck_dir / FST)


def test_blade_table_optional_and_unknown_columns(deck_dir: Path, nrel5mw_fst: Path) -> None:
    """Optional AeroDyn blade columns (t_c, BlCb, BlCenBn, ...) and unknown ones are read by name and do not change
    the blade (AeroDyn_IO.f90, ReadBladeInputs/GetInputColumnIndex)."""
    path = deck_dir / "AD_blade.dat"
    lines = path.read_text().splitlines()
    head = _line_index(lines, "NumBlNds")
    lines[head + 1] = "BlCax " + lines[head + 1] + " t_c BlCb BlCenBn BlCenBt"
    lines[head + 2] = "(-) " + lines[head + 2] + " (-) (-) (m) (m)"
    for r in range(19):
        lines[head + 3 + r] = "9.9 " + lines[head + 3 + r] + " 0.3 0.0 0.0 0.0"
    path.write_text("\n".join(lines) + "\n")
    _same_deck(nrel5mw_fst, deck_dir / FST)


def test_missing_blcrvang_column_is_computed_as_aerodyn_does(tmp_path: Path, deck_dir: Path) -> None:
    """Without BlCrvAng AeroDyn computes it from the prebend (AeroDyn_IO.f90, setCantAngle). The 3-point Lagrange
    derivative is exact for a parabola: with BlCrvAC = a z^2 and no twist, BlCrvAng = atan(2 a z) at every node."""
    path = deck_dir / "AD_blade.dat"
    lines = path.read_text().splitlines()
    head = _line_index(lines, "NumBlNds")
    lines[head + 1], lines[head + 2] = "BlSpn BlCrvAC BlSwpAC BlTwist BlChord BlAFID", "(m) (m) (m) (deg) (m) (-)"
    span = [float(lines[head + 3 + r].split()[0]) for r in range(19)]
    a = -1.5e-3
    for r in range(19):
        old = lines[head + 3 + r].split()
        lines[head + 3 + r] = f"{span[r]!r} {a * span[r] ** 2!r} 0.0 0.0 {old[5]} {old[6]}"
    path.write_text("\n".join(lines) + "\n")
    blade = read_deck(deck_dir / FST).spec.aero_blade
    span = np.array(span)
    np.testing.assert_allclose(blade.BlCrvAng, np.rad2deg(np.arctan(2 * a * span)), rtol=1e-12, atol=1e-12)
    assert blade.BlCrvAng[-1] < -9.0  # 60.5 m of a -1.5e-3/m parabola: a 10 deg curvature at the tip
    # with twist the mid-chord line x = BlCrvAC + c/4 sin(twist) bends even for a straight BlCrvAC = 0
    twisted = cant_angle_deg(span, np.zeros(19), np.full(19, 4.0), np.linspace(13.3, 0.0, 19))
    assert np.all(np.abs(twisted) > 0) and np.all(np.abs(twisted) < 1.0)


def test_blcrvang_is_zeroed_when_blcrvac_is_zero(deck_dir: Path) -> None:
    """ReadBladeInputs: with every BlCrvAC = 0 the BlCrvAng column is set to 0 whatever it says."""
    path = deck_dir / "AD_blade.dat"
    lines = path.read_text().splitlines()
    row = _line_index(lines, "NumBlNds") + 3 + 5
    cols = lines[row].split()
    cols[3] = "2.5"
    lines[row] = "  ".join(cols)
    path.write_text("\n".join(lines) + "\n")
    assert not read_deck(deck_dir / FST).spec.aero_blade.BlCrvAng.any()


def test_default_values(deck_dir: Path, nrel5mw_fst: Path) -> None:
    """"default" where OpenFAST's ParseVarWDefault/ReadVar accept it: VFlowAng (0), DT_Out (DT), ServoDyn DT."""
    replace_lines(deck_dir / "InflowWind.dat", "VFlowAng", None, ['"default" VFlowAng'])
    replace_lines(deck_dir / "ServoDyn.dat", "DT", None, ["0.005 DT"])
    replace_lines(deck_dir / FST, "DT_Out", None, ['"default" DT_Out'])
    case = case_from_deck(read_deck(deck_dir / FST).case)
    want = case_from_deck(read_deck(nrel5mw_fst).case)
    assert case.sim.dt_out == case.sim.dt == 0.005
    assert dataclasses.replace(case, sim=want.sim) == want


# ------------------------------------------------------------------------------------------- OpenFAST itself
def _run_openfast(folder: Path) -> subprocess.CompletedProcess[str]:
    from backends.openfast.executable import find_executable
    from harness.errors import KanewtError

    try:
        exe = find_executable()
    except KanewtError as exc:
        pytest.skip(str(exc))
    fst = folder / FST
    replace_lines(fst, "TMax", None, ["0.02 TMax"])
    return subprocess.run([str(exe), fst.name], cwd=folder, capture_output=True, text=True, timeout=300)


@pytest.mark.parametrize("edits", [WITHOUT, INSTEAD], ids=["without the optional lines", "legacy and alternatives"])
def test_openfast_reads_the_edited_deck(deck_dir: Path, nrel5mw_fst: Path, edits: list[tuple]) -> None:
    """All edits of a list at once (each legacy line replaces its new spelling: OpenFAST refuses both)."""
    _apply(deck_dir, edits)
    _same_deck(nrel5mw_fst, deck_dir / FST)
    done = _run_openfast(deck_dir)
    assert done.returncode == 0, done.stdout[-2000:] + done.stderr[-2000:]
    assert "OpenFAST terminated normally" in done.stdout + done.stderr
