"""The periodic operating point and linearization (harness.physics.modal.periodic) on kane_native at 6 rpm.

Newton shooting over a third of a revolution with the blade permutation must give the periodic orbit of the
whole revolution, independent of the RK4 step and of the number of azimuths, and the same orbit OpenFAST's
``CalcSteady`` marched to (the operating points stored in the shared ``.lin`` files).
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from backends.kane_native.campbell import periodic_linearization, rotor_model
from backends.kane_native.simulate import build
from harness.errors import CaseError
from harness.physics.modal import periodic
from harness.physics.modal.floquet import periodic_interpolant
from harness.physics.modal.lin_files import read_lin_series
from harness.run.campbell import campbell_case
from harness.spec import default_spec
from harness.spec.cases import get_case
from harness.spec.dofs import DOF_NAMES, NDOF

RPM = 6.0
CASE = "free_decay_parked"


@pytest.fixture(scope="module")
def lin6() -> periodic.PeriodicLinearization:
    return periodic_linearization(default_spec(), get_case(CASE), RPM, 36)


def _freqs(lin: periodic.PeriodicLinearization) -> np.ndarray:
    return np.array([m.natural_frequency_hz for m in lin.modes()])


def test_newton_converges_to_a_periodic_orbit(lin6: periodic.PeriodicLinearization) -> None:
    op = lin6.operating_point
    assert op.sectors == 3 and op.iterations <= 8 and op.residual <= periodic.TOLERANCE
    assert op.states.shape == (36, 32) and lin6.a.shape == (36, 30, 30)
    steps = np.diff(np.unwrap(op.azimuths))
    np.testing.assert_allclose(steps, 2 * np.pi / 36, atol=1e-6)        # DrTr twist moves psi by < 1e-6 rad
    np.testing.assert_allclose(op.states[:, 16 + 5], RPM * np.pi / 30, rtol=0, atol=0)   # rotor speed held


def test_third_revolution_shooting_equals_whole_revolution(lin6: periodic.PeriodicLinearization) -> None:
    """Without the blade symmetry (shooting over the whole revolution, P = I) the orbit and modes are the same:
    measured 7e-10 of each state's range and 5e-12 in frequency."""
    setup = build(default_spec(), campbell_case(get_case(CASE), RPM))
    rotor = dataclasses.replace(rotor_model(setup.model), symmetric=False)
    whole = periodic.periodic_linearization(rotor, setup.x0, 36)
    assert whole.operating_point.sectors == 1
    st, st_w = lin6.operating_point.states, whole.operating_point.states
    span = np.maximum(np.ptp(st, axis=0), periodic.FLOOR)
    assert np.max(np.abs(st_w - st) / span) < 1e-7
    np.testing.assert_allclose(_freqs(whole), _freqs(lin6), rtol=1e-9)


def test_step_size_and_azimuth_count_do_not_matter(lin6: periodic.PeriodicLinearization) -> None:
    """Halving the RK4 step: frequencies change by 4e-12 (measured). 20 azimuths (full-revolution shooting, as
    20 is not a multiple of 3) instead of 36: 3.5e-12, since after MBC3 the symmetric rotor's A_NR holds
    only harmonics of 3P and both rectangle rules integrate them exactly."""
    fine = periodic_linearization(default_spec(), get_case(CASE), RPM, 36, max_step=0.005)
    np.testing.assert_allclose(_freqs(fine), _freqs(lin6), rtol=1e-9)
    n20 = periodic_linearization(default_spec(), get_case(CASE), RPM, 20)
    assert n20.operating_point.sectors == 1
    np.testing.assert_allclose(_freqs(n20), _freqs(lin6), rtol=1e-8)


def test_azimuth_variation_after_mbc3_matches_openfast(lin6: periodic.PeriodicLinearization, lin_dir: Path) -> None:
    """A_NR still varies with azimuth through gravity: by 0.266 % of max|A_avg| here, as in OpenFAST's files."""
    from harness.physics.modal.mbc3 import mbc3

    series = read_lin_series(sorted(lin_dir.glob("case.*.lin")))
    of = mbc3(series.a, series.azimuths, series.rotor_speed, series.layout).azimuth_spread()
    assert lin6.mbc().azimuth_spread() == pytest.approx(of, rel=0.02)


def test_operating_point_matches_openfast_calcsteady(lin6: periodic.PeriodicLinearization, lin_dir: Path) -> None:
    """The periodic orbit, interpolated to the azimuths of OpenFAST's saved operating points (the state at the
    first step past each target, up to Omega DT = 0.18 deg late), agrees with them: blade deflections within
    0.1 % of their ranges (measured 0.07 % flap, 0.005 % edge), blade rates within 0.3 % (measured 0.24 %). The
    tower fore-aft DOF differs by 2.1e-4 m: OpenFAST's point still carries the free vibration of the 1st
    fore-aft mode (0.35 % damping) started from zero deflection 550 s earlier, 0.0137 m exp(-zeta omega t) =
    2.7e-4 m, which its TrimTol accepts (and which reaches the flap rates through the coupling); the shooting
    solution has none. The mean tower lean agrees within 0.2 % (measured 0.09 %)."""
    series = read_lin_series(sorted(lin_dir.glob("case.*.lin")))
    names = [c.name for c in series.layout.coordinates]
    ops = np.array([[v.operating_point[0] for v in f.states] for f in series.files])
    n = len(names)
    op = lin6.operating_point
    at_of = periodic_interpolant(op.azimuths, op.states[:, :, None])      # the orbit at OpenFAST's azimuths
    states = np.array([at_of(psi)[:, 0] for psi in series.azimuths])
    for dof in lin6.dofs:
        q, u = states[:, DOF_NAMES.index(dof)], states[:, NDOF + DOF_NAMES.index(dof)]
        q_of, u_of = ops[:, names.index(dof)], ops[:, n + names.index(dof)]
        if dof.startswith("B"):
            assert np.max(np.abs(q - q_of)) < 1e-3 * np.ptp(q), dof
            assert np.max(np.abs(u - u_of)) < 3e-3 * np.ptp(u), dof
    tfa = states[:, DOF_NAMES.index("TFA1")]
    tfa_of = ops[:, names.index("TFA1")]
    assert np.max(np.abs(tfa - tfa_of)) < 3e-4
    assert abs(np.mean(tfa) / np.mean(tfa_of) - 1) < 2e-3     # the static tower-top lean under the rotor weight


def test_rejects_a_free_generator_and_negative_speed() -> None:
    setup = build(default_spec(), get_case("free_decay_spinning"))   # GenDOF on
    with pytest.raises(CaseError, match="generator DOF must be off"):
        periodic.periodic_linearization(rotor_model(setup.model), setup.x0, 36)
    setup = build(default_spec(), campbell_case(get_case(CASE), 6.0))
    x = setup.x0.copy()
    x[16 + 5] = -1.0
    with pytest.raises(CaseError, match="rotor speed must be >= 0"):
        periodic.periodic_linearization(rotor_model(setup.model), x, 36)
