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
Omega^2 cos^2(precone) for a pure spin). The rotor acceleration, tower-top accelerations and the Coriolis
force of the axial-shortening velocity are left out (second order for these cases).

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


def tower_gravity_stiffness(tp: TowerParameters, top_mass: float, gravity: float) -> np.ndarray:
    """``K_G,tower`` (4x4, N/m) in mode order (FA1, FA2, SS1, SS2)."""
    k = np.zeros((4, 4))
    m = tp.elem_mass
    k[:2, :2] = -gravity * (np.einsum("j,abj->ab", m, tp.axred_fa) + top_mass * tp.axred_fa_top)
    k[2:, 2:] = -gravity * (np.einsum("j,abj->ab", m, tp.axred_ss) + top_mass * tp.axred_ss_top)
    return k
