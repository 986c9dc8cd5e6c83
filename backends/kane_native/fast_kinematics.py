"""Compiled kinematics of kane_native (numba): frames, positions, partial velocities and their
velocity-dependent time-derivative sums, the same quantities as
:meth:`backends.kane_native.model.KaneModel.kinematics` (ElastoDyn.f90 ``SetCoordSy``,
``CalculatePositions``, ``CalculateAngularPosVelPAcc``, ``CalculateLinearVelPAcc``).

Explicit loops over scalar 3-vectors use the sparsity of the partial velocities: tower nodes and the yaw
bearing ``O`` move with the 4 tower DOFs only; the nacelle ``U`` and the apex ``Q`` with the tower DOFs and
yaw (rows 0-4); the hub CM ``C``, the hub body and blade nodes with the 7 hub-chain DOFs (rows 0-6), blade
nodes also with the 3 modes of their own blade; the generator with rows 0-5 (``w_g[DrTr] = 0``).

The terms ``a_t = sum_s u_s dv_s/dt`` are summed in closed form (e.g. for a blade node at ``rho = r_QS``:
``a_t = a_Q,t + alpha_H,t x rho + omega_H x (omega_H x rho) + 2 omega_H x v_rel - (u_b^T A u_b) j3``, the
sum over DOFs of the reference's ``v_s1`` rows), so the results equal the reference to rounding (about
1e-15 of each array's largest entry), not bit for bit. Vectors are in ElastoDyn's basis ``(x, z, -y)``;
the packed inputs ``sc``, ``bl``, ``tw`` are laid out as :mod:`.fast_layout` says.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from backends.kane_native import fast_layout as lay
from backends.kane_native.fast_layout import N_HUB, KinArrays
from harness.spec.dofs import I_BLADE0, NB, NDOF

__all__ = ["cross3", "kinematics"]


@njit(cache=True)
def cross3(a0: float, a1: float, a2: float, b0: float, b1: float, b2: float) -> tuple[float, float, float]:
    """``a x b`` of two 3-vectors given by their components."""
    return a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0


@njit(cache=True, inline="always")
def _frames(q, pitch, sc):
    """``SetCoordSy``: tower top ``b`` = SmllRotTrans(ThetaSS, 0, ThetaFA) (NWTC_Num.f90 quaternion form),
    nacelle ``d`` (yaw about b2), shaft ``c`` (tilt), azimuth ``e``, coned ``i`` and pitched ``j`` per
    blade with its own pitch ``pitch[k]`` (rows are the unit vectors). Returns ``(b, d, c, e, i, j)``."""
    t1 = sc[lay.DSS_TOP] * q[2] + sc[lay.DSS_TOP + 1] * q[3]
    t3 = -(sc[lay.DFA_TOP] * q[0] + sc[lay.DFA_TOP + 1] * q[1])
    w = math.sqrt(max(1.0 - 0.25 * (t1 * t1 + t3 * t3), 0.0))
    b = np.empty((3, 3))
    b[0, 0] = 1.0 - 0.5 * (t3 * t3)
    b[0, 1] = t3 * w
    b[0, 2] = 0.5 * t1 * t3
    b[1, 0] = -t3 * w
    b[1, 1] = 1.0 - 0.5 * (t1 * t1 + t3 * t3)
    b[1, 2] = t1 * w
    b[2, 0] = 0.5 * t1 * t3
    b[2, 1] = -t1 * w
    b[2, 2] = 1.0 - 0.5 * (t1 * t1)
    cy, sy = math.cos(q[4]), math.sin(q[4])
    ct, st = sc[lay.CT], sc[lay.ST]
    psi = q[5] + q[6]
    cp, sp = math.cos(psi), math.sin(psi)
    d = np.empty((3, 3))
    c = np.empty((3, 3))
    e = np.empty((3, 3))
    for x in range(3):
        d[0, x] = cy * b[0, x] - sy * b[2, x]
        d[1, x] = b[1, x]
        d[2, x] = sy * b[0, x] + cy * b[2, x]
        c[0, x] = ct * d[0, x] + st * d[1, x]
        c[1, x] = -st * d[0, x] + ct * d[1, x]
        c[2, x] = d[2, x]
        e[0, x] = c[0, x]
        e[1, x] = cp * c[1, x] + sp * c[2, x]
        e[2, x] = -sp * c[1, x] + cp * c[2, x]
    fi = np.empty((NB, 3, 3))
    fj = np.empty((NB, 3, 3))
    for k in range(NB):
        cpt, spt = math.cos(pitch[k]), math.sin(pitch[k])
        ca, sa, cbk, sbk = sc[lay.CAZ + k], sc[lay.SAZ + k], sc[lay.CB + k], sc[lay.SB + k]
        for x in range(3):
            g2 = ca * e[1, x] + sa * e[2, x]
            g3 = -sa * e[1, x] + ca * e[2, x]
            i1 = cbk * e[0, x] - sbk * g3
            i3 = sbk * e[0, x] + cbk * g3
            fi[k, 0, x] = i1
            fi[k, 1, x] = g2
            fi[k, 2, x] = i3
            fj[k, 0, x] = cpt * i1 - spt * g2
            fj[k, 1, x] = spt * i1 + cpt * g2
            fj[k, 2, x] = i3
    return b, d, c, e, fi, fj


@njit(cache=True, inline="always")
def _tower_top(q, u, sc):
    """Tower-top axial reduction: ``A_top q`` and ``A_top u`` per direction (FA 0-1, SS 2-3) and the
    position of the yaw bearing ``r_o``. Returns ``(aq (4,), au (4,), r_o)``."""
    af00, af01, af10, af11 = sc[lay.AXFA_TOP], sc[lay.AXFA_TOP + 1], sc[lay.AXFA_TOP + 2], sc[lay.AXFA_TOP + 3]
    as00, as01, as10, as11 = sc[lay.AXSS_TOP], sc[lay.AXSS_TOP + 1], sc[lay.AXSS_TOP + 2], sc[lay.AXSS_TOP + 3]
    aq = np.empty(4)
    au = np.empty(4)
    aq[0], aq[1] = af00 * q[0] + af01 * q[1], af10 * q[0] + af11 * q[1]        # A_fa,top q_fa
    aq[2], aq[3] = as00 * q[2] + as01 * q[3], as10 * q[2] + as11 * q[3]
    au[0], au[1] = af00 * u[0] + af01 * u[1], af10 * u[0] + af11 * u[1]        # A_fa,top u_fa
    au[2], au[3] = as00 * u[2] + as01 * u[3], as10 * u[2] + as11 * u[3]
    ax_top = q[0] * aq[0] + q[1] * aq[1] + q[2] * aq[2] + q[3] * aq[3]
    r_o = np.empty(3)
    r_o[0] = q[0] + q[1]
    r_o[1] = sc[lay.TWR_HT] - 0.5 * ax_top
    r_o[2] = q[2] + q[3]
    return aq, au, r_o


@njit(cache=True, inline="always")
def _angular(u, sc, d, c):
    """Partial angular velocities ``w_b`` (tower-top slopes), ``w_n`` (+ yaw about d2), ``w_h`` (+ GeAz and
    DrTr about c1), ``w_g`` (+ GeAz geared, gbr c1), the angular velocities and ``alpha_t = sum u_s
    dw_s/dt`` with P(yaw, 1) = omega_B x d2, P(GeAz, 1) = P(DrTr, 1) = omega_N x c1 (ElastoDyn PAngVelEN,
    PAngVelEH). Returns ``(w_b, w_n, w_h, w_g, omega_n, omega_h, omega_g, alpha_n_t, alpha_h_t,
    alpha_g_t)``."""
    dfa0, dfa1 = sc[lay.DFA_TOP], sc[lay.DFA_TOP + 1]
    dss0, dss1 = sc[lay.DSS_TOP], sc[lay.DSS_TOP + 1]
    gbr = sc[lay.GBR]
    w_b = np.zeros((NDOF, 3))
    w_n = np.zeros((NDOF, 3))
    w_h = np.zeros((NDOF, 3))
    w_g = np.zeros((NDOF, 3))
    for ww in (w_b, w_n, w_h, w_g):
        ww[0, 2] = -dfa0
        ww[1, 2] = -dfa1
        ww[2, 0] = dss0
        ww[3, 0] = dss1
    omega_b = np.zeros(3)
    omega_b[0] = dss0 * u[2] + dss1 * u[3]
    omega_b[2] = -dfa0 * u[0] - dfa1 * u[1]
    omega_n = np.empty(3)
    omega_h = np.empty(3)
    omega_g = np.empty(3)
    for x in range(3):
        w_n[4, x] = d[1, x]
        w_h[4, x] = d[1, x]
        w_g[4, x] = d[1, x]
        w_h[5, x] = c[0, x]
        w_h[6, x] = c[0, x]
        w_g[5, x] = gbr * c[0, x]
        omega_n[x] = omega_b[x] + u[4] * d[1, x]
        omega_h[x] = omega_n[x] + u[5] * c[0, x] + u[6] * c[0, x]
        omega_g[x] = omega_n[x] + u[5] * w_g[5, x]
    wy0, wy1, wy2 = cross3(omega_b[0], omega_b[1], omega_b[2], d[1, 0], d[1, 1], d[1, 2])
    wa0, wa1, wa2 = cross3(omega_n[0], omega_n[1], omega_n[2], c[0, 0], c[0, 1], c[0, 2])
    alpha_n_t = np.empty(3)
    alpha_h_t = np.empty(3)
    alpha_g_t = np.empty(3)
    alpha_n_t[0], alpha_n_t[1], alpha_n_t[2] = u[4] * wy0, u[4] * wy1, u[4] * wy2
    alpha_h_t[0] = u[4] * wy0 + u[5] * wa0 + u[6] * wa0
    alpha_h_t[1] = u[4] * wy1 + u[5] * wa1 + u[6] * wa1
    alpha_h_t[2] = u[4] * wy2 + u[5] * wa2 + u[6] * wa2
    alpha_g_t[0] = u[4] * wy0 + u[5] * (gbr * wa0)
    alpha_g_t[1] = u[4] * wy1 + u[5] * (gbr * wa1)
    alpha_g_t[2] = u[4] * wy2 + u[5] * (gbr * wa2)
    return w_b, w_n, w_h, w_g, omega_n, omega_h, omega_g, alpha_n_t, alpha_h_t, alpha_g_t


@njit(cache=True)
def _fixed_point(v, a_t, v_par, a_par_t, w, alpha_t, omega, r):
    """Point fixed in a rigid body at ``r`` from a parent point: for the hub-chain DOFs 0-6
    ``v_s = v_par,s + w_s x r``, and ``a_t = a_par,t + alpha_t x r + omega x (omega x r)`` (the sum over
    DOFs of ElastoDyn's ``v_par,1 + w_1 x r + w x (omega x r)`` times ``u``). Rows of ``w`` and ``v_par``
    beyond the body's DOFs are zero, so looping over all 7 only adds exact zeros (a fixed count keeps
    one compiled signature)."""
    for s in range(N_HUB):
        c0, c1, c2 = cross3(w[s, 0], w[s, 1], w[s, 2], r[0], r[1], r[2])
        v[s, 0] = v_par[s, 0] + c0
        v[s, 1] = v_par[s, 1] + c1
        v[s, 2] = v_par[s, 2] + c2
    t0, t1, t2 = cross3(alpha_t[0], alpha_t[1], alpha_t[2], r[0], r[1], r[2])
    o0, o1, o2 = cross3(omega[0], omega[1], omega[2], r[0], r[1], r[2])
    c0, c1, c2 = cross3(omega[0], omega[1], omega[2], o0, o1, o2)
    a_t[0] = a_par_t[0] + t0 + c0
    a_t[1] = a_par_t[1] + t1 + c1
    a_t[2] = a_par_t[2] + t2 + c2


@njit(cache=True, inline="always")
def _yaw_bearing(u, aq, au):
    """Partial velocities ``v_o`` of the yaw bearing O (tower DOFs: the mode direction minus the axial
    reduction ``(A_top q)_m`` along z) and ``a_o,t = -sum u^T A_top u`` along z."""
    v_o = np.zeros((NDOF, 3))
    v_o[0, 0] = 1.0
    v_o[0, 1] = -aq[0]
    v_o[1, 0] = 1.0
    v_o[1, 1] = -aq[1]
    v_o[2, 2] = 1.0
    v_o[2, 1] = -aq[2]
    v_o[3, 2] = 1.0
    v_o[3, 1] = -aq[3]
    a_o_t = np.zeros(3)
    a_o_t[1] = -(u[0] * au[0] + u[1] * au[1] + u[2] * au[2] + u[3] * au[3])
    return v_o, a_o_t


@njit(cache=True, inline="always")
def _blade_tip(q, sc, fj, k, tip_s0s):
    """Tip of blade ``k`` from its root into ``tip_s0s[k]``: ``(q.Phi_tip) j1 + (q.Psi_tip) j2
    + (BldFlexL - q^T A_tip q / 2) j3``."""
    q0, q1, q2 = q[I_BLADE0 + 3 * k], q[I_BLADE0 + 3 * k + 1], q[I_BLADE0 + 3 * k + 2]
    tdx = q0 * sc[lay.PHI_TIP] + q1 * sc[lay.PHI_TIP + 1] + q2 * sc[lay.PHI_TIP + 2]
    tdy = q0 * sc[lay.PSI_TIP] + q1 * sc[lay.PSI_TIP + 1] + q2 * sc[lay.PSI_TIP + 2]
    tax = 0.0
    for a in range(3):
        qa = q[I_BLADE0 + 3 * k + a]
        o = lay.AX_TIP + 3 * a
        tax += qa * (sc[o] * q0 + sc[o + 1] * q1 + sc[o + 2] * q2)
    tz = sc[lay.FLEX_L] - 0.5 * tax
    for x in range(3):
        tip_s0s[k, x] = tdx * fj[k, 0, x] + tdy * fj[k, 1, x] + tz * fj[k, 2, x]


@njit(cache=True, inline="always")
def _blade_node_own(q, u, bl, fj, k, n, aq, v_s, w_m):
    """Own-blade DOFs of node ``n`` of blade ``k``: ``v = Phi j1 + Psi j2 - (A q) j3``,
    ``w = -Psi' j1 + Phi' j2`` into ``v_s``, ``w_m``; returns the elastic velocity ``v_rel = sum u_m v_m``."""
    vr0, vr1, vr2 = 0.0, 0.0, 0.0
    for m in range(3):
        col = I_BLADE0 + 3 * k + m
        ph, ps, a_m = bl[lay.B_PHI + m, n], bl[lay.B_PSI + m, n], aq[m]
        v0 = ph * fj[k, 0, 0] + ps * fj[k, 1, 0] - a_m * fj[k, 2, 0]
        v1 = ph * fj[k, 0, 1] + ps * fj[k, 1, 1] - a_m * fj[k, 2, 1]
        v2 = ph * fj[k, 0, 2] + ps * fj[k, 1, 2] - a_m * fj[k, 2, 2]
        v_s[k, n, col, 0], v_s[k, n, col, 1], v_s[k, n, col, 2] = v0, v1, v2
        um = u[I_BLADE0 + 3 * k + m]
        vr0 += um * v0
        vr1 += um * v1
        vr2 += um * v2
        dph, dps = bl[lay.B_DPHI + m, n], bl[lay.B_DPSI + m, n]
        for x in range(3):
            w_m[k, n, col, x] = -dps * fj[k, 0, x] + dph * fj[k, 1, x]
    return vr0, vr1, vr2


@njit(cache=True, inline="always")
def _blade_nodes(q, u, sc, bl, fj, r_q, v_q, a_q_t, w_h, omega_h, alpha_h_t):
    """Blade nodes: positions (from the root ``r_s0s``, the apex ``r_qs``, inertial ``r_s``), the tips,
    partial velocities ``v_s`` and angular velocities ``w_m`` (hub-chain: ``v_Q + w_H x rho``, ``w_H``)
    and ``a_s,t = a_Q,t + alpha_H,t x rho + omega_H x (v_rel + omega_H x rho) + omega_H x v_rel
    - (u^T A u) j3``, ``rho = r_QS``. Returns ``(r_s0s, r_qs, r_s, tip_s0s, v_s, w_m, a_s_t)``."""
    nbn = bl.shape[1]
    r_s0s = np.empty((NB, nbn, 3))
    r_qs = np.empty((NB, nbn, 3))
    r_s = np.empty((NB, nbn, 3))
    tip_s0s = np.empty((NB, 3))
    v_s = np.zeros((NB, nbn, NDOF, 3))
    w_m = np.zeros((NB, nbn, NDOF, 3))
    a_s_t = np.empty((NB, nbn, 3))
    hub_rad = sc[lay.HUB_RAD]
    oh0, oh1, oh2 = omega_h[0], omega_h[1], omega_h[2]
    aq = np.empty(3)
    au = np.empty(3)
    for k in range(NB):
        q0, q1, q2 = q[I_BLADE0 + 3 * k], q[I_BLADE0 + 3 * k + 1], q[I_BLADE0 + 3 * k + 2]
        u0, u1, u2 = u[I_BLADE0 + 3 * k], u[I_BLADE0 + 3 * k + 1], u[I_BLADE0 + 3 * k + 2]
        j1x, j1y, j1z = fj[k, 0, 0], fj[k, 0, 1], fj[k, 0, 2]
        j2x, j2y, j2z = fj[k, 1, 0], fj[k, 1, 1], fj[k, 1, 2]
        j3x, j3y, j3z = fj[k, 2, 0], fj[k, 2, 1], fj[k, 2, 2]
        _blade_tip(q, sc, fj, k, tip_s0s)
        for n in range(nbn):
            # axial shortening: (A q)_a, (A u)_a and q^T A q / 2
            for a in range(3):
                o = lay.B_AX + 3 * a
                aq[a] = bl[o, n] * q0 + bl[o + 1, n] * q1 + bl[o + 2, n] * q2
                au[a] = bl[o, n] * u0 + bl[o + 1, n] * u1 + bl[o + 2, n] * u2
            axn = 0.5 * (aq[0] * q0 + aq[1] * q1 + aq[2] * q2)
            dx = q0 * bl[lay.B_PHI, n] + q1 * bl[lay.B_PHI + 1, n] + q2 * bl[lay.B_PHI + 2, n]
            dy = q0 * bl[lay.B_PSI, n] + q1 * bl[lay.B_PSI + 1, n] + q2 * bl[lay.B_PSI + 2, n]
            dz = bl[lay.B_R, n] - axn
            p0 = dx * j1x + dy * j2x + dz * j3x
            p1 = dx * j1y + dy * j2y + dz * j3y
            p2 = dx * j1z + dy * j2z + dz * j3z
            r_s0s[k, n, 0], r_s0s[k, n, 1], r_s0s[k, n, 2] = p0, p1, p2
            h0, h1, h2 = p0 + hub_rad * j3x, p1 + hub_rad * j3y, p2 + hub_rad * j3z     # rho = r_QS
            r_qs[k, n, 0], r_qs[k, n, 1], r_qs[k, n, 2] = h0, h1, h2
            r_s[k, n, 0], r_s[k, n, 1], r_s[k, n, 2] = r_q[0] + h0, r_q[1] + h1, r_q[2] + h2
            vr0, vr1, vr2 = _blade_node_own(q, u, bl, fj, k, n, aq, v_s, w_m)
            for r in range(N_HUB):
                c0, c1_, c2 = cross3(w_h[r, 0], w_h[r, 1], w_h[r, 2], h0, h1, h2)
                v_s[k, n, r, 0] = v_q[r, 0] + c0
                v_s[k, n, r, 1] = v_q[r, 1] + c1_
                v_s[k, n, r, 2] = v_q[r, 2] + c2
                for x in range(3):
                    w_m[k, n, r, x] = w_h[r, x]
            uau = u0 * au[0] + u1 * au[1] + u2 * au[2]
            ta = cross3(alpha_h_t[0], alpha_h_t[1], alpha_h_t[2], h0, h1, h2)
            orh = cross3(oh0, oh1, oh2, h0, h1, h2)
            cen = cross3(oh0, oh1, oh2, vr0 + orh[0], vr1 + orh[1], vr2 + orh[2])
            cor = cross3(oh0, oh1, oh2, vr0, vr1, vr2)
            a_s_t[k, n, 0] = a_q_t[0] + ta[0] + cen[0] + cor[0] - uau * j3x
            a_s_t[k, n, 1] = a_q_t[1] + ta[1] + cen[1] + cor[1] - uau * j3y
            a_s_t[k, n, 2] = a_q_t[2] + ta[2] + cen[2] + cor[2] - uau * j3z
    return r_s0s, r_qs, r_s, tip_s0s, v_s, w_m, a_s_t


@njit(cache=True, inline="always")
def _tower_nodes(q, u, sc, tw):
    """Tower nodes: positions ``r_t`` (mode shapes, axial reduction ``q^T A q / 2``), partial velocities
    ``v_t`` (tower DOFs) and ``a_t,t = -u^T A u`` along z. Returns ``(r_t, v_t, a_t_t)``."""
    ntn = tw.shape[1]
    r_t = np.empty((ntn, 3))
    v_t = np.zeros((ntn, NDOF, 3))
    a_t_t = np.zeros((ntn, 3))
    for n in range(ntn):
        fa0 = tw[lay.T_AFA, n] * q[0] + tw[lay.T_AFA + 1, n] * q[1]
        fa1 = tw[lay.T_AFA + 2, n] * q[0] + tw[lay.T_AFA + 3, n] * q[1]
        sa0 = tw[lay.T_ASS, n] * q[2] + tw[lay.T_ASS + 1, n] * q[3]
        sa1 = tw[lay.T_ASS + 2, n] * q[2] + tw[lay.T_ASS + 3, n] * q[3]
        fd0 = tw[lay.T_AFA, n] * u[0] + tw[lay.T_AFA + 1, n] * u[1]
        fd1 = tw[lay.T_AFA + 2, n] * u[0] + tw[lay.T_AFA + 3, n] * u[1]
        sd0 = tw[lay.T_ASS, n] * u[2] + tw[lay.T_ASS + 1, n] * u[3]
        sd1 = tw[lay.T_ASS + 2, n] * u[2] + tw[lay.T_ASS + 3, n] * u[3]
        axt = 0.5 * (q[0] * fa0 + q[1] * fa1 + q[2] * sa0 + q[3] * sa1)
        r_t[n, 0] = q[0] * tw[lay.T_PFA, n] + q[1] * tw[lay.T_PFA + 1, n]
        r_t[n, 1] = sc[lay.TWR_BS] + tw[lay.T_H, n] - axt
        r_t[n, 2] = q[2] * tw[lay.T_PSS, n] + q[3] * tw[lay.T_PSS + 1, n]
        v_t[n, 0, 0] = tw[lay.T_PFA, n]
        v_t[n, 0, 1] = -fa0
        v_t[n, 1, 0] = tw[lay.T_PFA + 1, n]
        v_t[n, 1, 1] = -fa1
        v_t[n, 2, 2] = tw[lay.T_PSS, n]
        v_t[n, 2, 1] = -sa0
        v_t[n, 3, 2] = tw[lay.T_PSS + 1, n]
        v_t[n, 3, 1] = -sa1
        a_t_t[n, 1] = -(u[0] * fd0 + u[1] * fd1 + u[2] * sd0 + u[3] * sd1)
    return r_t, v_t, a_t_t


@njit(cache=True)
def kinematics(q, u, pitch, sc, bl, tw) -> KinArrays:
    """Every kinematics array at ``(q, u)`` and blade pitch ``pitch`` (3,) (rad) as a :class:`KinArrays`."""
    b, d, c, e, fi, fj = _frames(q, pitch, sc)
    aq_top, au_top, r_o = _tower_top(q, u, sc)
    r_ou = np.empty(3)
    r_oq = np.empty(3)
    r_qc = np.empty(3)
    r_u = np.empty(3)
    r_q = np.empty(3)
    r_c = np.empty(3)
    for x in range(3):
        r_ou[x] = sc[lay.NAC_X] * d[0, x] + sc[lay.NAC_Z] * d[1, x] - sc[lay.NAC_Y] * d[2, x]
        r_oq[x] = sc[lay.TWR2SHFT] * d[1, x] + sc[lay.OVERHANG] * c[0, x]
        r_qc[x] = sc[lay.HUB_CM] * e[0, x]
        r_u[x] = r_o[x] + r_ou[x]
        r_q[x] = r_o[x] + r_oq[x]
        r_c[x] = r_q[x] + r_qc[x]
    w_b, w_n, w_h, w_g, omega_n, omega_h, omega_g, alpha_n_t, alpha_h_t, alpha_g_t = _angular(u, sc, d, c)
    v_o, a_o_t = _yaw_bearing(u, aq_top, au_top)
    v_u = np.zeros((NDOF, 3))
    v_q = np.zeros((NDOF, 3))
    v_c = np.zeros((NDOF, 3))
    a_u_t = np.empty(3)
    a_q_t = np.empty(3)
    a_c_t = np.empty(3)
    _fixed_point(v_u, a_u_t, v_o, a_o_t, w_n, alpha_n_t, omega_n, r_ou)
    _fixed_point(v_q, a_q_t, v_o, a_o_t, w_n, alpha_n_t, omega_n, r_oq)
    _fixed_point(v_c, a_c_t, v_q, a_q_t, w_h, alpha_h_t, omega_h, r_qc)
    r_s0s, r_qs, r_s, tip_s0s, v_s, w_m, a_s_t = _blade_nodes(q, u, sc, bl, fj, r_q, v_q, a_q_t, w_h, omega_h,
                                                             alpha_h_t)
    r_t, v_t, a_t_t = _tower_nodes(q, u, sc, tw)
    return KinArrays(b, d, c, e, fi, fj, r_o, r_u, r_q, r_c, r_s, r_qs, r_s0s, r_t, tip_s0s,
                     v_o, v_u, v_q, v_c, v_s, v_t, w_b, w_n, w_h, w_g, w_m, omega_n, omega_h,
                     omega_g, a_o_t, a_u_t, a_c_t, a_s_t, a_t_t, alpha_n_t, alpha_h_t, alpha_g_t)
