"""InflowWind's output channels ``Wind1VelX``, ``Wind1VelY``, ``Wind1VelZ`` (m/s), shared by every backend.

InflowWind writes the velocity at its output points ``(WindVxiList, WindVyiList, WindVziList)`` (inertial,
fixed in space; ``InflowWind.f90``, ``InflowWind_CalcOutput``). kanewt's decks and the OpenFAST references use
one point, ``(0, 0, RefHt)``: the reference height of a steady or uniform wind (``RefHt``, ``RefHt_Uni``), the
file's hub height ``z_hub`` for a TurbSim file (``harness.deck.fst_vt``; the reference decks' InflowWind.dat
give ``WindVziList = 90``, the hub height of their ``.bts`` files). That is the field's reference point
(:meth:`~harness.physics.inflow.base.WindField.hub_velocity`).
"""

from __future__ import annotations

from harness.physics.inflow.base import WindField

__all__ = ["INFLOW_UNITS", "inflow_channels"]

#: Units of the InflowWind channels.
INFLOW_UNITS: dict[str, str] = {"Wind1VelX": "(m/s)", "Wind1VelY": "(m/s)", "Wind1VelZ": "(m/s)"}


def inflow_channels(wind: WindField, t: float) -> dict[str, float]:
    """``Wind1VelX/Y/Z`` (m/s, inertial) at the output point ``(0, 0, ref_height)`` at time ``t`` (s)."""
    vx, vy, vz = (float(v) for v in wind.hub_velocity(t))
    return {"Wind1VelX": vx, "Wind1VelY": vy, "Wind1VelZ": vz}
