"""ServoDyn with a Bladed DLL in OpenFAST's loose coupling (``ModCoupling = 1``, ``InterpOrder = 1``, ``NumCrctn = 0``).

What OpenFAST v5.0.0 does (``FAST_Subs.f90``: ``FAST_Prework_T``, ``FAST_UpdateStates_T``;
``FAST_Solver.f90``: ``FAST_SolverStep0``, ``FAST_SolverStep``, ``FAST_CalcOutputsAndSolveForInputs``;
``FAST_Funcs.f90``: ``FAST_ExtrapInterp``, ``FAST_InitInputStateArrays``; ``FAST_Mapping.f90``:
``FAST_InputSolve`` transfers only mappings whose source module has computed its output in the
current step, ``Mapping%Ready``):

Initial step (t = 0, ``FAST_SolverStep0``): ElastoDyn and InflowWind compute their outputs with their
*initial* inputs (ElastoDyn: no aerodynamic loads, zero generator torque, ``BlPitchCom`` = initial
``BlPitch``); ServoDyn's inputs are mapped from them and ``SrvD_CalcOutput(0)`` makes the DLL's first
call (``avrSWAP(1) = 0``, t = 0). Its outputs become ElastoDyn's inputs at t = 0, then AeroDyn; after the
input-output solve ServoDyn's input at t = 0 is re-mapped from ElastoDyn's final outputs ``y_0`` (the
"post" input solve). ``FAST_InitInputStateArrays`` copies every module's input at t = 0 to the older
slot (times ``[0, -DT]``).

Each step ``t_n -> t_n+1``:

1. ``FAST_ExtrapInterp``: every module's input is linearly extrapolated to ``t_n+1`` from its inputs at
   ``t_n`` and ``t_n-1`` (``SrvD_Input_ExtrapInterp1``, ``ED_Input_ExtrapInterp1``; angles through
   ``Angles_ExtrapInterp``); the history shifts to times ``[t_n+1, t_n]``.
2. ServoDyn (first of the "Option 2" modules): its input solve transfers nothing (ElastoDyn and
   InflowWind have not computed anything yet in this step), so its input at ``t_n+1`` stays the
   extrapolation ``u_n+1 = 2 y_n - y_n-1`` of ElastoDyn's outputs (``y_-1 = y_0`` in the first step).
   ``SrvD_UpdateStates(t_n)`` calls the DLL with time ``t_n+1`` and these extrapolated measurements;
   ``SrvD_CalcOutput(t_n+1)`` then gives the commands at ``t_n+1`` (``GenPwr`` is computed with the
   extrapolated generator speed: the reference ``.out`` confirms ``GenPwr/(GenTq GenEff)`` equals
   ``2 GenSpeed(t_n) - GenSpeed(t_n-1)`` to its printed precision).
3. ElastoDyn: its input solve takes ServoDyn's new outputs (ready) but not AeroDyn's (not ready), so its
   input at ``t_n+1`` holds ServoDyn's commands at ``t_n+1`` and AeroDyn's loads *extrapolated* from
   ``t_n`` and ``t_n-1``; its input at ``t_n`` holds ServoDyn's commands at ``t_n`` and the loads at
   ``t_n``. ``ED_UpdateStates`` (ABM4, RK4 in the first steps) evaluates its inputs at the stage times
   by linear interpolation in this history: ServoDyn's commands (``BlPitchCom``, ``GenTrq``, ``YawMom``,
   ``HSSBrTrqC``) are *interpolated* between ``t_n`` and ``t_n+1`` (:meth:`LooseServoCoupling.ed_inputs`),
   the aerodynamic loads extrapolated.
4. InflowWind, AeroDyn update and compute at ``t_n+1``; ElastoDyn's outputs ``y_n+1`` are recomputed with
   the new loads; the post input solve maps them into ServoDyn's input at ``t_n+1`` (the history the next
   extrapolation uses).

With ``DLL_DT = k DT`` the DLL is called only every k-th step (the demands are held otherwise, see
:meth:`~harness.physics.controller.servodyn.BladedInterface.call_dll`).
"""

from __future__ import annotations

import math
from dataclasses import fields
from typing import Protocol

import numpy as np

from harness.physics.controller.avrswap import U_ANGLES, ServoInputs
from harness.physics.controller.pitch import angles_extrap_interp, elastodyn_pitch_input
from harness.physics.controller.servodyn import ServoOutputs

__all__ = ["extrapolate_inputs", "extrapolate_vector", "interpolate_outputs", "LooseServoCoupling", "ServoModule"]


