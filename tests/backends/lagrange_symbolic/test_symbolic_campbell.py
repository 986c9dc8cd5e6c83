"""The symbolic backends' Campbell capability: their derived equations through the same periodic linearization
(harness.physics.modal.periodic) give kane_native's Campbell point."""

from __future__ import annotations

import numpy as np
import pytest

from backends.kane_native.campbell import periodic_linearization as kane_native_linearization
from backends.lagrange_symbolic.campbell import periodic_linearization
from harness.spec import default_spec
from harness.spec.cases import get_case

CASE = "free_decay_parked"


def _check_against_kane_native(method: str, rpm: float, n_azimuth: int) -> None:
    spec, case = default_spec(), get_case(CASE)
    sym = periodic_linearization(spec, case, rpm, n_azimuth, method=method)
    ref = kane_native_linearization(spec, case, rpm, n_azimuth)
    a, b = sym.modes(), ref.modes()
    assert [m.name for m in a] == [m.name for m in b]
    # measured (kane_se, 12.1 rpm): 3.9e-6 in frequency, 2.4e-7 in damping ratio, 1.6e-7 in the periodic states
    np.testing.assert_allclose([m.natural_frequency_hz for m in a], [m.natural_frequency_hz for m in b], rtol=2e-5)
    np.testing.assert_allclose([m.damping_ratio for m in a], [m.damping_ratio for m in b], atol=2e-6)
    assert np.max(np.abs(sym.operating_point.states - ref.operating_point.states)) < 1e-6


def test_kane_symbolic_campbell_point_equals_kane_native() -> None:
    """12 azimuths at 12.1 rpm (about 5 s with the derivation cached, 15 s without)."""
    _check_against_kane_native("kane_se", 12.1, 12)


def test_registered_capability() -> None:
    from harness.run.registry import get_backend

    for name in ("kane_symbolic", "lagrange_symbolic"):
        assert get_backend(name).campbell is not None


@pytest.mark.nightly
def test_lagrange_symbolic_campbell_point_equals_kane_native() -> None:
    """The Euler-Lagrange derivation (about 3 min to derive the 15-DOF model the first time)."""
    _check_against_kane_native("lagrange_se", 12.1, 12)
