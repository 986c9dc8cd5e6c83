"""InflowWind's own output in the OpenFAST v5 reference runs, reproduced over the whole record.

``Wind1VelX/Y/Z`` are InflowWind's velocities at the fixed inertial point (WindVxiList,
WindVyiList, WindVziList) = (0, 0, 90) m of each case's ``deck/InflowWind.dat``; the wind file sits
beside ``case.json``.  OpenFAST evaluates the output at t = n DT (DT = 0.005 s).

Tolerance, from the file format: ``FAST_Subs.f90, WriteOutputToFile`` writes the text output with
``WrNumAryFileNR(..., REAL(OutputAry, SiKi), "ES15.7E2")``, i.e. the double-precision value is first
rounded to single precision, then printed with 8 significant digits.  So the exact statement is
``format(float32(v), ".7E") == the file's text``, asserted for every sample.  Numerically this is
|v - v_file| <= ulp32(v)/2 + 10^(e-7)/2 (e the decimal exponent): 9.8e-7 m/s below 16 m/s, where the
issue's 1e-6 target holds, and up to 1.45e-6 m/s between 16 and 32 m/s (the 16 m/s case), where no
double-precision value can be checked to 1e-6 against a float32-rounded output.
"""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pytest

from harness.physics.inflow import wind_field_from_case
from harness.results import read_out

CASES = ("turb_8ms_vs", "turb_16ms_rosco", "rosco_step")
CHANNELS = ("Wind1VelX", "Wind1VelY", "Wind1VelZ")
DT = 0.005


def _deck_value(inflow_dat: Path, name: str) -> str:
    for line in inflow_dat.read_text().splitlines():
        fields = line.split()
        if len(fields) >= 2 and fields[1] == name:
            return fields[0].strip('"')
    raise AssertionError(f"{inflow_dat}: no {name}")


def _case_setup(shared: Path, case: str):
    folder = shared / "reference" / "openfast" / case
    if not (folder / f"{case}.out.gz").is_file():
        pytest.skip(f"reference run {case} not found in {folder}")
    wind = json.loads((folder / "case.json").read_text())["wind"]
    inflow = folder / "deck" / "InflowWind.dat"
    point = [float(_deck_value(inflow, n)) for n in ("WindVxiList", "WindVyiList", "WindVziList")]
    assert float(_deck_value(inflow, "PropagationDir")) == 0.0
    field = wind_field_from_case(wind["type"], file=wind["file"], base_dir=folder,
                                 ref_height=wind.get("ref_height", 90.0), ref_length=wind.get("ref_length"))
    return folder, field, np.array(point)


@pytest.fixture(scope="module", params=CASES)
def reproduced(request, shared_dir: Path):
    case = request.param
    folder, field, point = _case_setup(shared_dir, case)
    res = read_out(folder / f"{case}.out.gz")
    time = np.asarray(res["Time"])
    steps = np.rint(time / DT).astype(np.int64)
    assert np.allclose(steps * DT, time, atol=5e-5)
    ref = np.stack([np.asarray(res[c]) for c in CHANNELS], axis=-1)
    mine = np.array([field.velocity(n * DT, point) for n in steps])
    return case, folder, mine, ref


def _file_text(folder: Path, case: str) -> list[list[str]]:
    """The Wind1VelX/Y/Z fields of every data row, as printed by OpenFAST."""
    import gzip

    lines = gzip.decompress((folder / f"{case}.out.gz").read_bytes()).decode("latin-1").splitlines()
    names_row = next(i for i, ln in enumerate(lines) if ln.split() and ln.split()[0] == "Time")
    names = lines[names_row].split()
    cols = [names.index(c) for c in CHANNELS]
    rows = [ln.split() for ln in lines[names_row + 2:] if re.match(r"\s*[-\d]", ln)]
    return [[r[c] for c in cols] for r in rows]


def test_whole_record_is_the_same_field(reproduced) -> None:
    """Every sample: the float32-rounded value prints exactly as OpenFAST printed it."""
    case, folder, mine, _ = reproduced
    text = _file_text(folder, case)
    assert len(text) == mine.shape[0] == 10001
    mismatches = [(i, c, f"{np.float32(mine[i, c]):.7E}", text[i][c]) for i in range(mine.shape[0]) for c in range(3)
                  if f"{np.float32(mine[i, c]):.7E}" != text[i][c]]
    assert not mismatches, f"{case}: {len(mismatches)} samples differ, first {mismatches[:3]}"


def test_error_within_output_resolution(reproduced) -> None:
    """|v - v_file| <= ulp32/2 + decimal half unit (see the module docstring), and 1e-6 below 16 m/s."""
    case, _, mine, ref = reproduced
    err = np.abs(mine - ref)
    decimal_half = 0.5 * 10.0 ** (np.floor(np.log10(np.maximum(np.abs(ref), 1e-30))) - 7)
    float32_half = 0.5 * np.spacing(np.abs(ref).astype(np.float32)).astype(np.float64)
    assert np.all(err <= decimal_half + float32_half + 1e-12), f"{case}: max error {err.max(axis=0)}"
    slow = np.abs(ref) < 16.0
    assert np.all(err[slow] <= 1e-6), f"{case}: max error below 16 m/s {err[slow].max():.3g} m/s"
    if case == "turb_8ms_vs":
        assert np.abs(ref[:, 0]).max() < 16.0  # so the Wind1VelX 1e-6 target holds on the whole record
        assert err[:, 0].max() <= 1e-6


def test_record_is_not_trivial(reproduced) -> None:
    """The comparison exercises interpolation: the wind varies by metres per second over the record."""
    case, _, _, ref = reproduced
    assert np.ptp(ref[:, 0]) > 4.0, case
    if case != "rosco_step":
        assert np.ptp(ref[:, 1]) > 1.0 and np.ptp(ref[:, 2]) > 0.5, case
