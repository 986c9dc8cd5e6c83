"""Exudyn backend, check 3: parked natural frequencies from Exudyn's constrained eigenvalue solver.

``ComputeODE2Eigenvalues(ignoreAlgebraicEquations=False)`` (undamped, projected onto the constraint null
space) about the parked operating point, compared with kane_native's linearization (``kanewt modes``)
within 1 %, and with the spectral peaks of the OpenFAST parked decay within 1 %.
"""

from __future__ import annotations

import numpy as np
import pytest

from backends.exudyn.modes import linear_modes, prepared_model, undamped_frequencies
from harness.results.reference import load_reference
from harness.run.registry import available_backends, get_backend
from harness.spec import default_spec
from harness.spec.cases import get_case
from harness.verify.spectra import dominant_frequency

pytest.importorskip("exudyn")

FREQ_TOL = 0.01


@pytest.fixture(scope="module")
def parked():
    model = prepared_model(default_spec(), get_case("free_decay_parked"))
    return undamped_frequencies(model), linear_modes(model)


def test_parked_has_fifteen_vibration_modes(parked) -> None:
    freqs, modes = parked
    assert freqs.size == 15            # 15 DOFs with the generator held, none of them a rigid-body motion
    assert len(modes) == 15
    damped = np.array([m.frequency_hz for m in modes])
    # |lambda| of the damped modes equals the undamped frequency up to second order in the damping
    assert damped == pytest.approx(freqs, rel=1e-3)
    assert all(0.0 < m.damping_ratio < 0.05 for m in modes)


def test_parked_frequencies_match_kane_native(parked) -> None:
    backends = available_backends()
    if "kane_native" not in backends or backends["kane_native"].modes is None:
        pytest.skip("kane_native with a linearization is not registered")
    freqs, modes = parked
    kane = get_backend("kane_native").modes(default_spec(), get_case("free_decay_parked"))
    f_k = np.array([m.frequency_hz for m in kane])
    assert f_k.size == freqs.size
    assert freqs == pytest.approx(f_k, rel=FREQ_TOL)
    # the damping ratios (ElastoDyn's structural damping through the coupled modes) agree too
    z_x = np.array([m.damping_ratio for m in modes])
    z_k = np.array([m.damping_ratio for m in kane])
    assert z_x == pytest.approx(z_k, rel=0.05)


#: (channel, band in Hz) of clear peaks in the OpenFAST parked decay: tower FA1, SS1, collective and
#: asymmetric flap, edge, drivetrain-edge, flap 2, tower 2 (the two first tower modes, 0.01 Hz apart, are
#: taken from the channel each one dominates; a 60 s record cannot separate them in one spectrum)
OPENFAST_PEAKS = (("TTDspFA", (0.2, 0.5)), ("TTDspSS", (0.2, 0.5)), ("OoPDefl1", (0.6, 0.8)),
                  ("IPDefl1", (0.6, 0.8)), ("IPDefl1", (0.9, 1.3)), ("LSSTipVxa", (0.5, 0.65)),
                  ("NacYaw", (0.9, 1.3)), ("OoPDefl1", (1.5, 2.5)), ("Q_TSS2", (2.5, 3.5)))


def test_parked_frequencies_match_openfast_decay_peaks(parked) -> None:
    """Each clear spectral peak of the OpenFAST parked decay (60 s) lies within 1 % of an Exudyn mode."""
    freqs, _ = parked
    ref = load_reference("free_decay_parked")
    for ch, (lo, hi) in OPENFAST_PEAKS:
        f = dominant_frequency(ref[ch], 0.01, fmin=lo, fmax=hi, window="blackmanharris")
        nearest = freqs[np.argmin(np.abs(freqs - f))]
        assert abs(nearest - f) <= FREQ_TOL * f, f"{ch}: OpenFAST {f:.4f} Hz, nearest mode {nearest:.4f} Hz"
