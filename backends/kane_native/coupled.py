"""Aero-elastic coupling of kane_native with the shared aerodynamics and the shared generator controller.

Scheme (documented in ``simulate.simulate``): OpenFAST's loose coupling. At the start of every step the
structural state at ``t_n`` gives the motion of AeroDyn's blade nodes; the BEM (``harness.physics.aero``) gives line
loads there, which are mapped onto ElastoDyn's 17 blade nodes conserving force and moment; the generator
torque comes from the controller at the current generator speed and the yaw moment from ServoDyn's spring.
Within the step these inputs are extrapolated linearly through ``t_{n-1}`` and ``t_n``, exactly as
OpenFAST's glue code does with ``InterpOrder = 1``; ``coupling="monolithic"`` re-evaluates them at every
right-hand-side call instead.

Motion of the aerodynamic nodes (OpenFAST's Line2-to-Line2 motion mapping onto ElastoDyn's blade line
mesh, whose nodes are the root, the 17 element centres and the tip): positions, velocities and the
elastic slopes are interpolated linearly in undeflected span; the node frame is the coned frame ``i``
rotated by the slopes (``SmllRotTrans``), i.e. ElastoDyn's ``n`` frame with pitch and twist removed.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from backends.kane_native.frames import cross, from_iec, smll_rot_trans_many, to_iec
from backends.kane_native.model import KaneModel, Kinematics, Loads
from backends.kane_native.simulate import build, simulate
from harness.physics.aero.channels import ROTOR_UNITS, aero_output_units
from harness.physics.aero.from_spec import rotor_aero_from_spec, wind_from_case
from harness.physics.aero.rotor import (
    RotorAero,
    RotorResult,
    RotorState,
    SteadyWind,
    WarmStart,
)
from harness.physics.controller.simple_vs import GENERATOR_UNITS, SimpleVSController, generator_outputs
from harness.physics.mapping import LineToPointMap, line2_interpolation_matrix
from harness.results import Result
from harness.spec.cases import Case
from harness.spec.dofs import I_BLADE0, I_GEAZ, NB, NDOF
from harness.spec.model import TurbineSpec


class AeroElasticLoads:
    """``loads_fn(t, q, u, kin) -> Loads`` for kane_native: ServoDyn + aerodynamics."""

    def __init__(self, model: KaneModel, spec: TurbineSpec, case: Case, aero: RotorAero | None = None) -> None:
        self.model = model
        self.aero = aero or rotor_aero_from_spec(spec)
        self.wind: SteadyWind = wind_from_case(case)
        self.ctrl = SimpleVSController.from_spec(spec) if case.vscontrl == 1 else None
        self.span_ad = np.asarray(spec.aero_blade.BlSpn, dtype=float)
        self.warm: WarmStart | None = None
        self._units = {**aero_output_units(), **GENERATOR_UNITS}
        self.last: RotorResult | None = None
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
        cp, sp = np.cos(m.pitch), np.sin(m.pitch)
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
