"""Time simulation of a case with a symbolically derived model (backends ``lagrange_symbolic`` and
``kane_symbolic``).

* DOFs from the case's ElastoDyn flags; initial conditions as ElastoDyn ``Init_ContStates``
  (:func:`harness.physics.initial.initial_state`).
* Integration (:mod:`harness.physics.integrate`): ElastoDyn's ABM4 predictor-corrector with RK4 for the
  first three steps (``Method = 3``, ElastoDyn.f90 ``ED_ABM4``) at the case's ``dt`` (option
  ``integrator=rk4``: RK4 throughout), with ElastoDyn's azimuth wrap after each step
  (:func:`harness.physics.initial.wrap_azimuth`).
* Loads: gravity, structural stiffness and damping, drivetrain and ServoDyn's yaw spring-damper are in
  the symbolic equations; the generator torque of the shared controller (``harness.physics.controller.simple_vs``,
  ``VSContrl = 1``) is added as the generalized force ``-GBRatio T_gen`` on GeAz.
* Scope (:data:`backends.lagrange_symbolic.scope.SCOPE`, the registry's ``scope`` capability): the
  structure only. Aerodynamic cases are refused: the blade-load coupling to ``harness.physics.aero``
  (AeroDyn's line loads projected on the symbolic partial velocities) is not part of these backends. Cases
  with a controller DLL are refused too: the blade pitch is a constant parameter substituted into the
  derived equations (``SymbolicModel(..., pitch=)``), so the DLL's time-varying pitch command has nowhere to
  go (and without aerodynamics neither the pitch nor the DLL's torque would be meaningful). Both refusals
  are :class:`harness.errors.UnsupportedCaseError` ("unsupported" in the store, exit 2 in the CLI).
* Outputs (OpenFAST names and units, ElastoDyn.f90 ``ED_CalcOutput``): ``Q_*``, ``QD_*``,
  ``OoPDefl1..3`` and ``IPDefl1..3`` (tip deflection in the coned frame), ``TipDzb1``, ``TTDspFA``,
  ``TTDspSS = -(q_TSS1 + q_TSS2)``, ``TTDspAx``, ``NacYaw``, ``RotSpeed`` = ``LSSTipVxa`` (rpm, includes
  the drivetrain twist rate), ``LSSGagVxa``, ``GenSpeed``, ``Azimuth`` (deg).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from backends.lagrange_symbolic.numeric import SymbolicModel
from backends.lagrange_symbolic.scope import SCOPE
from harness.physics.controller.simple_vs import generator_torque_fn
from harness.physics.initial import initial_state, wrap_azimuth
from harness.physics.integrate import STEPPERS, integrate_fixed_step
from harness.physics.structure import TurbineParameters, turbine_parameters
from harness.results import Result
from harness.run.registry import Option, SimOptions
from harness.spec.cases import Case
from harness.spec.dofs import ANGULAR_DOFS, BLADE_MODES, DOF_NAMES, I_DRTR, I_GEAZ, I_YAW, dofs_from_flags
from harness.spec.model import TurbineSpec

RPM = 30.0 / np.pi



def outputs(params: TurbineParameters, pitch: float, q: np.ndarray, u: np.ndarray) -> tuple[dict, dict]:
    """Channels (rows = times) from states ``q``, ``u`` (shape (nt, 16)) and their units."""
    b = params.blade
    cp, sp = np.cos(pitch), np.sin(pitch)
    ch: dict[str, np.ndarray] = {}
    un: dict[str, str] = {}
    idx = {d: i for i, d in enumerate(DOF_NAMES)}
    ch["Azimuth"] = np.rad2deg(np.mod(q[:, I_GEAZ] + q[:, I_DRTR] + params.azim_b1_up + 0.5 * np.pi, 2 * np.pi))
    ch["RotSpeed"] = (u[:, I_GEAZ] + u[:, I_DRTR]) * RPM
    ch["LSSTipVxa"] = ch["RotSpeed"].copy()
    ch["LSSGagVxa"] = u[:, I_GEAZ] * RPM
    ch["GenSpeed"] = abs(params.gb_ratio) * ch["LSSGagVxa"]
    ch["NacYaw"] = np.rad2deg(q[:, I_YAW])
    for k in (1, 2, 3):
        qb = {m: q[:, idx[f"B{k}{m}"]] for m in BLADE_MODES}
        xj = sum(b.phi_tip[i] * qb[m] for i, m in enumerate(BLADE_MODES))
        yj = sum(b.psi_tip[i] * qb[m] for i, m in enumerate(BLADE_MODES))
        ch[f"OoPDefl{k}"] = cp * xj + sp * yj
        ch[f"IPDefl{k}"] = -sp * xj + cp * yj
        if k == 1:
            ch["TipDzb1"] = -0.5 * sum(b.axred_tip[i, j] * qb[m] * qb[n]
                                       for i, m in enumerate(BLADE_MODES) for j, n in enumerate(BLADE_MODES))
    t = params.tower
    qfa, qss = q[:, 0:2], q[:, 2:4]
    ch["TTDspFA"] = qfa.sum(axis=1)
    ch["TTDspSS"] = -qss.sum(axis=1)
    ch["TTDspAx"] = -0.5 * (np.einsum("ta,ab,tb->t", qfa, t.axred_fa_top, qfa)
                            + np.einsum("ta,ab,tb->t", qss, t.axred_ss_top, qss))
    for name in ("Azimuth", "NacYaw"):
        un[name] = "(deg)"
    for name in ("RotSpeed", "LSSTipVxa", "LSSGagVxa", "GenSpeed"):
        un[name] = "(rpm)"
    for name in list(ch):
        un.setdefault(name, "(m)")
    for i, d in enumerate(DOF_NAMES):
        ch[f"Q_{d}"] = q[:, i]
        ch[f"QD_{d}"] = u[:, i]
        un[f"Q_{d}"] = "(rad)" if d in ANGULAR_DOFS else "(m)"
        un[f"QD_{d}"] = "(rad/s)" if d in ANGULAR_DOFS else "(m/s)"
    return ch, un


def symbolic_options(default_method: str, methods: tuple[str, ...]) -> dict[str, Option]:
    """The options of a symbolic backend: ``method`` (the derivation), ``integrator`` (abm4 or rk4) and
    ``cache`` (keep derived models on disk)."""
    return {"method": Option(default_method, choices=methods), "integrator": Option("abm4", choices=tuple(STEPPERS)),
            "cache": Option(True)}


def simulate_case(spec: TurbineSpec, case: Case, backend: str, default_method: str, methods: tuple[str, ...],
                  options: SimOptions) -> Result:
    """Run ``case`` with the model derived by option ``method`` (default ``default_method``, one of
    ``methods``); see the module docstring."""
    opts = options.checked(backend, symbolic_options(default_method, methods))
    SCOPE.check(backend, case)
    method = opts["method"]
    params = turbine_parameters(spec)
    dofs = list(dofs_from_flags(case.dofs))
    pitch = float(np.deg2rad(case.initial.BlPitch))
    model = SymbolicModel(params, dofs, method=method, gravity=case.gravity, pitch=pitch, use_cache=opts["cache"])
    q0, u0 = initial_state(params, case, dofs)
    act = model.active
    n = len(act)
    torque = generator_torque_fn(spec, case.vscontrl) if "GeAz" in dofs else None
    gen_row = dofs.index("GeAz") if "GeAz" in dofs else -1
    gbr = params.gb_ratio

    def full(x: np.ndarray, t: float) -> tuple[np.ndarray, np.ndarray]:
        q, u = q0.copy(), u0.copy()
        q[act], u[act] = x[:n], x[n:]
        if "GeAz" not in dofs:           # disabled DOF keeps its initial rate (ED)
            q[I_GEAZ] = q0[I_GEAZ] + u0[I_GEAZ] * t
        return q, u

    def rhs(t: float, x: np.ndarray) -> np.ndarray:
        q, u = full(x, t)
        m, f = model.evaluate(q, u)
        if torque is not None:
            f = f.copy()
            f[gen_row] -= abs(gbr) * torque(t, abs(gbr) * u[I_GEAZ] * RPM)
        return np.concatenate([x[n:], np.linalg.solve(m, f)])

    every = case.output_every
    states = integrate_fixed_step(rhs, np.concatenate([q0[act], u0[act]]), case.sim.dt, case.n_steps, every,
                                  method=opts["integrator"], after_step=_azimuth_wrap(dofs),
                                  progress=options.progress)
    time = np.arange(states.shape[0]) * case.sim.dt_out
    qs = np.tile(q0, (len(time), 1))
    us = np.tile(u0, (len(time), 1))
    qs[:, act], us[:, act] = states[:, :n], states[:, n:]
    if "GeAz" not in dofs:
        qs[:, I_GEAZ] = np.mod(q0[I_GEAZ] + u0[I_GEAZ] * time, 2 * np.pi)
    ch, un = outputs(params, pitch, qs, us)
    meta = {"description": f"{backend}: symbolic {method} derivation, {n} DOF ({', '.join(dofs)})",
            "method": method, "dofs": dofs, "derivation": {k: v for k, v in model.info.items()
                                                         if k not in ("param_names",)}}
    return Result(time=time, channels=ch, units=un, metadata=meta)


def _azimuth_wrap(dofs: list[str]) -> Callable[[np.ndarray], np.ndarray] | None:
    """ElastoDyn's azimuth wrap (:func:`harness.physics.initial.wrap_azimuth`), in place, on the
    active-DOF state ``(q_a, u_a)`` of ``dofs``; None when GeAz is not active."""
    if "GeAz" not in dofs:
        return None
    i_geaz = dofs.index("GeAz")
    i_drtr = dofs.index("DrTr") if "DrTr" in dofs else None

    def wrap(x: np.ndarray) -> np.ndarray:
        x[i_geaz] = wrap_azimuth(x[i_geaz], 0.0 if i_drtr is None else x[i_drtr])
        return x

    return wrap
