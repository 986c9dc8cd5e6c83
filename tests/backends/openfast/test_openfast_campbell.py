"""The openfast backend's Campbell capability: the CalcSteady linearization deck, the stored reference points
it produced (reference/campbell), and live runs when an OpenFAST executable is found."""

from __future__ import annotations

import datetime as _dt
import json
import os
import re
from pathlib import Path

import numpy as np
import pytest

from backends.openfast import campbell as ofc
from harness.deck.writer import write_deck
from harness.errors import CaseError, KanewtError, SimulationError
from harness.run.campbell import campbell_case
from harness.spec import default_spec, spec_hash
from harness.spec.case_compare import physics_difference
from harness.spec.cases import get_case
from harness.verify.campbell import FREQ_TXT, REFERENCE_DIR, load_reference, read_freq_txt, reference_path

CASE = "free_decay_parked"


def _fst_values(path: Path) -> dict[str, str]:
    """``NAME -> value`` of every ``value NAME - description`` line of an OpenFAST input file."""
    out = {}
    for line in path.read_text().splitlines():
        m = re.match(r'^\s*("[^"]*"|\S+)\s+([A-Za-z_][\w()]*)\s', line + " ")
        if m:
            out[m.group(2)] = m.group(1).strip('"')
    return out


def _executable() -> str | None:
    from backends.openfast.executable import find_executable

    try:
        return str(find_executable())
    except KanewtError:
        return None


needs_openfast = pytest.mark.skipif(_executable() is None, reason="no OpenFAST executable (set KANEWT_OPENFAST "
                                    "or put openfast on PATH)")


@pytest.mark.parametrize("rpm", [0.0, 6.0])
def test_linearization_deck(tmp_path: Path, rpm: float) -> None:
    ccase = campbell_case(get_case(CASE), rpm).with_sim(tmax=1200.0, dt_out=1.0)
    fst = write_deck(default_spec(), ccase, tmp_path, root="kanewt", outlist=ofc.OUT_CHANNELS,
                     overrides=ofc.linearization_overrides(36, 1200.0, parked=rpm == 0))
    main, ed, srv = (_fst_values(fst.parent / name) for name in ("kanewt.fst", "kanewt_ElastoDyn.dat",
                                                                  "kanewt_ServoDyn.dat"))
    assert main["Linearize"] == "True" and main["CompAero"] == "0"
    assert main["CalcSteady"] == ("False" if rpm == 0 else "True")
    assert main["NLinTimes"] == ("1" if rpm == 0 else "36")
    assert main["TrimCase"] == "3" and float(main["TrimTol"]) == 1e-4
    assert float(main["Twr_Kdmp"]) == 0.0 and float(main["Bld_Kdmp"]) == 0.0
    assert main["LinInputs"] == "0" and main["LinOutputs"] == "0" and main["OutFmt"] == "ES15.7E2"
    assert ed["GenDOF"] == "False" and float(ed["RotSpeed"]) == rpm
    assert all(float(ed[k]) == 0.0 for k in ("OoPDefl", "IPDefl", "TTDspFA", "TTDspSS"))
    assert srv["VSContrl"] == "0"


@pytest.mark.parametrize("path", sorted(REFERENCE_DIR.glob("openfast_*rpm.json")), ids=lambda p: p.name)
def test_stored_reference_points_carry_their_provenance(path: Path) -> None:
    doc = json.loads(path.read_text())
    ref = load_reference(path)
    assert path == reference_path(ref.rpm)
    assert doc["openfast_version"].startswith("v5.") and doc["openfast_commit"] != "unknown"
    assert doc["openfast_precision"] == "double" and doc["spec_hash"] == spec_hash(default_spec())
    assert _dt.datetime.fromisoformat(doc["created"]).year >= 2025
    fst = doc["deck_settings"]["Fst"]
    assert fst["Linearize"] is True and fst["CalcSteady"] is (ref.rpm != 0)
    assert doc["deck_settings"]["ElastoDyn"] == {"GenDOF": False, "RotSpeed": ref.rpm}
    assert ref.n_azimuth == (1 if ref.rpm == 0 else 36) == fst["NLinTimes"]
    assert physics_difference(doc["case_settings"], campbell_case(get_case(CASE), ref.rpm).to_dict()) is None
    f = [m.natural_frequency_hz for m in ref.modes]
    assert len(ref.modes) == 15 and f == sorted(f) and len({m.name for m in ref.modes}) == 15
    if ref.rpm > 0:    # CalcSteady converged: 36 points over one revolution after 450-780 s of marching
        t0, t1 = doc["lin_times_s"]
        assert t0 > 300 and t1 - t0 == pytest.approx(35 / 36 * 60 / ref.rpm, abs=2 * 0.005)


