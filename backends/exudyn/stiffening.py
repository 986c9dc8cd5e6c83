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
Omega^2 cos^2(precone) for a pure spin). The root's acceleration beyond its centripetal part (tower-top and
nacelle motion) adds ``-m_J (a_0 . j3 + omega_perp^2 HubRad)`` to ``F_J . j3``, i.e. ``-(a_0 . j3 +
omega_perp^2 HubRad) K_mass`` to K_G; the rotor acceleration gives no axial force to first order
(``(alpha x r_J j3) . j3 = 0``).

Inertia of the shortening displacement (:class:`AxialCoriolis`). The same shortening ``d_J = -1/2 q^T A_J q``
moves node J along the span, at ``d'_J = -q^T A_J qd`` (the ``- AxRedBld . QDT`` part of ElastoDyn's
``PLinVelES(...,1,:)``, ElastoDyn.f90:7376-7391, which enters ``LinAccESt`` and, through ``AngVelEM x
(LinVelHS + ...)``, the hub DOFs' partial accelerations, lines 7393-7408). Its acceleration in a frame with
angular velocity omega, angular acceleration alpha (body frame (e1, e2, e3) = (j1, j2, j3)) is
``d'' e3 + 2 d' omega x e3 + d (alpha x e3 + omega x (omega x e3))``, all missing from the linear FFRF, as is
the projection of the elastic velocity's Coriolis force ``-2 m_J omega x v_el,J`` (``v_el,J = Phi_J qd j1 +
Psi_J qd j2``) onto the axial partial velocity ``-(A_J q)_a j3``. With ``s_J = A_J q`` and ``c_a,J = (Phi_a,J
e1 + Psi_a,J e2) . (omega x e3) = omega_2 Phi_a,J - omega_1 Psi_a,J``::

    f_a  = sum_b G_ab qd_b,   G_ab = 2 sum_J m_J (c_a,J s_b,J - s_a,J c_b,J)    (modal, skew: qd^T G qd = 0)
    dF_J = -m_J [d''_J e3 + 2 d'_J omega x e3 + d_J (alpha x e3 + omega x (omega x e3))]
    F    = sum_J dF_J                                                           (on the floating frame)
    M    = sum_J [x_J x dF_J + d_J e3 x m_J (g - a_lin,J)]                      (about the blade root)

with ``x_J = (Phi_J q, Psi_J q, r_J + d_J)`` the node's position and ``a_lin,J = a_0 + alpha x xl_J + omega x
(omega x xl_J) + 2 omega x v_el,J + (Phi_J qdd, Psi_J qdd, 0)`` the linear FFRF's acceleration of its
unshortened position ``xl_J`` (the last term of M: the FFRF applies gravity and inertia at the unshortened
arm). F and M are ElastoDyn's generalized forces on the floating frame minus the FFRF's exactly (the unit
test differentiates ElastoDyn's node positions); they carry the ``2 m r r' omega`` rate of change of the
rotor's angular momentum as the blades shorten (the apparent rotor inertia of a rotor-speed transient) and
the shortening's inertia in the tower's side-side and fore-aft motion. The modal projections of ``dF_J``
(third order in q) are left out. Only omega's components normal to the span enter G, so a pitch rate (about
j3) does not, as in ElastoDyn with ``PitchDOF = False``. For omega = alpha = a_0 = 0 only the gravity moment
on the shortened arm remains.

Tower, with everything above node J pressing down (TMssAbvNd, ElastoDyn.f90:5110-5135)::

    K_G,tower = -g ( sum_J m_J A_J + M_top A_top ) = -g sum_J TMssAbvNd_J dH phi'_a(h_J) phi'_b(h_J)

(block-diagonal in FA and SS; ElastoDyn prints the diagonal as KTFAGrav, KTSSGrav). The dynamic part of
the vertical load (rotor weight fluctuation, vertical accelerations) is neglected.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit

from harness.physics.structure import BladeParameters, TowerParameters


@dataclass(frozen=True)
class BladeStiffening:
    """The two constant matrices of the blade's geometric stiffness (mode order F1, E1, F2).

    ``k_omega`` (kg m = N/m per (rad/s)^2): ``sum_J m_J (HubRad + r_J) A_J``.
    ``k_grav`` (N/m): ``-g sum_J m_J A_J`` (the stiffness for a blade pointing straight up).
    """

    k_omega: np.ndarray
    k_grav: np.ndarray
    #: ``sum_J m_J A_J`` (kg/m): the stiffness per unit root acceleration towards the tip (``-a_0 . j3``)
    k_mass: np.ndarray | None = None

    def matrix(self, omega_perp_sq: float, up_component: float) -> np.ndarray:
        """``K_G`` (N/m) for ``omega_perp^2`` (rad^2/s^2) and ``e_z . j3`` (-)."""
        return omega_perp_sq * self.k_omega + up_component * self.k_grav

    def matrices(self, omega_perp_sq: np.ndarray, up_component: np.ndarray) -> np.ndarray:
        """``K_G`` (B, 3, 3) of several blades at once (arrays (B,) of the arguments of :meth:`matrix`)."""
        return (np.asarray(omega_perp_sq)[:, None, None] * self.k_omega
                + np.asarray(up_component)[:, None, None] * self.k_grav)


def blade_stiffening(bp: BladeParameters, hub_rad: float, gravity: float) -> BladeStiffening:
    """The matrices of :class:`BladeStiffening` from the node masses and axial-reduction integrals."""
    m = bp.elem_mass
    k_omega = np.ascontiguousarray(np.einsum("j,abj->ab", m * (hub_rad + bp.r_nodes), bp.axred))
    k_grav = np.ascontiguousarray(-gravity * np.einsum("j,abj->ab", m, bp.axred))
    k_mass = np.ascontiguousarray(np.einsum("j,abj->ab", m, bp.axred))
    return BladeStiffening(k_omega=k_omega, k_grav=k_grav, k_mass=k_mass)


def blade_state_factors(omega: np.ndarray, span_axis: np.ndarray) -> tuple[float, float]:
    """``(omega_perp^2, e_z . j3)`` from the blade frame's angular velocity and span axis (inertial)."""
    w = np.asarray(omega, dtype=float)
    j3 = np.asarray(span_axis, dtype=float)
    along = float(w @ j3)
    return float(w @ w) - along * along, float(j3[2])


@dataclass(frozen=True)
class AxialCoriolis:
    """The inertia terms of the blade's axial shortening beyond K_G (module docstring).

    ``mass`` (N,) kg the node masses ``m_J``, ``span`` (N,) m their undeflected span from the root, ``phi``/
    ``psi`` (3, N) the mode shapes at the nodes and ``axred`` (3, 3, N) 1/m the ``A_J``. Arrays over blades
    carry a leading axis B, all in the blade's body frame: ``omega`` (B, 3) rad/s, ``alpha`` (B, 3) rad/s^2,
    ``acc0`` (B, 3) m/s^2 the root's acceleration, ``grav`` (B, 3) m/s^2 the gravity vector, ``q``, ``qd``,
    ``qdd`` (B, 3) the modal coordinates and their rates.
    """

    mass: np.ndarray
    span: np.ndarray
    phi: np.ndarray
    psi: np.ndarray
    axred: np.ndarray

    def gyroscopic(self, omega: np.ndarray, q: np.ndarray) -> np.ndarray:
        """``G`` (B, 3, 3) (kg/s = N per m/s): modal force ``f = G qd`` (skew-symmetric)."""
        z = np.zeros_like(np.asarray(q, dtype=float))
        return self.evaluate(omega, z, z, z, q, z, z)[0]

    def frame_loads(self, omega: np.ndarray, alpha: np.ndarray, acc0: np.ndarray, grav: np.ndarray,
                    q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(F, M)`` (B, 3) each, N and N m, body frame: the force on the floating frame and its moment about
        the blade root."""
        _, force, moment = self.evaluate(omega, alpha, acc0, grav, q, qd, qdd)
        return force, moment

    def step_terms(self, stiffening: BladeStiffening, hub_rad: float, gravity: float, omega: np.ndarray,
                   alpha: np.ndarray, acc0: np.ndarray, rots: np.ndarray, q: np.ndarray, qd: np.ndarray,
                   qdd: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """``(K_G, -G, F, M)`` of all blades (F, M inertial) from the inertial angular velocities,
        accelerations and root accelerations (B, 3), the blade frames ``rots`` (B, 3, 3) and the modal state
        (:func:`_step_terms`)."""
        args = (np.ascontiguousarray(x, dtype=float) for x in (omega, alpha, acc0, rots, q, qd, qdd))
        return _step_terms(stiffening.k_omega, stiffening.k_grav, stiffening.k_mass, float(hub_rad),
                           float(gravity), self.mass,
                           self.span, self.phi, self.psi, self.axred, *args)

    def evaluate(self, omega: np.ndarray, alpha: np.ndarray, acc0: np.ndarray, grav: np.ndarray, q: np.ndarray,
                 qd: np.ndarray, qdd: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(G, F, M)`` of all blades in one compiled call (:func:`_shortening_terms`)."""
        args = (np.ascontiguousarray(x, dtype=float) for x in (omega, alpha, acc0, grav, q, qd, qdd))
        return _shortening_terms(self.mass, self.span, self.phi, self.psi, self.axred, *args)


@njit(cache=True)
def _step_terms(k_omega: np.ndarray, k_grav: np.ndarray, k_mass: np.ndarray, hub_rad: float, gravity: float,
                mass: np.ndarray,
                span: np.ndarray, phi: np.ndarray, psi: np.ndarray, axred: np.ndarray, omega: np.ndarray,
                alpha: np.ndarray, acc0: np.ndarray, rots: np.ndarray, q: np.ndarray, qd: np.ndarray,
                qdd: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Per-step matrices and loads of all blades from inertial vectors and the frames ``rots`` (B, 3, 3,
    columns j1, j2, j3): ``K_G = omega_perp^2 K_omega + (e_z . j3) K_grav - (a_0 . j3 + omega_perp^2 HubRad)
    K_mass`` (``omega_perp^2 = w1^2 + w2^2`` of the body-frame omega; the last term the root's acceleration
    along the span beyond its centripetal part), the damping matrix ``-G`` and F, M in inertial components."""
    nb = q.shape[0]
    w_b, al_b, a0_b, g_b = np.zeros((nb, 3)), np.zeros((nb, 3)), np.zeros((nb, 3)), np.zeros((nb, 3))
    g_in = np.array([0.0, 0.0, -gravity])
    for k in range(nb):
        w_b[k] = rots[k].T @ omega[k]
        al_b[k] = rots[k].T @ alpha[k]
        a0_b[k] = rots[k].T @ acc0[k]
        g_b[k] = rots[k].T @ g_in
    gyro, force, moment = _shortening_terms(mass, span, phi, psi, axred, w_b, al_b, a0_b, g_b, q, qd, qdd)
    k_geo = np.zeros((nb, 3, 3))
    f_in, m_in = np.zeros((nb, 3)), np.zeros((nb, 3))
    for k in range(nb):
        w_perp_sq = w_b[k, 0] ** 2 + w_b[k, 1] ** 2
        k_geo[k] = (w_perp_sq * k_omega + rots[k, 2, 2] * k_grav
                    - (a0_b[k, 2] + w_perp_sq * hub_rad) * k_mass)
        f_in[k] = rots[k] @ force[k]
        m_in[k] = rots[k] @ moment[k]
    return k_geo, -gyro, f_in, m_in


@njit(cache=True)
def _shortening_terms(mass: np.ndarray, span: np.ndarray, phi: np.ndarray, psi: np.ndarray, axred: np.ndarray,
                      omega: np.ndarray, alpha: np.ndarray, acc0: np.ndarray, grav: np.ndarray, q: np.ndarray,
                      qd: np.ndarray, qdd: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """G, F, M of :class:`AxialCoriolis` (module docstring) per blade k and node J, body frame:
    ``s_J = A_J q``, ``c_a,J = w2 Phi_a,J - w1 Psi_a,J``, ``G_ab = 2 sum m_J (c_a s_b - s_a c_b)``;
    ``d = -1/2 q^T A_J q`` and its rates; ``dF_J = -m_J [d'' e3 + 2 d' omega x e3 + d (alpha x e3 + omega x
    (omega x e3))]``; ``F = sum dF_J``, ``M = sum x_J x dF_J + d e3 x m_J (g - a_lin,J)``."""
    nb, nn = q.shape[0], mass.size
    gyro, force, moment = np.zeros((nb, 3, 3)), np.zeros((nb, 3)), np.zeros((nb, 3))
    s, c = np.zeros(3), np.zeros(3)
    for k in range(nb):
        w1, w2, w3 = omega[k, 0], omega[k, 1], omega[k, 2]
        a1, a2 = alpha[k, 0], alpha[k, 1]
        ww = w1 * w1 + w2 * w2
        for j in range(nn):
            x1 = x2 = v1 = v2 = c1 = c2 = d = dd = ddd = 0.0
            for a in range(3):
                s[a] = sd = 0.0
                for b in range(3):
                    s[a] += axred[a, b, j] * q[k, b]
                    sd += axred[a, b, j] * qd[k, b]
                c[a] = w2 * phi[a, j] - w1 * psi[a, j]
                x1 += phi[a, j] * q[k, a]
                x2 += psi[a, j] * q[k, a]
                v1 += phi[a, j] * qd[k, a]
                v2 += psi[a, j] * qd[k, a]
                c1 += phi[a, j] * qdd[k, a]
                c2 += psi[a, j] * qdd[k, a]
                d -= 0.5 * s[a] * q[k, a]
                dd -= s[a] * qd[k, a]
                ddd -= sd * qd[k, a] + s[a] * qdd[k, a]
            m = mass[j]
            for a in range(3):
                for b in range(3):
                    gyro[k, a, b] += 2.0 * m * (c[a] * s[b] - s[a] * c[b])
            # dF = -m [d'' e3 + 2 d' (w2, -w1, 0) + d ((a2, -a1, 0) + (w1 w3, w2 w3, -(w1^2 + w2^2)))]
            f1 = -m * (2.0 * dd * w2 + d * (a2 + w1 * w3))
            f2 = -m * (-2.0 * dd * w1 + d * (-a1 + w2 * w3))
            f3 = -m * (ddd - d * ww)
            # the in-plane components of m (g - a_lin) at the unshortened arm xl = (x1, x2, r_J), a_lin =
            # a0 + alpha x xl + omega x (omega x xl) + 2 omega x v_el + (Phi qdd, Psi qdd, 0)
            r = span[j]
            wx = w1 * x1 + w2 * x2 + w3 * r
            lin1 = acc0[k, 0] + a2 * r - alpha[k, 2] * x2 + w1 * wx - (ww + w3 * w3) * x1 - 2.0 * w3 * v2 + c1
            lin2 = acc0[k, 1] + alpha[k, 2] * x1 - a1 * r + w2 * wx - (ww + w3 * w3) * x2 + 2.0 * w3 * v1 + c2
            g1, g2 = m * (grav[k, 0] - lin1), m * (grav[k, 1] - lin2)
            x3 = r + d
            force[k, 0] += f1
            force[k, 1] += f2
            force[k, 2] += f3
            moment[k, 0] += x2 * f3 - x3 * f2 - d * g2
            moment[k, 1] += x3 * f1 - x1 * f3 + d * g1
            moment[k, 2] += x1 * f2 - x2 * f1
    return gyro, force, moment


def axial_coriolis(bp: BladeParameters) -> AxialCoriolis:
    """The tensors of :class:`AxialCoriolis` from the element masses, mode shapes and ``AxRedBld``."""
    m = bp.elem_mass
    return AxialCoriolis(*(np.ascontiguousarray(x, dtype=float)
                           for x in (m, bp.r_nodes, bp.phi, bp.psi, bp.axred)))


def tower_gravity_stiffness(tp: TowerParameters, top_mass: float, gravity: float) -> np.ndarray:
    """``K_G,tower`` (4x4, N/m) in mode order (FA1, FA2, SS1, SS2)."""
    k = np.zeros((4, 4))
    m = tp.elem_mass
    k[:2, :2] = -gravity * (np.einsum("j,abj->ab", m, tp.axred_fa) + top_mass * tp.axred_fa_top)
    k[2:, 2:] = -gravity * (np.einsum("j,abj->ab", m, tp.axred_ss) + top_mass * tp.axred_ss_top)
    return k