class ServoModule(Protocol):
    """What the coupling needs of a ServoDyn: :class:`~harness.physics.controller.servodyn.BladedInterface`
    (the DLL alone) or :class:`~harness.physics.controller.servo.ServoDyn` (a whole case)."""

    @property
    def dt(self) -> float:
        """The glue-code time step ``DT`` (s)."""

    def calc_output(self, t: float, u: ServoInputs) -> ServoOutputs:
        """``SrvD_CalcOutput`` at ``t`` with the inputs at ``t``."""

    def update_states(self, t: float, u_next: ServoInputs) -> bool:
        """``SrvD_UpdateStates`` from ``t`` to ``t + DT`` with the inputs at ``t + DT``."""

    def close(self) -> None:
        """``SrvD_End``."""

_ANGLE_INDEX = np.array(U_ANGLES)
_ANGLES = ("yaw", "yaw_err", "wind_dir", "yaw_angle")   # Angles_ExtrapInterp in SrvD_Input_ExtrapInterp1
_FIELDS = tuple(f.name for f in fields(ServoInputs))
_TUPLES = tuple(f for f in _FIELDS if isinstance(getattr(ServoInputs(), f), tuple) and f != "bl_pitch")
_PLAIN = tuple(f for f in _FIELDS if f not in _TUPLES and f not in _ANGLES and f != "bl_pitch")


def extrapolate_inputs(y_n: ServoInputs, y_prev: ServoInputs) -> ServoInputs:
    """ServoDyn's input at ``t_n+1`` from its inputs at ``t_n`` and ``t_n-1`` (``SrvD_Input_ExtrapInterp1``).

    ``2 y_n - y_prev`` per field; ``bl_pitch``, ``yaw``, ``yaw_err``, ``wind_dir``, ``yaw_angle`` through
    :func:`angles_extrap_interp`; the azimuth ``lss_tip_pxa`` plainly (ServoDyn does too, so the value is
    off by 2 pi for the one step where the azimuth wraps; only its sine and cosine are meaningful).
    """
    a, b = vars(y_n), vars(y_prev)
    changes: dict[str, object] = {name: 2.0 * a[name] - b[name] for name in _PLAIN}
    for name in _TUPLES:
        changes[name] = tuple(2.0 * x - y for x, y in zip(a[name], b[name], strict=True))
    for name in _ANGLES:
        changes[name] = angles_extrap_interp(a[name], b[name], 0.0, -1.0, 1.0)
    changes["bl_pitch"] = tuple(angles_extrap_interp(x, y, 0.0, -1.0, 1.0)
                                for x, y in zip(a["bl_pitch"], b["bl_pitch"], strict=True))
    return ServoInputs(**changes)  # type: ignore[arg-type]


def extrapolate_vector(y_n: np.ndarray, y_prev: np.ndarray) -> np.ndarray:
    """:func:`extrapolate_inputs` of the inputs as vectors (:meth:`ServoInputs.as_vector`): ``2 y_n - y_prev`` per
    entry, the angles (``U_ANGLES``) through :func:`angles_extrap_interp`; the same numbers.

    When every angle moved by at most pi, ``AddOrSub2Pi`` leaves the older angle as it is (``b + 0``) and
    :func:`angles_extrap_interp` reduces to ``a + ((b + 0) - a) * 1 / -1``, which is evaluated on the array at once
    (the same floating-point operations in the same order, hence the same numbers).
    """
    u = 2.0 * y_n - y_prev
    a, b = y_n[_ANGLE_INDEX], y_prev[_ANGLE_INDEX]
    if np.all(np.abs(a - b) <= math.pi):
        u[_ANGLE_INDEX] = a + ((b + 0.0) - a) * 1.0 / -1.0
        return u
    for i in U_ANGLES:
        u[i] = angles_extrap_interp(float(y_n[i]), float(y_prev[i]), 0.0, -1.0, 1.0)
    return u


def _lerp(a: float | None, b: float | None, s: float) -> float | None:
    if a is None or b is None:
        return None
    return a + s * (b - a)


