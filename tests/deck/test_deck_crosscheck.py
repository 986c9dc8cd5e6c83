"""kanewt's strict deck reader against OpenFAST's own Python reader (openfast_io) on the shared NREL 5MW deck:
every value kanewt reads agrees with openfast_io, except the blade table, which openfast_io 5.0.0 reads by
column position while ElastoDyn reads it by column name (ElastoDyn_IO.f90, ReadBladeFile/GetBldTbleCols)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from harness.deck.crosscheck import crosscheck, openfast_io_fields, read_fst_vt
from harness.deck.reader import read_deck
from harness.spec.model import iter_fields

#: The NREL 5MW Blade.dat has PitchAxis as its second column; openfast_io takes columns 2-5 as StrcTwst..FlpStff.
MISREAD_BY_POSITION = ("blade.BMassDen", "blade.EdgStff", "blade.FlpStff", "blade.StrcTwst")


def test_kanewt_and_openfast_io_agree_on_the_shared_deck(nrel5mw_fst: Path) -> None:
    diffs = crosscheck(nrel5mw_fst, rtol=1e-12)
    assert sorted(d.split(":")[0] for d in diffs) == sorted(MISREAD_BY_POSITION)


def test_every_kanewt_field_is_compared(nrel5mw_fst: Path) -> None:
    """The comparison covers the whole spec (iter_fields) and the case, not a sample of it."""
    theirs = openfast_io_fields(nrel5mw_fst)
    spec_fields = {n for n, _, _ in iter_fields(read_deck(nrel5mw_fst).spec)}
    assert spec_fields <= set(theirs)
    unread = {n for n in spec_fields if theirs[n] is None}
    assert unread == {"name", "blade.PitchAxis"}
    assert {"case.initial.RotSpeed", "case.dofs.YawDOF", "case.wind.speed", "case.sim.dt_out"} <= set(theirs)
    assert len(spec_fields) > 90


def test_openfast_io_blade_columns_are_kanewt_columns_shifted_by_one(nrel5mw_fst: Path) -> None:
    """The only disagreement is exactly the column shift: openfast_io's StrcTwst BMassDen FlpStff EdgStff are
    kanewt's (and ElastoDyn's) PitchAxis StrcTwst BMassDen FlpStff."""
    blade = read_deck(nrel5mw_fst).spec.blade
    edb = read_fst_vt(nrel5mw_fst)["ElastoDynBlade"]
    mine = [blade.PitchAxis, blade.StrcTwst, blade.BMassDen, blade.FlpStff]
    theirs = [edb["StrcTwst"], edb["BMassDen"], edb["FlpStff"], edb["EdgStff"]]
    for a, b in zip(mine, theirs, strict=True):
        np.testing.assert_allclose(np.asarray(b, dtype=float), a, rtol=1e-12, atol=0)
    np.testing.assert_allclose(np.asarray(edb["BlFract"], dtype=float), blade.BlFract, rtol=1e-12, atol=0)
    assert float(blade.BMassDen[0]) == 678.935 and float(blade.PitchAxis[2]) == 0.25049  # Blade.dat row values
