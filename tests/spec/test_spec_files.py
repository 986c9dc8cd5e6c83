"""kanewt's turbine file format (turbine.toml + CSV tables): exact round trip and precise errors."""

from __future__ import annotations

import dataclasses
import re
from pathlib import Path

import numpy as np
import pytest

from harness.errors import SpecError
from harness.run.inputs import load_spec
from harness.spec import default_spec, default_spec_dir, spec_hash
from harness.spec.files import read_spec, write_spec
from harness.spec.model import compare_specs


@pytest.fixture
def written(tmp_path: Path) -> Path:
    """The default spec written to a fresh folder; returns its turbine.toml."""
    return write_spec(default_spec(), tmp_path / "turbine")


def edit(path: Path, old: str, new: str) -> None:
    """Replace the single occurrence of ``old`` in ``path``."""
    text = path.read_text()
    assert text.count(old) == 1, f"{old!r} occurs {text.count(old)} times in {path}"
    path.write_text(text.replace(old, new))


def line_number(path: Path, start: str) -> int:
    """1-based number of the first line of ``path`` that starts with ``start``."""
    for i, line in enumerate(path.read_text().splitlines(), start=1):
        if line.startswith(start):
            return i
    raise AssertionError(f"no line starting with {start!r} in {path}")


# ----------------------------------------------------------------------------------------- round trip
def test_round_trip_is_exact(written: Path) -> None:
    back = read_spec(written)
    assert compare_specs(default_spec(), back, rtol=0.0) == []
    assert back.name == default_spec().name
    assert spec_hash(back) == spec_hash(default_spec())


def test_round_trip_of_awkward_floats_is_exact(tmp_path: Path) -> None:
    """Numbers with 17 significant digits, tiny and huge exponents survive write + read bit for bit."""
    s = default_spec()
    blade = dataclasses.replace(s.blade, BMassDen=s.blade.BMassDen * np.pi,
                                FlpStff=s.blade.FlpStff * 1.0e-7 / 3.0)
    masses = dataclasses.replace(s.masses, HubIner=1.0 / 3.0 * 1e5, GenIner=5e-324 + 534.116)
    tower = dataclasses.replace(s.tower, TwFAStif=s.tower.TwFAStif * (1 + 2**-52))
    spec = s.replace(name='NREL "5MW" \\ copy', blade=blade, masses=masses, tower=tower)
    back = read_spec(write_spec(spec, tmp_path / "t"))
    assert compare_specs(spec, back, rtol=0.0) == []
    assert back.name == spec.name
    np.testing.assert_array_equal(back.blade.FlpStff, spec.blade.FlpStff)


def test_write_then_read_embedded_default_files_match(written: Path) -> None:
    """The embedded default is itself a kanewt turbine folder written by write_spec: same CSV bytes."""
    for name in ("blade_structure.csv", "tower_structure.csv", "aero_blade.csv", "airfoils/DU21_A17.csv"):
        assert (written.parent / name).read_bytes() == (default_spec_dir() / name).read_bytes(), name


def test_read_spec_accepts_the_folder(written: Path) -> None:
    assert compare_specs(read_spec(written.parent), read_spec(written), rtol=0.0) == []


def test_load_spec_validates_but_read_spec_does_not(tmp_path: Path) -> None:
    s = default_spec()
    bad = s.replace(masses=dataclasses.replace(s.masses, HubMass=-1.0))
    path = write_spec(bad, tmp_path / "bad")
    assert read_spec(path).masses.HubMass == -1.0
    with pytest.raises(SpecError, match=r"masses\.HubMass: must be > 0"):
        load_spec(path)


