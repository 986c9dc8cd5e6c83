"""The shared aerodynamics (AeroDyn's BEM and InflowWind's field) driven by kane_native's structure.

:class:`AeroElasticLoads` turns the structural state at time ``t`` into AeroDyn's line loads on ElastoDyn's
blade nodes: the motion of AeroDyn's blade nodes (below), the wind of every node at its own position and
time (:mod:`harness.physics.inflow` through :meth:`harness.physics.aero.rotor.RotorAero.evaluate`), the BEM
(``harness.physics.aero``), and the line loads mapped onto ElastoDyn's 17 blade nodes conserving force and
moment. How these loads and ServoDyn's commands are coupled in time is :mod:`.simulate`'s business
(OpenFAST's loose coupling).

Motion of the aerodynamic nodes (OpenFAST's Line2-to-Line2 motion mapping onto ElastoDyn's blade line
mesh, whose nodes are the root, the 17 element centres and the tip): positions, velocities and the
elastic slopes are interpolated linearly in undeflected span; the node frame is the coned frame ``i``
rotated by the slopes (``SmllRotTrans``), i.e. ElastoDyn's ``n`` frame with pitch and twist removed; each
blade's own pitch turns its slopes into the coned frame.
"""

from __future__ import annotations

import numpy as np

from backends.kane_native.frames import cross, from_iec, smll_rot_trans_many, to_iec
from backends.kane_native.model import KaneModel, Kinematics, Loads
from harness.physics.aero.channels import ROTOR_UNITS, aero_output_units
from harness.physics.aero.from_spec import rotor_aero_from_spec, wind_from_case
from harness.physics.aero.rotor import RotorAero, RotorResult, RotorState, WarmStart
from harness.physics.inflow import INFLOW_UNITS, WindField, inflow_channels
from harness.physics.mapping import LineToPointMap, line2_interpolation_matrix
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
        self.aero = aero or rotor_aero_from_spec(spec, case.outputs.blade_nodes)
        self.wind: WindField = wind or wind_from_case(case, spec)
        self.span_ad = np.asarray(spec.aero_blade.BlSpn, dtype=float)
        self.warm: WarmStart | None = None
        self._units = {**aero_output_units((1,), len(self.aero.out_nodes)), **INFLOW_UNITS}
        m = model
        # ElastoDyn blade line mesh (root, element centres, tip) interpolated linearly in span onto the
        # aerodynamic nodes: shapes, slopes and axial-shortening integrals at the aero nodes.
        bp = m.params.blade
        span_ed = np.concatenate([[0.0], m.r_nodes, [m.flex_l]])
        w = line2_interpolation_matrix(span_ed, self.span_ad)

        def mesh(nodes: np.ndarray, tip: np.ndarray) -> np.ndarray:
            root = np.zeros(nodes.shape[:-1] + (1,))
            return np.concatenate([root, nodes, tip[..., None]], axis=-1) @ w.T

        self.phi_ad = mesh(m.phi, m.phi_tip)
        self.psi_ad = mesh(m.psi, m.psi_tip)
        self.dphi_ad = mesh(m.dphi, bp.dphi_tip)
        self.dpsi_ad = mesh(m.dpsi, bp.dpsi_tip)
        self.axred_ad = mesh(m.axred, m.axred_tip)
        self.load_map = LineToPointMap(self.span_ad, m.r_nodes, np.full(m.n_bn, m.dr))

    # -------------------------------------------------------------------------------------------------
    def rotor_state(self, q: np.ndarray, u: np.ndarray, kin: Kinematics) -> RotorState:
        m = self.model
        qb = q[I_BLADE0:NDOF].reshape(NB, 3)
        ub = u[I_BLADE0:NDOF].reshape(NB, 3)
        j1, j2, j3 = kin.j[:, 0, None], kin.j[:, 1, None], kin.j[:, 2, None]
        aq = np.einsum("abn,kb->kan", self.axred_ad, qb)
        axial = 0.5 * np.einsum("kan,ka->kn", aq, qb)
        r_rel = (qb @ self.phi_ad)[..., None] * j1 + (qb @ self.psi_ad)[..., None] * j2 \
            + (m.hub_rad + self.span_ad - axial)[..., None] * j3                     # from the apex
        v_el = (ub @ self.phi_ad)[..., None] * j1 + (ub @ self.psi_ad)[..., None] * j2 \
            - np.einsum("kan,ka->kn", aq, ub)[..., None] * j3
        pos = kin.r_q + r_rel
        vel = (u @ kin.v_q) + cross(kin.omega_h[None, None], r_rel) + v_el
        # slopes: ThetaOoP = sum Phi' q, ThetaIP = -sum Psi' q (ElastoDyn SetCoordSy), in the coned frame
        oop = qb @ self.dphi_ad
        ip = -(qb @ self.dpsi_ad)
        cp, sp = np.cos(m.pitch)[:, None], np.sin(m.pitch)[:, None]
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
