"""ServoDyn's side of kane_native's compiled step loop, as arrays: ``row = (BlPitchCom_1..3 (rad), GenTrq (N m),
YawMom (N m), ElecPwr (W))``.

* :class:`SimpleServoLoop` (no controller DLL): ServoDyn's simple laws in OpenFAST's loose coupling with floats
  only -- the same sequence as :class:`harness.physics.controller.coupling.LooseServoCoupling` driving
  :class:`harness.physics.controller.servo.ServoDyn` (``SrvD_Input_ExtrapInterp1``: ``u_n+1 = 2 y_n - y_n-1``,
  the yaw through ``Angles_ExtrapInterp1``; ``SrvD_UpdateStates``, ``SrvD_CalcOutput``): the pitch stays at
  ``PitNeut``, ``GenTrq`` is the simple variable-speed law of the extrapolated ``HSS_Spd`` (or 0), ``ElecPwr =
  CalculateElecPwr``, ``YawMom = -YawSpr (Yaw - YawNeut) - YawDamp YawRate``. ServoDyn's inputs ``HSS_Spd =
  |GBRatio| QDT(GeAz)``, ``Yaw = Q(Yaw)``, ``YawRate = QDT(Yaw)`` come from the state.
* :class:`DllServoLoop`: the Bladed DLL path: :class:`LooseServoCoupling` itself with the outputs as rows (the
  per-step loop), or the same sequence on ServoDyn's inputs as vectors (``U_*`` layout of
  :mod:`harness.physics.controller.avrswap`) that the compiled loop measures: ``u_n+1 = 2 y_n - y_n-1`` by
  :func:`~harness.physics.controller.coupling.extrapolate_vector`, ``SrvD_UpdateStates`` (the DLL call) and
  ``SrvD_CalcOutput`` through :meth:`ServoDyn.update_states_vector` and :meth:`ServoDyn.calc_output_vector`.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from harness.physics.controller.avrswap import N_U, ServoInputs
from harness.physics.controller.coupling import LooseServoCoupling, extrapolate_vector
from harness.physics.controller.pitch import angles_extrap_interp
from harness.physics.controller.servo import ServoDyn
from harness.physics.controller.servodyn import ServoOutputs
from harness.spec.dofs import I_GEAZ, I_YAW, NB, NDOF

__all__ = ["DllServoLoop", "SimpleServoLoop", "servo_row"]

#: Row layout
R_GEN, R_YAW, R_PWR = NB, NB + 1, NB + 2


def servo_row(out: ServoOutputs) -> np.ndarray:
    """ServoDyn's outputs as a row (module docstring; ``None`` as 0)."""
    row = np.empty(NB + 3)
    row[:NB] = out.bl_pitch_com
    row[R_GEN] = out.gen_trq or 0.0
    row[R_YAW] = out.yaw_mom or 0.0
    row[R_PWR] = out.elec_pwr or 0.0
    return row


