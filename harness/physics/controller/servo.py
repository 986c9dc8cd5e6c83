"""ServoDyn of one case: generator torque, blade pitch command and nacelle-yaw moment, with or without a DLL.

One :class:`ServoDyn` is the ServoDyn module of OpenFAST v5.0.0 (``ServoDyn.f90``) as kanewt's cases use it,
with the three entry points the glue code calls and that
:class:`~harness.physics.controller.coupling.LooseServoCoupling` drives:

* :meth:`ServoDyn.calc_output` (``SrvD_CalcOutput``) at ``t`` with the inputs ``u`` at ``t``:

  - generator torque (``Torque_CalcOutput`` / ``CalculateTorque``): zero while the generator is off line
    (``GenTiStr = True``: on line from ``TimGenOn``), else ``VSContrl = 0``: no torque (no generator model
    is used by kanewt's cases), ``VSContrl = 1``: the simple variable-speed law
    (:class:`~harness.physics.controller.simple_vs.SimpleVSController`) at ``u%HSS_Spd``, ``VSContrl = 5``: the
    DLL's demand; electrical power ``ElecPwr = T w GenEff`` (``T w / GenEff`` when motoring,
    ``CalculateElecPwr``) with the *input* speed ``u%HSS_Spd``;
  - blade pitch command (``Pitch_CalcOutput``): ``PCMode = 0``: ``PitNeut``; ``PCMode = 5``: the DLL's demand
    (:mod:`harness.physics.controller.pitch`);
  - nacelle-yaw moment (``Yaw_CalcOutput``, ``YCMode = 0``): ``YawMom = -YawSpr (u%Yaw - YawNeut) -
    YawDamp u%YawRate`` (the yaw spring of OpenFAST v5 lives in ServoDyn, not ElastoDyn).

* :meth:`ServoDyn.update_states` (``SrvD_UpdateStates`` from ``t`` to ``t + DT`` with the inputs at
  ``t + DT``): the DLL call (:meth:`BladedInterface.update_states`) and the generator's timed start-up /
  shut-down (``Torque_UpdateStates``).
* :meth:`ServoDyn.close` (``SrvD_End``): the DLL's final call and release.

With a DLL (``VSContrl = 5`` or ``PCMode = 5``) the work is :class:`~harness.physics.controller.servodyn.
BladedInterface`'s; the simple torque law (``VSContrl`` 0 or 1) then replaces the DLL's torque output, as
ServoDyn's ``Torque_CalcOutput`` selects by ``VSContrl``. Units: SI, angles in rad.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import replace
from pathlib import Path

import numpy as np

from harness.errors import SimulationError
from harness.physics.controller.avrswap import U_HSS_SPD, U_YAW, U_YAW_RATE, ServoInputs
from harness.physics.controller.errors import ControllerError
from harness.physics.controller.pitch import equal_real_nos
from harness.physics.controller.servodyn import BladedInterface, ServoOutputs, calculate_elec_pwr
from harness.physics.controller.simple_vs import SimpleVSController

__all__ = ["ServoDyn", "SERVO_UNITS", "servo_channels"]

#: ServoDyn's output channels written by every backend (``SrvD_IO.f90``, ``Set_SrvD_Outs``).
SERVO_UNITS: dict[str, str] = {"GenTq": "(kN-m)", "GenPwr": "(kW)",
                               **{f"BlPitchC{k}": "(deg)" for k in (1, 2, 3)}}


def servo_channels(out: ServoOutputs) -> dict[str, float]:
    """ServoDyn's channels at one output time: ``GenTq = GenTrq/1000`` (kN m), ``GenPwr = ElecPwr/1000`` (kW),
    ``BlPitchC{k}`` (deg), the commanded pitch (ElastoDyn's ``BldPitch{k}`` with ``PitchDOF = False``)."""
    row = {"GenTq": 1e-3 * (out.gen_trq or 0.0), "GenPwr": 1e-3 * (out.elec_pwr or 0.0)}
    for k, angle in enumerate(out.bl_pitch_com, start=1):
        row[f"BlPitchC{k}"] = math.degrees(float(angle))
    return row


class ServoDyn:
    """ServoDyn for one case (see the module docstring).

    Args:
        dt: the glue-code time step ``DT`` (s).
        vscontrl: ``VSContrl`` (0, 1 or 5); ``pcmode``: ``PCMode`` (0 or 5).
        pit_neut: ``PitNeut`` per blade (rad), the command of ``PCMode = 0`` (and before ``TPCOn``).
        gen_eff: ``GenEff`` / 100; ``tim_gen_on``: ``TimGenOn`` (s); ``tim_gen_of``: ``TimGenOf`` (s).
        simple_vs: the simple variable-speed law (required for ``VSContrl = 1``).
        yaw_spr, yaw_damp, yaw_neut: ServoDyn's nacelle-yaw spring (N m/rad), damper (N m s/rad) and neutral
            yaw (rad).
        dll: the Bladed interface (required for ``VSContrl = 5`` or ``PCMode = 5``; it owns the DLL's pitch and,
            with ``VSContrl = 5``, torque; its settings must carry the same yaw spring).
    """

    def __init__(self, *, dt: float, vscontrl: int, pcmode: int, pit_neut: Sequence[float], gen_eff: float,
                 yaw_spr: float, yaw_damp: float, yaw_neut: float = 0.0, tim_gen_on: float = 0.0,
                 tim_gen_of: float = 9999.9, simple_vs: SimpleVSController | None = None,
                 dll: BladedInterface | None = None) -> None:
        problems = []
        if vscontrl not in (0, 1, 5) or pcmode not in (0, 5):
            problems.append(f"VSContrl must be 0, 1 or 5 and PCMode 0 or 5, found {vscontrl} and {pcmode}")
        if (vscontrl == 5 or pcmode == 5) and dll is None:
            problems.append("VSContrl = 5 or PCMode = 5 needs the Bladed DLL interface")
        if vscontrl == 1 and simple_vs is None:
            problems.append("VSContrl = 1 needs the simple variable-speed law")
        if not dt > 0.0 or not 0.0 < gen_eff <= 1.0:
            problems.append(f"DT must be > 0 and GenEff in (0, 100] %, found {dt} s and {100.0 * gen_eff} %")
        if problems:
            raise ControllerError("ServoDyn: " + "; ".join(problems))
        self.dt = float(dt)
        self.vscontrl, self.pcmode = int(vscontrl), int(pcmode)
        self.pit_neut = np.array(pit_neut, dtype=float)
        self.gen_eff = float(gen_eff)
        self.simple_vs = simple_vs
        self.yaw_spr, self.yaw_damp, self.yaw_neut = float(yaw_spr), float(yaw_damp), float(yaw_neut)
        self.tim_gen_on, self.tim_gen_of = float(tim_gen_on), float(tim_gen_of)
        self.dll = dll
        self.gen_online = self.tim_gen_on <= 0.0      # SrvD_Init (GenTiStr = True)
        self.off_for_good = False
        #: the controller's files kept beside the results (set by ``from_case.servodyn_session``)
        self.output_files: list[Path] = []

    @property
    def uses_dll(self) -> bool:
        """A Bladed DLL is called: ServoDyn's inputs then need the load- and acceleration-dependent records."""
        return self.dll is not None

    def calc_output(self, t: float, u: ServoInputs) -> ServoOutputs:
        """``SrvD_CalcOutput`` at ``t`` with the inputs ``u`` at ``t`` (the DLL's first call happens here)."""
        return self.calc_output_vector(t, u.as_vector())

    def calc_output_vector(self, t: float, u: np.ndarray) -> ServoOutputs:
        """:meth:`calc_output` with the inputs as a vector (:meth:`ServoInputs.as_vector`)."""
        if self.dll is not None:
            out = self.dll.calc_output_vector(t, u)
        else:
            nb = self.pit_neut.size
            out = ServoOutputs(t, self.pit_neut.copy(), np.zeros(nb), None, None, None, self.yaw_neut, 0.0, None,
                               np.zeros(nb))
        if self.vscontrl != 5:
            trq, pwr = self._simple_torque(t, float(u[U_HSS_SPD]))
            out = replace(out, gen_trq=trq, elec_pwr=pwr)
        if out.yaw_mom is None:
            yaw, yaw_rate = float(u[U_YAW]), float(u[U_YAW_RATE])
            out = replace(out, yaw_mom=-self.yaw_spr * (yaw - self.yaw_neut) - self.yaw_damp * yaw_rate)
        return out

    def generator_torque(self, t: float, hss_spd: float) -> tuple[float, float]:
        """``(GenTrq (N m), ElecPwr (W))`` of ``VSContrl`` 0 or 1 at ``t`` and HSS speed ``hss_spd`` (rad/s)."""
        return self._simple_torque(t, hss_spd)

    def _simple_torque(self, t: float, hss_spd: float) -> tuple[float, float]:
        """``Torque_CalcOutput`` for ``VSContrl`` 0 and 1: ``(GenTrq (N m), ElecPwr (W))``."""
        if not self.gen_online or self.off_for_good or self.vscontrl == 0 or self.simple_vs is None:
            return 0.0, 0.0
        if hss_spd < 0.0 and not equal_real_nos(hss_spd, 0.0):
            raise SimulationError(f"ServoDyn at t = {t:.4f} s: u%HSS_Spd is negative ({hss_spd:g} rad/s). Simple "
                                  "variable-speed control model is not valid for motoring situations.")
        trq = self.simple_vs.law_torque(hss_spd)
        return trq, calculate_elec_pwr(trq, hss_spd, self.gen_eff)

    def update_states(self, t: float, u_next: ServoInputs | None) -> bool:
        """``SrvD_UpdateStates`` from ``t`` to ``t + DT``; True when the DLL was called (``u_next`` may be None
        without a DLL)."""
        return self.update_states_vector(t, None if u_next is None else u_next.as_vector())

    def update_states_vector(self, t: float, u_next: np.ndarray | None) -> bool:
        """:meth:`update_states` with the inputs as a vector (:meth:`ServoInputs.as_vector`)."""
        t_next = t + self.dt
        called = self.dll.update_states_vector(t, u_next) if self.dll is not None else False
        if not self.off_for_good:                        # Torque_UpdateStates, GenTiStr = GenTiStp = True
            if self.gen_online:
                self.off_for_good = t_next > self.tim_gen_of or equal_real_nos(t_next, self.tim_gen_of)
            elif t_next > self.tim_gen_on or equal_real_nos(t_next, self.tim_gen_on):
                self.gen_online = True
        return called

    def close(self, raise_errors: bool = True) -> None:
        """``SrvD_End``: the DLL's final call and release (nothing to do without a DLL)."""
        if self.dll is not None:
            self.dll.close(raise_errors=raise_errors)

    def __enter__(self) -> ServoDyn:
        return self

    def __exit__(self, exc_type: type[BaseException] | None, *exc: object) -> None:
        self.close(raise_errors=exc_type is None)
