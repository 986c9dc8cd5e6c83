"""The Exudyn model's initial coordinates: ElastoDyn's initial state (ElastoDyn.f90 ``Init_ContStates``,
:func:`harness.physics.initial.initial_state`) in the form the Exudyn bodies and nodes take it.

The rotor angle is the one exception: Exudyn's generator-azimuth node is never wrapped, so it starts at the
unwrapped ``Azimuth - AzimB1Up - pi/2`` (:func:`harness.physics.initial.initial_azimuth`); the outputs wrap
``Q_GeAz`` as ElastoDyn does (:mod:`backends.exudyn.outputs`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from harness.physics import initial as elastodyn_initial
from harness.physics.structure import TurbineParameters
from harness.spec.cases import Case
from harness.spec.dofs import I_BLADE0, I_GEAZ, I_TFA1, I_TSS2, I_YAW


@dataclass(frozen=True)
class InitialState:
    """ElastoDyn's generalized coordinates at t = 0 (SI, rad)."""

    q_tower: np.ndarray      # (FA1, FA2, SS1, SS2), m
    q_blade: np.ndarray      # (F1, E1, F2), m, the same for the three blades
    yaw: float               # rad
    psi: float               # internal rotor azimuth q_GeAz + q_DrTr, rad (not wrapped)
    rotor_speed: float       # rad/s
    pitch: float             # rad


def initial_state(params: TurbineParameters, case: Case) -> InitialState:
    """The initial coordinates of ``case`` on the turbine ``params``."""
    q, u = elastodyn_initial.initial_state(params, case)
    return InitialState(q_tower=q[I_TFA1:I_TSS2 + 1], q_blade=q[I_BLADE0:I_BLADE0 + 3], yaw=float(q[I_YAW]),
                        psi=elastodyn_initial.initial_azimuth(params, case.initial), rotor_speed=float(u[I_GEAZ]),
                        pitch=float(np.deg2rad(case.initial.BlPitch)))
