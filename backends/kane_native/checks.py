"""The state checks after every step of kane_native's loop (both kernels): finite, and no runaway deflection."""

from __future__ import annotations

import numpy as np

from harness.errors import SimulationError
from harness.physics.integrate import first_nonfinite_channel
from harness.spec.dofs import DOF_NAMES, I_BLADE0, I_TFA1, I_TSS1, NDOF

__all__ = ["check_state"]


def check_state(x: np.ndarray, n: int, t: float) -> None:
    """Raise a :class:`SimulationError` naming the step and time when the state ``x = (q, u)`` after step ``n``
    (at ``t``, s) is not finite or a tower (100 m) or blade (200 m) deflection has run away."""
    name = first_nonfinite_channel(x, DOF_NAMES)
    if name is not None:
        raise SimulationError(
            f"kane_native: the state became non-finite ({name}) at step {n}, t = {t:.4f} s; the model is "
            "singular or unstable for this spec/case (check stiffness and masses, or reduce sim.dt)")
    if np.max(np.abs(x[:NDOF][[I_TFA1, I_TSS1]])) > 100.0 or np.max(np.abs(x[I_BLADE0:NDOF])) > 200.0:
        raise SimulationError(f"kane_native: deflections exceed 100 m at step {n}, t = {t:.4f} s; "
                              "the simulation is unstable (reduce sim.dt or check the spec)")
