"""The shared aerodynamics driven by the reduced model's kinematics, and its generalized forces.

Motion of AeroDyn's blade nodes (spans ``s_j`` of ``AD_blade.dat``): the model's own kinematics
(:mod:`backends.reduced.derive`) evaluated at span ``s_j`` with the flap value ``f(s_j)`` interpolated
linearly in span on ElastoDyn's blade line mesh (root 0, the 17 element centres, the tip) -- the same
interpolation kane_native uses, so both see the aerodynamics at the same points. The node frames are the
*global blade frame* of the literature model: the undeflected blade frame of the rotor, rows
``i1 = R.x`` (out of plane, downwind), ``i2 = i3 x i1`` (in plane, opposite to the blade's motion),
``i3 = e_k`` (along the blade), identical at every node of a blade (no elastic slopes, no cone, no tilt);
the pitch ``pitch`` (3,) rad, one per blade, is set by the simulation before every evaluation (a prescribed
time series, :mod:`backends.reduced.pitch`) and enters the aerodynamics only (structurally the blades are
unpitched): it turns AeroDyn's node frames and the offsets below. Every node sees the wind of the case's
InflowWind field at its own position and at the time of the evaluation
(:meth:`harness.physics.aero.rotor.RotorAero.evaluate`, ``t=``): a uniform wind's time series or a TurbSim
field.
AeroDyn's aerodynamic-centre offsets ``BlCrvAC``, ``BlSwpAC`` (given at zero pitch) sit along the pitched
frame's ``j1 = cos(p) i1 - sin(p) i2`` and ``j2 = sin(p) i1 + cos(p) i2`` and move with the rotor's angular
velocity: ``p_j += BlCrvAC_j j1 + BlSwpAC_j j2``, ``v_j += omega x (BlCrvAC_j j1 + BlSwpAC_j j2)``, which is
OpenFAST's Line2-to-Line2 motion mapping (:class:`harness.physics.mapping.Line2MotionMap`) for a line whose
node frames do not rotate elastically.

Generalized aerodynamic forces: the AeroDyn line loads are mapped onto the BldNodes structural nodes with
:class:`harness.physics.mapping.LineToPointMap` (force- and moment-conserving, as for kane_native) and
projected with the model's partial velocities ``v_r`` of the structural nodes and the partial angular
velocities ``w_r`` of the rotor frame (the blade elements do not rotate elastically):
``Q_r = sum_k sum_n (F_kn . v_r(k, n) + M_kn . w_r) dR``. In the literature model ``w_r = 0``.

By default the wind at the nodes, the BEM and the load mapping run on the shared compiled kernels
(:class:`harness.physics.aero.rotor_compiled.CompiledRotor`, equal to the numpy path
:meth:`harness.physics.aero.rotor.RotorAero.evaluate` + :class:`harness.physics.mapping.LineToPointMap` to
rounding); ``compiled=False`` keeps the numpy path, which also names the node and the reason when the compiled
evaluation fails.
"""

from __future__ import annotations

import numpy as np

from backends.reduced.model import ReducedModel
from harness.errors import SimulationError
from harness.physics.aero.channels import ROTOR_UNITS as AERO_UNITS
from harness.physics.aero.channels import aero_output_units as output_units
from harness.physics.aero.from_spec import aero_centre_offsets, rotor_aero_from_spec, wind_from_case
from harness.physics.aero.rotor import RotorAero, RotorResult, RotorState, WarmStart
from harness.physics.aero.rotor_compiled import CompiledRotor, aero_channels
from harness.physics.aero.rotor_kernel import OK
from harness.physics.inflow import INFLOW_UNITS, WindField, inflow_channels
from harness.physics.mapping import LineToPointMap, line2_interpolation_matrix
from harness.spec.cases import Case
from harness.spec.model import TurbineSpec


