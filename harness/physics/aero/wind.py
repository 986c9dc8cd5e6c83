"""Steady inflow of the shared aerodynamics (InflowWind ``WindType = 1``, steady power-law wind).

V(z) = V_hub (z / RefHt)^PLexp (m/s), propagating along (cos d, -sin d, 0) with d = PropagationDir
(InflowWind: "meteorological rotation from aligned with X, positive rotates towards -Y").
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from harness.physics.aero.errors import AeroInputError

__all__ = ["SteadyWind"]

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class SteadyWind:
    """Steady power-law wind (InflowWind ``WindType = 1``).

    ``speed`` (m/s) at ``ref_height`` (m), shear exponent ``shear_exp`` (PLexp), and
    ``propagation_dir_deg`` (PropagationDir, deg; positive rotates the propagation direction
    from +x towards -y).  Points at or below the ground (z <= 0) get zero velocity.
    """

    speed: float
    ref_height: float = 90.0
    shear_exp: float = 0.0
    propagation_dir_deg: float = 0.0

    def __post_init__(self) -> None:
        for name in ("speed", "ref_height", "shear_exp", "propagation_dir_deg"):
            if not np.isfinite(getattr(self, name)):
                raise AeroInputError(f"wind: {name} must be finite")
        if self.ref_height <= 0.0:
            raise AeroInputError(f"wind: reference height must be > 0, found {self.ref_height}")

    @property
    def direction(self) -> FloatArray:
        """Unit propagation direction (inertial)."""
        d = np.deg2rad(self.propagation_dir_deg)
        return np.array([np.cos(d), -np.sin(d), 0.0])

    def velocity(self, positions: ArrayLike) -> FloatArray:
        """Wind velocity (m/s) at ``positions`` (..., 3) (m)."""
        p = np.asarray(positions, dtype=float)
        z = p[..., 2]
        with np.errstate(invalid="ignore", divide="ignore"):
            ratio = np.where(z > 0.0, z / self.ref_height, 0.0)
            mag = (
                self.speed * ratio**self.shear_exp
                if self.shear_exp != 0.0
                else np.where(z > 0.0, self.speed, 0.0)
            )
        return mag[..., None] * self.direction
