"""AeroDyn's node motion from the blade line-mesh motion in one compiled call (numba): the equations of
:meth:`backends.exudyn.coupling.StepLoads.rotor_state` (the numpy path, kept as the oracle of the tests), for the
per-step loads of :class:`backends.exudyn.coupling.StepLoads` (issue 16).

Per blade ``k`` with the line-mesh nodes ``n`` (root, structural nodes, tip) at positions ``x_n``, velocities
``v_n``, angular velocities ``omega_n`` and elastic rotation vectors ``theta_n`` (inertial), the undeflected
pitched frame ``A`` (columns j1, j2, j3) and coned frame ``C`` (columns i1, i2, i3):

* the deflected section frames ``G_n = (exp(skew(theta_n)) A)^T`` (rows j1', j2', j3'; Rodrigues' formula
  ``I + sin(a)/a K + (1 - cos(a))/a^2 K^2``, with the series ``1 - a^2/6`` and ``1/2 - a^2/24`` below
  ``a = 1e-8``, :func:`backends.exudyn.frames.exp_rotations`);
* OpenFAST's Line2-to-Line2 motion mapping (``ModMesh_Mapping.f90`` ``Transfer_Motions_Line2_to_Point``,
  :class:`harness.physics.mapping.Line2MotionMap`): ``x_D = sum_n W_Dn x_n + sum_c sum_n Arm_c,Dn G_n[c]``,
  ``v_D = W v + (W omega) x x_D - W (omega x x)``;
* the node frames of AeroDyn (ElastoDyn's n frame without pitch and twist) ``(exp(skew(W theta)) C)^T``;
  the root frames ``C^T``.

Units: m, m/s, rad, rad/s. The sums run node by node rather than through BLAS, so the numbers equal the numpy
path's to rounding (tests/backends/exudyn/test_compiled_loads.py).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

__all__ = ["node_motion"]


@njit(cache=True)
def _exp_times(th0, th1, th2, frame, out):
    """``out = exp(skew(theta)) @ frame`` (3x3) by Rodrigues' formula (module docstring), without allocating."""
    ang2 = th0 * th0 + th1 * th1 + th2 * th2
    ang = math.sqrt(ang2)
    if ang < 1e-8:
        a = 1.0 - ang ** 2 / 6.0
        b = 0.5 - ang ** 2 / 24.0
    else:
        a = math.sin(ang) / ang
        b = (1.0 - math.cos(ang)) / ang ** 2
    # K = skew(theta), K^2 = theta theta^T - |theta|^2 I
    r00 = 1.0 + b * (th0 * th0 - ang2)
    r11 = 1.0 + b * (th1 * th1 - ang2)
    r22 = 1.0 + b * (th2 * th2 - ang2)
    r01 = -a * th2 + b * th0 * th1
    r10 = a * th2 + b * th1 * th0
    r02 = a * th1 + b * th0 * th2
    r20 = -a * th1 + b * th2 * th0
    r12 = -a * th0 + b * th1 * th2
    r21 = a * th0 + b * th2 * th1
    for j in range(3):
        f0, f1, f2 = frame[0, j], frame[1, j], frame[2, j]
        out[0, j] = r00 * f0 + r01 * f1 + r02 * f2
        out[1, j] = r10 * f0 + r11 * f1 + r12 * f2
        out[2, j] = r20 * f0 + r21 * f1 + r22 * f2


@njit(cache=True)
def node_motion(mesh_pos, mesh_vel, mesh_omega, mesh_rotvec, pitched, coned, interp, arm_matrices, pos, vel,
                frames, root):
    """AeroDyn's node positions ``pos``, velocities ``vel`` (B, N, 3), node frames ``frames`` (B, N, 3, 3) and
    root frames ``root`` (B, 3, 3) (rows are the axes) from the line mesh (B, M, 3) arrays, the frames
    ``pitched``, ``coned`` (B, 3, 3) (columns are the axes), the interpolation matrix ``interp`` (N, M) and the
    arm matrices (3, N, M) of a :class:`harness.physics.mapping.Line2MotionMap` (module docstring); the arm
    matrices vanish where ``interp`` does (the arms are weighted by the shape functions)."""
    nb, nm = mesh_pos.shape[0], mesh_pos.shape[1]
    nn = interp.shape[0]
    g = np.empty((nm, 3, 3))
    r = np.empty((3, 3))
    acc = np.empty((5, 3))      # rows: position, velocity, angular velocity, omega x x, rotation vector
    for k in range(nb):
        for n in range(nm):
            _exp_times(mesh_rotvec[k, n, 0], mesh_rotvec[k, n, 1], mesh_rotvec[k, n, 2], pitched[k], r)
            for c in range(3):
                for x in range(3):
                    g[n, c, x] = r[x, c]
        for i in range(nn):
            acc[:, :] = 0.0
            for n in range(nm):
                wt = interp[i, n]
                if wt == 0.0:
                    continue
                a0, a1, a2 = arm_matrices[0, i, n], arm_matrices[1, i, n], arm_matrices[2, i, n]
                o0, o1, o2 = mesh_omega[k, n, 0], mesh_omega[k, n, 1], mesh_omega[k, n, 2]
                q0, q1, q2 = mesh_pos[k, n, 0], mesh_pos[k, n, 1], mesh_pos[k, n, 2]
                acc[3, 0] += wt * (o1 * q2 - o2 * q1)
                acc[3, 1] += wt * (o2 * q0 - o0 * q2)
                acc[3, 2] += wt * (o0 * q1 - o1 * q0)
                for x in range(3):
                    acc[0, x] += wt * mesh_pos[k, n, x] + a0 * g[n, 0, x] + a1 * g[n, 1, x] + a2 * g[n, 2, x]
                    acc[1, x] += wt * mesh_vel[k, n, x]
                    acc[2, x] += wt * mesh_omega[k, n, x]
                    acc[4, x] += wt * mesh_rotvec[k, n, x]
            p0, p1, p2 = acc[0, 0], acc[0, 1], acc[0, 2]
            w0, w1, w2 = acc[2, 0], acc[2, 1], acc[2, 2]
            pos[k, i, 0], pos[k, i, 1], pos[k, i, 2] = p0, p1, p2
            vel[k, i, 0] = acc[1, 0] + (w1 * p2 - w2 * p1) - acc[3, 0]
            vel[k, i, 1] = acc[1, 1] + (w2 * p0 - w0 * p2) - acc[3, 1]
            vel[k, i, 2] = acc[1, 2] + (w0 * p1 - w1 * p0) - acc[3, 2]
            _exp_times(acc[4, 0], acc[4, 1], acc[4, 2], coned[k], r)
            for c in range(3):
                for x in range(3):
                    frames[k, i, c, x] = r[x, c]
        for c in range(3):
            for x in range(3):
                root[k, c, x] = coned[k, x, c]