def interpolate_outputs(out_n: ServoOutputs, out_next: ServoOutputs, s: float) -> ServoOutputs:
    """ElastoDyn's view of ServoDyn's outputs at ``t_n + s DT`` (``ED_Input_ExtrapInterp1``; ``s`` in [0, 1]).

    ``BlPitchCom`` per blade through :func:`~harness.physics.controller.pitch.elastodyn_pitch_input`,
    ``GenTrq``, ``YawMom``, ``HSSBrTrqC`` (and the other fields) linearly.
    """
    return ServoOutputs(
        time=out_n.time + s * (out_next.time - out_n.time),
        bl_pitch_com=elastodyn_pitch_input(out_n.bl_pitch_com, out_next.bl_pitch_com, s),
        bl_prate_com=out_n.bl_prate_com + s * (out_next.bl_prate_com - out_n.bl_prate_com),
        gen_trq=_lerp(out_n.gen_trq, out_next.gen_trq, s),
        elec_pwr=_lerp(out_n.elec_pwr, out_next.elec_pwr, s),
        yaw_mom=_lerp(out_n.yaw_mom, out_next.yaw_mom, s),
        yaw_pos_com=_lerp(out_n.yaw_pos_com, out_next.yaw_pos_com, s),
        yaw_rate_com=_lerp(out_n.yaw_rate_com, out_next.yaw_rate_com, s),
        hss_br_trq_c=_lerp(out_n.hss_br_trq_c, out_next.hss_br_trq_c, s),
        bl_airfoil_com=out_n.bl_airfoil_com + s * (out_next.bl_airfoil_com - out_n.bl_airfoil_com),
    )


class LooseServoCoupling:
    """The ServoDyn side of a loose-coupling step loop (see the module docstring).

    Use::

        cpl = LooseServoCoupling(interface)
        out_0 = cpl.start(y_init)            # t = 0: the DLL's initialisation call
        ...                                  # structure at t = 0 with out_0's commands
        cpl.record(y_0)                      # ElastoDyn's outputs at t = 0 (history [y_0, y_0])
        for n in range(n_steps):
            out_next = cpl.step()            # DLL call at t_n+1 with 2 y_n - y_n-1
            ...                              # integrate over [t_n, t_n+1] with cpl.ed_inputs(s)
            cpl.record(y_next)               # ElastoDyn's outputs at t_n+1
        cpl.close()                          # final call, avrSWAP(1) = -1
    """

    def __init__(self, interface: ServoModule) -> None:
        self.interface = interface
        self.dt = interface.dt
        self.n = 0
        self._y: list[ServoInputs] = []
        self.out_n: ServoOutputs | None = None
        self.out_next: ServoOutputs | None = None
        self.last_inputs: ServoInputs | None = None
        self._awaiting_record = False

    def start(self, y_init: ServoInputs) -> ServoOutputs:
        """ServoDyn at t = 0: the DLL's first call (``SrvD_CalcOutput(0)``) and the commands at t = 0.

        ``y_init`` is what that call sees in OpenFAST: ElastoDyn's outputs at t = 0 computed with its
        *initial* inputs (no aerodynamic loads, zero generator torque, the initial ``BlPitch``). It differs
        from the final ``y_0`` (give that to :meth:`record`) only in the load- and acceleration-dependent
        records (14, 30-32, 53, 54, 69-84, 109-112), not in speeds, pitch, azimuth or wind.
        """
        self.last_inputs = y_init
        self.out_n = self.interface.calc_output(0.0, y_init)
        self.out_next = None
        self._y = []
        self.n = 0
        self._awaiting_record = True
        return self.out_n

    def step(self) -> ServoOutputs:
        """ServoDyn's update from ``t_n`` to ``t_n+1`` and its outputs at ``t_n+1`` (call before the structure step)."""
        if self.out_n is None or self._awaiting_record:
            raise RuntimeError("LooseServoCoupling: start() then record() must come before step()")
        t_n = self.n * self.dt
        u_next = extrapolate_inputs(self._y[-1], self._y[-2])
        self.last_inputs = u_next
        self.interface.update_states(t_n, u_next)
        self.out_next = self.interface.calc_output(t_n + self.dt, u_next)
        self._awaiting_record = True
        return self.out_next

    def ed_inputs(self, s: float) -> ServoOutputs:
        """ServoDyn's outputs as ElastoDyn sees them at ``t_n + s DT`` within the current step."""
        if self.out_n is None or self.out_next is None:
            raise RuntimeError("LooseServoCoupling.ed_inputs() needs step() first")
        return interpolate_outputs(self.out_n, self.out_next, float(np.clip(s, 0.0, 1.0)))

    def record(self, y: ServoInputs) -> None:
        """ElastoDyn's (and InflowWind's) outputs at the current time (t = 0 after :meth:`start`, ``t_n+1`` after
        :meth:`step`): ServoDyn's input history (the "post" input solve)."""
        if not self._awaiting_record:
            raise RuntimeError("LooseServoCoupling.record() follows start() or step()")
        self._awaiting_record = False
        if not self._y:
            self._y = [y, y]          # FAST_InitInputStateArrays: the older slot repeats t = 0
            return
        self._y = [self._y[-1], y]
        self.out_n, self.out_next = self.out_next, None
        self.n += 1

    def close(self) -> None:
        """The DLL's final call and release (``SrvD_End``)."""
        self.interface.close()
