"""Initial conditions as ElastoDyn sets them (``Init_ContStates``, ElastoDyn.f90:3574-3733; elastodyn.md
section 1).

* generator azimuth ``q_GeAz = Azimuth - AzimB1Up - pi/2`` (rad), drivetrain twist 0, ``dq_GeAz/dt =
  RotSpeed`` (rpm -> rad/s); every other rate is zero;
* yaw ``q_Yaw = NacYaw``;
* tower ``q_TFA1 = TTDspFA`` and ``q_TSS1 = -TTDspSS`` (mode 2 gets the value only when mode 1 is off);
* blades: ``(q_F1, q_E1)`` from OoPDefl/IPDefl with the pitched tip shapes (``InitBlDefl``,
  :func:`harness.physics.structure.initial_blade_modes`), ``q_F2 = 0``; pitch ``BlPitch``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from harness.physics.structure import TurbineParameters, initial_blade_modes
from harness.spec.cases import Case


@dataclass(frozen=True)
class InitialState:
    """ElastoDyn's generalized coordinates at t = 0 (SI, rad)."""

    q_tower: np.ndarray      # (FA1, FA2, SS1, SS2), m
    q_blade: np.ndarray      # (F1, E1, F2), m, the same for the three blades
    yaw: float               # rad
    psi: float               # internal rotor azimuth q_GeAz + q_DrTr, rad
    rotor_speed: float       # rad/s
    pitch: float             # rad


def initial_state(params: TurbineParameters, case: Case) -> InitialState:
    """The initial coordinates of ``case`` on the turbine ``params``."""
    ini, dofs = case.initial, case.dofs
    q_tower = np.zeros(4)
    if dofs["TwFADOF1"]:
        q_tower[0] = ini.TTDspFA
    elif dofs["TwFADOF2"]:
        q_tower[1] = ini.TTDspFA
    if dofs["TwSSDOF1"]:
        q_tower[2] = -ini.TTDspSS
    elif dofs["TwSSDOF2"]:
        q_tower[3] = -ini.TTDspSS
    pitch = float(np.deg2rad(ini.BlPitch))
    qf, qe = initial_blade_modes(params.blade, ini.OoPDefl, ini.IPDefl, pitch, dofs["FlapDOF1"],
                                 dofs["EdgeDOF"])
    psi = float(np.deg2rad(ini.Azimuth)) - params.azim_b1_up - 0.5 * np.pi
    return InitialState(q_tower=q_tower, q_blade=np.array([qf, qe, 0.0]), yaw=float(np.deg2rad(ini.NacYaw)),
                        psi=psi, rotor_speed=ini.RotSpeed * np.pi / 30.0, pitch=pitch)