class SimpleServoLoop:
    """ServoDyn without a DLL in the loose coupling (module docstring); ``gbr`` the gearbox ratio."""

    uses_dll = False

    def __init__(self, servo: ServoDyn, gbr: float) -> None:
        if servo.uses_dll:
            raise ValueError("SimpleServoLoop: ServoDyn calls a controller DLL; use DllServoLoop")
        self.servo, self.gbr, self.dt = servo, abs(float(gbr)), servo.dt
        self._y: list[tuple[float, float, float]] = []
        self.n = 0

    def _inputs(self, x: np.ndarray) -> tuple[float, float, float]:
        return self.gbr * float(x[NDOF + I_GEAZ]), float(x[I_YAW]), float(x[NDOF + I_YAW])

    def _output(self, t: float, hss: float, yaw: float, yaw_rate: float) -> np.ndarray:
        s = self.servo
        row = np.empty(NB + 3)
        row[:NB] = s.pit_neut
        trq, pwr = s.generator_torque(t, hss) if s.vscontrl != 5 else (0.0, 0.0)
        row[R_GEN], row[R_PWR] = trq, pwr
        row[R_YAW] = -s.yaw_spr * (yaw - s.yaw_neut) - s.yaw_damp * yaw_rate
        return row

    def start(self, x0: np.ndarray, measure: Callable[[], ServoInputs] | None = None) -> np.ndarray:
        """ServoDyn's outputs at t = 0 from the initial state (its first ``CalcOutput``)."""
        return self._output(0.0, *self._inputs(x0))

    def record(self, x: np.ndarray, measure: Callable[[], ServoInputs] | None = None) -> None:
        """ServoDyn's input history: the inputs at the state just computed (t = 0, then ``t_n+1``)."""
        y = self._inputs(x)
        if not self._y:
            self._y = [y, y]
            return
        self._y = [self._y[1], y]
        self.n += 1

    def step(self) -> np.ndarray:
        """ServoDyn's update from ``t_n`` to ``t_n+1`` and its outputs at ``t_n+1`` from the extrapolated inputs."""
        (h1, y1, r1), (h0, y0, r0) = self._y[1], self._y[0]
        hss, yaw_rate = 2.0 * h1 - h0, 2.0 * r1 - r0
        yaw = angles_extrap_interp(y1, y0, 0.0, -1.0, 1.0)
        t_n = self.n * self.dt
        self.servo.update_states(t_n, None)
        return self._output(t_n + self.dt, hss, yaw, yaw_rate)


class DllServoLoop:
    """ServoDyn with a controller DLL.

    With ServoInputs (the per-step loop): :class:`LooseServoCoupling` with its outputs as rows, the inputs measured
    by the caller's ``measure()`` (they need ElastoDyn's output channels). With vectors (the compiled loop,
    :meth:`start_vector`, :meth:`record_vector`, :meth:`step_vector`): the same sequence on the inputs as vectors
    (:meth:`ServoInputs.as_vector`), extrapolated by :func:`extrapolate_vector`, no ServoInputs per step.
    """

    uses_dll = True

    def __init__(self, servo: ServoDyn) -> None:
        self.cpl = LooseServoCoupling(servo)
        self.servo, self.dt = servo, servo.dt
        self._y = np.zeros((2, N_U))
        self._started = False
        self.n = 0

    def start(self, x0: np.ndarray, measure: Callable[[], ServoInputs]) -> np.ndarray:
        return servo_row(self.cpl.start(measure()))

    def record(self, x: np.ndarray, measure: Callable[[], ServoInputs]) -> None:
        self.cpl.record(measure())

    def step(self) -> np.ndarray:
        return servo_row(self.cpl.step())

    def start_vector(self, y_init: np.ndarray) -> np.ndarray:
        """ServoDyn's outputs at t = 0 (the DLL's first call) from ``y_init`` (:meth:`LooseServoCoupling.start`)."""
        self._started, self.n = False, 0
        return servo_row(self.servo.calc_output_vector(0.0, y_init))

    def record_vector(self, y: np.ndarray) -> None:
        """ElastoDyn's outputs at t = 0, then at ``t_n+1`` (:meth:`LooseServoCoupling.record`)."""
        if not self._started:
            self._y[0] = self._y[1] = y
            self._started = True
            return
        self._y[0] = self._y[1]
        self._y[1] = y
        self.n += 1

    def step_vector(self) -> np.ndarray:
        """ServoDyn's update from ``t_n`` to ``t_n+1`` (the DLL call at ``t_n+1`` with ``2 y_n - y_n-1``) and its
        outputs at ``t_n+1`` (:meth:`LooseServoCoupling.step`)."""
        u_next = extrapolate_vector(self._y[1], self._y[0])
        t_n = self.n * self.dt
        self.servo.update_states_vector(t_n, u_next)
        return servo_row(self.servo.calc_output_vector(t_n + self.dt, u_next))
