"""Time simulation of a case with kane_native: initial conditions, ABM4 stepping, outputs, result.

Initial conditions and the azimuth wrap after each step are ElastoDyn's (:mod:`harness.physics.initial`:
ElastoDyn.f90 ``Init_ContStates``, ``ED_UpdateStates``).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from backends.kane_native.fast import FastKane
from backends.kane_native.model import KaneModel, Kinematics, Loads
from backends.kane_native.outputs import STRUCTURAL_UNITS, structural_outputs
from harness.errors import CaseError, SimulationError
from harness.physics.initial import initial_state, wrap_azimuth
from harness.physics.integrate import ABM4, first_nonfinite_channel, integrate_adaptive
from harness.physics.structure import TurbineParameters, turbine_parameters
from harness.results import Result
from harness.spec.cases import Case
from harness.spec.dofs import (
    DOF_NAMES,
    I_BLADE0,
    I_DRTR,
    I_GEAZ,
    I_TFA1,
    I_TSS1,
    NDOF,
    dofs_from_flags,
)

LoadFn = Callable[[float, np.ndarray, np.ndarray, Kinematics], Loads]


@dataclass
class Setup:
    model: KaneModel
    x0: np.ndarray


def build(spec, case: Case, params: TurbineParameters | None = None, axial_shortening: bool = True) -> Setup:
    """The model and initial state for ``case``."""
    params = params or turbine_parameters(spec)
    model = KaneModel(params, dofs_from_flags(case.dofs), gravity=case.gravity,
                      pitch=np.deg2rad(case.initial.BlPitch), axial_shortening=axial_shortening)
    q, u = initial_state(params, case)
    return Setup(model=model, x0=np.concatenate([q, u]))


def make_rhs(fast: FastKane, loads_fn: LoadFn | None) -> Callable[[float, np.ndarray], np.ndarray]:
    """``dx/dt`` with the loads evaluated from the state at every call (monolithic coupling)."""
    def rhs(t: float, x: np.ndarray) -> np.ndarray:
        q, u = x[:NDOF], x[NDOF:]
        if loads_fn is None:
            return np.concatenate([u, fast.rhs(q, u)])
        kin = fast.kinematics(q, u)
        return np.concatenate([u, fast.rhs(q, u, loads_fn(t, q, u, kin))])

    return rhs


def _check(x: np.ndarray, n: int, t: float) -> None:
    name = first_nonfinite_channel(x, DOF_NAMES)
    if name is not None:
        raise SimulationError(
            f"kane_native: the state became non-finite ({name}) at step {n}, t = {t:.4f} s; the model is "
            "singular or unstable for this spec/case (check stiffness and masses, or reduce sim.dt)")
    if np.max(np.abs(x[:NDOF][[I_TFA1, I_TSS1]])) > 100.0 or np.max(np.abs(x[I_BLADE0:NDOF])) > 200.0:
        raise SimulationError(f"kane_native: deflections exceed 100 m at step {n}, t = {t:.4f} s; "
                              "the simulation is unstable (reduce sim.dt or check the spec)")


def servo_loads(model: KaneModel, vs_torque: Callable[[float, float], float] | None) -> LoadFn:
    """ServoDyn's contribution: the yaw spring/damper moment and the generator torque (HSS, N m) from
    ``vs_torque(t, gen_speed_rpm)``; zero torque when ``vs_torque`` is None (VSContrl = 0)."""
    def fn(t: float, q: np.ndarray, u: np.ndarray, kin: Kinematics) -> Loads:
        tq = 0.0 if vs_torque is None else vs_torque(t, abs(model.gbr) * u[I_GEAZ] * 30.0 / np.pi)
        return Loads(gen_torque=tq, yaw_moment=-model.yaw_spring_moment(q, u))

    return fn


def simulate(spec, case: Case, progress: Callable[[float, float], None] | None = None,
             loads_fn: LoadFn | None = None, extra_outputs: Callable[..., dict[str, float]] | None = None,
             params: TurbineParameters | None = None, coupling: str = "loose",
             setup: Setup | None = None) -> Result:
    """Run ``case`` with ElastoDyn's ABM4 at ``case.sim.dt``; outputs every ``dt_out``.

    ``loads_fn(t, q, u, kin) -> Loads`` supplies everything outside ElastoDyn (ServoDyn's yaw moment and
    generator torque, aerodynamic loads). ``coupling``:

    * ``"loose"`` (default): OpenFAST's loose coupling (ModCoupling = 1, InterpOrder = 1, NumCrctn = 0).
      The inputs are computed once per step from the state at ``t_n`` and, within the step, extrapolated
      linearly through the values at ``t_{n-1}`` and ``t_n`` (constant in the first step), so the loads
      lag the state exactly as they do in OpenFAST; one load evaluation per step.
    * ``"monolithic"``: the inputs are re-evaluated from the state at every right-hand-side call.
    """
    if coupling not in ("loose", "monolithic"):
        raise CaseError(f"coupling must be 'loose' or 'monolithic', found {coupling!r}")
    if case.aero_enabled and loads_fn is None:
        raise CaseError(f"case {case.name} has aero enabled; kane_native needs the aerodynamics module "
                        "(harness.physics.aero) for it")
    setup = setup or build(spec, case, params)
    model = setup.model
    fast = FastKane(model)
    if loads_fn is None:
        loads_fn = servo_loads(model, None)
    x = setup.x0.copy()
    dt, tmax = case.sim.dt, case.sim.tmax
    n_steps = case.n_steps
    every = int(round(case.sim.dt_out / dt))
    stepper = ABM4(dt)
    monolithic_rhs = make_rhs(fast, loads_fn)
    rows: list[dict[str, float]] = []
    times: list[float] = []
    previous: Loads | None = None
    for n in range(n_steps + 1):
        t = n * dt
        q, u = x[:NDOF], x[NDOF:]
        kin = fast.kinematics(q, u)
        loads = loads_fn(t, q, u, kin)
        udot = fast.rhs(q, u, loads)
        if n % every == 0:
            row = structural_outputs(model, kin, udot, loads)
            if extra_outputs is not None:
                row.update(extra_outputs(t, q, u, kin, loads))
            rows.append(row)
            times.append(t)
            if progress is not None:
                progress(t, tmax)
        if n == n_steps:
            break
        if coupling == "loose":
            prev = loads if previous is None else previous

            def rhs(tt: float, xx: np.ndarray, t0: float = t, cur: Loads = loads, old: Loads = prev) -> np.ndarray:
                qq, uu = xx[:NDOF], xx[NDOF:]
                return np.concatenate([uu, fast.rhs(qq, uu, cur.extrapolate(old, (tt - t0) / dt))])
        else:
            rhs = monolithic_rhs
        previous = loads
        x = stepper.step(n, t, x, np.concatenate([u, udot]), rhs)
        x[I_GEAZ] = wrap_azimuth(x[I_GEAZ], x[I_DRTR])
        _check(x, n + 1, t + dt)
    names = list(rows[0])
    units = {nm: STRUCTURAL_UNITS.get(nm, "(-)") for nm in names}
    if extra_outputs is not None and hasattr(extra_outputs, "units"):
        units.update(extra_outputs.units)
    data = np.array([[r[nm] for nm in names] for r in rows])
    return Result(np.array(times), {nm: data[:, k] for k, nm in enumerate(names)}, units,
                  {"integrator": f"ABM4 dt={dt}", "coupling": coupling, "dofs": model.dofs})


def simulate_adaptive(spec, case: Case, rtol: float = 1e-10, atol: float = 1e-12) -> tuple[np.ndarray, np.ndarray,
                                                                                           KaneModel]:
    """Reference solution with DOP853 (no aero): returns output times, states (rows) and the model."""
    setup = build(spec, case)
    t_eval = np.arange(case.n_steps // int(round(case.sim.dt_out / case.sim.dt)) + 1) * case.sim.dt_out
    rhs = make_rhs(FastKane(setup.model), None)
    return t_eval, integrate_adaptive(rhs, setup.x0, t_eval, rtol=rtol, atol=atol), setup.model
