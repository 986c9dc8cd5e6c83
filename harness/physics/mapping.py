"""Precomputed mapping of aerodynamic line loads onto a structural point mesh (per time step: a few
small matrix products).

OpenFAST's Line2-to-Point load mapping (NWTC ModMesh_Mapping ``CreateLoadMap_L2_to_P``,
``Transfer_Loads_Line2_to_Point``), found once in the reference configuration as ``MeshMapCreate`` does:

1. the source line mesh is *augmented* with nodes at the projections of the destination nodes onto it
   (``Create_Augmented_Ln2_Src_Mesh``), the line loads there interpolated linearly;
2. the augmented piecewise-linear loads are lumped onto the augmented nodes (``Lump_Line2_to_Point``);
3. each lumped load moves to the nearest destination node with the moment ``(p - q_n) x F``
   (``CreateMapping_NearestNeighbor``, point-to-point transfer).

ElastoDyn then divides its point loads by the element length to get loads per unit length. Element
lengths are taken from the reference spans. Lumping of the piecewise-linear line load ``f`` on element
``(j, j+1)`` of length ``L``:
``F_j += L/6 (2 f_j + f_{j+1})``, ``F_{j+1} += L/6 (f_j + 2 f_{j+1})`` (likewise the moments) plus the couple
``L/12 (p_{j+1} - p_j) x (f_j + f_{j+1})`` at ``j`` and its negative at ``j+1``; each lumped load moves to
the nearest structural node with the moment ``(p_j - q_n) x F_j``; division by the structural element
lengths gives loads per unit length.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from harness.physics.aero.errors import AeroInputError

FloatArray = NDArray[np.float64]


def _cross(a: FloatArray, b: FloatArray) -> FloatArray:
    out = np.empty(np.broadcast_shapes(a.shape, b.shape))
    out[..., 0] = a[..., 1] * b[..., 2] - a[..., 2] * b[..., 1]
    out[..., 1] = a[..., 2] * b[..., 0] - a[..., 0] * b[..., 2]
    out[..., 2] = a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]
    return out


class LineToPointMap:
    """Line loads at spans ``aero_span`` (N,) onto structural nodes at ``struct_span`` (M,) with element
    lengths ``struct_dr`` (M,)."""

    def __init__(self, aero_span: ArrayLike, struct_span: ArrayLike, struct_dr: ArrayLike) -> None:
        s = np.asarray(aero_span, dtype=float)
        r = np.asarray(struct_span, dtype=float)
        dr = np.asarray(struct_dr, dtype=float)
        if s.ndim != 1 or s.size < 2 or np.any(np.diff(s) <= 0):
            raise AeroInputError("LineToPointMap: aero spans must be strictly increasing")
        if dr.shape != r.shape or np.any(dr <= 0):
            raise AeroInputError("LineToPointMap: structural element lengths must be positive, one per node")
        inside = r[(r > s[0]) & (r < s[-1])]
        s_aug = np.unique(np.concatenate([s, inside]))
        n = s_aug.size
        # linear interpolation from the source nodes to the augmented nodes
        idx = np.clip(np.searchsorted(s, s_aug, side="right") - 1, 0, s.size - 2)
        xi = (s_aug - s[idx]) / (s[idx + 1] - s[idx])
        interp = np.zeros((n, s.size))
        interp[np.arange(n), idx] = 1.0 - xi
        interp[np.arange(n), idx + 1] += xi
        self.interp = interp
        self.span_aug = s_aug
        length = np.diff(s_aug)
        lump = np.zeros((n, n))
        for e, le in enumerate(length):
            lump[e, e] += le / 3.0
            lump[e, e + 1] += le / 6.0
            lump[e + 1, e] += le / 6.0
            lump[e + 1, e + 1] += le / 3.0
        self.lump = lump
        self.couple_w = length / 12.0
        self.near = np.argmin(np.abs(s_aug[:, None] - r[None, :]), axis=1)
        gather = np.zeros((r.size, n))
        gather[self.near, np.arange(n)] = 1.0
        self.gather_per_length = gather / dr[:, None]

    def __call__(self, p_aero: FloatArray, f_line: FloatArray, m_line: FloatArray, p_struct: FloatArray
                 ) -> tuple[FloatArray, FloatArray]:
        """``(..., N, 3)`` line loads at current aero positions ``p_aero`` -> ``(..., M, 3)`` per unit length
        at the current structural positions ``p_struct``."""
        p_aug = self.interp @ p_aero
        f_aug = self.interp @ f_line
        f_pt = self.lump @ f_aug
        m_pt = self.lump @ (self.interp @ m_line)
        dp = p_aug[..., 1:, :] - p_aug[..., :-1, :]
        couple = self.couple_w[:, None] * _cross(dp, f_aug[..., :-1, :] + f_aug[..., 1:, :])
        m_pt[..., :-1, :] += couple
        m_pt[..., 1:, :] -= couple
        arm = p_aug - p_struct[..., self.near, :]
        m_pt += _cross(arm, f_pt)
        return self.gather_per_length @ f_pt, self.gather_per_length @ m_pt
