"""The symbolic models against the numeric Kane model ``backends.kane_native`` on the same DOFs.

1. At zero tower deflection (any blade deflection, yaw, azimuth and rates) M and f agree to 1e-8
   relative: the symbolic kinematics are ElastoDyn's there.
2. With the tower deflected by eps, they differ by O(eps) (O(eps^2) when only one tower plane is
   active): the one deliberate difference, the exact tower-top angular velocity of the quaternion
   SmllRotTrans frame instead of ElastoDyn's small-slope ``sum phi'(top) u`` (see :mod:`.kinematics`).
3. Free decays integrated with the same integrator agree to NRMSE <= 0.1 %.

Assumed kane_native modelling options: gravity as given, ServoDyn's yaw spring and damper applied by the
model when no yaw moment is given (``KaneModel.forcing`` without loads), zero generator torque.
"""

from __future__ import annotations

import functools

import numpy as np
import pytest

from backends.kane_native import model as kn
from backends.lagrange_symbolic.compare import random_states, relative_errors
from backends.lagrange_symbolic.dofsets import DOF_SETS
from backends.lagrange_symbolic.numeric import SymbolicModel
from backends.lagrange_symbolic.simulate import outputs
from harness.physics.initial import initial_state
from harness.physics.integrate import integrate_fixed_step
from harness.physics.structure import turbine_parameters
from harness.spec import default_spec
from harness.spec.cases import get_case
from harness.spec.dofs import DOF_NAMES
from harness.verify.metrics import nrmse


@functools.lru_cache(maxsize=1)
def _params():
    return turbine_parameters(default_spec())


@functools.cache
def _symbolic(method: str, set_name: str, pitch: float = 0.0) -> SymbolicModel:
    return SymbolicModel(_params(), DOF_SETS[set_name], method=method, pitch=pitch)  # the session cache (conftest)


def _native(set_name: str, pitch: float = 0.0):
    return kn.KaneModel(_params(), DOF_SETS[set_name], gravity=_params().gravity, pitch=pitch)


def _errors(sym, nat, q, u) -> tuple[float, float]:
    ms, fs = sym.evaluate(q, u)
    return relative_errors(ms, fs, *nat.select(*nat.assemble(nat.kinematics(q, u))))


CASES = [("kane_se", "tfa1"), ("kane_se", "tower1"), ("kane_se", "reduced"), ("kane_se", "tower"),
         ("kane_se", "tower_yaw"), ("kane_se", "tower_yaw_drivetrain"), ("kane_se", "flap1"),
         ("kane_se", "flap1_edge1"), ("kane_se", "full16"), ("lagrange_se", "tower_yaw_drivetrain"),
         ("lagrange_se", "reduced"), ("kane", "tfa1")]


@pytest.mark.parametrize(("method", "set_name"), CASES)
def test_agrees_with_kane_native_at_zero_tower_deflection(method, set_name):
    sym, nat = _symbolic(method, set_name), _native(set_name)
    worst = (0.0, 0.0)
    for q, u in random_states(DOF_SETS[set_name], 20, seed=5, zero_tower=True):
        em, ef = _errors(sym, nat, q, u)
        worst = (max(worst[0], em), max(worst[1], ef))
    assert worst[0] <= 1e-8 and worst[1] <= 1e-8, worst


def test_agrees_with_kane_native_at_nonzero_pitch():
    pitch = np.deg2rad(7.0)
    sym, nat = _symbolic("kane_se", "full16", pitch), _native("full16", pitch)
    for q, u in random_states(DOF_SETS["full16"], 5, seed=8, zero_tower=True):
        em, ef = _errors(sym, nat, q, u)
        assert em <= 1e-8 and ef <= 1e-8, (em, ef)


@pytest.mark.parametrize(("set_name", "order_m", "order_f"),
                         [("tfa1", 2.0, 1.0), ("tower1", 1.0, 1.0), ("tower_yaw_drivetrain", 1.0, 1.0),
                          ("full16", 1.0, 1.0)])
def test_tower_deflection_difference_shrinks_at_the_expected_order(set_name, order_m, order_f):
    """Differences ``max|D dM D|`` and ``max|D df|`` for tower deflections ``eps * q_t`` (blades deflected,
    rotor spinning, rates fixed). Predicted orders: with both tower planes the angular velocity differs by
    ``theta x theta' / 2``, first order in M and f; with one plane it is a rotation about a fixed axis by
    ``2 asin(theta/2)``, whose rate differs at O(theta^2) (M) and whose centripetal term
    ``phi'' theta'^2 ~ theta theta'^2 / 4`` at O(theta) (f). Observed orders log2(diff(eps)/diff(eps/2))
    within +-0.1 of the prediction; the difference is real (far above round-off) at the largest eps."""
    sym, nat = _symbolic("kane_se", set_name), _native(set_name)
    (q, u), = random_states(DOF_SETS[set_name], 1, seed=21)
    qt = q[:4].copy()
    assert np.any(qt)

    def diff(eps: float) -> tuple[float, float]:
        qq = q.copy()
        qq[:4] = eps * qt
        ms, fs = sym.evaluate(qq, u)
        mn, fn = nat.mass_matrix(qq, u, 0.0), nat.forcing(qq, u, 0.0)
        d = 1.0 / np.sqrt(np.diag(mn))
        return float(np.max(np.abs(d[:, None] * (ms - mn) * d[None, :]))), float(np.max(np.abs(d * (fs - fn))))

    eps = [0.1, 0.05, 0.025, 0.0125]
    vals = [diff(e) for e in eps]
    assert vals[0][0] > 1e-12 and vals[0][1] > 1e-7
    for (m0, f0), (m1, f1) in zip(vals[:-1], vals[1:], strict=True):
        assert abs(np.log2(m0 / m1) - order_m) <= 0.1, vals
        assert abs(np.log2(f0 / f1) - order_f) <= 0.1, vals


