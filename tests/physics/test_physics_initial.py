"""ElastoDyn's initial conditions and azimuth wrap (harness/physics/initial.py) and the fixed-step integrators
(harness/physics/integrate.py) that every ElastoDyn-class backend uses."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from harness.physics.initial import initial_azimuth, initial_blade_modes, initial_state, wrap_azimuth
from harness.physics.integrate import integrate_fixed_step
from harness.physics.structure import turbine_parameters
from harness.spec import default_spec
from harness.spec.cases import get_case
from harness.spec.dofs import DOF_NAMES, MODE_E1, MODE_F1


@pytest.fixture(scope="module")
def params():
    return turbine_parameters(default_spec())


def _tip(params, q: np.ndarray, blade: int, pitch: float) -> tuple[float, float]:
    """Tip deflection (OoP along the coned i1, IP along i2) of ``blade`` (1-based) from the 16-vector ``q``."""
    qb = q[DOF_NAMES.index(f"B{blade}F1"):][:3]
    d1, d2 = qb @ params.blade.phi_tip, qb @ params.blade.psi_tip     # along the pitched j1, j2
    return np.cos(pitch) * d1 + np.sin(pitch) * d2, -np.sin(pitch) * d1 + np.cos(pitch) * d2


def test_initial_state_of_the_parked_decay(params) -> None:
    case = get_case("free_decay_parked")          # OoPDefl 2, IPDefl 0.5, TTDspFA 0.5, TTDspSS 0.3, Azimuth 0
    q, u = initial_state(params, case)
    by_name = dict(zip(DOF_NAMES, q, strict=True))
    assert (by_name["TFA1"], by_name["TFA2"], by_name["TSS1"], by_name["TSS2"]) == (0.5, 0.0, -0.3, 0.0)
    assert by_name["GeAz"] == pytest.approx(1.5 * np.pi, abs=1e-15)    # 0 - 0 - pi/2 wrapped to [0, 2 pi)
    assert initial_azimuth(params, case.initial) == pytest.approx(-0.5 * np.pi, abs=1e-15)
    assert by_name["Yaw"] == by_name["DrTr"] == 0.0 and not np.any(u)
    for k in (1, 2, 3):
        assert _tip(params, q, k, 0.0) == pytest.approx((2.0, 0.5), abs=1e-12)
        assert by_name[f"B{k}F2"] == 0.0


def test_second_modes_pitch_yaw_and_speed(params) -> None:
    base = get_case("free_decay_spinning")
    ini = dataclasses.replace(base.initial, BlPitch=10.0, NacYaw=5.0, Azimuth=200.0)
    case = dataclasses.replace(base, initial=ini, dofs={**base.dofs, "TwFADOF1": False, "TwSSDOF1": False})
    q, u = initial_state(params, case)
    by_name = dict(zip(DOF_NAMES, q, strict=True))
    assert (by_name["TFA1"], by_name["TFA2"], by_name["TSS1"], by_name["TSS2"]) == (0.0, 0.5, 0.0, -0.3)
    assert by_name["Yaw"] == pytest.approx(np.deg2rad(5.0), abs=1e-15)
    assert by_name["GeAz"] == pytest.approx(np.deg2rad(200.0) - params.azim_b1_up - 0.5 * np.pi, abs=1e-14)
    assert u[DOF_NAMES.index("GeAz")] == pytest.approx(12.1 * np.pi / 30.0, rel=1e-15)
    assert _tip(params, q, 2, np.deg2rad(10.0)) == pytest.approx((2.0, 0.5), abs=1e-12)


def test_switched_off_modes_and_explicit_dofs(params) -> None:
    case = get_case("free_decay_parked")
    no_edge = dataclasses.replace(case, dofs={**case.dofs, "EdgeDOF": False})
    q, _ = initial_state(params, no_edge)
    assert q[DOF_NAMES.index("B1E1")] == 0.0 and _tip(params, q, 1, 0.0)[0] == pytest.approx(2.0, abs=1e-12)
    q, _ = initial_state(params, case, dofs=("TSS1", "B1F1"))          # a subset, as the symbolic tests use
    assert q[DOF_NAMES.index("TFA1")] == 0.0 and q[DOF_NAMES.index("TSS1")] == -0.3
    assert q[DOF_NAMES.index("B2F1")] == 0.0 and _tip(params, q, 1, 0.0)[0] == pytest.approx(2.0, abs=1e-12)


def test_initial_blade_modes_solve_elastodyn_init_bl_defl(params) -> None:
    bp, pitch = params.blade, 0.3
    qf, qe = initial_blade_modes(bp, 1.2, -0.4, pitch, True, True)
    q = np.zeros(3)
    q[MODE_F1], q[MODE_E1] = qf, qe
    d1, d2 = q @ bp.phi_tip, q @ bp.psi_tip
    assert (np.cos(pitch) * d1 + np.sin(pitch) * d2, -np.sin(pitch) * d1 + np.cos(pitch) * d2) == pytest.approx(
        (1.2, -0.4), abs=1e-12)
    assert initial_blade_modes(bp, 1.2, -0.4, pitch, False, False) == (0.0, 0.0)
    assert initial_blade_modes(bp, 1.2, -0.4, 0.0, True, False) == (1.2 / bp.phi_tip[MODE_F1], 0.0)


def test_wrap_azimuth_is_elastodyns_rule() -> None:
    two_pi = 2.0 * np.pi
    assert wrap_azimuth(two_pi - 0.1, 0.05) == two_pi - 0.1                  # below 2 pi: kept
    assert wrap_azimuth(two_pi - 0.1, 0.1) == pytest.approx(-0.1, abs=1e-15)  # GeAz + DrTr reaches 2 pi
    assert wrap_azimuth(6.5, -0.3) == 6.5                                    # the sum decides, not GeAz alone


@pytest.mark.parametrize(("method", "order"), [("abm4", 4), ("rk4", 4)])
def test_fixed_step_integrators_converge_at_fourth_order(method: str, order: int) -> None:
    """Undamped oscillator x'' = -x over 2 s: the final error falls as dt^4 (ratio 16 per halving)."""
    def rhs(t: float, x: np.ndarray) -> np.ndarray:
        return np.array([x[1], -x[0]])

    errors = []
    for dt in (0.1, 0.05, 0.025):
        n = int(round(2.0 / dt))
        states = integrate_fixed_step(rhs, np.array([1.0, 0.0]), dt, n, n, method=method)
        assert states.shape == (2, 2)
        errors.append(abs(states[-1, 0] - np.cos(2.0)))
    rates = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    assert np.all(np.abs(rates - order) < 0.3), rates


def test_fixed_step_after_step_progress_and_unknown_method() -> None:
    seen: list[float] = []
    states = integrate_fixed_step(lambda t, x: np.ones(1), np.zeros(1), 0.1, 10, 5,
                                  after_step=lambda x: x - (x >= 0.22) * 0.25, progress=lambda t, tm: seen.append(t))
    assert states[:, 0] == pytest.approx([0.0, 0.0, 0.0], abs=1e-12)          # +0.1 per step, -0.25 from 0.22 up
    assert seen == pytest.approx([0.5, 1.0])
    with pytest.raises(ValueError, match="unknown integrator 'euler'; known: abm4, rk4"):
        integrate_fixed_step(lambda t, x: x, np.zeros(1), 0.1, 1, 1, method="euler")
