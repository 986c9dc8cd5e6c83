"""The 16-DOF flexible multibody model of the NREL 5MW by numeric Kane's method.

Kane's equations (paper section 2, eqs. 9-11) for generalized speeds ``u = dq/dt``:
``F_r + F*_r = 0``, with the generalized inertia force ``F*_r = -sum_p m_p v_r^p . a^p
- sum_b w_r^b . (I_b alpha^b + omega^b x I_b omega^b)`` and the generalized active force ``F_r`` of
gravity, elastic and damping forces, drivetrain, generator torque, yaw spring/damper and aerodynamics.
Splitting every acceleration as ``a = sum_s v_s du_s/dt + a_t`` gives ``M(q) du/dt = f(q, u, t)`` with

    M_rs = sum_p m_p v_r.v_s + sum_b w_r.I_b w_s
    f_r  = sum_p v_r.(F_p - m_p g z2 - m_p a_t) + sum_b w_r.(M_b - I_b alpha_t - omega x I_b omega)
           - (K q + C u)_r + drivetrain, generator and yaw terms.

The kinematics are ElastoDyn's (ElastoDyn.f90 SetCoordSy,
CalculatePositions, CalculateAngularPosVelPAcc, CalculateLinearVelPAcc at OpenFAST v5.0.0): the frame
chain tower top b (SmllRotTrans of the tower-top slopes), nacelle d (yaw), shaft c (tilt), azimuth e,
hub g, per-blade g', coned i, pitched j; twisted blade shape functions; axial shortening in the positions
and partial velocities (the only source of centrifugal stiffening and gravity softening); point masses on
the blade pitch axes and tower centreline, nacelle inertia about the yaw axis only, hub inertia about the
shaft only, generator inertia on the HSS through the gearbox. Partial velocities and their time
derivatives are formed as ElastoDyn forms them (``P(I,1) = omega_parent x P(I,0)`` plus the
axial-shortening rate terms), and the equations are assembled directly as above (algebraically identical
to ElastoDyn's FillAugMat).

Vectors are in ElastoDyn's internal inertial basis ``(x, z, -y)`` (see :mod:`.frames`).

DOF order (kanewt, :mod:`harness.spec.dofs`): TFA1 TFA2 TSS1 TSS2 Yaw GeAz DrTr B1F1 B1E1 B1F2 B2F1 B2E1 B2F2
B3F1 B3E1 B3F2.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from backends.kane_native.frames import cross, smll_rot_trans
from harness.physics.structure import TurbineParameters
from harness.spec.dofs import (
    DOF_NAMES,
    I_BLADE0,
    I_DRTR,
    I_GEAZ,
    I_TFA1,
    I_TFA2,
    I_TSS1,
    I_TSS2,
    I_YAW,
    NB,
    NDOF,
    in_kanewt_order,
)

_E = np.eye(3)
A1, A2, A3 = _E[0], _E[1], _E[2]


@dataclass
class Loads:
    """Applied loads in ElastoDyn's basis. Blade loads are per unit length at the structural nodes."""

    blade_force: np.ndarray | None = None    # (3, N, 3) N/m
    blade_moment: np.ndarray | None = None   # (3, N, 3) N m/m
    nacelle_force: np.ndarray | None = None  # (3,) N at the tower top O, acting on the nacelle
    nacelle_moment: np.ndarray | None = None  # (3,) N m on the nacelle
    gen_torque: float = 0.0                  # HSS generator torque (N m), reacts on the nacelle
    yaw_moment: float | None = None          # ServoDyn YawMom (N m); None: the model applies the spring

    def extrapolate(self, previous: Loads, s: float) -> Loads:
        """``self + s (self - previous)``: OpenFAST's linear input extrapolation (InterpOrder = 1)."""
        def lin(a, b):
            if a is None:
                return None
            return a + s * (a - b)

        return Loads(blade_force=lin(self.blade_force, previous.blade_force),
                     blade_moment=lin(self.blade_moment, previous.blade_moment),
                     nacelle_force=lin(self.nacelle_force, previous.nacelle_force),
                     nacelle_moment=lin(self.nacelle_moment, previous.nacelle_moment),
                     gen_torque=lin(self.gen_torque, previous.gen_torque),
                     yaw_moment=lin(self.yaw_moment, previous.yaw_moment))


