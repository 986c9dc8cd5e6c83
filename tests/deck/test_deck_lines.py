"""OpenFAST line conventions of harness.deck.lines (NWTC_IO ReadVar / ParseAry behaviour)."""

from __future__ import annotations

from pathlib import Path

import pytest

from harness.deck.lines import DeckFile, to_bool, to_float, to_float_or_default, to_int, tokens
from harness.errors import DeckError


def test_tokens_keep_quoted_strings_and_split_on_commas() -> None:
    assert tokens('"Airfoils/DU 21.dat"   AFNames  - comment') == ['"Airfoils/DU 21.dat"', "AFNames", "-",
                                                                  "comment"]
    assert tokens("0, 0, 0 NacCenB") == ["0", "0", "0", "NacCenB"]


@pytest.mark.parametrize(("text", "value"), [("63", 63.0), ("2.60789E+06", 2.60789e6), ("1.5D3", 1500.0),
                                             ("-5.0191", -5.0191), ('"0.25"', 0.25)])
def test_to_float(text: str, value: float) -> None:
    assert to_float(text) == value


@pytest.mark.parametrize("text", ["abc", "nan", "inf", "1.2.3", ""])
def test_to_float_rejects(text: str) -> None:
    with pytest.raises(ValueError):
        to_float(text)


def test_to_int_and_default() -> None:
    assert to_int("17") == 17 and to_int("3.0") == 3
    with pytest.raises(ValueError):
        to_int("17.5")
    assert to_float_or_default('"DEFAULT"') is None and to_float_or_default("5e-10") == 5e-10


@pytest.mark.parametrize(("text", "value"), [("True", True), ("T", True), ("true", True), ('"F"', False),
                                             ("false", False), (".FALSE.", False)])
def test_to_bool(text: str, value: bool) -> None:
    assert to_bool(text) is value


def test_deckfile_checks_names_and_skips_separators(tmp_path: Path) -> None:
    path = tmp_path / "x.dat"
    path.write_text("--- header ---\ntitle line\n---- SECTION ----\n\n! comment\n 3   NumBl  - blades\n"
                    "0.1, 0.2, 0.3  Vals\n")
    d = DeckFile(path)
    assert d.title == "title line"
    assert d.integer("NumBl") == 3
    assert d.line("NumBl") == 6 and d.line("numbl") == 6
    assert d.values("Vals", 3, to_float) == [0.1, 0.2, 0.3]
    with pytest.raises(DeckError) as info:
        d.real("Next")
    assert (info.value.line, info.value.expected) == (8, "variable 'Next'")
    assert "end of file" in info.value.found


def test_deckfile_too_few_values(tmp_path: Path) -> None:
    path = tmp_path / "x.dat"
    path.write_text("h\nt\n0.1, 0.2  Vals\n")
    with pytest.raises(DeckError) as info:
        DeckFile(path).values("Vals", 3, to_float)
    assert (info.value.line, info.value.expected) == (3, "3 value(s) before 'Vals'")


def test_deckfile_require(tmp_path: Path) -> None:
    path = tmp_path / "x.dat"
    path.write_text("h\nt\n2 UA_Mod\n")
    with pytest.raises(DeckError) as info:
        DeckFile(path).require("UA_Mod", to_int, 0, "UA_Mod = 0")
    assert (info.value.line, info.value.expected, info.value.found) == (3, "UA_Mod = 0", "2")
