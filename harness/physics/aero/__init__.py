"""Aerodynamics shared by all structural backends: AeroDyn-v15-style BEM (Ning 2014).

* :mod:`harness.physics.aero.polars` -- airfoil tables, exact vectorised linear interpolation.
* :mod:`harness.physics.aero.bem` -- Ning's guaranteed-convergence BEM with AeroDyn's rules (equations),
  solved by the compiled kernel :mod:`harness.physics.aero.kernel`;
  :mod:`harness.physics.aero.bem_reference` is the independent numpy implementation the tests compare with.
* :mod:`harness.physics.aero.rotor_state` -- the rotor kinematics a backend hands in (conventions).
* :mod:`harness.physics.aero.rotor` -- rotor kinematics and a wind field (:mod:`harness.physics.inflow`) in,
  distributed loads out.
* :mod:`harness.physics.aero.rotor_outputs` -- AeroDyn rotor and node channels.
* :mod:`harness.physics.aero.from_spec` -- the rotor and the wind field of a spec and case.

Line loads are mapped onto structural nodes by :mod:`harness.physics.mapping`.
"""

from harness.physics.aero.bem import BEMOptions, BEMSolution, Stations, bem_solve
from harness.physics.aero.errors import AeroInputError
from harness.physics.aero.polars import Polar, PolarSet
from harness.physics.aero.rotor import RotorAero
from harness.physics.aero.rotor_outputs import RotorResult
from harness.physics.aero.rotor_state import RotorState, WarmStart, rigid_rotor_geometry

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
    "WarmStart",
    "bem_solve",
    "rigid_rotor_geometry",
]