def test_stored_6rpm_point_reproduces_freq_txt_to_its_digits() -> None:
    """The 6 rpm deck kanewt writes makes OpenFAST produce the shared reference's A matrices (checked: identical
    files); its modes round to freq.txt's printed digits (1e-4 Hz, 1e-3 %)."""
    if not FREQ_TXT.is_file():
        pytest.skip(f"OpenFAST Campbell reference not found at {FREQ_TXT}")
    txt, ref = read_freq_txt(FREQ_TXT), load_reference(reference_path(6.0))
    f = np.array([m.natural_frequency_hz for m in ref.modes])
    z = np.array([m.damping_ratio for m in ref.modes])
    assert np.max(np.abs(f - [m.natural_frequency_hz for m in txt.modes])) <= 0.5e-4 + 1e-9
    assert np.max(np.abs(z - [m.damping_ratio for m in txt.modes])) <= 0.5e-5 + 1e-11


def test_forced_linearization_is_refused(tmp_path: Path) -> None:
    (tmp_path / f"{ofc.ROOT}.1.lin").write_text("")
    with pytest.raises(SimulationError, match="no periodic operating point at 6 rpm"):
        ofc._read_series(tmp_path, 36, "at 6 rpm", ["[WARNING] Steady state not found before end of simulation."])


def test_bad_options_are_refused() -> None:
    with pytest.raises(CaseError, match="unknown option"):
        ofc.linearize(default_spec(), get_case(CASE), 6.0, options={"tmx": "10"})
    with pytest.raises(CaseError, match="tmax must be > 0"):
        ofc.linearize(default_spec(), get_case(CASE), 6.0, options={"tmax": "-1"})


@needs_openfast
def test_live_parked_linearization_equals_the_stored_point() -> None:
    """One linearization at t = 0 (a second of wall time): the same program gives the same numbers."""
    lin = ofc.linearize(default_spec(), get_case(CASE), 0.0, 36)
    ref = load_reference(reference_path(0.0))
    assert [m.name for m in lin.modes] == [m.name for m in ref.modes]
    np.testing.assert_allclose([m.natural_frequency_hz for m in lin.modes],
                               [m.natural_frequency_hz for m in ref.modes], rtol=1e-12)
    assert lin.metadata["lin_times_s"] == [0.0]


@pytest.mark.nightly
@needs_openfast
def test_live_6rpm_linearization_reproduces_freq_txt() -> None:
    """The full CalcSteady run (about 560 s simulated, 2.3 min of CPU) through the registry's capability."""
    if not FREQ_TXT.is_file():
        pytest.skip(f"OpenFAST Campbell reference not found at {FREQ_TXT}")
    from harness.run.registry import get_backend

    modes = get_backend("openfast").campbell(default_spec(), get_case(CASE), [6.0], 36,
                                             options={"exe": os.environ.get("KANEWT_OPENFAST") or _executable()})[0]
    txt = read_freq_txt(FREQ_TXT)
    assert np.max(np.abs(np.subtract([m.natural_frequency_hz for m in modes],
                                     [m.natural_frequency_hz for m in txt.modes]))) <= 0.5e-4 + 1e-9
    assert np.max(np.abs(np.subtract([m.damping_ratio for m in modes],
                                     [m.damping_ratio for m in txt.modes]))) <= 0.5e-5 + 1e-11
