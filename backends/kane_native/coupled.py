"""The shared aerodynamics (AeroDyn's BEM and InflowWind's field) driven by kane_native's structure.

:class:`AeroElasticLoads` turns the structural state at time ``t`` into AeroDyn's line loads on ElastoDyn's
blade nodes: the motion of AeroDyn's blade nodes (below), the wind of every node at its own position and
time (:mod:`harness.physics.inflow` through :meth:`harness.physics.aero.rotor.RotorAero.evaluate`), the BEM
(``harness.physics.aero``), and the line loads mapped onto ElastoDyn's BldNodes blade nodes conserving force
and moment (OpenFAST's Line2-to-Point load mapping, with the moment of the aerodynamic-centre offsets). How
these loads and ServoDyn's commands are coupled in time is :mod:`.simulate`'s business (OpenFAST's loose
coupling).

Motion of the aerodynamic nodes (OpenFAST's Line2-to-Line2 motion mapping from ElastoDyn's blade line
mesh, whose nodes are the root, the BldNodes element centres and the tip,
:class:`harness.physics.mapping.Line2MotionMap`): the position of an AeroDyn node is the weighted sum over
the two line-mesh nodes of its element of the node's position plus its rotated arm to the AeroDyn node
(span difference and the offsets ``BlCrvAC``, ``BlSwpAC``), the velocity likewise with the nodes' angular
velocities; the node frame is the coned frame ``i`` rotated by the elastic slopes interpolated linearly in
undeflected span (``SmllRotTrans``), i.e. ElastoDyn's ``n`` frame with pitch and twist removed; each
blade's own pitch turns its slopes into the coned frame.
"""

from __future__ import annotations

import numpy as np

from backends.kane_native.frames import cross, from_iec, smll_rot_trans_many, to_iec
from backends.kane_native.model import KaneModel, Kinematics, Loads
from harness.physics.aero.channels import ROTOR_UNITS, aero_output_units
from harness.physics.aero.from_spec import aero_centre_offsets, rotor_aero_from_spec, wind_from_case
from harness.physics.aero.rotor import RotorAero, RotorResult, RotorState, WarmStart
from harness.physics.inflow import INFLOW_UNITS, WindField, inflow_channels
from harness.physics.mapping import Line2MotionMap, LineToPointMap
from harness.spec.cases import Case
from harness.spec.dofs import I_BLADE0, NB, NDOF
from harness.spec.model import TurbineSpec


