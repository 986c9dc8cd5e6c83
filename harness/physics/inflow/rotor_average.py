"""AeroDyn's rotor-averaged relative wind: the ``RtVAvgxh``, ``RtVAvgyh``, ``RtVAvgzh`` channels.

What AeroDyn v5 computes (``AeroDyn.f90, DiskAvgValues``, output in ``AeroDyn_IO.f90,
Calc_WriteOutput``):

    V_avg = (1 / (B N)) sum_k sum_j V_dist(k, j)  -  (1 / (B N)) sum_k sum_j v_struct(k, j)
    RtVAvgxh = x_h . V_avg,   RtVAvgyh = y_h . V_avg,   RtVAvgzh = z_h . V_avg

* the sums run over all B blades and all N AeroDyn blade nodes of each blade (``NumBlNds``, the
  19 rows of the NREL 5MW ``AD_blade.dat``, root node at BlSpn = 0 and tip node included), with
  equal weights (no span or area weighting);
* V_dist(k, j) is the *disturbed* inflow ``m%DisturbedInflow`` (``SetDisturbedInflow``): the
  undisturbed InflowWind velocity at the node's current position (``AD_CalcWind_Rotor`` asks
  InflowWind at ``BladeMotion%Position + TranslationDisp``, inertial frame, at time t) plus the
  tower potential-flow/shadow disturbance when ``TwrPotent``/``TwrShadow`` are on (off in the
  kanewt reference decks, so V_dist is the InflowWind velocity);  with ``Skew_Mod = -1``
  (orthogonal) V_dist is first projected on x_h, which leaves the x component unchanged;
* v_struct(k, j) is the node's structural translational velocity ``BladeMotion%TranslationVel``
  (inertial: rotation, elastic deflection rates, tower and nacelle motion);
* (x_h, y_h, z_h) are the rows of ``HubMotion%Orientation``: x_h is the shaft axis pointing
  downwind (tilted and yawed), y_h and z_h rotate with the rotor.

So ``RtVAvgxh`` is the mean over the 57 nodes of the relative wind's component along the shaft,
the same V_avg . x_s that the BEM's skew and TSR use (:mod:`harness.physics.aero.rotor`).

Checked on the OpenFAST run turb_8ms_vs (tests/physics/test_inflow_rotor_average.py): at t = 0
(undeflected rotor) to the output's print precision; over the record, with the node motion
rebuilt from the printed DOFs, to 8e-4 m/s rms.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from harness.physics.inflow.base import FloatArray
from harness.physics.inflow.errors import WindInputError

__all__ = ["rotor_average_wind", "rotor_average_wind_x"]


def rotor_average_wind(inflow_velocities: ArrayLike, structural_velocities: ArrayLike) -> FloatArray:
    """V_avg (3,) m/s, inertial: mean disturbed inflow minus mean structural velocity of the nodes.

    ``inflow_velocities`` and ``structural_velocities``: (B, N, 3) m/s at AeroDyn's blade nodes
    (every node of every blade, inertial frame).  See the module docstring (``DiskAvgValues``).
    """
    wind = np.asarray(inflow_velocities, dtype=np.float64)
    motion = np.asarray(structural_velocities, dtype=np.float64)
    if wind.ndim != 3 or wind.shape[-1] != 3 or wind.shape[0] * wind.shape[1] == 0:
        raise WindInputError(f"rotor average: inflow velocities must have shape (blades, nodes, 3), found {wind.shape}")
    if motion.shape != wind.shape:
        raise WindInputError(f"rotor average: structural velocities must have the inflow's shape {wind.shape}, "
                             f"found {motion.shape}")
    n = wind.shape[0] * wind.shape[1]
    return wind.reshape(n, 3).sum(axis=0) / n - motion.reshape(n, 3).sum(axis=0) / n


def rotor_average_wind_x(inflow_velocities: ArrayLike, structural_velocities: ArrayLike,
                         hub_x_axis: ArrayLike) -> float:
    """``RtVAvgxh`` (m/s): x_h . V_avg (``AeroDyn.f90, DiskAvgValues``; ``AeroDyn_IO.f90, Calc_WriteOutput``).

    ``hub_x_axis`` (3,) is the hub's x axis (unit, inertial, along the shaft pointing downwind);
    the velocities are as in :func:`rotor_average_wind`.
    """
    axis = np.asarray(hub_x_axis, dtype=np.float64)
    if axis.shape != (3,) or not np.isfinite(axis).all() or abs(np.linalg.norm(axis) - 1.0) > 1e-6:
        raise WindInputError(f"rotor average: hub_x_axis must be a finite unit vector (3,), found {axis!r}")
    return float(rotor_average_wind(inflow_velocities, structural_velocities) @ axis)
