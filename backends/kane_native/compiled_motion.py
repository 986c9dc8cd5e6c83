"""AeroDyn's node motion from kane_native's state in one compiled call (numba): the equations of
:meth:`backends.kane_native.coupled.AeroElasticLoads.rotor_state` (ElastoDyn's blade line mesh, OpenFAST's
Line2-to-Line2 motion mapping with the aerodynamic-centre arms, ``ModMesh_Mapping.f90``
``Transfer_Motions_Line2_to_Point``), evaluated with explicit loops into preallocated arrays.

Line-mesh node ``n`` of blade ``k`` (ElastoDyn basis ``(x, z, -y)``): ``r = r_Q + (Phi_n q) j1 + (Psi_n q) j2 +
(HubRad + s_n - 1/2 q^T S_n q) j3``, ``v = u . v_Q + omega_H x r_rel + (Phi_n u) j1 + (Psi_n u) j2 - (q^T S_n u)
j3``, ``omega = omega_H - (Psi'_n u) j1 + (Phi'_n u) j2``; its frame: the coned frame ``i`` rotated by the
slopes ``ThetaOoP = Phi'_n q``, ``ThetaIP = -Psi'_n q`` turned by the blade's pitch (``SmllRotTrans``), then
pitched. AeroDyn node ``d``: ``x_d = sum_n W_dn x_n + sum_a A^a_dn G_n,a`` (arms in the pitched frame rows ``G``),
``v_d = W v + (W omega) x x_d - W (omega x x)``; its frame the coned frame rotated by the slopes interpolated
with ``W``. The results are converted to IEC ``(x, y, z) = (v1, -v3, v2)`` for AeroDyn.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from backends.kane_native.fast_kinematics import kinematics
from harness.spec.dofs import I_BLADE0, NB

__all__ = ["node_motion", "node_motion_kin"]


@njit(cache=True, inline="always")
def _smll(t1: float, t2: float, out: np.ndarray) -> None:
    """``SmllRotTrans(t1, t2, 0)`` (:func:`backends.kane_native.frames.smll_rot_trans_many`) into ``out`` (3, 3)."""
    t3 = 0.0
    w = math.sqrt(max(1.0 - 0.25 * (t1 * t1 + t2 * t2 + t3 * t3), 0.0))
    out[0, 0] = 1.0 - 0.5 * (t2 * t2 + t3 * t3)
    out[0, 1] = 0.5 * t1 * t2 + t3 * w
    out[0, 2] = 0.5 * t1 * t3 - t2 * w
    out[1, 0] = 0.5 * t1 * t2 - t3 * w
    out[1, 1] = 1.0 - 0.5 * (t1 * t1 + t3 * t3)
    out[1, 2] = 0.5 * t2 * t3 + t1 * w
    out[2, 0] = 0.5 * t1 * t3 + t2 * w
    out[2, 1] = 0.5 * t2 * t3 - t1 * w
    out[2, 2] = 1.0 - 0.5 * (t1 * t1 + t2 * t2)


@njit(cache=True, inline="always")
def _rotate(rot: np.ndarray, frame: np.ndarray, out: np.ndarray) -> None:
    """``out = rot @ frame`` for (3, 3) matrices (rows are unit vectors)."""
    for a in range(3):
        for x in range(3):
            out[a, x] = rot[a, 0] * frame[0, x] + rot[a, 1] * frame[1, x] + rot[a, 2] * frame[2, x]


@njit(cache=True, inline="always")
def _iec(v0: float, v1: float, v2: float, out: np.ndarray) -> None:
    """ElastoDyn ``(x, z, -y)`` components to IEC into ``out`` (3,)."""
    out[0] = v0
    out[1] = -v2
    out[2] = v1


@njit(cache=True)
def _mesh_motion(q, u, kin, hub_rad, span_mesh, phi_m, psi_m, dphi_m, dpsi_m, axred_m, pitch, k):
    """Positions, velocities, angular velocities (M, 3), pitched frames (M, 3, 3) and the slopes
    ``ThetaOoP``, ``ThetaIP`` (M,) of blade ``k``'s line-mesh nodes (ElastoDyn basis)."""
    nm = span_mesh.size
    j = kin.j
    qb = q[I_BLADE0 + 3 * k:I_BLADE0 + 3 * k + 3]
    ub = u[I_BLADE0 + 3 * k:I_BLADE0 + 3 * k + 3]
    pos = np.empty((nm, 3))
    vel = np.empty((nm, 3))
    omg = np.empty((nm, 3))
    pitched = np.empty((nm, 3, 3))
    oop = np.empty(nm)
    ip = np.empty(nm)
    rot = np.empty((3, 3))
    uvq = np.zeros(3)
    for s in range(u.size):
        for x in range(3):
            uvq[x] += u[s] * kin.v_q[s, x]
    coned = np.empty((3, 3))
    cp, sp = math.cos(pitch[k]), math.sin(pitch[k])
    oh = kin.omega_h
    for n in range(nm):
        aq0 = axred_m[0, 0, n] * qb[0] + axred_m[0, 1, n] * qb[1] + axred_m[0, 2, n] * qb[2]
        aq1 = axred_m[1, 0, n] * qb[0] + axred_m[1, 1, n] * qb[1] + axred_m[1, 2, n] * qb[2]
        aq2 = axred_m[2, 0, n] * qb[0] + axred_m[2, 1, n] * qb[1] + axred_m[2, 2, n] * qb[2]
        axial = 0.5 * (aq0 * qb[0] + aq1 * qb[1] + aq2 * qb[2])
        aqu = aq0 * ub[0] + aq1 * ub[1] + aq2 * ub[2]
        x1 = qb[0] * phi_m[0, n] + qb[1] * phi_m[1, n] + qb[2] * phi_m[2, n]
        x2 = qb[0] * psi_m[0, n] + qb[1] * psi_m[1, n] + qb[2] * psi_m[2, n]
        x3 = hub_rad + span_mesh[n] - axial
        v1 = ub[0] * phi_m[0, n] + ub[1] * phi_m[1, n] + ub[2] * phi_m[2, n]
        v2 = ub[0] * psi_m[0, n] + ub[1] * psi_m[1, n] + ub[2] * psi_m[2, n]
        w1 = -(ub[0] * dpsi_m[0, n] + ub[1] * dpsi_m[1, n] + ub[2] * dpsi_m[2, n])
        w2 = ub[0] * dphi_m[0, n] + ub[1] * dphi_m[1, n] + ub[2] * dphi_m[2, n]
        oop[n] = qb[0] * dphi_m[0, n] + qb[1] * dphi_m[1, n] + qb[2] * dphi_m[2, n]
        ip[n] = -(qb[0] * dpsi_m[0, n] + qb[1] * dpsi_m[1, n] + qb[2] * dpsi_m[2, n])
        r = np.empty(3)
        for x in range(3):
            r[x] = x1 * j[k, 0, x] + x2 * j[k, 1, x] + x3 * j[k, 2, x]
            pos[n, x] = kin.r_q[x] + r[x]
        cr0, cr1, cr2 = oh[1] * r[2] - oh[2] * r[1], oh[2] * r[0] - oh[0] * r[2], oh[0] * r[1] - oh[1] * r[0]
        for x in range(3):
            vel[n, x] = uvq[x] + (cr0, cr1, cr2)[x] + (v1 * j[k, 0, x] + v2 * j[k, 1, x] - aqu * j[k, 2, x])
            omg[n, x] = oh[x] + w1 * j[k, 0, x] + w2 * j[k, 1, x]
        _smll(ip[n] * cp + oop[n] * sp, -ip[n] * sp + oop[n] * cp, rot)
        _rotate(rot, kin.i[k], coned)
        for x in range(3):
            pitched[n, 0, x] = cp * coned[0, x] - sp * coned[1, x]
            pitched[n, 1, x] = sp * coned[0, x] + cp * coned[1, x]
            pitched[n, 2, x] = coned[2, x]
    return pos, vel, omg, pitched, oop, ip


