"""Aero-elastic coupling of kane_native with the shared aerodynamics and the shared generator controller.

Scheme (documented in ``simulate.simulate``): OpenFAST's loose coupling. At the start of every step the
structural state at ``t_n`` gives the motion of AeroDyn's blade nodes; the BEM (``harness.physics.aero``) gives line
loads there, which are mapped onto ElastoDyn's BldNodes blade nodes conserving force and moment (OpenFAST's
Line2-to-Point load mapping, with the moment of the aerodynamic-centre offsets); the generator
torque comes from the controller at the current generator speed and the yaw moment from ServoDyn's spring.
Within the step these inputs are extrapolated linearly through ``t_{n-1}`` and ``t_n``, exactly as
OpenFAST's glue code does with ``InterpOrder = 1``; ``coupling="monolithic"`` re-evaluates them at every
right-hand-side call instead.

Motion of the aerodynamic nodes (OpenFAST's Line2-to-Line2 motion mapping from ElastoDyn's blade line
mesh, whose nodes are the root, the BldNodes element centres and the tip,
:class:`harness.physics.mapping.Line2MotionMap`): the position of an AeroDyn node is the weighted sum over
the two line-mesh nodes of its element of the node's position plus its rotated arm to the AeroDyn node
(span difference and the offsets ``BlCrvAC``, ``BlSwpAC``), the velocity likewise with the nodes' angular
velocities; the node frame is the coned frame ``i`` rotated by the elastic slopes interpolated linearly in
undeflected span (``SmllRotTrans``), i.e. ElastoDyn's ``n`` frame with pitch and twist removed.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from backends.kane_native.frames import cross, from_iec, smll_rot_trans_many, to_iec
from backends.kane_native.model import KaneModel, Kinematics, Loads
from backends.kane_native.simulate import build, simulate
from harness.physics.aero.channels import ROTOR_UNITS, aero_output_units
from harness.physics.aero.from_spec import aero_centre_offsets, rotor_aero_from_spec, wind_from_case
from harness.physics.aero.rotor import (
    RotorAero,
    RotorResult,
    RotorState,
    SteadyWind,
    WarmStart,
)
from harness.physics.controller.simple_vs import GENERATOR_UNITS, SimpleVSController, generator_outputs
from harness.physics.mapping import Line2MotionMap, LineToPointMap
from harness.results import Result
from harness.spec.cases import Case
from harness.spec.dofs import I_BLADE0, I_GEAZ, NB, NDOF
from harness.spec.model import TurbineSpec


class AeroElasticLoads:
    """``loads_fn(t, q, u, kin) -> Loads`` for kane_native: ServoDyn + aerodynamics."""

    def __init__(self, model: KaneModel, spec: TurbineSpec, case: Case, aero: RotorAero | None = None) -> None:
        self.model = model
        self.aero = aero or rotor_aero_from_spec(spec, case)
        self.wind: SteadyWind = wind_from_case(case, spec)
        self.ctrl = SimpleVSController.from_spec(spec) if case.vscontrl == 1 else None
        self.span_ad = np.asarray(spec.aero_blade.BlSpn, dtype=float)
        self.warm: WarmStart | None = None
        self._units = {**aero_output_units(len(self.aero.out_nodes)), **GENERATOR_UNITS}
        self.last: RotorResult | None = None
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
        cp, sp = np.cos(m.pitch), np.sin(m.pitch)
        coned_m = np.einsum("kjab,kbx->kjax", smll_rot_trans_many(ip_m * cp + oop_m * sp, -ip_m * sp + oop_m * cp,
                                                                  0.0), kin.i)
        pitched_m = np.stack([cp * coned_m[..., 0, :] - sp * coned_m[..., 1, :],
                              sp * coned_m[..., 0, :] + cp * coned_m[..., 1, :], coned_m[..., 2, :]], axis=-2)
        pos = self.motion.positions(pos_m, pitched_m)
        vel = self.motion.velocities(pos, pos_m, vel_m, omega_m)
        w = self.motion.matrix
        oop, ip = oop_m @ w.T, ip_m @ w.T
        rot = smll_rot_trans_many(ip * cp + oop * sp, -ip * sp + oop * cp, 0.0)     # (blades, nodes, 3, 3)
        frames = np.einsum("kjab,kbx->kjax", rot, kin.i)
        return RotorState(positions=to_iec(pos), velocities=to_iec(vel), frames=to_iec(frames),
                          pitch=np.full(NB, m.pitch), hub_position=to_iec(kin.r_q),
                          shaft_axis=to_iec(kin.c[0]), rotor_speed=float(kin.omega_h @ kin.c[0]),
                          root_frames=to_iec(kin.i))

    def __call__(self, t: float, q: np.ndarray, u: np.ndarray, kin: Kinematics) -> Loads:
        m = self.model
        state = self.rotor_state(q, u, kin)
        res = self.aero.evaluate(state, self.wind, self.warm)
        self.warm = res.warm
        self.last = res
        # AeroDyn line loads -> ElastoDyn point loads per unit length at the current node positions
        f_struct, m_struct = self.load_map(state.positions, res.force, res.moment, to_iec(kin.r_s))
        torque = 0.0 if self.ctrl is None else self.ctrl.torque(t, abs(m.gbr) * u[I_GEAZ])
        return Loads(blade_force=from_iec(f_struct), blade_moment=from_iec(m_struct), gen_torque=torque,
                     yaw_moment=-m.yaw_spring_moment(q, u))

    def outputs(self, t: float, q: np.ndarray, u: np.ndarray, kin: Kinematics, loads: Loads) -> dict[str, float]:
        res = self.last
        assert res is not None
        out = {k: float(v) for k, v in res.rotor.items() if k in ROTOR_UNITS}
        out.update(res.node_channels((0,)))
        out.update(generator_outputs(loads.gen_torque, abs(self.model.gbr) * u[I_GEAZ], self.ctrl))
        units = self._units
        return {k: v for k, v in out.items() if k in units}

    @property
    def units(self) -> dict[str, str]:
        return self._units


def simulate_coupled(spec: TurbineSpec, case: Case, progress: Callable[[float, float], None] | None = None,
                     coupling: str = "loose", axial_shortening: bool = True) -> Result:
    """A case with aerodynamics: structure + BEM + ServoDyn (see the module docstring for the scheme)."""
    setup = build(spec, case, axial_shortening=axial_shortening)
    loads = AeroElasticLoads(setup.model, spec, case)

    def outputs(t, q, u, kin, ld):
        return loads.outputs(t, q, u, kin, ld)

    outputs.units = loads.units  # type: ignore[attr-defined]
    return simulate(spec, case, progress=progress, loads_fn=loads, extra_outputs=outputs, coupling=coupling,
                    setup=setup)
