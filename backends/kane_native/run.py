"""kane_native as a registered backend: a case in, a Result out (structure, ServoDyn, InflowWind and AeroDyn)."""

from __future__ import annotations

import numpy as np

from backends.kane_native.linearize import Mode, modes
from backends.kane_native.simulate import COUPLINGS, build, simulate
from harness.results import Result
from harness.run.registry import Option, SimOptions
from harness.spec.cases import Case
from harness.spec.dofs import I_GEAZ, NDOF
from harness.spec.model import TurbineSpec

#: The backend's options: the load coupling scheme and the axial-shortening ablation.
OPTIONS = {"coupling": Option("loose", choices=COUPLINGS), "axial_shortening": Option(True)}


def run_case(spec: TurbineSpec, case: Case, options: SimOptions) -> Result:
    """Simulate ``case``. Options: ``coupling=loose|monolithic`` (load coupling scheme) and
    ``axial_shortening=true|false`` (false: the ablation without the AxRed terms). A controller DLL's files go
    to ``options.output_dir`` as ``<options.output_stem or case name>.*`` (deleted without an output folder)."""
    opts = options.checked("kane_native", OPTIONS)
    return simulate(spec, case, progress=options.progress, coupling=opts["coupling"],
                    axial_shortening=opts["axial_shortening"], output_dir=options.output_dir,
                    output_stem=options.output_stem)


def modes_for_case(spec: TurbineSpec, case: Case) -> list[Mode]:
    """Modes about the case's operating point with all deflections and rates zero (azimuth and rotor
    speed as the case sets them; gravity on)."""
    setup = build(spec, case)
    q0 = np.zeros(NDOF)
    u0 = np.zeros(NDOF)
    q0[I_GEAZ] = setup.x0[I_GEAZ]
    u0[I_GEAZ] = setup.x0[NDOF + I_GEAZ]
    return modes(setup.model, q0, u0)