class ReducedAero:
    """Aerodynamic generalized forces ``Q(t, q, u)`` of the reduced model (with the rotor result kept for
    outputs)."""

    def __init__(
        self, model: ReducedModel, spec: TurbineSpec, case: Case, aero: RotorAero | None = None,
        compiled: bool = True,
    ) -> None:
        self.model = model
        self.aero = aero or rotor_aero_from_spec(spec, case)
        self.wind: WindField = wind_from_case(case, spec)
        self.pitch = np.full(3, np.deg2rad(case.initial.BlPitch))
        bp = model.params.blade
        self.span_ad = np.asarray(spec.aero_blade.BlSpn, dtype=float)
        w = line2_interpolation_matrix(np.concatenate([[0.0], bp.r_nodes, [bp.flex_length]]), self.span_ad)
        self.flap_ad = w @ np.concatenate([[0.0], bp.phi[0], [bp.phi_tip[0]]])
        self.span_st = bp.r_nodes
        self.flap_st = bp.phi[0]
        self.n_ad = self.span_ad.size
        self.span_all = np.concatenate([self.span_ad, self.span_st])  # both span sets in one evaluation
        self.flap_all = np.concatenate([self.flap_ad, self.flap_st])
        self.dr = bp.dr
        self.offsets = aero_centre_offsets(spec)
        self.load_map = LineToPointMap(self.span_ad, bp.r_nodes, np.full(bp.r_nodes.size, bp.dr), self.offsets)
        self.warm: WarmStart | None = None
        self.last: RotorResult | None = None
        self.kernel = CompiledRotor(self.aero, self.wind, self.load_map, bp.r_nodes.size) if compiled else None
        self.recorded: list = []   # raw rows (compiled) or channel dicts (numpy path) of :meth:`record`

    def rotor_state(
        self, q: np.ndarray, u: np.ndarray, t: float, points: tuple[np.ndarray, np.ndarray] | None = None,
        rotor: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray] | None = None,
    ) -> RotorState:
        """AeroDyn's node motion at ``(q, u, t)``; ``points`` (positions, velocities at AeroDyn's spans,
        :meth:`ReducedModel.blade_points`) and ``rotor`` (:meth:`ReducedModel.rotor`) when the caller has them."""
        m = self.model
        pos, vel = points if points is not None else m.blade_points(q, u, t, self.span_ad, self.flap_ad)[:2]
        dcm, omega, _, apex = rotor if rotor is not None else m.rotor(q, u, t)
        frames = self.blade_frames(dcm, pos.shape[1])
        if self.offsets.any():
            cp, sp = np.cos(self.pitch)[:, None, None], np.sin(self.pitch)[:, None, None]
            j1 = cp * frames[..., 0, :] - sp * frames[..., 1, :]
            j2 = sp * frames[..., 0, :] + cp * frames[..., 1, :]
            arm = self.offsets[None, :, 0, None] * j1 + self.offsets[None, :, 1, None] * j2
            pos = pos + arm
            vel = vel + np.cross(omega, arm)
        return RotorState(
            positions=pos,
            velocities=vel,
            frames=frames,
            pitch=self.pitch,
            hub_position=apex,
            shaft_axis=dcm[0],
            rotor_speed=float(omega @ dcm[0]),
            root_frames=frames[:, 0].copy(),
        )

    @staticmethod
    def blade_frames(dcm: np.ndarray, n_nodes: int) -> np.ndarray:
        """Global blade frames ``(3, n_nodes, 3, 3)`` (rows i1, i2, i3) from the rotor frame rows."""
        rx, ry, rz = dcm
        out = np.empty((3, n_nodes, 3, 3))
        for k in range(3):
            ang = 2.0 * np.pi * k / 3.0
            i3 = np.cos(ang) * rz - np.sin(ang) * ry
            i1 = rx
            i2 = np.array([i3[1] * i1[2] - i3[2] * i1[1], i3[2] * i1[0] - i3[0] * i1[2],   # i3 x i1, the products
                           i3[0] * i1[1] - i3[1] * i1[0]])                               # of np.cross, without
            out[k, :, 0], out[k, :, 1], out[k, :, 2] = i1, i2, i3                      # its per-call overhead
        return out

    def __call__(self, t: float, q: np.ndarray, u: np.ndarray) -> np.ndarray:
        """Generalized aerodynamic forces (5,) at ``(t, q, u)``; the BEM is warm-started from the last
        call."""
        m = self.model
        pos, vel, part = m.blade_points(q, u, t, self.span_all, self.flap_all)
        na = self.n_ad
        rotor = m.rotor(q, u, t)
        state = self.rotor_state(q, u, t, (pos[:, :na], vel[:, :na]), rotor)
        p_st, v_r, w_r = pos[:, na:], part[:, na:], rotor[2]
        ker = self.kernel
        if ker is not None:
            status = ker.evaluate(state.pitch, state.hub_position, state.shaft_axis, state.rotor_speed, p_st, t,
                                  state=state)
            if status != OK:     # the numpy path names the node and the reason
                self.aero.evaluate(state, self.wind, self.warm, t=t)
                raise SimulationError(f"reduced: the compiled aerodynamics failed at t = {t:.4f} s (status "
                                      f"{status}) where the numpy path did not")
            return self.generalized_forces(q, u, t, ker.f_struct, ker.m_struct, v_r, w_r)
        res = self.aero.evaluate(state, self.wind, self.warm, t=t)
        self.warm = res.warm
        self.last = res
        f_st, m_st = self.load_map(state.positions, res.force, res.moment, p_st)
        return self.generalized_forces(q, u, t, f_st, m_st, v_r, w_r)

    def generalized_forces(
        self, q: np.ndarray, u: np.ndarray, t: float, f_st: np.ndarray, m_st: np.ndarray,
        v_r: np.ndarray | None = None, w_r: np.ndarray | None = None,
    ) -> np.ndarray:
        """``Q_r = sum_kn (F_kn . v_r(k, n) + M_kn . w_r) dR`` (5,) for loads per unit length ``f_st``,
        ``m_st`` (3, BldNodes, 3) (N/m, N m/m, IEC) at the structural blade nodes; ``v_r`` (3, BldNodes, 5, 3)
        the nodes' partial velocities at ``(q, u, t)`` when the caller has them (:meth:`ReducedModel.blade_points`,
        evaluated here otherwise) and ``w_r`` (5, 3) the rotor's partial angular velocities likewise
        (:meth:`ReducedModel.rotor`)."""
        if v_r is None:
            _, _, v_r = self.model.blade_points(q, u, t, self.span_st, self.flap_st)
        if w_r is None:
            _, _, w_r, _ = self.model.rotor(q, u, t)
        return (np.einsum("knrx,knx->r", v_r, f_st) + w_r @ m_st.sum(axis=(0, 1))) * self.dr

    def outputs(self, t: float) -> dict[str, float]:
        """Rotor and blade-1 node channels of the last evaluation (AeroDyn names and units) and InflowWind's
        ``Wind1VelX/Y/Z`` (m/s) at its output point at ``t`` (s)."""
        units = output_units(len(self.aero.out_nodes))
        if self.kernel is not None:
            ch = self.kernel.output_channels(t)
            return {k: ch[k] for k in _channel_order(ch, units)}
        res = self.last
        assert res is not None
        out = {k: float(v) for k, v in res.rotor.items() if k in AERO_UNITS}
        out.update({k: v for k, v in res.node_channels((0,)).items() if k in units})
        out.update(inflow_channels(self.wind, t))
        return out

    def record(self, t: float) -> None:
        """Keep the output row of the last evaluation at ``t`` for :meth:`output_table` (the compiled path keeps
        the raw row, :meth:`~harness.physics.aero.rotor_compiled.CompiledRotor.raw_row`, and turns all rows
        into channels at once at the end)."""
        self.recorded.append(self.kernel.raw_row() if self.kernel is not None else self.outputs(t))

    def output_table(self, times: np.ndarray) -> dict[str, np.ndarray]:
        """The channels of :meth:`outputs` of every :meth:`record`-ed evaluation, at ``times`` (s), as columns in
        :meth:`outputs`' order (the same numbers: the channel equations act row by row)."""
        if self.kernel is None:
            return {k: np.array([r[k] for r in self.recorded]) for k in self.recorded[0]}
        ch = aero_channels(self.aero, self.wind, np.array(self.recorded), np.asarray(times, dtype=float))
        return {k: ch[k] for k in _channel_order(ch, output_units(len(self.aero.out_nodes)))}

    @property
    def units(self) -> dict[str, str]:
        """Units of :meth:`outputs`' channels."""
        return {**output_units(len(self.aero.out_nodes)), **INFLOW_UNITS}


def _channel_order(ch: dict[str, float], units: dict[str, str]) -> list[str]:
    """The numpy path's channels and order: the rotor channels, blade-1's node channels with units, InflowWind's."""
    rotor = [k for k in ch if k in AERO_UNITS]
    nodes = [k for k in ch if k in units and k not in AERO_UNITS]
    return rotor + nodes + [k for k in ("Wind1VelX", "Wind1VelY", "Wind1VelZ") if k in ch]