@dataclass
class Kinematics:
    """Positions, partial velocities (``v*``, ``w*``: shape (..., 16, 3)), their velocity-dependent
    derivative sums (``*_t``) and frames at one state, named as ElastoDyn.f90 names them (``RtHSdat``:
    ``rO``, ``PLinVelEO``/``PLinVelES``, ``PAngVelEN``/``PAngVelEH``, ``LinAccESt``, ``AngAccEHt``, ...)."""

    q: np.ndarray
    u: np.ndarray
    b: np.ndarray          # tower-top frame rows b1, b2, b3
    d: np.ndarray          # nacelle frame
    c: np.ndarray          # shaft frame
    e: np.ndarray          # azimuth frame
    i: np.ndarray          # (3 blades, 3, 3) coned frames
    j: np.ndarray          # (3 blades, 3, 3) pitched frames
    r_o: np.ndarray        # tower top O
    r_u: np.ndarray        # nacelle CM U
    r_q: np.ndarray        # apex Q
    r_c: np.ndarray        # hub CM C
    r_s: np.ndarray        # (3, N, 3) blade nodes
    r_qs: np.ndarray       # (3, N, 3) blade nodes relative to the apex
    r_s0s: np.ndarray      # (3, N, 3) blade nodes relative to the blade root
    r_t: np.ndarray        # (NT, 3) tower nodes
    tip_s0s: np.ndarray    # (3, 3) blade tips relative to the root
    v_o: np.ndarray
    v_u: np.ndarray
    v_q: np.ndarray
    v_c: np.ndarray
    v_s: np.ndarray        # (3, N, 16, 3)
    v_t: np.ndarray        # (NT, 16, 3)
    w_b: np.ndarray
    w_n: np.ndarray
    w_h: np.ndarray
    w_g: np.ndarray
    w_m: np.ndarray        # (3, N, 16, 3) blade element partial angular velocities
    omega_n: np.ndarray
    omega_h: np.ndarray
    omega_g: np.ndarray
    a_o_t: np.ndarray
    a_u_t: np.ndarray
    a_c_t: np.ndarray
    a_s_t: np.ndarray      # (3, N, 3)
    a_t_t: np.ndarray      # (NT, 3)
    alpha_n_t: np.ndarray
    alpha_h_t: np.ndarray
    alpha_g_t: np.ndarray


def _fixed_in(v0: np.ndarray, v01: np.ndarray, w: np.ndarray, w1: np.ndarray, om: np.ndarray, r: np.ndarray
              ) -> tuple[np.ndarray, np.ndarray]:
    """Point fixed in a rigid body at ``r`` from a parent point with partial velocities ``v0`` (and
    derivatives ``v01``): ``v = v0 + w x r``, ``v1 = v01 + w1 x r + w x (omega x r)``."""
    v = v0 + cross(w, r)
    v1 = v01 + cross(w1, r) + cross(w, cross(om, r))
    return v, v1