@njit(cache=True)
def node_motion(q, u, pitch, sc, bl, tw, hub_rad, span_mesh, phi_m, psi_m, dphi_m, dpsi_m, axred_m, w_mat, arm_mat,
                pos_out, vel_out, frames_out, root_out, hub_out, xs_out, p_struct_out):
    """AeroDyn's node motion at ``(q, u)`` with blade pitch ``pitch`` (module docstring), IEC, into the
    preallocated ``pos_out``, ``vel_out`` (B, N, 3), ``frames_out`` (B, N, 3, 3), ``root_out`` (B, 3, 3) (the coned
    frames), ``hub_out`` (3,) (the apex), ``xs_out`` (3,) (the shaft axis) and ``p_struct_out`` (B, M_ed, 3) (the
    structural blade nodes); returns the rotor speed ``omega_H . c1`` (rad/s). ``w_mat`` (N, M) and ``arm_mat``
    (3, N, M) are :class:`harness.physics.mapping.Line2MotionMap`'s ``matrix`` and ``arm_matrices``."""
    kin = kinematics(q, u, pitch, sc, bl, tw)
    return node_motion_kin(q, u, pitch, kin, hub_rad, span_mesh, phi_m, psi_m, dphi_m, dpsi_m, axred_m, w_mat, arm_mat,
                           pos_out, vel_out, frames_out, root_out, hub_out, xs_out, p_struct_out)


