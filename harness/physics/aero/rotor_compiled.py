"""One rotor state's aerodynamics on the shared compiled kernels, for backends that evaluate AeroDyn once per
step from their own node motion (exudyn, reduced; issue 16): the equations of
:meth:`harness.physics.aero.rotor.RotorAero.evaluate` followed by :class:`harness.physics.mapping.LineToPointMap`.

1. InflowWind at every node at its own position and time: steady and uniform fields compiled
   (:func:`harness.physics.inflow.uniform_kernel.uniform_velocity`), any other field (TurbSim) through
   :meth:`harness.physics.inflow.base.WindField.velocity`;
2. the BEM of all nodes, the line loads and OpenFAST's Line2-to-Point load mapping onto the structural nodes
   (:func:`harness.physics.aero.rotor_kernel.rotor_loads`, as kane_native's compiled loop).

The AeroDyn and InflowWind output channels of an evaluation are kept as a raw row (:meth:`CompiledRotor.raw_row`)
and turned into channels when they are needed (:func:`aero_channels`): the rotor channels by
:func:`harness.physics.aero.rotor_outputs.rotor_channels` of the Line2-lumped hub loads, the node channels of
blade 1 as :meth:`harness.physics.aero.rotor_outputs.RotorResult.node_channels` (Alpha, Phi deg; Fx = X,
Fy = -Y N/m with X = Cx q c, Y = -Cy q c, q = rho W^2 / 2), ``Wind1VelX/Y/Z`` (m/s) at the reference point
(:func:`harness.physics.inflow.inflow_channels`, a function of the time only). The numbers equal the numpy
path's to rounding (the kernels sum in another order).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from harness.physics.aero import kernel as bem_rows
from harness.physics.aero.polars import wrap_angle
from harness.physics.aero.rotor_kernel import RotorKernelData, first_compile_lock, rotor_loads
from harness.physics.aero.rotor_outputs import rotor_channels
from harness.physics.inflow.channels import inflow_channels
from harness.physics.inflow.uniform_kernel import uniform_constants, uniform_velocity

__all__ = ["CompiledRotor", "aero_channels"]

#: BEM kernel rows kept per output node (then theta, vx, vy from the node rows)
_BEM_ROWS = (bem_rows.OUT_PHI, bem_rows.OUT_A, bem_rows.OUT_AP, bem_rows.OUT_CX, bem_rows.OUT_CY, bem_rows.OUT_W,
             bem_rows.OUT_CL, bem_rows.OUT_CD, bem_rows.OUT_CM)
_N_NODE_RAW = len(_BEM_ROWS) + 3


class CompiledRotor:
    """Packed constants and preallocated arrays of one run's aerodynamics (``aero`` a
    :class:`harness.physics.aero.rotor.RotorAero`, ``wind`` its field, ``load_map`` the
    :class:`harness.physics.mapping.LineToPointMap` onto ``n_struct`` structural nodes per blade). The node
    motion goes into ``pos``, ``vel`` (B, N, 3), ``frames`` (B, N, 3, 3) and ``root`` (B, 3, 3) (the arrays of a
    :class:`harness.physics.aero.rotor_state.RotorState`), or is passed to :meth:`evaluate`."""

    def __init__(self, aero: Any, wind: Any, load_map: Any, n_struct: int) -> None:
        b, n = aero.n_blades, aero.n_nodes
        self.aero, self.wind = aero, wind
        self.rotor_data = RotorKernelData.pack(aero, load_map).args()
        self.uniform = uniform_constants(wind)
        self.pos, self.vel = np.empty((b, n, 3)), np.empty((b, n, 3))
        self.frames, self.root = np.empty((b, n, 3, 3)), np.empty((b, 3, 3))
        self.inflow = np.empty((b, n, 3))
        self.warm_phi, self.warm_valid = np.zeros(b * n), np.zeros(b * n)
        self.bem_out, self.node_out = np.empty((bem_rows.N_OUT_ROWS, b * n)), np.empty((4, b * n))
        self.rotor_out = np.empty(11 + b)
        self.force, self.moment = np.empty((b, n, 3)), np.empty((b, n, 3))
        self.f_struct, self.m_struct = np.zeros((b, n_struct, 3)), np.zeros((b, n_struct, 3))
        self.out_index = np.array([nd - 1 for nd in aero.out_nodes], dtype=int)
        self.xs = np.zeros(3)
        self.first = True       # the first evaluation may compile the kernels: under first_compile_lock

    def evaluate(self, pitch: np.ndarray, hub: np.ndarray, shaft_axis: np.ndarray, rotor_speed: float,
                 p_struct: np.ndarray, t: float, state: Any = None) -> int:
        """The loads per unit length at the structural nodes (current positions ``p_struct`` (B, M, 3), m) into
        ``f_struct``, ``m_struct`` (N/m, N m/m) at ``t`` (s) for the node motion in ``pos``, ``vel``, ``frames``,
        ``root`` (or in ``state``, a :class:`~harness.physics.aero.rotor_state.RotorState`, copied there first),
        the blades' ``pitch`` (B,) rad, the apex ``hub`` (3,), the shaft axis and the rotor speed (rad/s).
        Returns the kernel's status (:data:`harness.physics.aero.rotor_kernel.OK` on success)."""
        if self.first:
            with first_compile_lock():
                status = self._evaluate(pitch, hub, shaft_axis, rotor_speed, p_struct, t, state)
            self.first = False
            return status
        return self._evaluate(pitch, hub, shaft_axis, rotor_speed, p_struct, t, state)

    def _evaluate(self, pitch: np.ndarray, hub: np.ndarray, shaft_axis: np.ndarray, rotor_speed: float,
                  p_struct: np.ndarray, t: float, state: Any) -> int:
        c = np.ascontiguousarray
        if state is not None:
            self.pos[...], self.vel[...] = state.positions, state.velocities
            self.frames[...], self.root[...] = state.frames, state.root_frames
        if self.uniform is None:
            self.inflow = c(self.wind.velocity(t, self.pos), dtype=float)
        else:
            uniform_velocity(self.wind.record_at(t), *self.uniform, self.pos, self.inflow)
        xs = np.asarray(shaft_axis, dtype=float)
        self.xs = xs / np.sqrt(xs @ xs)
        return rotor_loads(self.pos, self.vel, self.frames, self.root, c(pitch, dtype=float), c(hub, dtype=float),
                           self.xs, float(rotor_speed), self.inflow, c(p_struct, dtype=float), self.warm_phi,
                           self.warm_valid, *self.rotor_data, self.bem_out, self.node_out, self.rotor_out, self.force,
                           self.moment, self.f_struct, self.m_struct)

    def raw_row(self) -> np.ndarray:
        """The raw output row of the last :meth:`evaluate`: ``V_dot_x, chi0, TSR, r_max, Omega``, the hub force
        and moment (N, N m), the unit shaft axis, then per output node of blade 1 the BEM rows of
        :data:`_BEM_ROWS`, theta, Vx, Vy."""
        nb = self.aero.n_blades
        j = self.out_index
        nodes = np.concatenate([self.bem_out[list(_BEM_ROWS)][:, j], self.node_out[[3, 0, 1]][:, j]]).reshape(-1)
        return np.concatenate([self.rotor_out[:5], self.rotor_out[5 + nb:11 + nb], self.xs, nodes])

    def output_channels(self, t: float) -> dict[str, float]:
        """The channels (:func:`aero_channels`) of the last :meth:`evaluate` at ``t``."""
        ch = aero_channels(self.aero, self.wind, self.raw_row()[None, :], np.array([t]))
        return {k: float(v[0]) for k, v in ch.items()}


