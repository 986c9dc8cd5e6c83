"""Aerodynamics shared by all structural backends: AeroDyn-v15-style BEM (Ning 2014).

* :mod:`harness.physics.aero.polars` -- airfoil tables, exact vectorised linear interpolation.
* :mod:`harness.physics.aero.bem` -- Ning's guaranteed-convergence BEM with AeroDyn's rules.
* :mod:`harness.physics.aero.rotor` -- rotor kinematics in, distributed loads and AeroDyn outputs out.
"""

from harness.physics.aero.bem import BEMOptions, BEMSolution, Stations, bem_solve, solve_phi
from harness.physics.aero.errors import AeroInputError
from harness.physics.aero.polars import Polar, PolarSet
from harness.physics.aero.rotor import (
    RotorAero,
    RotorResult,
    RotorState,
    SteadyWind,
    WarmStart,
    lump_line_loads,
    rigid_rotor_geometry,
    transfer_line_loads,
)

__all__ = [
    "AeroInputError",
    "BEMOptions",
    "BEMSolution",
    "Polar",
    "PolarSet",
    "RotorAero",
    "RotorResult",
    "RotorState",
    "Stations",
    "SteadyWind",
    "WarmStart",
    "bem_solve",
    "lump_line_loads",
    "rigid_rotor_geometry",
    "solve_phi",
    "transfer_line_loads",
]
