"""Mesh mapping between the aerodynamic and the structural blade lines: motions Line2 -> Line2, loads
Line2 -> Point. The one implementation every backend uses (OpenFAST's NWTC library,
``modules/nwtc-library/src/ModMesh_Mapping.f90``).

Motion mapping (:func:`line2_interpolation_matrix`; ``CreateMotionMap_L2_to_L2`` with
``CreateMapping_ProjectToLine2``, applied by ``Transfer_Motions_Line2_to_Point``): every destination node
at span ``x`` is projected onto the source element ``[x_e, x_{e+1}]`` that contains it, with the element
coordinate ``xi = (x - x_e) / (x_{e+1} - x_e)``; a nodal field ``u`` (displacement, velocity, small
rotation) moves as ``u(x) = (1 - xi) u_e + xi u_{e+1}``, i.e. ``u_dst = W u_src`` with one row of ``W`` per
destination node holding ``1 - xi`` and ``xi``. OpenFAST accepts a node beyond the ends only within
7.5 mm and then maps it to the end node; here ``xi`` is clamped to ``[0, 1]`` likewise.

Load mapping (:class:`LineToPointMap`; ``CreateLoadMap_L2_to_P`` and ``Transfer_Loads_Line2_to_Point``),
found once in the reference configuration as ``MeshMapCreate`` does:

1. the source line mesh is *augmented* with nodes at the projections of the destination nodes onto it
   (``Create_Augmented_Ln2_Src_Mesh``), the line loads there interpolated linearly;
2. the piecewise-linear loads are lumped onto the augmented nodes (:func:`lump_line_loads`,
   ``Lump_Line2_to_Point``): on element ``(j, j+1)`` of length ``L``,
   ``F_j += L/6 (2 f_j + f_{j+1})``, ``F_{j+1} += L/6 (f_j + 2 f_{j+1})`` (likewise the moments ``m``),
   plus the couple ``L/12 (p_{j+1} - p_j) x (f_j + f_{j+1})`` at ``j`` and its negative at ``j+1``. This is
   the exact integral of the piecewise-linear load: ``sum F_j = int f ds`` and
   ``sum (p_j x F_j + M_j) = int (p x f + m) ds`` with ``p`` linear along each element;
3. each lumped load moves to the nearest destination node ``n`` with the moment ``(p_j - q_n) x F_j``
   (``CreateMapping_NearestNeighbor``, point-to-point transfer).

ElastoDyn then divides its point loads by the element lengths (``BladePtLoads / DRNodes``) to get loads per
unit length. Lengths ``L`` are the reference spans' differences. Units: spans and positions m, forces N
(N/m per unit length), moments N m (N m/m).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from harness.errors import KanewtError

__all__ = ["Line2Lumping", "LineToPointMap", "MeshMappingError", "line2_interpolation_matrix", "lump_line_loads",
           "transfer_line_loads"]

FloatArray = NDArray[np.float64]


class MeshMappingError(KanewtError, ValueError):
    """Invalid input to a mesh mapping (spans not increasing, non-positive element lengths, NaN loads)."""


def _cross(a: FloatArray, b: FloatArray) -> FloatArray:
    """Cross product over the last axis (faster than ``np.cross`` for small arrays)."""
    out = np.empty(np.broadcast_shapes(a.shape, b.shape))
    out[..., 0] = a[..., 1] * b[..., 2] - a[..., 2] * b[..., 1]
    out[..., 1] = a[..., 2] * b[..., 0] - a[..., 0] * b[..., 2]
    out[..., 2] = a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]
    return out


def line2_interpolation_matrix(x_src: ArrayLike, x_dst: ArrayLike) -> FloatArray:
    """Line2-to-Line2 motion mapping ``W`` (``len(x_dst)``, ``len(x_src)``): ``W @ u(x_src)`` is the
    piecewise-linear interpolant of the nodal field ``u`` at the spans ``x_dst`` (m).

    Row ``i`` has ``1 - xi`` in the column of the source element's first node ``e`` and ``xi`` in the next,
    ``xi = (x_dst[i] - x_src[e]) / (x_src[e + 1] - x_src[e])`` clamped to ``[0, 1]`` (OpenFAST's
    ``CreateMapping_ProjectToLine2`` shape functions). ``x_src`` must increase strictly.
    """
    xs = np.asarray(x_src, dtype=float)
    xd = np.asarray(x_dst, dtype=float)
    if xs.ndim != 1 or xs.size < 2 or np.any(np.diff(xs) <= 0):
        raise MeshMappingError("line2_interpolation_matrix: source spans must be strictly increasing")
    idx = np.clip(np.searchsorted(xs, xd, side="right") - 1, 0, xs.size - 2)
    xi = np.clip((xd - xs[idx]) / (xs[idx + 1] - xs[idx]), 0.0, 1.0)
    w = np.zeros((xd.size, xs.size))
    rows = np.arange(xd.size)
    w[rows, idx] = 1.0 - xi
    w[rows, idx + 1] = xi
    return w


class Line2Lumping:
    """``Lump_Line2_to_Point`` for fixed element lengths ``lengths`` (..., N-1) (m): line loads at the N
    nodes of a Line2 mesh -> point loads at the same nodes (see the module docstring for the equations).

    ``matrix`` (..., N, N) is the consistent lumping matrix (``L/3`` on the diagonal of each element,
    ``L/6`` off it); ``couple_weight`` (..., N-1) is ``L/12``.
    """

    def __init__(self, lengths: ArrayLike) -> None:
        length = np.asarray(lengths, dtype=float)
        n = length.shape[-1] + 1
        mat = np.zeros(length.shape[:-1] + (n, n))
        e = np.arange(n - 1)
        mat[..., e, e] += length / 3.0
        mat[..., e, e + 1] += length / 6.0
        mat[..., e + 1, e] += length / 6.0
        mat[..., e + 1, e + 1] += length / 3.0
        self.matrix = mat
        self.couple_weight = length / 12.0

    def lump(self, line_values: FloatArray) -> FloatArray:
        """``(..., N, 3)`` per unit length -> ``(..., N, 3)`` lumped point values (no couple): forces, or
        moments whose sum over the nodes is their integral."""
        return self.matrix @ line_values

    def __call__(self, positions: FloatArray, f_line: FloatArray, m_line: FloatArray
                 ) -> tuple[FloatArray, FloatArray]:
        """Point forces and moments ``(F, M)`` (..., N, 3) of the line loads ``f_line``, ``m_line``
        (..., N, 3) at the current node ``positions`` (..., N, 3)."""
        f_pt = self.matrix @ f_line
        m_pt = self.matrix @ m_line
        dp = positions[..., 1:, :] - positions[..., :-1, :]
        couple = self.couple_weight[..., :, None] * _cross(dp, f_line[..., :-1, :] + f_line[..., 1:, :])
        m_pt[..., :-1, :] += couple
        m_pt[..., 1:, :] -= couple
        return f_pt, m_pt


def lump_line_loads(
    positions: ArrayLike, f_line: ArrayLike, m_line: ArrayLike, lengths: ArrayLike | None = None
) -> tuple[FloatArray, FloatArray]:
    """Lump piecewise-linear line loads onto the line's nodes (OpenFAST ``Lump_Line2_to_Point``).

    ``positions`` (..., N, 3) m; ``f_line``, ``m_line`` (..., N, 3) per unit length; element lengths
    ``lengths`` (N-1,) (default ``|p_{j+1} - p_j|``). Returns the point loads ``(F, M)`` (..., N, 3), the
    exact integral of the loads (equations in the module docstring), via :class:`Line2Lumping`.
    """
    p = np.asarray(positions, dtype=float)
    f = np.asarray(f_line, dtype=float)
    m = np.asarray(m_line, dtype=float)
    shape = np.broadcast_shapes(f.shape, m.shape, p.shape)
    length = np.linalg.norm(p[..., 1:, :] - p[..., :-1, :], axis=-1) if lengths is None \
        else np.asarray(lengths, dtype=float)
    return Line2Lumping(length)(np.broadcast_to(p, shape), np.broadcast_to(f, shape), np.broadcast_to(m, shape))


class LineToPointMap:
    """Line loads at spans ``aero_span`` (N,) onto structural nodes at ``struct_span`` (M,) with element
    lengths ``struct_dr`` (M,) (m): OpenFAST's Line2-to-Point load mapping, precomputed (module docstring).

    ``interp`` (N_aug, N) is the :func:`line2_interpolation_matrix` onto the augmented spans ``span_aug``;
    ``lumping`` the :class:`Line2Lumping` of the augmented mesh; ``near`` the nearest structural node of
    every augmented node; ``gather_per_length`` (M, N_aug) sums the lumped loads onto their structural
    nodes and divides by ``struct_dr``.
    """

    def __init__(self, aero_span: ArrayLike, struct_span: ArrayLike, struct_dr: ArrayLike) -> None:
        s = np.asarray(aero_span, dtype=float)
        r = np.asarray(struct_span, dtype=float)
        dr = np.asarray(struct_dr, dtype=float)
        if s.ndim != 1 or s.size < 2 or np.any(np.diff(s) <= 0):
            raise MeshMappingError("LineToPointMap: aero spans must be strictly increasing")
        if dr.shape != r.shape or np.any(dr <= 0):
            raise MeshMappingError("LineToPointMap: structural element lengths must be positive, one per node")
        inside = r[(r > s[0]) & (r < s[-1])]
        s_aug = np.unique(np.concatenate([s, inside]))
        self.span_aug = s_aug
        self.interp = line2_interpolation_matrix(s, s_aug)
        self.lumping = Line2Lumping(np.diff(s_aug))
        self.near = np.argmin(np.abs(s_aug[:, None] - r[None, :]), axis=1)
        gather = np.zeros((r.size, s_aug.size))
        gather[self.near, np.arange(s_aug.size)] = 1.0
        self.gather_per_length = gather / dr[:, None]

    def __call__(self, p_aero: FloatArray, f_line: FloatArray, m_line: FloatArray, p_struct: FloatArray
                 ) -> tuple[FloatArray, FloatArray]:
        """``(..., N, 3)`` line loads at current aero positions ``p_aero`` -> ``(..., M, 3)`` per unit length
        at the current structural positions ``p_struct``."""
        p_aug = self.interp @ p_aero
        f_pt, m_pt = self.lumping(p_aug, self.interp @ f_line, self.interp @ m_line)
        m_pt += _cross(p_aug - p_struct[..., self.near, :], f_pt)
        return self.gather_per_length @ f_pt, self.gather_per_length @ m_pt


def _as_points(s: ArrayLike, axis: FloatArray, what: str) -> FloatArray:
    a = np.asarray(s, dtype=float)
    if a.ndim == 1:
        return a[:, None] * axis
    if a.ndim == 2 and a.shape[1] == 3:
        return a
    raise MeshMappingError(f"{what}: expected spans (N,) or positions (N, 3), found shape {a.shape}")


def _cell_lengths(struct_span: FloatArray, start: float) -> FloatArray:
    """Lengths of cells centred on the nodes ``struct_span``, the first starting at ``start``
    (ElastoDyn's DRNodes of its element-centre nodes)."""
    dr = np.empty(struct_span.size)
    b = start
    for i, si in enumerate(struct_span):
        dr[i] = 2.0 * (si - b)
        b = b + dr[i]
    return dr


def transfer_line_loads(
    aero_span: ArrayLike,
    f_line: ArrayLike,
    m_line: ArrayLike,
    struct_span: ArrayLike,
    struct_dr: ArrayLike | None = None,
    axis: ArrayLike = (0.0, 0.0, 1.0),
) -> tuple[FloatArray, FloatArray]:
    """Map line loads at the aero nodes onto structural nodes, conserving force and moment: a checked
    one-off use of :class:`LineToPointMap` (the mapping is found from the spans along ``axis``).

    ``aero_span`` (N,) and ``struct_span`` (M,) are spans (m) along the unit vector ``axis`` of the load
    frame (default z = blade axis ``i3``), or (N, 3)/(M, 3) positions. ``f_line``, ``m_line``: (..., N, 3)
    per unit length (N/m, N m/m). ``struct_dr`` (M,) defaults to the lengths of cells centred on the
    structural nodes starting at ``aero_span[0]`` (ElastoDyn's DRNodes for its element-centre nodes); it
    requires 1-D spans. Returns (..., M, 3) force and moment per unit length at the structural nodes;
    ``sum(F dR)`` equals the integrated line force and ``sum(q x F dR + M dR)`` the integrated moment about
    the origin, to rounding.
    """
    ax = np.asarray(axis, dtype=float)
    ax = ax / np.linalg.norm(ax)
    p = _as_points(aero_span, ax, "aero_span")
    q = _as_points(struct_span, ax, "struct_span")
    f = np.asarray(f_line, dtype=float)
    m = np.asarray(m_line, dtype=float)
    if f.shape[-2:] != p.shape or m.shape != f.shape:
        raise MeshMappingError(f"transfer_line_loads: loads must have shape (..., {p.shape[0]}, 3), "
                               f"found {f.shape} and {m.shape}")
    if not (np.all(np.isfinite(f)) and np.all(np.isfinite(m))):
        raise MeshMappingError("transfer_line_loads: line loads contain NaN or inf")
    if struct_dr is None:
        s = np.asarray(struct_span, dtype=float)
        if s.ndim != 1:
            raise MeshMappingError("transfer_line_loads: struct_dr is required when positions (M, 3) are given")
        a = np.asarray(aero_span, dtype=float)
        dr = _cell_lengths(s, float(a.reshape(-1)[0]) if a.ndim == 1 else 0.0)
    else:
        dr = np.asarray(struct_dr, dtype=float).reshape(-1)
    if dr.size != q.shape[0] or np.any(~np.isfinite(dr)) or np.any(dr <= 0.0):
        raise MeshMappingError(f"transfer_line_loads: structural element lengths must be {q.shape[0]} positive "
                               f"values, found {np.round(dr, 6).tolist()}")
    return LineToPointMap(p @ ax, q @ ax, dr)(p, f, m, q)
