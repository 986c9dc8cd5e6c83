"""The per-step aerodynamics of :class:`backends.exudyn.coupling.StepLoads` on the shared compiled kernels
(issue 16), the same equations as its numpy path: AeroDyn's node motion from the blade line mesh
(:func:`backends.exudyn.aero_nodes.node_motion`), then InflowWind, the BEM of all nodes and the Line2-to-Point
load mapping (:class:`harness.physics.aero.rotor_compiled.CompiledRotor`); the output channels as raw rows
(:func:`harness.physics.aero.rotor_compiled.aero_channels`).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from backends.exudyn.aero_nodes import node_motion
from harness.physics.aero.rotor_compiled import CompiledRotor, aero_channels

__all__ = ["CompiledRotorLoads", "aero_channels"]


class CompiledRotorLoads(CompiledRotor):
    """:class:`CompiledRotor` with the node motion from the blade line mesh (``motion`` the
    :class:`harness.physics.mapping.Line2MotionMap` from the mesh onto AeroDyn's nodes)."""

    def __init__(self, aero: Any, wind: Any, load_map: Any, motion: Any, n_struct: int) -> None:
        super().__init__(aero, wind, load_map, n_struct)
        c = np.ascontiguousarray
        self.interp, self.arms = c(motion.matrix, dtype=float), c(motion.arm_matrices, dtype=float)

    def evaluate_mesh(self, kin: Any, p_struct: np.ndarray, t: float, pitch: np.ndarray) -> int:
        """The loads per unit length at the structural nodes (current positions ``p_struct`` (B, M, 3)) into
        ``f_struct``, ``m_struct`` for the line-mesh motion ``kin`` (a
        :class:`backends.exudyn.modal_blades.BladeKinematics`) and the blades' ``pitch`` (B,) rad at ``t``;
        returns the kernel's status (:data:`harness.physics.aero.rotor_kernel.OK` on success)."""
        c = np.ascontiguousarray
        node_motion(c(kin.positions), c(kin.velocities), c(kin.omega), c(kin.rotvec), c(kin.pitched),
                    c(kin.coned), self.interp, self.arms, self.pos, self.vel, self.frames, self.root)
        return self.evaluate(pitch, kin.apex, kin.shaft_axis, kin.rotor_speed, p_struct, t)
