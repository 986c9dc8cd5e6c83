"""Geometric stiffness that ElastoDyn gets from axial shortening, written as explicit matrices.

Exudyn's ``ObjectFFRFreducedOrder`` is linear in the floating frame: a mode displaces the nodes along
``Psi q`` only, so a node does not move towards the root when the body bends. ElastoDyn's kinematics do: the
position of blade node J carries ``-1/2 q^T A_J q`` along the span j3 (tower: along the vertical a2), with the
axial-reduction ("S") integrals ``A_J = I[phi'_a phi'_b + psi'_a psi'_b](J)`` (ElastoDyn.f90 ``Coeff``, lines
4965-4988 and 5208-5237). Dotting the resulting partial velocity ``-(A_J q)_a j3`` with the node's gravity +
inertia force ``F_J`` gives the generalized force ``-K_G q`` with

    K_G = sum_J A_J (F_J . j3),

``F_J . j3`` being the axial (tension-positive) force on the node. This is the only route by which
rotation stiffens the blades and gravity softens the tower in ElastoDyn's equations of motion; the
linear FFRF already contains every other term (spin softening, Coriolis, gravity on the displaced
nodes), so these matrices are added once, and nothing else is (no KBFCent/KTFAGrav on top).

Blade, node force along the span for a rotor turning with angular velocity omega about an axis through
the apex (the blade root sits at HubRad along j3 from the apex)::

    F_J . j3 = m_J [ omega_perp^2 (HubRad + r_J) - g (e_z . j3) ],   omega_perp^2 = |omega|^2 - (omega . j3)^2

so ``K_G = omega_perp^2 K_omega + (e_z . j3) K_grav`` with the constant matrices below (omega_perp^2 =
Omega^2 cos^2(precone) for a pure spin). The rotor acceleration and the tower-top accelerations are left
out of ``F_J . j3`` (the rotor acceleration gives no axial force to first order, ``(alpha x r_J j3) . j3 =
0``; the tower-top acceleration along j3 is second order for these cases).

Coriolis force of the axial shortening (:class:`AxialCoriolis`). The same shortening moves node J along the
span at ``v_ax,J = -(q^T A_J qd) j3`` (the ``- AxRedBld . QDT`` part of ElastoDyn's ``PLinVelES(...,1,:)``,
ElastoDyn.f90:7376-7391, which enters ``LinAccESt`` and, through ``AngVelEM x (LinVelHS + ...)``, the hub
DOFs' partial accelerations, lines 7393-7408). With the frame's angular velocity omega its Coriolis force
``-2 m_J omega x v_ax,J`` is missing from the linear FFRF, and so is the projection of the elastic velocity's
Coriolis force ``-2 m_J omega x v_el,J`` (``v_el,J = Phi_J qd j1 + Psi_J qd j2``) onto the axial partial
velocity ``-(A_J q)_a j3``. In the body frame (e1, e2, e3) = (j1, j2, j3), with ``s_J = A_J q`` and
``c_a,J = (Phi_a,J e1 + Psi_a,J e2) . (omega x e3) = omega_2 Phi_a,J - omega_1 Psi_a,J``::

    f_a = sum_b G_ab qd_b,   G_ab = 2 sum_J m_J (c_a,J s_b,J - s_a,J c_b,J)     (modal, skew: qd^T G qd = 0)
    F   = 2 sum_J m_J (s_J . qd) (omega_2, -omega_1, 0)                        (on the floating frame)
    M   = sum_J [x_J x F_J + (-1/2 q^T A_J q) e3 x (-2 m_J omega x v_el,J)]     (about the blade root)

with ``F_J`` the node's share of F and ``x_J = (Phi_J q, Psi_J q, r_J - 1/2 q^T A_J q)`` its position (the
last term: the elastic Coriolis force, which the FFRF applies at the unshortened arm, acts at the shortened
one).

F and M carry the ``2 m r rdot omega`` rate of change of the rotor's angular momentum as the blades shorten
(the apparent rotor inertia during a rotor-speed transient). Only omega's components normal to the span
enter G and F, so a pitch rate (about j3) does not, as in ElastoDyn with ``PitchDOF = False``. All vanish
for omega = 0 (parked cases unchanged).

Tower, with everything above node J pressing down (TMssAbvNd, ElastoDyn.f90:5110-5135)::

    K_G,tower = -g ( sum_J m_J A_J + M_top A_top ) = -g sum_J TMssAbvNd_J dH phi'_a(h_J) phi'_b(h_J)

(block-diagonal in FA and SS; ElastoDyn prints the diagonal as KTFAGrav, KTSSGrav). The dynamic part of
the vertical load (rotor weight fluctuation, vertical accelerations) is neglected.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from harness.physics.structure import BladeParameters, TowerParameters


@dataclass(frozen=True)
class BladeStiffening:
    """The two constant matrices of the blade's geometric stiffness (mode order F1, E1, F2).

    ``k_omega`` (kg m = N/m per (rad/s)^2): ``sum_J m_J (HubRad + r_J) A_J``.
    ``k_grav`` (N/m): ``-g sum_J m_J A_J`` (the stiffness for a blade pointing straight up).
    """

    k_omega: np.ndarray
    k_grav: np.ndarray

    def matrix(self, omega_perp_sq: float, up_component: float) -> np.ndarray:
        """``K_G`` (N/m) for ``omega_perp^2`` (rad^2/s^2) and ``e_z . j3`` (-)."""
        return omega_perp_sq * self.k_omega + up_component * self.k_grav


def blade_stiffening(bp: BladeParameters, hub_rad: float, gravity: float) -> BladeStiffening:
    """The matrices of :class:`BladeStiffening` from the node masses and axial-reduction integrals."""
    m = bp.elem_mass
    k_omega = np.einsum("j,abj->ab", m * (hub_rad + bp.r_nodes), bp.axred)
    k_grav = -gravity * np.einsum("j,abj->ab", m, bp.axred)
    return BladeStiffening(k_omega=k_omega, k_grav=k_grav)


def blade_state_factors(omega: np.ndarray, span_axis: np.ndarray) -> tuple[float, float]:
    """``(omega_perp^2, e_z . j3)`` from the blade frame's angular velocity and span axis (inertial)."""
    w = np.asarray(omega, dtype=float)
    j3 = np.asarray(span_axis, dtype=float)
    along = float(w @ j3)
    return float(w @ w) - along * along, float(j3[2])


