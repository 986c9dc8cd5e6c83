"""Time simulation of a case with kane_native: ElastoDyn's structure with ServoDyn, InflowWind and AeroDyn in
OpenFAST's loose coupling (``ModCoupling = 1``, ``InterpOrder = 1``, ``NumCrctn = 0``; OpenFAST v5.0.0
``FAST_Solver.f90`` ``FAST_SolverStep0``/``FAST_SolverStep``, :mod:`harness.physics.controller.coupling`).

t = 0: ElastoDyn's outputs with its *initial* inputs (no aerodynamic loads, ``GenTrq = YawMom = 0``, the
initial ``BlPitch``) are ServoDyn's inputs of its first call (``y_init``); ServoDyn's outputs ``out_0``
become ElastoDyn's inputs, AeroDyn follows, and ElastoDyn's outputs ``y_0`` with all loads start ServoDyn's
input history. Each step ``t_n -> t_n+1``:

1. ServoDyn at ``t_n+1`` with the extrapolated measurements ``2 y_n - y_n-1`` (the DLL's call at ``t_n+1``,
   ``DLL_DT`` hold): ``out_n+1`` = pitch command, generator torque, yaw moment, electrical power;
2. ElastoDyn's ABM4 step (RK4 for n <= 2) with ServoDyn's commands *interpolated* linearly between ``out_n``
   and ``out_n+1`` (the pitch per blade through ``Angles_ExtrapInterp``; with ``PitchDOF = False`` the pitch
   only rotates the blade frames) and the aerodynamic loads *extrapolated* linearly from ``t_n-1``, ``t_n``
   (constant in the first step); the derivative ``f_n`` of ABM4 is evaluated with ``out_n``;
3. ElastoDyn's azimuth wrap (``ED_UpdateStates``, :mod:`harness.physics.initial`), then with the new state
   and ``out_n+1``'s pitch: the kinematics, the wind at every blade node at ``t_n+1``, AeroDyn's loads and
   ElastoDyn's outputs ``y_n+1`` (ServoDyn's input history; the hub wind at the moving hub).

Every case goes through ServoDyn (:class:`harness.physics.controller.servo.ServoDyn`): the simple
variable-speed law too, so that its torque and the yaw spring's moment are ServoDyn's outputs from the
extrapolated speed and yaw, interpolated within the step, exactly as OpenFAST has them. ``coupling =
"monolithic"`` instead re-evaluates the aerodynamic loads and ServoDyn's outputs from the current state at
every right-hand-side call (no lag; not available with a DLL, which ServoDyn calls once per step).

Outputs at ``t_n``: the structure from the state with ElastoDyn's inputs at ``t_n`` and the fresh ``du/dt``;
``BldPitch*`` = ``BlPitchC*``, ``GenTq``, ``GenPwr`` (ServoDyn's, from the extrapolated speed) = ``out_n``;
AeroDyn's rotor and node channels at ``t_n``; InflowWind's ``Wind1VelX/Y/Z``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from backends.kane_native.checks import check_state as _check
from backends.kane_native.compiled import compiled_step_loop
from backends.kane_native.coupled import AeroElasticLoads
from backends.kane_native.fast import FastKane
from backends.kane_native.model import KaneModel, Kinematics, Loads
from backends.kane_native.outputs import STRUCTURAL_UNITS, structural_outputs
from backends.kane_native.servo_io import servo_inputs
from harness.errors import CaseError
from harness.physics.aero.rotor import RotorResult
from harness.physics.controller.avrswap import ServoInputs
from harness.physics.controller.coupling import LooseServoCoupling
from harness.physics.controller.from_case import servodyn_session
from harness.physics.controller.servo import SERVO_UNITS, ServoDyn, servo_channels
from harness.physics.controller.servodyn import ServoOutputs
from harness.physics.initial import initial_state, wrap_azimuth
from harness.physics.integrate import ABM4, integrate_adaptive
from harness.physics.structure import TurbineParameters, turbine_parameters
from harness.results import Result
from harness.spec.cases import Case
from harness.spec.dofs import I_DRTR, I_GEAZ, NDOF, dofs_from_flags
from harness.spec.model import TurbineSpec

LoadFn = Callable[[float, np.ndarray, np.ndarray, Kinematics], Loads]
Rhs = Callable[[float, np.ndarray], np.ndarray]
COUPLINGS = ("loose", "monolithic")
#: The implementations of the loose-coupling step loop: compiled kernels (default) or the numpy reference
KERNELS = ("compiled", "python")


@dataclass
class Setup:
    model: KaneModel
    x0: np.ndarray


def build(spec: TurbineSpec, case: Case, params: TurbineParameters | None = None, axial_shortening: bool = True
          ) -> Setup:
    """The model (pitch: the case's initial ``BlPitch`` on every blade) and initial state for ``case``."""
    params = params or turbine_parameters(spec)
    model = KaneModel(params, dofs_from_flags(case.dofs), gravity=case.gravity,
                      pitch=np.deg2rad(case.initial.BlPitch), axial_shortening=axial_shortening)
    q, u = initial_state(params, case)
    return Setup(model=model, x0=np.concatenate([q, u]))


def make_rhs(fast: FastKane, loads_fn: LoadFn | None) -> Rhs:
    """``dx/dt`` with the loads evaluated from the state at every call (monolithic coupling)."""
    def rhs(t: float, x: np.ndarray) -> np.ndarray:
        q, u = x[:NDOF], x[NDOF:]
        if loads_fn is None:
            return np.concatenate([u, fast.rhs(q, u)])
        kin = fast.kinematics(q, u)
        return np.concatenate([u, fast.rhs(q, u, loads_fn(t, q, u, kin))])

    return rhs


def servo_loads(model: KaneModel, vs_torque: Callable[[float, float], float] | None) -> LoadFn:
    """ServoDyn's contribution evaluated from the current state (for linearizations): the yaw spring/damper
    moment and the generator torque (HSS, N m) from ``vs_torque(t, gen_speed_rpm)``; zero torque when
    ``vs_torque`` is None (VSContrl = 0)."""
    def fn(t: float, q: np.ndarray, u: np.ndarray, kin: Kinematics) -> Loads:
        tq = 0.0 if vs_torque is None else vs_torque(t, abs(model.gbr) * u[I_GEAZ] * 30.0 / np.pi)
        return Loads(gen_torque=tq, yaw_moment=-model.yaw_spring_moment(q, u))

    return fn


def with_servo(aero: Loads, out: ServoOutputs) -> Loads:
    """ElastoDyn's inputs: AeroDyn's blade loads ``aero`` and ServoDyn's generator torque and yaw moment."""
    return Loads(blade_force=aero.blade_force, blade_moment=aero.blade_moment, nacelle_force=aero.nacelle_force,
                 nacelle_moment=aero.nacelle_moment, gen_torque=out.gen_trq or 0.0, yaw_moment=out.yaw_mom)


@dataclass
class TimeLevel:
    """Everything at one glue time ``t``: ElastoDyn's inputs (AeroDyn's loads ``aero`` and ServoDyn's outputs
    ``servo``, combined in ``loads``), the kinematics and the accelerations of the state with them."""

    t: float
    kin: Kinematics
    aero: Loads
    rotor: RotorResult | None
    servo: ServoOutputs
    loads: Loads
    udot: np.ndarray
    structure: dict[str, float] | None = None     # ElastoDyn's output channels, computed once when needed


class CoupledModules:
    """kane_native's ElastoDyn with the shared AeroDyn/InflowWind (``aero``, None with aerodynamics off) and
    ServoDyn (``servo``): time levels, ServoDyn's inputs, the step's right-hand sides and the output rows."""

    def __init__(self, model: KaneModel, aero: AeroElasticLoads | None, servo: ServoDyn) -> None:
        self.model, self.fast = model, FastKane(model)
        self.aero, self.servo = aero, servo
        self.units = {**STRUCTURAL_UNITS, **SERVO_UNITS, **({} if aero is None else aero.units)}

    def level(self, t: float, q: np.ndarray, u: np.ndarray, out: ServoOutputs) -> TimeLevel:
        """ElastoDyn's outputs at ``t`` with ServoDyn's outputs ``out`` (their pitch set first) and AeroDyn."""
        self.model.pitch = out.bl_pitch_com
        kin = self.fast.kinematics(q, u)
        aero, rotor = (Loads(), None) if self.aero is None else self.aero.evaluate(t, q, u, kin)
        loads = with_servo(aero, out)
        return TimeLevel(t, kin, aero, rotor, out, loads, self.fast.rhs(q, u, loads))

    def hub_wind(self, t: float, kin: Kinematics) -> np.ndarray:
        """InflowWind's velocity (3,) m/s at the moving hub at ``t`` (zero with aerodynamics off)."""
        return np.zeros(3) if self.aero is None else self.aero.hub_wind(t, kin)

    def structure(self, lv: TimeLevel) -> dict[str, float]:
        """ElastoDyn's output channels at the time level (computed once)."""
        if lv.structure is None:
            lv.structure = structural_outputs(self.model, lv.kin, lv.udot, lv.loads)
        return lv.structure

    def measure(self, lv: TimeLevel) -> ServoInputs:
        """ServoDyn's inputs ``y`` at the time level (ElastoDyn's and InflowWind's outputs)."""
        channels = self.structure(lv) if self.servo.uses_dll else None
        return servo_inputs(self.model, lv.kin, self.hub_wind(lv.t, lv.kin), channels)

    def initial_measure(self, q: np.ndarray, u: np.ndarray) -> ServoInputs:
        """``y_init``: ElastoDyn's outputs at t = 0 with its initial inputs (no aerodynamic loads, ``GenTrq = 0``,
        ``YawMom = 0``, the initial pitch; ``ED_Init``) and InflowWind's hub wind at t = 0."""
        kin = self.fast.kinematics(q, u)
        loads = Loads(yaw_moment=0.0)
        channels = structural_outputs(self.model, kin, self.fast.rhs(q, u, loads), loads) if self.servo.uses_dll \
            else None
        return servo_inputs(self.model, kin, self.hub_wind(0.0, kin), channels)

    def loose_rhs(self, cpl: LooseServoCoupling, lv: TimeLevel, aero_prev: Loads, dt: float) -> Rhs:
        """The step's right-hand side: ServoDyn's commands interpolated (``cpl.ed_inputs``), AeroDyn's loads
        extrapolated through ``aero_prev`` (at ``t_n-1``) and ``lv.aero`` (at ``t_n``)."""
        model, fast, t0, cur = self.model, self.fast, lv.t, lv.aero

        def rhs(tt: float, xx: np.ndarray) -> np.ndarray:
            s = (tt - t0) / dt
            sv = cpl.ed_inputs(s)
            model.pitch = sv.bl_pitch_com
            qq, uu = xx[:NDOF], xx[NDOF:]
            return np.concatenate([uu, fast.rhs(qq, uu, with_servo(cur.extrapolate(aero_prev, s), sv))])

        return rhs

    def motion_inputs(self, t: float, kin: Kinematics) -> ServoInputs:
        """ServoDyn's motion and wind inputs at the state of ``kin`` (no load-dependent ones; no DLL reads them)."""
        return servo_inputs(self.model, kin, self.hub_wind(t, kin), None)

    def servo_now(self, t: float, kin: Kinematics) -> ServoOutputs:
        """ServoDyn's outputs from the state of ``kin`` itself (monolithic coupling; no DLL)."""
        return self.servo.calc_output(t, self.motion_inputs(t, kin))

    def monolithic_rhs(self) -> Rhs:
        """Every input re-evaluated from the state at every call (AeroDyn's warm start is updated too)."""
        fast, aero = self.fast, self.aero

        def rhs(tt: float, xx: np.ndarray) -> np.ndarray:
            qq, uu = xx[:NDOF], xx[NDOF:]
            kin = fast.kinematics(qq, uu)
            blade = Loads() if aero is None else aero(tt, qq, uu, kin)
            return np.concatenate([uu, fast.rhs(qq, uu, with_servo(blade, self.servo_now(tt, kin)))])

        return rhs

    def row(self, lv: TimeLevel) -> dict[str, float]:
        """The output channels at a time level (structure, ServoDyn, AeroDyn, InflowWind)."""
        row = dict(self.structure(lv))
        row.update(servo_channels(lv.servo))
        if self.aero is not None and lv.rotor is not None:
            row.update(self.aero.outputs(lv.t, lv.rotor))
        return row


def _step_loop(mods: CoupledModules, x0: np.ndarray, case: Case, coupling: str,
               progress: Callable[[float, float], None] | None) -> tuple[list[float], list[dict[str, float]]]:
    """Run the case from ``x0``; the output times and rows every ``dt_out`` (module docstring)."""
    dt, n_steps, every = case.sim.dt, case.n_steps, case.output_every
    stepper = ABM4(dt)
    x = x0.copy()
    q, u = x[:NDOF], x[NDOF:]
    loose = coupling == "loose"
    cpl = LooseServoCoupling(mods.servo)
    if loose:
        lv = mods.level(0.0, q, u, cpl.start(mods.initial_measure(q, u)))
        cpl.record(mods.measure(lv))
    else:
        lv = mods.level(0.0, q, u, mods.servo_now(0.0, mods.fast.kinematics(q, u)))
    aero_prev = lv.aero
    times: list[float] = []
    rows: list[dict[str, float]] = []
    for n in range(n_steps + 1):
        t = n * dt
        if n % every == 0:
            rows.append(mods.row(lv))
            times.append(t)
            if progress is not None:
                progress(t, case.sim.tmax)
        if n == n_steps:
            break
        out_next = cpl.step() if loose else None
        rhs = mods.loose_rhs(cpl, lv, aero_prev, dt) if loose else mods.monolithic_rhs()
        x = stepper.step(n, t, x, np.concatenate([u, lv.udot]), rhs)
        x[I_GEAZ] = wrap_azimuth(x[I_GEAZ], x[I_DRTR])
        _check(x, n + 1, t + dt)
        q, u = x[:NDOF], x[NDOF:]
        aero_prev = lv.aero
        if loose:
            lv = mods.level(t + dt, q, u, out_next)
            cpl.record(mods.measure(lv))
        else:
            y_next = mods.motion_inputs(t + dt, mods.fast.kinematics(q, u))
            mods.servo.update_states(t, y_next)
            lv = mods.level(t + dt, q, u, mods.servo.calc_output(t + dt, y_next))
    return times, rows


def simulate(spec: TurbineSpec, case: Case, progress: Callable[[float, float], None] | None = None,
             coupling: str = "loose", axial_shortening: bool = True, setup: Setup | None = None,
             output_dir: str | Path | None = None, output_stem: str | None = None, kernel: str = "compiled"
             ) -> Result:
    """Run ``case`` with ElastoDyn's ABM4 at ``case.sim.dt``; outputs every ``dt_out`` (module docstring).

    ``kernel = "compiled"`` runs the loose coupling's step loop on compiled kernels
    (:mod:`backends.kane_native.compiled`, equal to the Python path to rounding); ``"python"`` the numpy path
    of this module (the monolithic coupling always takes it).

    ``output_dir``/``output_stem``: where a controller DLL's files go (``<output_dir>/<output_stem>.RO.dbg``
    for ROSCO; :func:`harness.physics.controller.from_case.servodyn_session`); without ``output_dir`` they are
    written to a temporary folder and deleted.
    """
    if coupling not in COUPLINGS:
        raise CaseError(f"coupling must be 'loose' or 'monolithic', found {coupling!r}")
    if kernel not in KERNELS:
        raise CaseError(f"kernel must be 'compiled' or 'python', found {kernel!r}")
    if coupling == "monolithic" and case.control.uses_dll:
        raise CaseError(f"case {case.name}: coupling = 'monolithic' re-evaluates ServoDyn at every right-hand "
                        "side, but ServoDyn calls a controller DLL once per step; use coupling = 'loose'")
    setup = setup or build(spec, case, axial_shortening=axial_shortening)
    aero = AeroElasticLoads(setup.model, spec, case) if case.aero_enabled else None
    with servodyn_session(spec, case, output_dir=output_dir, stem=output_stem) as servo:
        mods = CoupledModules(setup.model, aero, servo)
        if kernel == "compiled" and coupling == "loose":
            times, channels = compiled_step_loop(mods, setup.x0, case, progress)
        else:
            times_list, rows = _step_loop(mods, setup.x0, case, coupling, progress)
            times, channels = np.array(times_list), {nm: np.array([r[nm] for r in rows]) for nm in rows[0]}
    meta = {"integrator": f"ABM4 dt={case.sim.dt}", "coupling": coupling, "dofs": setup.model.dofs,
            "kernel": kernel if coupling == "loose" else "python",
            "servodyn": f"VSContrl = {case.control.VSContrl}, PCMode = {case.control.PCMode}"
                        + (f", DLL {case.control.dll}" if case.control.uses_dll else ""),
            "controller_files": [str(p) for p in servo.output_files]}
    return Result(times, channels, {nm: mods.units.get(nm, "(-)") for nm in channels}, meta)


def simulate_adaptive(spec: TurbineSpec, case: Case, rtol: float = 1e-10, atol: float = 1e-12
                      ) -> tuple[np.ndarray, np.ndarray, KaneModel]:
    """Reference solution with DOP853 (no aero): returns output times, states (rows) and the model."""
    setup = build(spec, case)
    t_eval = np.arange(case.n_steps // case.output_every + 1) * case.sim.dt_out
    rhs = make_rhs(FastKane(setup.model), None)
    return t_eval, integrate_adaptive(rhs, setup.x0, t_eval, rtol=rtol, atol=atol), setup.model
