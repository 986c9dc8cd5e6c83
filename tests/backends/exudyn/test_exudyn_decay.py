"""Exudyn backend, check 1: free decays (parked and spinning) against OpenFAST and kane_native.

NRMSE = RMS(exudyn - reference) / (max - min of the reference over its whole record); tolerance 3 % for the
six paper channels, dominant frequencies within 1 %. The default run simulates the first 20 s; the nightly
run the full 60 s records.
"""

from __future__ import annotations

import numpy as np
import pytest

from harness.results.reference import load_reference
from harness.run.registry import available_backends
from harness.verify.channels import PAPER_CHANNELS
from harness.verify.metrics import nrmse
from harness.verify.spectra import dominant_frequency

pytest.importorskip("exudyn")

CASES = ("free_decay_parked", "free_decay_spinning")
CI_SECONDS = 20.0
NRMSE_TOL = 0.03
FREQ_TOL = 0.01


def _compare(res, ref, ref_range_source) -> list[str]:
    """Failures of the NRMSE and dominant-frequency checks of ``res`` against ``ref`` (same time grid)."""
    n = res.time.size
    assert np.allclose(res.time, ref.time[:n], atol=1e-9)
    failures = []
    for ch in PAPER_CHANNELS:
        r = ref[ch][:n]
        value = nrmse(res[ch], r, float(np.ptp(ref_range_source[ch])))
        if not value <= NRMSE_TOL:
            failures.append(f"{ch}: NRMSE {100 * value:.2f} % > {100 * NRMSE_TOL:.0f} %")
        f_x, f_r = dominant_frequency(res[ch], 0.01), dominant_frequency(r, 0.01)
        if not abs(f_x - f_r) <= FREQ_TOL * f_r:
            failures.append(f"{ch}: dominant frequency {f_x:.4f} Hz vs {f_r:.4f} Hz")
    return failures


@pytest.fixture(scope="module", params=CASES)
def decay(request, simulated):
    """The first 20 s (the gates' record, simulated once per session)."""
    return request.param, simulated("exudyn", request.param, CI_SECONDS)


def test_free_decay_matches_openfast(decay) -> None:
    case_name, res = decay
    ref = load_reference(case_name)
    failures = _compare(res, ref, ref)
    assert not failures, f"{case_name}: " + "; ".join(failures)


def test_free_decay_matches_kane_native(decay, simulated) -> None:
    if "kane_native" not in available_backends():
        pytest.skip("backend kane_native is not registered")
    case_name, res = decay
    kane = simulated("kane_native", case_name, CI_SECONDS)
    failures = _compare(res, kane, kane)
    assert not failures, f"{case_name} vs kane_native: " + "; ".join(failures)


def test_spinning_decay_conserves_what_it_should(simulated) -> None:
    """Without generator torque and aerodynamics the rotor speed only oscillates about its initial value (the
    drivetrain damper acts on the twist rate), and the generator turns at GBRatio times the LSS speed (the
    spinning case only: the parked rotor does not turn)."""
    res = simulated("exudyn", "free_decay_spinning", CI_SECONDS)
    assert np.mean(res["RotSpeed"]) == pytest.approx(12.1, rel=0.002)
    assert res["GenSpeed"] == pytest.approx(97.0 * res["LSSGagVxa"], rel=1e-12)


@pytest.mark.nightly
@pytest.mark.parametrize("case_name", CASES)
def test_free_decay_full_record(case_name: str, simulated) -> None:
    res = simulated("exudyn", case_name, 60.0)
    ref = load_reference(case_name)
    failures = _compare(res, ref, ref)
    if "kane_native" in available_backends():
        kane = simulated("kane_native", case_name, 60.0)
        failures += [f"vs kane_native: {f}" for f in _compare(res, kane, kane)]
    assert not failures, f"{case_name}: " + "; ".join(failures)