@dataclass(frozen=True)
class AxialCoriolis:
    """The Coriolis terms of the blade's axial-shortening velocity (module docstring), from constant tensors.

    ``t_phi``/``t_psi`` (3, 3, 3, kg): ``sum_J m_J Phi_a,J A_bc,J`` and ``sum_J m_J Psi_a,J A_bc,J``;
    ``mass`` (N,) kg the node masses ``m_J``, ``span`` (N,) m their undeflected span from the root, ``phi``/
    ``psi`` (3, N) the mode shapes at the nodes and ``axred`` (3, 3, N) 1/m the ``A_J``. Arrays over blades
    carry a leading axis B: ``omega`` (B, 3) rad/s in the blade's body frame, ``q`` (B, 3) m, ``qd`` (B, 3)
    m/s.
    """

    t_phi: np.ndarray
    t_psi: np.ndarray
    mass: np.ndarray
    span: np.ndarray
    phi: np.ndarray
    psi: np.ndarray
    axred: np.ndarray

    def gyroscopic(self, omega: np.ndarray, q: np.ndarray) -> np.ndarray:
        """``G`` (B, 3, 3) (kg/s = N per m/s): modal force ``f = G qd`` (skew-symmetric)."""
        w = np.asarray(omega, dtype=float)
        p = np.einsum("abc,kc->kab", self.t_phi, q)     # sum_J m_J Phi_a,J s_b,J
        s = np.einsum("abc,kc->kab", self.t_psi, q)
        half = w[:, 1, None, None] * p - w[:, 0, None, None] * s
        return 2.0 * (half - np.swapaxes(half, -1, -2))

    def frame_loads(self, omega: np.ndarray, q: np.ndarray, qd: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(F, M)`` (B, 3) each, N and N m, body frame: the force on the floating frame and its moment about
        the blade root."""
        w = np.asarray(omega, dtype=float)
        sq = np.einsum("abj,ka->kbj", self.axred, q)               # s_J = A_J q, (B, 3, N)
        rate = np.einsum("kbj,kb->kj", sq, qd)                       # q^T A_J qd, (B, N)
        w_perp = np.stack([w[:, 1], -w[:, 0], np.zeros(len(w))], axis=-1)        # omega x e3
        f_nodes = 2.0 * (self.mass * rate)[..., None] * w_perp[:, None, :]      # (B, N, 3)
        shortening = -0.5 * np.einsum("kbj,kb->kj", sq, q)                     # (B, N)
        arm = np.stack([q @ self.phi, q @ self.psi, self.span + shortening], axis=-1)
        # the linear FFRF's elastic Coriolis force -2 m omega x v_el acts at the unshortened arm
        v_el = np.stack([qd @ self.phi, qd @ self.psi, np.zeros_like(rate)], axis=-1)
        f_el = -2.0 * self.mass[:, None] * np.cross(w[:, None, :], v_el)
        e3 = np.array([0.0, 0.0, 1.0])
        moment = np.cross(arm, f_nodes).sum(axis=1) + np.cross(shortening[..., None] * e3, f_el).sum(axis=1)
        return f_nodes.sum(axis=1), moment


def axial_coriolis(bp: BladeParameters) -> AxialCoriolis:
    """The tensors of :class:`AxialCoriolis` from the element masses, mode shapes and ``AxRedBld``."""
    m = bp.elem_mass
    return AxialCoriolis(t_phi=np.einsum("j,aj,bcj->abc", m, bp.phi, bp.axred),
                         t_psi=np.einsum("j,aj,bcj->abc", m, bp.psi, bp.axred),
                         mass=m.copy(), span=bp.r_nodes.copy(), phi=bp.phi.copy(), psi=bp.psi.copy(),
                         axred=bp.axred.copy())


def tower_gravity_stiffness(tp: TowerParameters, top_mass: float, gravity: float) -> np.ndarray:
    """``K_G,tower`` (4x4, N/m) in mode order (FA1, FA2, SS1, SS2)."""
    k = np.zeros((4, 4))
    m = tp.elem_mass
    k[:2, :2] = -gravity * (np.einsum("j,abj->ab", m, tp.axred_fa) + top_mass * tp.axred_fa_top)
    k[2:, 2:] = -gravity * (np.einsum("j,abj->ab", m, tp.axred_ss) + top_mass * tp.axred_ss_top)
    return k