def aero_channels(aero: Any, wind: Any, rows: np.ndarray, times: np.ndarray) -> dict[str, np.ndarray]:
    """AeroDyn's rotor and blade-1 node channels and InflowWind's channels from the raw rows (n, :) of
    :meth:`CompiledRotor.raw_row` at ``times`` (module docstring), in the order of the numpy path."""
    out: dict[str, list[float]] = {}
    for row in rows:
        v, chi0, tsr, r_max, omega = (float(x) for x in row[:5])
        rotor = rotor_channels(row[5:8], row[8:11], row[11:14], omega, tsr, v, chi0, r_max, aero.rho)
        for name, val in rotor.items():
            out.setdefault(name, []).append(val)
    ch = {k: np.array(v) for k, v in out.items()}
    n_out = len(aero.out_nodes)
    nodes = rows[:, 14:].reshape(rows.shape[0], _N_NODE_RAW, n_out)
    for m, nd in enumerate(aero.out_nodes, start=1):
        phi, a, ap, cx, cy, w, cl, cd, cm, theta, vx, vy = (nodes[:, r, m - 1] for r in range(_N_NODE_RAW))
        qc = (0.5 * aero.rho) * aero.chord[nd - 1] * w ** 2
        y_load = -cy * qc
        pre = f"B1N{m}"
        ch.update({pre + "Alpha": np.rad2deg(wrap_angle(phi - theta)), pre + "AxInd": a, pre + "TnInd": ap,
                   pre + "Phi": np.rad2deg(phi), pre + "Fx": cx * qc, pre + "Fy": -y_load, pre + "Vx": vx,
                   pre + "Vy": vy, pre + "Vrel": w, pre + "Cl": cl, pre + "Cd": cd, pre + "Cm": cm})
    wind_rows = [inflow_channels(wind, float(t)) for t in times]
    for name in ("Wind1VelX", "Wind1VelY", "Wind1VelZ"):
        ch[name] = np.array([r[name] for r in wind_rows])
    return ch
