"""The OpenFAST reference-case decks (shared/reference/openfast/<case>/deck/).

Those folders hold only the files that change between cases; the blade, tower, AeroDyn-blade and airfoil
files live in shared/nrel5mw/. Read as they are, the decks must fail with a clear error naming the missing
blade file; completed with the shared turbine files they must give the default turbine and the built-in
cases.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from pathlib import Path

import pytest

from harness.cli import main
from harness.deck.reader import read_deck
from harness.errors import DeckError
from harness.spec import default_spec
from harness.spec.cases import case_from_deck, get_case
from harness.spec.model import compare_specs


def bldfile_line(elastodyn: Path) -> int:
    for i, line in enumerate(elastodyn.read_text().splitlines(), start=1):
        if line.split()[1:2] == ["BldFile(1)"]:
            return i
    raise AssertionError(f"no BldFile(1) line in {elastodyn}")


def test_reference_deck_alone_names_the_missing_blade_file(shared_dir: Path, reference_case: str) -> None:
    case = reference_case
    deck = shared_dir / "reference" / "openfast" / case / "deck"
    with pytest.raises(DeckError) as info:
        read_deck(deck / "case.fst")
    err = info.value
    assert Path(err.file) == deck / "ElastoDyn.dat"
    assert err.line == bldfile_line(deck / "ElastoDyn.dat")
    assert err.expected == "the blade file named by 'BldFile(1)' to exist"
    assert err.found == f"no file {deck / 'Blade.dat'}"


def test_reference_deck_alone_through_the_cli(shared_dir: Path, capsys: pytest.CaptureFixture[str]) -> None:
    deck = shared_dir / "reference" / "openfast" / "rated_steady" / "deck"
    assert main(["spec", "show", "--deck", str(deck / "case.fst")]) == 2
    out, err = capsys.readouterr()
    assert out == "" and "Traceback" not in err
    assert err.count("\n") == 1 and str(deck / "Blade.dat") in err and "BldFile(1)" in err


def test_completed_reference_deck_gives_the_builtin_case(reference_deck: Callable[[str], Path],
                                                         reference_case: str) -> None:
    case = reference_case
    got = case_from_deck(read_deck(reference_deck(case)).case)
    want = get_case(case)
    if not want.aero_enabled:
        # Without aerodynamics (CompInflow = 0) the deck has no wind; the case file keeps the default wind,
        # which nothing reads when aero is off.
        assert not got.aero_enabled and got.wind.speed == 0.0
        got = dataclasses.replace(got, wind=want.wind)
        # The free-decay decks' AeroDyn files (never run: CompAero = 0) list output nodes 1-9; the built-in cases
        # keep the nodes of the cases with aerodynamics.
        assert got.outputs.blade_nodes == tuple(range(1, 10))
        got = dataclasses.replace(got, outputs=want.outputs)
    assert dataclasses.replace(got, name=case) == want


def test_completed_reference_deck_gives_the_default_turbine(reference_deck: Callable[[str], Path],
                                                            reference_case: str) -> None:
    case = reference_case
    spec = read_deck(reference_deck(case)).spec
    diffs = compare_specs(default_spec(), dataclasses.replace(spec, name=default_spec().name), rtol=1e-12)
    if case.startswith("free_decay"):
        # The free-decay decks never switch the generator on (ServoDyn TimGenOn = 9999.9 s, VSContrl = 0).
        assert [d.split(":")[0] for d in diffs] == ["generator.TimGenOn"]
        assert spec.generator.TimGenOn == 9999.9
    else:
        assert diffs == []
