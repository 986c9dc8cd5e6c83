"""Cost of one kane_native right-hand side (kinematics + assembly + solve, all 16 DOFs) and of the
integration loop built on it.

Run with ``pytest benchmarks/test_bench_kane_rhs.py --benchmark-enable -q``. Compared:

* ``KaneModel.accelerations`` (numpy reference, about 1 ms),
* ``FastKane.rhs`` (numba kernel, du/dt only: what the integrator calls),
* ``FastKane.accelerations`` (du/dt and the boxed :class:`Kinematics`, what the output steps need),
* ``FastKane.kinematics`` alone,
* one simulated second of the spinning free decay (200 ElastoDyn ABM4 steps at dt = 5 ms: 200 kinematics,
  400 right-hand sides, 100 ``structural_outputs``), the loop of ``simulate.simulate`` on FastKane.

The kernel is compiled (or loaded from numba's cache) before timing.
"""

from __future__ import annotations

import numpy as np
import pytest

from backends.kane_native.fast import FastKane
from backends.kane_native.model import KaneModel, Loads
from backends.kane_native.outputs import structural_outputs
from backends.kane_native.simulate import build
from harness.physics.integrate import ABM4
from harness.physics.structure import turbine_parameters
from harness.spec import default_spec
from harness.spec.cases import get_case
from harness.spec.dofs import DOF_NAMES, I_DRTR, I_GEAZ, NDOF


@pytest.fixture(scope="module")
def setup() -> tuple[KaneModel, FastKane, np.ndarray, np.ndarray]:
    """All 16 DOFs at a deflected, spinning state (tower 0.3 m, flap 1 m, 12.1 rpm)."""
    model = KaneModel(turbine_parameters(default_spec()), DOF_NAMES, pitch=0.05)
    fast = FastKane(model)
    rng = np.random.default_rng(7)
    q_amp = np.array([0.3, 0.01, 0.1, 0.01, 0.05, 3.0, 0.005] + [1.0, 0.3, 0.1] * 3)
    u_amp = np.array([0.5, 0.05, 0.3, 0.05, 0.02, 0.0, 0.02] + [4.0, 1.0, 1.0] * 3)
    q = rng.uniform(-1.0, 1.0, NDOF) * q_amp
    u = rng.uniform(-1.0, 1.0, NDOF) * u_amp
    u[I_GEAZ] = 1.267
    fast.rhs(q, u)           # compile or load the kernel outside the timings
    fast.accelerations(q, u)
    return model, fast, q, u


def test_bench_numpy_accelerations(benchmark, setup) -> None:
    model, _, q, u = setup
    benchmark.extra_info.update({"ratio_group": "rhs", "baseline": True})
    udot, _ = benchmark(model.accelerations, q, u)
    assert np.all(np.isfinite(udot))


def test_bench_fast_rhs(benchmark, setup) -> None:
    model, fast, q, u = setup
    benchmark.extra_info["ratio_group"] = "rhs"
    udot = benchmark(fast.rhs, q, u)
    np.testing.assert_allclose(udot, model.accelerations(q, u)[0], rtol=0, atol=1e-12 * np.max(np.abs(udot)))


def test_bench_fast_accelerations(benchmark, setup) -> None:
    _, fast, q, u = setup
    benchmark.extra_info["ratio_group"] = "rhs"
    udot, kin = benchmark(fast.accelerations, q, u)
    assert np.array_equal(udot, fast.rhs(q, u)) and kin.v_s.shape[2] == NDOF


def test_bench_fast_kinematics(benchmark, setup) -> None:
    _, fast, q, u = setup
    kin = benchmark(fast.kinematics, q, u)
    assert kin.v_s.shape[2] == NDOF


def _decay_second(fast: FastKane, model: KaneModel, x0: np.ndarray, dt: float, every: int) -> np.ndarray:
    """One simulated second of the loop of ``simulate.simulate`` (loose coupling, ServoDyn yaw spring as
    the only external load) with FastKane in place of the numpy model: per step the kinematics for the
    load function, one solve at t_n, the outputs every ``every`` steps and the ABM4 corrector's
    right-hand side with the loads extrapolated over the step."""
    stepper = ABM4(dt)
    x = x0.copy()
    previous: Loads | None = None
    for n in range(int(round(1.0 / dt))):
        t = n * dt
        q, u = x[:NDOF], x[NDOF:]
        kin = fast.kinematics(q, u)
        loads = Loads(yaw_moment=-model.yaw_spring_moment(q, u))
        udot = fast.rhs(q, u, loads)
        if n % every == 0:
            structural_outputs(model, kin, udot, loads)
        prev = loads if previous is None else previous

        def rhs(tt: float, xx: np.ndarray, t0: float = t, cur: Loads = loads, old: Loads = prev
                ) -> np.ndarray:
            step_loads = cur.extrapolate(old, (tt - t0) / dt)
            return np.concatenate([xx[NDOF:], fast.rhs(xx[:NDOF], xx[NDOF:], step_loads)])

        previous = loads
        x = stepper.step(n, t, x, np.concatenate([u, udot]), rhs)
        if x[I_GEAZ] + x[I_DRTR] >= 2 * np.pi:
            x[I_GEAZ] -= 2 * np.pi
    return x


def test_bench_fast_free_decay_one_second(benchmark) -> None:
    case = get_case("free_decay_spinning")
    setup = build(default_spec(), case)
    fast = FastKane(setup.model)
    fast.rhs(setup.x0[:NDOF], setup.x0[NDOF:])
    every = int(round(case.sim.dt_out / case.sim.dt))
    x = benchmark.pedantic(_decay_second, args=(fast, setup.model, setup.x0, case.sim.dt, every), rounds=3,
                           iterations=1)
    assert np.all(np.isfinite(x))