def _decay(model_eval, dofs, case, tmax: float) -> tuple[np.ndarray, dict]:
    """Free decay from ``case``'s initial conditions with ElastoDyn's ABM4 (same integrator and step for
    both models, so that only the models differ)."""
    params = _params()
    q0, u0 = initial_state(params, case, list(dofs))
    act = np.array([DOF_NAMES.index(d) for d in dofs])
    n = len(act)
    i_ge = DOF_NAMES.index("GeAz")

    def rhs(t, x):
        q, u = q0.copy(), u0.copy()
        q[act], u[act] = x[:n], x[n:]
        if "GeAz" not in dofs:
            q[i_ge] = q0[i_ge] + u0[i_ge] * t
        m, f = model_eval(q, u)
        return np.concatenate([x[n:], np.linalg.solve(m, f)])

    every = int(round(case.sim.dt_out / case.sim.dt))
    steps = int(round(tmax / case.sim.dt))
    states = integrate_fixed_step(rhs, np.concatenate([q0[act], u0[act]]), case.sim.dt, steps, every)
    time = np.arange(states.shape[0]) * case.sim.dt_out
    qs, us = np.tile(q0, (len(time), 1)), np.tile(u0, (len(time), 1))
    qs[:, act], us[:, act] = states[:, :n], states[:, n:]
    return time, outputs(params, 0.0, qs, us)[0]


CHANNELS = ("OoPDefl1", "IPDefl1", "TTDspFA", "TTDspSS", "NacYaw", "RotSpeed")
ONE_PLANE_TOWER = ("TFA1", "TFA2", "Yaw", "GeAz", "DrTr")
DECAY_DT = 0.01
DECAY_T = 8.0


def _decay_errors(method: str, dofs: tuple[str, ...], case) -> dict[str, float]:
    """NRMSE (normalised by the kane_native range) of the paper's channels that move."""
    sym = SymbolicModel(_params(), dofs, method=method)
    nat = kn.KaneModel(_params(), dofs, gravity=_params().gravity)
    case = case.with_sim(dt=DECAY_DT)
    _, ys = _decay(sym.evaluate, dofs, case, DECAY_T)
    # one kinematics pass per right-hand side: mass_matrix and forcing would each compute it (same numbers)
    _, yn = _decay(lambda q, u: nat.select(*nat.assemble(nat.kinematics(q, u))), dofs, case, DECAY_T)
    return {ch: nrmse(ys[ch], yn[ch], float(np.ptp(yn[ch]))) for ch in CHANNELS if np.ptp(yn[ch]) > 1e-9}


# The sympy.physics.mechanics derivations (lagrange, kane: ~30 s each, measured on a loaded 2-core machine)
# decay under nightly; the default run holds the property on the symengine ones, which test_symbolic_agreement
# shows equal to them.
@pytest.mark.parametrize(("method", "dofs", "case_name"),
                         [("kane_se", DOF_SETS["full16"], "free_decay_spinning"),
                          ("lagrange_se", DOF_SETS["flap1"], "free_decay_spinning"),
                          ("lagrange_se", ONE_PLANE_TOWER, "free_decay_spinning"),
                          pytest.param("lagrange", DOF_SETS["tfa1"], "free_decay_parked", marks=pytest.mark.nightly),
                          pytest.param("kane", DOF_SETS["tower1"], "free_decay_parked", marks=pytest.mark.nightly)])
def test_free_decay_matches_kane_native(method, dofs, case_name):
    """NRMSE <= 0.1 % on every paper channel that moves (8 s, ABM4 at 0.01 s for both models)."""
    errs = _decay_errors(method, dofs, get_case(case_name))
    assert errs and max(errs.values()) <= 1e-3, errs


def test_two_plane_tower_yaw_decay_and_its_documented_yaw_difference():
    """Tower (both planes), yaw and drivetrain only: every channel within 0.1 % except NacYaw, whose tiny
    response (0.016 deg range) is driven by the tower-top rate about the yaw axis, the component that
    differs most: ElastoDyn ``w (theta_SS theta_FA' - theta_FA theta_SS')``, the exact quaternion rate half
    of it. That difference is second order in the deflection while the yaw response is first order, so
    the yaw NRMSE shrinks with the initial deflection (and with one tower plane it vanishes: see
    ``ONE_PLANE_TOWER`` above)."""
    import dataclasses

    case = get_case("free_decay_spinning")
    full = _decay_errors("lagrange_se", DOF_SETS["tower_yaw_drivetrain"], case)
    half_ini = dataclasses.replace(case.initial, TTDspFA=0.5 * case.initial.TTDspFA,
                                   TTDspSS=0.5 * case.initial.TTDspSS)
    half = _decay_errors("lagrange_se", DOF_SETS["tower_yaw_drivetrain"], dataclasses.replace(case, initial=half_ini))
    assert all(v <= 1e-3 for k, v in full.items() if k != "NacYaw"), full
    assert full["NacYaw"] <= 2e-3, full
    assert half["NacYaw"] <= 0.75 * full["NacYaw"], (full, half)
