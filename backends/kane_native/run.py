"""kane_native as a registered backend: a case in, a Result out (structure, ServoDyn and aerodynamics)."""

from __future__ import annotations

import math

import numpy as np

from backends.kane_native.linearize import Mode, modes, state_matrix
from backends.kane_native.simulate import build, servo_loads, simulate
from harness.physics.controller.simple_vs import generator_torque_fn
from harness.results import Result
from harness.run.capabilities import LinearModel
from harness.run.registry import Option, SimOptions
from harness.spec.cases import Case
from harness.spec.dofs import DOF_NAMES, I_GEAZ, NDOF
from harness.spec.model import TurbineSpec

#: The backend's options: the load coupling scheme and the axial-shortening ablation.
OPTIONS = {"coupling": Option("loose", choices=("loose", "monolithic")), "axial_shortening": Option(True)}


def run_case(spec: TurbineSpec, case: Case, options: SimOptions) -> Result:
    """Simulate ``case``. Options: ``coupling=loose|monolithic`` (load coupling scheme) and
    ``axial_shortening=true|false`` (false: the ablation without the AxRed terms)."""
    opts = options.checked("kane_native", OPTIONS)
    coupling, axial = opts["coupling"], opts["axial_shortening"]
    torque = generator_torque_fn(spec, case.vscontrl)
    if case.aero_enabled:
        from backends.kane_native.coupled import simulate_coupled

        return simulate_coupled(spec, case, progress=options.progress, coupling=coupling, axial_shortening=axial)
    setup = build(spec, case, axial_shortening=axial)
    return simulate(spec, case, progress=options.progress, loads_fn=servo_loads(setup.model, torque),
                    coupling=coupling, setup=setup)


def modes_for_case(spec: TurbineSpec, case: Case) -> list[Mode]:
    """Modes about the case's operating point with all deflections and rates zero (azimuth and rotor
    speed as the case sets them; gravity on)."""
    setup = build(spec, case)
    q0 = np.zeros(NDOF)
    u0 = np.zeros(NDOF)
    q0[I_GEAZ] = setup.x0[I_GEAZ]
    u0[I_GEAZ] = setup.x0[NDOF + I_GEAZ]
    return modes(setup.model, q0, u0)


def linear_model_for_case(spec: TurbineSpec, case: Case, rotor_rpm: float, servo: bool) -> LinearModel:
    """The state matrix about zero deflections and rates with ``q_GeAz = 0`` and the rotor at ``rotor_rpm``
    (:func:`backends.kane_native.linearize.state_matrix`); with ``servo`` ServoDyn's loads (yaw spring and
    the generator torque law of ``case.vscontrl``) enter ``f``. Without them the model applies the yaw spring
    itself and the generator torque is zero."""
    model = build(spec, case).model
    q0, u0 = np.zeros(NDOF), np.zeros(NDOF)
    u0[I_GEAZ] = rotor_rpm * math.pi / 30.0
    loads = servo_loads(model, generator_torque_fn(spec, case.vscontrl)) if servo else None
    return LinearModel(dofs=tuple(DOF_NAMES[i] for i in model.active), a=state_matrix(model, q0, u0, loads=loads))
