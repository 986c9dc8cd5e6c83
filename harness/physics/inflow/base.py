"""The common interface of kanewt's wind fields and InflowWind's rotation of the wind box.

Frame (OpenFAST / IEC inertial frame, used for every argument and result): ``x`` downwind at zero
yaw, ``y`` to the left looking downwind, ``z`` up from the ground; positions in m, velocities
in m/s, time in s.

Every field is evaluated the way ``IfW_FlowField.f90, IfW_FlowField_GetVelAcc`` does it:

1. If ``PropagationDir`` (delta, deg, meteorological: positive turns the propagation direction
   from +x towards -y) or the upflow angle ``VFlowAng`` (gamma, deg) is non-zero
   (``RotateWindBox``), each point is moved into the wind-file frame by a rotation about the
   reference point P_ref = (0, 0, RefHt):  p' = M (p - P_ref) + P_ref, with
   M = R_y(-gamma) R_z(-delta) =
   [[ cg cd, -cg sd, sg], [sd, cd, 0], [-sg cd, sg sd, cg]]  (c/s = cos/sin of gamma/delta),
   as built in ``InflowWind_Subs.f90, InflowWind_SetParameters`` (``RotToWind``).
2. The field returns the velocity u' in the wind-file frame at p' (zero at and below the ground,
   z' <= 0).
3. The velocity is rotated back: u = M^T u' (``RotFromWind``).

Subclasses implement step 2 in :meth:`WindField._velocity_in_wind_frame` on an (n, 3) array.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from harness.physics.inflow.errors import WindInputError

__all__ = ["WindField", "wind_box_rotation", "finite_parameter"]

FloatArray = NDArray[np.float64]


def finite_parameter(name: str, value: float, *, positive: bool = False, non_negative: bool = False) -> float:
    """``float(value)``, checked finite (and > 0 or >= 0 when asked); :class:`WindInputError` names ``name``."""
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise WindInputError(f"wind: {name} must be a number, found {value!r}") from None
    if not math.isfinite(number):
        raise WindInputError(f"wind: {name} must be finite, found {number}")
    if positive and number <= 0.0:
        raise WindInputError(f"wind: {name} must be > 0, found {number}")
    if non_negative and number < 0.0:
        raise WindInputError(f"wind: {name} must be >= 0, found {number}")
    return number


def _wrap_pi(angle: float) -> float:
    """Shift an angle (rad) into [-pi, pi] (NWTC ``MPi2Pi``)."""
    wrapped = math.fmod(angle, 2.0 * math.pi)
    if wrapped > math.pi:
        wrapped -= 2.0 * math.pi
    elif wrapped < -math.pi:
        wrapped += 2.0 * math.pi
    return wrapped


def wind_box_rotation(propagation_dir_deg: float, upflow_deg: float) -> FloatArray:
    """InflowWind's ``RotToWind`` matrix M (inertial -> wind-file frame), see the module docstring."""
    delta = _wrap_pi(math.radians(propagation_dir_deg))
    gamma = math.radians(upflow_deg)
    cd, sd = math.cos(-delta), math.sin(-delta)
    cg, sg = math.cos(-gamma), math.sin(-gamma)
    return np.array([[cg * cd, cg * sd, -sg], [-sd, cd, 0.0], [sg * cd, sg * sd, cg]])


class WindField(ABC):
    """A wind field: velocity (m/s) at inertial points and times.

    Parameters common to all fields: ``ref_height`` (m), the height of the reference point
    (0, 0, ref_height) about which the wind box is rotated and at which :meth:`hub_velocity`
    is evaluated; ``propagation_dir_deg`` (InflowWind ``PropagationDir``) and ``upflow_deg``
    (``VFlowAng``).
    """

    #: InflowWind ``WindType`` of the field.
    wind_type: int = 0

    def __init__(self, ref_height: float, propagation_dir_deg: float = 0.0, upflow_deg: float = 0.0) -> None:
        self.ref_height = finite_parameter("ref_height", ref_height, positive=True)
        self.propagation_dir_deg = finite_parameter("propagation_dir_deg", propagation_dir_deg)
        self.upflow_deg = finite_parameter("upflow_deg", upflow_deg)
        self.ref_position = np.array([0.0, 0.0, self.ref_height])
        self._rotate = self.propagation_dir_deg != 0.0 or self.upflow_deg != 0.0
        self._to_wind = wind_box_rotation(self.propagation_dir_deg, self.upflow_deg)

    def velocity(self, t: float, positions: ArrayLike) -> FloatArray:
        """Wind velocity (m/s, inertial) at ``positions`` (..., 3) (m, inertial) at time ``t`` (s).

        Returns an array of the shape of ``positions``.  Points at or below the ground get zero.
        Raises :class:`~harness.physics.inflow.errors.WindRangeError` for a point or time outside
        the field (full-field files), :class:`WindInputError` for a bad shape or a non-finite time.
        """
        p = np.asarray(positions, dtype=np.float64)
        if p.ndim == 0 or p.shape[-1] != 3:
            raise WindInputError(f"wind: positions must have shape (..., 3), found {p.shape}")
        time = float(t)
        if not math.isfinite(time):
            raise WindInputError(f"wind: time must be finite, found {time}")
        flat = p.reshape(-1, 3)
        if self._rotate:
            flat = (flat - self.ref_position) @ self._to_wind.T + self.ref_position
        vel = self._velocity_in_wind_frame(time, np.ascontiguousarray(flat))
        if self._rotate:
            vel = vel @ self._to_wind
        return vel.reshape(p.shape)

    def hub_velocity(self, t: float) -> FloatArray:
        """Velocity (3,) at the reference point (0, 0, ref_height) at time ``t``."""
        return self.velocity(t, self.ref_position)

    @abstractmethod
    def _velocity_in_wind_frame(self, t: float, positions: FloatArray) -> FloatArray:
        """Velocity (n, 3) in the wind-file frame at wind-frame ``positions`` (n, 3)."""

    def _frame_description(self) -> dict[str, Any]:
        return {
            "ref_height_m": self.ref_height,
            "propagation_dir_deg": self.propagation_dir_deg,
            "upflow_deg": self.upflow_deg,
        }

    @abstractmethod
    def describe(self) -> dict[str, Any]:
        """Provenance: the wind type, its parameters and (for files) path, size and SHA-256 (JSON-ready)."""