@njit(cache=True)
def node_motion_kin(q, u, pitch, kin, hub_rad, span_mesh, phi_m, psi_m, dphi_m, dpsi_m, axred_m, w_mat, arm_mat,
                    pos_out, vel_out, frames_out, root_out, hub_out, xs_out, p_struct_out):
    """:func:`node_motion` with the kinematics ``kin`` of the state given (a :class:`KinArrays`)."""
    nd, nm = w_mat.shape[0], w_mat.shape[1]
    rot = np.empty((3, 3))
    fr = np.empty((3, 3))
    for k in range(NB):
        pos_m, vel_m, omg_m, pitched, oop_m, ip_m = _mesh_motion(q, u, kin, hub_rad, span_mesh, phi_m, psi_m, dphi_m,
                                                                 dpsi_m, axred_m, pitch, k)
        cp, sp = math.cos(pitch[k]), math.sin(pitch[k])
        for d in range(nd):
            p = np.zeros(3)
            wv = np.zeros(3)
            wo = np.zeros(3)
            wc = np.zeros(3)
            oop = 0.0
            ip = 0.0
            for n in range(nm):
                w = w_mat[d, n]
                if w != 0.0:
                    oc0 = omg_m[n, 1] * pos_m[n, 2] - omg_m[n, 2] * pos_m[n, 1]
                    oc1 = omg_m[n, 2] * pos_m[n, 0] - omg_m[n, 0] * pos_m[n, 2]
                    oc2 = omg_m[n, 0] * pos_m[n, 1] - omg_m[n, 1] * pos_m[n, 0]
                    for x in range(3):
                        p[x] += w * pos_m[n, x]
                        wv[x] += w * vel_m[n, x]
                        wo[x] += w * omg_m[n, x]
                    wc[0] += w * oc0
                    wc[1] += w * oc1
                    wc[2] += w * oc2
                    oop += oop_m[n] * w
                    ip += ip_m[n] * w
            for a in range(3):
                for n in range(nm):
                    am = arm_mat[a, d, n]
                    if am != 0.0:
                        for x in range(3):
                            p[x] += am * pitched[n, a, x]
            v0 = wv[0] + (wo[1] * p[2] - wo[2] * p[1]) - wc[0]
            v1 = wv[1] + (wo[2] * p[0] - wo[0] * p[2]) - wc[1]
            v2 = wv[2] + (wo[0] * p[1] - wo[1] * p[0]) - wc[2]
            _iec(p[0], p[1], p[2], pos_out[k, d])
            _iec(v0, v1, v2, vel_out[k, d])
            _smll(ip * cp + oop * sp, -ip * sp + oop * cp, rot)
            _rotate(rot, kin.i[k], fr)
            for a in range(3):
                _iec(fr[a, 0], fr[a, 1], fr[a, 2], frames_out[k, d, a])
        for a in range(3):
            _iec(kin.i[k, a, 0], kin.i[k, a, 1], kin.i[k, a, 2], root_out[k, a])
        for n in range(p_struct_out.shape[1]):
            _iec(kin.r_s[k, n, 0], kin.r_s[k, n, 1], kin.r_s[k, n, 2], p_struct_out[k, n])
    _iec(kin.r_q[0], kin.r_q[1], kin.r_q[2], hub_out)
    _iec(kin.c[0, 0], kin.c[0, 1], kin.c[0, 2], xs_out)
    return kin.omega_h[0] * kin.c[0, 0] + kin.omega_h[1] * kin.c[0, 1] + kin.omega_h[2] * kin.c[0, 2]
