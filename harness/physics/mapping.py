"""Mesh mapping between the aerodynamic and the structural blade lines: motions Line2 -> Line2, loads
Line2 -> Point. The one implementation every backend uses (OpenFAST's NWTC library,
``modules/nwtc-library/src/ModMesh_Mapping.f90``).

Motion mapping (:func:`line2_interpolation_matrix`; ``CreateMotionMap_L2_to_L2`` with
``CreateMapping_ProjectToLine2``, applied by ``Transfer_Motions_Line2_to_Point``): every destination node
at span ``x`` is projected onto the source element ``[x_e, x_{e+1}]`` that contains it, with the element
coordinate ``xi = (x - x_e) / (x_{e+1} - x_e)``; a nodal field ``u`` (displacement, velocity, small
rotation) moves as ``u(x) = (1 - xi) u_e + xi u_{e+1}``, i.e. ``u_dst = W u_src`` with one row of ``W`` per
destination node holding ``1 - xi`` and ``xi``. OpenFAST accepts a node beyond the ends only within
7.5 mm and then maps it to the end node; here ``xi`` is clamped to ``[0, 1]`` likewise. Positions and
velocities carry the rotation of the arm from each source node to the destination node, which includes the
aerodynamic-centre offsets ``BlCrvAC``, ``BlSwpAC`` of AeroDyn's nodes (:class:`Line2MotionMap`).

Load mapping (:class:`LineToPointMap`; ``CreateLoadMap_L2_to_P`` and ``Transfer_Loads_Line2_to_Point``),
found once in the reference configuration as ``MeshMapCreate`` does:

1. the source line mesh is *augmented* with nodes at the projections of the destination nodes onto its
   elements (``Create_Augmented_Ln2_Src_Mesh``; in 3-D, so with aerodynamic-centre offsets the projection
   is onto the offset line), the line loads there interpolated linearly;
2. the piecewise-linear loads are lumped onto the augmented nodes (:func:`lump_line_loads`,
   ``Lump_Line2_to_Point``): on element ``(j, j+1)`` of length ``L``,
   ``F_j += L/6 (2 f_j + f_{j+1})``, ``F_{j+1} += L/6 (f_j + 2 f_{j+1})`` (likewise the moments ``m``),
   plus the couple ``L/12 (p_{j+1} - p_j) x (f_j + f_{j+1})`` at ``j`` and its negative at ``j+1``. This is
   the exact integral of the piecewise-linear load: ``sum F_j = int f ds`` and
   ``sum (p_j x F_j + M_j) = int (p x f + m) ds`` with ``p`` linear along each element;
3. each lumped load moves to the nearest destination node ``n`` with the moment ``(p_j - q_n) x F_j``
   (``CreateMapping_NearestNeighbor``, point-to-point transfer).

ElastoDyn then divides its point loads by the element lengths (``BladePtLoads / DRNodes``) to get loads per
unit length. Lengths ``L`` are the reference element lengths (3-D distances of the reference node
positions, ``det_jac`` of ModMesh.f90 MeshCommit; the spans' differences when the nodes lie on the pitch
axis). Units: spans and positions m, forces N
(N/m per unit length), moments N m (N m/m).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from harness.errors import KanewtError

__all__ = ["Line2Lumping", "Line2MotionMap", "LineToPointMap", "MeshMappingError", "line2_interpolation_matrix",
           "lump_line_loads", "transfer_line_loads"]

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


def _reference_points(span: FloatArray, offset: ArrayLike | None, what: str) -> FloatArray:
    """Reference positions (N, 3) in the local blade frame of nodes at ``span`` (N,) with the offsets
    ``offset`` (N, 2) normal to the pitch axis (``BlCrvAC``, ``BlSwpAC``; None = on the axis): rows
    ``(offset_1, offset_2, span)`` (AeroDyn.f90 Init_u, ``positionL``)."""
    pts = np.zeros((span.size, 3))
    pts[:, 2] = span
    if offset is not None:
        o = np.asarray(offset, dtype=float)
        if o.shape != (span.size, 2) or not np.all(np.isfinite(o)):
            raise MeshMappingError(f"{what}: offsets must be finite with shape ({span.size}, 2), found {o.shape}")
        pts[:, :2] = o
    return pts


#: OpenFAST's tolerances of the augmented mesh in a double-precision build (ModMesh_Mapping.f90
#: Create_Augmented_Ln2_Src_Mesh ``TOL = sqrt(epsilon)``; ModMesh_Types.f90 ``MIN_LINE2_ELEMENT_LENGTH``).
AUGMENT_TOL = float(np.sqrt(np.finfo(float).eps))
MIN_LINE2_ELEMENT_LENGTH = float(np.sqrt(np.finfo(float).eps))


def _augmented_line(p_src: FloatArray, q_dst: FloatArray) -> FloatArray:
    """``Create_Augmented_Ln2_Src_Mesh`` for point destinations: the interpolation matrix (N_aug, N) of the
    augmented source line (reference positions ``p_src`` (N, 3)), in order along the line. Every destination
    point ``q_dst`` (M, 3) whose projection onto a source element, ``xi = (q - p_e).(p_{e+1} - p_e) /
    |p_{e+1} - p_e|^2``, lies strictly inside it (``TOL < xi < 1 - TOL``) adds a node there, unless it
    would make an element shorter than ``MIN_LINE2_ELEMENT_LENGTH``."""
    n = p_src.shape[0]
    rows: list[tuple[int, float]] = []
    for e in range(n - 1):
        rows.append((e, 0.0))
        d = p_src[e + 1] - p_src[e]
        length = float(np.linalg.norm(d))
        xi = (q_dst - p_src[e]) @ d / (length * length)
        last = 0.0
        for x in np.sort(xi[(xi > AUGMENT_TOL) & (xi < 1.0 - AUGMENT_TOL)]):
            if (x - last) * length >= MIN_LINE2_ELEMENT_LENGTH and (1.0 - x) * length >= MIN_LINE2_ELEMENT_LENGTH:
                rows.append((e, float(x)))
                last = float(x)
    rows.append((n - 2, 1.0))
    interp = np.zeros((len(rows), n))
    for i, (e, x) in enumerate(rows):
        interp[i, e] += 1.0 - x
        interp[i, e + 1] += x
    return interp


class LineToPointMap:
    """Line loads at the nodes of a line mesh (spans ``aero_span`` (N,), optionally off the pitch axis by
    ``aero_offset`` (N, 2): ``BlCrvAC``, ``BlSwpAC``) onto structural point nodes on the pitch axis at
    ``struct_span`` (M,) with element lengths ``struct_dr`` (M,) (m): OpenFAST's Line2-to-Point load mapping,
    precomputed in the reference configuration (module docstring).

    ``interp`` (N_aug, N) gives the augmented nodes (the source nodes and the projections of the structural
    nodes onto the source elements, :func:`_augmented_line`) from the source nodes; ``lumping`` is the
    :class:`Line2Lumping` with the augmented elements' reference lengths (3-D: with offsets the elements are
    longer than their span); ``near`` the nearest structural node of every augmented node (reference
    distance, ``CreateMapping_NearestNeighbor``); ``gather_per_length`` (M, N_aug) sums the lumped loads
    onto their structural nodes and divides by ``struct_dr``. The moment of a load about its structural
    node, ``(p_aug - p_struct) x F``, uses the current positions and so includes the offsets' arms.
    """

    def __init__(self, aero_span: ArrayLike, struct_span: ArrayLike, struct_dr: ArrayLike,
                 aero_offset: ArrayLike | None = None) -> None:
        s = np.asarray(aero_span, dtype=float)
        r = np.asarray(struct_span, dtype=float)
        dr = np.asarray(struct_dr, dtype=float)
        if s.ndim != 1 or s.size < 2 or np.any(np.diff(s) <= 0):
            raise MeshMappingError("LineToPointMap: aero spans must be strictly increasing")
        if dr.shape != r.shape or np.any(dr <= 0):
            raise MeshMappingError("LineToPointMap: structural element lengths must be positive, one per node")
        p_ref = _reference_points(s, aero_offset, "LineToPointMap")
        q_ref = _reference_points(r, None, "LineToPointMap")
        self.interp = _augmented_line(p_ref, q_ref)
        p_aug = self.interp @ p_ref
        self.span_aug = p_aug[:, 2]
        self.lumping = Line2Lumping(np.linalg.norm(np.diff(p_aug, axis=0), axis=1))
        dist = np.linalg.norm(p_aug[:, None, :] - q_ref[None, :, :], axis=-1)
        self.near = np.argmin(dist, axis=1)
        gather = np.zeros((r.size, p_aug.shape[0]))
        gather[self.near, np.arange(p_aug.shape[0])] = 1.0
        self.gather_per_length = gather / dr[:, None]

    def __call__(self, p_aero: FloatArray, f_line: FloatArray, m_line: FloatArray, p_struct: FloatArray
                 ) -> tuple[FloatArray, FloatArray]:
        """``(..., N, 3)`` line loads at current aero positions ``p_aero`` -> ``(..., M, 3)`` per unit length
        at the current structural positions ``p_struct``."""
        p_aug = self.interp @ p_aero
        f_pt, m_pt = self.lumping(p_aug, self.interp @ f_line, self.interp @ m_line)
        m_pt += _cross(p_aug - p_struct[..., self.near, :], f_pt)
        return self.gather_per_length @ f_pt, self.gather_per_length @ m_pt


class Line2MotionMap:
    """OpenFAST's Line2-to-Line2 motion mapping from a straight structural line mesh (reference spans
    ``src_span`` (M,) along the pitch axis) onto destination nodes at spans ``dst_span`` (N,), optionally off
    the axis by ``dst_offset`` (N, 2) (AeroDyn's ``BlCrvAC``, ``BlSwpAC``, in the blade frame at zero pitch).

    ``Transfer_Motions_Line2_to_Point`` (ModMesh_Mapping.f90), with the destination node projected onto the
    source element ``(a, b)`` that holds its span (shape functions ``w_a = 1 - xi``, ``w_b = xi``, as in
    :func:`line2_interpolation_matrix`): the displaced position is

        ``x_D = sum_n w_n [x_n + R_n (p_D - p_n)]``,

    ``x_n`` the current position of source node ``n``, ``R_n`` its rotation from the reference
    configuration and ``p_D - p_n`` the reference arm from the source node to the destination node. In the
    local blade frame the arm is ``(BlCrvAC, BlSwpAC, BlSpn - s_n)``, so ``R_n (p_D - p_n) = G_n^T arm``
    with ``G_n`` the current frame of node ``n`` (rows: the pitched, deflected axes j1 (out of plane, the
    direction of BlCrvAC), j2 (in plane, BlSwpAC), j3 (along the blade); ElastoDyn's n frame without the
    structural twist). The velocity is ``v_D = sum_n w_n [v_n + omega_n x (x_D - x_n)]`` with the source
    nodes' angular velocities ``omega_n``. Units: m, m/s, rad/s.
    """

    def __init__(self, src_span: ArrayLike, dst_span: ArrayLike, dst_offset: ArrayLike | None = None) -> None:
        xs = np.asarray(src_span, dtype=float)
        xd = np.asarray(dst_span, dtype=float)
        self.matrix = line2_interpolation_matrix(xs, xd)
        idx = np.clip(np.searchsorted(xs, xd, side="right") - 1, 0, xs.size - 2)
        self.nodes = np.stack([idx, idx + 1], axis=1)                                # (N, 2)
        self.weights = self.matrix[np.arange(xd.size)[:, None], self.nodes]          # (N, 2)
        arm = np.zeros((xd.size, 2, 3))
        arm[..., :2] = _reference_points(xd, dst_offset, "Line2MotionMap")[:, None, :2]
        arm[..., 2] = xd[:, None] - xs[self.nodes]
        self.arms = arm
        self.has_offsets = bool(np.any(arm[..., :2] != 0.0))
        # arm_matrices[k] (N, M): w_a arm_k(a) in the columns of the element's nodes a, so that the rotated
        # arms sum to sum_k arm_matrices[k] @ G[..., :, k, :] (three matrix products)
        am = np.zeros((3, xd.size, xs.size))
        rows = np.arange(xd.size)
        for a in range(2):
            am[:, rows, self.nodes[:, a]] += (self.weights[:, a, None] * arm[:, a, :]).T
        self.arm_matrices = am

    def positions(self, src_pos: FloatArray, src_frames: FloatArray) -> FloatArray:
        """Destination positions (..., N, 3) from the source positions (..., M, 3) and frames
        (..., M, 3, 3) (rows j1, j2, j3, class docstring)."""
        out = self.matrix @ src_pos
        for k in range(3):
            out += self.arm_matrices[k] @ src_frames[..., k, :]
        return out

    def velocities(self, dst_pos: FloatArray, src_pos: FloatArray, src_vel: FloatArray, src_omega: FloatArray
                   ) -> FloatArray:
        """Destination velocities (..., N, 3) at the destination positions ``dst_pos`` (..., N, 3) from the
        source positions, velocities and angular velocities (..., M, 3):
        ``sum_n w_n [v_n + omega_n x (x_D - x_n)] = W v + (W omega) x x_D - W (omega x x)``."""
        w = self.matrix
        return w @ src_vel + _cross(w @ src_omega, dst_pos) - w @ _cross(src_omega, src_pos)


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
