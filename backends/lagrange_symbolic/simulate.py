"""Time simulation of a case with a symbolically derived model (backends ``lagrange_symbolic`` and
``kane_symbolic``).

* DOFs from the case's ElastoDyn flags; initial conditions as ElastoDyn ``Init_ContStates``
  (ElastoDyn.f90:3574-3733): ``q_GeAz = Azimuth - AzimB1Up - pi/2`` wrapped to [0, 2 pi),
  ``u_GeAz = RotSpeed``, ``q_TFA1 = TTDspFA`` and ``q_TSS1 = -TTDspSS`` (mode 2 only if mode 1 is off),
  ``q_Yaw = NacYaw``, blade modes from OoPDefl/IPDefl through ``InitBlDefl``, all else zero.
* Integration: ElastoDyn's ABM4 predictor-corrector with RK4 for the first three steps (``Method = 3``,
  ED.f90:9766) at the case's ``dt`` (or RK4 throughout), with ``q_GeAz`` wrapped after each step when
  ``q_GeAz + q_DrTr >= 2 pi`` (ED.f90:532).
* Loads: gravity, structural stiffness and damping, drivetrain and ServoDyn's yaw spring-damper are in
  the symbolic equations; the generator torque of the shared controller (``harness.physics.controller.simple_vs``,
  ``VSContrl = 1``) is added as the generalized force ``-GBRatio T_gen`` on GeAz. Aerodynamic cases are
  refused (the blade-load coupling to ``harness.physics.aero`` is not part of this backend yet).
* Outputs (OpenFAST names and units, ``design/elastodyn.md`` section 10): ``Q_*``, ``QD_*``,
  ``OoPDefl1..3`` and ``IPDefl1..3`` (tip deflection in the coned frame), ``TipDzb1``, ``TTDspFA``,
  ``TTDspSS = -(q_TSS1 + q_TSS2)``, ``TTDspAx``, ``NacYaw``, ``RotSpeed`` = ``LSSTipVxa`` (rpm, includes
  the drivetrain twist rate), ``LSSGagVxa``, ``GenSpeed``, ``Azimuth`` (deg).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from backends.lagrange_symbolic.numeric import SymbolicModel
from harness.errors import CaseError
from harness.physics.structure import TurbineParameters, initial_blade_modes, turbine_parameters
from harness.results import Result
from harness.spec.cases import Case
from harness.spec.dofs import ANGULAR_DOFS, BLADE_MODES, DOF_NAMES, dofs_from_flags

RPM = 30.0 / np.pi
I_GEAZ, I_DRTR, I_YAW = DOF_NAMES.index("GeAz"), DOF_NAMES.index("DrTr"), DOF_NAMES.index("Yaw")


def initial_state(params: TurbineParameters, case: Case, dofs: list[str]) -> tuple[np.ndarray, np.ndarray]:
    """``(q16, u16)`` at t = 0 (ElastoDyn Init_ContStates)."""
    ini = case.initial
    q = np.zeros(len(DOF_NAMES))
    u = np.zeros(len(DOF_NAMES))
    act = set(dofs)
    for fam, val in (("TFA", ini.TTDspFA), ("TSS", -ini.TTDspSS)):
        if f"{fam}1" in act:
            q[DOF_NAMES.index(f"{fam}1")] = val
        elif f"{fam}2" in act:
            q[DOF_NAMES.index(f"{fam}2")] = val
    q[I_YAW] = np.deg2rad(ini.NacYaw)
    q[I_GEAZ] = (np.deg2rad(ini.Azimuth) - params.azim_b1_up - 0.5 * np.pi) % (2 * np.pi)
    u[I_GEAZ] = ini.RotSpeed / RPM
    pitch = np.deg2rad(ini.BlPitch)
    for k in (1, 2, 3):
        qf, qe = initial_blade_modes(params.blade, ini.OoPDefl, ini.IPDefl, pitch, f"B{k}F1" in act,
                                     f"B{k}E1" in act)
        q[DOF_NAMES.index(f"B{k}F1")] = qf
        q[DOF_NAMES.index(f"B{k}E1")] = qe
    return q, u


Rhs = Callable[[float, np.ndarray], np.ndarray]


def _rk4(rhs: Rhs, t: float, x: np.ndarray, h: float, k1: np.ndarray) -> np.ndarray:
    k2 = rhs(t + 0.5 * h, x + 0.5 * h * k1)
    k3 = rhs(t + 0.5 * h, x + 0.5 * h * k2)
    k4 = rhs(t + h, x + h * k3)
    return x + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)


def integrate(rhs: Rhs, x0: np.ndarray, dt: float, n_steps: int, every: int, method: str = "abm4",
              wrap: Callable[[np.ndarray], np.ndarray] | None = None,
              progress: Callable[[float, float], None] | None = None) -> np.ndarray:
    """States at steps 0, every, 2 every, ... (rows). ``method``: ``abm4`` (ElastoDyn's ABM4,
    ``x_p = x_n + h/24 (55 f_n - 59 f_n-1 + 37 f_n-2 - 9 f_n-3)``, ``x_n+1 = x_n + h/24 (9 f(x_p) + 19 f_n
    - 5 f_n-1 + f_n-2)``, RK4 for n <= 2) or ``rk4``."""
    if method not in ("abm4", "rk4"):
        raise CaseError(f"integrator must be abm4 or rk4, found {method!r}")
    x = np.array(x0, dtype=float)
    out = [x.copy()]
    hist: list[np.ndarray] = []
    tmax = n_steps * dt
    for n in range(n_steps):
        t = n * dt
        fn = rhs(t, x)
        hist.insert(0, fn)
        del hist[4:]
        if method == "rk4" or n <= 2:
            x = _rk4(rhs, t, x, dt, fn)
        else:
            f0, f1, f2, f3 = hist
            xp = x + (dt / 24.0) * (55.0 * f0 - 59.0 * f1 + 37.0 * f2 - 9.0 * f3)
            x = x + (dt / 24.0) * (9.0 * rhs(t + dt, xp) + 19.0 * f0 - 5.0 * f1 + f2)
        if wrap is not None:
            x = wrap(x)
        if (n + 1) % every == 0:
            out.append(x.copy())
            if progress is not None:
                progress((n + 1) * dt, tmax)
    return np.array(out)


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


OPTIONS = ("method", "integrator", "cache")


def simulate_case(spec, case: Case, backend: str, default_method: str, allowed: tuple[str, ...],
                  extra: dict, progress: Callable[[float, float], None] | None = None) -> Result:
    """Run ``case`` with the model derived by ``extra['method']`` (default ``default_method``)."""
    unknown = sorted(set(extra) - set(OPTIONS))
    if unknown:
        raise CaseError(f"{backend}: unknown option(s) {', '.join(unknown)}; known: {', '.join(OPTIONS)}")
    method = str(extra.get("method", default_method))
    if method not in allowed:
        raise CaseError(f"{backend}: option method={method!r} not one of {', '.join(allowed)}")
    if case.aero_enabled:
        raise CaseError(f"{backend}: case {case.name!r} has aerodynamics on; the symbolic backends run "
                        "structural cases only (aero off) for now")
    use_cache = str(extra.get("cache", "true")).lower() not in ("0", "false", "no")
    params = turbine_parameters(spec)
    dofs = list(dofs_from_flags(case.dofs))
    pitch = float(np.deg2rad(case.initial.BlPitch))
    model = SymbolicModel(params, dofs, method=method, gravity=case.gravity, pitch=pitch, use_cache=use_cache)
    q0, u0 = initial_state(params, case, dofs)
    act = model.active
    n = len(act)
    torque = None
    if case.vscontrl == 1 and "GeAz" in dofs:
        from harness.physics.controller.simple_vs import generator_torque_fn

        torque = generator_torque_fn(spec, case.vscontrl)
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

    two_pi = 2 * np.pi

    def wrap(x: np.ndarray) -> np.ndarray:
        if "GeAz" in dofs:
            ig = dofs.index("GeAz")
            qdr = x[dofs.index("DrTr")] if "DrTr" in dofs else 0.0
            if x[ig] + qdr >= two_pi:
                x = x.copy()
                x[ig] -= two_pi
        return x

    every = int(round(case.sim.dt_out / case.sim.dt))
    states = integrate(rhs, np.concatenate([q0[act], u0[act]]), case.sim.dt, case.n_steps, every,
                       method=str(extra.get("integrator", "abm4")), wrap=wrap, progress=progress)
    time = np.arange(states.shape[0]) * case.sim.dt_out
    qs = np.tile(q0, (len(time), 1))
    us = np.tile(u0, (len(time), 1))
    qs[:, act], us[:, act] = states[:, :n], states[:, n:]
    if "GeAz" not in dofs:
        qs[:, I_GEAZ] = np.mod(q0[I_GEAZ] + u0[I_GEAZ] * time, two_pi)
    ch, un = outputs(params, pitch, qs, us)
    meta = {"description": f"{backend}: symbolic {method} derivation, {n} DOF ({', '.join(dofs)})",
            "method": method, "dofs": dofs, "derivation": {k: v for k, v in model.info.items()
                                                         if k not in ("param_names",)}}
    return Result(time=time, channels=ch, units=un, metadata=meta)