class KaneModel:
    """ElastoDyn-class 16-DOF model of a three-bladed turbine.

    ``dofs``: active DOF names (any subset of :data:`DOF_NAMES`, kept in kanewt order). Disabled DOFs
    keep their initial rate (ElastoDyn: ``dq/dt = u`` for every DOF, ``du/dt = 0`` for disabled ones), so
    e.g. GenDOF off holds the rotor at its initial speed. ``pitch`` is the blade pitch (rad), one per blade
    (a scalar is taken for all blades); it is a time-varying parameter of the kinematics (ElastoDyn with
    ``PitchDOF = False``: ``SetCoordSy`` rotates each blade's ``j`` frame by ``u%BlPitchCom(K)``; no pitch
    rate, inertia or pitch-rate terms enter the equations) and may be set between calls.
    ``axial_shortening=False`` drops the axial-reduction (AxRed) terms from positions and partial
    velocities: an ablation that removes centrifugal stiffening and gravity softening (not ElastoDyn).
    """

    def __init__(self, params: TurbineParameters, dofs: Sequence[str] = DOF_NAMES,
                 gravity: float | None = None, pitch: float = 0.0, axial_shortening: bool = True) -> None:
        self.params = params
        self.dofs = list(in_kanewt_order(dofs))
        self.active = np.array([DOF_NAMES.index(d) for d in self.dofs], dtype=int)
        self.gravity = params.gravity if gravity is None else float(gravity)
        self.pitch = pitch
        spec = params.spec
        bp, tp = params.blade, params.tower
        # ---- blade constants (mode order F1, E1, F2 of harness.spec.dofs.BLADE_MODES)
        self.n_bn = bp.r_nodes.size
        self.r_nodes = bp.r_nodes
        self.dr = bp.dr
        self.m_bn = bp.elem_mass
        self.phi = bp.phi
        self.psi = bp.psi
        self.dphi = bp.dphi
        self.dpsi = bp.dpsi
        self.axred = bp.axred
        self.phi_tip, self.psi_tip = bp.phi_tip, bp.psi_tip
        self.axred_tip = bp.axred_tip
        self.flex_l = bp.flex_length
        self.tip_mass = np.asarray(spec.masses.TipMass, dtype=float)
        # ---- tower constants
        self.n_tn = tp.h_nodes.size
        self.h_nodes = tp.h_nodes
        self.m_tn = tp.elem_mass
        self.phi_fa, self.phi_ss = tp.phi_fa, tp.phi_ss
        self.ax_fa, self.ax_ss = tp.axred_fa, tp.axred_ss
        self.ax_fa_top, self.ax_ss_top = tp.axred_fa_top, tp.axred_ss_top
        self.dphi_fa_top, self.dphi_ss_top = tp.dphi_fa_top, tp.dphi_ss_top
        self.tower_ht = spec.tower.TowerHt
        self.tower_bs = spec.tower.TowerBsHt
        # ---- geometry
        nac, rot = spec.nacelle, spec.rotor
        self.nac_cm = (nac.NacCMxn, nac.NacCMyn, nac.NacCMzn)
        self.twr2shft, self.overhang = nac.Twr2Shft, nac.OverHang
        self.hub_cm, self.hub_rad = rot.HubCM, rot.HubRad
        self.ct, self.st = np.cos(params.shaft_tilt), np.sin(params.shaft_tilt)
        self.cb, self.sb = np.cos(params.precone), np.sin(params.precone)
        az = 2 * np.pi * np.arange(NB) / NB
        self.caz, self.saz = np.cos(az), np.sin(az)
        # ---- masses and inertias
        self.nac_mass, self.nacd2 = params.nac_mass, params.nacd2_iner
        self.hub_mass, self.hub_iner = params.hub_mass, params.hub_iner
        self.gen_iner, self.gbr = params.gen_iner, params.gb_ratio
        self.yaw_br_mass = params.yaw_br_mass
        # ---- generalized stiffness and damping (16 x 16)
        k = np.zeros((NDOF, NDOF))
        c = np.zeros((NDOF, NDOF))
        k[0:2, 0:2], c[0:2, 0:2] = tp.k_fa, tp.c_fa
        k[2:4, 2:4], c[2:4, 2:4] = tp.k_ss, tp.c_ss
        k[I_DRTR, I_DRTR], c[I_DRTR, I_DRTR] = spec.drivetrain.DTTorSpr, spec.drivetrain.DTTorDmp
        for kk in range(NB):
            s = slice(I_BLADE0 + 3 * kk, I_BLADE0 + 3 * kk + 3)
            k[s, s], c[s, s] = bp.k_modal, bp.c_modal
        self.K, self.C = k, c
        self.yaw_spr, self.yaw_damp = spec.yaw.YawSpr, spec.yaw.YawDamp
        self.yaw_neut = np.deg2rad(spec.yaw.YawNeut)
        self.gbox_eff = spec.drivetrain.GBoxEff / 100.0
        self.axial_shortening = bool(axial_shortening)
        if not axial_shortening:
            for name in ("axred", "axred_tip", "ax_fa", "ax_ss", "ax_fa_top", "ax_ss_top"):
                setattr(self, name, np.zeros_like(getattr(self, name)))

    @property
    def pitch(self) -> np.ndarray:
        """Blade pitch angles (rad), shape (3,): blade ``k`` rotates its ``j`` frame about ``-i3``."""
        return self._pitch

    @pitch.setter
    def pitch(self, value: float | Sequence[float] | np.ndarray) -> None:
        angles = np.broadcast_to(np.asarray(value, dtype=np.float64), (NB,))
        if not np.isfinite(angles).all():
            raise ValueError(f"blade pitch must be finite, found {angles}")
        self._pitch = np.ascontiguousarray(angles, dtype=np.float64).copy()

    # ------------------------------------------------------------------------------------ kinematics
    def kinematics(self, q: np.ndarray, u: np.ndarray) -> Kinematics:
        """Frames, positions, partial velocities and velocity-dependent accelerations at (q, u)."""
        q = np.asarray(q, dtype=float)
        u = np.asarray(u, dtype=float)
        b, (d1, d2, d3), (c1, c2, c3), (e1, e2, e3), fr_i, fr_j = self._frames(q)
        j1, j2, j3 = fr_j[:, 0], fr_j[:, 1], fr_j[:, 2]
        qb = q[I_BLADE0:].reshape(NB, 3)
        ub = u[I_BLADE0:].reshape(NB, 3)
        aq = np.einsum("abn,kb->kan", self.axred, qb)        # (3 blades, 3 modes, N)
        au = np.einsum("abn,kb->kan", self.axred, ub)
        # ---- positions
        qfa, qss = q[0:2], q[2:4]
        ax_top = qfa @ self.ax_fa_top @ qfa + qss @ self.ax_ss_top @ qss
        r_o = (qfa.sum()) * A1 + (self.tower_ht - 0.5 * ax_top) * A2 + (qss.sum()) * A3
        xn, yn, zn = self.nac_cm
        r_ou = xn * d1 + zn * d2 - yn * d3
        r_oq = self.twr2shft * d2 + self.overhang * c1
        r_qc = self.hub_cm * e1
        r_s0s, r_qs, tip_s0s = self._blade_positions(qb, aq, j1, j2, j3)
        # ---- partial angular and linear velocities
        w_b, w_n, w_h, w_g, w_n1, w_h1, w_g1 = self._angular_partials(u, d2, c1)
        omega_n, omega_h, omega_g = u @ w_n, u @ w_h, u @ w_g
        v_o, v_o1 = self._yaw_bearing_partials(q, u)
        v_u, v_u1 = _fixed_in(v_o, v_o1, w_n, w_n1, omega_n, r_ou)
        v_q, v_q1 = _fixed_in(v_o, v_o1, w_n, w_n1, omega_n, r_oq)
        v_c, v_c1 = _fixed_in(v_q, v_q1, w_h, w_h1, omega_h, r_qc)
        v_s, v_s1, w_m = self._blade_partials(ub, aq, au, j1, j2, j3, r_qs, v_q, v_q1, w_h, w_h1, omega_h)
        r_t, v_t, v_t1 = self._tower_nodes(q, u)
        return Kinematics(
            q=q, u=u, b=b, d=np.array([d1, d2, d3]), c=np.array([c1, c2, c3]), e=np.array([e1, e2, e3]),
            i=fr_i, j=fr_j, r_o=r_o, r_u=r_o + r_ou, r_q=r_o + r_oq, r_c=r_o + r_oq + r_qc,
            r_s=r_o + r_oq + r_qs, r_qs=r_qs, r_s0s=r_s0s, r_t=r_t, tip_s0s=tip_s0s,
            v_o=v_o, v_u=v_u, v_q=v_q, v_c=v_c, v_s=v_s, v_t=v_t, w_b=w_b, w_n=w_n, w_h=w_h, w_g=w_g, w_m=w_m,
            omega_n=omega_n, omega_h=omega_h, omega_g=omega_g,
            a_o_t=u @ v_o1, a_u_t=u @ v_u1, a_c_t=u @ v_c1, a_s_t=np.einsum("s,knsx->knx", u, v_s1),
            a_t_t=np.einsum("s,nsx->nx", u, v_t1), alpha_n_t=u @ w_n1, alpha_h_t=u @ w_h1, alpha_g_t=u @ w_g1,
        )

    def _frames(self, q: np.ndarray) -> tuple:
        """``SetCoordSy``: tower top ``b`` = SmllRotTrans(ThetaSS, 0, ThetaFA), nacelle ``(d1, d2, d3)`` (yaw
        about b2), shaft ``(c1, c2, c3)`` (tilt), azimuth ``(e1, e2, e3)``, and per blade (axis 0) the coned
        frames ``i`` and pitched frames ``j`` (3 blades, 3 rows, 3)."""
        th_fa = -float(self.dphi_fa_top @ q[0:2])
        th_ss = float(self.dphi_ss_top @ q[2:4])
        b = smll_rot_trans(th_ss, 0.0, th_fa)
        b1, b2, b3 = b
        cy, sy = np.cos(q[I_YAW]), np.sin(q[I_YAW])
        d1, d2, d3 = cy * b1 - sy * b3, b2, sy * b1 + cy * b3
        c1, c2, c3 = self.ct * d1 + self.st * d2, -self.st * d1 + self.ct * d2, d3
        psi = q[I_GEAZ] + q[I_DRTR]
        cp_, sp_ = np.cos(psi), np.sin(psi)
        e1, e2, e3 = c1, cp_ * c2 + sp_ * c3, -sp_ * c2 + cp_ * c3
        g2p = self.caz[:, None] * e2 + self.saz[:, None] * e3
        g3p = -self.saz[:, None] * e2 + self.caz[:, None] * e3
        cb, sb = self.cb[:, None], self.sb[:, None]
        i1 = cb * e1 - sb * g3p
        i2 = g2p
        i3 = sb * e1 + cb * g3p
        cpt, spt = np.cos(self.pitch)[:, None], np.sin(self.pitch)[:, None]
        j1, j2, j3 = cpt * i1 - spt * i2, spt * i1 + cpt * i2, i3
        return b, (d1, d2, d3), (c1, c2, c3), (e1, e2, e3), np.stack([i1, i2, i3], axis=1), \
            np.stack([j1, j2, j3], axis=1)

    def _blade_positions(self, qb: np.ndarray, aq: np.ndarray, j1: np.ndarray, j2: np.ndarray, j3: np.ndarray
                         ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Blade nodes from the root ``r_s0s = (q.Phi) j1 + (q.Psi) j2 + (r - q^T A q / 2) j3`` and from the
        apex ``r_qs`` (3, N, 3), and the tips from the root (3, 3), for blade coordinates ``qb`` (3, 3) and
        ``aq = A q`` (3 blades, 3 modes, N)."""
        dx = qb @ self.phi                                   # (3, N)
        dy = qb @ self.psi
        ax = 0.5 * np.einsum("kan,ka->kn", aq, qb)
        r_s0s = dx[..., None] * j1[:, None] + dy[..., None] * j2[:, None] + \
            (self.r_nodes[None] - ax)[..., None] * j3[:, None]
        r_qs = r_s0s + self.hub_rad * j3[:, None]
        tip_ax = 0.5 * np.einsum("ka,ab,kb->k", qb, self.axred_tip, qb)
        tip_s0s = (qb @ self.phi_tip)[:, None] * j1 + (qb @ self.psi_tip)[:, None] * j2 + \
            (self.flex_l - tip_ax)[:, None] * j3
        return r_s0s, r_qs, tip_s0s

    def _angular_partials(self, u: np.ndarray, d2: np.ndarray, c1: np.ndarray) -> tuple[np.ndarray, ...]:
        """Partial angular velocities (16, 3) of the tower top ``w_b`` (slopes), nacelle ``w_n`` (+ yaw about
        d2), hub ``w_h`` (+ GeAz and DrTr about c1), generator ``w_g`` (+ gbr c1 for GeAz) and the
        derivatives ``w_n1``, ``w_h1``, ``w_g1`` (``P(I, 1) = omega_parent x P(I, 0)``, ElastoDyn
        PAngVelEN, PAngVelEH)."""
        w_b = np.zeros((NDOF, 3))
        w_b[I_TFA1] = -self.dphi_fa_top[0] * A3
        w_b[I_TFA2] = -self.dphi_fa_top[1] * A3
        w_b[I_TSS1] = self.dphi_ss_top[0] * A1
        w_b[I_TSS2] = self.dphi_ss_top[1] * A1
        omega_b = u @ w_b
        w_n = w_b.copy()
        w_n[I_YAW] = d2
        omega_n = u @ w_n
        w_n1 = np.zeros((NDOF, 3))
        w_n1[I_YAW] = cross(omega_b, d2)
        w_h = w_n.copy()
        w_h[I_GEAZ] = c1
        w_h[I_DRTR] = c1
        w_h1 = w_n1.copy()
        w_h1[I_GEAZ] = w_h1[I_DRTR] = cross(omega_n, c1)
        w_g = w_n.copy()
        w_g[I_GEAZ] = self.gbr * c1
        w_g1 = w_n1.copy()
        w_g1[I_GEAZ] = self.gbr * w_h1[I_GEAZ]
        return w_b, w_n, w_h, w_g, w_n1, w_h1, w_g1

    def _yaw_bearing_partials(self, q: np.ndarray, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Partial velocities of the yaw bearing O, ``v_o = a_mode - (A_top q)_m a2`` (tower DOFs), and their
        derivatives ``v_o1 = -(A_top u)_m a2`` (16, 3)."""
        v_o = np.zeros((NDOF, 3))
        v_o1 = np.zeros((NDOF, 3))
        afa, ass = self.ax_fa_top @ q[0:2], self.ax_ss_top @ q[2:4]
        afa_d, ass_d = self.ax_fa_top @ u[0:2], self.ax_ss_top @ u[2:4]
        for m in range(2):
            v_o[m] = A1 - afa[m] * A2
            v_o[2 + m] = A3 - ass[m] * A2
            v_o1[m] = -afa_d[m] * A2
            v_o1[2 + m] = -ass_d[m] * A2
        return v_o, v_o1

    def _blade_partials(self, ub: np.ndarray, aq: np.ndarray, au: np.ndarray, j1: np.ndarray, j2: np.ndarray,
                        j3: np.ndarray, r_qs: np.ndarray, v_q: np.ndarray, v_q1: np.ndarray, w_h: np.ndarray,
                        w_h1: np.ndarray, omega_h: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Blade-node partial velocities ``v_s``, their derivatives ``v_s1`` and the element partial angular
        velocities ``w_m`` (3, N, 16, 3): own-blade DOFs ``Phi j1 + Psi j2 - (A q) j3`` (derivative
        ``omega_H x v - (A u) j3``) and ``-Psi' j1 + Phi' j2``; hub-chain DOFs ``v_Q + w_H x r_QS`` and
        ``w_H``."""
        nbn = self.n_bn
        v_s = np.zeros((NB, nbn, NDOF, 3))
        v_s1 = np.zeros((NB, nbn, NDOF, 3))
        w_m = np.zeros((NB, nbn, NDOF, 3))
        w_m[:, :, :I_BLADE0] = w_h[:I_BLADE0]
        # blade DOF partials: Phi j1 + Psi j2 - (A q) j3   -> (blades, modes, N, 3)
        bl = self.phi[None, :, :, None] * j1[:, None, None, :] + self.psi[None, :, :, None] * j2[:, None, None, :] \
            - aq[..., None] * j3[:, None, None, :]
        v_rel = np.einsum("kmnx,km->knx", bl, ub)
        bl1 = cross(omega_h[None, None, None, :], bl) - au[..., None] * j3[:, None, None, :]
        for kk in range(NB):
            sl = slice(I_BLADE0 + 3 * kk, I_BLADE0 + 3 * kk + 3)
            v_s[kk, :, sl] = np.swapaxes(bl[kk], 0, 1)
            v_s1[kk, :, sl] = np.swapaxes(bl1[kk], 0, 1)
            w_m[kk, :, sl] = np.swapaxes(-self.dpsi[:, :, None] * j1[kk] + self.dphi[:, :, None] * j2[kk], 0, 1)
        hub = slice(0, I_BLADE0)
        r = r_qs[:, :, None, :]                                   # (3, N, 1, 3)
        v_s[:, :, hub] = v_q[None, None, hub] + cross(w_h[None, None, hub], r)
        vel_r = (v_rel + cross(omega_h[None, None], r_qs))[:, :, None, :]
        v_s1[:, :, hub] = v_q1[None, None, hub] + cross(w_h1[None, None, hub], r) + cross(w_h[None, None, hub], vel_r)
        return v_s, v_s1, w_m

    def _tower_nodes(self, q: np.ndarray, u: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Tower node positions ``r_t`` (NT, 3) (mode shapes along a1/a3, height minus ``q^T A q / 2``),
        partial velocities ``v_t`` and their derivatives ``v_t1`` (NT, 16, 3)."""
        qfa, qss, ufa, uss = q[0:2], q[2:4], u[0:2], u[2:4]
        axt = 0.5 * (np.einsum("a,abn,b->n", qfa, self.ax_fa, qfa) + np.einsum("a,abn,b->n", qss, self.ax_ss, qss))
        r_t = np.outer(qfa @ self.phi_fa, A1) + np.outer(self.tower_bs + self.h_nodes - axt, A2) + \
            np.outer(qss @ self.phi_ss, A3)
        ntn = self.n_tn
        v_t = np.zeros((ntn, NDOF, 3))
        v_t1 = np.zeros((ntn, NDOF, 3))
        afa_n = np.einsum("abn,b->an", self.ax_fa, qfa)
        ass_n = np.einsum("abn,b->an", self.ax_ss, qss)
        afa_nd = np.einsum("abn,b->an", self.ax_fa, ufa)
        ass_nd = np.einsum("abn,b->an", self.ax_ss, uss)
        for m in range(2):
            v_t[:, m] = np.outer(self.phi_fa[m], A1) - np.outer(afa_n[m], A2)
            v_t[:, 2 + m] = np.outer(self.phi_ss[m], A3) - np.outer(ass_n[m], A2)
            v_t1[:, m] = -np.outer(afa_nd[m], A2)
            v_t1[:, 2 + m] = -np.outer(ass_nd[m], A2)
        return r_t, v_t, v_t1

    # -------------------------------------------------------------------------------------- assembly
    def assemble(self, kin: Kinematics, loads: Loads | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Full 16 x 16 mass matrix and 16-vector forcing at ``kin`` (all DOFs, before selection)."""
        g = self.gravity
        u, q = kin.u, kin.q
        loads = loads or Loads()
        mass = np.einsum("n,nrx,nsx->rs", self.m_tn, kin.v_t, kin.v_t)
        mass += np.einsum("n,knrx,knsx->rs", self.m_bn, kin.v_s, kin.v_s)
        mass += self.nac_mass * kin.v_u @ kin.v_u.T + self.hub_mass * kin.v_c @ kin.v_c.T
        mass += self.yaw_br_mass * kin.v_o @ kin.v_o.T
        d2, e1, c1 = kin.d[1], kin.e[0], kin.c[0]
        wn_d2, wh_e1, wg_c1 = kin.w_n @ d2, kin.w_h @ e1, kin.w_g @ c1
        mass += self.nacd2 * np.outer(wn_d2, wn_d2) + self.hub_iner * np.outer(wh_e1, wh_e1) + \
            self.gen_iner * np.outer(wg_c1, wg_c1)

        grav = g * A2
        f = -np.einsum("n,nrx,nx->r", self.m_tn, kin.v_t, grav + kin.a_t_t)
        f -= np.einsum("n,knrx,knx->r", self.m_bn, kin.v_s, grav + kin.a_s_t)
        f -= self.nac_mass * kin.v_u @ (grav + kin.a_u_t) + self.hub_mass * kin.v_c @ (grav + kin.a_c_t)
        f -= self.yaw_br_mass * kin.v_o @ (grav + kin.a_o_t)
        # rigid-body rotary inertia: I alpha_t + omega x I omega, with I = J a a^T
        for jj, axis, w, om, al in ((self.nacd2, d2, kin.w_n, kin.omega_n, kin.alpha_n_t),
                                    (self.hub_iner, e1, kin.w_h, kin.omega_h, kin.alpha_h_t),
                                    (self.gen_iner, c1, kin.w_g, kin.omega_g, kin.alpha_g_t)):
            torque = jj * (axis * float(axis @ al) + float(axis @ om) * cross(om, axis))
            f -= w @ torque
        if np.any(self.tip_mass):
            raise NotImplementedError("blade tip masses are not modelled by kane_native yet")
        if loads.blade_force is not None:
            f += np.einsum("knrx,knx->r", kin.v_s, loads.blade_force) * self.dr
        if loads.blade_moment is not None:
            f += np.einsum("knrx,knx->r", kin.w_m, loads.blade_moment) * self.dr
        if loads.nacelle_force is not None:
            f += kin.v_o @ loads.nacelle_force
        if loads.nacelle_moment is not None:
            f += kin.w_n @ loads.nacelle_moment
        f -= self.K @ q + self.C @ u
        # generator torque (ED FillAugMat: -GBoxTrq on GeAz) and ServoDyn's yaw spring/damper
        f[I_GEAZ] -= self.gbr * loads.gen_torque
        if loads.yaw_moment is None:
            f[I_YAW] -= self.yaw_spring_moment(q, u)
        else:
            f[I_YAW] += loads.yaw_moment
        return mass, f

    def yaw_spring_moment(self, q: np.ndarray, u: np.ndarray) -> float:
        """ServoDyn's yaw spring/damper with YCMode = 0, as a restoring moment (N m):
        ``YawSpr (q_Yaw - YawNeut) + YawDamp u_Yaw`` (ServoDyn.f90:3400-3401, 3471-3475)."""
        return self.yaw_spr * (q[I_YAW] - self.yaw_neut) + self.yaw_damp * u[I_YAW]

    def select(self, mass: np.ndarray, f: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        a = self.active
        return mass[np.ix_(a, a)], f[a]

    def mass_matrix(self, q: np.ndarray, u: np.ndarray, t: float = 0.0) -> np.ndarray:
        """M(q) over the active DOFs."""
        return self.select(*self.assemble(self.kinematics(q, u)))[0]

    def forcing(self, q: np.ndarray, u: np.ndarray, t: float = 0.0, loads: Loads | None = None) -> np.ndarray:
        """f(q, u) over the active DOFs (gravity, elastic, damping, drivetrain, yaw; loads if given)."""
        return self.select(*self.assemble(self.kinematics(q, u), loads))[1]

    def accelerations(self, q: np.ndarray, u: np.ndarray, loads: Loads | None = None
                      ) -> tuple[np.ndarray, Kinematics]:
        """Full 16-vector du/dt (zero for disabled DOFs) and the kinematics used."""
        kin = self.kinematics(q, u)
        mass, f = self.select(*self.assemble(kin, loads))
        udot = np.zeros(NDOF)
        udot[self.active] = np.linalg.solve(mass, f)
        return udot, kin

    # ---------------------------------------------------------------------------------------- energy
    def energy(self, q: np.ndarray, u: np.ndarray) -> dict[str, float]:
        """Kinetic, strain (incl. drivetrain and yaw springs) and gravitational energy (J)."""
        kin = self.kinematics(q, u)
        mass, _ = self.assemble(kin)
        kinetic = 0.5 * float(u @ mass @ u)
        strain = 0.5 * float(q @ self.K @ q) + 0.5 * self.yaw_spr * (q[I_YAW] - self.yaw_neut) ** 2
        g = self.gravity
        grav = g * (float(self.m_tn @ kin.r_t[:, 1]) + float(np.sum(self.m_bn[None] * kin.r_s[..., 1]))
                    + self.nac_mass * kin.r_u[1] + self.hub_mass * kin.r_c[1] + self.yaw_br_mass * kin.r_o[1])
        return {"kinetic": kinetic, "strain": strain, "gravity": grav, "total": kinetic + strain + grav}
