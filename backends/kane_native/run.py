"""kane_native as a registered backend: a case in, a Result out (structure, ServoDyn, InflowWind and AeroDyn)."""

from __future__ import annotations

import math

import numpy as np

from backends.kane_native.linearize import Mode, modes, state_matrix
from backends.kane_native.simulate import COUPLINGS, KERNELS, build, servo_loads, simulate
from harness.physics.controller.simple_vs import generator_torque_fn
from harness.results import Result
from harness.run.capabilities import LinearModel
from harness.run.registry import Option, SimOptions
from harness.spec.cases import Case
from harness.spec.dofs import DOF_NAMES, I_GEAZ, NDOF
from harness.spec.model import TurbineSpec

#: The backend's options: the load coupling scheme, the axial-shortening ablation and the implementation of the
#: loose-coupling step loop (compiled kernels or the numpy reference; the same numbers to rounding).
OPTIONS = {"coupling": Option("loose", choices=COUPLINGS), "axial_shortening": Option(True),
           "kernel": Option("compiled", choices=KERNELS)}


def run_case(spec: TurbineSpec, case: Case, options: SimOptions) -> Result:
    """Simulate ``case``. Options: ``coupling=loose|monolithic`` (load coupling scheme),
    ``axial_shortening=true|false`` (false: the ablation without the AxRed terms) and
    ``kernel=compiled|python`` (the compiled step loop, default, or the numpy path). A controller DLL's files go
    to ``options.output_dir`` as ``<options.output_stem or case name>.*`` (deleted without an output folder)."""
    opts = options.checked("kane_native", OPTIONS)
    return simulate(spec, case, progress=options.progress, coupling=opts["coupling"],
                    axial_shortening=opts["axial_shortening"], output_dir=options.output_dir,
                    output_stem=options.output_stem, kernel=opts["kernel"])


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