# ----------------------------------------------------------------------------------------- TOML errors
@pytest.mark.parametrize(("old", "new", "message"), [
    ("TipRad = 63.0", "TipRad = 63.0\nTipRadius = 63.0", r"\[rotor\] unknown key\(s\) TipRadius"),
    ("HubRad = 1.5  #", "#", r"\[rotor\] missing key\(s\) HubRad"),
    ('name = "NREL 5MW land-based"', 'name = "NREL 5MW land-based"\ncolour = "white"',
     r"unknown top-level key\(s\) colour"),
    ('format = "kanewt-turbine/1"', 'format = "kanewt-turbine/2"', r'expected format = "kanewt-turbine/1"'),
    ("TipRad = 63.0", 'TipRad = "63"', r"\[rotor\] TipRad: expected a number, found '63'"),
    ("NumBl = 3", "NumBl = 3.0", r"\[rotor\] NumBl: expected an integer, found 3.0"),
    ("TipLoss = true", "TipLoss = 1", r"\[aero\] TipLoss: expected true/false, found 1"),
    ("PreCone = [-2.5, -2.5, -2.5]", "PreCone = [-2.5, -2.5]",
     r"\[rotor\] PreCone: expected 3 values, found 2"),
    ("PreCone = [-2.5, -2.5, -2.5]", "PreCone = [-2.5, true, -2.5]",
     r"\[rotor\] PreCone: expected a list of numbers"),
    ('table = "blade_structure.csv"', 'table = "blade.csv"',
     r"\[blade\] table: table file .*blade\.csv not found"),
    ('table = "blade_structure.csv"', "table = 7", r"\[blade\] table: expected a file name string, found 7"),
    ("TipRad = 63.0", "TipRad = = 63.0", r"not valid TOML"),
])
def test_toml_errors_name_the_key(written: Path, old: str, new: str, message: str) -> None:
    edit(written, old, new)
    with pytest.raises(SpecError, match=message) as info:
        read_spec(written)
    assert str(written) in str(info.value)


def test_missing_section(written: Path) -> None:
    text = written.read_text()
    start, end = text.index("[yaw]"), text.index("[generator]")
    written.write_text(text[:start] + text[end:])
    with pytest.raises(SpecError, match=r"missing section \[yaw\]"):
        read_spec(written)


def test_airfoil_entry_with_extra_key(written: Path) -> None:
    edit(written, 'name = "DU21_A17"', 'name = "DU21_A17"\nre = 0.75')
    msg = r"\[\[airfoils\]\] entry 7 must have exactly the keys name and table"
    with pytest.raises(SpecError, match=msg):
        read_spec(written)


def test_no_airfoils(written: Path) -> None:
    text = written.read_text()
    written.write_text(text[: text.index("[[airfoils]]")])
    with pytest.raises(SpecError, match=r"no \[\[airfoils\]\] entries"):
        read_spec(written)


def test_missing_turbine_file(tmp_path: Path) -> None:
    with pytest.raises(SpecError, match="turbine file not found"):
        read_spec(tmp_path / "nothing")


# ------------------------------------------------------------------------------------------ CSV errors
def test_csv_non_numeric_value_names_file_and_line(written: Path) -> None:
    csv = written.parent / "tower_structure.csv"
    lineno = line_number(csv, "0.5,")
    edit(csv, "\n0.5,", "\n0.5x,")
    with pytest.raises(SpecError, match=re.escape(f"{csv}:{lineno}: expected numbers, found '0.5x,")):
        read_spec(written)


def test_csv_wrong_value_count_names_file_and_line(written: Path) -> None:
    csv = written.parent / "airfoils" / "DU30_A17.csv"
    lines = csv.read_text().splitlines()
    lines[5] = lines[5].rsplit(",", 1)[0]  # drop the cm value of data row 4 (line 6)
    csv.write_text("\n".join(lines) + "\n")
    with pytest.raises(SpecError, match=re.escape(f"{csv}:6: expected 4 values, found 3")):
        read_spec(written)


def test_csv_missing_column_names_it(written: Path) -> None:
    csv = written.parent / "blade_structure.csv"
    edit(csv, "BMassDen,", "BMass,")
    with pytest.raises(SpecError, match=re.escape(f"{csv}:1: expected columns") + ".*missing BMassDen"):
        read_spec(written)


def test_csv_without_rows(written: Path) -> None:
    csv = written.parent / "aero_blade.csv"
    csv.write_text("\n".join(csv.read_text().splitlines()[:2]) + "\n")
    with pytest.raises(SpecError, match=re.escape(f"{csv}: expected at least one data row")):
        read_spec(written)


def test_csv_empty_file(written: Path) -> None:
    csv = written.parent / "aero_blade.csv"
    csv.write_text("")
    with pytest.raises(SpecError, match=re.escape(f"{csv}:1: expected a header line")):
        read_spec(written)
