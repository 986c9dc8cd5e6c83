"""Assumed-mode tower and blades as data for Exudyn's ``ObjectFFRFreducedOrder`` (pure numpy, no Exudyn).

The nodal floating frame of reference formulation with modal reduction (Zwoelfer and Gerstmayr, Acta
Mechanica 2021; Exudyn ``ObjectFFRFreducedOrder``) needs a set of mesh nodes in the body frame, a nodal mass
matrix and a mode basis ``Psi`` (3 displacement components per node and mode). This module supplies
ElastoDyn's discretization (ElastoDyn.f90 ``SetBladeParameters``, ``SetTowerParameters``, ``Coeff``, as
:mod:`harness.physics.structure` repeats it):

* nodes at the element centres, each carrying ElastoDyn's element mass ``BElmntMass``/``TElmntMass`` as a
  point mass (no rotary inertia, as in ElastoDyn);
* blade modes F1, E1, F2 (in this order, :data:`harness.spec.dofs.BLADE_MODES`) in the pitched blade frame
  b = (j1, j2, j3) with the span along z: the *twisted* shapes, displacement ``(phi_m(r), psi_m(r), 0)``
  (ElastoDyn ``TwistedSF``), so flap also moves along y_b and edge along x_b;
* tower modes FA1, FA2 (displacement ``phi_FA,i(h) x``) and SS1, SS2 (displacement ``-phi_SS,i(h) y``,
  since ElastoDyn's q_TSS moves the tower top along a3 = -y); modal coordinates are ElastoDyn's q;
* the tower top is four massless interface nodes at ``(+-a, 0, H)``, ``(0, +-a, H)`` whose mode values are
  the rigid motion of the top, ``u_c + theta x r`` with the top displacement ``u_c`` (ElastoDyn uses q
  itself, i.e. mode value 1, ED.f90:6706-6713) and the rotation vector ``theta`` from the analytic slopes
  ``SHP'(H)``; a ``MarkerSuperElementRigid`` on them gives the tower-top frame b exactly;
* generalized stiffness and damping from the spec (``k_modal``/``c_modal``, ``k_fa``/``c_fa``,
  ``k_ss``/``c_ss``), not from a finite-element stiffness.

The reduced mass matrix ``Psi^T M Psi`` then equals ElastoDyn's blade/tower mass block (Kane's
``sum m v_r . v_s`` with the partial velocities phi j1 + psi j2) to first order.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from harness.physics.structure import BladeParameters, TowerParameters
from harness.spec.dofs import BLADE_MODES, TOWER_DOFS

#: Half-width (m) of the tower-top interface-node cross (any non-zero value gives the same rigid frame).
TOWER_TOP_ARM = 1.0


@dataclass
class ModalBodyData:
    """One reduced-order flexible body.

    Attributes:
        nodes: (n, 3) mesh node positions in the body frame (m).
        node_mass: (n,) point masses (kg), zero for interface/output nodes.
        modes: (3 n, n_modes) mode basis: displacement of node j along x, y, z in rows 3j..3j+2 per unit
            modal coordinate (m/m for these length-normalized shapes).
        stiffness: (n_modes, n_modes) generalized stiffness (N/m).
        damping: (n_modes, n_modes) generalized damping (N s/m), not necessarily symmetric.
        mode_names: ElastoDyn names of the modal coordinates.
        interface_nodes: indices of the massless interface nodes (tower top), empty for blades.
    """

    nodes: np.ndarray
    node_mass: np.ndarray
    modes: np.ndarray
    stiffness: np.ndarray
    damping: np.ndarray
    mode_names: tuple[str, ...]
    interface_nodes: tuple[int, ...] = ()

    @property
    def n_modes(self) -> int:
        return self.modes.shape[1]

    def reduced_mass(self) -> np.ndarray:
        """``Psi^T M Psi`` (kg) with the lumped nodal mass matrix M."""
        m3 = np.repeat(self.node_mass, 3)
        return self.modes.T @ (m3[:, None] * self.modes)



def blade_body(bp: BladeParameters) -> ModalBodyData:
    """The blade in its pitched frame (x_b = j1, y_b = j2, z_b = j3 along the span from the root)."""
    n = bp.r_nodes.size
    nodes = np.column_stack([np.zeros(n), np.zeros(n), bp.r_nodes])
    modes = np.zeros((3 * n, 3))
    modes[0::3, :] = bp.phi.T
    modes[1::3, :] = bp.psi.T
    return ModalBodyData(nodes=nodes, node_mass=bp.elem_mass.copy(), modes=modes,
                         stiffness=bp.k_modal.copy(), damping=bp.c_modal.copy(), mode_names=BLADE_MODES)


def tower_top_mode_values(tp: TowerParameters) -> tuple[np.ndarray, np.ndarray]:
    """Top displacement ``u_c`` (4 modes x 3) and top rotation vector ``theta`` (4 x 3) per unit q."""
    u_c = np.zeros((4, 3))
    theta = np.zeros((4, 3))
    u_c[0:2, 0] = 1.0
    u_c[2:4, 1] = -1.0
    theta[0:2, 1] = tp.dphi_fa_top
    theta[2:4, 0] = tp.dphi_ss_top
    return u_c, theta


def tower_body(tp: TowerParameters, k_geometric: np.ndarray | None = None) -> ModalBodyData:
    """The tower in the tower-base frame (= inertial), modes (FA1, FA2, SS1, SS2).

    ``k_geometric`` (4x4, N/m) is added to the elastic stiffness (the constant gravity softening, see
    :func:`backends.exudyn.stiffening.tower_gravity_stiffness`).
    """
    n = tp.h_nodes.size
    arm = TOWER_TOP_ARM
    top = tp.flex_length
    offsets = np.array([[arm, 0.0, 0.0], [-arm, 0.0, 0.0], [0.0, arm, 0.0], [0.0, -arm, 0.0]])
    nodes = np.vstack([np.column_stack([np.zeros(n), np.zeros(n), tp.h_nodes]),
                       offsets + np.array([0.0, 0.0, top])])
    modes = np.zeros((3 * (n + 4), 4))
    modes[0:3 * n:3, 0:2] = tp.phi_fa.T
    modes[1:3 * n:3, 2:4] = -tp.phi_ss.T
    u_c, theta = tower_top_mode_values(tp)
    for k, r in enumerate(offsets):
        row = 3 * (n + k)
        for m in range(4):
            modes[row:row + 3, m] = u_c[m] + np.cross(theta[m], r)
    stiff = np.zeros((4, 4))
    stiff[:2, :2] = tp.k_fa
    stiff[2:, 2:] = tp.k_ss
    if k_geometric is not None:
        stiff = stiff + k_geometric
    damp = np.zeros((4, 4))
    damp[:2, :2] = tp.c_fa
    damp[2:, 2:] = tp.c_ss
    mass = np.concatenate([tp.elem_mass, np.zeros(4)])
    return ModalBodyData(nodes=nodes, node_mass=mass, modes=modes, stiffness=stiff, damping=damp,
                         mode_names=TOWER_DOFS, interface_nodes=tuple(range(n, n + 4)))
