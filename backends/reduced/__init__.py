"""reduced: the 5-DOF literature model of structural-control studies (paper section 4).

Tower first fore-aft and side-to-side modes, one flap mode per blade, rotor azimuth prescribed at constant
speed; no yaw, drivetrain, generator inertia, elastic rotations, axial shortening, cone, structural pitch or
tilt. Equations derived in closed form with sympy (:mod:`.derive`), driven by the shared BEM and InflowWind
fields (:mod:`.coupling`); the blade pitch is a prescribed per-blade time series of the aerodynamics
(:mod:`.pitch`: the case's, the OpenFAST reference's or a file's; a controller DLL is refused, why there).
The loss-of-dynamics study against kane_native and OpenFAST is :mod:`harness.studies.loss_of_dynamics`.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from harness.run.registry import Backend


def backends() -> list[Backend]:
    from backends.reduced.model import linear_model
    from backends.reduced.simulate import run_case
    from harness.results import kanewt_version
    from harness.run.registry import Backend

    return [
        Backend(
            name="reduced",
            description="5-DOF reduced literature model (tower FA1/SS1, blade flap 1, constant rotor "
            "speed, prescribed pitch; paper section 4), sympy-derived",
            simulate=run_case,
            version=kanewt_version,
            linear_model=linear_model,
        )
    ]
