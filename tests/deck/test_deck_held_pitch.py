"""kanewt's reader gives the pitch OpenFAST uses: with PCMode = 0 ServoDyn holds the blades at PitNeut
(ServoDyn.f90, Pitch_CalcOutput), not at ElastoDyn's BlPitch, so a deck where the two differ is refused with
both values."""

from __future__ import annotations

import dataclasses
import re
from pathlib import Path

import pytest

from harness.deck.reader import read_deck
from harness.deck.writer import write_deck
from harness.errors import DeckError
from harness.spec import default_spec
from harness.spec.cases import Initial, case_from_deck, get_case


def _pitched_deck(folder: Path, pitch: float) -> Path:
    case = dataclasses.replace(get_case("rated_steady"), initial=Initial(BlPitch=pitch, RotSpeed=12.1))
    return write_deck(default_spec(), case, folder)


def _set_pitneut(servodyn: Path, blade: int, value: str) -> int:
    lines = servodyn.read_text().splitlines()
    k = next(i for i, line in enumerate(lines) if re.search(rf"\bPitNeut\({blade}\)", line))
    lines[k] = f"{value}   PitNeut({blade})"
    servodyn.write_text("\n".join(lines) + "\n")
    return k + 1


def test_equal_pitches_give_that_pitch(tmp_path: Path) -> None:
    deck = read_deck(_pitched_deck(tmp_path, 11.5))
    assert case_from_deck(deck.case).initial.BlPitch == 11.5


def test_pitneut_other_than_blpitch_is_refused_naming_both(tmp_path: Path) -> None:
    fst = _pitched_deck(tmp_path, 11.5)
    line = _set_pitneut(tmp_path / "kanewt_ServoDyn.dat", 2, "0.0")
    with pytest.raises(DeckError) as err:
        read_deck(fst)
    msg = str(err.value)
    assert msg.startswith(f"{tmp_path / 'kanewt_ServoDyn.dat'}:{line - 1}:")  # the PitNeut(1) line
    assert "BlPitch = 11.5 deg" in msg and "PitNeut = [11.5, 0.0, 11.5] deg" in msg
    assert "kanewt_ElastoDyn.dat" in msg and "\n" not in msg


def test_without_servodyn_elastodyn_pitch_holds(tmp_path: Path) -> None:
    """CompServo = 0: no ServoDyn command, ElastoDyn keeps BlPitch, whatever the (unread) ServoDyn file says."""
    fst = _pitched_deck(tmp_path, 4.0)
    _set_pitneut(tmp_path / "kanewt_ServoDyn.dat", 1, "9.0")
    text = fst.read_text()
    assert re.search(r"^1\s+CompServo", text, re.MULTILINE)
    fst.write_text(re.sub(r"^1(\s+CompServo)", r"0\1", text, flags=re.MULTILINE))
    assert read_deck(fst).case.initial["BlPitch"] == 4.0