class AeroElasticLoads:
    """AeroDyn's loads on kane_native's blades at one structural state and time (module docstring).

    ``aero`` (default: the spec's rotor with the case's ``[outputs] blade_nodes`` as output nodes) and ``wind``
    (default: the case's InflowWind field, :func:`~harness.physics.aero.from_spec.wind_from_case`).
    """

    def __init__(self, model: KaneModel, spec: TurbineSpec, case: Case, aero: RotorAero | None = None,
                 wind: WindField | None = None) -> None:
        self.model = model
        self.aero = aero or rotor_aero_from_spec(spec, case)
        self.wind: WindField = wind or wind_from_case(case, spec)
        self.span_ad = np.asarray(spec.aero_blade.BlSpn, dtype=float)
        self.warm: WarmStart | None = None
        self._units = {**aero_output_units(len(self.aero.out_nodes)), **INFLOW_UNITS}
        m = model
        # ElastoDyn's blade line mesh (root, element centres, tip): shapes, slopes and axial-shortening
        # integrals at its nodes; OpenFAST's Line2-to-Line2 motion mapping onto AeroDyn's nodes (with the
        # aerodynamic-centre offsets) and, for the node frames, the slopes interpolated linearly in span.
        bp = m.params.blade
        span_ed = np.concatenate([[0.0], m.r_nodes, [m.flex_l]])
        self.motion = Line2MotionMap(span_ed, self.span_ad, aero_centre_offsets(spec))

        def mesh(nodes: np.ndarray, tip: np.ndarray) -> np.ndarray:
            root = np.zeros(nodes.shape[:-1] + (1,))
            return np.concatenate([root, nodes, tip[..., None]], axis=-1)

        self.span_mesh = span_ed
        self.phi_m = mesh(m.phi, m.phi_tip)
        self.psi_m = mesh(m.psi, m.psi_tip)
        self.dphi_m = mesh(m.dphi, bp.dphi_tip)
        self.dpsi_m = mesh(m.dpsi, bp.dpsi_tip)
        self.axred_m = mesh(m.axred, m.axred_tip)
        self.load_map = LineToPointMap(self.span_ad, m.r_nodes, np.full(m.n_bn, m.dr), aero_centre_offsets(spec))

    # -------------------------------------------------------------------------------------------------
    def rotor_state(self, q: np.ndarray, u: np.ndarray, kin: Kinematics) -> RotorState:
        """AeroDyn's node motion from the state (ElastoDyn coordinates inside, IEC out).

        Line-mesh node J of blade k (ElastoDyn ``rS``, ``LinVelES``, ``AngVelEM``): ``r = r_Q + (Phi_J q) j1
        + (Psi_J q) j2 + (HubRad + s_J - 1/2 q^T S_J q) j3``, its velocity, the angular velocity
        ``omega_H + (-Psi'_J u) j1 + (Phi'_J u) j2`` and the frame: the coned frame rotated by the slopes
        ``ThetaOoP = Phi'_J q``, ``ThetaIP = -Psi'_J q`` (SmllRotTrans, SetCoordSy), then pitched; mapped
        onto AeroDyn's nodes by :class:`~harness.physics.mapping.Line2MotionMap`.
        """
        m = self.model
        qb = q[I_BLADE0:NDOF].reshape(NB, 3)
        ub = u[I_BLADE0:NDOF].reshape(NB, 3)
        j1, j2, j3 = kin.j[:, 0, None], kin.j[:, 1, None], kin.j[:, 2, None]
        aq = np.einsum("abn,kb->kan", self.axred_m, qb)
        axial = 0.5 * np.einsum("kan,ka->kn", aq, qb)
        r_rel = (qb @ self.phi_m)[..., None] * j1 + (qb @ self.psi_m)[..., None] * j2 \
            + (m.hub_rad + self.span_mesh - axial)[..., None] * j3                    # from the apex
        v_el = (ub @ self.phi_m)[..., None] * j1 + (ub @ self.psi_m)[..., None] * j2 \
            - np.einsum("kan,ka->kn", aq, ub)[..., None] * j3
        pos_m = kin.r_q + r_rel
        vel_m = (u @ kin.v_q) + cross(kin.omega_h[None, None], r_rel) + v_el
        omega_m = kin.omega_h + (-(ub @ self.dpsi_m))[..., None] * j1 + (ub @ self.dphi_m)[..., None] * j2
        # slopes: ThetaOoP = sum Phi' q, ThetaIP = -sum Psi' q (ElastoDyn SetCoordSy), in the coned frame
        oop_m = qb @ self.dphi_m
        ip_m = -(qb @ self.dpsi_m)
        cp, sp = np.cos(m.pitch)[:, None], np.sin(m.pitch)[:, None]          # each blade's own pitch
        coned_m = np.einsum("kjab,kbx->kjax", smll_rot_trans_many(ip_m * cp + oop_m * sp, -ip_m * sp + oop_m * cp,
                                                                  0.0), kin.i)
        c3, s3 = cp[..., None], sp[..., None]
        pitched_m = np.stack([c3 * coned_m[..., 0, :] - s3 * coned_m[..., 1, :],
                              s3 * coned_m[..., 0, :] + c3 * coned_m[..., 1, :], coned_m[..., 2, :]], axis=-2)
        pos = self.motion.positions(pos_m, pitched_m)
        vel = self.motion.velocities(pos, pos_m, vel_m, omega_m)
        w = self.motion.matrix
        oop, ip = oop_m @ w.T, ip_m @ w.T
        rot = smll_rot_trans_many(ip * cp + oop * sp, -ip * sp + oop * cp, 0.0)     # (blades, nodes, 3, 3)
        frames = np.einsum("kjab,kbx->kjax", rot, kin.i)
        return RotorState(positions=to_iec(pos), velocities=to_iec(vel), frames=to_iec(frames),
                          pitch=m.pitch.copy(), hub_position=to_iec(kin.r_q),
                          shaft_axis=to_iec(kin.c[0]), rotor_speed=float(kin.omega_h @ kin.c[0]),
                          root_frames=to_iec(kin.i))

    def evaluate(self, t: float, q: np.ndarray, u: np.ndarray, kin: Kinematics) -> tuple[Loads, RotorResult]:
        """AeroDyn's loads at time ``t`` (s) and state ``(q, u)`` with kinematics ``kin``: the blade line loads on
        ElastoDyn's nodes (N/m, N m/m, ElastoDyn's basis; no generator torque or yaw moment) and the rotor
        result (AeroDyn channels)."""
        state = self.rotor_state(q, u, kin)
        res = self.aero.evaluate(state, self.wind, self.warm, t=t)
        self.warm = res.warm
        # AeroDyn line loads -> ElastoDyn point loads per unit length at the current node positions
        f_struct, m_struct = self.load_map(state.positions, res.force, res.moment, to_iec(kin.r_s))
        return Loads(blade_force=from_iec(f_struct), blade_moment=from_iec(m_struct)), res

    def __call__(self, t: float, q: np.ndarray, u: np.ndarray, kin: Kinematics) -> Loads:
        """The blade loads of :meth:`evaluate` alone."""
        return self.evaluate(t, q, u, kin)[0]

    def hub_wind(self, t: float, kin: Kinematics) -> np.ndarray:
        """InflowWind's velocity (3,) m/s (inertial IEC) at the moving hub (the apex, ElastoDyn's ``HubPtMotion``)
        at time ``t``: what ServoDyn's ``HorWindV`` and ``WindDir`` are made of."""
        return self.wind.velocity(t, to_iec(kin.r_q))

    def outputs(self, t: float, res: RotorResult) -> dict[str, float]:
        """AeroDyn's rotor channels, the blade-1 node channels at the output nodes and InflowWind's
        ``Wind1VelX/Y/Z`` at time ``t`` (AeroDyn and InflowWind names and units)."""
        out = {k: float(v) for k, v in res.rotor.items() if k in ROTOR_UNITS}
        out.update(res.node_channels((0,)))
        out.update(inflow_channels(self.wind, t))
        units = self._units
        return {k: v for k, v in out.items() if k in units}

    @property
    def units(self) -> dict[str, str]:
        """Units of :meth:`outputs`' channels."""
        return self._units
